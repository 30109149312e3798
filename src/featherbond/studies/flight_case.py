"""Flight cases in sweeps: one :class:`~featherbond.flight.case.FlightCase` per sweep case.

``flight_case(params) -> metrics`` is what a study file names as its case
(``case = "featherbond.studies.flight_case:flight_case"``). The parameters are the fields
of :class:`~featherbond.flight.case.FlightCase`, all optional (its defaults), with
``lag = "none"`` for no lag:

==========================  ==========================================================
``mode``                    ``glide`` (default: the gliding trim) or ``flap`` (the
                            periodic orbit)
``feathers_per_wing``       N feathers per wing. Default 8.
``strips``                  M strips per wing. Default 8.
``speed``                   glide speed or the orbit's mean speed, m/s. Default 8.
``gust_kind``               ``one_minus_cosine`` (default), ``front``, ``dryden``,
                            ``von_karman``
``gust_amplitude``          m/s (0: no gust). Default 2.
``gust_length_m``           onset to peak, m. Default 2.
``sweep_deg``               the front's angle to the span, deg (default 45 for a front,
                            0 otherwise)
``gust_side``               ``both`` (default), ``l`` or ``r``
``turbulence_intensity``    light, moderate (default), severe or W20 in m/s
``altitude_m``              turbulence scales, m. Default 50.
``seed``, ``seeds``         the first seed and how many seeds (their mean is reported)
``gust_start_s``            s. Default 0.5.
``duration_s``              the response's duration, s. Default 3.
``lag``                     ``wagner`` (default), ``kuessner`` or ``none``
``flap_start``              flapping: ``orbit`` (default) or ``featherless_orbit``
``warm_up_periods``         periods flown from the featherless orbit. Default 2.
==========================  ==========================================================

Metrics: the trim's (or orbit's) ``residual``, ``gamma_rad`` and ``elevator_rad``;
``floquet_max_abs`` (flapping; NaN gliding); each peak of the gust response with the GMS
under its flight.json name (``deviation_z_m``, ``deviation_y_m``, ``roll_rad``,
``load_factor_peak``, ``load_factor_increment_peak``, ``root_moment_peak_Nm``), the same
with the vents shut (``..._no_gms``) and the mitigation of each in per cent
(``..._mitigation_pct``; 0 without feathers, NaN where the peak without GMS is zero);
``mitigation_pct`` (of the z deviation) and ``load_mitigation_pct`` (of the peak load
factor increment) are the names the sweep report's best-feathers analysis reads.

A trim or orbit that does not converge, or a gust run that fails, raises
:class:`~featherbond.bondgraph.errors.SimulationError` with its status and residual, so
the sweep records the case as failed with that message (never a silent number).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import fields
from typing import Any

from ..bondgraph.errors import ParameterError, SimulationError
from ..flight.case import PEAK_KEYS, FlightCase, build_vehicle, run_case
from ..flight.vehicle import FlyingVehicle

__all__ = ["flight_case", "flight_case_from", "CASE_KEYS"]

#: the parameters a flight sweep case accepts (FlightCase's fields)
CASE_KEYS = frozenset(f.name for f in fields(FlightCase))


def flight_case_from(params: Mapping[str, Any]) -> FlightCase:
    """The :class:`~featherbond.flight.case.FlightCase` of a sweep case's parameters.

    Parameters
    ----------
    params : mapping
        Sweep parameters (see the module table); ``lag = "none"`` means no lag.

    Returns
    -------
    FlightCase

    Raises
    ------
    ParameterError
        For an unknown parameter (named, with the known ones) or a bad value.
    """
    unknown = sorted(k for k in params if k not in CASE_KEYS)
    if unknown:
        raise ParameterError(f"unknown flight case parameter(s) {unknown}; known: "
                             f"{', '.join(sorted(CASE_KEYS))}", parameter=unknown[0])
    kw = dict(params)
    if kw.get("lag") == "none":
        kw["lag"] = None
    for k in ("feathers_per_wing", "strips", "seed", "seeds"):
        if k in kw and isinstance(kw[k], float) and kw[k].is_integer():
            kw[k] = int(kw[k])
    return FlightCase(**kw)


@functools.lru_cache(maxsize=4)
def _vehicle(mode: str, feathers_per_wing: int, strips: int,
             lag: str | None) -> FlyingVehicle:
    return build_vehicle(FlightCase(mode=mode, feathers_per_wing=feathers_per_wing,
                                    strips=strips, lag=lag, gust_amplitude=0.0))


def _pct(x: float | None) -> float:
    return math.nan if x is None else 100.0 * x


def flight_case(params: Mapping[str, Any]) -> dict[str, float]:
    """Run one flight case and return its metrics (see the module docstring).

    Parameters
    ----------
    params : mapping
        The case's parameters (see the module table).

    Returns
    -------
    dict of str to float

    Raises
    ------
    ParameterError
        For an unknown parameter or a bad value.
    SimulationError
        When the trim or orbit does not converge, or a gust run fails (with its status).
    """
    case = flight_case_from(params)
    fv = _vehicle(case.mode, case.feathers_per_wing, case.strips, case.lag)
    data = run_case(case, vehicle=fv)
    start = data["trim"] if case.mode == "glide" else data["orbit"]
    what = "trim" if case.mode == "glide" else "orbit"
    if start["status"] != "converged":
        raise SimulationError(f"{what} {start['status']}: residual {start['residual']:.3g} "
                              f"(speed {case.speed:g} m/s)")
    start_run = data.get("flap_start")
    if start_run is not None and start_run["status"] != "ok":
        raise SimulationError(f"flapping start {start_run['status']}")
    out: dict[str, float] = {
        "residual": float(start["residual"]),
        "gamma_rad": float(start["gamma_rad"]) if what == "trim" else math.nan,
        "elevator_rad": float(start["elevator_rad"]),
        "floquet_max_abs": (float(data["floquet_max_abs"])
                            if data.get("floquet_max_abs") is not None else math.nan),
    }
    gust = data["gust"]
    if gust is None:
        return out
    for tag in ("with_gms", "without_gms"):
        if gust[tag]["status"] != "ok":
            raise SimulationError(f"gust run {tag}: {gust[tag]['status']}")
    mit = gust["mitigation"]
    for k in PEAK_KEYS:
        out[k] = gust["with_gms"][k]
        out[f"{k}_no_gms"] = gust["without_gms"][k]
        out[f"{k}_mitigation_pct"] = 0.0 if case.feathers_per_wing == 0 else _pct(mit[k])
    out["mitigation_pct"] = out["deviation_z_m_mitigation_pct"]
    out["load_mitigation_pct"] = out["load_factor_increment_peak_mitigation_pct"]
    return out
