"""The paper's scenarios and headline numbers (Abbasi, Mahmood & Khaliq 2021, Section 4).

Everything the reproduction assumes is one :class:`PaperSetup`; :func:`run_paper` runs
every scenario of the paper's Figs. 12-17 on the vehicle of :mod:`featherbond.uav`, the
linearizations, and (optionally) the one-at-a-time sensitivity of the headline numbers to
each assumed value. No plotting here: :mod:`featherbond.report` draws and writes.

Scenarios
---------
``free``         gust-free flight with the GMS (Fig. 13, flapping frequency, wing rate)
``gust_gms``     the gust on the right wing, with the GMS (Figs. 13-16)
``gust_no_gms``  the same gust, without the GMS (0 feathers; Figs. 14-16)
``fig12``        gusts 35, 25, 15 m/s on feathers 1, 2, 3 of the right wing only (Fig. 12)

Examples
--------
>>> from featherbond.studies.paper import PaperSetup, run_paper   # doctest: +SKIP
>>> res = run_paper(PaperSetup.quick(), sensitivity=False)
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
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bondgraph.errors import BondGraphError, ParameterError
from ..bondgraph.linearize import LinearModel
from ..bondgraph.simulate import SimulationResult
from ..gusts import OneMinusCosineGust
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
    "feather.coil_force_constant", "feather.amplifier_resistance", "motor.inductance",
    "motor.rotor_inertia", "body.root_offset",
)
QUICK_SENSITIVITY_KEYS: tuple[str, ...] = ("paper.gust_length_m", "feather.area_fraction")

#: The headline numbers the sensitivity study reports, with their labels.
METRICS: dict[str, str] = {
    "z_no_gms_m": "peak |z| without GMS (m)",
    "z_gms_m": "peak |z| with GMS (m)",
    "mitigation_pct": "mitigation (%)",
    "roll_no_gms_rad": "peak |roll| without GMS (rad)",
    "roll_gms_rad": "peak |roll| with GMS (rad)",
    "current_ratio_13": "coil current peak ratio I1/I3",
}

SCENARIOS: dict[str, str] = {
    "free": "gust-free flight with the GMS",
    "gust_gms": "gust on the right wing, with the GMS",
    "gust_no_gms": "gust on the right wing, without the GMS (no feathers)",
    "fig12": "gusts on feathers 1-3 of the right wing only (Fig. 12)",
    "heave_gms": "the same gust on both wings (pure heave, no roll), with the GMS",
    "heave_no_gms": "the same gust on both wings (pure heave, no roll), without the GMS",
}

STATUS_TEXT = {0: "ok", -1: "solver failure", 1: "diverged"}


# ------------------------------------------------------------------------------------------
#: Why each :class:`PaperSetup` value is what it is (the report's "Assumptions").
SETUP_REASONS: dict[str, str] = {
    "gust_amplitude": "The paper's gust speed (Table 2 and Section 4: the 25 m/s gust of "
                      "Figs. 14-16).",
    "gust_length_m": "Not stated in the paper. 1 m is about 3.6 chords (0.28 m): a short, "
                     "sharp discrete gust; flown through at the flight speed the full pulse "
                     "lasts 2 x length / speed.",
    "gust_t_start": "Not stated. The gust arrives after 0.5 s so that the start-up transient "
                    "of the motors and feathers and the gust response are told apart.",
    "gust_hold": "The paper gives no time profile. The MIL-F-8785C 1-cosine is the standard "
                 "discrete gust; the full pulse (back to zero, hold = False) is used so the "
                 "gust is an event that ends, not a new steady wind.",
    "gust_side": "The gust acts on the right wing: its 0-junction input and every right-wing "
                 "feather's gust input. Fig. 17 names 'the gust speed on the right wing', and "
                 "a symmetric gust could not produce the roll of Fig. 15.",
    "airspeed": "The speed at which the vehicle flies through the frozen gust profile; "
                "None takes the vehicle file's flight.speed (itself an assumption: 5 m/s).",
    "duration": "Not stated. 3 s covers the gust and the response after it. The vehicle has "
                "no restoring force in z, so the peak |z| grows with the duration: see the "
                "sensitivity table.",
    "feathers_per_wing": "Section 3.6: 8 EM covert feathers per wing (16 in all).",
    "fig12_amplitudes": "Section 4: gusts of 35, 25 and 15 m/s (same 1-cosine shape).",
    "fig12_feathers": "Section 4: feathers 1, 2 and 3 of the right wing; only their gust "
                      "inputs are driven (no load on the wing itself).",
    "n_out": "Output grid (3 s / 600 = 5 ms at the defaults). Peaks are read on this grid; "
             "the solver's own steps are finer.",
    "method": "CVODES BDF: the model is stiff (PZT time constant about 1e-7 s).",
    "rtol": "Relative tolerance of the solver.",
    "atol": "Absolute tolerance; the PZT charges (about 1e-11 C) get 1e-6 of it "
            "(Vehicle.atol).",
    "max_steps": "The solver's step limit per output interval.",
    "max_abs": "A state beyond this magnitude ends the run as diverged.",
    "scenario_options": "Per-scenario solver options (max_steps, max_abs, rtol, atol); empty "
                        "for the reproduction, used to force failures in tests.",
    "linearize_at": "The paper does not say where Fig. 17 is linearized: at the initial state "
                    "with the nominal inputs (7.2 V on both motors, no gust).",
    "vehicle_file": "None: the packaged smartbird.toml.",
    "overrides": "Vehicle-file values changed for this run (--set).",
    "sensitivity_keys": "The assumed values whose effect on the headline numbers is measured.",
    "sensitivity_steps": "Each assumed value moved by -50 % and +50 %, one at a time.",
}


@dataclass
class PaperSetup:
    """Every value the reproduction of the paper's Section 4 assumes.

    See :data:`SETUP_REASONS` for the reason behind each default. ``overrides`` changes
    vehicle-file values (``{"feather.area_fraction": 0.45}``).
    """

    gust_amplitude: float = 25.0
    gust_length_m: float = 1.0
    gust_t_start: float = 0.5
    gust_hold: bool = False
    gust_side: str = "r"
    airspeed: float | None = None
    duration: float = 3.0
    feathers_per_wing: int = 8
    fig12_amplitudes: tuple[float, ...] = (35.0, 25.0, 15.0)
    fig12_feathers: tuple[int, ...] = (1, 2, 3)
    n_out: int = 601
    method: str = "bdf"
    rtol: float = 1e-6
    atol: float = 1e-9
    max_steps: int = 100000
    max_abs: float = 1e12
    scenario_options: dict[str, dict[str, float]] = field(default_factory=dict)
    linearize_at: str = "initial state, nominal inputs"
    vehicle_file: str | None = None
    overrides: dict[str, float] = field(default_factory=dict)
    sensitivity_keys: tuple[str, ...] = SENSITIVITY_KEYS
    sensitivity_steps: tuple[float, ...] = (-0.5, 0.5)

    @classmethod
    def quick(cls, **kw: Any) -> PaperSetup:
        """A short configuration for tests: 1.5 s, a coarser grid, two sensitivity keys."""
        base: dict[str, Any] = {"duration": 1.5, "n_out": 301,
                                "sensitivity_keys": QUICK_SENSITIVITY_KEYS}
        base.update(kw)
        return cls(**base)

    # -- values ---------------------------------------------------------------------------
    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first inconsistent value."""
        def bad(name: str, why: str) -> ParameterError:
            return ParameterError(f"paper.{name} = {getattr(self, name)!r}: {why}",
                                  parameter=f"paper.{name}")

        for name in ("gust_length_m", "duration", "rtol", "atol", "max_abs"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise bad(name, "must be a finite number > 0")
        if self.airspeed is not None and not (math.isfinite(self.airspeed) and self.airspeed > 0):
            raise bad("airspeed", "must be > 0 (or None for the vehicle's flight.speed)")
        if not 0 <= self.gust_t_start < self.duration:
            raise bad("gust_t_start", f"must be in [0, duration = {self.duration:g})")
        if self.gust_side not in ("l", "r"):
            raise bad("gust_side", "must be 'l' or 'r'")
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

    def gust(self, params: VehicleParameters, amplitude: float | None = None) -> OneMinusCosineGust:
        """The 1-cosine gust of this setup (``amplitude`` m/s, default the setup's)."""
        return OneMinusCosineGust(self.gust_amplitude if amplitude is None else amplitude,
                                  length_m=self.gust_length_m,
                                  airspeed=self.gust_airspeed(params),
                                  t_start=self.gust_t_start, hold=self.gust_hold)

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
    rebuilt, for runs that differ only in the setup: gust, duration, tolerances)."""

    def __init__(self) -> None:
        self._v: dict[tuple[Any, ...], Vehicle] = {}
        self.build_s = 0.0
        self.n_built = 0

    def get(self, params: VehicleParameters, feathers_per_wing: int) -> Vehicle:
        # a vehicle without feathers does not depend on the feather.* values
        key = (feathers_per_wing, tuple((p.key, p.value) for p in params
                                        if feathers_per_wing or p.section != "feather"))
        if key not in self._v:
            t0 = time.perf_counter()
            self._v[key] = Vehicle.build(params, feathers_per_wing=feathers_per_wing)
            self.build_s += time.perf_counter() - t0
            self.n_built += 1
        return self._v[key]


@dataclass
class ScenarioRun:
    """One simulated scenario, complete or not (``result`` holds the data up to its stop)."""

    name: str
    description: str
    feathers_per_wing: int
    t_end: float
    result: SimulationResult
    wall_s: float
    inputs: dict[str, str] = field(default_factory=dict)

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
        return np.asarray(self.result.t), np.asarray(self.result[name], dtype=float)

    def peak(self, name: str) -> float:
        y = np.asarray(self.result[name], dtype=float)
        y = y[np.isfinite(y)]
        return float(np.max(np.abs(y))) if y.size else float("nan")

    def status_dict(self) -> dict[str, Any]:
        return {"status": self.status, "status_text": self.status_text,
                "message": self.message, "t_stop": self.t_stop, "t_end": self.t_end,
                "n_points": int(self.result.t.size), "complete": self.complete,
                "feathers_per_wing": self.feathers_per_wing, "wall_s": self.wall_s,
                "description": self.description}


def run_scenario(name: str, setup: PaperSetup, params: VehicleParameters,
                 cache: VehicleCache | None = None) -> ScenarioRun:
    """Simulate one of :data:`SCENARIOS` (never raises on numerical failure)."""
    if name not in SCENARIOS:
        raise ParameterError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}",
                             parameter="scenario")
    cache = cache or VehicleCache()
    n = 0 if name in ("gust_no_gms", "heave_no_gms") else setup.feathers_per_wing
    v = cache.get(params, n)
    side = setup.gust_side
    inputs: dict[str, Any] = {}
    described: dict[str, str] = {}
    if name in ("gust_gms", "gust_no_gms"):
        g = setup.gust(params)
        inputs = v.gust_inputs(g, side=side)
        described = {k: repr(g) for k in inputs}
    elif name in ("heave_gms", "heave_no_gms"):
        g = setup.gust(params)
        for wing_side in ("l", "r"):
            inputs.update(v.gust_inputs(g, side=wing_side))
        described = {k: repr(g) for k in inputs}
    elif name == "fig12":
        for i, amp in zip(setup.fig12_feathers, setup.fig12_amplitudes, strict=True):
            g = setup.gust(params, amp)
            one = v.gust_inputs(g, side=side, feathers=[i], wing_load=False)
            inputs.update(one)
            described.update({k: repr(g) for k in one})
    opts: dict[str, Any] = {"method": setup.method, "rtol": setup.rtol, "atol": setup.atol,
                            "max_steps": setup.max_steps, "max_abs": setup.max_abs}
    for k, val in setup.scenario_options.get(name, {}).items():
        if k not in opts or k == "method":
            raise ParameterError(f"paper.scenario_options[{name!r}]: unknown option {k!r}; "
                                 f"known: max_steps, max_abs, rtol, atol",
                                 parameter="paper.scenario_options")
        opts[k] = int(val) if k == "max_steps" else float(val)
    t0 = time.perf_counter()
    with _capture_c_stderr() as c_err:
        r = v.simulate(setup.duration, inputs=inputs, n_out=setup.n_out, **opts)
    wall = time.perf_counter() - t0
    if r.status != 0 and c_err:
        r.message = _failure_detail(r.message, c_err[0])
    return ScenarioRun(name, SCENARIOS[name], n, setup.duration, r, wall, described)


# ------------------------------------------------------------------------------------------
def _finite(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(float(x)) else None


def _sway(run: ScenarioRun) -> float | None:
    """Body-axis sway velocity at the end of a run (``p_body.My / body.mass``)."""
    res = run.result
    if "p_body.My" not in res.state_names or res.model is None:
        return None
    try:
        m = res.model.param("body.m")
    except BondGraphError:
        return None
    return _finite(float(res["p_body.My"][-1]) / m)


def headline_numbers(runs: Mapping[str, ScenarioRun], setup: PaperSetup) -> dict[str, Any]:
    """The numbers of the paper's Section 4 from the simulated scenarios (peaks over each
    run's data; a number from an incomplete run is flagged in ``incomplete``)."""
    out: dict[str, Any] = {}
    incomplete: list[str] = []
    if "gust_no_gms" in runs and "gust_gms" in runs:
        a, b = runs["gust_no_gms"], runs["gust_gms"]
        z0, z1 = a.peak("body.z"), b.peak("body.z")
        out["z_no_gms_m"] = _finite(z0)
        out["z_gms_m"] = _finite(z1)
        r0, r1 = a.peak("body.roll"), b.peak("body.roll")
        out["roll_no_gms_rad"] = _finite(r0)
        out["roll_gms_rad"] = _finite(r1)
        # peaks over different time windows are not comparable: no mitigation then
        both = a.complete and b.complete
        out["mitigation_pct"] = _finite(100.0 * (1.0 - z1 / z0)) if both and z0 > 0 else None
        out["roll_mitigation_pct"] = _finite(100.0 * (1.0 - r1 / r0)) if both and r0 > 0 \
            else None
        out["mitigation_note"] = "" if both else (
            "not computed: " + ", ".join(f"{r.name} stopped at t = {r.t_stop:.4g} s"
                                         for r in (a, b) if not r.complete))
        for tag, r in (("no_gms", a), ("gms", b)):
            z = np.asarray(r.result["body.z"], dtype=float)
            out[f"z_up_{tag}_m"] = _finite(float(np.max(z))) if z.size else None
            out[f"z_final_{tag}_m"] = _finite(float(z[-1])) if z.size else None
            out[f"z_peak_time_{tag}_s"] = _finite(float(r.result.t[int(np.argmax(np.abs(z)))])) \
                if z.size else None
            out[f"sway_velocity_final_{tag}_m_s"] = _sway(r)
            out[f"roll_final_{tag}_rad"] = _finite(float(r.result["body.roll"][-1]))
        out["wing_load_peak_no_gms_N"] = _finite(a.peak(f"wing_{setup.gust_side}.load"))
        out["wing_load_peak_gms_N"] = _finite(b.peak(f"wing_{setup.gust_side}.load"))
        out["forward_velocity_final_no_gms_m_s"] = _finite(
            float(a.result["body.forward_velocity"][-1]))
        out["forward_velocity_final_gms_m_s"] = _finite(
            float(b.result["body.forward_velocity"][-1]))
        l0, l1 = out["wing_load_peak_no_gms_N"], out["wing_load_peak_gms_N"]
        out["load_mitigation_pct"] = _finite(100.0 * (1.0 - l1 / l0)) \
            if both and l0 and l1 is not None else None
        incomplete += [r.name for r in (a, b) if not r.complete]
    if "heave_no_gms" in runs and "heave_gms" in runs:
        a, b = runs["heave_no_gms"], runs["heave_gms"]
        z0, z1 = a.peak("body.z"), b.peak("body.z")
        out["z_heave_no_gms_m"] = _finite(z0)
        out["z_heave_gms_m"] = _finite(z1)
        both = a.complete and b.complete
        out["heave_mitigation_pct"] = _finite(100.0 * (1.0 - z1 / z0)) \
            if both and z0 > 0 else None
        incomplete += [r.name for r in (a, b) if not r.complete]
    if "fig12" in runs:
        r = runs["fig12"]
        peaks = [r.peak(f"wing_{setup.gust_side}.f{i}.coil_current")
                 for i in setup.fig12_feathers]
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
    if "free" in runs:
        r = runs["free"]
        t, cs = r.series(f"mech_{setup.gust_side}.crank_speed")
        half = t >= 0.5 * t[-1] if t.size > 1 else np.ones_like(t, dtype=bool)
        mean_cs = float(np.mean(cs[half])) if cs.size else float("nan")
        _, th = r.series(f"mech_{setup.gust_side}.theta")
        out["crank_speed_mean_rad_s"] = _finite(mean_cs)
        out["flapping_frequency_hz"] = _finite(abs(mean_cs) / (2 * math.pi))
        out["flapping_amplitude_rad"] = _finite(0.5 * float(np.ptp(th))) if th.size else None
        out["wing_omega_max_rad_s"] = _finite(r.peak(f"wing_{setup.gust_side}.omega"))
        out["z_free_m"] = _finite(r.peak("body.z"))
        if not r.complete:
            incomplete.append(r.name)
    out["incomplete"] = incomplete
    return out


