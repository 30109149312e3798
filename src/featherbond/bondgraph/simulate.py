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
``idas``    IDAS (BDF for DAEs) through CasADi, sparse LU: the solver of the DAE
            path (``derive`` keeps a DAE where the explicit reduction is
            impossible), the only one a DAE takes; an ODE runs on it too.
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
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .compile import CompiledModel
from .errors import ParameterError
from .inputs import SignalInput, plan_inputs, segment_inputs
from .results import SimulationResult
from .solvers import (
    SOLVERS,
    CvodesAdams,
    CvodesBDF,
    Idas,
    Problem,
    ScipyLSODA,
    ScipyRadau,
    ScipyRK45,
    Solver,
    register_solver,
)
from .startcheck import start_problem

# ---------------------------------------------------------------------------------------
InputSpec = float | str | SignalInput | Callable[[np.ndarray], Any]


def input_expressions(model: CompiledModel, inputs: Mapping[str, InputSpec] | None,
                      t_grid: np.ndarray, input_dt: float | None) -> Any:
    """CasADi expression of the input vector in the model's ``x``, ``t`` and ``p``.

    See :func:`~featherbond.bondgraph.inputs.plan_inputs`, which also gives the inputs'
    breakpoints and step bound.
    """
    return plan_inputs(model, inputs, float(t_grid[0]), float(t_grid[-1]), input_dt).expr


def _on_grid(t: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Which times of ``t`` are (exactly) output times of the sorted ``grid`` (like
    ``np.isin``, which imports ``numpy.ma``: 20 ms on a first run)."""
    idx = np.minimum(np.searchsorted(grid, t), grid.size - 1)
    return grid[idx] == t


def _segments(grid: np.ndarray, breakpoints: np.ndarray) -> list[np.ndarray]:
    """Split the output grid at the breakpoints: one time grid per segment, each starting
    at its segment's start (the previous segment's end)."""
    stops = np.concatenate([[grid[0]], breakpoints, [grid[-1]]])
    nodes = np.sort(np.concatenate([grid, breakpoints]))  # (np.union1d imports numpy.ma)
    nodes = nodes[np.concatenate([[True], np.diff(nodes) > 0])]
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


_CACHE_SIZE = 8  # prepared run structures kept per model (each holds its integrators)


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
    start: Any = None  # x' and df/dx at the start (startcheck)
    start_ok: Any = None  # the last start found regular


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
    uexpr, seg_syms = segment_inputs(s, plan)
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
        the step bound used (``inf``: none). A DAE (``model.system.kind == "dae"``) runs
        on IDAS from consistent initial conditions
        (``featherbond.bondgraph.dae.simulate_dae``): its ``y`` holds the states
        followed by the algebraic unknowns.

    Raises
    ------
    ParameterError, UnknownElementError, AlgebraicLoopError
        For bad arguments and inputs (nothing is integrated).
    """
    if model.system.kind == "dae":  # the DAE path: IDAS from consistent initial conditions
        from .dae import simulate_dae

        return simulate_dae(model, t_span, t_eval=t_eval, x0=x0, inputs=inputs, method=method,
                            rtol=rtol, atol=atol, max_steps=max_steps, max_abs=max_abs,
                            input_dt=input_dt, params=params, n_out=n_out, max_step=max_step,
                            _quad=_quad)
    start = time.perf_counter()
    if method not in SOLVERS:
        raise ParameterError(f"unknown method {method!r}; known: {', '.join(SOLVERS)}",
                             parameter="method")
    if params:
        model = model.with_params(params)
    s = model.system
    grid, prepended = _output_grid(t_span, t_eval, n_out)
    if max_step is not None and not (math.isfinite(float(max_step)) and float(max_step) > 0):
        raise ParameterError(f"max_step must be a positive time, got {max_step!r}",
                             parameter="max_step")
    xv = _initial_state(model, x0)
    plan = plan_inputs(model, inputs, float(grid[0]), float(grid[-1]), input_dt,
                       as_params=True)
    step = min(plan.max_step, float(max_step) if max_step is not None else math.inf)
    atol_in = np.asarray(atol, dtype=float)
    # the prepared equations and their integrators are kept on the model's equations and
    # reused by every run of the same structure: only p, x0 and the input numbers change
    key = None if plan.key is None or _quad is not None else (
        method, float(rtol), atol_in.tobytes(), atol_in.shape, int(max_steps), step,
        plan.key, plan.breakpoints.tobytes())
    prep = _prepared(s, key, plan, atol_in, _quad)
    xinit = xv / prep.scale if prep.scale is not None else xv
    p_run = np.concatenate([model.param_values, plan.num_values])
    pb = Problem(prep.x, s.t, prep.p, prep.ode, p_run, xinit, grid, rtol, prep.atol,
                 max_steps, prep.quad, step, prep.integrators if key is not None else None)
    first_end = float(plan.breakpoints[0]) if plan.breakpoints.size else float(grid[-1])
    bad = start_problem(model, prep, plan, xinit, xv, float(grid[0]), first_end, p_run)
    if bad is None:
        t, x, status, message, stats = _run(SOLVERS[method](), s, pb, prep, plan)
    else:  # a singular start: named, not a solver failure at t0
        t, x, status, message = grid[:1], xinit.reshape(-1, 1), -1, bad
        stats = {"segments": 0}
        if prep.quad is not None:
            stats["quad"] = np.zeros((int(prep.quad.numel()), 1))
    stats["max_step"] = step
    if prep.scale is not None:
        x = x * prep.scale[:, None]
    t, x, status, message = _cut_divergence(s, t, x, status, message, max_abs, stats)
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


