"""The paper's scenarios and headline numbers (Abbasi, Mahmood & Khaliq 2021, Section 4).

Everything the reproduction assumes is one :class:`PaperSetup`; :func:`run_paper` runs
every scenario of the paper's Figs. 12-17 on the vehicle of :mod:`featherbond.uav`, the
linearizations, and (optionally) the one-at-a-time sensitivity of the headline numbers to
each assumed value. No plotting here: :mod:`featherbond.report` draws and writes.

Every scenario starts from the same steady, symmetric flapping (:meth:`Vehicle.steady_flapping`)
of the same vehicle (8 feathers per wing); "without GMS" is that vehicle with its vents
held shut (``gms = 0``), so the two differ only in the mitigation. A gust is a world-frame
field (:class:`~featherbond.gusts.GustField`) sampled where each wing and feather is.
Displacements and roll are **deviations from the same configuration's undisturbed flight**
(``free_gms``, ``free_no_gms``), and a peak is a peak only where the curve turns.

Scenarios
---------
``free_gms``      undisturbed flight with the GMS (Fig. 13, flapping frequency, wing rate)
``free_no_gms``   undisturbed flight, vents shut (the reference of the no-GMS runs)
``gust_gms``      the gust on the right side of the vehicle, with the GMS (Figs. 13-16)
``gust_no_gms``   the same gust, vents shut (Figs. 14-16)
``fig12``         gusts 35, 25, 15 m/s at feathers 1, 2, 3 of the right wing only (Fig. 12)
``heave_gms``     the gust over the whole span (pure heave), with the GMS
``heave_no_gms``  the same, vents shut

The gust's length is not in the paper: it is the ONE calibrated quantity, found so that
the peak z deviation without GMS under the vertical gust over the whole span (the pure
heave, Fig. 14) equals the paper's 16.5 m; every other number is a prediction. The roll
of Fig. 15 needs asymmetry: it comes from the same gust with its front swept so that it
reaches the right wing first (``gust_*``).

Examples
--------
>>> from featherbond.studies.paper import PaperSetup, run_paper   # doctest: +SKIP
>>> res = run_paper(PaperSetup.quick(), sensitivity_study=False)
>>> res.headline["mitigation_pct"]
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import re
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bondgraph import linearize, simulate
from ..bondgraph.errors import BondGraphError, ParameterError
from ..bondgraph.linearize import LinearModel
from ..bondgraph.simulate import SimulationResult
from ..gusts import GustField, OneMinusCosineGust
from ..uav import Vehicle, VehicleParameters

# ------------------------------------------------------------------------------------------
#: The paper's own published numbers (nothing else in this module is hard-coded).
PAPER: dict[str, Any] = {
    "source": "Abbasi, Mahmood & Khaliq, J. Robotics 2021, 8923599: Sections 3.6 and 4",
    "z_no_gms_m": 16.5,
    "z_gms_m": 11.2,
    "mitigation_pct": 32.0,
    "roll_no_gms_rad": 0.31,
    "roll_gms_rad": 0.21,
    "current_ratio": [35.0, 25.0, 15.0],
    "order": 132,
    "A_shape": [132, 132],
    "B_shape": [132, 34],
    "C_shape": [34, 132],
    "unstable": True,
    "poles_origin": "multiple",
    "poles_rhp": "some",
    "wing_top_angular_velocity_rad_s": 12.0,
    "rigid_wing_mitigation_pct": 50.0,
}

#: The assumed values whose sensitivity is studied: ``paper.<field>`` is a
#: :class:`PaperSetup` field, anything else a vehicle-file key.
SENSITIVITY_KEYS: tuple[str, ...] = (
    "paper.gust_length_m", "paper.duration", "flight.speed", "wing.normal_force_coefficient",
    "feather.area_fraction", "feather.controller_assist", "feather.full_open_deflection",
    "feather.coil_force_constant", "feather.amplifier_current_limit", "motor.inductance",
    "motor.rotor_inertia", "body.root_offset",
)
QUICK_SENSITIVITY_KEYS: tuple[str, ...] = ("paper.gust_length_m",)

#: The headline numbers the sensitivity study reports, with their labels.
METRICS: dict[str, str] = {
    "z_no_gms_m": "peak z deviation without GMS (m)",
    "z_gms_m": "peak z deviation with GMS (m)",
    "mitigation_pct": "mitigation (%)",
    "roll_no_gms_rad": "peak |roll| deviation without GMS (rad)",
    "roll_gms_rad": "peak |roll| deviation with GMS (rad)",
    "current_ratio_13": "coil current peak ratio I1/I3",
}

SCENARIOS: dict[str, str] = {
    "free_gms": "undisturbed steady flapping with the GMS",
    "free_no_gms": "undisturbed steady flapping, vents shut",
    "gust_gms": "the vertical gust, its front reaching the right wing first (Fig. 15), "
                "with the GMS",
    "gust_no_gms": "the same swept gust, vents shut (without GMS)",
    "fig12": "gusts at feathers 1-3 of the right wing only (Fig. 12)",
    "heave_gms": "the vertical gust over the whole span at once (pure heave, Fig. 14), "
                 "with the GMS",
    "heave_no_gms": "the same, vents shut (without GMS; the calibration's scenario)",
}
#: each scenario's undisturbed reference (deviations are measured from it)
REFERENCE: dict[str, str] = {"gust_gms": "free_gms", "gust_no_gms": "free_no_gms",
                             "fig12": "free_gms", "heave_gms": "free_gms",
                             "heave_no_gms": "free_no_gms"}
#: the calibration: ONE quantity against ONE paper number
CALIBRATION = {"name": "paper.gust_length_m", "unit": "m", "target_key": "z_no_gms_m"}

STATUS_TEXT = {0: "ok", -1: "solver failure", 1: "diverged"}


# ------------------------------------------------------------------------------------------
#: Why each :class:`PaperSetup` value is what it is (the report's "Assumptions").
SETUP_REASONS: dict[str, str] = {
    "gust_amplitude": "The paper's gust speed (Table 2 and Section 4: the 25 m/s gust of "
                      "Figs. 14-16).",
    "gust_length_m": "Not stated in the paper: the ONE calibrated quantity. None (the "
                     "default) finds it so that the peak z deviation without GMS equals the "
                     "paper's 16.5 m (Fig. 14); a number fixes it instead (no calibration).",
    "calibration_target": "The paper's z displacement without GMS (Fig. 14), m.",
    "calibration_bracket": "The range of gust lengths searched, m.",
    "gust_t_start": "Not stated. The gust front reaches the vehicle 0.5 s after the start of "
                    "the run, which starts in steady flapping.",
    "gust_hold": "The paper gives no time profile. The MIL-F-8785C 1-cosine is the standard "
                 "discrete gust; the full pulse (back to zero, hold = False) is used so the "
                 "gust is an event that ends, not a new steady wind.",
    "gust_side": "The wing the gust reaches first (right): Fig. 17 names 'the gust speed on "
                 "the right wing', and a gust meeting both wings at once could not produce "
                 "the roll of Fig. 15.",
    "gust_front": "'swept' (default): a vertical gust over the whole span whose front is "
                  "swept (gust_sweep_deg), so it reaches the right wing first and then both: "
                  "the roll of Fig. 15 with the heave of Fig. 14. 'side': the field covers "
                  "only the gust side's half-space (world y < 0 for the right), a gust on "
                  "one wing only; flown for seconds it keeps rolling the vehicle (whichever "
                  "wing is in it is pushed up).",
    "gust_sweep_deg": "The swept front's angle to the span (45 deg: its spanwise trace speed "
                      "equals the flight speed; the right wing's aerodynamic centre meets it "
                      "0.23 s before the left's).",
    "airspeed": "The speed at which the frozen gust profile is laid out in space (the "
                "vehicle's flight speed); None takes the vehicle file's flight.speed "
                "(itself an assumption: 5 m/s).",
    "duration": "Not stated. 8 s covers the gust and the response after it, long enough for "
                "the z deviation to turn or settle (a peak is a peak only where the curve "
                "turns or has stopped changing, never where the run ends).",
    "feathers_per_wing": "Section 3.6: 8 EM covert feathers per wing (16 in all).",
    "gravity": "'balanced' is the paper's: the mean lift balances the weight (the paper "
               "models no lift), so the model carries no net gravity; 'world' makes the "
               "vehicle fall, as it has no lift model in this reproduction.",
    "damping_at": "Where Table 2's motor damping acts: on the gear's output shaft, the "
                  "reading that gives a top wing rate near the paper's 12 rad/s (see the "
                  "wing-rate readings in the report).",
    "warm_up_s": "The scenarios start in steady symmetric flapping: the vehicle is run from "
                 "rest for this long, its mirror symmetry restored every 2 s.",
    "fig12_amplitudes": "Section 4: gusts of 35, 25 and 15 m/s (same 1-cosine shape).",
    "fig12_feathers": "Section 4: feathers 1, 2 and 3 of the right wing; only their gust "
                      "inputs are driven (no load on the wing itself).",
    "n_out": "Output grid (8 s / 1600 = 5 ms at the defaults). Peaks are read on this grid; "
             "the solver's own steps are finer and never step over the gust.",
    "method": "CVODES BDF: the model is stiff (PZT time constant about 1e-6 s).",
    "rtol": "Relative tolerance of the solver.",
    "atol": "Absolute tolerance; the PZT charges (about 1e-11 C) get 1e-6 of it "
            "(Vehicle.atol).",
    "max_steps": "The solver's step limit per output interval.",
    "max_abs": "A state beyond this magnitude ends the run as diverged.",
    "scenario_options": "Per-scenario solver options (max_steps, max_abs, rtol, atol); empty "
                        "for the reproduction, used to force failures in tests.",
    "linearize_at": "The paper does not say where Fig. 17 is linearized; 20-SIM linearizes at "
                    "the current simulation state: here the steady flapping state the "
                    "scenarios start from, nominal inputs (7.2 V, no gust).",
    "vehicle_file": "None: the packaged smartbird.toml.",
    "overrides": "Vehicle-file values changed for this run (--set).",
    "sensitivity_keys": "The assumed values whose effect on the headline numbers is measured "
                        "(the gust length held at its calibrated value).",
    "sensitivity_steps": "Each assumed value moved by -50 % and +50 %, one at a time.",
}

GRAVITY_MODES = ("balanced", "world")


@dataclass
class PaperSetup:
    """Every value the reproduction of the paper's Section 4 assumes.

    See :data:`SETUP_REASONS` for the reason behind each default. ``overrides`` changes
    vehicle-file values (``{"feather.area_fraction": 0.45}``).
    """

    gust_amplitude: float = 25.0
    gust_length_m: float | None = None
    calibration_target: float = 16.5
    calibration_bracket: tuple[float, float] = (0.05, 10.0)
    gust_t_start: float = 0.5
    gust_hold: bool = False
    gust_side: str = "r"
    gust_front: str = "swept"
    gust_sweep_deg: float = 45.0
    airspeed: float | None = None
    duration: float = 8.0
    feathers_per_wing: int = 8
    gravity: str = "balanced"
    damping_at: str = "gear_output"
    warm_up_s: float = 24.0
    fig12_amplitudes: tuple[float, ...] = (35.0, 25.0, 15.0)
    fig12_feathers: tuple[int, ...] = (1, 2, 3)
    n_out: int = 1601
    method: str = "bdf"
    rtol: float = 1e-6
    atol: float = 1e-9
    max_steps: int = 100000
    max_abs: float = 1e12
    scenario_options: dict[str, dict[str, float]] = field(default_factory=dict)
    linearize_at: str = "steady flapping state, nominal inputs"
    vehicle_file: str | None = None
    overrides: dict[str, float] = field(default_factory=dict)
    sensitivity_keys: tuple[str, ...] = SENSITIVITY_KEYS
    sensitivity_steps: tuple[float, ...] = (-0.5, 0.5)

    @classmethod
    def quick(cls, **kw: Any) -> PaperSetup:
        """A short configuration for tests: 4 s, a coarser grid, a short warm-up, a fixed
        gust length (no calibration) and one sensitivity key."""
        base: dict[str, Any] = {"duration": 4.0, "n_out": 401, "warm_up_s": 8.0,
                                "gust_length_m": 1.0, "sensitivity_keys": QUICK_SENSITIVITY_KEYS}
        base.update(kw)
        return cls(**base)

    # -- values ---------------------------------------------------------------------------
    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first inconsistent value."""
        def bad(name: str, why: str) -> ParameterError:
            return ParameterError(f"paper.{name} = {getattr(self, name)!r}: {why}",
                                  parameter=f"paper.{name}")

        for name in ("duration", "rtol", "atol", "max_abs", "warm_up_s", "calibration_target"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise bad(name, "must be a finite number > 0")
        if self.gust_length_m is not None and not (
                math.isfinite(self.gust_length_m) and self.gust_length_m > 0):
            raise bad("gust_length_m", "must be > 0 (or None to calibrate it)")
        lo, hi = (float(x) for x in self.calibration_bracket)
        if not (0 < lo < hi and math.isfinite(hi)):
            raise bad("calibration_bracket", "must be two lengths 0 < low < high (m)")
        if self.airspeed is not None and not (math.isfinite(self.airspeed) and self.airspeed > 0):
            raise bad("airspeed", "must be > 0 (or None for the vehicle's flight.speed)")
        if not 0 <= self.gust_t_start < self.duration:
            raise bad("gust_t_start", f"must be in [0, duration = {self.duration:g})")
        if self.gust_side not in ("l", "r"):
            raise bad("gust_side", "must be 'l' or 'r'")
        if self.gust_front not in ("swept", "side"):
            raise bad("gust_front", "must be 'swept' or 'side'")
        if not (math.isfinite(self.gust_sweep_deg) and abs(self.gust_sweep_deg) < 90):
            raise bad("gust_sweep_deg", "must be within (-90, 90) degrees")
        if self.gravity not in GRAVITY_MODES:
            raise bad("gravity", f"must be one of {', '.join(GRAVITY_MODES)}")
        if self.damping_at not in ("rotor", "intermediate", "gear_output"):
            raise bad("damping_at", "must be rotor, intermediate or gear_output")
        if self.n_out < 3:
            raise bad("n_out", "must be at least 3")
        if self.max_steps < 1:
            raise bad("max_steps", "must be at least 1")
        if len(self.fig12_amplitudes) != len(self.fig12_feathers) or not self.fig12_feathers:
            raise bad("fig12_feathers", "needs one amplitude per feather")
        if self.feathers_per_wing < max(self.fig12_feathers):
            raise bad("feathers_per_wing", f"Fig. 12 needs feathers "
                                           f"{list(self.fig12_feathers)} on the wing")
        unknown = set(self.scenario_options) - set(SCENARIOS)
        if unknown:
            raise bad("scenario_options", f"unknown scenario(s) {sorted(unknown)}; known: "
                                          f"{', '.join(SCENARIOS)}")

    def with_values(self, values: Mapping[str, Any]) -> PaperSetup:
        """A copy with ``paper.<field>`` values set and other keys added to ``overrides``."""
        changes: dict[str, Any] = {}
        over = dict(self.overrides)
        fields = {f.name: f for f in dataclasses.fields(self)}
        for key, v in values.items():
            if key.startswith("paper."):
                name = key[len("paper."):]
                if name not in fields:
                    raise ParameterError(f"no setting {key!r}; paper settings: "
                                         f"{', '.join('paper.' + n for n in fields)}",
                                         parameter=key)
                changes[name] = _coerce(name, getattr(self, name), v)
            else:
                over[key] = float(v)
        return dataclasses.replace(self, **changes, overrides=over)

    def value(self, key: str) -> Any:
        """A ``paper.<field>`` value, or a vehicle-file value (with the overrides)."""
        if key.startswith("paper."):
            return getattr(self, key[len("paper."):])
        return self.params()[key]

    def params(self) -> VehicleParameters:
        p = VehicleParameters.load(self.vehicle_file)
        return p.override(self.overrides) if self.overrides else p

    def gust(self, params: VehicleParameters, amplitude: float | None = None,
             length_m: float | None = None) -> OneMinusCosineGust:
        """The 1-cosine gust profile of this setup (``amplitude`` m/s, default the setup's)."""
        length = self.gust_length_m if length_m is None else length_m
        if length is None:
            raise ParameterError("paper.gust_length_m is not set: calibrate it first "
                                 "(run_paper does)", parameter="paper.gust_length_m")
        return OneMinusCosineGust(self.gust_amplitude if amplitude is None else amplitude,
                                  length_m=length, airspeed=self.gust_airspeed(params),
                                  t_start=self.gust_t_start, hold=self.gust_hold)

    def field(self, params: VehicleParameters, amplitude: float | None = None,
              length_m: float | None = None, span: str = "front") -> GustField:
        """The gust as a world-frame field: the scenario's front (``span="front"``: swept
        over the whole span, or the gust side only, as ``gust_front`` says) or the whole
        span at once (``"all"``, the pure heave)."""
        g = self.gust(params, amplitude, length_m)
        kw: dict[str, float] = {}
        if span == "front" and self.gust_front == "side":
            kw = {"y_max": 0.0} if self.gust_side == "r" else {"y_min": 0.0}
        elif span == "front":
            kw = {"sweep_deg": self.gust_sweep_deg if self.gust_side == "r"
                  else -self.gust_sweep_deg}
        return GustField(g, speed=self.gust_airspeed(params), **kw)

    def gust_airspeed(self, params: VehicleParameters) -> float:
        return float(params["flight.speed"] if self.airspeed is None else self.airspeed)

    def as_dict(self) -> dict[str, Any]:
        return {f.name: _jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}


def _coerce(name: str, current: Any, value: Any) -> Any:
    if name == "vehicle_file":
        return None if value in (None, "", "None") else str(value)
    try:
        if isinstance(current, bool):
            if isinstance(value, str):
                return value.strip().lower() in ("1", "true", "yes", "on")
            return bool(value)
        if isinstance(current, int):
            fv = float(value)
            if fv != int(fv):
                raise ValueError
            return int(fv)
        if isinstance(current, float) or current is None:
            return float(value)
        if isinstance(current, str):
            return str(value)
    except (TypeError, ValueError):
        raise ParameterError(f"paper.{name} = {value!r}: expected "
                             f"{type(current).__name__}", parameter=f"paper.{name}") from None
    raise ParameterError(f"paper.{name} cannot be set from the command line (it is a "
                         f"{type(current).__name__}); use PaperSetup in Python",
                         parameter=f"paper.{name}")


def _jsonable(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (np.floating, float)):
        fv = float(v)
        return fv if math.isfinite(fv) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


# ------------------------------------------------------------------------------------------
@contextlib.contextmanager
def _capture_c_stderr() -> Iterator[list[str]]:
    """Capture what C code (CVODES) writes to file descriptor 2; yields a list that holds
    the captured text afterwards (one item)."""
    out: list[str] = []
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        yield out
        return
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield out
        finally:
            with contextlib.suppress(Exception):
                sys.stderr.flush()
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode(errors="replace"))


