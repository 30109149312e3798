"""The vehicle as a sweep case: one gust scenario, its metrics, its solver status.

``gust_case(params) -> metrics`` is what a study file names as its case
(``case = "featherbond.studies.vehicle_case:gust_case"``). Parameters (all optional):

==========================  ==========================================================
``feathers_per_wing``       N feathers per wing (0 = without GMS). Default 8.
``gust_kind``               ``one_minus_cosine`` (default), ``step``, ``ramp``, ``pulse``,
                            ``dryden``, ``von_karman``: any kind of
                            :func:`featherbond.gusts.make_gust`.
``gust_amplitude``          m/s (discrete gusts). Default 25.
``gust_length_m``           gust length of the 1-cosine gust, m. Default 1.0.
``gust_start``              s. Default 0.5.
``turbulence_intensity``    W20 in m/s, or light / moderate / severe (turbulence kinds).
``altitude_m``              for turbulence scales. Default 50 m.
``seed``                    turbulence seed. Default 0.
``side``                    ``both`` (default): the gust field covers the whole span;
                            ``r`` or ``l``: only that side of the vehicle (world y < 0 for
                            the right).
``front_angle_deg``         the front's sweep to the span (deg); > 0 reaches the right wing
                            first, < 0 the left. Default 0: both at once.
``t_end``                   s. Default 4.
``warm_up_s``               the steady flapping every case starts from. Default 16 s.
``gms``                     1 (default): the vents act; 0: held shut.
``flap_mass_per_area``      true: a flap's mass scales with its share of the fixed feather
                            area, ``flap_mass x 8 / N`` (the file's value is the paper's
                            flap at 8 per wing); coil and stack keep theirs. Default false.
``baseline``                also run the same gust with the vents shut and report
                            ``mitigation_pct``. Default true.
``section.name``            any vehicle-file value, e.g. ``feather.area_fraction``.
==========================  ==========================================================

Every case is the paper's vehicle (gravity balanced by the mean lift, one crankshaft)
flying in steady flapping when a world-frame gust field (:class:`~featherbond.gusts.
GustField`) arrives; its baseline is the same vehicle with its vents held shut.

Metrics: ``peak_z_m`` (the peak z deviation of the centre of mass from the undisturbed
flight, where it turns or settles, else the largest in the run: see ``z_peak_kind``:
1 turned, 0.5 settled, 0 still rising), ``peak_roll_rad``, ``peak_load_N`` (right wing),
``mitigation_pct`` (of peak z against the same gust, vents shut), ``load_mitigation_pct``,
``peak_coil_current_A``, ``coil_power_peak_W``, ``gms_energy_J`` (the electrical energy
the amplifiers deliver into the voice coils, the integral of ``max(v i, 0)``: energy the
coils give back is not credited), ``t_stop`` and ``solver_status`` (0 finished, -1 failed,
1 diverged). A run that does not finish raises, so the sweep records it as failed with the
solver's message.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..bondgraph import simulate
from ..bondgraph.errors import ParameterError, SimulationError
from ..gusts import GustField, make_gust
from ..gusts.base import Gust
from ..uav import Vehicle, VehicleParameters
from .paper import VehicleCache, turning_peak

__all__ = ["gust_case", "build_gust", "CASE_KEYS"]

CASE_KEYS = {"feathers_per_wing", "gust_kind", "gust_amplitude", "gust_length_m", "gust_start",
             "turbulence_intensity", "altitude_m", "seed", "side", "front_angle_deg", "t_end",
             "baseline", "n_out", "rtol", "warm_up_s", "gms", "flap_mass_per_area"}
_KIND = {"turned": 1.0, "settled": 0.5, "rising": 0.0}


@functools.lru_cache(maxsize=4)
def _cache() -> VehicleCache:
    return VehicleCache()


def _vehicle(per_wing: int, overrides: tuple[tuple[str, float], ...]) -> Vehicle:
    p = VehicleParameters.load()
    if overrides:
        p = p.override(dict(overrides))
    return _cache().get(p, per_wing)


def build_gust(params: Mapping[str, Any], airspeed: float, t_end: float) -> Gust:
    """The gust of a case (see the module table)."""
    kind = str(params.get("gust_kind", "one_minus_cosine"))
    start = float(params.get("gust_start", 0.5))
    amp = float(params.get("gust_amplitude", 25.0))
    if kind == "one_minus_cosine":
        spec: dict[str, Any] = {"kind": kind, "amplitude": amp, "airspeed": airspeed,
                                "length_m": float(params.get("gust_length_m", 1.0)),
                                "t_start": start, "hold": False}
    elif kind in ("step",):
        spec = {"kind": kind, "amplitude": amp, "t_start": start}
    elif kind == "ramp":
        spec = {"kind": kind, "amplitude": amp, "t_start": start,
                "rise_time": float(params.get("gust_length_m", 1.0)) / airspeed}
    elif kind == "pulse":
        spec = {"kind": kind, "amplitude": amp, "t_start": start,
                "duration": float(params.get("gust_length_m", 1.0)) / airspeed}
    elif kind in ("dryden", "von_karman"):
        spec = {"kind": kind, "component": "w", "airspeed": airspeed,
                "altitude_m": float(params.get("altitude_m", 50.0)),
                "intensity": params.get("turbulence_intensity", "moderate"),
                "duration": t_end + 1.0, "dt": 0.01, "seed": int(params.get("seed", 0))}
    else:
        spec = {"kind": kind}
    return make_gust(spec)


def _field(gust: Gust, params: Mapping[str, Any], speed: float) -> GustField:
    side = str(params.get("side", "both"))
    if side not in ("l", "r", "both"):
        raise ParameterError(f"side = {side!r} must be 'l', 'r' or 'both'", parameter="side")
    kw: dict[str, float] = {"sweep_deg": float(params.get("front_angle_deg", 0.0))}
    if side == "r":
        kw["y_max"] = 0.0
    elif side == "l":
        kw["y_min"] = 0.0
    return GustField(gust, speed=speed, **kw)


def _run(v: Vehicle, params: Mapping[str, Any], gms: float, gust: bool = True) -> Any:
    t_end = float(params.get("t_end", 4.0))
    model, x0 = _cache().steady(v, gms, float(params.get("warm_up_s", 16.0)))
    inputs: dict[str, Any] = {}
    if gust:
        speed = v.params["flight.speed"]
        inputs = v.field_inputs(_field(build_gust(params, speed, t_end), params, speed))
    return simulate(model, (0.0, t_end), x0=x0, inputs=inputs,
                    n_out=int(params.get("n_out", 801)), rtol=float(params.get("rtol", 1e-6)),
                    atol=v.atol(1e-9))


def _deviation(r: Any, ref: Any, name: str) -> tuple[float, float]:
    dev = np.asarray(r[name]) - np.interp(r.t, ref.t, np.asarray(ref[name]))
    tp = turning_peak(r.t, dev)
    val = tp["value"] if tp["value"] is not None else float(np.max(np.abs(dev)))
    return abs(float(val)), _KIND[tp["kind"]]


def gust_case(params: Mapping[str, Any]) -> dict[str, float]:
    """Run one gust scenario of the vehicle and return its metrics (see the module)."""
    overrides = {k: float(v) for k, v in params.items() if "." in k}
    unknown = [k for k in params if "." not in k and k not in CASE_KEYS]
    if unknown:
        raise ParameterError(f"unknown case parameter(s) {unknown}; known: "
                             f"{', '.join(sorted(CASE_KEYS))} and any vehicle 'section.name'",
                             parameter=unknown[0])
    per_wing = int(params.get("feathers_per_wing", 8))
    if bool(params.get("flap_mass_per_area", False)) and per_wing > 0:
        base = VehicleParameters.load()["feather.flap_mass"]
        overrides.setdefault("feather.flap_mass", base * 8.0 / per_wing)
    v = _vehicle(per_wing, tuple(sorted(overrides.items())))
    runs = {}
    own = float(params.get("gms", 1.0))
    if own not in (0.0, 1.0):
        raise ParameterError(f"gms = {own!r} must be 1 (vents act) or 0 (held shut)",
                             parameter="gms")
    baseline = bool(params.get("baseline", True)) and per_wing > 0 and own == 1.0
    for gms in ((own, 0.0) if baseline else (own,)):
        r, ref = _run(v, params, gms), _run(v, params, gms, gust=False)
        for x in (r, ref):
            if not x.success:
                raise SimulationError(f"{'' if gms else 'baseline, vents shut: '}{x.message} "
                                      f"(stopped at t = {x.t_stop:.4g} s)")
        runs[gms] = (r, ref)
    r, ref = runs[own]
    z, kind = _deviation(r, ref, "cm_z")
    roll, _ = _deviation(r, ref, "body.roll")
    out = {"peak_z_m": z, "z_peak_kind": kind, "peak_roll_rad": roll,
           "peak_load_N": float(np.max(np.abs(r["wing_r.load"]))),
           "t_stop": r.t_stop, "solver_status": float(r.status)}
    currents, powers, energy = [], [], 0.0
    for s in ("l", "r"):
        for f in v.feather_names(s):
            currents.append(float(np.max(np.abs(r[f"{f}.coil_current"]))))
            powers.append(float(np.max(r[f"{f}.coil_power"])))
            energy += float(np.trapezoid(np.maximum(r[f"{f}.coil_power"], 0.0), r.t))
    out["peak_coil_current_A"] = max(currents) if currents else 0.0
    out["coil_power_peak_W"] = max(powers) if powers else 0.0
    out["gms_energy_J"] = energy
    if per_wing == 0 and bool(params.get("baseline", True)):
        # no feathers: nothing to mitigate (the vehicle is its own baseline)
        out["mitigation_pct"] = out["load_mitigation_pct"] = 0.0
    if baseline:
        r0, ref0 = runs[0.0]
        z0, _ = _deviation(r0, ref0, "cm_z")
        l0 = float(np.max(np.abs(r0["wing_r.load"])))
        out["mitigation_pct"] = 100.0 * (1.0 - out["peak_z_m"] / z0) if z0 > 0 else 0.0
        out["load_mitigation_pct"] = 100.0 * (1.0 - out["peak_load_N"] / l0) if l0 > 0 else 0.0
    return out
