"""The DAE path: consistent initial conditions and IDAS runs of a semi-explicit DAE.

A model whose explicit reduction is impossible (``derive(..., dae="auto")``, see
:func:`~featherbond.bondgraph.derive`) keeps ``x' = f(x, z, u, t)``, ``0 = g(x, z, u, t)``.
Before integrating, :func:`consistent_initial` solves ``g(x0, z, u0) = 0`` for ``z``
(CasADi's Newton rootfinder, from the system's ``z_guess`` or the values given), checks
that ``g_z`` is regular there (index 1) and names what cannot be made consistent; the run
is then IDAS (:class:`~featherbond.bondgraph.solvers.Idas`), piecewise between the
inputs' breakpoints like every run, ``z`` made consistent again at every segment start.

The state of a dependent storage element whose law has no unique inverse is one of the
unknowns ``z``: an ``initial`` given for it (on the element, or in ``x0`` by its name)
is only a guess, *repaired* to the value its law and the imposed effort or flow fix;
``stats["repaired"]`` lists each repair as ``name -> (given, consistent)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from types import SimpleNamespace
from typing import Any

import casadi as ca
import numpy as np

from .compile import CompiledModel
from .errors import DAEIndexError, InconsistentInitialError, ParameterError
from .inputs import plan_inputs, segment_inputs
from .results import SimulationResult
from .solvers import Idas, Problem

__all__ = ["consistent_initial", "simulate_dae"]

_TOL = 1e-12  # a residual of g above this (relative to its scale) is not consistent
_NEWTON_MAX = 8  # up to this many unknowns, z is polished by closed-form Newton steps
_COND = 1e12  # g_z with a larger condition number is taken as singular (index above 1)


class _PreparedDAE:
    """The DAE of one run structure with the inputs substituted, and its integrators (a
    plain class: a dataclass costs ~10 ms to create when the module is first imported)."""

    def __init__(self, ode: Any, alg: Any, quad: Any, p: Any, n_seg: int, x: Any,
                 z: Any, par: Any) -> None:
        self.ode, self.alg, self.quad, self.p, self.n_seg = ode, alg, quad, p, n_seg
        self.x = x  # the states integrated: x, then the quadratures
        self.gfun = ca.Function("g0", [z, par], [alg, ca.jacobian(alg, z)])
        self._rf_args = (z, alg, par)
        self._rf: Any = None
        self.integrators: dict[Any, Any] = {}
        self.ufun: Any = None
        self.rf_map: Any = None  # (n, the polishing function mapped over n output times)
        self.newton: Any = None  # two Newton steps on g in closed form (few unknowns)
        self.newton_rows: Any = None  # the states those steps read
        self.n_x = 0  # how many of par's entries are states

    @property
    def rf(self) -> Any:
        """CasADi's Newton rootfinder on ``g`` (built when first needed)."""
        if self._rf is None:
            self._rf = _solver_functions(*self._rf_args)[0]
        return self._rf

    def solve(self, s: Any, guess: np.ndarray, par: np.ndarray, where: str) -> np.ndarray:
        """``z`` with ``g = 0`` at ``par`` (states, time, parameters), checked."""
        z = guess
        if self.newton is not None:  # closed-form Newton steps, iterated
            sub = np.concatenate([par[self.newton_rows], par[self.n_x:]])
            for _ in range(30):
                z_new = np.asarray(self.newton(z, sub)).ravel()
                if not np.all(np.isfinite(z_new)):
                    break
                done = np.all(np.abs(z_new - z) <= 1e-15 * (1.0 + np.abs(z_new)))
                z = z_new
                if done:
                    break
            r = np.asarray(self.gfun(z, par)[0]).ravel()
            if np.all(np.isfinite(z)) and np.all(np.abs(r) <= _TOL * (1.0 + np.abs(z).max())):
                return _solve(s, None, self.gfun, guess, par, where, z)
        return _solve(s, self.rf, self.gfun, guess, par, where)


