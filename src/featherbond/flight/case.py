"""One flight case as data: trim and modes (glide) or the orbit (flap), and a gust
response with and without the GMS, gathered into the ``flight.json`` dictionary.

The gust is a world-frame field (:class:`~featherbond.gusts.GustField`: the vertical wind
of the world, frozen in the air) of one of four kinds (``gust_kind``):

``one_minus_cosine``
    The full 1-cosine (returns to zero), ``gust_amplitude`` m/s, ``gust_length_m`` onset
    to peak; its front is swept by ``sweep_deg`` (default 0: both wings at once).
``front``
    A gust front: the wind rises as the 1-cosine's onset over ``gust_length_m`` and then
    holds at ``gust_amplitude`` (the vehicle flies into a region of rising air), its line
    swept by ``sweep_deg`` (default 45 deg: the right wing, world ``y < 0``, meets it
    first). Its z deviation keeps growing as the vehicle rises with the air.
``dryden``, ``von_karman``
    MIL-F-8785C low-altitude turbulence (vertical component) at ``altitude_m`` of
    ``turbulence_intensity`` (light, moderate, severe or W20 in m/s), frozen in the air,
    from ``gust_start_s`` on. One seed is one sample of a random process: ``seeds`` runs
    that many (``seed``, ``seed + 1``, ...) and reports their mean, spread and each one.

``gust_side`` bounds any of them spanwise (``"r"``: world ``y < 0``, the paper's one-wing
gust; ``"l"``; ``"both"``). A symmetric field rolls nothing; a swept front or a one-sided
gust rolls the vehicle.

The field is met from the trimmed glide (or the orbit's start), sampled at every strip's
and feather station's world position. Each response is taken against the undisturbed run
from the same state with the same vents (so a start that is not an exact equilibrium for
active vents does not count as gust response): ``deviation_z_m`` (peak |z -
z_undisturbed| of the centre of mass), ``deviation_y_m``, ``roll_rad`` (peak |roll -
roll_undisturbed|), ``load_factor_peak`` (peak |aerodynamic z force| over the weight),
``load_factor_increment_peak`` (peak |n - n_undisturbed|) and ``root_moment_peak_Nm``
(peak |aerodynamic hinge moment| of either wing). The mitigation of each is ``1 - with /
without``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bondgraph import simulate
from ..bondgraph.errors import ParameterError
from ..gusts import GustField, make_gust
from ..gusts.base import Gust
from .orbit import flapping_vehicle, periodic_orbit
from .trim import GLIDE_SPEED, flight_modes, glide_trim, lanchester_period
from .vehicle import FlyingVehicle

MODES = ("glide", "flap")
#: the gust kinds a flight case runs (see the module docstring)
GUST_KINDS = ("one_minus_cosine", "front", "dryden", "von_karman")
#: the kinds that are samples of a random process (seeded)
STOCHASTIC = ("dryden", "von_karman")
GUST_SIDES = ("both", "l", "r")
#: where flapping flight starts: the vehicle's own orbit, or the featherless orbit flown on
FLAP_STARTS = ("orbit", "featherless_orbit")
#: the peaks of one gust response, in the order the report shows them
PEAK_KEYS = ("deviation_z_m", "deviation_y_m", "roll_rad", "load_factor_peak",
             "load_factor_increment_peak", "root_moment_peak_Nm")


@dataclass(frozen=True)
class FlightCase:
    """What one ``featherbond fly`` run (or one flight sweep case) computes.

    Parameters
    ----------
    mode : {"glide", "flap"}
    feathers_per_wing, strips : int
    speed : float
        Glide speed or the orbit's mean forward speed (m/s).
    gust_kind : {"one_minus_cosine", "front", "dryden", "von_karman"}
        The gust field (see the module docstring).
    gust_amplitude : float
        Peak (1-cosine) or held (front) vertical wind, m/s; 0 (any kind): no gust runs.
    gust_length_m : float
        Onset to peak of the 1-cosine and of the front's rise, m.
    sweep_deg : float or None
        Angle of the gust's front to the span (world y), deg, in (-90, 90); > 0: the right
        wing (world y < 0) first. None: 45 for ``front``, 0 otherwise.
    gust_side : {"both", "l", "r"}
        Spanwise extent of the field: all of it, or world y > 0 (left) or y < 0 (right).
    turbulence_intensity : str or float
        ``light``, ``moderate``, ``severe`` or W20 in m/s (turbulence kinds).
    altitude_m : float
        Altitude of the turbulence's scales (0 < h <= 304.8 m).
    seed, seeds : int
        The first turbulence seed and how many seeds run (one seed is one sample).
    gust_start_s, duration_s : float
        When the gust reaches the vehicle's nose (s) and the response's duration (s).
    lag : str or None
        Jones' lag on every strip.
    flap_start : {"orbit", "featherless_orbit"}
        Flapping only. ``"orbit"``: the gust meets the vehicle on its own periodic orbit.
        ``"featherless_orbit"`` (for a vehicle with feathers, whose orbit is not found yet):
        the orbit of the same vehicle without feathers, its state carried over (the
        feathers at rest) and flown ``warm_up_periods`` periods with the vents shut; the
        gust meets that flapping flight, which is not periodic (each response is measured
        against the undisturbed run from the same state).
    warm_up_periods : int
        Flapping periods flown from the featherless orbit before the gust (>= 1).

    Raises
    ------
    ParameterError
        Naming the parameter, for an unknown mode, kind or side, a non-positive speed,
        length, duration or seed count, a non-finite amplitude, a sweep outside (-90, 90)
        or a negative seed.
    """

    mode: str = "glide"
    feathers_per_wing: int = 8
    strips: int = 8
    speed: float = GLIDE_SPEED
    gust_kind: str = "one_minus_cosine"
    gust_amplitude: float = 2.0
    gust_length_m: float = 2.0
    sweep_deg: float | None = None
    gust_side: str = "both"
    turbulence_intensity: str | float = "moderate"
    altitude_m: float = 50.0
    seed: int = 0
    seeds: int = 1
    gust_start_s: float = 0.5
    duration_s: float = 3.0
    lag: str | None = "wagner"
    flap_start: str = "orbit"
    warm_up_periods: int = 2

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ParameterError(f"mode = {self.mode!r}: choose glide or flap", parameter="mode")
        if self.gust_kind not in GUST_KINDS:
            raise ParameterError(f"gust_kind = {self.gust_kind!r}: choose one of "
                                 f"{', '.join(GUST_KINDS)}", parameter="gust_kind")
        if self.gust_side not in GUST_SIDES:
            raise ParameterError(f"gust_side = {self.gust_side!r}: choose one of "
                                 f"{', '.join(GUST_SIDES)}", parameter="gust_side")
        for name in ("speed", "gust_length_m", "duration_s", "altitude_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                raise ParameterError(f"{name} = {v!r} must be positive", parameter=name)
        for name in ("gust_amplitude", "gust_start_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"{name} = {v!r} must be a finite number", parameter=name)
        if self.gust_start_s < 0:
            raise ParameterError(f"gust_start_s = {self.gust_start_s!r} must be >= 0",
                                 parameter="gust_start_s")
        if self.sweep_deg is not None and not (isinstance(self.sweep_deg, (int, float))
                                               and abs(self.sweep_deg) < 90.0):
            raise ParameterError(f"sweep_deg = {self.sweep_deg!r} must lie within (-90, 90)",
                                 parameter="sweep_deg")
        if self.flap_start not in FLAP_STARTS:
            raise ParameterError(f"flap_start = {self.flap_start!r}: choose one of "
                                 f"{', '.join(FLAP_STARTS)}", parameter="flap_start")
        for name, low in (("seed", 0), ("seeds", 1), ("warm_up_periods", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise ParameterError(f"{name} = {v!r} must be a whole number >= {low}",
                                     parameter=name)
        if self.gust_on:
            self.field(self.seed)  # a bad intensity or altitude is named before any trim

    @property
    def sweep(self) -> float:
        """The front's sweep (deg) the case runs: ``sweep_deg``, or its kind's default."""
        if self.sweep_deg is not None:
            return float(self.sweep_deg)
        return 45.0 if self.gust_kind == "front" else 0.0

    @property
    def stochastic(self) -> bool:
        """Whether the gust is a sample of a random process (turbulence)."""
        return self.gust_kind in STOCHASTIC

    @property
    def gust_on(self) -> bool:
        """Whether a gust runs (``gust_amplitude != 0``)."""
        return self.gust_amplitude != 0

    def run_seeds(self) -> list[int | None]:
        """The seeds the gust runs with (``[None]`` for a discrete gust)."""
        return [self.seed + k for k in range(self.seeds)] if self.stochastic else [None]

    def gust(self, seed: int | None = None) -> Gust:
        """The gust profile a point flying at ``speed`` from x = 0 meets (the field's
        pattern along x), for one seed of a turbulence kind."""
        if self.gust_kind == "one_minus_cosine":
            return make_gust({"kind": "one_minus_cosine", "amplitude": self.gust_amplitude,
                              "length_m": self.gust_length_m, "airspeed": self.speed,
                              "t_start": self.gust_start_s, "hold": False})
        if self.gust_kind == "front":
            return make_gust({"kind": "one_minus_cosine", "amplitude": self.gust_amplitude,
                              "length_m": self.gust_length_m, "airspeed": self.speed,
                              "t_start": self.gust_start_s, "hold": True})
        return make_gust({"kind": self.gust_kind, "component": "w", "airspeed": self.speed,
                          "altitude_m": self.altitude_m,
                          "intensity": self.turbulence_intensity,
                          "duration": self.duration_s + 1.0, "dt": 0.01,
                          "seed": int(self.seed if seed is None else seed),
                          "t_start": self.gust_start_s})

    def field(self, seed: int | None = None) -> GustField:
        """The world-frame field of the gust (swept by :attr:`sweep`, bounded by
        ``gust_side``)."""
        kw: dict[str, float] = {"sweep_deg": self.sweep}
        if self.gust_side == "r":
            kw["y_max"] = 0.0
        elif self.gust_side == "l":
            kw["y_min"] = 0.0
        return GustField(self.gust(seed), speed=self.speed, **kw)

    def describe_gust(self) -> str:
        """One line naming the gust field (for reports and logs)."""
        where = "" if self.gust_side == "both" else f", {self.gust_side} side only"
        if self.stochastic:
            seeds = self.run_seeds()
            return (f"{self.gust_kind} turbulence, {self.turbulence_intensity} at "
                    f"{self.altitude_m:g} m, sweep {self.sweep:g} deg{where}, seed"
                    f"{'s' if len(seeds) > 1 else ''} {', '.join(str(s) for s in seeds)}")
        shape = "1-cosine" if self.gust_kind == "one_minus_cosine" else "front"
        return (f"{shape} {self.gust_amplitude:g} m/s over {self.gust_length_m:g} m, sweep "
                f"{self.sweep:g} deg{where}")


def _peaks(r: Any, base: Any) -> dict[str, float]:
    return {
        "deviation_z_m": float(np.max(np.abs(r["cm_z"] - base["cm_z"]))),
        "deviation_y_m": float(np.max(np.abs(r["cm_y"] - base["cm_y"]))),
        "roll_rad": float(np.max(np.abs(r["body.roll"] - base["body.roll"]))),
        "load_factor_peak": float(np.max(np.abs(r["load_factor"]))),
        "load_factor_increment_peak": float(np.max(np.abs(r["load_factor"]
                                                          - base["load_factor"]))),
        "root_moment_peak_Nm": float(max(np.max(np.abs(r["root_moment_l"])),
                                         np.max(np.abs(r["root_moment_r"])))),
    }


def _mitigation(with_: dict[str, Any], without: dict[str, Any]) -> dict[str, float | None]:
    return {k: (1.0 - with_[k] / without[k] if without[k] > 1e-9 else None)
            for k in PEAK_KEYS}


def _one_response(fv: FlyingVehicle, x0: np.ndarray, u: dict[str, float], case: FlightCase,
                  seed: int | None, series: dict[str, Any] | None) -> dict[str, Any]:
    inputs: dict[str, Any] = {**fv.field_inputs(case.field(seed)), **u}
    out: dict[str, Any] = {}
    for tag, gms in (("with_gms", 1.0), ("without_gms", 0.0)):
        m = fv.model.with_params({k: gms for k in fv.model.params if k.endswith(".gms")})
        kw: dict[str, Any] = {"n_out": 601, "rtol": 1e-7, "atol": fv.atol(1e-9)}
        base = simulate(m, (0.0, case.duration_s), x0=x0, inputs=u, **kw)
        r = simulate(m, (0.0, case.duration_s), x0=x0, inputs=inputs, **kw)
        if not (base.success and r.success):
            which = "undisturbed run" if not base.success else "gust run"
            stop = (base if not base.success else r).t_stop
            out[tag] = {"status": f"failed: {which}: {r.message or base.message} (stopped "
                                  f"at t = {stop:.4g} s)"}
            continue
        out[tag] = {"status": "ok", **_peaks(r, base)}
        if series is not None:
            series["gust_t"] = r.t
            series[f"dz_{tag}"] = r["cm_z"] - base["cm_z"]
            series[f"roll_{tag}"] = r["body.roll"] - base["body.roll"]
            series[f"load_factor_{tag}"] = r["load_factor"]
    if out["with_gms"]["status"] == "ok" and out["without_gms"]["status"] == "ok":
        out["mitigation"] = _mitigation(out["with_gms"], out["without_gms"])
    return out


def gust_response(fv: FlyingVehicle, x0: np.ndarray, u: dict[str, float],
                  case: FlightCase, series: dict[str, Any] | None = None) -> dict[str, Any]:
    """Peaks of the gust response with the vents acting and held shut, and the GMS
    mitigation of each (see the module docstring).

    Parameters
    ----------
    fv : FlyingVehicle
    x0 : numpy.ndarray
        The start (the trim or the orbit's start).
    u : dict
        The constant inputs of the undisturbed flight (elevator, motor voltages).
    case : FlightCase
        The gust (kind, amplitude, sweep, side, seeds) and the duration.
    series : dict, optional
        Receives the time series of the first seed (``gust_t``, ``dz_*``, ``roll_*``,
        ``load_factor_*`` for ``with_gms`` and ``without_gms``).

    Returns
    -------
    dict
        ``field`` (a description), ``with_gms`` and ``without_gms`` ({status, peaks}),
        ``mitigation`` (when both ran). For turbulence also ``statistic`` (how the peaks
        are formed: the mean over the seeds), ``seeds``, ``samples`` (each seed's
        result) and ``spread`` (the standard deviation of each peak over the seeds, None
        for one seed). A failed run keeps its status (``"failed: ..."``) and no peaks.
    """
    seeds = case.run_seeds()
    samples = [_one_response(fv, x0, u, case, s, series if i == 0 else None)
               for i, s in enumerate(seeds)]
    head: dict[str, Any] = {"field": case.describe_gust(), "kind": case.gust_kind,
                            "sweep_deg": case.sweep, "side": case.gust_side}
    if not case.stochastic:
        return {**head, **samples[0]}
    out: dict[str, Any] = {**head, "seeds": seeds, "samples": samples}
    ok = [s for s in samples if "mitigation" in s]
    n = len(seeds)
    if len(ok) < n:
        bad = next(s for s in samples if "mitigation" not in s)
        for tag in ("with_gms", "without_gms"):
            out[tag] = bad[tag] if bad[tag]["status"] != "ok" else {
                "status": f"failed: {n - len(ok)} of {n} seeds did not run"}
        out["statistic"] = f"not formed: {n - len(ok)} of {n} seeds failed"
        return out
    out["statistic"] = (f"mean over {n} seeds" if n > 1 else
                        "one seed: one sample of the turbulence, not a statistic")
    spread: dict[str, dict[str, float | None]] = {}
    for tag in ("with_gms", "without_gms"):
        out[tag] = {"status": "ok", **{k: float(np.mean([s[tag][k] for s in ok]))
                                      for k in PEAK_KEYS}}
        spread[tag] = {k: (float(np.std([s[tag][k] for s in ok], ddof=1)) if n > 1 else None)
                       for k in PEAK_KEYS}
    out["spread"] = spread
    out["mitigation"] = _mitigation(out["with_gms"], out["without_gms"])
    return out


def _carry_over(bare: FlyingVehicle, fv: FlyingVehicle, x_bare: np.ndarray,
                u: dict[str, float], t_warm: float) -> tuple[np.ndarray, str]:
    """The featherless orbit's state on the feathered vehicle (states by name, the others
    at their initial values), flown ``t_warm`` seconds with the vents shut, its position
    put back at the start's."""
    names = bare.system.states
    x = np.array(fv.system.x0, dtype=float)
    for i, s in enumerate(fv.system.states):
        if s in names:
            x[i] = x_bare[names.index(s)]
    m = fv.model.with_params({k: 0.0 for k in fv.model.params if k.endswith(".gms")})
    r = simulate(m, (0.0, t_warm), x0=x, inputs=u, n_out=3, rtol=1e-7, atol=fv.atol(1e-9))
    if not r.success:
        return x, f"failed: {r.message} (stopped at t = {r.t_stop:.4g} s)"
    x = np.asarray(r.x[:, -1], dtype=float).copy()
    # back to the world origin (exact: still air is the same everywhere), so the gust
    # field meets the vehicle where and when it meets the trim or the orbit's start
    for s in ("x_body.xn", "x_body.yn", "x_body.zn"):
        x[fv.system.states.index(s)] = fv.system.x0[fv.system.states.index(s)]
    return x, "ok"


