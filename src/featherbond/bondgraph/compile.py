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
    zsolve : casadi.Function or None
        A DAE only (``system.kind == "dae"``): ``(x, u, t, p) -> z``, Newton's solution of
        ``0 = g(x, z, u, t)`` from the system's ``z_guess``. ``f`` and its Jacobians are
        then the *reduced* dynamics ``x' = f(x, z(x, u, t), u, t)`` (exact derivatives by
        the implicit function theorem), and ``g`` and :meth:`bond_function` take
        ``x`` followed by ``z`` (as a DAE run's result holds them).
    """

    system: EquationSystem
    param_values: np.ndarray
    f: ca.Function
    g: ca.Function
    jac_x: ca.Function
    jac_u: ca.Function
    _bonds: ca.Function | None = field(default=None, repr=False)
    zsolve: ca.Function | None = field(default=None, repr=False)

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
        if name in self.system.algebraic:  # a DAE's unknowns follow the states (results)
            return self.system.n_states + self.system.algebraic.index(name)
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
        out = CompiledModel(self.system, new, self.f, self.g, self.jac_x, self.jac_u, self._bonds,
                            self.zsolve)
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
        """``y`` at one point (of a DAE: ``x`` alone, ``z`` solved for, or ``x`` then
        ``z``)."""
        uv = self._u(u)
        return np.asarray(self.g(self._xz(x, uv, t), uv, t, self.param_values)).ravel()

    def algebraic(self, x: Any, u: Any = None, t: float = 0.0) -> np.ndarray:
        """A DAE's algebraic unknowns ``z`` solving ``0 = g(x, z, u, t)`` (Newton from
        ``system.z_guess``); empty for an ODE."""
        if self.zsolve is None:
            return np.zeros(0)
        return np.asarray(self.zsolve(x, self._u(u), t, self.param_values)).ravel()

    def _xz(self, x: Any, u: np.ndarray, t: float) -> np.ndarray:
        xv = np.asarray(x, dtype=float).ravel()
        if self.zsolve is None or xv.size != self.system.n_states:
            return xv
        return np.concatenate([xv, self.algebraic(xv, u, t)])

    def bond_function(self) -> ca.Function:
        """``(x, u, t, p) -> (e, f)`` of every bond (of a DAE: ``x`` followed by ``z``)."""
        if self._bonds is None:
            s = self.system
            self._bonds = ca.Function("bonds", [s.xz, s.u, s.t, s.p], [s.bond_e, s.bond_f],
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
    if s.kind == "dae":
        model = _compile_dae(s)
        return model.with_params(params) if params else model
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


def _compile_dae(s: EquationSystem) -> CompiledModel:
    """A DAE's functions: the reduced dynamics through a Newton solve of ``g`` for ``z``
    (the implicit function theorem gives their exact Jacobians) and ``g`` of ``(x, z)``."""
    names = ["x", "u", "t", "p"]
    g = ca.Function("g", [s.xz, s.u, s.t, s.p], [s.y], names, ["y"])
    if not s.n_algebraic:
        args = [s.x, s.u, s.t, s.p]
        f = ca.Function("f", args, [s.f], names, ["xdot"])
        jx = ca.Function("jac_x", args, [ca.jacobian(s.f, s.x)], names, ["A"])
        ju = ca.Function("jac_u", args, [ca.jacobian(s.f, s.u)], names, ["B"])
        return CompiledModel(s, s.param_values.copy(), f, g, jx, ju)
    par = ca.vertcat(s.x, s.u, s.t, s.p)
    rf = ca.rootfinder("zsolve_rf", "newton", {"x": s.z, "p": par, "g": s.alg},
                       {"error_on_fail": False, "abstol": 1e-13, "max_iter": 100})
    fz = ca.Function("fz", [s.x, s.z, s.u, s.t, s.p], [s.f])
    xm, um = ca.MX.sym("x", s.n_states), ca.MX.sym("u", s.u.numel())
    tm, pm = ca.MX.sym("t"), ca.MX.sym("p", s.p.numel())
    zm = rf(ca.DM(s.z_guess), ca.vertcat(xm, um, tm, pm))
    xdot = fz(xm, zm, um, tm, pm)
    args = [xm, um, tm, pm]
    f = ca.Function("f", args, [xdot], names, ["xdot"])
    jx = ca.Function("jac_x", args, [ca.jacobian(xdot, xm)], names, ["A"])
    ju = ca.Function("jac_u", args, [ca.jacobian(xdot, um)], names, ["B"])
    zs = ca.Function("zsolve", args, [zm], names, ["z"])
    return CompiledModel(s, s.param_values.copy(), f, g, jx, ju, None, zs)
