"""Simulation: solvers by name, inputs, and results that carry a status.

Solvers
-------
========== ===================================================================
``bdf``     CVODES variable-order BDF with Newton iteration and an exact sparse
            Jacobian (CasADi AD, sparse LU ``csparse``). Stiff. The default.
``adams``   CVODES Adams-Moulton with functional iteration. Non-stiff.
``rk45``    SciPy's Dormand-Prince RK45 on the compiled right-hand side. Non-stiff.
``radau``   SciPy's Radau IIA with the exact Jacobian. Stiff.
``lsoda``   SciPy's LSODA (automatic stiffness switching).
========== ===================================================================

A solver never raises on numerical failure: the result has ``status`` (0 finished,
-1 solver failure, 1 diverged past ``max_abs``), a ``message`` saying where and why,
``t_stop``, and the data computed up to then.

Inputs
------
``inputs`` maps input names to a number, an expression string (of ``t``, the states and
the outputs; exact), a :class:`~featherbond.bondgraph.inputs.SignalInput` (state feedback
with an exact Jacobian), or any callable ``u(t)`` (e.g. a gust). A callable with an
``expression()`` method is used exactly; any other is sampled every ``input_dt`` and
linearly interpolated, with its jumps located. Inputs not given keep their nominal
(declared default) value, else zero. Every input states its breakpoints and shortest
feature (:mod:`featherbond.bondgraph.inputs`): the run is integrated piecewise between
the breakpoints, with the step bounded by the shortest feature, so no input is stepped
over.
"""

from __future__ import annotations

import math
import re
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .compile import CompiledModel
from .errors import ParameterError, SimulationError, UnknownElementError
from .inputs import SignalInput, plan_inputs


