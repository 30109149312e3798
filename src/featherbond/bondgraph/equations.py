"""Derive explicit state equations from a causal bond graph.

The derivation lives in :mod:`featherbond.bondgraph.derivation`, one module per stage;
this module keeps the names it always had.
"""

from .derivation import EquationSystem, StateInfo, derive, rule_violated
from .errors import ExpressionError

__all__ = ["EquationSystem", "StateInfo", "derive", "ExpressionError", "rule_violated"]
