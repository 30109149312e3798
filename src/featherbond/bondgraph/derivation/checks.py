"""Stage: physical checks of the nominal parameters (negative masses, zero inductances,
zero moduli the equations divide by, values that are not finite)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import (
    ParameterError,
)
from .system import EquationSystem


def rule_violated(rule: str, v: float) -> bool:
    """Whether value ``v`` breaks a parameter rule (``must be positive``, ``must not be
    negative``, ``must not be zero ...``)."""
    if rule.startswith("must be positive"):
        return v <= 0
    if rule.startswith("must not be negative"):
        return v < 0
    if rule.startswith("must not be zero"):
        return v == 0
    return False


def _check_positive(sysm: EquationSystem) -> None:
    """Reject non-physical nominal values (negative mass, zero inductance).

    Leaf parameters are checked directly; derived ones (expressions such as ``1/k``)
    that depend on parameters only are evaluated together in one CasADi call.
    """
    import casadi as ca

    vals = dict(zip(sysm.params, sysm.param_values, strict=True))
    derived = dict(sysm.derived_params)
    signals = ca.vertcat(sysm.xz, sysm.u, sysm.t)
    checked: list[tuple[str, str, float]] = []
    pending: list[tuple[str, str, Any]] = []
    for name, rule in sysm.positive_params.items():
        if name in vals:
            checked.append((name, rule, float(vals[name])))
        elif name in derived:
            expr = derived[name]
            if not ca.depends_on(expr, signals):
                pending.append((name, rule, expr))
    if pending:
        fn = ca.Function("v", [sysm.p], [ca.vertcat(*[e for _, _, e in pending])])
        nums = np.asarray(fn(sysm.param_values)).ravel()
        checked += [(n, r, float(v)) for (n, r, _), v in zip(pending, nums, strict=True)]
    problems: list[str] = []
    for name, rule, v in checked:
        if not math.isfinite(v):
            problems.append(f"{name} = {v:g} is not finite")
        elif rule_violated(rule, v):
            problems.append(f"{name} = {v:g} {rule}")
    if problems:
        first = problems[0].split(" ")[0]
        raise ParameterError("non-physical parameter value(s): " + "; ".join(problems),
                             parameter=first, elements=[first.rsplit(".", 1)[0]])
