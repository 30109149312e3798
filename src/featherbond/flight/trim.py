"""Gliding trim, its linearization and the classic flight modes.

Steady gliding (wings held, crankshaft clamped, motors off) is an equilibrium of the
vehicle's equations except for the position (``xn yn zn``) and heading (``psi``), which
grow or stay put, and the held crank angles (``phi' = 0`` identically). The trim solves
``x'_k = 0`` for every other state together with ``speed = V``, the unknowns being those
states and the elevator: a square system, solved by Newton's method on the compiled
model's ``f`` with CasADi's exact Jacobian and a backtracking line search. A result is
returned whatever happens (:class:`TrimResult`: status, residual, last iterate).

Modes: the linearization ``A = df/dx`` at the trim, without the position, heading and
held-crank rows (they are pure integrators, so the other eigenvalues are unchanged). Each
eigenvalue is assigned to the group of states with the largest participation factor
(``|w_i v_i|``, left and right eigenvectors: scale-free): longitudinal rigid body (surge,
heave, pitch rate, pitch), lateral (sway, roll rate, yaw rate, roll), feathers, motors,
unsteady lag. Longitudinal: the slowest oscillatory pair is the phugoid, the faster
roots the short period (two stable real roots with no second pair: the short period
overdamped, named as one mode with both roots). Lateral: the oscillatory pair is the
Dutch roll, the fastest real root the roll subsidence, the slowest the spiral.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..bondgraph import CompiledModel
from ..bondgraph.errors import ParameterError
from .vehicle import FlyingVehicle

#: states that are not part of the equilibrium (positions, heading, held crank)
FREE = ("x_body.xn", "x_body.yn", "x_body.zn", "x_body.psi")
LONGITUDINAL = ("p_body.Mx", "p_body.Mz", "p_body.Iy", "x_body.theta")
LATERAL = ("p_body.My", "p_body.Ix", "p_body.Iz", "x_body.phi")
#: default glide speed (m/s): the vehicle file's 5 m/s is below this glider's stall speed
#: (C_L = 1.36 needed against a C_L,max of about 0.9 of the strip law), 7 m/s is near it
#: with 8 feathers per wing (1.71 kg); at 8 m/s C_L is 0.5-0.65
GLIDE_SPEED = 8.0


@dataclass
class TrimResult:
    """The outcome of a trim: never a bare number.

    Attributes
    ----------
    status : str
        ``"converged"``, ``"max_iterations"`` or ``"stalled"`` (the line search failed).
    residual : float
        ``max |x'_k|`` over the trimmed states and ``|speed - V|`` at the last iterate.
    x : numpy.ndarray
        The last iterate's full state.
    elevator_rad, speed_m_s, gamma_rad, theta_rad, alpha_rad : float
        Elevator; speed; flight-path angle (positive climbing); pitch attitude (positive
        nose up, i.e. ``-x_body.theta`` in the body's ZYX angles with y left, z up);
        angle of attack.
    iterations : int
    u : numpy.ndarray
        The input vector at the trim.
    """

    status: str
    residual: float
    x: np.ndarray
    u: np.ndarray
    elevator_rad: float
    speed_m_s: float
    gamma_rad: float
    theta_rad: float
    alpha_rad: float
    iterations: int
    history: list[float] = field(default_factory=list)
    vents: str = "shut"

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status, "speed_m_s": self.speed_m_s,
                "gamma_rad": self.gamma_rad, "theta_rad": self.theta_rad,
                "alpha_rad": self.alpha_rad, "elevator_rad": self.elevator_rad,
                "residual": self.residual, "iterations": self.iterations}


def trim_model(fv: FlyingVehicle, vents: str = "shut") -> CompiledModel:
    """The compiled model a trim uses: ``vents="shut"`` holds every feather's vent shut
    (``gms = 0``, the feathers closed), ``"active"`` lets them act."""
    if vents not in ("shut", "active"):
        raise ParameterError(f"vents = {vents!r}: choose 'shut' or 'active'", parameter="vents")
    gms = [k for k in fv.model.params if k.endswith(".gms")]
    return fv.model.with_params({k: 0.0 if vents == "shut" else 1.0 for k in gms})


def _trim_functions(fv: FlyingVehicle, speed: float, m: CompiledModel,
                    fixed: Mapping[str, float] | None = None
                    ) -> tuple[ca.Function, list[int], int]:
    sysm = fv.system
    states = sysm.states
    held = [i for i, s in enumerate(states) if s in FREE or s.startswith("x_mech_")]
    keep = [i for i in range(len(states)) if i not in held]
    z = ca.SX.sym("z", len(keep) + 1)
    x0 = ca.DM(sysm.x0)
    xs = ca.SX(x0)
    for k, i in enumerate(keep):
        xs[i] = z[k]
    ui = sysm.inputs.index("tail.elevator")
    u = ca.SX(ca.DM(sysm.u0))
    for s in ("motor_l.V", "motor_r.V"):
        u[sysm.inputs.index(s)] = 0.0
    for name, value in (fixed or {}).items():
        u[sysm.inputs.index(name)] = float(value)
    u[ui] = z[-1]
    pv = ca.DM(m.param_values)
    f = m.f(xs, u, 0.0, pv)
    y = m.g(xs, u, 0.0, pv)
    inv = feather_invariants(fv, xs) - feather_invariants(fv, x0)
    res = ca.vertcat(f[keep], y[sysm.outputs.index("speed")] - speed, inv)
    F = ca.Function("trim_res", [z], [res, ca.jacobian(res, z), xs, u])
    return F, keep, ui


def feather_invariants(fv: FlyingVehicle, x: Any) -> Any:
    """The two conserved quantities of every feather, stacked (a CasADi column).

    Each feather's junction structure conserves, whatever the forces,
    ``q_spring + q_pzt_spring - n_l q_coil_spring`` (the linkage's assembly: the flap's
    travel through the linkage is shared by the spring and the stack) and
    ``n_p q_pzt_spring - q_pzt_cap - xi / R_p`` (the charge balance of the PZT's node:
    zero when the controller's integrator starts consistent with the stack, which makes
    its deflection estimate exact). Their Jacobian rows are the feathers' two neutral
    directions (the two zero eigenvalues per feather); a trim holds them at their
    initial values, so that the feathers' equilibrium is the physical one and not a
    member of the family that differs from it by an inconsistent estimator.
    """
    sysm, pv = fv.system, dict(zip(fv.model.params, fv.model.param_values, strict=True))
    st = sysm.states
    rows = []
    for side in ("l", "r"):
        for i in range(1, fv.feathers_per_wing + 1):
            pre = f"wing_{side}.f{i}"

            def q(kind: str, name: str, pre: str = pre) -> Any:
                return x[st.index(f"{kind}_{pre}.{name}")]

            rows.append(q("q", "spring") + q("q", "pzt_spring")
                        - pv[f"{pre}.n_l"] * q("q", "coil_spring"))
            rows.append(pv[f"{pre}.n_p"] * q("q", "pzt_spring") - q("q", "pzt_cap")
                        - q("x", "xi") / pv[f"{pre}.R_p"])
    return ca.vertcat(*rows) if rows else ca.DM(0, 1)


def _initial_guess(fv: FlyingVehicle, speed: float, alpha: float,
                   gamma: float) -> np.ndarray:
    """A state whose body velocity is ``(V cos a, 0, -V sin a)`` at pitch ``gamma + a``."""
    return state_at(fv, (speed * math.cos(alpha), 0.0, -speed * math.sin(alpha)),
                    pitch=gamma + alpha)


def state_at(fv: FlyingVehicle, velocity: Sequence[float],
             rates: Sequence[float] = (0.0, 0.0, 0.0), *, pitch: float = 0.0,
             roll: float = 0.0) -> np.ndarray:
    """The state of the (held-wing) vehicle whose torso moves at ``velocity`` (body axes,
    m/s) and turns at ``rates`` (rad/s), at pitch attitude ``pitch`` (nose up) and roll
    ``roll``; every other state at its initial value. The body's momentum states are the
    vehicle's generalized momenta (the engine reduces the parts' inertias into them):
    they are solved from the velocities, linear in them at a fixed configuration."""
    sysm, m = fv.system, fv.model
    x = np.array(sysm.x0, dtype=float)
    x[sysm.states.index("x_body.theta")] = -pitch
    x[sysm.states.index("x_body.phi")] = roll
    mom = [sysm.states.index(f"p_body.{k}") for k in ("Mx", "My", "Mz", "Ix", "Iy", "Iz")]
    vel = [sysm.outputs.index(k) for k in ("u_b", "v_b", "w_b", "p_b", "q_b", "r_b")]
    xs = ca.SX.sym("x", len(x))
    jac = ca.Function("jv", [xs], [ca.jacobian(m.g(xs, sysm.u0, 0.0, m.param_values), xs)])
    j = np.asarray(jac(x))[np.ix_(vel, mom)]
    target = np.array([*velocity, *rates], dtype=float)
    x[mom] = 0.0
    offset = m.output(x)[vel]
    x[mom] = np.linalg.solve(j, target - offset)
    return x


def glide_trim(fv: FlyingVehicle, speed: float | None = None, *, alpha_guess: float = 0.12,
               gamma_guess: float = -0.12, elevator_guess: float = 0.0, tol: float = 1e-10,
               max_iter: int = 60, vents: str = "shut",
               inputs: Mapping[str, float] | None = None) -> TrimResult:
    """Solve steady gliding at ``speed`` (default :data:`GLIDE_SPEED`).

    Parameters
    ----------
    fv : FlyingVehicle
        Built with ``mode="glide"``.
    speed : float, optional
        Flight speed (m/s).
    alpha_guess, gamma_guess, elevator_guess : float
        The starting point (rad).
    tol : float
        Stop when the residual (max norm) is below it.
    max_iter : int
    vents : {"shut", "active"}
        ``"shut"`` (default): the feathers closed (``gms = 0``), as a held glide is
        trimmed; ``"active"``: their vents act (the trim then also balances their opening).
    inputs : mapping, optional
        Input name -> value held during the trim (e.g. the feathers' bias currents
        ``wing_l.f1.i_cmd``); every other input but the elevator keeps its nominal value
        (the motors 0 V).

    Returns
    -------
    TrimResult
        With its status; read ``converged`` before using the numbers.

    Raises
    ------
    ParameterError
        For a vehicle that is not gliding, has no tail input, a non-positive speed, or
        ``inputs`` naming an input the vehicle does not have (or the elevator, which the
        trim solves for).
    """
    if fv.mode != "glide":
        raise ParameterError("glide_trim needs a vehicle built with mode='glide'",
                             parameter="mode")
    if not fv.with_tail:
        raise ParameterError("glide_trim needs the tail's elevator (with_tail=True)",
                             parameter="with_tail")
    v = GLIDE_SPEED if speed is None else float(speed)
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(f"speed = {speed!r} must be positive", parameter="speed")
    for name, value in (inputs or {}).items():
        if name not in fv.system.inputs or name == "tail.elevator":
            raise ParameterError(f"inputs: {name!r} is not an input the trim can hold "
                                 f"(the vehicle's inputs, less the elevator)", parameter=name)
        if not math.isfinite(float(value)):
            raise ParameterError(f"inputs: {name} = {value!r} must be finite", parameter=name)
    model = trim_model(fv, vents)
    F, keep, ui = _trim_functions(fv, v, model, inputs)
    x = _initial_guess(fv, v, alpha_guess, gamma_guess)
    z = np.concatenate([x[keep], [elevator_guess]])
    col = np.concatenate([fv.atol(1.0)[keep], [1.0]])
    row: np.ndarray | None = None
    history: list[float] = []
    status = "max_iterations"
    it = 0
    while it < max_iter:
        it += 1
        r, j = (np.asarray(a, dtype=float) for a in F(z)[:2])
        r = r.ravel()
        norm = float(np.max(np.abs(r)))
        history.append(norm)
        if norm < tol:
            status = "converged"
            break
        # equilibrate: unknowns by their scale (PZT charges ~1e-11 C), equations by the
        # rows of the scaled Jacobian, so that the line search weighs them alike
        js = j * col
        if row is None:
            row = 1.0 / np.maximum(np.max(np.abs(js), axis=1), 1e-300)
        # minimum-norm step: each feather's equilibria are a family (its controller's
        # charge integrator and flap share two neutral directions), so the Jacobian is
        # rank-deficient there; the rigid-body part is regular
        step = col * np.linalg.lstsq(js * row[:, None], -r * row, rcond=1e-12)[0]
        lam, ok = 1.0, False
        n2 = float(np.linalg.norm(r * row))
        while lam > 1e-6:
            zt = z + lam * step
            rt = np.asarray(F(zt)[0], dtype=float).ravel()
            if np.all(np.isfinite(rt)) and np.linalg.norm(rt * row) < (1 - 1e-4 * lam) * n2:
                z, ok = zt, True
                break
            lam *= 0.5
        if not ok:
            status = "stalled"
            break
    out = F(z)
    r = np.asarray(out[0], dtype=float).ravel()
    norm = float(np.max(np.abs(r)))
    if status != "converged" and norm < tol:
        status = "converged"
    xf = np.asarray(out[2], dtype=float).ravel()
    uf = np.asarray(out[3], dtype=float).ravel()
    y = model.output(xf, uf)
    o = fv.system.outputs
    gamma = math.atan2(y[o.index("cm_vz")], math.hypot(y[o.index("cm_vx")], y[o.index("cm_vy")]))
    return TrimResult(status, norm, xf, uf, float(z[-1]), float(y[o.index("speed")]), gamma,
                      -float(xf[fv.system.states.index("x_body.theta")]),
                      float(y[o.index("alpha")]), it, history, vents)


@dataclass
class Mode:
    """One mode of the linearized vehicle.

    ``eigenvalues`` (1 or 2, a conjugate pair), ``period_s`` (``2 pi / omega_d``, None for
    a real root), ``damping_ratio`` (``-Re / |lambda|``), ``time_constant_s``
    (``-1 / Re``; negative: a growing mode's doubling time over ln 2), ``group``.
    """

    name: str
    eigenvalues: list[complex]
    period_s: float | None
    damping_ratio: float
    time_constant_s: float
    group: str

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name,
                "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
                "period_s": self.period_s, "damping_ratio": self.damping_ratio,
                "time_constant_s": self.time_constant_s, "group": self.group}


def _group(state: str) -> str:
    if state in LONGITUDINAL:
        return "longitudinal"
    if state in LATERAL:
        return "lateral"
    if "_lag" in state:
        return "unsteady lag"
    if ".f" in state and state.split(".")[0].startswith(("p_wing", "q_wing", "x_wing")):
        return "feather"
    if "motor" in state:
        return "motor"
    return "other"


def flight_modes(fv: FlyingVehicle, trim: TrimResult) -> list[Mode]:
    """The linearized vehicle's modes at a trim, named (see the module docstring)."""
    sysm = fv.system
    keep = [i for i, s in enumerate(sysm.states) if s not in FREE and not s.startswith("x_mech_")]
    model = trim_model(fv, trim.vents)
    a_full = np.asarray(model.jac_x(trim.x, trim.u, 0.0, model.param_values), dtype=float)
    a = a_full[np.ix_(keep, keep)]
    lam, vr = np.linalg.eig(a)
    vl = np.linalg.inv(vr).T  # rows of inv(V) are the left eigenvectors
    names = [sysm.states[i] for i in keep]
    groups = [_group(n) for n in names]
    seen: set[int] = set()
    modes: list[tuple[str, list[complex]]] = []
    for k in range(len(lam)):
        if k in seen:
            continue
        seen.add(k)
        ev = [complex(lam[k])]
        if abs(lam[k].imag) > 1e-9:
            if lam[k].imag < 0:
                continue  # its partner carries it
            part = [m for m in range(len(lam)) if m not in seen
                    and abs(lam[m] - np.conj(lam[k])) < 1e-8 * (1 + abs(lam[k]))]
            if part:
                seen.add(part[0])
            ev.append(complex(np.conj(lam[k])))
        pf = np.abs(vl[:, k] * vr[:, k])
        share: dict[str, float] = {}
        for gname, w in zip(groups, pf, strict=True):
            share[gname] = share.get(gname, 0.0) + float(w)
        grp = max(share, key=lambda q: share[q])
        roll = sum(float(w) for n_, w in zip(names, pf, strict=True)
                   if n_ in ("p_body.Ix", "x_body.phi"))
        yaw = sum(float(w) for n_, w in zip(names, pf, strict=True)
                  if n_ in ("p_body.My", "p_body.Iz"))
        if grp == "lateral":
            grp = "lateral-roll" if roll > yaw else "lateral-yaw"
        modes.append((grp, ev))
    # drop the partners skipped above (negative imaginary part) that were never paired
    out: list[Mode] = []
    for grp in ("longitudinal", "lateral"):
        ms = [ev for g_, ev in modes if g_.startswith(grp)]
        osc = sorted([ev for ev in ms if len(ev) == 2], key=lambda e: abs(e[0]))
        real = sorted([ev for ev in ms if len(ev) == 1], key=lambda e: abs(e[0]))
        if grp == "longitudinal":
            if osc:
                out.append(_mode("phugoid", osc[0], grp))
            for ev in osc[1:]:
                out.append(_mode("short period", ev, grp))
            fast_sp = [ev for ev in real if abs(ev[0]) > 1.0 and ev[0].real < 0]
            if len(osc) < 2 and len(fast_sp) >= 2:  # an overdamped short period: two real roots
                pair = fast_sp[:2]
                out.append(_overdamped("short period", [pair[0][0], pair[1][0]], grp))
                real = [ev for ev in real if ev not in pair]
            for ev in real:
                out.append(_mode("short period (real root)" if abs(ev[0]) > 1.0 else
                                 "longitudinal (real root)", ev, grp))
        else:
            lat = [(g_, ev) for g_, ev in modes if g_.startswith("lateral")]
            osc_l = [(g_, ev) for g_, ev in lat if len(ev) == 2]
            real_l = sorted([ev for g_, ev in lat if len(ev) == 1], key=lambda e: abs(e[0]))
            for g_, ev in osc_l:
                out.append(_mode("Dutch roll" if g_ == "lateral-yaw" else
                                 "roll subsidence (oscillatory: coupled with the lag)", ev, grp))
            if real_l:
                fast = real_l[-1]
                roll_osc = any(g_ == "lateral-roll" for g_, _ in osc_l)
                if len(real_l) > 1 or not roll_osc:
                    out.append(_mode("roll subsidence", fast, grp))
                    rest = real_l[:-1]
                else:
                    rest = real_l
                if rest:
                    out.append(_mode("spiral", rest[0], grp))
                for ev in rest[1:]:
                    out.append(_mode("lateral (real root)", ev, grp))
    for g_, ev in modes:
        if not g_.startswith(("longitudinal", "lateral")):
            out.append(_mode(g_, ev, g_))
    return out


def _mode(name: str, ev: list[complex], group: str) -> Mode:
    lam = ev[0]
    mag = abs(lam)
    zeta = -lam.real / mag if mag > 0 else 0.0
    period = 2 * math.pi / abs(lam.imag) if abs(lam.imag) > 1e-12 else None
    tc = -1.0 / lam.real if abs(lam.real) > 1e-14 else math.inf
    return Mode(name, ev, period, zeta, tc, group)


def _overdamped(name: str, ev: list[complex], group: str) -> Mode:
    """A second-order mode whose two roots are real and stable: ``lambda^2 + 2 zeta w
    lambda + w^2`` with ``w^2 = l1 l2``, ``zeta = -(l1 + l2) / (2 w) >= 1``; no period, the
    time constant of the slower root."""
    l1, l2 = ev[0].real, ev[1].real
    w = math.sqrt(l1 * l2)
    slow = max(l1, l2)
    return Mode(name, ev, None, -(l1 + l2) / (2 * w), -1.0 / slow, group)


def lanchester_period(speed: float, g: float = 9.81) -> float:
    """Lanchester's phugoid period ``pi sqrt(2) V / g`` (s)."""
    return math.pi * math.sqrt(2.0) * speed / g
