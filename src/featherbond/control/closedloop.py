"""The designs on the nonlinear flying vehicle: a digital controller in the loop, gusts,
and the measures of the comparison.

Configurations (:data:`CONFIGURATIONS`):

``no_gms``
    The vents held shut (``gms = 0``), the feathers commanded nothing; trimmed so.
``passive``
    The paper's GMS: the vents act, each feather's local loop (its PZT read, its coil
    assisting) works alone; no bias, no central controller; trimmed with the vents acting.
``lqr``, ``h2``, ``hybrid``
    The biased trim of the design plant, the vents acting, the digital controller
    (:class:`DigitalController`) setting every feather's current command and the elevator
    at the sample rate through a zero-order hold. The commands are clipped to what the
    hardware takes (the amplifier's current limit less nothing: the bias is part of the
    command; the elevator to +-20 deg); the feathers' amplifiers saturate on their own
    (``V_max``, ``I_max`` of the vehicle file), inside the plant.

The gust: a world-frame 1-cosine field (MIL-F-8785C, returning to zero, ``length_m``
from onset to peak) met at ``t_start``, sampled at every strip and feather station.
Deviations are taken from the undisturbed flight of the same trim, which is the trim's
straight glide (the trim is an equilibrium to 1e-10; :func:`undisturbed_check` runs it).

Measures of one run (:func:`measures`): ``root_load_peak_Nm`` (the peak over time and both
wings of the aerodynamic root moment's excursion from the trim), ``deviation_z_m``,
``roll_rad``, ``load_factor_peak`` (peak ``|n - n_trim|``), ``settling_s`` (from the gust's
onset until the root load's excursion stays within 5 % of its peak; ``None`` when it
does not within the run), ``actuator_power_peak_W`` and ``actuator_energy_J`` (all
feathers' coil power, its peak and its integral above the trim's), ``saturation_s`` (time
with any amplifier saturated or any command clipped).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sl

from ..bondgraph import SampledFeedback, simulate, simulate_sampled
from ..flight.trim import glide_trim, trim_model
from ..flight.vehicle import FlyingVehicle
from ..gusts import GustField, OneMinusCosineGust
from .design import ELEVATOR_LIMIT, Design
from .errors import ControlDesignError
from .plant import DesignPlant

CONFIGURATIONS = ("no_gms", "passive", "lqr", "h2", "hybrid")
GUST_START = 0.2  # s
GUST_LENGTH = 2.0  # m, onset to peak (the flight cases' default)
DURATION = 2.0  # s


class DigitalController:
    """A design's observer discretized with a zero-order hold at period ``T``, as a
    sampled law for :func:`~featherbond.bondgraph.simulate_sampled`.

    Each sample: the command ``u_k = u0 - K(s_k) x^_k`` (clipped: the feathers' total
    current to the amplifier's limit, the elevator to +-20 deg), then the estimate
    ``x^_{k+1} = Phi x^_k + Gu (u_k - u0) + Gy (y_k - y0)`` with the command actually
    applied. The hybrid's schedule ``s_k`` follows the gust estimate's decaying peak.

    Parameters
    ----------
    plant : DesignPlant
        The design plant (its trim, signal names and sample period).
    d : Design
        The design to run.
    """

    def __init__(self, plant: DesignPlant, d: Design) -> None:
        self.plant, self.design = plant, d
        T = plant.spec.period
        a = d.Ah - d.L @ d.Ch
        b = np.hstack([d.Bh - d.L @ d.Dh, d.L])
        n, m = b.shape
        big = sl.expm(np.block([[a, b], [np.zeros((m, n + m))]]) * T)
        self.phi, gam = big[:n, :n], big[:n, n:]
        nu = d.Bh.shape[1]
        self.gu, self.gy = gam[:, :nu], gam[:, nu:]
        self.T = T
        sysm = plant.vehicle.system
        self.iy = np.array([sysm.outputs.index(nm) for nm in plant.measured])
        lim = plant.vehicle.params["feather.amplifier_current_limit"]
        lo, hi = [], []
        for nm in plant.inputs:
            if nm.endswith(".i_cmd"):
                lo.append(-lim)
                hi.append(lim)
            elif nm == "tail.elevator":
                lo.append(-ELEVATOR_LIMIT)
                hi.append(ELEVATOR_LIMIT)
            elif nm.endswith(".F_link"):
                lo.append(-2.0)
                hi.append(2.0)
            else:
                vmax = 7.4  # SmartBird's battery (reference.md)
                lo.append(-vmax)
                hi.append(vmax)
        self.lo, self.hi = np.array(lo), np.array(hi)
        self.reset()

    def reset(self) -> None:
        """Back to the trim: zero estimate, schedule at its low end."""
        self.x = np.zeros(self.phi.shape[0])
        self.peak = 0.0
        self.log: dict[str, list[float]] = {"t": [], "schedule": [], "gust_estimate": [],
                                            "clipped": []}

    def schedule(self) -> float:
        d = self.design
        if d.K_low is None or d.gust_row is None:
            return 1.0
        w_hat = float(d.gust_row @ self.x)
        h = self.plant.spec.hybrid
        self.peak = max(abs(w_hat), self.peak * math.exp(-self.T / h["estimate_time_constant_s"]))
        self.log["gust_estimate"].append(w_hat)
        return float(np.clip((self.peak - h["lqr_up_to"]) / (h["h2_from"] - h["lqr_up_to"]),
                             0.0, 1.0))

    def __call__(self, t: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        s = self.schedule()
        u = self.plant.u0 - self.design.gain(s) @ self.x
        uc = np.clip(u, self.lo, self.hi)
        self.log["t"].append(t)
        self.log["schedule"].append(s)
        self.log["clipped"].append(float(np.any(uc != u)))
        dy = y[self.iy] - self.plant.y0
        self.x = self.phi @ self.x + self.gu @ (uc - self.plant.u0) + self.gy @ dy
        return uc


@dataclass
class Start:
    """A configuration's start: its model, trim state and fixed inputs."""

    config: str
    model: Any
    x0: np.ndarray
    inputs: dict[str, float]
    y0: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)


