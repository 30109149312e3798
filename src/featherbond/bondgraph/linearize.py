"""Exact linearization ``dx' = A dx + B du``, ``dy = C dx + D du`` at an operating point.

Derivatives come from CasADi's automatic differentiation of the derived equations: they
are exact, not finite differences.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .compile import CompiledModel
from .errors import DAEIndexError, ParameterError, SimulationError, UnknownElementError


def control_name(name: str) -> str:
    """A featherbond dotted name as a python-control signal name (dots -> ``__``)."""
    return name.replace(".", "__")


@dataclass
class LinearModel:
    """A linear state-space model with named states, inputs and outputs.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        ``dx' = A dx + B du``, ``dy = C dx + D du``.
    states, inputs, outputs : list of str
    name : str
    x0, u0 : numpy.ndarray or None
        The operating point (states and inputs) the model was linearized at.
    time : float
        The time of the operating point (``at`` of :func:`linearize`, else ``t0``).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: list[str]
    inputs: list[str]
    outputs: list[str]
    name: str = "linearized"
    x0: np.ndarray | None = None
    u0: np.ndarray | None = None
    time: float = 0.0

    @property
    def shapes(self) -> dict[str, tuple[int, int]]:
        return {k: getattr(self, k).shape for k in "ABCD"}

    def select(self, inputs: Sequence[str] | None = None,
               outputs: Sequence[str] | None = None) -> LinearModel:
        """The sub-model from some inputs to some outputs (same states)."""

        def idx(want: Sequence[str] | None, have: list[str], what: str) -> list[int]:
            if want is None:
                return list(range(len(have)))
            out = []
            for w in want:
                if w not in have:
                    raise UnknownElementError(f"linear model has no {what} {w!r}")
                out.append(have.index(w))
            return out

        iu = idx(inputs, self.inputs, "input")
        iy = idx(outputs, self.outputs, "output")
        return LinearModel(self.A, self.B[:, iu], self.C[iy, :], self.D[np.ix_(iy, iu)],
                           self.states, [self.inputs[i] for i in iu],
                           [self.outputs[i] for i in iy], self.name, self.x0,
                           None if self.u0 is None else self.u0[iu], self.time)

    def poles(self) -> np.ndarray:
        """Eigenvalues of A."""
        return np.linalg.eigvals(self.A) if self.A.size else np.zeros(0, complex)

    def zeros(self) -> np.ndarray:
        """Invariant zeros (square systems): the finite generalized eigenvalues of the
        Rosenbrock pencil ``[[A, B], [C, D]] - s [[I, 0], [0, 0]]``."""
        import scipy.linalg as sl

        n, m = self.B.shape
        p = self.C.shape[0]
        if m != p:
            raise ValueError(f"zeros need a square system; this one is {p}x{m}: use select()")
        M = np.block([[self.A, self.B], [self.C, self.D]])
        N = np.zeros_like(M)
        N[:n, :n] = np.eye(n)
        w = sl.eigvals(M, N)
        return w[np.isfinite(w) & (np.abs(w) < 1e12)]

    def pole_counts(self, tol: float = 1e-8) -> dict[str, int]:
        """Counts of poles at the origin, in the open right half plane and the left.

        A pole is at the origin when ``|lambda| <= tol * max|lambda|`` (the model's own
        scale), and in the right half plane when its real part exceeds ``tol`` times its
        own modulus: a slow unstable pair of a stiff model is not hidden by its fast poles.
        """
        lam = self.poles()
        scale = max(1.0, float(np.max(np.abs(lam)))) if lam.size else 1.0
        origin = np.abs(lam) <= tol * scale
        rhp = (lam.real > tol * np.maximum(np.abs(lam), 1.0)) & ~origin
        return {"origin": int(origin.sum()), "rhp": int(rhp.sum()),
                "lhp": int((~origin & ~rhp).sum()), "total": int(lam.size)}

    def to_control(self) -> Any:
        """A python-control ``StateSpace`` with the signal names.

        python-control reserves ``.`` for addressing subsystems (``'P.u[0]'``), so the
        dots of featherbond's dotted names become ``__`` (``wing_r.gust`` ->
        ``wing_r__gust``); :func:`control_name` does the same to a single name.

        A model without inputs or without outputs converts too (python-control 0.10 turns
        a 1 x 0 ``D`` into 0 x 0 and refuses it; the matrices are then set after
        construction).
        """
        import control

        states = [control_name(n) for n in self.states]
        outputs = [control_name(n) for n in self.outputs]
        name = control_name(self.name)
        if self.D.shape == (1, 0):
            sys = control.ss(self.A, self.B, np.zeros((0, self.A.shape[0])), np.zeros((0, 0)),
                             states=states, name=name)
            sys.C = np.asarray(self.C, dtype=float).reshape(1, self.A.shape[0])
            sys.D = np.zeros((1, 0))
            sys.set_outputs(outputs)
            return sys
        return control.ss(self.A, self.B, self.C, self.D, states=states,
                          inputs=[control_name(n) for n in self.inputs], outputs=outputs,
                          name=name)

    def step_response(self, t: Any, input: int | str = 0, output: int | str = 0) -> Any:
        """Step response (python-control ``TimeResponseData``) from one input to one output."""
        import control

        sub = self.select([self.inputs[input] if isinstance(input, int) else input],
                          [self.outputs[output] if isinstance(output, int) else output])
        return control.step_response(sub.to_control(), T=np.asarray(t))

    def bode(self, omega: Any) -> tuple[np.ndarray, np.ndarray]:
        """Magnitude and phase (rad) of the SISO frequency response at ``omega`` rad/s."""
        if self.B.shape[1] != 1 or self.C.shape[0] != 1:
            raise ValueError("bode needs a SISO model: use select()")
        w = np.asarray(omega, dtype=float)
        n = self.A.shape[0]
        h = np.array([(self.C @ np.linalg.solve(1j * wi * np.eye(n) - self.A, self.B)
                       + self.D)[0, 0] for wi in w])
        return np.abs(h), np.angle(h)

    def save_npz(self, path: str) -> None:
        """Save A, B, C, D and the names (``.npz``)."""
        np.savez(path, A=self.A, B=self.B, C=self.C, D=self.D,
                 states=np.array(self.states), inputs=np.array(self.inputs),
                 outputs=np.array(self.outputs))

    def save_mat(self, path: str) -> None:
        """Save A, B, C, D and the names for MATLAB (``.mat``)."""
        from scipy.io import savemat

        savemat(path, {"A": self.A, "B": self.B, "C": self.C, "D": self.D,
                       "states": np.array(self.states, dtype=object),
                       "inputs": np.array(self.inputs, dtype=object),
                       "outputs": np.array(self.outputs, dtype=object)})

    @classmethod
    def load_npz(cls, path: str) -> LinearModel:
        d = np.load(path, allow_pickle=False)
        return cls(d["A"], d["B"], d["C"], d["D"], [str(s) for s in d["states"]],
                   [str(s) for s in d["inputs"]], [str(s) for s in d["outputs"]])


