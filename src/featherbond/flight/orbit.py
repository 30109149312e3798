"""Flapping flight as a periodic orbit: shooting, Newton on the monodromy, Floquet.

The motor-driven vehicle is autonomous: its period ``T`` is unknown, and one Floquet
multiplier of any orbit is 1 (the phase). The shooting integrates ``dx/dtau = T f(x, u)``
over ``tau in [0, 1]`` (CasADi's CVODES with forward sensitivities, so the Jacobian is
exact) and solves, by Newton's method with a line search::

    x_k(1) - x_k(0) = 2 pi [k a crank angle] or 0      every state but xn, yn, zn, psi
    (xn(1) - xn(0)) / T = V                            the mean forward speed

for the start state (its crank angles fixed at 0: the phase condition), the period ``T``,
the motors' voltage and the elevator. The Floquet multipliers are the eigenvalues of the
monodromy matrix ``d x(1) / d x(0)`` over the same states (the crank angles included);
one sits at 1. The forward velocity over the period (the paper's Fig. 16) comes with the
result.

The drive. With the vehicle file's motors and gear (crank torque at stall
``k V / (R_a n) = 0.10 N m``) the crank cannot turn against the hinge moment of wings
that carry the weight (about 3 N m per wing at mid-span): the wings stop at the top of
their stroke. The flapping orbit therefore needs a stronger reduction; :data:`GEAR_RATIO`
(1:100) is the default of :func:`flapping_vehicle`, an override of ``motor.gear_ratio``.
Even then the two motors' best electrical power ``2 V^2 / (4 R_a) = 5.1 W`` is below what
level flight takes (``m g V / (L/D)``, about 6 W at 8 m/s): the orbits found descend.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..bondgraph.errors import ParameterError, SimulationError
from ..uav import VehicleParameters
from .trim import FREE, LATERAL, LONGITUDINAL, state_at
from .vehicle import FlyingVehicle

#: the crank reduction the orbit needs (see the module docstring)
GEAR_RATIO = 0.01
CRANKS = ("x_mech_l.phi", "x_mech_r.phi")


def flapping_vehicle(params: VehicleParameters | None = None, strips: int = 8,
                     feathers_per_wing: int = 0, *, gear_ratio: float = GEAR_RATIO,
                     lag: str | None = None,
                     overrides: Mapping[str, float] | None = None) -> FlyingVehicle:
    """The vehicle in flapping mode with the crank reduction ``gear_ratio``."""
    return FlyingVehicle.build(params, feathers_per_wing, strips, mode="flap", lag=lag,
                               overrides={"motor.gear_ratio": gear_ratio, **(overrides or {})})


@dataclass
class OrbitResult:
    """The outcome of the shooting: never a bare number.

    Attributes
    ----------
    status : str
        ``"converged"``, ``"max_iterations"``, ``"stalled"`` or ``"integration_failed"``.
    residual : float
        Max norm of the shooting equations at the last iterate.
    x0 : numpy.ndarray
        Start state of the last iterate (crank angles 0).
    period_s, voltage_V, elevator_rad, speed_m_s : float
    climb_rate_m_s : float
        Mean vertical world speed over the period (negative: descending).
    multipliers : numpy.ndarray
        Floquet multipliers (complex), sorted by modulus, largest first.
    t, forward_velocity : numpy.ndarray
        The torso's forward velocity over one period.
    multiplier_groups : list of str
        Per multiplier, the states it lives on (largest participation): "lateral",
        "longitudinal" or "drive" (crank and motors; the phase's 1 is there).
    """

    status: str
    residual: float
    x0: np.ndarray
    period_s: float
    voltage_V: float
    elevator_rad: float
    speed_m_s: float
    climb_rate_m_s: float = math.nan
    multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    forward_velocity: np.ndarray = field(default_factory=lambda: np.zeros(0))
    iterations: int = 0
    history: list[float] = field(default_factory=list)
    seconds: float = 0.0
    multiplier_groups: list[str] = field(default_factory=list)

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    @property
    def max_multiplier(self) -> float:
        """The largest modulus among the multipliers other than the phase's 1."""
        m = np.asarray(self.multipliers)
        if m.size == 0:
            return math.nan
        k = int(np.argmin(np.abs(m - 1.0)))
        rest = np.delete(m, k)
        return float(np.max(np.abs(rest))) if rest.size else math.nan

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status, "residual": self.residual, "period_s": self.period_s,
                "voltage_V": self.voltage_V, "elevator_rad": self.elevator_rad,
                "speed_m_s": self.speed_m_s, "climb_rate_m_s": self.climb_rate_m_s,
                "floquet_multipliers": [[float(z.real), float(z.imag)]
                                        for z in np.asarray(self.multipliers)],
                "floquet_max_abs": self.max_multiplier,
                "floquet_groups": list(self.multiplier_groups), "iterations": self.iterations}