def starts(plant: DesignPlant) -> dict[str, Start]:
    """The trims every configuration starts from (module docstring)."""
    fv = plant.vehicle
    out: dict[str, Start] = {}
    for cfg, vents in (("no_gms", "shut"), ("passive", "active")):
        tr = glide_trim(fv, plant.spec.design_point["speed"], vents=vents)
        if not tr.converged:
            raise ControlDesignError(f"the {cfg} trim did not converge ({tr.status}, "
                                     f"residual {tr.residual:.3g})", parameter="design_point")
        m = trim_model(fv, vents)
        fixed = {"tail.elevator": tr.elevator_rad, "motor_l.V": 0.0, "motor_r.V": 0.0}
        out[cfg] = Start(cfg, m, tr.x, fixed, m.output(tr.x, tr.u))
    tr = plant.trim
    fixed = {"motor_l.V": 0.0, "motor_r.V": 0.0, **plant.held,
             "tail.elevator": tr.elevator_rad}
    y0 = plant.model.output(tr.x, tr.u)
    for cfg in ("lqr", "h2", "hybrid"):
        out[cfg] = Start(cfg, plant.model, tr.x, dict(fixed), y0)
    return out


def gust_field(plant: DesignPlant, amplitude: float, length_m: float = GUST_LENGTH,
               t_start: float = GUST_START) -> GustField:
    """The 1-cosine world-vertical gust field of the comparison."""
    v = plant.spec.design_point["speed"]
    return GustField(OneMinusCosineGust(amplitude, length_m, v, t_start=t_start, hold=False),
                     speed=v)


def run(plant: DesignPlant, start: Start, design: Design | None, amplitude: float, *,
        duration: float = DURATION, length_m: float = GUST_LENGTH,
        rtol: float = 1e-6, uniform: bool = False) -> tuple[Any, DigitalController | None]:
    """One gust run of one configuration; returns the simulation result (with its
    status) and the controller (its log), ``None`` for the unactuated configurations.

    ``uniform=True`` gives every wind input the same gust of time (the whole vehicle in
    it at once, as the design plant's ``w``) instead of the world-frame field."""
    fv: FlyingVehicle = plant.vehicle
    gusts: dict[str, Any] = {}
    if amplitude != 0 and uniform:
        v = plant.spec.design_point["speed"]
        g = OneMinusCosineGust(amplitude, length_m, v, t_start=GUST_START, hold=False)
        gusts = {n: g for n in fv.system.inputs if n.split(".")[-1].startswith("gust")}
    elif amplitude != 0:
        gusts = fv.field_inputs(gust_field(plant, amplitude, length_m))
    atol = fv.atol(1e-8)
    if design is None:
        res = simulate(start.model, (0.0, duration), x0=start.x0,
                       inputs={**gusts, **start.inputs}, rtol=rtol, atol=atol, n_out=501)
        return res, None
    ctrl = DigitalController(plant, design)
    fixed = {k: v for k, v in start.inputs.items() if k not in plant.inputs}
    law = SampledFeedback(plant.spec.period, tuple(plant.inputs), ctrl,
                          description=f"{design.name} controller",
                          initial=tuple(float(v) for v in plant.u0))
    res = simulate_sampled(start.model, (0.0, duration), law, x0=start.x0,
                           inputs={**gusts, **fixed}, rtol=rtol, atol=atol)
    return res, ctrl


