"""One flight case as data: trim and modes (glide) or the orbit (flap), and a gust
response with and without the GMS, gathered into the ``flight.json`` dictionary.

The gust: a world-frame 1-cosine field (:class:`~featherbond.gusts.GustField`) met from
the trimmed glide (or the orbit's start), sampled at every strip's world position. Each
response is taken against the undisturbed run from the same state with the same vents
(so a start that is not an exact equilibrium for active vents does not count as gust
response): ``deviation_z_m`` (peak |z - z_undisturbed| of the centre of mass),
``deviation_y_m``, ``roll_rad`` (peak |roll - roll_undisturbed|), ``load_factor_peak``
(peak aerodynamic z force over the weight) and ``root_moment_peak_Nm`` (peak |aerodynamic
hinge moment| of either wing). The mitigation of each is ``1 - with / without``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bondgraph import simulate
from ..bondgraph.errors import ParameterError
from ..gusts import GustField, OneMinusCosineGust
from .orbit import flapping_vehicle, periodic_orbit
from .trim import GLIDE_SPEED, flight_modes, glide_trim, lanchester_period
from .vehicle import FlyingVehicle

MODES = ("glide", "flap")


@dataclass(frozen=True)
class FlightCase:
    """What one ``featherbond fly`` run computes.

    Parameters
    ----------
    mode : {"glide", "flap"}
    feathers_per_wing, strips : int
    speed : float
        Glide speed or the orbit's mean forward speed (m/s).
    gust_amplitude, gust_length_m, gust_start_s, duration_s : float
        The 1-cosine gust (amplitude 0: no gust runs) and the response's duration.
    lag : str or None
        Jones' lag on every strip.
    """

    mode: str = "glide"
    feathers_per_wing: int = 8
    strips: int = 8
    speed: float = GLIDE_SPEED
    gust_amplitude: float = 2.0
    gust_length_m: float = 2.0
    gust_start_s: float = 0.5
    duration_s: float = 3.0
    lag: str | None = "wagner"

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ParameterError(f"mode = {self.mode!r}: choose glide or flap", parameter="mode")
        for name in ("speed", "gust_length_m", "duration_s"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise ParameterError(f"{name} = {v!r} must be positive", parameter=name)
        if not math.isfinite(self.gust_amplitude):
            raise ParameterError("gust_amplitude must be finite", parameter="gust_amplitude")


def _peaks(fv: FlyingVehicle, r: Any, base: Any) -> dict[str, float]:
    return {
        "deviation_z_m": float(np.max(np.abs(r["cm_z"] - base["cm_z"]))),
        "deviation_y_m": float(np.max(np.abs(r["cm_y"] - base["cm_y"]))),
        "roll_rad": float(np.max(np.abs(r["body.roll"] - base["body.roll"]))),
        "load_factor_peak": float(np.max(np.abs(r["load_factor"]))),
        "root_moment_peak_Nm": float(max(np.max(np.abs(r["root_moment_l"])),
                                         np.max(np.abs(r["root_moment_r"])))),
    }


def gust_response(fv: FlyingVehicle, x0: np.ndarray, u: dict[str, float],
                  case: FlightCase, series: dict[str, Any] | None = None) -> dict[str, Any]:
    """Peaks of the gust response with the vents acting and held shut, and the GMS
    mitigation of each (see the module docstring)."""
    gust = OneMinusCosineGust(case.gust_amplitude, case.gust_length_m, case.speed,
                              t_start=case.gust_start_s, hold=False)
    field = GustField(gust, speed=case.speed)
    inputs: dict[str, Any] = {**fv.field_inputs(field), **u}
    out: dict[str, Any] = {}
    for tag, gms in (("with_gms", 1.0), ("without_gms", 0.0)):
        m = fv.model.with_params({k: gms for k in fv.model.params if k.endswith(".gms")})
        kw: dict[str, Any] = {"n_out": 601, "rtol": 1e-7, "atol": fv.atol(1e-9)}
        base = simulate(m, (0.0, case.duration_s), x0=x0, inputs=u, **kw)
        r = simulate(m, (0.0, case.duration_s), x0=x0, inputs=inputs, **kw)
        if not (base.success and r.success):
            out[tag] = {"status": f"failed: {r.message or base.message}"}
            continue
        out[tag] = {"status": "ok", **_peaks(fv, r, base)}
        if series is not None:
            series["gust_t"] = r.t
            series[f"dz_{tag}"] = r["cm_z"] - base["cm_z"]
            series[f"load_factor_{tag}"] = r["load_factor"]
    if out["with_gms"].get("status") == "ok" and out["without_gms"].get("status") == "ok":
        out["mitigation"] = {k: (1.0 - out["with_gms"][k] / out["without_gms"][k]
                                 if out["without_gms"][k] > 1e-9 else None)
                             for k in out["with_gms"] if k != "status"}
    return out


def run_case(case: FlightCase, series: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``flight.json`` dictionary of one case; ``series`` (a dict), when given,
    receives the time series a report plots (the orbit's forward velocity, the gust
    responses)."""
    data: dict[str, Any] = {"case": {k: getattr(case, k) for k in case.__dataclass_fields__}}
    if case.mode == "glide":
        fv = FlyingVehicle.build(feathers_per_wing=case.feathers_per_wing, strips=case.strips,
                                 lag=case.lag)
        trim = glide_trim(fv, case.speed)
        data["trim"] = trim.as_dict()
        modes = flight_modes(fv, trim) if trim.converged else []
        data["modes"] = [m.as_dict() for m in modes]
        ph = next((m for m in modes if m.name == "phugoid"), None)
        data["phugoid_lanchester_ratio"] = (ph.period_s / lanchester_period(trim.speed_m_s)
                                            if ph is not None and ph.period_s else None)
        data["floquet_multipliers"] = None
        data["floquet_max_abs"] = None
        x0, u = trim.x, {"tail.elevator": trim.elevator_rad, "motor_l.V": 0.0,
                         "motor_r.V": 0.0}
        ok = trim.converged
    else:
        fv = flapping_vehicle(strips=case.strips, feathers_per_wing=case.feathers_per_wing,
                              lag=case.lag)
        orb = periodic_orbit(fv, case.speed)
        data["trim"] = None
        data["modes"] = []
        data["phugoid_lanchester_ratio"] = None
        d = orb.as_dict()
        data["orbit"] = {k: v for k, v in d.items()
                         if k not in ("floquet_multipliers", "floquet_max_abs")}
        data["floquet_multipliers"] = d["floquet_multipliers"]
        data["floquet_max_abs"] = d["floquet_max_abs"]
        x0, u = orb.x0, {"tail.elevator": orb.elevator_rad, "motor_l.V": orb.voltage_V,
                         "motor_r.V": orb.voltage_V}
        ok = orb.converged
        if series is not None:
            series["orbit_t"], series["orbit_u"] = orb.t, orb.forward_velocity
    if case.gust_amplitude != 0 and ok:
        data["gust"] = gust_response(fv, x0, u, case, series)
    else:
        data["gust"] = None if case.gust_amplitude == 0 else {
            "status": "not run: no trim or orbit to start from"}
    return data