# ---------------------------------------------------------------------------------------
@dataclass
class SimulationResult:
    """The outcome of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
    y : ndarray, shape (n_states, n_t)
        The **states**, as in SciPy's ``solve_ivp`` (``y`` is SciPy's name for the
        solution); ``x`` is the same array under the control-theory name. The model's
        outputs (the ``y`` of ``y = g(x, u)`` in the docs) are :attr:`outputs`, never
        ``y``.
    outputs : ndarray, shape (n_outputs, n_t)
        Evaluated from the states on first access (``None`` given: computed lazily).
    u : ndarray, shape (n_inputs, n_t)
        The inputs as applied.
    status : int
        0 finished, -1 solver failure, 1 diverged.
    message : str
    t_stop : float
        Last time reached with valid data.
    """

    t: np.ndarray
    y: np.ndarray
    _outputs: np.ndarray | None
    u: np.ndarray
    state_names: list[str]
    output_names: list[str]
    input_names: list[str]
    status: int
    message: str
    method: str
    model: CompiledModel | None = field(default=None, repr=False)
    wall_time: float = 0.0
    stats: dict[str, Any] = field(default_factory=dict)
    quadratures: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def outputs(self) -> np.ndarray:
        """The outputs over time, shape (n_outputs, n_t)."""
        if self._outputs is None:
            m = self.model
            if m is None or not self.output_names:
                self._outputs = np.zeros((len(self.output_names), self.t.size))
            else:
                gfun = m.g.map(self.t.size)
                self._outputs = gfun(self.y, self.u, self.t[None, :], m.param_values).full() \
                    .reshape(len(self.output_names), self.t.size)
        return self._outputs

    @property
    def x(self) -> np.ndarray:
        return self.y

    @property
    def t_stop(self) -> float:
        return float(self.t[-1]) if self.t.size else float("nan")

    def raise_for_status(self) -> None:
        """Raise :class:`SimulationError` if the run did not finish."""
        if not self.success:
            raise SimulationError(self.message)

    def __getitem__(self, name: str) -> np.ndarray:
        """Any signal by name: a state, output, input, ``e:BOND``, ``f:BOND``, ``P:BOND``.

        A state may also be named by its element or integrator (``theta`` for the state
        ``x_theta``, ``m`` for ``p_m``), as expressions name it.
        """
        if name in self.output_names:
            return self.outputs[self.output_names.index(name)]
        if name in self.state_names:
            return self.y[self.state_names.index(name)]
        if name in self.input_names:
            return self.u[self.input_names.index(name)]
        if self.model is not None and name[:2] not in ("e:", "f:", "P:"):
            try:
                return self.y[self.model.state_index(name)]
            except UnknownElementError:
                pass
        if name[:2] in ("e:", "f:", "P:") and self.model is not None:
            e, f = self.bond_signals()
            names = self.model.system.bond_names
            if name[2:] in names:
                i = names.index(name[2:])
                return {"e": e[i], "f": f[i], "P": e[i] * f[i]}[name[0]]
        def brief(xs: list[str]) -> str:
            return ", ".join(xs[:8]) + (" ..." if len(xs) > 8 else "") if xs else "none"

        raise UnknownElementError(
            f"no signal {name!r} in this result; states: {brief(self.state_names)}; "
            f"outputs: {brief(self.output_names)}; inputs: {brief(self.input_names)}",
            elements=[name])

    def bond_signals(self) -> tuple[np.ndarray, np.ndarray]:
        """Efforts and flows of every bond over time, shape (n_bonds, n_t) each."""
        if self.model is None:
            raise SimulationError("this result does not keep its model")
        if "_bonds" not in self.stats:
            fn = self.model.bond_function().map(self.t.size)
            e, f = fn(self.y, self.u, self.t[None, :], self.model.param_values)
            self.stats["_bonds"] = (np.asarray(e), np.asarray(f))
        return self.stats["_bonds"]

    def bond_power(self) -> dict[str, np.ndarray]:
        """Power ``e * f`` on every bond (positive along its half-arrow)."""
        e, f = self.bond_signals()
        assert self.model is not None
        return {n: e[i] * f[i] for i, n in enumerate(self.model.system.bond_names)}

    def to_pandas(self) -> Any:
        """A DataFrame indexed by time with a column per state, output and input."""
        import pandas as pd

        data: dict[str, np.ndarray] = {}
        for names, arr in ((self.state_names, self.y), (self.output_names, self.outputs),
                           (self.input_names, self.u)):
            for i, n in enumerate(names):
                data.setdefault(n, arr[i])
        df = pd.DataFrame(data, index=pd.Index(self.t, name="t"))
        df.attrs.update(status=self.status, message=self.message, method=self.method)
        return df

    def to_xarray(self) -> Any:
        """An ``xarray.Dataset`` with one variable per signal and the status as attributes."""
        import xarray as xr

        return xr.Dataset.from_dataframe(self.to_pandas()).assign_attrs(
            status=self.status, message=self.message, method=self.method)

    def to_csv(self, path: str) -> None:
        """Write every signal as CSV (the first line comments status and message)."""
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(f"# status={self.status} method={self.method} message={self.message}\n")
            self.to_pandas().to_csv(fh)


# ---------------------------------------------------------------------------------------
class Solver:
    """Base class of featherbond's solvers.

    Rules a new solver follows:

    1. Register it with :func:`register_solver` under a short lower-case name.
    2. ``run(problem)`` integrates ``problem`` (a :class:`Problem`) over its output grid
       and returns ``(t, x, status, message, stats)`` with ``x`` of shape
       ``(n_states, len(t))``: the data it computed, also on failure.
    3. It never raises on numerical failure: ``status`` is -1 and ``message`` says when
       and why; ``t`` then stops at the last good output time.
    4. It honours ``rtol``, ``atol`` (scalar) and ``max_steps`` of the problem.
    """

    name = "abstract"
    stiff = False

    def run(self, problem: Problem) -> tuple[np.ndarray, np.ndarray, int, str, dict[str, Any]]:
        raise NotImplementedError


SOLVERS: dict[str, type[Solver]] = {}


def register_solver(cls: type[Solver]) -> type[Solver]:
    """Class decorator: make a solver available by its ``name``."""
    SOLVERS[cls.name] = cls
    return cls


