"""Cheap symbolic simplification of laws, applied as the CasADi expressions are built.

CasADi builds ``exp(log(k*q))`` as written: NaN (and a NaN Jacobian) at ``q = 0``, where
the law itself, ``k*q``, is regular. A chemical species (a C with effort ``log(k q)``)
feeding a reaction (an R whose flow is ``r exp(e)``) gives exactly this. The rules below
remove such pairs when the outer function is applied, so they act on the derived
equations, across elements, not only inside one law text:

* ``exp(log(u)) = u``; ``exp(c log(u)) = u**c`` for a constant ``c`` (stoichiometry);
  ``exp(a + log(u) - log(v)) = exp(a) u / v`` (a sum is split term by term);
* ``log(exp(u)) = u``;
* ``sqrt(u)**2 = u``, ``sqrt(u**2) = |u|``.

Each rule holds wherever the original is defined, and extends it to the points where
only an intermediate step was singular (as SymPy's automatic ``exp(log(x)) = x`` does).
The walk looks only at the top few nodes of the argument: the cost is constant per call.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

__all__ = ["exp", "log", "power", "sqrt"]

_MAX_TERMS = 64  # a sum split further than this is left as it is


def _scalar_sx(a: Any) -> bool:
    return isinstance(a, ca.SX) and a.numel() == 1 and not a.is_constant() \
        and not a.is_symbolic()


def _terms(a: Any, sign: float, out: list[tuple[float, Any]]) -> bool:
    """Split a sum into signed terms (at most ``_MAX_TERMS``); False when too many."""
    if len(out) > _MAX_TERMS:
        return False
    if _scalar_sx(a) and a.is_op(ca.OP_ADD):
        return _terms(a.dep(0), sign, out) and _terms(a.dep(1), sign, out)
    if _scalar_sx(a) and a.is_op(ca.OP_SUB):
        return _terms(a.dep(0), sign, out) and _terms(a.dep(1), -sign, out)
    if _scalar_sx(a) and a.is_op(ca.OP_NEG):
        return _terms(a.dep(0), -sign, out)
    out.append((sign, a))
    return True


def _log_of(term: Any) -> tuple[Any, Any] | None:
    """``(u, c)`` when ``term`` is ``c * log(u)`` with a constant ``c``, else None."""
    if not _scalar_sx(term):
        return None
    if term.is_op(ca.OP_LOG):
        return term.dep(0), 1.0
    if term.is_op(ca.OP_TWICE) and _scalar_sx(term.dep(0)) and term.dep(0).is_op(ca.OP_LOG):
        return term.dep(0).dep(0), 2.0
    if term.is_op(ca.OP_MUL):
        a, b = term.dep(0), term.dep(1)
        for c, lg in ((a, b), (b, a)):
            if isinstance(c, ca.SX) and c.is_constant() and _scalar_sx(lg) \
                    and lg.is_op(ca.OP_LOG):
                return lg.dep(0), float(c)
    if term.is_op(ca.OP_DIV):
        a, b = term.dep(0), term.dep(1)
        if b.is_constant() and _scalar_sx(a) and a.is_op(ca.OP_LOG) and float(b) != 0:
            return a.dep(0), 1.0 / float(b)
    return None


def _pow(u: Any, c: float) -> Any:
    if c == 1.0:
        return u
    if c == -1.0:
        return 1.0 / u
    if c == 2.0:
        return u * u
    return u**c


def exp(a: Any) -> Any:
    """``exp`` with the log terms of its argument taken out as powers."""
    if not _scalar_sx(a):
        return ca.exp(a)
    terms: list[tuple[float, Any]] = []
    if not _terms(a, 1.0, terms):
        return ca.exp(a)
    factors: list[Any] = []
    rest: Any = None
    for sign, term in terms:
        lg = _log_of(term)
        if lg is not None:
            factors.append(_pow(lg[0], sign * lg[1]))
        else:
            rest = sign * term if rest is None else rest + sign * term
    if not factors:
        return ca.exp(a)
    out = factors[0]
    for f in factors[1:]:
        out = out * f
    return out if rest is None else ca.exp(rest) * out


def log(a: Any) -> Any:
    """``log`` with ``log(exp(u)) = u``."""
    if _scalar_sx(a) and a.is_op(ca.OP_EXP):
        return a.dep(0)
    return ca.log(a)


def sqrt(a: Any) -> Any:
    """``sqrt`` with ``sqrt(u**2) = |u|``."""
    if _scalar_sx(a) and a.is_op(ca.OP_SQ):
        return ca.fabs(a.dep(0))
    return ca.sqrt(a)


def power(a: Any, b: Any) -> Any:
    """``a**b`` with ``sqrt(u)**2 = u``."""
    if _scalar_sx(a) and a.is_op(ca.OP_SQRT) and not isinstance(b, ca.SX) \
            and float(b) == 2.0:
        return a.dep(0)
    if _scalar_sx(a) and a.is_op(ca.OP_SQRT) and isinstance(b, ca.SX) and b.is_constant() \
            and float(b) == 2.0:
        return a.dep(0)
    return a**b