def build_vehicle(case: FlightCase) -> FlyingVehicle:
    """The derived and compiled vehicle a case flies (gliding, or flapping with the
    orbit's gear).

    Parameters
    ----------
    case : FlightCase

    Returns
    -------
    FlyingVehicle
    """
    if case.mode == "glide":
        return FlyingVehicle.build(feathers_per_wing=case.feathers_per_wing,
                                   strips=case.strips, lag=case.lag)
    return flapping_vehicle(strips=case.strips, feathers_per_wing=case.feathers_per_wing,
                            lag=case.lag)


def run_case(case: FlightCase, series: dict[str, Any] | None = None,
             vehicle: FlyingVehicle | None = None) -> dict[str, Any]:
    """The ``flight.json`` dictionary of one case.

    Parameters
    ----------
    case : FlightCase
    series : dict, optional
        Receives the time series a report plots (the orbit's forward velocity, the gust
        responses).
    vehicle : FlyingVehicle, optional
        The case's vehicle, built already (:func:`build_vehicle`; a sweep reuses one for
        the cases that differ only in the gust or the speed).

    Raises
    ------
    ParameterError
        When ``vehicle`` is not the case's (mode, feathers, strips or lag differ).

    Returns
    -------
    dict
        ``case``, ``trim``, ``modes``, ``phugoid_lanchester_ratio``, ``orbit`` (flapping),
        ``floquet_multipliers``, ``floquet_max_abs`` and ``gust`` (None without a gust;
        ``{"status": "not run: ..."}`` when there is no trim or orbit to start from).
    """
    data: dict[str, Any] = {"case": {**{k: getattr(case, k) for k in case.__dataclass_fields__},
                                     "sweep_deg": case.sweep}}
    if vehicle is not None:
        got = (vehicle.mode, vehicle.feathers_per_wing, vehicle.strips, vehicle.lag)
        want = (case.mode, case.feathers_per_wing, case.strips, case.lag)
        if got != want:
            raise ParameterError(f"vehicle is built for (mode, feathers, strips, lag) = {got}, "
                                 f"the case wants {want}", parameter="vehicle")
    fv = vehicle or build_vehicle(case)
    if case.mode == "glide":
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
        carried = case.flap_start == "featherless_orbit" and case.feathers_per_wing > 0
        bare = (flapping_vehicle(strips=case.strips, feathers_per_wing=0, lag=case.lag)
                if carried else fv)
        orb = periodic_orbit(bare, case.speed)
        data["trim"] = None
        data["modes"] = []
        data["phugoid_lanchester_ratio"] = None
        d = orb.as_dict()
        data["orbit"] = {**{k: v for k, v in d.items()
                            if k not in ("floquet_multipliers", "floquet_max_abs")},
                         "feathers_per_wing": bare.feathers_per_wing}
        data["floquet_multipliers"] = d["floquet_multipliers"]
        data["floquet_max_abs"] = d["floquet_max_abs"]
        x0, u = orb.x0, {"tail.elevator": orb.elevator_rad, "motor_l.V": orb.voltage_V,
                         "motor_r.V": orb.voltage_V}
        ok = orb.converged
        if series is not None:
            series["orbit_t"], series["orbit_u"] = orb.t, orb.forward_velocity
        if carried:
            start = {"kind": "featherless_orbit", "periods": case.warm_up_periods,
                     "note": "the orbit of the vehicle without feathers, its state carried "
                             "over (the feathers at rest) and flown with the vents shut: "
                             "flapping flight, not a periodic orbit of this vehicle"}
            if ok:
                x0, start["status"] = _carry_over(bare, fv, orb.x0, u,
                                                  case.warm_up_periods * orb.period_s)
                ok = start["status"] == "ok"
            else:
                start["status"] = f"not run: the featherless orbit is {orb.status}"
            data["flap_start"] = start
    if case.gust_on and ok:
        data["gust"] = gust_response(fv, x0, u, case, series)
    else:
        data["gust"] = None if not case.gust_on else {
            "status": "not run: no trim or orbit to start from",
            "field": case.describe_gust()}
    return data