@dataclass
class Problem:
    """What a solver integrates: ``x' = ode(x, t, p)`` in CasADi form, on a grid."""

    x: Any
    t: Any
    p: Any
    ode: Any
    p_value: np.ndarray
    x0: np.ndarray
    t_grid: np.ndarray  # output times, t_grid[0] = t0
    rtol: float
    atol: float
    max_steps: int
    quad: Any = None
    max_step: float = math.inf  # bound on the solver's step (the inputs' shortest feature)
    #: integrators already built for these equations, by (t0, grid): reused, not rebuilt
    cache: dict[Any, Any] | None = None


_TFAIL = re.compile(r"[Aa]t t\s*=\s*([-+0-9.eE]+)")


def _evaluate(F: Any, pb: Problem, k: int) -> tuple[np.ndarray, np.ndarray | None]:
    """Call an integrator on ``pb`` writing straight into NumPy arrays (CasADi's function
    buffer): converting a large ``DM`` result costs as much as a short integration."""
    n = int(pb.x0.size)
    x0 = np.ascontiguousarray(pb.x0, dtype=float)
    p = np.ascontiguousarray(pb.p_value, dtype=float)
    xf = np.zeros((n, k), order="F")
    nq = int(pb.quad.numel()) if pb.quad is not None else 0
    qf = np.zeros((nq, k), order="F") if pb.quad is not None else None
    buf, run = F.buffer()
    buf.set_arg(F.index_in("x0"), x0.data)
    if p.size:
        buf.set_arg(F.index_in("p"), p.data)
    buf.set_res(F.index_out("xf"), xf.reshape(-1, order="F").data)
    if qf is not None and nq:
        buf.set_res(F.index_out("qf"), qf.reshape(-1, order="F").data)
    run()
    return xf, qf


@register_solver
class CvodesBDF(Solver):
    """CVODES BDF (stiff) through CasADi, exact sparse AD Jacobian, sparse LU."""

    name = "bdf"
    stiff = True
    options: dict[str, Any] = {"linear_multistep_method": "bdf",
                               "nonlinear_solver_iteration": "newton",
                               "linear_solver": "csparse"}

    def _integrator(self, pb: Problem, grid: np.ndarray) -> ca.Function:
        dae = {"x": pb.x, "t": pb.t, "p": pb.p, "ode": pb.ode}
        if pb.quad is not None:
            dae["quad"] = pb.quad
        opts = dict(self.options, reltol=pb.rtol, abstol=pb.atol, max_num_steps=pb.max_steps)
        if math.isfinite(pb.max_step):
            opts["max_step_size"] = float(pb.max_step)
        return ca.integrator("sim", "cvodes", dae, float(pb.t_grid[0]), list(grid), opts)

    def _call(self, pb: Problem, k: int) -> tuple[np.ndarray, np.ndarray | None]:
        grid = pb.t_grid[1:k + 1]
        F: Any
        if pb.cache is None:
            F = self._integrator(pb, grid)
        else:
            key = (float(pb.t_grid[0]), grid.tobytes())
            F = pb.cache.get(key)
            if F is None:
                F = pb.cache[key] = self._integrator(pb, grid)
        return _evaluate(F, pb, k)

    def run(self, pb: Problem) -> tuple[np.ndarray, np.ndarray, int, str, dict[str, Any]]:
        n = len(pb.t_grid) - 1
        x0 = pb.x0.reshape(-1, 1)
        stats: dict[str, Any] = {}
        if n == 0:
            return pb.t_grid, x0, 0, "nothing to integrate", stats
        try:
            x, q = self._call(pb, n)
            full = np.hstack([x0, x])
            if q is not None:
                stats["quad"] = np.hstack([np.zeros((q.shape[0], 1)), q])
            return pb.t_grid, full, 0, "finished", stats
        except RuntimeError as exc:
            text = str(exc)
            reason = text.strip().splitlines()[-1] if text.strip() else "unknown failure"
            m = _TFAIL.search(text)
            t_fail = float(m.group(1)) if m else None
        # keep what can be computed: the last output time reached before the failure, found
        # by bisection on the grid (CVODES prints the failure time but does not raise it)
        lo, hi = 0, n  # output index lo is reached, hi is not
        if t_fail is not None:
            hi = min(max(int(np.searchsorted(pb.t_grid, t_fail, side="left")), 1), n)
        probe = hi - 1
        while probe > lo:
            try:
                x, q = self._call(pb, probe)
                lo = probe
            except RuntimeError:
                hi = probe
            probe = (lo + hi) // 2
        good = lo
        where = f"at t = {t_fail:.6g}" if t_fail is not None else \
            f"after t = {pb.t_grid[good]:.6g} (before t = {pb.t_grid[good + 1]:.6g})"
        msg = f"{self.name}: solver failed {where}: {reason}"
        if good == 0:
            if pb.quad is not None:
                stats["quad"] = np.zeros((pb.quad.numel(), 1))
            return pb.t_grid[:1], x0, -1, msg, stats
        if pb.quad is not None and q is not None:
            stats["quad"] = np.hstack([np.zeros((q.shape[0], 1)), q])
        return pb.t_grid[:good + 1], np.hstack([x0, x]), -1, msg, stats