_AT_T = re.compile(r"At t\s*=\s*([-+0-9.eE]+),?\s*(.*)")


def _failure_detail(message: str, c_text: str) -> str:
    """Add the failure time and reason CVODES printed to a message that lacks them."""
    hits = [m for m in (_AT_T.search(ln) for ln in c_text.splitlines()) if m]
    if not hits:
        return message
    t_fail, why = hits[-1].group(1), hits[-1].group(2).strip().rstrip(".")
    detail = f"CVODES: at t = {float(t_fail):.4g} s, {why}" if why else \
        f"CVODES stopped at t = {float(t_fail):.4g} s"
    return f"{message} ({detail})"


class VehicleCache:
    """Built vehicles by structure and parameter values (a vehicle is reused, never
    rebuilt, for runs that differ only in the setup: gust, duration, tolerances), and
    their steady flapping states."""

    def __init__(self) -> None:
        self._v: dict[tuple[Any, ...], Vehicle] = {}
        self.build_s = 0.0
        self.warm_s = 0.0
        self.n_built = 0

    def get(self, params: VehicleParameters, feathers_per_wing: int, *,
            gravity: str = "balanced", damping_at: str = "gear_output",
            feather_variant: str = "graph") -> Vehicle:
        # a vehicle without feathers does not depend on the feather.* values
        key = (feathers_per_wing, gravity, damping_at, feather_variant,
               tuple((p.key, p.value) for p in params
                     if feathers_per_wing or p.section != "feather"))
        if key not in self._v:
            t0 = time.perf_counter()
            self._v[key] = Vehicle.build(params, feathers_per_wing=feathers_per_wing,
                                         gravity=gravity, damping_at=damping_at,
                                         feather_variant=feather_variant)
            self.build_s += time.perf_counter() - t0
            self.n_built += 1
        return self._v[key]

    def steady(self, v: Vehicle, gms: float, t_warm: float) -> tuple[Any, np.ndarray]:
        """The model with the vents on (``gms = 1``) or shut (0) and its steady state."""
        m = v.model.with_params({"wing_l.gms": gms, "wing_r.gms": gms}) \
            if v.feathers_per_wing else v.model
        t0 = time.perf_counter()
        x = v.steady_flapping(t_warm=t_warm, model=m)
        self.warm_s += time.perf_counter() - t0
        return m, x