def linearize(model: CompiledModel, x0: Any = None, u0: Any = None, t0: float = 0.0,
              inputs: Sequence[str] | None = None,
              outputs: Sequence[str] | None = None, *, at: float | None = None,
              signals: Mapping[str, Any] | None = None,
              simulate_options: Mapping[str, Any] | None = None) -> LinearModel:
    """Linearize ``model`` with exact (AD) derivatives, at a point or along a trajectory.

    Parameters
    ----------
    model : CompiledModel
    x0 : array or mapping, optional
        The operating point's states (default: the initial states). A mapping sets states
        by name. With ``at``, the initial states of the run to ``at`` instead.
    u0 : array or mapping, optional
        The operating point's inputs (default: the declared nominal values, zero where
        none is declared; with ``at``, the inputs applied at ``at``).
    t0 : float
        The operating point's time; with ``at``, the start of the run.
    inputs, outputs : sequences of names, optional
        Keep only these (default: all).
    at : float, optional
        Simulate from ``(t0, x0)`` to ``at`` and linearize at the state reached, as 20-SIM
        linearizes at the current simulation state. The linear model is the open-loop one
        at that point (every input stays an input, feedback inputs included).
    signals : mapping, optional
        The inputs applied during that run, the specs :func:`simulate` takes as
        ``inputs`` (numbers, expressions, :class:`SignalInput`, callables).
    simulate_options : mapping, optional
        Other keyword arguments of :func:`simulate` for that run (``rtol``, ``method``...).

    Returns
    -------
    LinearModel
        With ``x0``, ``u0`` and ``time`` recording the operating point. Of a DAE
        (``model.system.kind == "dae"``), exactly the linearization of its reduced
        dynamics: the algebraic unknowns ``z`` are solved consistently at the point (or
        taken from the run to ``at``) and eliminated, ``A = f_x - f_z g_z^-1 g_x`` (and
        ``B``, ``C``, ``D`` likewise).

    Raises
    ------
    DAEIndexError
        A DAE whose ``g_z`` is singular at the point (index above 1), naming the elements.
    InconsistentInitialError
        A DAE point whose algebraic unknowns cannot be made consistent.
    SimulationError
        When the run to ``at`` does not finish.
    ParameterError
        ``at`` before ``t0``, or ``signals`` / ``simulate_options`` without ``at``.
    """
    s = model.system
    xv = s.x0.copy()
    if isinstance(x0, Mapping):
        for k, v in x0.items():
            xv[model.state_index(k)] = float(v)
    elif x0 is not None:
        xv = np.asarray(x0, dtype=float).reshape(s.n_states)
    t_op = float(t0)
    z_at: np.ndarray | None = None
    if at is None:
        if signals is not None or simulate_options is not None:
            raise ParameterError("signals and simulate_options are used only with at=T "
                                 "(linearize along a trajectory)", parameter="at")
        uv = model._u(u0)
    else:
        from .simulate import simulate

        t_at = float(at)
        if not np.isfinite(t_at) or t_at < t_op:
            raise ParameterError(f"at = {at!r} must be a finite time not before t0 = {t0!r}",
                                 parameter="at")
        if t_at > t_op:
            opts = dict(simulate_options or {})
            for k in ("t_eval", "n_out", "x0", "inputs"):
                if k in opts:
                    raise ParameterError(f"simulate_options may not set {k!r} (linearize "
                                         f"sets it)", parameter=k)
            res = simulate(model, (t_op, t_at), t_eval=[t_at], x0=xv, inputs=signals, **opts)
            if not res.success:
                raise SimulationError(f"{s.name}: the run to at = {t_at:g} s did not finish: "
                                      f"{res.message}")
            xv = res.y[:s.n_states, -1].copy()
            z_at = res.y[s.n_states:, -1].copy() if s.kind == "dae" else None
            uv = res.u[:, -1].copy() if u0 is None else model._u(u0)
        else:
            uv = model._u(u0)
        t_op = t_at
    if s.kind == "dae" and s.n_algebraic:
        A, B, C, D = _dae_matrices(model, xv, uv, t_op, z_at)
        lin = LinearModel(A, B, C, D, list(s.states), list(s.inputs), list(s.outputs), s.name,
                          xv, uv, t_op)
        return lin.select(inputs, outputs) if inputs is not None or outputs is not None \
            else lin
    args = (xv, uv, t_op, model.param_values)
    A = np.asarray(ca.densify(model.jac_x(*args)), dtype=float).reshape(s.n_states, s.n_states)
    B = np.asarray(ca.densify(model.jac_u(*args)), dtype=float).reshape(s.n_states,
                                                                        len(s.inputs))
    cfun = ca.Function("C", [s.x, s.u, s.t, s.p], [ca.jacobian(s.y, s.x), ca.jacobian(s.y, s.u)])
    Cm, Dm = cfun(*args)
    C = np.asarray(ca.densify(Cm), dtype=float).reshape(len(s.outputs), s.n_states)
    D = np.asarray(ca.densify(Dm), dtype=float).reshape(len(s.outputs), len(s.inputs))
    lin = LinearModel(A, B, C, D, list(s.states), list(s.inputs), list(s.outputs), s.name,
                      xv, uv, t_op)
    if inputs is not None or outputs is not None:
        lin = lin.select(inputs, outputs)
    return lin


