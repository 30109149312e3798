"""Gust-load alleviation designs on the design plant: LQR, H2 and a hybrid.

Every design is an observer-based compensator ``x^' = Ah x^ + Bh u + L (y - Ch x^ - Dh u)``,
``u = -K x^`` (deviations from the trim), so that all of them run the same way on the
vehicle and keep their estimate consistent with the commands actually applied (the
saturated ones: anti-windup by the observer).

``lqr``
    The regulator ``K`` of python-control's ``lqr`` for the cost
    ``J = int z' Wz z + u' Wu u dt`` (Bryson weights of the controller file; ``z`` the
    performance outputs, so ``Q = Cz' Wz Cz + rho I``, ``R = Wu + Dzu' Wz Dzu`` and the
    cross term ``N = Cz' Wz Dzu``), on a Kalman filter (``lqe``) that takes the gust as
    white process noise of intensity ``sigma^2 L / V`` (Dryden's low-frequency level) and
    the sensors' noise (RMS ``n`` at the sample period ``T``: intensity ``n^2 T``).
``h2``
    The H2-optimal output feedback for the generalized plant whose gust is Dryden's
    vertical turbulence (the plant augmented with the forming filter's two states, driven
    by unit white noise), with the same weighted outputs ``[Wz^1/2 z; Wu^1/2 u]`` and the
    sensor noise as a second exogenous input. Solved by python-control's ``h2syn``
    (SLICOT SB10HD) and, for the observer form the vehicle runs, by its two Riccati
    equations (control and filter); the two give the same closed-loop H2 norm (checked,
    and reported).
``hybrid``
    The H2 design's observer (it estimates the gust, ``w^ = Cg x^_g``) with the gain
    blended between the LQR's and the H2's: ``K = (1 - s) [K_lqr 0] + s K_h2``,
    ``s = clip((|w^|_peak - lqr_up_to) / (h2_from - lqr_up_to), 0, 1)``, where
    ``|w^|_peak`` is the gust estimate's magnitude with a decaying peak hold (time constant
    of the controller file). LQR for gusts up to 3 m/s, H2 from 4 m/s, as in the authors'
    hybrid scheme. Its linear analysis is at frozen schedules ``s = 0 .. 1``.

The digital controller (:class:`DigitalController`) is the observer discretized with a
zero-order hold at the controller file's sample rate, computing each command from the
estimate before the sample (one sample of computation delay).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sl

from .errors import ControlDesignError
from .plant import DesignPlant

DESIGNS = ("lqr", "h2", "hybrid")
#: the Riccati solver (python-control: "slycot" or "scipy")
METHOD = "slycot"
#: the elevator's travel (rad) a command is clipped to
ELEVATOR_LIMIT = math.radians(20.0)


def dryden_filter(sigma: float, length: float, speed: float) -> tuple[np.ndarray, ...]:
    """The vertical Dryden forming filter as a state space ``(Ag, Bg, Cg)`` from unit white
    noise to the gust (m/s): ``H(s) = sigma sqrt(L/(pi V)) (1 + sqrt(3) (L/V) s) /
    (1 + (L/V) s)^2``, so that ``|H(j omega)|^2`` is the one-sided PSD of
    :func:`featherbond.gusts.turbulence.dryden_psd` times ``pi`` (two-sided intensity)."""
    tau = length / speed
    k = sigma * math.sqrt(length / (math.pi * speed)) * math.sqrt(math.pi)
    # (1 + sqrt3 tau s) / (tau s + 1)^2 = (sqrt3/tau s + 1/tau^2) / (s^2 + 2/tau s + 1/tau^2)
    ag = np.array([[0.0, 1.0], [-1.0 / tau**2, -2.0 / tau]])
    bg = np.array([[0.0], [1.0]])
    cg = k * np.array([[1.0 / tau**2, math.sqrt(3.0) / tau]])
    return ag, bg, cg


@dataclass
class Design:
    """One observer-based design (see the module docstring).

    Parameters
    ----------
    name : str
    K : numpy.ndarray
        State-feedback gain on the observer's state (for ``hybrid``: the H2 gain; the LQR
        gain is ``K_low``).
    L : numpy.ndarray
        Observer gain.
    Ah, Bh, Ch, Dh : numpy.ndarray
        The observer's model (the plant, or the plant with the Dryden filter).
    K_low : numpy.ndarray or None
        The hybrid's low-gust gain (LQR, padded with zeros on the gust states).
    gust_row : numpy.ndarray or None
        ``w^ = gust_row @ x^`` (designs whose observer estimates the gust).
    info : dict
        Design facts: Riccati residuals, H2 norms (``h2syn`` and observer form), the
        LQR's cost matrix ``P``.
    """

    name: str
    K: np.ndarray
    L: np.ndarray
    Ah: np.ndarray
    Bh: np.ndarray
    Ch: np.ndarray
    Dh: np.ndarray
    K_low: np.ndarray | None = None
    gust_row: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def gain(self, s: float) -> np.ndarray:
        """The feedback gain at schedule ``s`` (``hybrid``; the others ignore it)."""
        if self.K_low is None:
            return self.K
        return (1.0 - s) * self.K_low + s * self.K

    def controller(self, s: float = 1.0) -> ct.StateSpace:
        """The compensator ``y -> u`` as a python-control system (schedule ``s`` frozen)."""
        K = self.gain(s)
        a = self.Ah - self.Bh @ K - self.L @ (self.Ch - self.Dh @ K)
        return ct.ss(a, self.L, -K, np.zeros((K.shape[0], self.L.shape[1])))


def _weights(plant: DesignPlant) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    wz = np.diag(plant.performance_weight())
    wu = np.diag(plant.input_weight())
    rho = plant.spec.weights["state_regularization"]
    q = plant.Cz.T @ wz @ plant.Cz + rho * np.eye(plant.n_states)
    r = wu + plant.Dzu.T @ wz @ plant.Dzu
    n = plant.Cz.T @ wz @ plant.Dzu
    return 0.5 * (q + q.T), 0.5 * (r + r.T), n


def _sensor_intensity(plant: DesignPlant) -> np.ndarray:
    return np.diag(plant.noise_rms() ** 2 * plant.spec.period)


def _gust_intensity(plant: DesignPlant) -> float:
    d = plant.spec.disturbance
    return d["sigma"] ** 2 * d["length_m"] / plant.spec.design_point["speed"]


def _care(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, n: np.ndarray | None,
          what: str) -> tuple[np.ndarray, np.ndarray]:
    """Stabilising CARE solution and gain; a failure is a named design error."""
    try:
        k, x, e = (ct.lqr(a, b, q, r, n, method=METHOD) if n is not None
                   else ct.lqr(a, b, q, r, method=METHOD))
    except Exception as exc:  # slycot/scipy raise their own kinds
        raise ControlDesignError(f"{what}: the Riccati equation has no stabilising solution "
                                 f"({str(exc).strip().splitlines()[0]})") from exc
    if np.max(np.real(e)) >= 0:
        raise ControlDesignError(f"{what}: the Riccati solution does not stabilise "
                                 f"(largest closed-loop real part {np.max(np.real(e)):.3g})",
                                 modes=list(e[np.real(e) >= 0]))
    return np.asarray(k), np.asarray(x)


def design_lqr(plant: DesignPlant) -> Design:
    """The LQR design (module docstring).

    Parameters
    ----------
    plant : DesignPlant

    Returns
    -------
    Design
        ``info`` holds the regulator's Riccati solution ``P`` and the weights.

    Raises
    ------
    ControlDesignError
        A Riccati equation without a stabilising solution.
    """
    q, r, n = _weights(plant)
    K, P = _care(plant.A, plant.Bu, q, r, n, "LQR regulator")
    w = _gust_intensity(plant)
    v = _sensor_intensity(plant)
    qn = np.array([[w]])
    rn = plant.Dyw @ qn @ plant.Dyw.T + v
    nn = qn @ plant.Dyw.T
    # the filter's Riccati equation is the regulator's of the dual system
    g = plant.Bw
    rn_i = np.linalg.inv(rn)
    a_f = plant.A - g @ nn @ rn_i @ plant.Cy
    qf = g @ (qn - nn @ rn_i @ nn.T) @ g.T + plant.actuator_noise() * plant.Bu @ plant.Bu.T
    Lt, _ = _care(a_f.T, plant.Cy.T, 0.5 * (qf + qf.T) + 1e-12 * np.eye(plant.n_states), rn,
                  None, "LQR's Kalman filter")
    L = (Lt.T + g @ nn @ rn_i)
    return Design("lqr", K, L, plant.A, plant.Bu, plant.Cy, plant.Dyu,
                  info={"P": P, "Q": q, "R": r, "N": n})


def augmented(plant: DesignPlant) -> dict[str, np.ndarray]:
    """The plant with the Dryden filter: states ``[x; x_g]``, inputs ``u`` and the unit
    white noise ``xi``; ``w = Cg x_g``."""
    d = plant.spec.disturbance
    ag, bg, cg = dryden_filter(d["sigma"], d["length_m"], plant.spec.design_point["speed"])
    n = plant.n_states
    A = np.block([[plant.A, plant.Bw @ cg], [np.zeros((2, n)), ag]])
    Bu = np.vstack([plant.Bu, np.zeros((2, plant.Bu.shape[1]))])
    Bxi = np.vstack([np.zeros((n, 1)), bg])
    Cy = np.hstack([plant.Cy, plant.Dyw @ cg])
    Cz = np.hstack([plant.Cz, plant.Dzw @ cg])
    gust_row = np.hstack([np.zeros(n), cg.ravel()])
    return {"A": A, "Bu": Bu, "Bxi": Bxi, "Cy": Cy, "Cz": Cz, "gust_row": gust_row}


def generalized_plant(plant: DesignPlant) -> tuple[ct.StateSpace, int, int]:
    """The H2 problem's generalized plant ``P``: inputs ``[xi; a; v; u]`` (unit white gust
    noise, unit actuator noises scaled by the controller file's intensity, unit sensor
    noises, commands), outputs ``[Wz^1/2 z; Wu^1/2 u; y]``; returns it
    with ``nmeas`` and ``ncon``."""
    g = augmented(plant)
    wz = np.diag(np.sqrt(plant.performance_weight()))
    wu = np.diag(np.sqrt(plant.input_weight()))
    nu, ny, nz = plant.Bu.shape[1], plant.Cy.shape[0], plant.Cz.shape[0]
    nv = np.diag(plant.noise_rms() * math.sqrt(plant.spec.period))
    rho = math.sqrt(plant.spec.weights["state_regularization"])
    nx = g["A"].shape[0]
    reg = rho * np.hstack([np.eye(plant.n_states), np.zeros((plant.n_states, 2))])
    qa = math.sqrt(plant.actuator_noise())
    B = np.hstack([g["Bxi"], qa * g["Bu"], np.zeros((nx, ny)), g["Bu"]])
    C = np.vstack([wz @ g["Cz"], reg, np.zeros((nu, nx)), g["Cy"]])
    nw = 1 + nu + ny
    D = np.block([
        [np.zeros((nz, nw)), wz @ plant.Dzu],
        [np.zeros((plant.n_states, nw + nu))],
        [np.zeros((nu, nw)), wu],
        [np.zeros((ny, 1 + nu)), nv, np.zeros((ny, nu))]])
    return ct.ss(g["A"], B, C, D), ny, nu


def design_h2(plant: DesignPlant, *, check_h2syn: bool = True) -> Design:
    """The H2 design (module docstring).

    Parameters
    ----------
    plant : DesignPlant
    check_h2syn : bool
        Also solve with python-control's ``h2syn`` and record both H2 norms.

    Returns
    -------
    Design
        The observer form; ``info["h2_norm_observer"]`` and ``info["h2_norm_h2syn"]``.

    Raises
    ------
    ControlDesignError
        A Riccati equation without a stabilising solution.
    """
    g = augmented(plant)
    P, ny, nu = generalized_plant(plant)
    nx = g["A"].shape[0]
    nz_all = P.noutputs - ny
    C1, D12 = np.asarray(P.C)[:nz_all], np.asarray(P.D)[:nz_all, -nu:]
    B1, D21 = np.asarray(P.B)[:, :-nu], np.asarray(P.D)[nz_all:, :-nu]
    # control Riccati: Q = C1'C1, R = D12'D12, N = C1'D12
    q = C1.T @ C1
    K, X = _care(g["A"], g["Bu"], 0.5 * (q + q.T), D12.T @ D12, C1.T @ D12, "H2 control")
    # filter Riccati: W = B1 B1', V = D21 D21' (B1 D21' = 0: gust and sensor noise apart)
    w = B1 @ B1.T
    v = D21 @ D21.T
    Lt, Y = _care(g["A"].T, g["Cy"].T, 0.5 * (w + w.T) + 1e-12 * np.eye(nx), v, None,
                  "H2 filter")
    L = Lt.T
    design = Design("h2", K, L, g["A"], g["Bu"], g["Cy"], plant.Dyu, gust_row=g["gust_row"])
    # P has no feedthrough from u to y (h2syn's form; a controller that knows its command
    # removes Dyu u from y): the observer form is compared on the same footing
    bare = Design("h2", K, L, g["A"], g["Bu"], g["Cy"], np.zeros_like(plant.Dyu))
    design.info["h2_norm_observer"] = h2_norm(P, bare.controller(), ny, nu)
    if check_h2syn:
        try:
            k_syn = ct.h2syn(P, ny, nu)
        except Exception as exc:  # SLICOT's own error kinds
            design.info["h2_norm_h2syn"] = None
            design.info["h2syn_error"] = str(exc).strip().splitlines()[0]
        else:
            design.info["h2_norm_h2syn"] = h2_norm(P, k_syn, ny, nu)
    return design


def design_hybrid(plant: DesignPlant, lqr: Design | None = None,
                  h2: Design | None = None) -> Design:
    """The hybrid design (module docstring).

    Parameters
    ----------
    plant : DesignPlant
    lqr, h2 : Design, optional
        The two designs it blends (made here when not given).

    Returns
    -------
    Design
        With ``K_low`` (the LQR's gain) and ``K`` (the H2's).
    """
    lqr = lqr or design_lqr(plant)
    h2 = h2 or design_h2(plant, check_h2syn=False)
    k_low = np.hstack([lqr.K, np.zeros((lqr.K.shape[0], 2))])
    hy = Design("hybrid", h2.K, h2.L, h2.Ah, h2.Bh, h2.Ch, h2.Dh, K_low=k_low,
                gust_row=h2.gust_row)
    hy.info["schedule"] = dict(plant.spec.hybrid)
    return hy


def make_design(plant: DesignPlant, which: str) -> Design:
    """One design by name.

    Parameters
    ----------
    plant : DesignPlant
    which : {"lqr", "h2", "hybrid"}

    Returns
    -------
    Design

    Raises
    ------
    ControlDesignError
        An unknown name, or a design that cannot be made.
    """
    if which == "lqr":
        return design_lqr(plant)
    if which == "h2":
        return design_h2(plant)
    if which == "hybrid":
        return design_hybrid(plant)
    raise ControlDesignError(f"unknown design {which!r}; choose from {', '.join(DESIGNS)}",
                             parameter="design")


def h2_norm(P: ct.StateSpace, K: ct.StateSpace, ny: int, nu: int) -> float:
    """The H2 norm of the lower fractional transformation of ``P`` with ``u = K y``
    (``inf`` when the loop is unstable)."""
    cl = lft(P, K, ny, nu)
    if np.max(np.real(np.linalg.eigvals(cl.A))) >= 0:
        return math.inf
    a, b, c = (np.asarray(m) for m in (cl.A, cl.B, cl.C))
    wc = sl.solve_continuous_lyapunov(a, -b @ b.T)
    return float(math.sqrt(max(np.trace(c @ wc @ c.T), 0.0)))


def lft(P: ct.StateSpace, K: ct.StateSpace, ny: int, nu: int) -> ct.StateSpace:
    """``P`` closed by ``u = K y`` (``K`` strictly proper), from the exogenous inputs to the
    weighted outputs."""
    a, b, c, d = (np.asarray(m) for m in (P.A, P.B, P.C, P.D))
    ak, bk, ck, dk = (np.asarray(m) for m in (K.A, K.B, K.C, K.D))
    if np.any(dk):
        raise ControlDesignError("lft: the controller must be strictly proper")
    nw, nz = b.shape[1] - nu, c.shape[0] - ny
    b1, b2 = b[:, :nw], b[:, nw:]
    c1, c2 = c[:nz], c[nz:]
    d11, d12, d21 = d[:nz, :nw], d[:nz, nw:], d[nz:, :nw]
    A = np.block([[a, b2 @ ck], [bk @ c2, ak + bk @ d[nz:, nw:] @ ck]])
    B = np.vstack([b1, bk @ d21])
    C = np.hstack([c1, d12 @ ck])
    return ct.ss(A, B, C, d11)


def closed_loop(plant: DesignPlant, d: Design | None, s: float = 1.0) -> np.ndarray:
    """The closed loop's ``A`` on the design plant (``d=None``: the passive vehicle)."""
    if d is None:
        return plant.A
    K = d.gain(s)
    nx = plant.n_states
    nh = d.Ah.shape[0]
    top = np.hstack([plant.A, -plant.Bu @ K])
    # y - Ch x^ - Dh u with y = Cy x + Dyu u: the Dyu u terms cancel
    bot = np.hstack([d.L @ plant.Cy, d.Ah - d.Bh @ K - d.L @ d.Ch])
    del nx, nh
    return np.vstack([top, bot])