class _Shooting:
    """``(x0, p) -> x(1)`` with ``p = (T, voltage, elevator)`` (CVODES on
    ``dx/dtau = T f``), and its Jacobians by forward differences of such runs: one run
    per unknown, far cheaper here than CasADi's forward sensitivities of the stiff
    model (the motors' electrical pole is 5100 1/s)."""

    def __init__(self, fv: FlyingVehicle, rtol: float) -> None:
        sysm, m = fv.system, fv.model
        n = sysm.n_states
        x = ca.SX.sym("x", n)
        prm = ca.SX.sym("q", 3)
        u = ca.SX(ca.DM(sysm.u0))
        for s in ("motor_l.V", "motor_r.V"):
            u[sysm.inputs.index(s)] = prm[1]
        u[sysm.inputs.index("tail.elevator")] = prm[2]
        ode = prm[0] * m.f(x, u, 0.0, ca.DM(m.param_values))
        self.integ = ca.integrator("period", "cvodes", {"x": x, "p": prm, "ode": ode}, 0.0,
                                   1.0, {"reltol": rtol, "abstol": rtol * 1e-2,
                                         "max_num_steps": 200000})
        self.rel = 1e-6

    def __call__(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        return np.asarray(self.integ(x0=x, p=p)["xf"], dtype=float).ravel()

    def jacobians(self, x: np.ndarray, p: np.ndarray,
                  xf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        jx = np.zeros((x.size, x.size))
        jp = np.zeros((x.size, p.size))
        for i in range(x.size):
            d = self.rel * max(1.0, abs(x[i]))
            xt = x.copy()
            xt[i] += d
            jx[:, i] = (self(xt, p) - xf) / d
        for i in range(p.size):
            d = self.rel * max(1.0, abs(p[i]))
            pt = p.copy()
            pt[i] += d
            jp[:, i] = (self(x, pt) - xf) / d
        return jx, jp


def warm_start(fv: FlyingVehicle, speed: float = 8.0, voltage: float = 7.2,
               elevator: float = -0.07, t_warm: float = 12.0) -> tuple[np.ndarray, float]:
    """A start state and period from a run from gliding flight: the state at the last
    completed crank turn (its crank angles brought back to 0) and that turn's duration."""
    x0 = state_at(fv, (speed, 0.0, -0.1 * speed))
    r = fv.simulate(t_warm, x0=x0, n_out=int(t_warm * 400) + 1,
                    inputs={"tail.elevator": elevator, "motor_l.V": voltage,
                            "motor_r.V": voltage})
    if not r.success:
        raise SimulationError(f"warm-up of the flapping flight failed: {r.message}")
    phi = r["x_mech_l.phi"]
    turns = np.floor((phi - phi[0]) / (2 * np.pi))
    idx = np.nonzero(np.diff(turns) > 0)[0]
    if idx.size < 2:
        raise SimulationError("the crank did not complete two turns in the warm-up: the "
                              "drive cannot flap the wings (see flight.orbit)")
    i1, i0 = int(idx[-1]) + 1, int(idx[-2]) + 1
    x = r.y[:, i1].copy()
    st = fv.system.states
    base = x[st.index(CRANKS[0])]
    for c in CRANKS:
        x[st.index(c)] -= base
    for s in ("x_body.xn", "x_body.yn", "x_body.zn"):
        x[st.index(s)] = 0.0
    return x, float(r.t[i1] - r.t[i0])


def periodic_orbit(fv: FlyingVehicle, speed: float | None = None, *, voltage: float = 7.2,
                   elevator: float = -0.07, x0: np.ndarray | None = None,
                   period: float | None = None, tol: float = 1e-8, max_iter: int = 25,
                   rtol: float = 1e-10, n_out: int = 201) -> OrbitResult:
    """Find the flapping orbit at the mean forward speed ``speed`` by shooting.

    Parameters
    ----------
    fv : FlyingVehicle
        Built with ``mode="flap"`` (see :func:`flapping_vehicle`).
    speed : float, optional
        Mean forward world speed (m/s); default: that of the warm-up's last turn.
    voltage, elevator : float
        Starting values of the two unknown inputs (V, rad).
    x0, period : optional
        A start state and period (default: :func:`warm_start`).
    tol : float
        On the max norm of the shooting equations.
    max_iter : int
    rtol : float
        The integrator's relative tolerance.
    n_out : int
        Samples of the forward velocity over the period.

    Returns
    -------
    OrbitResult
    """
    if fv.mode != "flap":
        raise ParameterError("periodic_orbit needs a vehicle built with mode='flap'",
                             parameter="mode")
    if not fv.with_tail:
        raise ParameterError("periodic_orbit needs the tail's elevator", parameter="with_tail")
    t_start = time.perf_counter()
    if x0 is None or period is None:
        x0, period = warm_start(fv, voltage=voltage, elevator=elevator)
    sh = _Shooting(fv, rtol)
    st = fv.system.states
    keep = [i for i, s in enumerate(st) if s not in FREE]
    cranks = [st.index(c) for c in CRANKS]
    ixn = st.index("x_body.xn")
    free = [i for i in keep if i not in cranks]
    x = np.array(x0, dtype=float)
    for c in cranks:
        x[c] = 0.0
    p = np.array([period, voltage, elevator], dtype=float)
    shift = np.array([2 * np.pi if i in cranks else 0.0 for i in keep])
    if speed is None:
        xf = sh(x, p)
        speed = float((xf[ixn] - x[ixn]) / p[0])
    if not math.isfinite(speed) or speed <= 0:
        raise ParameterError(f"speed = {speed!r} must be positive", parameter="speed")

    def residual(xv: np.ndarray, pv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xf_ = sh(xv, pv)
        r_ = np.concatenate([xf_[keep] - xv[keep] - shift,
                             [(xf_[ixn] - xv[ixn]) / pv[0] - speed]])
        return r_, xf_

    history: list[float] = []
    status, it = "max_iterations", 0
    try:
        r, out = residual(x, p)
        while it < max_iter:
            norm = float(np.max(np.abs(r)))
            history.append(norm)
            if norm < tol:
                status = "converged"
                break
            it += 1
            xf = out
            jx, jp = sh.jacobians(x, p, xf)
            # d r / d (x_free, T, V, elevator)
            j = np.zeros((len(keep) + 1, len(free) + 3))
            jk = jx[np.ix_(keep, free)].copy()
            for col, i in enumerate(free):
                if i in keep:
                    jk[keep.index(i), col] -= 1.0
            j[:len(keep), :len(free)] = jk
            j[:len(keep), len(free):] = jp[keep, :]
            j[-1, :len(free)] = (jx[ixn, free] - np.eye(len(st))[ixn, free]) / p[0]
            j[-1, len(free):] = jp[ixn, :] / p[0]
            j[-1, len(free)] -= (xf[ixn] - x[ixn]) / p[0] ** 2
            step = np.linalg.lstsq(j, -r, rcond=1e-13)[0]
            lam, ok = 1.0, False
            while lam > 1e-4:
                xt, pt = x.copy(), p.copy()
                xt[free] += lam * step[:len(free)]
                pt += lam * step[len(free):]
                if pt[0] <= 0:
                    lam *= 0.5
                    continue
                rt, outt = residual(xt, pt)
                if np.all(np.isfinite(rt)) and np.linalg.norm(rt) < (1 - 1e-4 * lam) * \
                        np.linalg.norm(r):
                    x, p, r, out, ok = xt, pt, rt, outt, True
                    break
                lam *= 0.5
            if not ok:
                status = "stalled"
                break
        else:
            history.append(float(np.max(np.abs(r))))
            if history[-1] < tol:
                status = "converged"
    except RuntimeError:  # CVODES failed on an iterate
        return OrbitResult("integration_failed", math.inf, x, float(p[0]), float(p[1]),
                           float(p[2]), float(speed), iterations=it, history=history,
                           seconds=time.perf_counter() - t_start)
    norm = float(np.max(np.abs(r)))
    xf = out
    jx, _ = sh.jacobians(x, p, xf)
    mult, vecs = np.linalg.eig(jx[np.ix_(keep, keep)])
    order = np.argsort(-np.abs(mult))
    mult, vecs = mult[order], vecs[:, order]
    left = np.linalg.inv(vecs).T
    names = [st[i] for i in keep]
    groups = []
    for k in range(mult.size):
        pf = np.abs(left[:, k] * vecs[:, k])
        lat = sum(float(w) for nm, w in zip(names, pf, strict=True) if nm in LATERAL)
        lon = sum(float(w) for nm, w in zip(names, pf, strict=True) if nm in LONGITUDINAL)
        crank = sum(float(w) for nm, w in zip(names, pf, strict=True)
                    if nm in CRANKS or "motor" in nm)
        groups.append(max((("lateral", lat), ("longitudinal", lon), ("drive", crank)),
                          key=lambda q: q[1])[0])
    izn = st.index("x_body.zn")
    inputs = {"tail.elevator": p[2], "motor_l.V": p[1], "motor_r.V": p[1]}
    sim = fv.simulate(float(p[0]), x0=x, inputs=inputs, n_out=n_out, rtol=1e-9, atol=1e-11)
    return OrbitResult(status, norm, x, float(p[0]), float(p[1]), float(p[2]), float(speed),
                       float((xf[izn] - x[izn]) / p[0]), mult, sim.t, sim["u_b"], it, history,
                       time.perf_counter() - t_start, groups)