def _dae_matrices(model: CompiledModel, xv: np.ndarray, uv: np.ndarray, t: float,
                  zv: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """A, B, C, D of a semi-explicit DAE at a consistent point, eliminating ``dz``:
    ``A = f_x - f_z g_z^-1 g_x``, ``B = f_u - f_z g_z^-1 g_u``, ``C = y_x - y_z g_z^-1 g_x``,
    ``D = y_u - y_z g_z^-1 g_u``."""
    from .dae import _singular_unknowns, consistent_initial

    s = model.system
    if zv is None:
        zv = consistent_initial(model, xv, uv, t)
    fn = s.__dict__.get("_dae_jacobians")
    if fn is None:
        blocks = [ca.jacobian(e, v) for e in (s.f, s.alg, s.y) for v in (s.x, s.z, s.u)]
        fn = s.__dict__["_dae_jacobians"] = ca.Function(
            "dae_jac", [s.x, s.z, s.u, s.t, s.p], [ca.densify(b) for b in blocks])
    fx, fz, fu, gx, gz, gu, yx, yz, yu = (np.asarray(m, dtype=float)
                                          for m in fn(xv, zv, uv, t, model.param_values))
    gz = gz.reshape(s.n_algebraic, s.n_algebraic)
    if not np.all(np.isfinite(gz)) or np.linalg.matrix_rank(gz) < gz.shape[0]:
        idx = _singular_unknowns(gz)
        els = list(dict.fromkeys(s.algebraic_elements[j] for j in idx))
        raise DAEIndexError(
            f"{s.name}: cannot linearize: the algebraic Jacobian g_z is singular at the "
            f"operating point (index above 1) in "
            f"{', '.join(s.algebraic_meaning[j] for j in idx)} (elements {', '.join(els)})",
            elements=els)
    nx, nz, nu, ny = s.n_states, s.n_algebraic, len(s.inputs), len(s.outputs)
    gz = gz.reshape(nz, nz)
    sx = np.linalg.solve(gz, gx.reshape(nz, nx))
    su = np.linalg.solve(gz, gu.reshape(nz, nu))
    A = fx.reshape(nx, nx) - fz.reshape(nx, nz) @ sx
    B = fu.reshape(nx, nu) - fz.reshape(nx, nz) @ su
    C = yx.reshape(ny, nx) - yz.reshape(ny, nz) @ sx
    D = yu.reshape(ny, nu) - yz.reshape(ny, nz) @ su
    return A, B, C, D


def finite_difference_jacobians(model: CompiledModel, x0: Any, u0: Any = None, t0: float = 0.0,
                                h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central finite-difference A and B, to check :func:`linearize` against."""
    xv = np.asarray(x0, dtype=float)
    uv = model._u(u0)
    n, m = xv.size, uv.size
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    for j in range(n):
        dx = np.zeros(n)
        dx[j] = h * max(1.0, abs(xv[j]))
        A[:, j] = (model.rhs(xv + dx, uv, t0) - model.rhs(xv - dx, uv, t0)) / (2 * dx[j])
    for j in range(m):
        du = np.zeros(m)
        du[j] = h * max(1.0, abs(uv[j]))
        B[:, j] = (model.rhs(xv, uv + du, t0) - model.rhs(xv, uv - du, t0)) / (2 * du[j])
    return A, B
