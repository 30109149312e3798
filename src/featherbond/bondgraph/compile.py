"""Compile an :class:`~featherbond.bondgraph.equations.EquationSystem` into numeric
CasADi functions with exact sparse Jacobians (automatic differentiation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .equations import EquationSystem, rule_violated
from .errors import ParameterError, UnknownElementError


@dataclass
class CompiledModel:
    """Numeric functions of a derived model.

    Attributes
    ----------
    system : EquationSystem
        The symbolic equations.
    param_values : numpy.ndarray
        The parameter vector used by default (nominal values unless overridden).
    f, g : casadi.Function
        ``f(x, u, t, p) -> x'`` and ``g(x, u, t, p) -> y``.
    jac_x, jac_u : casadi.Function
        Exact sparse Jacobians of ``f`` with respect to ``x`` and ``u``.
    """

    system: EquationSystem
    param_values: np.ndarray
    f: ca.Function
    g: ca.Function
    jac_x: ca.Function
    jac_u: ca.Function
    _bonds: ca.Function | None = field(default=None, repr=False)

    # -- names ----------------------------------------------------------------------------
    @property
    def states(self) -> list[str]:
        return self.system.states

    @property
    def inputs(self) -> list[str]:
        return self.system.inputs

    @property
    def outputs(self) -> list[str]:
        return self.system.outputs

    @property
    def params(self) -> list[str]:
        return self.system.params

    @property
    def n_states(self) -> int:
        return self.system.n_states

    @property
    def x0(self) -> np.ndarray:
        return self.system.x0

    def state_index(self, name: str) -> int:
        """Index of a state by name (``p_m1``) or by its element's path (``m1``)."""
        if name in self.system.states:
            return self.system.states.index(name)
        for i, s in enumerate(self.system.state_info):
            if s.element == name:
                return i
        raise UnknownElementError(f"{self.system.name}: no state {name!r}", elements=[name])

    # -- parameters -----------------------------------------------------------------------
    def with_params(self, values: Mapping[str, float] | None = None, **kw: float) -> CompiledModel:
        """A copy using other parameter values (the functions are shared, not rebuilt).

        Raises
        ------
        ParameterError
            For an unknown name, a non-finite value or a non-physical one (e.g. a negative
            mass); nothing is changed.
        """
        vals = dict(values or {}, **kw)
        new = self.param_values.copy()
        for name, v in vals.items():
            if name not in self.system.params:
                close = [p for p in self.system.params if p.endswith(name.split(".")[-1])][:5]
                raise ParameterError(
                    f"{self.system.name}: no parameter {name!r}"
                    + (f" (similar: {', '.join(close)})" if close else ""), parameter=name)
            fv = float(v)
            if not math.isfinite(fv):
                raise ParameterError(f"parameter {name} = {v!r} is not finite", parameter=name)
            rule = self.system.positive_params.get(name)
            if rule is not None and rule_violated(rule, fv):
                raise ParameterError(f"parameter {name} = {fv:g} {rule}", parameter=name,
                                     elements=[name.rsplit(".", 1)[0]])
            new[self.system.params.index(name)] = fv
        out = CompiledModel(self.system, new, self.f, self.g, self.jac_x, self.jac_u, self._bonds)
        return out

    def param(self, name: str) -> float:
        """Current value of a parameter."""
        if name not in self.system.params:
            raise ParameterError(f"{self.system.name}: no parameter {name!r}", parameter=name)
        return float(self.param_values[self.system.params.index(name)])

    # -- evaluation -----------------------------------------------------------------------
    def _u(self, u: Any) -> np.ndarray:
        n = len(self.system.inputs)
        if u is None:
            return self.system.u0
        if isinstance(u, Mapping):
            vec = self.system.u0
            for k, v in u.items():
                if k not in self.system.inputs:
                    raise UnknownElementError(f"{self.system.name}: no input {k!r}")
                vec[self.system.inputs.index(k)] = float(v)
            return vec
        return np.asarray(u, dtype=float).reshape(n)

    def rhs(self, x: Any, u: Any = None, t: float = 0.0) -> np.ndarray:
        """``x'`` at one point."""
        return np.asarray(self.f(x, self._u(u), t, self.param_values)).ravel()

    def output(self, x: Any, u: Any = None, t: float = 0.0) -> np.ndarray:
        """``y`` at one point."""
        return np.asarray(self.g(x, self._u(u), t, self.param_values)).ravel()

    def bond_function(self) -> ca.Function:
        """``(x, u, t, p) -> (e, f)`` of every bond."""
        if self._bonds is None:
            s = self.system
            self._bonds = ca.Function("bonds", [s.x, s.u, s.t, s.p], [s.bond_e, s.bond_f],
                                      ["x", "u", "t", "p"], ["e", "f"])
        return self._bonds

    def jacobian_sparsity(self) -> tuple[np.ndarray, np.ndarray]:
        """Row and column indices of the structural non-zeros of ``df/dx``."""
        sp = self.jac_x.sparsity_out(0)
        rows, cols = sp.get_triplet()
        return np.asarray(rows), np.asarray(cols)


def compile_model(system: EquationSystem,
                  params: Mapping[str, float] | None = None) -> CompiledModel:
    """Build the numeric functions of ``system``.

    Parameters
    ----------
    system : EquationSystem
        From :func:`~featherbond.bondgraph.derive`.
    params : mapping, optional
        Parameter overrides (validated like :meth:`CompiledModel.with_params`).
    """
    s = system
    args = [s.x, s.u, s.t, s.p]
    names = ["x", "u", "t", "p"]
    f = ca.Function("f", args, [s.f], names, ["xdot"])
    g = ca.Function("g", args, [s.y], names, ["y"])
    jx = ca.Function("jac_x", args, [ca.jacobian(s.f, s.x)], names, ["A"])
    ju = ca.Function("jac_u", args, [ca.jacobian(s.f, s.u)], names, ["B"])
    model = CompiledModel(s, s.param_values.copy(), f, g, jx, ju)
    if params:
        model = model.with_params(params)
    return model
