"""Inverting a storage law symbolically, for nonlinear storage in derivative causality.

A C with ``e = law(q)`` whose effort is imposed (a chemical species held by a chemostat,
``e = log(k q)`` fixed by an Se) has ``q = law^-1(e)`` and flow ``dq/dt = d/dt law^-1(e)``,
found by the chain rule like the linear case. SymPy solves ``law(q) = e`` for ``q`` on
the small law text; the inverse is used only when it is unique and printable in the
expression language. Otherwise the element stays a ``DerivativeCausalityError``.
"""

from __future__ import annotations

import re
from functools import lru_cache

from ..expr import parse

#: the name standing for the imposed co-energy variable in an inverse law
CO = "co_in"

_SAFE = re.compile(r"[^A-Za-z0-9_]")


@lru_cache(maxsize=256)
def invert_law(law: str, var: str) -> str | None:
    """The text of ``var`` as a function of ``co_in`` where ``law(var) = co_in``, or None
    when SymPy finds no unique inverse (or one the expression language cannot print)."""
    import sympy as sp

    ex = parse(law, where="law")
    names = sorted(ex.names)
    syms = {n: sp.Symbol("n_" + _SAFE.sub("__", n)) for n in names}
    if var not in syms:
        return None
    co = sp.Symbol("n_" + CO)

    def resolve(n: str) -> object:
        return syms[n]

    from ..expr import sympy_backend

    try:
        expr = ex.evaluate(resolve, sympy_backend())
        sols = sp.solve(sp.Eq(expr, co), syms[var], dict=False)
    except Exception:  # noqa: BLE001 - SymPy cannot: no inverse
        return None
    if len(sols) != 1 or sols[0].has(sp.Piecewise, sp.I, sp.LambertW):
        return None
    text = sp.sstr(sols[0]).replace("Abs(", "abs(")
    back = {str(s): n for n, s in syms.items()}
    back[str(co)] = CO
    text = re.sub(r"\bn_[A-Za-z0-9_]+\b", lambda m: back.get(m.group(0), m.group(0)), text)
    try:
        parse(text, where="inverse law")
    except Exception:  # noqa: BLE001
        return None
    return text
