"""The gust-load alleviation comparison as a study: one case per configuration and gust
amplitude, run on the Dask sweeps (:func:`featherbond.studies.runner.run_study`).

Case parameters: ``config`` (one of :data:`featherbond.control.CONFIGURATIONS`),
``amplitude`` (m/s, the 1-cosine gust's peak), and optionally ``controller`` (a controller
file's path; default the shipped one), ``duration`` (s), ``gust_length`` (m), and
``override.SECTION.KEY`` values applied over the controller file (e.g.
``override.digital.sample_rate_Hz``). Each worker process builds the design plant, the
designs and the trims once per controller file and keeps them.

Metrics: :func:`featherbond.control.closedloop.measures` as numbers (``settling_s`` is
the run's length when the load factor has not settled; ``settled`` says which), plus
``ok`` (1 when the run finished, 0 when it diverged or failed; the partial measures are
kept).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..bondgraph.errors import ParameterError
from ..control import CONFIGURATIONS, load_spec
from ..control import closedloop as cl
from ..control.design import design_h2, design_hybrid, design_lqr
from ..control.plant import design_plant

METRICS = ("ok", "root_load_peak_Nm", "deviation_z_m", "roll_rad", "load_factor_peak",
           "settling_s", "settled", "actuator_power_peak_W", "actuator_energy_J",
           "saturation_s", "trim_power_W")
_CACHE: dict[Any, Any] = {}


def overrides_of(params: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """``override.SECTION.KEY`` parameters as a controller-file overlay."""
    out: dict[str, dict[str, Any]] = {}
    for k, v in params.items():
        if k.startswith("override."):
            parts = k.split(".")
            if len(parts) != 3:
                raise ParameterError(f"case parameter {k!r}: write override.SECTION.KEY",
                                     parameter=k)
            out.setdefault(parts[1], {})[parts[2]] = v
    return out


def prepared(controller: str | None, overrides: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The plant, designs and trims of a controller file (kept per process)."""
    key = (controller, repr(sorted((s, sorted(d.items())) for s, d in overrides.items())))
    if key not in _CACHE:
        spec = load_spec(controller, overrides or None)
        plant = design_plant(spec)
        lqr = design_lqr(plant)
        h2 = design_h2(plant, check_h2syn=False)
        designs = {"lqr": lqr, "h2": h2, "hybrid": design_hybrid(plant, lqr, h2)}
        _CACHE.clear()  # one design point per process at a time (memory)
        _CACHE[key] = {"plant": plant, "designs": designs, "starts": cl.starts(plant)}
    return _CACHE[key]


def control_case(params: Mapping[str, Any]) -> dict[str, float]:
    """Run one configuration in one gust and return its metrics (module docstring)."""
    known = {"config", "amplitude", "controller", "duration", "gust_length"}
    unknown = [k for k in params if k not in known and not k.startswith("override.")]
    if unknown:
        raise ParameterError(f"unknown case parameter(s) {unknown}; known: "
                             f"{', '.join(sorted(known))} and override.SECTION.KEY",
                             parameter=unknown[0])
    cfg = str(params.get("config", ""))
    if cfg not in CONFIGURATIONS:
        raise ParameterError(f"config = {cfg!r}: choose one of {', '.join(CONFIGURATIONS)}",
                             parameter="config")
    amp = float(params.get("amplitude", 0.0))
    if not math.isfinite(amp):
        raise ParameterError("amplitude must be finite", parameter="amplitude")
    ctl = params.get("controller")
    ctl = str(Path(ctl).resolve()) if ctl else None
    pre = prepared(ctl, overrides_of(params))
    plant, start = pre["plant"], pre["starts"][cfg]
    design = pre["designs"].get(cfg)
    duration = float(params.get("duration", cl.DURATION))
    length = float(params.get("gust_length", cl.GUST_LENGTH))
    res, ctrl = cl.run(plant, start, design, amp, duration=duration, length_m=length)
    m = cl.measures(plant, start, res, ctrl)
    if "root_load_peak_Nm" not in m:
        raise RuntimeError(f"{cfg} at {amp} m/s: {m.get('status')}")
    out = {k: float(v) for k, v in m.items()
           if k in METRICS and isinstance(v, (int, float)) and v is not None}
    out["settled"] = 0.0 if m["settling_s"] is None else 1.0
    out["settling_s"] = float(m["settling_s"]) if m["settling_s"] is not None else \
        float(m["t_end_s"]) - cl.GUST_START
    out["ok"] = 1.0 if m["status"] == "ok" else 0.0
    return out