@register_solver
class CvodesAdams(CvodesBDF):
    """CVODES Adams-Moulton with functional iteration (non-stiff)."""

    name = "adams"
    stiff = False
    options = {"linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"}


class _ScipySolver(Solver):
    scipy_method = "RK45"

    def run(self, pb: Problem) -> tuple[np.ndarray, np.ndarray, int, str, dict[str, Any]]:
        from scipy.integrate import LSODA, RK45, Radau

        f = ca.Function("f", [pb.t, pb.x, pb.p], [pb.ode])
        jac = ca.Function("j", [pb.t, pb.x, pb.p], [ca.jacobian(pb.ode, pb.x)])
        p = pb.p_value

        def fun(t: float, x: np.ndarray) -> np.ndarray:
            return np.asarray(f(t, x, p)).ravel()

        kw: dict[str, Any] = {}
        if math.isfinite(pb.max_step):
            kw["max_step"] = float(pb.max_step)
        if self.stiff:
            kw["jac"] = lambda t, x: np.asarray(jac(t, x, p))
        # step by hand (as solve_ivp does) to honour max_steps, counted per output interval
        # like CVODES' mxstep
        grid = pb.t_grid
        cls = {"RK45": RK45, "Radau": Radau, "LSODA": LSODA}[self.scipy_method]
        ode = cls(fun, grid[0], np.asarray(pb.x0, dtype=float), grid[-1], rtol=pb.rtol,
                  atol=pb.atol, **kw)
        ts: list[float] = [float(grid[0])]
        xs: list[np.ndarray] = [np.asarray(pb.x0, dtype=float)]
        k, steps, status, why = 1, 0, 0, ""
        while k < grid.size:
            if steps >= pb.max_steps:
                status, why = -1, f"{pb.max_steps} steps taken before reaching t = {grid[k]:.6g}"
                break
            why = ode.step() or ""
            steps += 1
            if ode.status == "failed":
                status = -1
                break
            if grid[k] <= ode.t:
                j = int(np.searchsorted(grid, ode.t, side="right"))
                vals = ode.dense_output()(grid[k:j])
                ts.extend(float(v) for v in grid[k:j])
                xs.extend(np.asarray(vals).reshape(len(pb.x0), j - k).T)
                k, steps = j, 0
        t_out = np.asarray(ts)
        x_out = np.stack(xs, axis=1) if xs[0].size else np.zeros((0, t_out.size))
        msg = f"{self.name}: The solver successfully reached the end of the integration interval."
        if status != 0:
            msg = f"{self.name}: solver failed after t = {t_out[-1]:.6g}: {why}"
        return t_out, x_out, status, msg, {"nfev": ode.nfev}


@register_solver
class ScipyRK45(_ScipySolver):
    """SciPy RK45 (Dormand-Prince), non-stiff."""

    name = "rk45"
    scipy_method = "RK45"