def closed_loop_max_real(plant: DesignPlant, d: Design | None) -> float:
    """Largest real part of the closed-loop poles (the hybrid: over frozen schedules
    ``s = 0, 0.25, .., 1``)."""
    sched = (0.0, 0.25, 0.5, 0.75, 1.0) if d is not None and d.K_low is not None else (1.0,)
    return float(max(np.max(np.real(np.linalg.eigvals(closed_loop(plant, d, s))))
                     for s in sched))


def margins(plant: DesignPlant, d: Design, s: float = 1.0,
            omega: np.ndarray | None = None) -> dict[str, Any]:
    """Balanced disk margins of the loop broken at the plant input.

    With the input loop ``L = -C P`` (``u -> y -> u``, negative feedback), the input
    sensitivity ``S = (I + L)^-1`` and ``T = I - S``, the balanced disk margin of a loop is
    ``alpha = 1 / max_omega |S - T| / 2 = 1 / max_omega |S - I/2|``; it guarantees
    stability for a simultaneous gain in ``[(1 - alpha/2)/(1 + alpha/2), (1 + alpha/2)/(1 -
    alpha/2)]`` and a phase of ``+-2 atan(alpha/2)``. Returned: ``disk_margin`` over all
    channels at once with the unstructured bound ``max sigma_max(S - I/2)`` (conservative:
    it allows cross-channel perturbations), ``disk_margin_loop_at_a_time`` (the smallest
    over the channels, each broken alone with the others closed: ``S_ii``), and each one's
    gain (dB, the upper end) and phase (deg) margins. ``channel`` names the weakest loop.
    (python-control's ``disk_margins`` computes the structured margin with SLICOT's mu
    routine, which takes minutes at this size.)
    """
    omega = np.logspace(-2, 3.5, 240) if omega is None else np.asarray(omega, dtype=float)
    K = d.gain(s)
    ac = d.Ah - d.Bh @ K - d.L @ (d.Ch - d.Dh @ K)
    nu = plant.Bu.shape[1]
    eye_p, eye_c = np.eye(plant.n_states), np.eye(ac.shape[0])
    worst, worst_i = 0.0, np.zeros(nu)
    for w in omega:
        jw = 1j * w
        p = plant.Cy @ np.linalg.solve(jw * eye_p - plant.A, plant.Bu) + plant.Dyu
        c = -K @ np.linalg.solve(jw * eye_c - ac, d.L)
        sens = np.linalg.inv(np.eye(nu) + (-c @ p))
        m = sens - 0.5 * np.eye(nu)
        worst = max(worst, float(np.linalg.norm(m, 2)))
        worst_i = np.maximum(worst_i, np.abs(np.diag(m)))

    def pack(a: float) -> tuple[float, float, float]:
        if a >= 2.0:
            return a, math.inf, 180.0
        return a, 20.0 * math.log10((1 + a / 2) / (1 - a / 2)), math.degrees(2 * math.atan(a / 2))

    a_all, gm, pm = pack(1.0 / worst)
    k = int(np.argmax(worst_i))
    a_one, gm1, pm1 = pack(1.0 / worst_i[k])
    return {"disk_margin": a_all, "gain_margin_dB": gm, "phase_margin_deg": pm,
            "disk_margin_loop_at_a_time": a_one, "gain_margin_loop_at_a_time_dB": gm1,
            "phase_margin_loop_at_a_time_deg": pm1, "channel": plant.inputs[k]}