# ------------------------------------------------------------------------------------------
@dataclass
class Linearization:
    """Fig. 17 (SISO gust -> wing load) and the paper's A, B, C (all controllable inputs to
    their conjugate outputs), linearized at the initial state and nominal inputs."""

    siso: LinearModel | None = None
    full: LinearModel | None = None
    poles: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    zeros: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    counts: dict[str, int] = field(default_factory=dict)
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
        v = cache.get(params, setup.feathers_per_wing)
        lz.siso = v.linearize(inputs=[lz.input], outputs=[lz.output])
        lz.full = v.linearize(inputs=v.controllable_inputs, outputs=v.conjugate_outputs)
        lz.poles = lz.siso.poles()
        lz.counts = lz.siso.pole_counts()
        lz.zeros = lz.siso.zeros()
        lz.step_t = np.linspace(0.0, setup.duration, setup.n_out)
        lz.step_y = step_response(lz.siso, lz.step_t)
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


HEADLINE_SCENARIOS = ("gust_no_gms", "gust_gms", "fig12")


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
        runs = {n: run_scenario(n, moved, params, cache) for n in HEADLINE_SCENARIOS}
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

    @property
    def complete(self) -> bool:
        return all(r.complete for r in self.runs.values()) and self.linear.ok

    def notes(self) -> list[str]:
        """One line per scenario that did not finish (empty when all did)."""
        out = [r.note for r in self.runs.values() if not r.complete]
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
        h["poles_origin"] = lin.counts.get("origin")
        h["poles_lhp"] = lin.counts.get("lhp")
        h["unstable"] = (lin.counts.get("rhp", 0) > 0) if lin.ok else None
        h["max_pole_real"] = _finite(float(np.max(lin.poles.real))) if lin.poles.size else None
        h["step_final"] = _finite(float(lin.step_y[-1])) if lin.step_y.size else None
        h["step_max_abs"] = _finite(float(np.max(np.abs(lin.step_y)))) \
            if lin.step_y.size else None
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