@register_solver
class ScipyRadau(_ScipySolver):
    """SciPy Radau IIA with exact Jacobian, stiff."""

    name = "radau"
    stiff = True
    scipy_method = "Radau"


@register_solver
class ScipyLSODA(_ScipySolver):
    """SciPy LSODA with exact Jacobian."""

    name = "lsoda"
    stiff = True
    scipy_method = "LSODA"


# ---------------------------------------------------------------------------------------
InputSpec = float | str | SignalInput | Callable[[np.ndarray], Any]


def input_expressions(model: CompiledModel, inputs: Mapping[str, InputSpec] | None,
                      t_grid: np.ndarray, input_dt: float | None) -> Any:
    """CasADi expression of the input vector in the model's ``x``, ``t`` and ``p``.

    See :func:`~featherbond.bondgraph.inputs.plan_inputs`, which also gives the inputs'
    breakpoints and step bound.
    """
    return plan_inputs(model, inputs, float(t_grid[0]), float(t_grid[-1]), input_dt).expr


def _segments(grid: np.ndarray, breakpoints: np.ndarray) -> list[np.ndarray]:
    """Split the output grid at the breakpoints: one time grid per segment, each starting
    at its segment's start (the previous segment's end)."""
    stops = np.concatenate([[grid[0]], breakpoints, [grid[-1]]])
    nodes = np.union1d(grid, breakpoints)
    out = []
    for a, b in zip(stops[:-1], stops[1:], strict=True):
        inner = nodes[(nodes > a) & (nodes <= b)]
        out.append(np.concatenate([[a], inner]))
    return out


def _integrate(solver: Solver, pb: Problem, segments: list[np.ndarray], extra: Any
               ) -> tuple[np.ndarray, np.ndarray, int, str, dict[str, Any]]:
    """Integrate segment after segment, each restarted at the previous one's end state.

    ``extra(a, b)`` gives the values of the segment parameters appended to ``p``.
    """
    ts: list[np.ndarray] = []
    xs: list[np.ndarray] = []
    qs: list[np.ndarray] = []
    x0 = pb.x0
    q_off: np.ndarray | None = None
    status, message, stats = 0, "finished", {}
    for k, seg in enumerate(segments):
        sub = Problem(pb.x, pb.t, pb.p, pb.ode, np.concatenate([pb.p_value, extra(seg)]), x0,
                      seg, pb.rtol, pb.atol, pb.max_steps, pb.quad, pb.max_step, pb.cache)
        t, x, status, message, st = solver.run(sub)
        first = 0 if k == 0 else 1
        ts.append(t[first:])
        xs.append(x[:, first:])
        if "quad" in st:
            q = st["quad"] + (0.0 if q_off is None else q_off[:, None])
            qs.append(q[:, first:])
            q_off = q[:, -1]
        stats = {key: v for key, v in st.items() if key != "quad"}
        if status != 0 or t.size < seg.size:
            status = status or -1
            break
        x0 = x[:, -1]
    stats["segments"] = len(segments)
    if qs:
        stats["quad"] = np.hstack(qs)
    return np.concatenate(ts), np.hstack(xs), status, message, stats


_CACHE_SIZE = 32  # prepared run structures kept per model


@dataclass
class _Prepared:
    """The equations of one run structure, ready for the solver, and its integrators."""

    x: Any
    p: Any
    ode: Any
    quad: Any
    atol: float
    scale: np.ndarray | None
    n_seg: int
    integrators: dict[Any, Any] = field(default_factory=dict)
    ufun: Any = None


def _run_cache(system: Any) -> OrderedDict[Any, _Prepared]:
    """The cache of prepared runs, kept on the equations (shared by ``with_params``)."""
    cache = system.__dict__.get("_run_cache")
    if cache is None:
        cache = OrderedDict()
        system.__dict__["_run_cache"] = cache
    return cache


