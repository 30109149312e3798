"""The check of a run's starting point: the right-hand side and its Jacobian at ``x0``.

A law that is singular where the model starts (``log(k*q)`` at ``q = 0``, ``sqrt(q)``
whose slope is infinite at 0) makes CVODES fail at its first step with a message about
error tests. Before integrating, :func:`start_problem` evaluates ``x'`` and ``df/dx`` at
``(x0, t0)`` (one call of a function built once per prepared run); when an entry is not
finite, it names the states, the Jacobian entries and the element whose law produces
the first non-finite bond variable, and the run ends there as a failed result.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

__all__ = ["start_problem"]


def _start_function(prep: Any, t: Any) -> Any:
    if getattr(prep, "start", None) is None:
        prep.start = ca.Function("start", [prep.x, t, prep.p],
                                 [prep.ode, ca.jacobian(prep.ode, prep.x)])
    return prep.start


def start_problem(model: Any, prep: Any, plan: Any, xinit: np.ndarray, xv: np.ndarray,
                  t0: float, t_end: float, p_run: np.ndarray) -> str | None:
    """``None`` when ``x'`` and ``df/dx`` are finite at the start, else what is not and why.

    Parameters
    ----------
    model : CompiledModel
    prep : the prepared run (simulate's ``_Prepared``).
    plan : InputPlan
    xinit, xv : numpy.ndarray
        The initial state as the solver sees it (scaled) and as the model names it.
    t0, t_end : float
        Start of the run and end of its first segment.
    p_run : numpy.ndarray
        The run's parameter vector (without the segment bounds).
    """
    s = model.system
    if s.n_states == 0:
        return None
    key = (xinit.tobytes(), p_run.tobytes(), t0, t_end)
    if getattr(prep, "start_ok", None) == key:  # a repeated run from the same start
        return None
    if plan.reads_states:  # state feedback: the Jacobian of the closed loop (built once per run)
        seg = np.array([t0, t_end])[:prep.n_seg]
        f0, j0 = _start_function(prep, s.t)(xinit, t0, np.concatenate([p_run, seg]))
    else:  # the model's own compiled f and df/dx at the inputs' start values
        u0 = _inputs_at(prep, s, plan, xv, t0, p_run)
        f0 = model.f(xv, u0, t0, model.param_values)
        j0 = model.jac_x(xv, u0, t0, model.param_values)
    f0 = np.asarray(f0).ravel()
    nz = np.asarray(j0.nonzeros(), dtype=float)
    if np.all(np.isfinite(f0)) and np.all(np.isfinite(nz)):
        prep.start_ok = key
        return None
    r, c = j0.sparsity().get_triplet()
    bad = [(int(i), int(j), float(v)) for i, j, v in zip(r, c, nz, strict=True)
           if not np.isfinite(v)]
    return _explain(model, plan, xv, t0, p_run, f0, bad)


def _inputs_at(prep: Any, s: Any, plan: Any, xv: np.ndarray, t0: float,
               p_run: np.ndarray) -> np.ndarray:
    if not s.u.numel():
        return np.zeros(0)
    if prep.ufun is None:
        prep.ufun = ca.Function("u", [s.x, s.t, ca.vertcat(s.p, plan.num_syms)], [plan.expr])
    return np.asarray(prep.ufun(xv, t0, p_run)).ravel()


def _explain(model: Any, plan: Any, xv: np.ndarray, t0: float, p_run: np.ndarray,
             f0: np.ndarray, bad: list[tuple[int, int, float]]) -> str:
    s = model.system
    names = s.states
    parts: list[str] = []
    rows = np.flatnonzero(~np.isfinite(f0))
    if rows.size:
        parts.append("x' of " + ", ".join(f"{names[i]} = {f0[i]:g}" for i in rows[:6]))
    if bad:
        parts.append("Jacobian " + ", ".join(f"d({names[i]}')/d({names[j]}) = {v:g}"
                                             for i, j, v in bad[:6]))
    origin = _origin(model, plan, xv, t0, p_run, jacobian=not rows.size)
    at = ", ".join(f"{n} = {v:g}" for n, v in zip(names, xv, strict=True))
    return (f"not finite at the initial state (t = {t0:g}): {'; '.join(parts)}"
            f"{'; ' + origin if origin else ''}. The run was not started (initial "
            f"state: {at[:300]}{' ...' if len(at) > 300 else ''}); start from a regular "
            f"state or write the law so that it is regular there")


def _computing(model: Any, bond: int, var: str) -> str:
    """The element that computes effort (``var = "e"``) or flow of ``bond``."""
    s = model.system
    b = s.flat.bonds[bond]
    tail, head = b.tail[0], b.head[0]
    effort_by = tail if s.causality.imposes_effort(s.flat, tail, bond) else head
    if var == "e":
        return effort_by
    return head if effort_by == tail else tail


def _origin(model: Any, plan: Any, xv: np.ndarray, t0: float, p_run: np.ndarray,
            jacobian: bool) -> str:
    """The element whose law gives the first non-finite bond variable (or its slope)."""
    s = model.system
    nb = len(s.bond_names)
    if nb == 0:
        return ""
    p = model.param_values
    ufun = ca.Function("u", [s.x, s.t, ca.vertcat(s.p, plan.num_syms)], [plan.expr])
    u0 = np.asarray(ufun(xv, t0, p_run)).ravel()
    vec = ca.vertcat(s.bond_e, s.bond_f)
    if jacobian:
        out = ca.Function("dbonds", [s.x, s.u, s.t, s.p], [ca.jacobian(vec, s.x)])(
            xv, u0, t0, p)
        vals = np.asarray(ca.DM(out).full())
        flags = ~np.all(np.isfinite(vals), axis=1)
    else:
        out = ca.Function("bonds", [s.x, s.u, s.t, s.p], [vec])(xv, u0, t0, p)
        vals = np.asarray(out).ravel()
        flags = ~np.isfinite(vals)
    hits = [(("e", "f")[int(k) // nb], int(k) % nb) for k in np.flatnonzero(flags)]
    if not hits:
        return ""
    flat = s.flat

    def rank(hit: tuple[str, int]) -> tuple[int, int]:
        el = flat.elements[_computing(model, hit[1], hit[0])].element
        has_law = el.law is not None or el.law_f is not None or any(
            isinstance(v, str) for v in el.params.values())
        return (0 if has_law else 1, hit[1])

    var, bond = min(hits, key=rank)
    path = _computing(model, bond, var)
    el = flat.elements[path].element
    law = el.law if el.law is not None else el.law_f
    what = "the slope of the " if jacobian else ""
    value = "" if jacobian else f" = {vals[(0 if var == 'e' else nb) + bond]:g}"
    law_txt = f" (law {law!r})" if law else ""
    own = [n for n, info in zip(s.states, s.state_info, strict=True) if info.element == path]
    at = f" at {own[0]} = {xv[s.states.index(own[0])]:g}" if own else ""
    return (f"produced by {el.kind} {path}{law_txt}: {what}"
            f"{'effort' if var == 'e' else 'flow'} of bond {s.bond_names[bond]}{value}{at}")
