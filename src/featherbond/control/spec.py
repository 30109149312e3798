"""The controller file: design point, signals, weights, noise, disturbance, sample rate.

The shipped file (``featherbond/control/data/default.toml``) states every key with its
meaning and unit; a user's file overrides any of them (``featherbond control
--controller FILE``). Unknown sections or keys, values of the wrong type, and weights or
noise levels that are not positive are refused with the file, section and key named.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import ControllerFileError, WeightError

#: the actuator groups a design may use, and the signal groups it may measure
INPUT_GROUPS = ("i_cmd", "F_link", "elevator", "motors")
OUTPUT_GROUPS = ("pzt_voltage", "body_rates", "load_factor", "airspeed")
LAGS = ("none", "wagner", "kuessner")


def _default_text() -> str:
    return resources.files("featherbond.control").joinpath("data/default.toml").read_text()


@dataclass(frozen=True)
class ControllerSpec:
    """A controller file, read and checked (see the module docstring).

    Parameters
    ----------
    design_point : dict
        ``speed`` (m/s), ``feathers_per_wing``, ``strips``, ``lag``, ``bias_deflection``.
    inputs, outputs : tuple of str
        Actuator and sensor groups (``INPUT_GROUPS``, ``OUTPUT_GROUPS`` of this module).
    noise : dict
        RMS sensor noise per output group.
    weights : dict
        Bryson maxima per performance signal and input group, and
        ``state_regularization``.
    disturbance : dict
        ``sigma`` (m/s), ``length_m`` of the Dryden vertical gust model.
    sample_rate_hz : float
    hybrid : dict
        ``lqr_up_to``, ``h2_from`` (m/s), ``estimate_time_constant_s``.
    source : str
        Where it was read from.
    raw : dict
        Every section and key as read (after the defaults).
    """

    design_point: dict[str, Any]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    noise: dict[str, float]
    weights: dict[str, float]
    disturbance: dict[str, float]
    sample_rate_hz: float
    hybrid: dict[str, float]
    source: str = "default"
    raw: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def period(self) -> float:
        """The sample period (s)."""
        return 1.0 / self.sample_rate_hz

    def as_dict(self) -> dict[str, Any]:
        """The file's content as read (after defaults), for reports and control.json."""
        return {k: dict(v) for k, v in self.raw.items()}


def load_spec(path: str | Path | None = None, overrides: dict[str, Any] | None = None
              ) -> ControllerSpec:
    """Read a controller file over the shipped defaults.

    Parameters
    ----------
    path : str or Path, optional
        A TOML controller file; ``None``: the defaults alone.
    overrides : dict, optional
        ``{"section": {"key": value}}`` applied last (tests, sweeps).

    Returns
    -------
    ControllerSpec

    Raises
    ------
    ControllerFileError
        Unreadable file, TOML syntax error (with its line), unknown section or key, or a
        value of the wrong type.
    WeightError
        A weight or noise level that is not finite and positive.
    """
    base = tomllib.loads(_default_text())
    src = "default"
    layers: list[tuple[str, dict[str, Any]]] = []
    if path is not None:
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise ControllerFileError(f"controller file {p}: cannot read it ({exc.strerror})",
                                      parameter=str(p)) from exc
        try:
            layers.append((str(p), tomllib.loads(text)))
        except tomllib.TOMLDecodeError as exc:
            raise ControllerFileError(f"controller file {p}: {exc}", parameter=str(p)) from exc
        src = str(p)
    if overrides:
        layers.append(("overrides", overrides))
    merged = {k: dict(v) for k, v in base.items()}
    for where, layer in layers:
        for sec, body in layer.items():
            if sec not in merged:
                raise ControllerFileError(f"{where}: unknown section [{sec}]; sections are "
                                          f"{', '.join(merged)}", parameter=sec)
            if not isinstance(body, dict):
                raise ControllerFileError(f"{where}: [{sec}] must be a table",
                                          parameter=sec)
            for key, value in body.items():
                if key not in merged[sec]:
                    raise ControllerFileError(
                        f"{where}: unknown key {key!r} in [{sec}]; keys are "
                        f"{', '.join(merged[sec])}", parameter=f"{sec}.{key}")
                merged[sec][key] = value
    return _check(merged, src)


def _number(sec: str, key: str, v: Any, src: str, *, positive: bool = True,
            error: type = ControllerFileError) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ControllerFileError(f"{src}: [{sec}] {key} = {v!r} must be a finite number",
                                  parameter=f"{sec}.{key}")
    if positive and not v > 0:
        raise error(f"{src}: [{sec}] {key} = {v!r} must be positive"
                    + (" (a weight's maximum or a noise level of 0 or less would make the "
                       "cost or covariance not positive definite)" if error is WeightError
                       else ""), parameter=f"{sec}.{key}")
    return float(v)


def _names(sec: str, key: str, v: Any, allowed: tuple[str, ...], src: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise ControllerFileError(f"{src}: [{sec}] {key} must be a list of names",
                                  parameter=f"{sec}.{key}")
    bad = [x for x in v if x not in allowed]
    if bad:
        raise ControllerFileError(f"{src}: [{sec}] {key}: unknown {bad[0]!r}; choose from "
                                  f"{', '.join(allowed)}", parameter=f"{sec}.{key}")
    if not v:
        raise ControllerFileError(f"{src}: [{sec}] {key} is empty", parameter=f"{sec}.{key}")
    return tuple(dict.fromkeys(v))


def _check(m: dict[str, dict[str, Any]], src: str) -> ControllerSpec:
    dp = dict(m["design_point"])
    dp["speed"] = _number("design_point", "speed", dp["speed"], src)
    for key in ("feathers_per_wing", "strips"):
        v = dp[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ControllerFileError(f"{src}: [design_point] {key} = {v!r} must be a whole "
                                      f"number >= 1", parameter=f"design_point.{key}")
    if dp["lag"] not in LAGS:
        raise ControllerFileError(f"{src}: [design_point] lag = {dp['lag']!r}: choose "
                                  f"{', '.join(LAGS)}", parameter="design_point.lag")
    b = _number("design_point", "bias_deflection", dp["bias_deflection"], src, positive=False)
    if not 0.0 <= b < 1.0:
        raise ControllerFileError(f"{src}: [design_point] bias_deflection = {b!r} must lie "
                                  f"in [0, 1) (a fraction of the full-open deflection)",
                                  parameter="design_point.bias_deflection")
    dp["bias_deflection"] = b
    inputs = _names("signals", "inputs", m["signals"]["inputs"], INPUT_GROUPS, src)
    outputs = _names("signals", "outputs", m["signals"]["outputs"], OUTPUT_GROUPS, src)
    noise = {k: _number("noise", k, v, src, error=WeightError) for k, v in m["noise"].items()}
    weights = {k: _number("weights", k, v, src, error=WeightError)
               for k, v in m["weights"].items()}
    dist = {k: _number("disturbance", k, v, src) for k, v in m["disturbance"].items()}
    rate = _number("digital", "sample_rate_Hz", m["digital"]["sample_rate_Hz"], src)
    hyb = {k: _number("hybrid", k, v, src) for k, v in m["hybrid"].items()}
    if not hyb["h2_from"] > hyb["lqr_up_to"]:
        raise ControllerFileError(f"{src}: [hybrid] h2_from = {hyb['h2_from']} must exceed "
                                  f"lqr_up_to = {hyb['lqr_up_to']}", parameter="hybrid.h2_from")
    raw = {k: dict(v) for k, v in m.items()}
    return ControllerSpec(dp, inputs, outputs, noise, weights, dist, rate, hyb, src, raw)