def _check_start(s: Any, z: np.ndarray, res: np.ndarray, gz: np.ndarray, given: np.ndarray,
                 where: str) -> None:
    """Raise on residuals left or a singular ``g_z`` at the solution ``z``."""
    scale = 1.0 + float(np.max(np.abs(z))) if z.size else 1.0
    bad = [i for i in range(res.size) if not (abs(res[i]) <= _TOL * scale)]
    if bad:
        els = list(dict.fromkeys(s.algebraic_elements[i] for i in bad))
        what = "; ".join(f"{s.algebraic_meaning[i]} (unknown {s.algebraic[i]}, guess "
                         f"{given[i]:g}): residual {res[i]:.3g}" for i in bad)
        raise InconsistentInitialError(
            f"{s.name}: the initial conditions {where} cannot be made consistent: "
            f"0 = g(x0, z, u0) has no solution near the guess for {what}; elements "
            f"{', '.join(els)}: no value of their unknowns satisfies their equations",
            elements=els)
    if gz.size and (not np.all(np.isfinite(gz)) or np.linalg.cond(gz) > _COND):
        culprits = _singular_unknowns(gz)
        els = list(dict.fromkeys(s.algebraic_elements[j] for j in culprits))
        raise DAEIndexError(
            f"{s.name}: the DAE has index above 1 {where}: its algebraic Jacobian g_z is "
            f"singular at the consistent point, so "
            f"{', '.join(s.algebraic_meaning[j] for j in culprits)} "
            f"(elements {', '.join(els)}) are not fixed by the states and inputs there",
            elements=els)


def _singular_unknowns(gz: np.ndarray) -> list[int]:
    """The unknowns in the null space of a singular ``g_z`` (all where it is not finite)."""
    if not np.all(np.isfinite(gz)):
        cols = np.where(~np.all(np.isfinite(gz), axis=0))[0]
        return [int(j) for j in cols] or list(range(gz.shape[1]))
    _, sv, vt = np.linalg.svd(gz)
    v = np.abs(vt[-1])
    return [int(j) for j in np.where(v > 1e-6 * float(v.max()))[0]]


def _guess(model: CompiledModel, z_guess: Any) -> np.ndarray:
    s = model.system
    g = s.z_guess.copy()
    if isinstance(z_guess, Mapping):
        for k, v in z_guess.items():
            if k not in s.algebraic:
                raise ParameterError(f"{s.name}: no algebraic unknown {k!r} (unknowns: "
                                     f"{', '.join(s.algebraic) or 'none'})", parameter=k)
            g[s.algebraic.index(k)] = float(v)
    elif z_guess is not None:
        g = np.asarray(z_guess, dtype=float).reshape(s.n_algebraic)
    return g


def _solver_functions(z: Any, alg: Any, par: Any) -> tuple[Any, Any]:
    rf = ca.rootfinder("z0", "newton", {"x": z, "p": par, "g": alg},
                       {"error_on_fail": False, "abstol": 1e-14, "max_iter": 200})
    gfun = ca.Function("g0", [z, par], [alg, ca.jacobian(alg, z)])
    return rf, gfun


def _solve(s: Any, rf: Any, gfun: Any, guess: np.ndarray, par: np.ndarray, where: str,
           z: np.ndarray | None = None) -> np.ndarray:
    if z is None:
        z = np.asarray(rf(guess, par)).ravel()
    if not np.all(np.isfinite(z)):
        z = guess.copy()
    r, gz = gfun(z, par)
    _check_start(s, z, np.asarray(r).ravel(), np.asarray(gz), guess, where)
    return z