def motor_speed_limits(params: VehicleParameters) -> dict[str, float | None]:
    """The motor's steady speed against its own damping only, ``k V / (k^2 + R b)``, and
    the crank speed it gives through the gear: the ceiling of the flapping rate."""
    k, v = params["motor.torque_constant"], params["motor.voltage"]
    r, b, n = params["motor.resistance"], params["motor.damping"], params["motor.gear_ratio"]
    w = k * v / (k * k + r * b)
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
            "timings_s": dict(v.timings)}


def run_paper(setup: PaperSetup | None = None, *, sensitivity_study: bool = True,
              progress: bool | None = None,
              log: Callable[[str], None] | None = None) -> PaperResults:
    """Run every scenario, the linearizations and (``sensitivity_study``) the sensitivity.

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
    runs: dict[str, ScenarioRun] = {}
    for name in SCENARIOS:
        runs[name] = run_scenario(name, setup, params, cache)
        timings[f"simulate {name}"] = runs[name].wall_s
        r = runs[name]
        say(f"{name}: {r.status_text} in {r.wall_s:.2f} s"
            + ("" if r.complete else f" (stopped at t = {r.t_stop:.4g} s)"))
    lin = run_linearization(setup, params, cache)
    timings["linearize"] = lin.wall_s
    say(f"linearization: {'ok' if lin.ok else lin.error} in {lin.wall_s:.2f} s")
    vehicles = {}
    for n in sorted({0, setup.feathers_per_wing}):
        vehicles[str(n)] = vehicle_info(cache.get(params, n))
    timings["build vehicles (base)"] = cache.build_s
    headline = headline_numbers(runs, setup)
    headline.update(motor_speed_limits(params))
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
    return PaperResults(setup, params, runs, lin, headline, rows, vehicles, timings)


def base_metrics(res: PaperResults) -> dict[str, float | None]:
    """The headline numbers of the base run, as in the sensitivity rows."""
    return {m: res.headline.get(m) for m in METRICS}


__all__ = ["HEADLINE_SCENARIOS", "METRICS", "PAPER", "QUICK_SENSITIVITY_KEYS", "SCENARIOS",
           "SENSITIVITY_KEYS", "SETUP_REASONS", "Linearization", "PaperResults", "PaperSetup",
           "ScenarioRun", "SensitivityRow", "VehicleCache", "base_metrics", "headline_numbers",
           "run_linearization", "run_paper", "run_scenario", "sensitivity", "step_response",
           "vehicle_info"]