def _prepare(s: Any, plan: Any, atol_in: np.ndarray, quad_in: Any) -> _Prepared:
    """Substitute the inputs into the equations, add the segment parameters and scale the
    states for per-state tolerances."""
    uexpr = plan.expr
    seg_syms = ca.SX(0, 1)
    if plan.breakpoints.size and s.u.numel():
        # inside a segment [a, b] the inputs are read strictly inside it: at its ends they
        # take their one-sided limits (an implicit step ending at a jump must not see the
        # value after the jump)
        a_sym, b_sym = ca.SX.sym("segment_a"), ca.SX.sym("segment_b")
        d = 1e-7 * (b_sym - a_sym)
        t_in = ca.fmin(ca.fmax(s.t, a_sym + d), b_sym - d)
        uexpr = ca.substitute(uexpr, s.t, t_in)
        seg_syms = ca.vertcat(a_sym, b_sym)
    if s.u.numel():
        ode = ca.substitute(s.f, s.u, uexpr)
        quad = ca.substitute(quad_in, s.u, uexpr) if quad_in is not None else None
    else:
        ode, quad = s.f, quad_in
    atol_arr = atol_in if atol_in.size == s.n_states and atol_in.ndim == 1 else \
        np.broadcast_to(atol_in.ravel()[:1], (s.n_states,))
    scale = None
    if atol_arr.size and np.ptp(atol_arr) > 0:
        ref = float(atol_arr.min())
        scale = atol_arr / ref
        xs = ca.SX.sym("xs", s.n_states)
        ode = ca.substitute(ode, s.x, xs * scale) / scale
        if quad is not None:
            quad = ca.substitute(quad, s.x, xs * scale)
        xsym, a_scalar = xs, ref
    else:
        xsym = s.x
        a_scalar = float(atol_arr[0]) if atol_arr.size else \
            float(atol_in.ravel()[0]) if atol_in.size else 1e-9
    return _Prepared(xsym, ca.vertcat(s.p, plan.num_syms, seg_syms), ode, quad, a_scalar,
                     scale, int(seg_syms.numel()))