def lqr_cost(plant: DesignPlant, x0: np.ndarray, d: Design | None,
             t_end: float = 20.0) -> float:
    """``int_0^T z' Wz z + u' Wu u + rho |x|^2 dt`` from ``x0`` on the linear plant with the
    full-state regulator of ``d`` (``u = -K x``; ``d=None``: the passive vehicle,
    ``u = 0``), exactly: ``x0' W(T) x0`` with ``W(T) = int_0^T e^{A't} M e^{At} dt`` from
    Van Loan's block exponential over a short step and doubling
    (``W(2h) = W(h) + Phi(h)' W(h) Phi(h)``), so the stiff modes cause no overflow; ``T``
    is the first ``h 2^k`` at or beyond ``t_end``."""
    q, r, nn = _weights(plant)
    K = np.zeros((plant.Bu.shape[1], plant.n_states)) if d is None else d.K[:, :plant.n_states]
    a = plant.A - plant.Bu @ K
    m = q - nn @ K - K.T @ nn.T + K.T @ r @ K
    n = a.shape[0]
    h = 1.0 / max(1.0, float(np.max(np.abs(np.linalg.eigvals(a)))))
    big = sl.expm(np.block([[-a.T, m], [np.zeros((n, n)), a]]) * h)
    phi = big[n:, n:]
    w = phi.T @ big[:n, n:]
    t = h
    while t < t_end:
        w = w + phi.T @ w @ phi
        phi = phi @ phi
        t *= 2.0
    x0 = np.asarray(x0, dtype=float)
    return float(x0 @ (0.5 * (w + w.T)) @ x0)
