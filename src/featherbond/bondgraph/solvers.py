"""Solvers by name: CVODES (BDF, Adams) and IDAS through CasADi and SciPy's RK45, Radau,
LSODA.

See :mod:`featherbond.bondgraph.simulate` for the table; a new solver subclasses
:class:`Solver` and registers with :func:`register_solver`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np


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
    #: a DAE's algebraic unknowns, their equations ``0 = alg(x, z, t, p)`` and their
    #: (consistent) start values; ``None`` for an ODE
    z: Any = None
    alg: Any = None
    z0: np.ndarray | None = None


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
        opts = dict(self.options, reltol=pb.rtol, abstol=pb.atol, max_num_steps=pb.max_steps)
        if pb.quad is not None:
            dae["quad"] = pb.quad
            # the quadratures (the energy audit's supplied and dissipated energy) under the
            # solver's error control too: without it CVODES' steps, sized for the states
            # alone, integrate them with an O(h^2) error per step (x' = 1, q' = x gave
            # q(0.05) = 0.00256 instead of 0.00125)
            opts["quad_err_con"] = True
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

    def _start(self, pb: Problem) -> np.ndarray:
        """The first output column (the initial state)."""
        return pb.x0.reshape(-1, 1)

    def run(self, pb: Problem) -> tuple[np.ndarray, np.ndarray, int, str, dict[str, Any]]:
        n = len(pb.t_grid) - 1
        x0 = self._start(pb)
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


@register_solver
class Idas(CvodesBDF):
    """IDAS (variable-order BDF for DAEs) through CasADi, with a sparse LU: the solver of
    the DAE path (``x' = f(x, z)``, ``0 = g(x, z)``); an ODE integrates too.

    Its output columns are ``x`` followed by ``z``; the problem's ``z0`` should be
    consistent (``simulate`` solves ``g`` for it first), IDAS' own initial-condition
    calculation (``calc_ic``) then only polishes it. The algebraic unknowns are kept out
    of the error test (``suppress_algebraic``): they follow the states through ``g``
    (with them in it, a held nonlinear storage failed its first step at rtol 1e-9).
    """

    name = "idas"
    stiff = True
    options: dict[str, Any] = {"linear_solver": "csparse", "suppress_algebraic": True}

    def _has_z(self, pb: Problem) -> bool:
        return pb.z is not None and bool(pb.z.numel())

    def _start(self, pb: Problem) -> np.ndarray:
        if not self._has_z(pb):
            return pb.x0.reshape(-1, 1)
        z0 = np.zeros(pb.z.numel()) if pb.z0 is None else pb.z0
        return np.concatenate([pb.x0, z0]).reshape(-1, 1)

    def _integrator(self, pb: Problem, grid: np.ndarray) -> ca.Function:
        dae = {"x": pb.x, "t": pb.t, "p": pb.p, "ode": pb.ode}
        if self._has_z(pb):
            dae["z"], dae["alg"] = pb.z, pb.alg
        opts = dict(self.options, reltol=pb.rtol, abstol=pb.atol, max_num_steps=pb.max_steps,
                    calc_ic=True)
        if pb.quad is not None:
            dae["quad"] = pb.quad
            opts["quad_err_con"] = True
        if math.isfinite(pb.max_step):
            opts["max_step_size"] = float(pb.max_step)
        return ca.integrator("sim", "idas", dae, float(pb.t_grid[0]), list(grid), opts)

    def _call(self, pb: Problem, k: int) -> tuple[np.ndarray, np.ndarray | None]:
        if not self._has_z(pb):
            return super()._call(pb, k)
        grid = pb.t_grid[1:k + 1]
        F: Any
        key = (float(pb.t_grid[0]), grid.tobytes())
        F = None if pb.cache is None else pb.cache.get(key)
        if F is None:
            F = self._integrator(pb, grid)
            if pb.cache is not None:
                pb.cache[key] = F
        nz = int(pb.z.numel())
        z0 = np.ascontiguousarray(np.zeros(nz) if pb.z0 is None else pb.z0, dtype=float)
        x0 = np.ascontiguousarray(pb.x0, dtype=float)
        p = np.ascontiguousarray(pb.p_value, dtype=float)
        # x and z written straight into one array (see _evaluate)
        out = np.zeros((x0.size + nz, k), order="F")
        xf = np.zeros((x0.size, k), order="F")
        zf = np.zeros((nz, k), order="F")
        nq = int(pb.quad.numel()) if pb.quad is not None else 0
        qf = np.zeros((nq, k), order="F")
        buf, run = F.buffer()
        buf.set_arg(F.index_in("x0"), x0.data)
        buf.set_arg(F.index_in("z0"), z0.data)
        if p.size:
            buf.set_arg(F.index_in("p"), p.data)
        buf.set_res(F.index_out("xf"), xf.reshape(-1, order="F").data)
        buf.set_res(F.index_out("zf"), zf.reshape(-1, order="F").data)
        if nq:
            buf.set_res(F.index_out("qf"), qf.reshape(-1, order="F").data)
        run()
        out[:x0.size], out[x0.size:] = xf, zf
        return out, (qf if pb.quad is not None else None)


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


__all__ = ["SOLVERS", "Solver", "Problem", "register_solver", "CvodesBDF", "CvodesAdams", "Idas",
           "ScipyRK45", "ScipyRadau", "ScipyLSODA"]