def simulate(model: CompiledModel, t_span: Sequence[float], *, t_eval: Any = None,
             x0: Any = None, inputs: Mapping[str, InputSpec] | None = None,
             method: str = "bdf", rtol: float = 1e-6, atol: float | Sequence[float] | Any = 1e-9,
             max_steps: int = 100000, max_abs: float = 1e12, input_dt: float | None = None,
             params: Mapping[str, float] | None = None, n_out: int = 201,
             max_step: float | None = None, _quad: Any = None) -> SimulationResult:
    """Integrate ``model`` over ``t_span``.

    No input is stepped over: the run is integrated piecewise between the inputs'
    breakpoints (each segment a fresh solver start), and the solver's step is bounded by
    the shortest feature of any input (see :mod:`featherbond.bondgraph.inputs`).

    Parameters
    ----------
    model : CompiledModel
    t_span : (t0, t1)
    t_eval : array, optional
        Output times (default: ``n_out`` evenly spaced from ``t0``); only these are
        returned, even when they start after ``t0``.
    x0 : array or mapping, optional
        Initial states (default: the elements' initial values). A mapping overrides
        states by name.
    inputs : mapping, optional
        Input name -> number, expression string (of ``t``, states and outputs),
        :class:`~featherbond.bondgraph.inputs.SignalInput` (state feedback, exact
        Jacobian) or callable ``u(t)``. Inputs not given keep their nominal value.
    method : str
        A name in :data:`SOLVERS`.
    rtol, atol : float
        Tolerances; ``atol`` may be one value per state: the states are then scaled so
        that each gets its own absolute tolerance.
    max_abs : float
        A state larger than this in magnitude ends the run with status 1 (diverged).
    input_dt : float, optional
        Sampling interval of callables that have no exact expression.
    params : mapping, optional
        Parameter overrides for this run.
    max_step : float, optional
        A bound on the solver's step (s), on top of the one the inputs impose.

    Returns
    -------
    SimulationResult
        ``stats["segments"]`` is the number of pieces integrated, ``stats["max_step"]``
        the step bound used (``inf``: none).

    Raises
    ------
    ParameterError, UnknownElementError, AlgebraicLoopError
        For bad arguments and inputs (nothing is integrated).
    """
    start = time.perf_counter()
    if method not in SOLVERS:
        raise ParameterError(f"unknown method {method!r}; known: {', '.join(SOLVERS)}",
                             parameter="method")
    if params:
        model = model.with_params(params)
    s = model.system
    t0, t1 = float(t_span[0]), float(t_span[1])
    if not t1 > t0:
        raise ParameterError(f"t_span must increase, got {t_span!r}", parameter="t_span")
    grid = np.linspace(t0, t1, n_out) if t_eval is None else np.asarray(t_eval, dtype=float)
    prepended = bool(grid[0] > t0)  # the solvers need t0; it is not returned
    if prepended:
        grid = np.concatenate([[t0], grid])
    if np.any(np.diff(grid) <= 0):
        raise ParameterError("t_eval must be strictly increasing", parameter="t_eval")
    if max_step is not None and not (math.isfinite(float(max_step)) and float(max_step) > 0):
        raise ParameterError(f"max_step must be a positive time, got {max_step!r}",
                             parameter="max_step")
    xv = s.x0.copy()
    if isinstance(x0, Mapping):
        for k, v in x0.items():
            xv[model.state_index(k)] = float(v)
    elif x0 is not None:
        xv = np.asarray(x0, dtype=float).reshape(s.n_states)
    plan = plan_inputs(model, inputs, t0, float(grid[-1]), input_dt, as_params=True)
    step = min(plan.max_step, float(max_step) if max_step is not None else math.inf)
    atol_in = np.asarray(atol, dtype=float)
    # the prepared equations and their integrators are kept on the model's equations and
    # reused by every run of the same structure: only p, x0 and the input numbers change
    key = None if plan.key is None or _quad is not None else (
        method, float(rtol), atol_in.tobytes(), atol_in.shape, int(max_steps), step,
        plan.key, plan.breakpoints.tobytes())
    cache = _run_cache(s)
    prep = cache.get(key) if key is not None else None
    if prep is None:
        prep = _prepare(s, plan, atol_in, _quad)
        if key is not None:
            cache[key] = prep
            while len(cache) > _CACHE_SIZE:
                cache.popitem(last=False)
    elif key is not None:
        cache.move_to_end(key)
    scale = prep.scale
    xinit = xv / scale if scale is not None else xv
    p_run = np.concatenate([model.param_values, plan.num_values])
    pb = Problem(prep.x, s.t, prep.p, prep.ode, p_run, xinit, grid, rtol, prep.atol,
                 max_steps, prep.quad, step, prep.integrators if key is not None else None)
    solver = SOLVERS[method]()
    stats: dict[str, Any]
    if s.n_states == 0 and pb.quad is None:  # a purely algebraic model: nothing to integrate
        stats = {}
        t, x, status, message = grid, np.zeros((0, grid.size)), 0, "no states"
    elif s.n_states == 0:
        # only quadratures (an energy audit of an algebraic model): integrate them as states
        qs = ca.SX.sym("quad", pb.quad.numel())
        qpb = Problem(qs, s.t, pb.p, pb.quad, p_run, np.zeros(pb.quad.numel()), grid, rtol,
                      prep.atol, max_steps, None, step, None)
        segs = _segments(grid, plan.breakpoints)
        t, q, status, message, stats = _integrate(
            solver, qpb, segs, lambda seg: np.array([seg[0], seg[-1]])[:prep.n_seg])
        keep = np.isin(t, grid)
        t, x = t[keep], np.zeros((0, int(keep.sum())))
        stats["quad"] = q[:, keep]
        message = "no states; quadratures integrated" if status == 0 else message
    else:
        segs = _segments(grid, plan.breakpoints)
        n_seg = prep.n_seg
        t, x, status, message, stats = _integrate(
            solver, pb, segs, lambda seg: np.array([seg[0], seg[-1]])[:n_seg])
        # keep the output times only (the breakpoints were integration stops)
        keep = np.isin(t, grid)
        t, x = t[keep], x[:, keep]
        if "quad" in stats:
            stats["quad"] = stats["quad"][:, keep]
    stats["max_step"] = step
    if scale is not None:
        x = x * scale[:, None]
    # divergence: the first time a state leaves the finite, bounded range
    bad = ~np.isfinite(x) | (np.abs(x) > max_abs)
    if bad.any():
        k = int(np.argmax(bad.any(axis=0)))
        which = s.states[int(np.argmax(bad[:, k]))] if s.n_states else "?"
        status = 1
        message = (f"diverged: state {which} left |x| <= {max_abs:g} at t = {t[k]:.6g}; "
                   f"data kept up to t = {t[max(k - 1, 0)]:.6g}")
        t, x = t[:max(k, 1)], x[:, :max(k, 1)]
        if "quad" in stats:
            stats["quad"] = stats["quad"][:, :max(k, 1)]
    if prepended and t.size > 1:
        t, x = t[1:], x[:, 1:]
        if "quad" in stats:
            stats["quad"] = stats["quad"][:, 1:]
    if s.u.numel():
        if prep.ufun is None:
            prep.ufun = ca.Function("u", [s.x, s.t, ca.vertcat(s.p, plan.num_syms)],
                                    [plan.expr])
        u = prep.ufun.map(t.size)(x, t[None, :], p_run).full().reshape(len(s.inputs), t.size)
    else:
        u = np.zeros((0, t.size))
    res = SimulationResult(t=t, y=x, _outputs=None, u=u, state_names=list(s.states),
                           output_names=list(s.outputs), input_names=list(s.inputs),
                           status=status, message=message, method=method, model=model,
                           wall_time=time.perf_counter() - start, stats=stats)
    if "quad" in stats:
        res.quadratures["quad"] = stats.pop("quad")
    return res