def _output_grid(t_span: Sequence[float], t_eval: Any, n_out: int) -> tuple[np.ndarray, bool]:
    """The solver's grid (starting at t0) and whether t0 was prepended (not returned)."""
    t0, t1 = float(t_span[0]), float(t_span[1])
    if not t1 > t0:
        raise ParameterError(f"t_span must increase, got {t_span!r}", parameter="t_span")
    grid = np.linspace(t0, t1, n_out) if t_eval is None else np.asarray(t_eval, dtype=float)
    prepended = bool(grid[0] > t0)  # the solvers need t0; it is not returned
    if prepended:
        grid = np.concatenate([[t0], grid])
    if np.any(np.diff(grid) <= 0):
        raise ParameterError("t_eval must be strictly increasing", parameter="t_eval")
    return grid, prepended


def _initial_state(model: CompiledModel, x0: Any) -> np.ndarray:
    s = model.system
    xv = s.x0.copy()
    if isinstance(x0, Mapping):
        for k, v in x0.items():
            xv[model.state_index(k)] = float(v)
    elif x0 is not None:
        xv = np.asarray(x0, dtype=float).reshape(s.n_states)
    return xv


def _prepared(s: Any, key: Any, plan: Any, atol_in: np.ndarray, quad: Any) -> _Prepared:
    """The prepared run for ``key`` from the model's cache, or a new one (kept)."""
    cache = _run_cache(s)
    prep = cache.get(key) if key is not None else None
    if prep is None:
        prep = _prepare(s, plan, atol_in, quad)
        if key is not None:
            cache[key] = prep
            while len(cache) > _CACHE_SIZE:
                try:
                    cache.popitem(last=False)
                except KeyError:  # emptied meanwhile by another thread
                    break
    elif key is not None:
        try:
            cache.move_to_end(key)
        except KeyError:  # dropped meanwhile by another thread's run
            pass
    return prep


def _run(solver: Solver, s: Any, pb: Problem, prep: _Prepared, plan: Any
         ) -> tuple[np.ndarray, np.ndarray, int, str, dict[str, Any]]:
    """Integrate the segments and keep the output times (breakpoints were only stops)."""
    grid = pb.t_grid
    segs = _segments(grid, plan.breakpoints)

    def ends(seg: np.ndarray) -> np.ndarray:
        return np.array([seg[0], seg[-1]])[:prep.n_seg]

    if s.n_states == 0 and pb.quad is None:  # a purely algebraic model: nothing to integrate
        return grid, np.zeros((0, grid.size)), 0, "no states", {}
    if s.n_states == 0:
        # only quadratures (an energy audit of an algebraic model): integrate them as states
        nq = pb.quad.numel()
        qpb = Problem(ca.SX.sym("quad", nq), s.t, pb.p, pb.quad, pb.p_value, np.zeros(nq),
                      grid, pb.rtol, pb.atol, pb.max_steps, None, pb.max_step, None)
        t, q, status, message, stats = _integrate(solver, qpb, segs, ends)
        keep = _on_grid(t, grid)
        stats["quad"] = q[:, keep]
        message = "no states; quadratures integrated" if status == 0 else message
        return t[keep], np.zeros((0, int(keep.sum()))), status, message, stats
    t, x, status, message, stats = _integrate(solver, pb, segs, ends)
    keep = _on_grid(t, grid)
    if "quad" in stats:
        stats["quad"] = stats["quad"][:, keep]
    return t[keep], x[:, keep], status, message, stats


def _cut_divergence(s: Any, t: np.ndarray, x: np.ndarray, status: int, message: str,
                    max_abs: float, stats: dict[str, Any]
                    ) -> tuple[np.ndarray, np.ndarray, int, str]:
    """End the data where a state first leaves the finite range ``|x| <= max_abs``."""
    bad = ~np.isfinite(x) | (np.abs(x) > max_abs)
    if not bad.any():
        return t, x, status, message
    k = int(np.argmax(bad.any(axis=0)))
    which = s.states[int(np.argmax(bad[:, k]))] if s.n_states else "?"
    message = (f"diverged: state {which} left |x| <= {max_abs:g} at t = {t[k]:.6g}; "
               f"data kept up to t = {t[max(k - 1, 0)]:.6g}")
    if "quad" in stats:
        stats["quad"] = stats["quad"][:, :max(k, 1)]
    return t[:max(k, 1)], x[:, :max(k, 1)], 1, message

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
    efun = ca.Function("E", [s.xz, s.u, s.t, s.p], [sum(s.energy.values(), ca.SX(0))])
    e = np.asarray(efun.map(res.t.size)(res.y, res.u, res.t[None, :], model.param_values))
    stored = e.ravel() + q[2]
    # cumulative from the first returned time (t_eval may start after t0)
    return EnergyAudit(res.t, q[0] - q[0, 0], q[1] - q[1, 0], stored, res.status, res.message)


__all__ = ["SOLVERS", "CvodesAdams", "CvodesBDF", "EnergyAudit", "Idas", "InputSpec", "Problem",
           "ScipyLSODA", "ScipyRK45", "ScipyRadau", "SimulationResult", "Solver",
           "energy_audit", "input_expressions", "register_solver", "simulate"]