def consistent_initial(model: CompiledModel, x0: Any = None, u0: Any = None,
                       t0: float = 0.0, z_guess: Any = None) -> np.ndarray:
    """The algebraic unknowns ``z`` consistent with ``(x0, u0, t0)``: ``g(x0, z, u0) = 0``.

    Parameters
    ----------
    model : CompiledModel
        Of a DAE (``model.system.kind == "dae"``); an ODE has no unknowns (empty result).
    x0 : array, optional
        The states (default: the elements' initial values).
    u0 : array or mapping, optional
        The inputs (default: their nominal values).
    t0 : float
        The time.
    z_guess : array or mapping, optional
        Where Newton starts (default: ``system.z_guess``); a mapping by unknown name.

    Returns
    -------
    numpy.ndarray
        ``z`` in ``system.algebraic`` order.

    Raises
    ------
    InconsistentInitialError
        No solution near the guess, naming the elements whose equations stay unsatisfied.
    DAEIndexError
        ``g_z`` singular at the solution (index above 1), naming the elements involved.
    ParameterError
        An unknown name in ``z_guess``.
    """
    s = model.system
    if s.kind != "dae" or not s.n_algebraic:
        return np.zeros(0)
    xv = s.x0.copy() if x0 is None else np.asarray(x0, dtype=float).reshape(s.n_states)
    cache = s.__dict__.setdefault("_dae_point", {})
    if "fns" not in cache:
        cache["fns"] = _solver_functions(s.z, s.alg, ca.vertcat(s.x, s.u, s.t, s.p))
    rf, gfun = cache["fns"]
    par = np.concatenate([xv, model._u(u0), [float(t0)], model.param_values])
    return _solve(s, rf, gfun, _guess(model, z_guess), par, f"at t = {float(t0):g}")


def _prepare(s: Any, plan: Any, quad_in: Any) -> _PreparedDAE:
    """Substitute the inputs (read strictly inside each segment, like the ODE path)."""
    uexpr, seg_syms = segment_inputs(s, plan)
    if s.u.numel():
        ode, alg = ca.substitute([s.f, s.alg], [s.u], [uexpr])
        quad = ca.substitute(quad_in, s.u, uexpr) if quad_in is not None else None
    else:
        ode, alg, quad = s.f, s.alg, quad_in
    p = ca.vertcat(s.p, plan.num_syms, seg_syms)
    x = s.x
    if quad is not None:  # quadratures as states: IDAS' own quadratures drift (1e-7 where
        # CVODES is exact: q' = x, x' = 1 gave q(0.05) = 0.0512501)
        qs = ca.SX.sym("quad", quad.numel())
        x, ode = ca.vertcat(s.x, qs), ca.vertcat(ode, quad)
    prep = _PreparedDAE(ode, alg, quad, p, int(seg_syms.numel()), x, s.z,
                        ca.vertcat(s.x, s.t, p))
    prep.n_x = s.n_states
    if 0 < s.z.numel() <= _NEWTON_MAX:
        # polishing IDAS' interpolant (error ~ tolerance): two Newton steps, quadratic,
        # as one SX function (the rootfinder plugin costs far more per call)
        # only the states g reads are passed (a large dense argument costs more to convert
        # than the steps cost to evaluate)
        rows = sorted(set(ca.jacobian(alg, s.x).sparsity().get_triplet()[1]))
        xs = ca.vertcat(*[s.x[i] for i in rows]) if rows else ca.SX(0, 1)
        par = ca.vertcat(xs, s.t, p)
        gz = ca.jacobian(alg, s.z)
        z1 = s.z - ca.solve(gz, alg)
        z2 = z1 - ca.substitute(ca.solve(gz, alg), s.z, z1)
        prep.newton = ca.Function("newton2", [s.z, par], [z2])
        prep.newton_rows = np.asarray(rows, dtype=int)
    return prep


def _polish(prep: _PreparedDAE, x: np.ndarray, z: np.ndarray, t: np.ndarray,
            pv: np.ndarray) -> np.ndarray:
    """The algebraic unknowns at the output times solved from the states there: IDAS
    interpolates them between its steps, and keeps them out of its error test (they are
    functions of the states through ``g``), so its interpolant is only a guess."""
    n = t.size
    xs = x if prep.newton is None else x[prep.newton_rows]
    par = np.vstack([xs, t[None, :], np.repeat(pv[:, None], n, axis=1)])
    if prep.rf_map is None or prep.rf_map[0] != n:
        prep.rf_map = (n, (prep.newton or prep.rf).map(n))
    out = np.asarray(prep.rf_map[1](z, par)).reshape(z.shape)
    return np.where(np.isfinite(out), out, z)


