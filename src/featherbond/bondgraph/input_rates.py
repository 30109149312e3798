"""Inputs that are other inputs' time derivatives (``der(NAME)``), needed by dependent
storage driven by an input (``derive(..., input_derivatives=True)``)."""

from __future__ import annotations

from typing import Any

import casadi as ca

from .errors import ParameterError

__all__ = ["derivative_input"]


def derivative_input(s: Any, items: list[Any], name: str, base: str) -> Any:
    """The expression of ``der(base)``: the time derivative of ``base``'s planned
    expression (exact for an expression of ``t``, 0 for a number, the slope of a sampled
    interpolant).

    Raises
    ------
    ParameterError
        ``base`` reads the states: its derivative would need ``x'``.
    """
    val = items[s.inputs.index(base)]
    if s.x.numel() and ca.depends_on(val, s.x):
        raise ParameterError(
            f"input {name}: {base} reads the states (feedback), so its derivative would "
            f"need x'; give {name} explicitly or drive {base} by an expression of t",
            parameter=name)
    return ca.densify(ca.jacobian(val, s.t))  # the 0 of a constant as a true 0