@dataclass
class ScenarioRun:
    """One simulated scenario, complete or not (``result`` holds the data up to its stop).

    ``reference`` is the undisturbed run of the same configuration: ``series("dev:NAME")``
    is ``NAME`` minus its value in the reference, at the same times.
    """

    name: str
    description: str
    feathers_per_wing: int
    t_end: float
    result: SimulationResult
    wall_s: float
    inputs: dict[str, str] = field(default_factory=dict)
    reference: ScenarioRun | None = field(default=None, repr=False)

    @property
    def status(self) -> int:
        return int(self.result.status)

    @property
    def status_text(self) -> str:
        return STATUS_TEXT.get(self.status, f"status {self.status}")

    @property
    def complete(self) -> bool:
        return self.status == 0

    @property
    def message(self) -> str:
        return self.result.message

    @property
    def t_stop(self) -> float:
        return self.result.t_stop

    @property
    def note(self) -> str:
        """Empty for a complete run, else what stopped it, when, and what is kept."""
        if self.complete:
            return ""
        return (f"{self.name}: {self.status_text}; stopped at t = {self.t_stop:.4g} s of "
                f"{self.t_end:g} s ({self.result.t.size} output points kept): {self.message}")

    def series(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(self.result.t)
        if name.startswith("dev:"):
            base = name[4:]
            y = np.asarray(self.result[base], dtype=float)
            if self.reference is None:
                return t, y
            ref = self.reference.result
            yr = np.interp(t, np.asarray(ref.t), np.asarray(ref[base], dtype=float))
            return t, y - yr
        return t, np.asarray(self.result[name], dtype=float)

    def peak(self, name: str) -> float:
        _, y = self.series(name)
        y = y[np.isfinite(y)]
        return float(np.max(np.abs(y))) if y.size else float("nan")

    def turning_peak(self, name: str) -> dict[str, Any]:
        """The largest ``|name|`` where the curve turns or settles (see :func:`turning_peak`)."""
        t, y = self.series(name)
        return turning_peak(t, y)

    def status_dict(self) -> dict[str, Any]:
        return {"status": self.status, "status_text": self.status_text,
                "message": self.message, "t_stop": self.t_stop, "t_end": self.t_end,
                "n_points": int(self.result.t.size), "complete": self.complete,
                "feathers_per_wing": self.feathers_per_wing, "wall_s": self.wall_s,
                "description": self.description}


def turning_peak(t: np.ndarray, y: np.ndarray, tol: float = 1e-3,
                 settle: float = 0.03) -> dict[str, Any]:
    """The peak of ``|y|``, only where the curve turns or has settled.

    Returns ``{"value", "t", "kind", "turned", "end_value", "end_slope"}``. ``kind`` is

    * ``"turned"``: ``|y|`` falls after its largest value by more than ``tol`` of it: a
      true peak (``value`` is that largest value);
    * ``"settled"``: ``|y|`` is largest at the end but has stopped changing: its rate at the
      end is below ``settle`` of its largest rate (``value`` is the settled value);
    * ``"rising"``: still changing at the end of the run: no peak (``value`` is ``None``):
      the largest value is where the run stopped, not a property of the response.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(y)
    out: dict[str, Any] = {"value": None, "t": None, "kind": "rising", "turned": False,
                           "end_value": None, "end_slope": None}
    if ok.sum() < 3:
        return out
    t, y = t[ok], y[ok]
    a = np.abs(y)
    k = int(np.argmax(a))
    out["end_value"] = float(y[-1])
    rate = np.gradient(a, t)
    tail = max(2, len(t) // 50)
    out["end_slope"] = float(np.mean(rate[-tail:]))
    if k < len(a) - 1 and float(np.min(a[k:])) < (1.0 - tol) * float(a[k]):
        out.update(value=float(y[k]), t=float(t[k]), kind="turned", turned=True)
    elif abs(out["end_slope"]) <= settle * float(np.max(np.abs(rate))):
        out.update(value=float(y[-1]), t=float(t[-1]), kind="settled")
    return out


def _solver_options(name: str, setup: PaperSetup) -> dict[str, Any]:
    opts: dict[str, Any] = {"method": setup.method, "rtol": setup.rtol,
                            "max_steps": setup.max_steps, "max_abs": setup.max_abs}
    atol = setup.atol
    for k, val in setup.scenario_options.get(name, {}).items():
        if k not in ("max_steps", "max_abs", "rtol", "atol"):
            raise ParameterError(f"paper.scenario_options[{name!r}]: unknown option {k!r}; "
                                 f"known: max_steps, max_abs, rtol, atol",
                                 parameter="paper.scenario_options")
        if k == "atol":
            atol = float(val)
        else:
            opts[k] = int(val) if k == "max_steps" else float(val)
    opts["atol"] = atol
    return opts


def scenario_vehicle(setup: PaperSetup, params: VehicleParameters,
                     cache: VehicleCache) -> Vehicle:
    return cache.get(params, setup.feathers_per_wing, gravity=setup.gravity,
                     damping_at=setup.damping_at)


def run_scenario(name: str, setup: PaperSetup, params: VehicleParameters,
                 cache: VehicleCache | None = None, *,
                 reference: ScenarioRun | None = None,
                 length_m: float | None = None) -> ScenarioRun:
    """Simulate one of :data:`SCENARIOS` from steady flapping (never raises on numerical
    failure). ``reference`` is the undisturbed run the deviations are measured from."""
    if name not in SCENARIOS:
        raise ParameterError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}",
                             parameter="scenario")
    cache = cache or VehicleCache()
    v = scenario_vehicle(setup, params, cache)
    gms = 0.0 if name.endswith("no_gms") else 1.0
    model, x0 = cache.steady(v, gms, setup.warm_up_s)
    side = setup.gust_side
    inputs: dict[str, Any] = {}
    described: dict[str, str] = {}
    if name in ("gust_gms", "gust_no_gms", "heave_gms", "heave_no_gms"):
        f = setup.field(params, length_m=length_m,
                        span="front" if name.startswith("gust") else "all")
        inputs = v.field_inputs(f)
        described = {k: repr(f) for k in inputs}
    elif name == "fig12":
        for i, amp in zip(setup.fig12_feathers, setup.fig12_amplitudes, strict=True):
            f = setup.field(params, amp, length_m=length_m)
            one = {k: val for k, val in v.field_inputs(f, wings=(side,)).items()
                   if k == f"wing_{side}.f{i}.gust"}
            inputs.update(one)
            described.update({k: repr(f) for k in one})
    opts = _solver_options(name, setup)
    atol = v.atol(opts.pop("atol"))
    t0 = time.perf_counter()
    with _capture_c_stderr() as c_err:
        r = simulate(model, (0.0, setup.duration), x0=x0, inputs=inputs, n_out=setup.n_out,
                     atol=atol, **opts)
    wall = time.perf_counter() - t0
    if r.status != 0 and c_err:
        r.message = _failure_detail(r.message, c_err[0])
    return ScenarioRun(name, SCENARIOS[name], setup.feathers_per_wing, setup.duration, r,
                       wall, described, reference)


# ------------------------------------------------------------------------------------------
def calibrate_gust_length(setup: PaperSetup, params: VehicleParameters,
                          cache: VehicleCache, reference: ScenarioRun) -> dict[str, Any]:
    """Find the gust length whose peak z deviation without GMS (the pure heave: the gust
    over the whole span, Fig. 14) is the paper's 16.5 m.

    The peak deviation grows with the gust's impulse (its length at a fixed amplitude);
    Brent's method on the length in ``setup.calibration_bracket``. Returns the
    ``calibrated`` record of headline.json with its status (a target outside the bracket,
    or a response that never turns, is reported, never hidden).
    """
    from scipy.optimize import brentq

    target = setup.calibration_target
    evals: list[tuple[float, float | None]] = []

    def peak(length: float) -> float:
        run = run_scenario("heave_no_gms", setup, params, cache, reference=reference,
                           length_m=length)
        tp = run.turning_peak("dev:cm_z") if run.complete else {"value": None, "kind": ""}
        val = tp["value"]
        if val is None:  # no peak in the run: the largest deviation, flagged
            val = run.peak("dev:cm_z") if run.complete else float("nan")
        evals.append({"length_m": length, "z_m": _finite(abs(val)), "kind": tp["kind"]})
        return abs(float(val)) - target

    lo, hi = (float(x) for x in setup.calibration_bracket)
    rec: dict[str, Any] = {"name": CALIBRATION["name"], "unit": CALIBRATION["unit"],
                           "target_key": CALIBRATION["target_key"], "target": target,
                           "value": None, "status": "", "evaluations": evals}
    t0 = time.perf_counter()
    try:
        f_lo, f_hi = peak(lo), peak(hi)
        if not (math.isfinite(f_lo) and math.isfinite(f_hi)):
            rec["status"] = "failed: a bracket run did not finish"
        elif f_lo * f_hi > 0:
            rec["status"] = (f"not bracketed: the peak z deviation is {f_lo + target:.4g} m "
                             f"at {lo:g} m and {f_hi + target:.4g} m at {hi:g} m")
        else:
            rec["value"] = float(brentq(peak, lo, hi, xtol=1e-4, rtol=1e-4, maxiter=40))
            last = min(evals, key=lambda e: abs(e["length_m"] - rec["value"]))
            rec["status"] = "ok" if last["kind"] in ("turned", "settled") else (
                f"ok, but the calibrated run's z deviation is {last['kind'] or 'incomplete'} "
                "at the end of the run: the target is matched by its largest value in the run")
    except (BondGraphError, ValueError) as exc:
        rec["status"] = f"failed: {type(exc).__name__}: {exc}"
    rec["wall_s"] = time.perf_counter() - t0
    return rec


def force_free_check(setup: PaperSetup, params: VehicleParameters, cache: VehicleCache,
                     t_end: float | None = None) -> dict[str, Any]:
    """Newton's first law on the paper's vehicle: no air (every flat-plate coefficient
    1e-30 of its value), no gravity, motors flapping, started from steady flapping with an
    extra 2 m/s heave and 5 rad/s roll. Returns the relative drift of the centre of mass's
    world velocity and of the angular momentum about it over the run."""
    v = scenario_vehicle(setup, params, cache)
    m0, x0 = cache.steady(v, 1.0, setup.warm_up_s)
    kill = {k: m0.param(k) * 1e-30 for k in m0.params if k.endswith((".k_w", ".k_f"))}
    kill["body.g_n"] = 0.0
    m = m0.with_params(kill)
    x = np.array(x0, copy=True)
    st = v.system.states
    x[st.index("p_body.Mz")] += (m.param("body.m_torso") + 2 * m.param("body.m_motor")) * 2.0
    x[st.index("p_body.Ix")] += m.param("body.Jx") * 5.0
    t_end = setup.duration if t_end is None else t_end
    r = simulate(m, (0.0, t_end), x0=x, n_out=401, rtol=1e-10, atol=v.atol(1e-12))
    out: dict[str, Any] = {"t_end_s": t_end, "status": r.status, "message": r.message}
    if r.t.size > 1:
        vel = np.array([r["cm_vx"], r["cm_vy"], r["cm_vz"]])
        h = np.array([r["H_x"], r["H_y"], r["H_z"]])
        out["momentum_drift_rel"] = _finite(float(np.max(np.linalg.norm(
            vel - vel[:, :1], axis=0)) / np.linalg.norm(vel[:, 0])))
        out["angular_momentum_drift_rel"] = _finite(float(np.max(np.linalg.norm(
            h - h[:, :1], axis=0)) / np.linalg.norm(h[:, 0])))
        out["speed_start_m_s"] = _finite(float(np.linalg.norm(vel[:, 0])))
    return out


def wing_rate_readings(setup: PaperSetup, params: VehicleParameters,
                       cache: VehicleCache) -> dict[str, dict[str, float | None]]:
    """The top wing angular velocity and flapping frequency in steady flapping for each
    reading of where Table 2's damping acts (the paper: about 12 rad/s)."""
    out: dict[str, dict[str, float | None]] = {}
    for at in ("rotor", "intermediate", "gear_output"):
        v = cache.get(params, 0, gravity=setup.gravity, damping_at=at)
        m, x0 = cache.steady(v, 1.0, setup.warm_up_s)
        r = simulate(m, (0.0, 2.0), x0=x0, n_out=801, rtol=1e-7, atol=v.atol(1e-9))
        om = np.asarray(r[f"wing_{setup.gust_side}.omega"])
        cs = np.asarray(r[f"mech_{setup.gust_side}.crank_speed"])
        out[at] = {"wing_omega_max_rad_s": _finite(float(np.max(np.abs(om)))),
                   "flapping_frequency_hz": _finite(abs(float(np.mean(cs))) / (2 * math.pi)),
                   "status": r.status}
    return out


# ------------------------------------------------------------------------------------------
def _finite(x: float | None) -> float | None:
    return float(x) if x is not None and math.isfinite(float(x)) else None


def _deviation(run: ScenarioRun, name: str) -> dict[str, Any]:
    return run.turning_peak(f"dev:{name}")


def headline_numbers(runs: Mapping[str, ScenarioRun], setup: PaperSetup) -> dict[str, Any]:
    """The numbers of the paper's Section 4 from the simulated scenarios: deviations from
    the undisturbed flight, peaks only where the curve turns (a number from an incomplete
    run is flagged in ``incomplete``)."""
    out: dict[str, Any] = {}
    incomplete: list[str] = []
    notes: list[str] = []
    side = setup.gust_side
    pairs = (("heave", "heave_no_gms", "heave_gms", ""), ("swept", "gust_no_gms", "gust_gms",
                                                          "_swept"))
    for label, n0, n1, suffix in pairs:
        if n0 not in runs or n1 not in runs:
            continue
        a, b = runs[n0], runs[n1]
        both = a.complete and b.complete
        for tag, r in (("no_gms", a), ("gms", b)):
            dz = _deviation(r, "cm_z")
            out[f"z{suffix}_{tag}_m"] = _finite(abs(dz["value"])) \
                if dz["value"] is not None else None
            out[f"z{suffix}_peak_time_{tag}_s"] = dz["t"]
            out[f"z{suffix}_end_{tag}_m"] = _finite(dz["end_value"])
            out[f"z{suffix}_peak_kind_{tag}"] = dz["kind"]
            if dz["kind"] == "rising":
                notes.append(f"{r.name}: the z deviation is still growing at the end of the "
                             f"run ({dz['end_slope'] or float('nan'):.3g} m/s): no peak")
            out[f"wing_load_peak{suffix}_{tag}_N"] = _finite(r.peak(f"wing_{side}.load"))
            if label == "swept":
                dr = _deviation(r, "body.roll")
                out[f"roll_{tag}_rad"] = _finite(abs(dr["value"])) \
                    if dr["value"] is not None else None
                out[f"roll_end_{tag}_rad"] = _finite(dr["end_value"])
                out[f"roll_peak_kind_{tag}"] = dr["kind"]
                out[f"roll_largest_{tag}_rad"] = _finite(r.peak("dev:body.roll"))
                out[f"lateral_end_{tag}_m"] = _finite(float(r.series("dev:cm_y")[1][-1]))
        z0, z1 = out[f"z{suffix}_no_gms_m"], out[f"z{suffix}_gms_m"]
        out[f"{'mitigation' if not suffix else 'z_swept_mitigation'}_pct"] = _finite(
            100.0 * (1.0 - z1 / z0)) if both and z0 and z1 is not None else None
        l0, l1 = out[f"wing_load_peak{suffix}_no_gms_N"], out[f"wing_load_peak{suffix}_gms_N"]
        out[f"load{suffix}_mitigation_pct"] = _finite(100.0 * (1.0 - l1 / l0)) \
            if both and l0 and l1 is not None else None
        if label == "swept":
            r0, r1 = out["roll_no_gms_rad"], out["roll_gms_rad"]
            out["roll_mitigation_pct"] = _finite(100.0 * (1.0 - r1 / r0)) \
                if both and r0 and r1 is not None else None
        else:
            out["mitigation_note"] = "" if both else (
                "not computed: " + ", ".join(f"{r.name} stopped at t = {r.t_stop:.4g} s"
                                             for r in (a, b) if not r.complete))
        incomplete += [r.name for r in (a, b) if not r.complete]
    if "fig12" in runs:
        r = runs["fig12"]
        peaks = [r.peak(f"dev:wing_{side}.f{i}.coil_current") for i in setup.fig12_feathers]
        amps = list(setup.fig12_amplitudes)
        out["current_peaks_A"] = [_finite(p) for p in peaks]
        out["current_gusts_m_s"] = amps
        if peaks and peaks[0] > 0 and all(math.isfinite(p) for p in peaks):
            per_gust = [p / g for p, g in zip(peaks, amps, strict=True)]
            out["current_ratio"] = [amps[0] * p / peaks[0] for p in peaks]
            out["current_proportionality_error_pct"] = 100.0 * max(
                abs(q / per_gust[0] - 1.0) for q in per_gust)
            out["current_ratio_13"] = peaks[0] / peaks[-1] if peaks[-1] > 0 else None
        else:
            out["current_ratio"] = None
            out["current_proportionality_error_pct"] = None
            out["current_ratio_13"] = None
        if not r.complete:
            incomplete.append(r.name)
    power = [runs[n].peak(f"wing_{w}.f{i}.coil_power") for n in ("gust_gms", "fig12",
                                                                  "heave_gms", "free_gms")
             if n in runs for w in ("l", "r") for i in range(1, setup.feathers_per_wing + 1)]
    out["coil_power_peak_W"] = _finite(max(power)) if power else None
    sat = [float(np.mean(np.asarray(runs[n].result[f"wing_{w}.f{i}.saturated"]) > 0))
           for n in ("gust_gms",) if n in runs for w in ("l", "r")
           for i in range(1, setup.feathers_per_wing + 1)]
    out["amplifier_saturated_fraction"] = _finite(max(sat)) if sat else None
    if "free_gms" in runs:
        r = runs["free_gms"]
        t, cs = r.series(f"mech_{side}.crank_speed")
        mean_cs = float(np.mean(cs)) if cs.size else float("nan")
        _, th = r.series(f"mech_{side}.theta")
        out["crank_speed_mean_rad_s"] = _finite(mean_cs)
        out["flapping_frequency_hz"] = _finite(abs(mean_cs) / (2 * math.pi))
        out["flapping_amplitude_rad"] = _finite(0.5 * float(np.ptp(th))) if th.size else None
        out["wing_omega_max_rad_s"] = _finite(r.peak(f"wing_{side}.omega"))
        _, z = r.series("cm_z")
        out["climb_rate_free_gms_m_s"] = _finite(float(np.polyfit(t, z, 1)[0])) \
            if t.size > 2 else None
        if not r.complete:
            incomplete.append(r.name)
    if "free_no_gms" in runs:
        r = runs["free_no_gms"]
        t, z = r.series("cm_z")
        out["climb_rate_free_no_gms_m_s"] = _finite(float(np.polyfit(t, z, 1)[0])) \
            if t.size > 2 else None
        if not r.complete:
            incomplete.append(r.name)
    out["incomplete"] = incomplete
    out["peak_notes"] = notes
    return out


# ------------------------------------------------------------------------------------------
@dataclass
class Linearization:
    """Fig. 17 (SISO gust -> wing load) and the paper's A, B, C (all controllable inputs to
    their conjugate outputs), linearized at the steady flapping state, nominal inputs; and
    the same SISO model with the paper's printed feather equations (11)-(18)."""

    siso: LinearModel | None = None
    full: LinearModel | None = None
    printed: LinearModel | None = None
    poles: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    zeros: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    counts: dict[str, int] = field(default_factory=dict)
    counts_printed: dict[str, int] = field(default_factory=dict)
    step_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    step_y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    input: str = ""
    output: str = ""
    error: str = ""
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.error

    def status_dict(self) -> dict[str, Any]:
        return {"status": 0 if self.ok else -1, "status_text": "ok" if self.ok else "failed",
                "message": self.error or "linearized", "wall_s": self.wall_s,
                "input": self.input, "output": self.output}


def step_response(lin: LinearModel, t: np.ndarray) -> np.ndarray:
    """Unit-step response of a SISO model on ``t``: ``y = C x + D`` with
    ``x' = A x + B`` from ``x = 0`` (python-control)."""
    resp = lin.step_response(np.asarray(t, dtype=float))
    return np.asarray(resp.outputs, dtype=float).reshape(-1)


def run_linearization(setup: PaperSetup, params: VehicleParameters,
                      cache: VehicleCache | None = None) -> Linearization:
    cache = cache or VehicleCache()
    side = setup.gust_side
    lz = Linearization(input=f"wing_{side}.gust", output=f"wing_{side}.load")
    t0 = time.perf_counter()
    try:
        v = scenario_vehicle(setup, params, cache)
        m, x0 = cache.steady(v, 1.0, setup.warm_up_s)
        lz.siso = linearize(m, x0=x0, inputs=[lz.input], outputs=[lz.output])
        lz.full = linearize(m, x0=x0, inputs=v.controllable_inputs,
                            outputs=v.conjugate_outputs)
        lz.poles = lz.siso.poles()
        lz.counts = lz.siso.pole_counts()
        lz.zeros = lz.siso.zeros()
        lz.step_t = np.linspace(0.0, setup.duration, setup.n_out)
        lz.step_y = step_response(lz.siso, lz.step_t)
        vp = cache.get(params, setup.feathers_per_wing, gravity=setup.gravity,
                       damping_at=setup.damping_at, feather_variant="printed")
        # the same operating point of the core; the printed feathers start at rest
        xp = np.array(vp.system.x0, copy=True)
        for i, n in enumerate(v.system.states):
            if n in vp.system.states and ".f" not in n.split("_", 1)[-1]:
                xp[vp.system.states.index(n)] = x0[i]
        lz.printed = linearize(vp.model, x0=xp, inputs=[lz.input], outputs=[lz.output])
        lz.counts_printed = lz.printed.pole_counts()
    except (BondGraphError, ValueError, np.linalg.LinAlgError) as exc:
        lz.error = f"{type(exc).__name__}: {exc}"
    lz.wall_s = time.perf_counter() - t0
    return lz


# ------------------------------------------------------------------------------------------
@dataclass
class SensitivityRow:
    """The headline numbers with one assumed value moved by ``step`` (a fraction)."""

    key: str
    step: float
    base_value: float
    value: float
    metrics: dict[str, float | None] = field(default_factory=dict)
    status: dict[str, int] = field(default_factory=dict)
    error: str = ""
    wall_s: float = 0.0

    @property
    def complete(self) -> bool:
        return not self.error and all(s == 0 for s in self.status.values())

    def as_dict(self) -> dict[str, Any]:
        return {"key": self.key, "step": self.step, "base_value": self.base_value,
                "value": self.value, "metrics": dict(self.metrics), "status": dict(self.status),
                "error": self.error, "complete": self.complete, "wall_s": self.wall_s}


HEADLINE_SCENARIOS = ("free_gms", "free_no_gms", "gust_no_gms", "gust_gms", "fig12")


def run_scenarios(names: Sequence[str], setup: PaperSetup, params: VehicleParameters,
                  cache: VehicleCache, log: Callable[[str], None] | None = None
                  ) -> dict[str, ScenarioRun]:
    """Run scenarios, each undisturbed reference first (deviations are measured from it)."""
    order = [n for n in SCENARIOS if n in names or n in {REFERENCE.get(m) for m in names}]
    runs: dict[str, ScenarioRun] = {}
    for name in order:
        ref = runs.get(REFERENCE.get(name, ""))
        runs[name] = run_scenario(name, setup, params, cache, reference=ref)
        r = runs[name]
        if log:
            log(f"{name}: {r.status_text} in {r.wall_s:.2f} s"
                + ("" if r.complete else f" (stopped at t = {r.t_stop:.4g} s)"))
    return runs


def sensitivity(setup: PaperSetup, cache: VehicleCache | None = None,
                progress: bool | None = None) -> list[SensitivityRow]:
    """Move each of ``setup.sensitivity_keys`` by each of ``setup.sensitivity_steps``
    (fractions) and recompute the headline numbers (a tqdm bar; ``progress=None``: only
    on a terminal)."""
    from tqdm.auto import tqdm

    cache = cache or VehicleCache()
    jobs = [(k, s) for k in setup.sensitivity_keys for s in setup.sensitivity_steps]
    rows: list[SensitivityRow] = []
    disable = None if progress is None else not progress
    with tqdm(total=len(jobs), desc="sensitivity", unit="case", disable=disable,
              leave=False) as bar:
        for key, step in jobs:
            rows.append(_sensitivity_row(setup, key, step, cache))
            bar.set_postfix_str(f"{key} {step:+.0%}", refresh=False)
            bar.update(1)
    return rows


def _sensitivity_row(setup: PaperSetup, key: str, step: float,
                     cache: VehicleCache) -> SensitivityRow:
    t0 = time.perf_counter()
    base = float(setup.value(key))
    val = base * (1.0 + step)
    row = SensitivityRow(key, step, base, val)
    try:
        moved = setup.with_values({key: val})
        moved.validate()
        params = moved.params()
        runs = run_scenarios(HEADLINE_SCENARIOS, moved, params, cache)
        h = headline_numbers(runs, moved)
        row.metrics = {m: h.get(m) for m in METRICS}
        row.status = {n: r.status for n, r in runs.items()}
    except BondGraphError as exc:
        row.error = str(exc)
    row.wall_s = time.perf_counter() - t0
    return row


# ------------------------------------------------------------------------------------------
@dataclass
class PaperResults:
    """Everything :func:`run_paper` computed, with the setup that produced it."""

    setup: PaperSetup
    params: VehicleParameters
    runs: dict[str, ScenarioRun]
    linear: Linearization
    headline: dict[str, Any]
    sensitivity: list[SensitivityRow]
    vehicles: dict[str, dict[str, Any]]
    timings: dict[str, float]
    calibrated: dict[str, Any] = field(default_factory=dict)
    checks: dict[str, Any] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return all(r.complete for r in self.runs.values()) and self.linear.ok

    def notes(self) -> list[str]:
        """One line per scenario that did not finish (empty when all did)."""
        out = [r.note for r in self.runs.values() if not r.complete]
        if self.calibrated and self.calibrated.get("status") not in ("ok", "fixed"):
            out.append(f"calibration: {self.calibrated.get('status')}")
        if not self.linear.ok:
            out.append(f"linearization failed: {self.linear.error}")
        return out

    def assumptions(self) -> dict[str, Any]:
        """Every setup value with its reason, and every assumed (or overridden) vehicle
        value with its unit and source."""
        setup = {f.name: {"value": _jsonable(getattr(self.setup, f.name)),
                          "reason": SETUP_REASONS.get(f.name, "")}
                 for f in dataclasses.fields(self.setup)}
        vehicle = {p.key: {"value": p.value, "unit": p.unit, "source": p.source}
                   for p in self.params
                   if p.is_assumption or p.source.lower().startswith("override")}
        return {"setup": setup, "vehicle": vehicle}

    def headline_json(self) -> dict[str, Any]:
        """The content of ``headline.json``: our numbers, the paper's, the assumptions, the
        status of every scenario, the sensitivity rows and the timings."""
        lin = self.linear
        full = lin.full
        h = dict(self.headline)
        h["order"] = int(full.A.shape[0]) if full is not None else None
        h["A_shape"] = list(full.A.shape) if full is not None else None
        h["B_shape"] = list(full.B.shape) if full is not None else None
        h["C_shape"] = list(full.C.shape) if full is not None else None
        h["siso_order"] = int(lin.siso.A.shape[0]) if lin.siso is not None else None
        h["poles_rhp"] = lin.counts.get("rhp")
        h["poles_rhp_printed"] = lin.counts_printed.get("rhp")
        h["poles_origin_printed"] = lin.counts_printed.get("origin")
        h["poles_origin"] = lin.counts.get("origin")
        h["poles_lhp"] = lin.counts.get("lhp")
        h["unstable"] = (lin.counts.get("rhp", 0) > 0) if lin.ok else None
        h["max_pole_real"] = _finite(float(np.max(lin.poles.real))) if lin.poles.size else None
        h["step_final"] = _finite(float(lin.step_y[-1])) if lin.step_y.size else None
        h["step_max_abs"] = _finite(float(np.max(np.abs(lin.step_y)))) \
            if lin.step_y.size else None
        h["calibrated"] = {k: self.calibrated.get(k) for k in
                           ("name", "value", "unit", "target_key", "target", "status")}
        h["calibration_evaluations"] = self.calibrated.get("evaluations", [])
        h["momentum_drift_rel"] = self.checks.get("force_free", {}).get("momentum_drift_rel")
        h["angular_momentum_drift_rel"] = self.checks.get("force_free", {}).get(
            "angular_momentum_drift_rel")
        h["checks"] = self.checks
        h["complete"] = self.complete
        h["notes"] = self.notes()
        h["status"] = {n: r.status_dict() for n, r in self.runs.items()}
        h["status"]["linearization"] = lin.status_dict()
        h["paper"] = dict(PAPER)
        h["assumptions"] = self.assumptions()
        h["setup"] = self.setup.as_dict()
        h["vehicles"] = self.vehicles
        h["sensitivity"] = [r.as_dict() for r in self.sensitivity]
        h["timings"] = dict(self.timings)
        return _jsonable(h)


def motor_speed_limits(params: VehicleParameters,
                       damping_at: str = "gear_output") -> dict[str, float | None]:
    """The motor's steady speed against its own damping only, ``k V / (k^2 + R b_eff)``
    (``b_eff``: the damping seen at the rotor, ``b``, ``b n`` or ``b n^2`` on the rotor, the
    intermediate or the output shaft), and the crank speed it gives through the gear: the
    ceiling of the flapping rate."""
    k, v = params["motor.torque_constant"], params["motor.voltage"]
    r, b, n = params["motor.resistance"], params["motor.damping"], params["motor.gear_ratio"]
    b_eff = b * {"rotor": 1.0, "intermediate": n, "gear_output": n * n}[damping_at]
    w = k * v / (k * k + r * b_eff)
    return {"motor_free_speed_rad_s": _finite(w), "crank_free_speed_rad_s": _finite(n * w),
            "motor_stall_current_A": _finite(v / r),
            "motor_electrical_damping_Nms": _finite(k * k / r)}


def vehicle_info(v: Vehicle) -> dict[str, Any]:
    s = v.system
    return {"feathers_per_wing": v.feathers_per_wing, "n_states": int(s.n_states),
            "n_inputs": len(s.inputs), "n_outputs": len(s.outputs),
            "n_params": len(s.params), "n_controllable_inputs": len(v.controllable_inputs),
            "n_disturbance_inputs": len(v.disturbance_inputs),
            "n_conjugate_outputs": len(v.conjugate_outputs),
            "core_states": int(s.n_states) - 16 * v.feathers_per_wing,
            "gravity": v.gravity, "damping_at": v.damping_at,
            "timings_s": dict(v.timings)}


def run_paper(setup: PaperSetup | None = None, *, sensitivity_study: bool = True,
              progress: bool | None = None,
              log: Callable[[str], None] | None = None) -> PaperResults:
    """Calibrate the gust length (unless the setup fixes it), run every scenario, the
    checks, the linearizations and (``sensitivity_study``) the sensitivity.

    Raises
    ------
    ParameterError
        For an inconsistent setup or vehicle value (before anything runs). Numerical
        failures do not raise: each scenario carries its status.
    """
    setup = setup or PaperSetup()
    setup.validate()
    say = log or (lambda _m: None)
    t_all = time.perf_counter()
    params = setup.params()
    cache = VehicleCache()
    timings: dict[str, float] = {}
    free = run_scenarios(["free_no_gms"], setup, params, cache)["free_no_gms"]
    if setup.gust_length_m is None:
        cal = calibrate_gust_length(setup, params, cache, free)
        timings["calibration"] = cal["wall_s"]
        say(f"calibration: gust length {cal['value']} m ({cal['status']}) in "
            f"{cal['wall_s']:.1f} s")
        length = cal["value"] if cal["value"] is not None else 0.5 * sum(
            setup.calibration_bracket)
        setup = dataclasses.replace(setup, gust_length_m=float(length))
    else:
        cal = {"name": CALIBRATION["name"], "unit": CALIBRATION["unit"],
               "target_key": CALIBRATION["target_key"], "target": setup.calibration_target,
               "value": setup.gust_length_m, "status": "fixed", "evaluations": []}
    runs = run_scenarios(list(SCENARIOS), setup, params, cache, say)
    for name, r in runs.items():
        timings[f"simulate {name}"] = r.wall_s
    t0 = time.perf_counter()
    checks = {"force_free": force_free_check(setup, params, cache),
              "wing_rate_readings": wing_rate_readings(setup, params, cache)}
    timings["checks"] = time.perf_counter() - t0
    say(f"checks: momentum drift {checks['force_free'].get('momentum_drift_rel')} in "
        f"{timings['checks']:.1f} s")
    lin = run_linearization(setup, params, cache)
    timings["linearize"] = lin.wall_s
    say(f"linearization: {'ok' if lin.ok else lin.error} in {lin.wall_s:.2f} s")
    vehicles = {str(setup.feathers_per_wing): vehicle_info(scenario_vehicle(setup, params,
                                                                              cache))}
    timings["build vehicles (base)"] = cache.build_s
    timings["warm-up to steady flapping"] = cache.warm_s
    headline = headline_numbers(runs, setup)
    headline.update(motor_speed_limits(params, setup.damping_at))
    rows: list[SensitivityRow] = []
    if sensitivity_study and setup.sensitivity_keys:
        t0 = time.perf_counter()
        b0 = cache.build_s
        rows = sensitivity(setup, cache, progress)
        timings["sensitivity"] = time.perf_counter() - t0
        timings["sensitivity: builds"] = cache.build_s - b0
        say(f"sensitivity: {len(rows)} cases in {timings['sensitivity']:.1f} s")
    timings["vehicles built"] = float(cache.n_built)
    timings["studies total"] = time.perf_counter() - t_all
    return PaperResults(setup, params, runs, lin, headline, rows, vehicles, timings, cal,
                        checks)


def base_metrics(res: PaperResults) -> dict[str, float | None]:
    """The headline numbers of the base run, as in the sensitivity rows."""
    return {m: res.headline.get(m) for m in METRICS}


__all__ = ["CALIBRATION", "HEADLINE_SCENARIOS", "METRICS", "PAPER", "QUICK_SENSITIVITY_KEYS",
           "REFERENCE", "SCENARIOS", "SENSITIVITY_KEYS", "SETUP_REASONS", "Linearization",
           "PaperResults", "PaperSetup", "ScenarioRun", "SensitivityRow", "VehicleCache",
           "base_metrics", "calibrate_gust_length", "force_free_check", "headline_numbers",
           "run_linearization", "run_paper", "run_scenario", "run_scenarios", "sensitivity",
           "step_response", "turning_peak", "vehicle_info", "wing_rate_readings"]