def _split_x0(model: CompiledModel, x0: Any) -> tuple[np.ndarray, dict[str, float]]:
    """The initial states, and the guesses given for algebraic unknowns by name."""
    s = model.system
    xv = s.x0.copy()
    guesses: dict[str, float] = {}
    if isinstance(x0, Mapping):
        for k, v in x0.items():
            if k in s.algebraic:
                guesses[k] = float(v)
            else:
                xv[model.state_index(k)] = float(v)
    elif x0 is not None:
        xv = np.asarray(x0, dtype=float).reshape(s.n_states)
    return xv, guesses


def simulate_dae(model: CompiledModel, t_span: Sequence[float], *, t_eval: Any = None,
                 x0: Any = None, inputs: Any = None, method: str = "idas",
                 rtol: float = 1e-6, atol: Any = 1e-9, max_steps: int = 100000,
                 max_abs: float = 1e12, input_dt: float | None = None,
                 params: Mapping[str, float] | None = None, n_out: int = 201,
                 max_step: float | None = None, _quad: Any = None) -> SimulationResult:
    """:func:`~featherbond.bondgraph.simulate` of a DAE (it calls this one): IDAS from
    consistent initial conditions, segment by segment.

    Parameters
    ----------
    model, t_span, t_eval, inputs, rtol, max_steps, max_abs, input_dt, params, n_out, max_step
        As for :func:`~featherbond.bondgraph.simulate`.
    x0 : array or mapping, optional
        The initial states; a mapping may also give a guess for an algebraic unknown by
        its name (the state of a dependent storage element kept implicit), repaired to
        the consistent value.
    method : str
        ``"idas"`` (``"bdf"``, the default of ``simulate``, means IDAS here).
    atol : float or sequence
        IDAS takes one absolute tolerance: the smallest given.

    Returns
    -------
    SimulationResult
        ``y`` holds the states followed by the algebraic unknowns (``state_names`` too);
        an initial point that cannot be made consistent, or is of index above 1, is a
        failed result (status -1) whose message names the elements.
        ``stats["repaired"]`` maps each unknown whose given guess was changed to
        ``(given, consistent)``.

    Raises
    ------
    ParameterError, UnknownElementError
        For bad arguments (nothing is integrated).
    """
    from .simulate import (
        _CACHE_SIZE,
        _cut_divergence,
        _on_grid,
        _output_grid,
        _run_cache,
        _segments,
    )

    start = time.perf_counter()
    if method not in ("idas", "bdf"):
        raise ParameterError(f"{model.system.name} is a DAE ({model.system.kind_reason}): "
                             f"it integrates with method 'idas', not {method!r}",
                             parameter="method")
    if params:
        model = model.with_params(params)
    s = model.system
    grid, prepended = _output_grid(t_span, t_eval, n_out)
    if max_step is not None and not (math.isfinite(float(max_step)) and float(max_step) > 0):
        raise ParameterError(f"max_step must be a positive time, got {max_step!r}",
                             parameter="max_step")
    xv, given = _split_x0(model, x0)
    guess = _guess(model, given)
    plan = plan_inputs(model, inputs, float(grid[0]), float(grid[-1]), input_dt,
                       as_params=True)
    step = min(plan.max_step, float(max_step) if max_step is not None else math.inf)
    atol_v = float(np.min(np.asarray(atol, dtype=float)))
    key = None if plan.key is None or _quad is not None else (
        "dae", float(rtol), atol_v, int(max_steps), step, plan.key, plan.breakpoints.tobytes())
    cache: Any = _run_cache(s)  # shared with the ODE path's prepared runs (other keys)
    got = cache.get(key) if key is not None else None
    if isinstance(got, _PreparedDAE):
        prep = got
    else:
        prep = _prepare(s, plan, _quad)
        if key is not None:
            cache[key] = prep
            while len(cache) > _CACHE_SIZE:
                cache.popitem(last=False)
    p_run = np.concatenate([model.param_values, plan.num_values])
    segs = _segments(grid, plan.breakpoints)
    nx, nz = s.n_states, s.n_algebraic
    stats: dict[str, Any] = {"repaired": {}}
    ts: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    qs: list[np.ndarray] = []
    status, message = 0, "finished"
    x_cur, z_cur = xv, guess
    nq = int(prep.quad.numel()) if prep.quad is not None else 0
    q_cur = np.zeros(nq)
    for k, seg in enumerate(segs):
        pv = np.concatenate([p_run, np.array([seg[0], seg[-1]])[:prep.n_seg]])
        try:
            z_new = prep.solve(s, z_cur, np.concatenate([x_cur, [float(seg[0])], pv]),
                               f"at t = {float(seg[0]):g}") if nz else np.zeros(0)
        except (InconsistentInitialError, DAEIndexError) as exc:
            status, message = -1, str(exc)
            if k == 0:
                ts.append(seg[:1])
                cols.append(np.concatenate([x_cur, z_cur]).reshape(-1, 1))
                if prep.quad is not None:
                    qs.append(np.zeros((int(prep.quad.numel()), 1)))
            break
        if k == 0:
            for i, nm in enumerate(s.algebraic):
                if nm in given or s.algebraic_meaning[i].startswith("state of"):
                    if abs(z_new[i] - guess[i]) > 1e-9 * (1.0 + abs(z_new[i])):
                        stats["repaired"][nm] = (float(guess[i]), float(z_new[i]))
        sub = Problem(prep.x, s.t, prep.p, prep.ode, pv, np.concatenate([x_cur, q_cur]), seg,
                      rtol, atol_v, max_steps, None, step,
                      prep.integrators if key is not None else None,
                      s.z if nz else None, prep.alg if nz else None, z_new)
        t, xqz, status, message, _st = Idas().run(sub)
        first = 0 if k == 0 else 1
        if nz and t.size > 1:  # z at the output times: Newton from IDAS' interpolant
            xqz[nx + nq:, 1:] = _polish(prep, xqz[:nx, 1:], xqz[nx + nq:, 1:], t[1:], pv)
        ts.append(t[first:])
        cols.append(np.vstack([xqz[:nx, first:], xqz[nx + nq:, first:]]))
        if nq:
            qs.append(xqz[nx:nx + nq, first:])
        if status != 0 or t.size < seg.size:
            status = status or -1
            break
        x_cur, q_cur, z_cur = xqz[:nx, -1], xqz[nx:nx + nq, -1], xqz[nx + nq:, -1]
    stats["segments"] = len(segs)
    stats["max_step"] = step
    t_all, y_all = np.concatenate(ts), np.hstack(cols)
    keep = _on_grid(t_all, grid)
    t_all, y_all = t_all[keep], y_all[:, keep]
    if qs:
        stats["quad"] = np.hstack(qs)[:, keep]
    names = list(s.states) + list(s.algebraic)

    rows = SimpleNamespace(states=names, n_states=nx + nz)  # what _cut_divergence reads
    t_all, y_all, status, message = _cut_divergence(rows, t_all, y_all, status, message,
                                                    max_abs, stats)
    if prepended and t_all.size > 1:
        t_all, y_all = t_all[1:], y_all[:, 1:]
        if "quad" in stats:
            stats["quad"] = stats["quad"][:, 1:]
    if s.u.numel():
        if prep.ufun is None:
            prep.ufun = ca.Function("u", [s.x, s.t, ca.vertcat(s.p, plan.num_syms)],
                                    [plan.expr])
        u = prep.ufun.map(t_all.size)(y_all[:nx], t_all[None, :], p_run).full() \
            .reshape(len(s.inputs), t_all.size)
    else:
        u = np.zeros((0, t_all.size))
    res = SimulationResult(t=t_all, y=y_all, _outputs=None, u=u, state_names=names,
                           output_names=list(s.outputs), input_names=list(s.inputs),
                           status=status, message=message, method="idas", model=model,
                           wall_time=time.perf_counter() - start, stats=stats)
    if "quad" in stats:
        res.quadratures["quad"] = stats.pop("quad")
    return res
