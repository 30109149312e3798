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
``side``                    ``r`` (default), ``l`` or ``both``: which wing(s) the gust hits.
``front_angle_deg``         > 0: a gust front sweeping the span obliquely (the feathers
                            and wings are hit in turn); 0 (default): all at once.
``t_end``                   s. Default 3.
``baseline``                also run the same gust without GMS and report
                            ``mitigation_pct``. Default true.
``section.name``            any vehicle-file value, e.g. ``feather.area_fraction``.
==========================  ==========================================================

Metrics: ``peak_z_m``, ``peak_roll_rad``, ``peak_load_N`` (right wing), ``mitigation_pct``
(of peak z against the same gust without GMS), ``load_mitigation_pct``,
``peak_coil_current_A``, ``gms_energy_J`` (the electrical energy the amplifiers deliver
into the voice coils, the integral of ``max(v i, 0)``: energy the coils give back is not
credited), ``t_stop`` and ``solver_status`` (0
finished, -1 failed, 1 diverged). A run that does not finish raises, so the sweep
records it as failed with the solver's message.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..bondgraph.errors import ParameterError, SimulationError
from ..gusts import make_gust
from ..gusts.base import Gust
from ..gusts.front import SpanwiseFront
from ..uav import Vehicle, VehicleParameters

__all__ = ["gust_case", "build_gust", "CASE_KEYS"]

CASE_KEYS = {"feathers_per_wing", "gust_kind", "gust_amplitude", "gust_length_m", "gust_start",
             "turbulence_intensity", "altitude_m", "seed", "side", "front_angle_deg", "t_end",
             "baseline", "n_out", "rtol"}


@functools.lru_cache(maxsize=16)
def _vehicle(per_wing: int, overrides: tuple[tuple[str, float], ...]) -> Vehicle:
    p = VehicleParameters.load()
    if overrides:
        p = p.override(dict(overrides))
    return Vehicle.build(p, feathers_per_wing=per_wing)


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


def _inputs(v: Vehicle, gust: Gust, params: Mapping[str, Any]) -> dict[str, Any]:
    side = str(params.get("side", "r"))
    sides = ("l", "r") if side == "both" else (side,)
    if any(s not in ("l", "r") for s in sides):
        raise ParameterError(f"side = {side!r} must be 'l', 'r' or 'both'", parameter="side")
    angle = float(params.get("front_angle_deg", 0.0))
    inputs: dict[str, Any] = {}
    half = v.params["wing.span"] / 2
    n = v.feathers_per_wing
    for s in sides:
        if angle > 0:
            # stations: the wing's aerodynamic centre and the feathers, evenly along span;
            # y from the right tip (-half) to the left tip (+half)
            sign = 1.0 if s == "l" else -1.0
            ys = [sign * half / 2] + [sign * half * (i - 0.5) / max(n, 1) for i in range(1, n + 1)]
            speed = v.params["flight.speed"] / np.tan(np.radians(angle))
            front = SpanwiseFront(gust, ys, speed=speed, origin_m=-half)
            inputs[f"wing_{s}.gust"] = front.at(0)
            for i in range(1, n + 1):
                inputs[f"wing_{s}.f{i}.gust"] = front.at(i)
        else:
            inputs.update(v.gust_inputs(gust, side=s))
    return inputs


def _run(v: Vehicle, params: Mapping[str, Any]) -> tuple[Any, float]:
    t_end = float(params.get("t_end", 3.0))
    gust = build_gust(params, v.params["flight.speed"], t_end)
    r = v.simulate(t_end, inputs=_inputs(v, gust, params), n_out=int(params.get("n_out", 601)),
                   rtol=float(params.get("rtol", 1e-6)))
    return r, t_end


def gust_case(params: Mapping[str, Any]) -> dict[str, float]:
    """Run one gust scenario of the vehicle and return its metrics (see the module)."""
    overrides = {k: float(v) for k, v in params.items() if "." in k}
    unknown = [k for k in params if "." not in k and k not in CASE_KEYS]
    if unknown:
        raise ParameterError(f"unknown case parameter(s) {unknown}; known: "
                             f"{', '.join(sorted(CASE_KEYS))} and any vehicle 'section.name'",
                             parameter=unknown[0])
    per_wing = int(params.get("feathers_per_wing", 8))
    key = tuple(sorted(overrides.items()))
    v = _vehicle(per_wing, key)
    r, _ = _run(v, params)
    if not r.success:
        raise SimulationError(f"{r.message} (stopped at t = {r.t_stop:.4g} s)")
    out = {"peak_z_m": float(np.max(np.abs(r["body.z"]))),
           "peak_roll_rad": float(np.max(np.abs(r["body.roll"]))),
           "peak_load_N": float(np.max(np.abs(r["wing_r.load"]))),
           "t_stop": r.t_stop, "solver_status": float(r.status)}
    currents, energy = [], 0.0
    for s in ("l", "r"):
        for f in v.feather_names(s):
            currents.append(float(np.max(np.abs(r[f"{f}.coil_current"]))))
            energy += float(np.trapezoid(np.maximum(r[f"{f}.coil_power"], 0.0), r.t))
    out["peak_coil_current_A"] = max(currents) if currents else 0.0
    out["gms_energy_J"] = energy
    if bool(params.get("baseline", True)):
        r0, _ = _run(_vehicle(0, key), params)
        if not r0.success:
            raise SimulationError(f"baseline without GMS: {r0.message}")
        z0 = float(np.max(np.abs(r0["body.z"])))
        l0 = float(np.max(np.abs(r0["wing_r.load"])))
        out["mitigation_pct"] = 100.0 * (1.0 - out["peak_z_m"] / z0) if z0 > 0 else 0.0
        out["load_mitigation_pct"] = 100.0 * (1.0 - out["peak_load_N"] / l0) if l0 > 0 else 0.0
    return out