# ---------------------------------------------------------------------------------------
@dataclass
class EnergyAudit:
    """Energy balance of a run: ``supplied = stored change + dissipated``.

    All arrays are cumulative from ``t[0]``, in joules.
    """

    t: np.ndarray
    supplied: np.ndarray
    dissipated: np.ndarray
    stored: np.ndarray
    status: int
    message: str

    @property
    def residual(self) -> np.ndarray:
        return self.supplied - (self.stored - self.stored[0]) - self.dissipated

    @property
    def max_relative_residual(self) -> float:
        scale = max(float(np.max(np.abs(self.supplied))), float(np.max(np.abs(self.stored))),
                    float(np.max(np.abs(self.dissipated))), 1e-300)
        return float(np.max(np.abs(self.residual)) / scale)


def energy_audit(model: CompiledModel, t_span: Sequence[float], **kw: Any) -> EnergyAudit:
    """Simulate with the supplied and dissipated energies as exact quadratures.

    ``supplied`` integrates the power delivered by every source, ``dissipated`` the power
    into every resistor, both from the bond graph's own bond powers; ``stored`` is the sum
    of the storage energies ``p^2/(2I)`` and ``q^2/(2C)`` (nonlinear storage: the integral
    of its power). Keyword arguments go to :func:`simulate`.
    """
    s = model.system
    src = sum(s.source_power.values(), ca.SX(0))
    diss = sum(s.dissipated_power.values(), ca.SX(0))
    nonlin = [p for k, p in s.storage_power.items() if k not in s.energy]
    store_q = sum(nonlin, ca.SX(0))
    quad = ca.vertcat(src, diss, store_q)
    res = simulate(model, t_span, _quad=quad, **kw)
    q = res.quadratures["quad"]
    efun = ca.Function("E", [s.x, s.u, s.t, s.p], [sum(s.energy.values(), ca.SX(0))])
    e = np.asarray(efun.map(res.t.size)(res.y, res.u, res.t[None, :], model.param_values))
    stored = e.ravel() + q[2]
    # cumulative from the first returned time (t_eval may start after t0)
    return EnergyAudit(res.t, q[0] - q[0, 0], q[1] - q[1, 0], stored, res.status, res.message)