def measures(plant: DesignPlant, start: Start, res: Any,
             ctrl: DigitalController | None, t_gust: float = GUST_START) -> dict[str, Any]:
    """The measures of one run (module docstring); ``status`` says whether the run
    finished (a diverged or failed run keeps its partial measures, flagged)."""
    o = plant.vehicle.system.outputs
    y0 = start.y0

    def dev(name: str) -> np.ndarray:
        return np.asarray(res[name]) - y0[o.index(name)]

    t = np.asarray(res.t)
    if t.size < 2:
        return {"status": f"failed: {res.message}"}
    z_und = y0[o.index("cm_z")] + y0[o.index("cm_vz")] * t
    dn = np.abs(dev("load_factor"))
    root = np.maximum(np.abs(dev("root_moment_l")), np.abs(dev("root_moment_r")))
    coil = [n for n in o if n.endswith(".coil_power")]
    sat = [n for n in o if n.endswith(".saturated")]
    power = np.sum([np.asarray(res[n]) for n in coil], axis=0) if coil else np.zeros_like(t)
    p_trim = float(sum(y0[o.index(n)] for n in coil)) if coil else 0.0
    sat_any = (np.sum([np.asarray(res[n]) for n in sat], axis=0) > 0.5) if sat else \
        np.zeros(t.size, bool)
    if ctrl is not None and ctrl.log["t"]:
        clipped = np.interp(t, ctrl.log["t"], ctrl.log["clipped"], right=0.0) > 0.5
        sat_any = sat_any | clipped
    peak = float(np.max(dn))
    root_peak = float(np.max(root))
    over = np.flatnonzero(root > 0.05 * root_peak) if root_peak > 0 else np.array([], int)
    settled = None
    if over.size and over[-1] < t.size - 1:
        settled = float(t[over[-1] + 1] - t_gust)
    elif not over.size:
        settled = 0.0
    dt = np.diff(t)
    out = {
        "status": "ok" if res.success else ("diverged" if res.status == 1 else "failed")
        + ("" if res.success else f": {res.message}"),
        "t_end_s": float(t[-1]),
        "root_load_peak_Nm": root_peak,
        "deviation_z_m": float(np.max(np.abs(np.asarray(res["cm_z"]) - z_und))),
        "roll_rad": float(np.max(np.abs(dev("body.roll")))),
        "load_factor_peak": peak,
        "settling_s": settled,
        "actuator_power_peak_W": float(np.max(np.abs(power))),
        "actuator_energy_J": float(np.sum(0.5 * (power[1:] + power[:-1] - 2 * p_trim) * dt)),
        "saturation_s": float(np.sum(dt * sat_any[:-1])),
        "trim_power_W": p_trim,
    }
    if ctrl is not None and ctrl.design.K_low is not None and ctrl.log["schedule"]:
        out["schedule_peak"] = float(np.max(ctrl.log["schedule"]))
    return out


def linear_run(plant: DesignPlant, design: Design, amplitude: float, *,
               duration: float = DURATION, length_m: float = GUST_LENGTH,
               substeps: int = 20) -> dict[str, np.ndarray]:
    """The same digital loop on the linear design plant in the uniform gust: the plant
    stepped exactly for the held command and with the gust at each sub-step's midpoint
    (``substeps`` per sample). Returns ``t`` (the samples) and ``z`` (the performance
    outputs' deviations, rows in ``plant.performance`` order)."""
    ctrl = DigitalController(plant, design)
    v = plant.spec.design_point["speed"]
    g = OneMinusCosineGust(amplitude, length_m, v, t_start=GUST_START, hold=False)
    T = plant.spec.period
    h = T / substeps
    n, nu = plant.Bu.shape
    B = np.hstack([plant.Bu, plant.Bw])
    big = sl.expm(np.block([[plant.A, B], [np.zeros((nu + 1, n + nu + 1))]]) * h)
    phi, gu, gw = big[:n, :n], big[:n, n:n + nu], big[:n, n + nu:]
    x = np.zeros(n)
    ts, zs = [], []
    k_end = int(round(duration / T))
    u = np.zeros(nu)
    for k in range(k_end + 1):
        t = k * T
        w0 = float(g(np.array([t]))[0])
        # the outputs at the sample, with the command held before it (as the vehicle's)
        y = plant.Cy @ x + plant.Dyu @ u + plant.Dyw.ravel() * w0
        ts.append(t)
        zs.append(plant.Cz @ x + plant.Dzu @ u + plant.Dzw.ravel() * w0)
        du = ctrl.design.gain(ctrl.schedule()) @ ctrl.x
        u = np.clip(plant.u0 - du, ctrl.lo, ctrl.hi) - plant.u0
        ctrl.x = ctrl.phi @ ctrl.x + ctrl.gu @ u + ctrl.gy @ y
        for j in range(substeps):
            wm = float(g(np.array([t + (j + 0.5) * h]))[0])
            x = phi @ x + gu @ u + gw.ravel() * wm
    return {"t": np.array(ts), "z": np.array(zs).T}


def undisturbed_check(plant: DesignPlant, start: Start, design: Design | None,
                      duration: float = 0.5) -> float:
    """The largest excursion of the load factor from its trim value over an undisturbed
    run of the configuration (the trim is an equilibrium: this is ~0)."""
    res, ctrl = run(plant, start, design, 0.0, duration=duration)
    m = measures(plant, start, res, ctrl)
    return float(m.get("load_factor_peak", math.inf))


def timed(fn: Any, *a: Any, **kw: Any) -> tuple[Any, float]:
    """``fn(*a, **kw)`` and its wall time (s)."""
    t0 = time.perf_counter()
    out = fn(*a, **kw)
    return out, time.perf_counter() - t0
