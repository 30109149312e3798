"""Derive explicit state equations ``x' = f(x, u, t; p)``, ``y = g(x, u, t; p)`` from a
causal bond graph.

How it works
------------
Every bond carries an effort ``e_b`` and a flow ``f_b``; causality says which end
computes which. Each variable is defined by the element that computes it, in terms of
other bond variables, states, parameters, inputs and time. Variables are built on demand
by a memoised depth-first walk, so the cost is linear in the size of the graph.

* **Algebraic loops.** When the walk meets a variable that is already being computed,
  that variable is *torn*: a loop unknown ``z`` stands for it, and ``z = expr(z)`` is kept
  as a residual.
* **Dependent storage** (derivative causality, e.g. a motor rotor and a crank tied by a
  gear). The storage element's output is an unknown ``z``; its law ``z = I d/dt f(x)``
  becomes ``z = I (df/dx) x'(x, u, z) + I df/dt``, with no new state, as 20-SIM does.
* All loop and dependent-storage equations together are linear in the unknowns in
  every model the engine accepts; they are solved symbolically. A system that is not
  linear in its unknowns, or is singular, is an error naming the elements involved.

The same derivation runs on CasADi ``SX`` (the numeric core) or on SymPy (printing).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .causality import Causality, assign_causality
from .elements import FIELDS, TWO_PORTS, standard_into
from .errors import (
    AlgebraicLoopError,
    BondGraphError,
    CausalityConflictError,
    DerivativeCausalityError,
    ExpressionError,
    ParameterError,
    UnknownElementError,
)
from .expr import Backend, casadi_backend, parse, sympy_backend
from .graph import BondGraph, FlatElement, FlatModel, Scope, flatten


# ---------------------------------------------------------------------------------------
# symbolic adaptors
# ---------------------------------------------------------------------------------------
class _Sym:
    """Operations the derivation needs from a symbolic library."""

    def __init__(self, backend: Backend):
        self.backend = backend

    def sym(self, name: str) -> Any:
        raise NotImplementedError

    def vec(self, items: list[Any]) -> Any:
        raise NotImplementedError

    def jacobian(self, f: Any, x: Any) -> Any:
        raise NotImplementedError

    def depends_on(self, f: Any, x: Any) -> bool:
        raise NotImplementedError

    def solve(self, a: Any, b: Any) -> Any:
        raise NotImplementedError

    def substitute(self, f: Any, x: Any, v: Any) -> Any:
        raise NotImplementedError

    def mtimes(self, a: Any, b: Any) -> Any:
        raise NotImplementedError

    def entries(self, v: Any) -> list[Any]:
        raise NotImplementedError

    def matrix(self, rows: list[list[Any]]) -> Any:
        raise NotImplementedError


class _CasadiSym(_Sym):
    def __init__(self) -> None:
        super().__init__(casadi_backend())
        import casadi as ca

        self.ca = ca

    def sym(self, name: str) -> Any:
        return self.ca.SX.sym(name)

    def vec(self, items: list[Any]) -> Any:
        if not items:
            return self.ca.SX(0, 1)
        return self.ca.vertcat(*[self.ca.SX(i) if isinstance(i, (int, float)) else i
                                 for i in items])

    def jacobian(self, f: Any, x: Any) -> Any:
        return self.ca.jacobian(f, x)

    def depends_on(self, f: Any, x: Any) -> bool:
        if x.numel() == 0 or f.numel() == 0:
            return False
        return bool(self.ca.depends_on(f, x))

    def solve(self, a: Any, b: Any) -> Any:
        return self.ca.solve(a, b)

    def substitute(self, f: Any, x: Any, v: Any) -> Any:
        if x.numel() == 0:
            return f
        return self.ca.substitute(f, x, v)

    def mtimes(self, a: Any, b: Any) -> Any:
        return self.ca.mtimes(a, b)

    def entries(self, v: Any) -> list[Any]:
        return [v[i] for i in range(v.numel())]

    def matrix(self, rows: list[list[Any]]) -> Any:
        ca = self.ca
        return ca.vertcat(*[ca.horzcat(*[ca.SX(x) if isinstance(x, (int, float)) else x
                                         for x in r]) for r in rows])


class _SympySym(_Sym):
    def __init__(self) -> None:
        super().__init__(sympy_backend())
        import sympy as sp

        self.sp = sp

    def sym(self, name: str) -> Any:
        return self.sp.Symbol(name)

    def vec(self, items: list[Any]) -> Any:
        return self.sp.Matrix([self.sp.sympify(i) for i in items]) if items \
            else self.sp.zeros(0, 1)

    def jacobian(self, f: Any, x: Any) -> Any:
        if len(x) == 0:
            return self.sp.zeros(len(f), 0)
        return f.jacobian(x)

    def depends_on(self, f: Any, x: Any) -> bool:
        syms = set(x)
        return any(bool(e.free_symbols & syms) for e in f)

    def solve(self, a: Any, b: Any) -> Any:
        return a.LUsolve(b)

    def substitute(self, f: Any, x: Any, v: Any) -> Any:
        if len(x) == 0:
            return f
        return f.subs(dict(zip(list(x), list(v), strict=True)))

    def mtimes(self, a: Any, b: Any) -> Any:
        return a * b

    def entries(self, v: Any) -> list[Any]:
        return list(v)

    def matrix(self, rows: list[list[Any]]) -> Any:
        return self.sp.Matrix([[self.sp.sympify(x) for x in r] for r in rows])


# ---------------------------------------------------------------------------------------
@dataclass
class StateInfo:
    """A state: its name, owner element, kind (``p``, ``q`` or ``x`` for integrators)."""

    name: str
    element: str
    kind: str
    initial: float


@dataclass
class EquationSystem:
    """Explicit state equations of a bond graph, with named states, inputs, outputs.

    Attributes
    ----------
    states, inputs, outputs, params : list of str
        Names, in the order of the vectors ``x``, ``u``, ``y`` and ``p``.
    x, u, p, t : casadi.SX
        Symbols.
    f, y : casadi.SX
        ``x' = f(x, u, t, p)`` and ``y = g(x, u, t, p)``.
    bond_e, bond_f : casadi.SX
        Effort and flow of every bond (``bond_names`` order).
    param_values : numpy.ndarray
        Nominal parameter values.
    """

    name: str
    flat: FlatModel
    causality: Causality
    state_info: list[StateInfo]
    inputs: list[str]
    outputs: list[str]
    params: list[str]
    param_values: np.ndarray
    param_units: dict[str, str]
    positive_params: dict[str, str]
    x: Any
    u: Any
    p: Any
    t: Any
    f: Any
    y: Any
    bond_names: list[str]
    bond_e: Any
    bond_f: Any
    energy: dict[str, Any]
    source_power: dict[str, Any]
    dissipated_power: dict[str, Any]
    storage_power: dict[str, Any]
    loops: list[list[str]] = field(default_factory=list)
    graph: BondGraph | None = None
    input_nominal: dict[str, float] = field(default_factory=dict)
    #: parameters given by expressions (e.g. ``1/k``) that carry a positivity rule
    derived_params: list[tuple[str, Any]] = field(default_factory=list)

    @property
    def u0(self) -> np.ndarray:
        """Nominal input vector (declared defaults; zero otherwise)."""
        return np.array([self.input_nominal.get(n, 0.0) for n in self.inputs], dtype=float)

    @property
    def states(self) -> list[str]:
        return [s.name for s in self.state_info]

    @property
    def x0(self) -> np.ndarray:
        return np.array([s.initial for s in self.state_info], dtype=float)

    @property
    def n_states(self) -> int:
        return len(self.state_info)

    def param(self, name: str) -> float:
        """Nominal value of parameter ``name``."""
        try:
            return float(self.param_values[self.params.index(name)])
        except ValueError:
            raise UnknownElementError(f"{self.name}: no parameter {name!r}") from None

    def __str__(self) -> str:
        lines = [f"{self.name}: {self.n_states} states, {len(self.inputs)} inputs, "
                 f"{len(self.outputs)} outputs"]
        for i, s in enumerate(self.states):
            lines.append(f"  d{s}/dt = {self.f[i]}")
        for i, s in enumerate(self.outputs):
            lines.append(f"  {s} = {self.y[i]}")
        return "\n".join(lines)

    def to_sympy(self) -> tuple[Any, Any]:
        """The equations as SymPy matrices ``(f, y)`` (re-derived with the SymPy backend).

        Meant for small graphs: the symbolic simplification costs grow fast.
        """
        d = _Derivation(self.flat, self.causality, _SympySym())
        d.run()
        return d.f_vec, d.y_vec

    def latex(self, simplify: bool = True) -> str:
        """LaTeX of ``x' = f`` and ``y = g``, one line per equation."""
        import sympy as sp

        f, y = self.to_sympy()
        lines = []
        for name, expr in zip(self.states, list(f), strict=True):
            e = sp.simplify(expr) if simplify else expr
            lines.append(rf"\dot{{{_tex_name(name)}}} = {sp.latex(e)}")
        for name, expr in zip(self.outputs, list(y), strict=True):
            e = sp.simplify(expr) if simplify else expr
            lines.append(rf"{_tex_name(name)} = {sp.latex(e)}")
        return " \\\\\n".join(lines)


def _tex_name(name: str) -> str:
    return r"\mathrm{" + name.replace("_", r"\_") + "}"


# ---------------------------------------------------------------------------------------
class _Derivation:
    """One derivation pass (CasADi or SymPy)."""

    def __init__(self, flat: FlatModel, causality: Causality, S: _Sym):
        self.flat = flat
        self.caus = causality
        self.S = S
        self.t = S.sym("t")
        self.memo: dict[tuple[str, int], Any] = {}
        self.visiting: set[tuple[str, int]] = set()
        self.tears: dict[tuple[str, int], Any] = {}
        self.residuals: list[tuple[Any, Any, str]] = []  # (z, value, who)
        self.tear_sites: list[tuple[str, str]] = []  # (element computing it, bond) per tear
        self.dependent: dict[str, Any] = {}  # element path -> z symbol
        self.params: dict[str, Any] = {}  # leaf name -> symbol
        self.param_values: dict[str, float] = {}
        self.param_units: dict[str, str] = {}
        self.positive: dict[str, str] = {}
        self.param_memo: dict[str, Any] = {}
        self.param_visiting: set[str] = set()
        self.signal_memo: dict[str, Any] = {}
        self.signal_visiting: set[str] = set()
        self.inputs: dict[str, Any] = {}
        self.states: dict[str, Any] = {}  # element path -> symbol
        self.state_info: list[StateInfo] = []
        derivative = set(causality.derivative)
        # states: deeper scopes first, the root last (dense hub states go last for LU)
        order = sorted(flat.elements.values(), key=lambda fe: -fe.path.count("."))
        for fe in order:
            if fe.kind in ("I", "C") and fe.path not in derivative:
                kind = "p" if fe.kind == "I" else "q"
                name = f"{kind}_{fe.path}"
                self.states[fe.path] = S.sym(name)
                self.state_info.append(StateInfo(name, fe.path, kind, float(fe.element.initial)))
            elif fe.kind in ("IF", "CF") and fe.path not in derivative:
                kind = "p" if fe.kind == "IF" else "q"
                for k in range(1, len(fe.ports) + 1):
                    key = f"{fe.path}.{k}"
                    self.states[key] = S.sym(f"{kind}_{key}")
                    self.state_info.append(StateInfo(f"{kind}_{key}", key, kind, 0.0))
        self.field_memo: dict[str, list[Any]] = {}
        scopes = sorted(flat.scopes.values(), key=lambda sc: -sc.prefix.count("."))
        self.integrators: list[tuple[Scope, str]] = []
        for sc in scopes:
            for iname, (_expr, init) in sc.graph.integrators.items():
                full = sc.full(iname)
                self.states[full] = S.sym(f"x_{full}")
                self.state_info.append(StateInfo(f"x_{full}", full, "x", init))
                self.integrators.append((sc, iname))
        self.input_nominal: dict[str, float] = {}
        for sc in scopes:
            for iname, default in sc.graph.inputs.items():
                full = sc.full(iname)
                self.inputs[full] = S.sym(full)
                self.input_nominal[full] = default
        for fe in flat.elements.values():
            if fe.kind in ("MSe", "MSf") and fe.element.input is not None:
                full = fe.scope.full(fe.element.input)
                if full not in self.inputs:
                    self.inputs[full] = S.sym(full)
                    self.input_nominal[full] = 0.0

    # -- helpers ------------------------------------------------------------------------
    def sigma(self, path: str, bond: int) -> int:
        b = self.flat.bonds[bond]
        is_head = b.head[0] == path
        port = b.head[1] if is_head else b.tail[1]
        fe = self.flat.elements[path]
        std_in = standard_into(fe.kind, port)
        return 1 if std_in == is_head else -1

    def imposes(self, path: str, bond: int) -> bool:
        return self.caus.imposes_effort(self.flat, path, bond)

    def bond_of(self, fe: FlatElement) -> int:
        return fe.ports[0]

    # -- parameters, signals, names -----------------------------------------------------
    def leaf(self, name: str, value: Any, unit: str = "", positive: str = "") -> Any:
        if name not in self.params:
            v = float(value)
            if not math.isfinite(v):
                raise ParameterError(f"parameter {name} = {value!r} is not finite",
                                     parameter=name)
            self.params[name] = self.S.sym(name)
            self.param_values[name] = v
            self.param_units[name] = unit
            if positive:
                self.positive[name] = positive
        return self.params[name]

    def scope_param(self, scope: Scope, name: str) -> Any:
        full = scope.full(name)
        if full in self.param_memo:
            return self.param_memo[full]
        if full in self.param_visiting:
            raise ParameterError(f"parameter {full} is defined in terms of itself",
                                 parameter=full)
        self.param_visiting.add(full)
        p = scope.graph.parameters[name]
        pos = "must be positive" if p.positive else ""
        if name in scope.overrides:
            val, where = scope.overrides[name], scope.parent
        else:
            val, where = p.value, scope
        if isinstance(val, (int, float)) and not isinstance(val, bool):
            out = self.leaf(full, val, p.unit, pos)
        else:
            assert where is not None
            out = self.evaluate(val, where, f"parameter {full}")
            if pos:
                self.positive[full] = pos
                self.param_units.setdefault(full, p.unit)
                self._derived_params.append((full, out))
        self.param_visiting.discard(full)
        self.param_memo[full] = out
        return out

    _derived_params: list[tuple[str, Any]]

    def element_param(self, fe: FlatElement, pname: str) -> Any:
        val = fe.element.params[pname]
        full = f"{fe.path}.{pname}"
        pos = ""
        if pname in fe.element.positive:
            pos = "must be positive"
        elif pname in fe.element.nonnegative:
            pos = "must not be negative"
        if isinstance(val, (int, float)) and not isinstance(val, bool):
            return self.leaf(full, val, fe.element.units.get(pname, ""), pos)
        key = "elem:" + full
        if key in self.param_memo:
            return self.param_memo[key]
        out = self.evaluate(val, fe.scope, full)
        if pos:
            self.positive[full] = pos
            self._derived_params.append((full, out))
        self.param_memo[key] = out
        return out

    def divides_by(self, fe: FlatElement, pname: str, m: Any) -> None:
        """Record that the equations divide by a two-port's modulus: a zero value is then
        refused (at derive time and by ``with_params``), naming the element."""
        full = f"{fe.path}.{pname}"
        if full in self.positive:
            return
        self.positive[full] = "must not be zero (the equations divide by it in this causality)"
        if full not in self.param_values:  # an expression: checked where it is constant
            self._derived_params.append((full, m))

    def evaluate(self, text: Any, scope: Scope, where: str,
                 local: dict[str, Any] | None = None) -> Any:
        expr = parse(text, where=where)

        def resolve(name: str) -> Any:
            if local and name in local:
                return local[name]
            return self.resolve(scope, name, where)

        return expr.evaluate(resolve, self.S.backend)

    def resolve(self, scope: Scope, name: str, where: str) -> Any:
        if name == "t":
            return self.t
        g = scope.graph
        head, _, rest = name.partition(".")
        if rest:
            if head in g.elements:
                return self.element_attr(self.flat.elements[scope.full(head)], rest, where)
            if head in g.instances:
                return self.resolve(scope.children[head], rest, where)
        else:
            if name in g.parameters:
                return self.scope_param(scope, name)
            if name in g.signals:
                return self.signal(scope, name)
            if name in g.integrators:
                return self.states[scope.full(name)]
            if name in g.inputs:
                return self.inputs[scope.full(name)]
            if name in g.outputs:
                return self.evaluate(g.outputs[name], scope, scope.full(name))
        raise UnknownElementError(
            f"{where}: name {name!r} is not a parameter, signal, integrator or element "
            f"attribute of {scope.prefix[:-1] or 'the model'}", elements=[where])

    def signal(self, scope: Scope, name: str) -> Any:
        full = scope.full(name)
        if full in self.signal_memo:
            return self.signal_memo[full]
        if full in self.signal_visiting:
            raise AlgebraicLoopError(f"signal {full} depends on itself", elements=[full])
        self.signal_visiting.add(full)
        val = self.evaluate(scope.graph.signals[name], scope, f"signal {full}")
        self.signal_visiting.discard(full)
        self.signal_memo[full] = val
        return val

    def element_attr(self, fe: FlatElement, attr: str, where: str) -> Any:
        kind = fe.kind
        if attr in fe.element.params:
            return self.element_param(fe, attr)
        if kind in ("I", "C") and attr == ("p" if kind == "I" else "q"):
            if fe.path in self.states:
                return self.states[fe.path]
            # dependent storage: state follows its imposed co-energy variable
            b = fe.ports[0]
            main = self.element_param(fe, "inertance" if kind == "I" else "capacitance")
            if kind == "I":
                return main * self.sigma(fe.path, b) * self.get(("f", b))
            return main * self.get(("e", b))
        if kind in FIELDS and attr[:1] in ("p", "q", "e", "f") and attr[1:].isdigit() \
                and 1 <= int(attr[1:]) <= len(fe.ports):
            k = int(attr[1:])
            b = fe.ports[k - 1]
            if attr[0] in ("p", "q"):
                key = f"{fe.path}.{k}"
                if key not in self.states or attr[0] != ("p" if kind == "IF" else "q"):
                    raise UnknownElementError(f"{where}: {kind} field {fe.path} has no state "
                                              f"{attr!r}", elements=[fe.path])
                return self.states[key]
            if attr[0] == "e":
                return self.get(("e", b))
            return self.sigma(fe.path, b) * self.get(("f", b))
        if kind in TWO_PORTS and attr in ("e1", "f1", "e2", "f2"):
            b = fe.ports[int(attr[1]) - 1]
            if attr[0] == "e":
                return self.get(("e", b))
            return self.sigma(fe.path, b) * self.get(("f", b))
        if kind in ("0", "1") and attr in ("e", "f"):
            if (kind, attr) == ("0", "f") or (kind, attr) == ("1", "e"):
                raise UnknownElementError(
                    f"{where}: {kind}-junction {fe.path} has no single {attr!r}: "
                    f"use the {attr} of one of its elements", elements=[fe.path])
            return self.get((attr, fe.ports[0]))
        if fe.element.n_ports == 1 and attr in ("e", "f"):
            b = fe.ports[0]
            if attr == "e":
                return self.get(("e", b))
            return self.sigma(fe.path, b) * self.get(("f", b))
        raise UnknownElementError(f"{where}: element {fe.path} ({kind}) has no attribute "
                                  f"{attr!r}", elements=[fe.path])

    def source_value(self, fe: FlatElement) -> Any:
        el = fe.element
        if el.kind in ("MSe", "MSf") and el.input is not None:
            return self.inputs[fe.scope.full(el.input)]
        pname = "effort" if el.kind in ("Se", "MSe") else "flow"
        return self.element_param(fe, pname)

    # -- bond variables -----------------------------------------------------------------
    def get(self, var: tuple[str, int]) -> Any:
        if var in self.memo:
            return self.memo[var]
        if var in self.visiting:
            b = self.flat.bonds[var[1]]
            z = self.S.sym(f"z_{var[0]}_{b.name}")
            self.tears[var] = z
            self.memo[var] = z
            return z
        self.visiting.add(var)
        val = self.compute(var)
        self.visiting.discard(var)
        if var in self.tears:
            b = self.flat.bonds[var[1]]
            self.residuals.append((self.tears[var], val, f"{var[0]} of bond {b.name}"))
            self.tear_sites.append((self._owner(var), b.name))
        else:
            self.memo[var] = val
        return self.memo[var]

    def _owner(self, var: tuple[str, int]) -> str:
        """The element that computes bond variable ``var``."""
        b = self.flat.bonds[var[1]]
        effort_by = b.tail[0] if self.imposes(b.tail[0], var[1]) else b.head[0]
        if var[0] == "e":
            return effort_by
        return b.head[0] if effort_by == b.tail[0] else b.tail[0]

    def compute(self, var: tuple[str, int]) -> Any:
        kind, bond = var
        b = self.flat.bonds[bond]
        tail, head = b.tail[0], b.head[0]
        effort_by = tail if self.imposes(tail, bond) else head
        path = effort_by if kind == "e" else (head if effort_by == tail else tail)
        fe = self.flat.elements[path]
        k = fe.kind
        sg = self.sigma(path, bond)
        if k in ("Se", "MSe", "Sf", "MSf"):
            v = self.source_value(fe)
            return v if kind == "e" else sg * v
        if k in ("De", "Df"):
            return 0.0
        if k in ("I", "C"):
            return self.storage_output(fe, kind, sg)
        if k == "R":
            el = fe.element
            if kind == "e":  # resistance causality: e = law(f)
                f_port = sg * self.get(("f", bond))
                if el.law is not None:
                    return self.evaluate(el.law, fe.scope, f"{path}.law",
                                         {"f": f_port, **self._own(fe)})
                if "resistance" not in el.params:
                    raise CausalityConflictError(
                        f"R {path} has only a law f(e) (law_f) but its causality needs e(f)",
                        elements=[path])
                return self.element_param(fe, "resistance") * f_port
            e = self.get(("e", bond))
            if el.law_f is not None:
                return sg * self.evaluate(el.law_f, fe.scope, f"{path}.law_f",
                                          {"e": e, **self._own(fe)})
            if el.law is not None:
                raise CausalityConflictError(
                    f"R {path} has only a law e(f) (law) but its causality needs f(e): "
                    f"give law_f as well", elements=[path])
            return sg * e / self.element_param(fe, "resistance")
        if k in FIELDS:
            return self.field_output(fe, kind, bond)
        if k in TWO_PORTS:
            p0, p1 = fe.ports
            s0, s1 = self.sigma(path, p0), self.sigma(path, p1)
            pname = "ratio" if k in ("TF", "GY") else "modulus"
            m = self.element_param(fe, pname)
            at0 = bond == p0
            if k in ("TF", "MTF"):
                if self.imposes(path, p0):  # e0 = m e1 ; f1 = m f0
                    if kind == "e" and at0:
                        return m * self.get(("e", p1))
                    return s1 * m * s0 * self.get(("f", p0))
                self.divides_by(fe, pname, m)
                if kind == "e":  # e1 = e0 / m
                    return self.get(("e", p0)) / m
                return s0 * s1 * self.get(("f", p1)) / m
            if kind == "e":  # GY, both efforts: e0 = m f1, e1 = m f0
                if at0:
                    return m * s1 * self.get(("f", p1))
                return m * s0 * self.get(("f", p0))
            self.divides_by(fe, pname, m)
            if at0:  # f0 = e1 / m
                return s0 * self.get(("e", p1)) / m
            return s1 * self.get(("e", p0)) / m
        if k == "0":
            recv = next(j for j in fe.ports if not self.imposes(path, j))
            if kind == "e":
                return self.get(("e", recv))
            total: Any = 0.0
            for j in fe.ports:
                if j != recv:
                    total = total + self.sigma(path, j) * self.get(("f", j))
            return -self.sigma(path, recv) * total
        if k == "1":
            giver = next(j for j in fe.ports if self.imposes(path, j))
            if kind == "f":
                return self.get(("f", giver))
            total = 0.0
            for j in fe.ports:
                if j != giver:
                    total = total + self.sigma(path, j) * self.get(("e", j))
            return -self.sigma(path, giver) * total
        raise BondGraphError(  # pragma: no cover
            f"cannot compute {kind} of bond {b.name} at {path}")

    def field_matrix(self, fe: FlatElement) -> Any:
        n = len(fe.ports)
        return self.S.matrix([[self.element_param(fe, f"m{i}_{j}") for j in range(1, n + 1)]
                              for i in range(1, n + 1)])

    def field_output(self, fe: FlatElement, kind: str, bond: int) -> Any:
        """Output of a multiport field at one of its ports (all ports computed at once)."""
        path = fe.path
        k = fe.ports.index(bond)
        if fe.kind in ("IF", "CF"):
            if f"{path}.1" not in self.states:
                raise DerivativeCausalityError(
                    f"{fe.kind} field {path} is not in integral causality on every port: "
                    f"the engine reduces only one-port dependent storage", elements=[path])
            if path not in self.field_memo:
                n = len(fe.ports)
                x = self.S.vec([self.states[f"{path}.{i}"] for i in range(1, n + 1)])
                m = self.field_matrix(fe)
                out = self.S.solve(m, x) if fe.kind == "IF" else self.S.mtimes(m, x)
                self.field_memo[path] = self.S.entries(out)
            val = self.field_memo[path][k]
            return self.sigma(path, bond) * val if fe.kind == "IF" else val
        # RF: e = R f, resistance causality on every port
        if kind != "e" or not all(self.imposes(path, b) for b in fe.ports):
            raise CausalityConflictError(
                f"RF field {path} needs resistance causality on every port (its flows in, "
                f"its efforts out)", elements=[path])
        if path not in self.field_memo:
            fl = self.S.vec([self.sigma(path, b) * self.get(("f", b)) for b in fe.ports])
            self.field_memo[path] = self.S.entries(self.S.mtimes(self.field_matrix(fe), fl))
        return self.field_memo[path][k]

    def _own(self, fe: FlatElement) -> dict[str, Any]:
        return {k: self.element_param(fe, k) for k in fe.element.params}

    def storage_output(self, fe: FlatElement, kind: str, sg: int) -> Any:
        el = fe.element
        path = fe.path
        if path in self.states:  # integral causality
            s = self.states[path]
            if el.kind == "I":  # computes flow
                if el.law is not None:
                    val = self.evaluate(el.law, fe.scope, f"{path}.law", {"p": s, **self._own(fe)})
                else:
                    val = s / self.element_param(fe, "inertance")
                return sg * val
            if el.law is not None:
                return self.evaluate(el.law, fe.scope, f"{path}.law", {"q": s, **self._own(fe)})
            return s / self.element_param(fe, "capacitance")
        if el.law is not None:
            raise DerivativeCausalityError(
                f"{el.kind} {path} is in derivative causality and has a nonlinear law: "
                f"the engine reduces only linear dependent storage", elements=[path])
        if path not in self.dependent:
            self.dependent[path] = self.S.sym(f"z_{path}")
        z = self.dependent[path]
        return z if el.kind == "I" else sg * z

    # -- the whole pass -----------------------------------------------------------------
    def run(self) -> None:
        self._derived_params = []
        old = sys.getrecursionlimit()
        sys.setrecursionlimit(max(old, 20000))
        try:
            self._run()
        finally:
            sys.setrecursionlimit(old)

    def _run(self) -> None:
        S = self.S
        flat = self.flat
        xdot: dict[str, Any] = {}
        for fe in flat.elements.values():
            if fe.path in self.states and fe.kind in ("I", "C"):
                b = fe.ports[0]
                if fe.kind == "I":
                    xdot[fe.path] = self.get(("e", b))
                else:
                    xdot[fe.path] = self.sigma(fe.path, b) * self.get(("f", b))
        for fe in flat.elements.values():
            if fe.kind in ("IF", "CF") and f"{fe.path}.1" in self.states:
                for k, b in enumerate(fe.ports, 1):
                    if fe.kind == "IF":
                        xdot[f"{fe.path}.{k}"] = self.get(("e", b))
                    else:
                        xdot[f"{fe.path}.{k}"] = self.sigma(fe.path, b) * self.get(("f", b))
        for sc, iname in self.integrators:
            full = sc.full(iname)
            xdot[full] = self.evaluate(sc.graph.integrators[iname][0], sc, f"integrator {full}")
        outputs: list[tuple[str, Any]] = []
        for sc in sorted(self.flat.scopes.values(), key=lambda s: s.prefix.count(".")):
            for oname, text in sc.graph.outputs.items():
                outputs.append((sc.full(oname), self.evaluate(text, sc, f"output "
                                                               f"{sc.full(oname)}")))
        bond_e = [self.get(("e", i)) for i in range(len(flat.bonds))]
        bond_f = [self.get(("f", i)) for i in range(len(flat.bonds))]
        for fe in flat.elements.values():  # make sure every parameter is registered
            for pn in fe.element.params:
                self.element_param(fe, pn)
        order = [s.element for s in self.state_info]
        f_list = [xdot[e] for e in order]
        x = S.vec([self.states[e] for e in order])
        f_vec = S.vec(f_list)
        # -- loops and dependent storage --------------------------------------------
        unknowns: list[Any] = []
        res: list[Any] = []
        who: list[str] = []
        for z, val, w in self.residuals:
            unknowns.append(z)
            res.append(z - val)
            who.append(w)
        u_vec = S.vec(list(self.inputs.values()))
        for path, z in self.dependent.items():
            fe = self.flat.elements[path]
            b = fe.ports[0]
            if fe.kind == "I":
                co = self.sigma(path, b) * self.get(("f", b))
                main = self.element_param(fe, "inertance")
            else:
                co = self.get(("e", b))
                main = self.element_param(fe, "capacitance")
            co_v = S.vec([co])
            if S.depends_on(co_v, u_vec):
                raise DerivativeCausalityError(
                    f"{fe.kind} {path} is in derivative causality and its "
                    f"{'flow' if fe.kind == 'I' else 'effort'} depends on an input: reducing "
                    f"it would need the input's time derivative", elements=[path])
            dco = S.mtimes(S.jacobian(co_v, x), f_vec) + S.jacobian(co_v, S.vec([self.t]))
            unknowns.append(z)
            res.append(z - main * S.entries(dco)[0])
            who.append(f"dependent storage {path}")
        self.loops = [who] if who else []
        culprits = {"elements": list(dict.fromkeys([e for e, _ in self.tear_sites]
                                                   + list(self.dependent))),
                    "bonds": [bn for _, bn in self.tear_sites]}
        if unknowns:
            zv = S.vec(unknowns)
            rv = S.vec(res)
            a = S.jacobian(rv, zv)
            if S.depends_on(a, zv):
                raise AlgebraicLoopError(
                    "the loop / dependent-storage equations are not linear in their unknowns "
                    f"({', '.join(who)}; elements {', '.join(culprits['elements'])}): the "
                    "engine cannot reduce them", **culprits)
            zero = S.vec([0.0] * len(unknowns))
            b0 = S.substitute(rv, zv, zero)
            self._check_regular(a, who, culprits)
            sol = S.solve(a, -b0)
            f_vec = S.substitute(f_vec, zv, sol)
            outs = S.substitute(S.vec([v for _, v in outputs]), zv, sol)
            be = S.substitute(S.vec(bond_e), zv, sol)
            bf = S.substitute(S.vec(bond_f), zv, sol)
            self.solution: tuple[Any, Any] | None = (zv, sol)
        else:
            outs = S.vec([v for _, v in outputs])
            be, bf = S.vec(bond_e), S.vec(bond_f)
            self.solution = None
        self.x_vec, self.f_vec, self.y_vec = x, f_vec, outs
        self.output_names = [n for n, _ in outputs]
        self.bond_e, self.bond_f = be, bf
        self.u_vec = u_vec

    def _check_regular(self, a: Any, who: list[str],
                       culprits: dict[str, list[str]] | None = None) -> None:
        """Reject a singular loop matrix, evaluated at nominal parameters and x = 0.5."""
        if not isinstance(self.S, _CasadiSym):
            return
        ca = self.S.ca
        syms = ca.symvar(a)
        if not syms:
            vals: list[float] = []
        else:
            vals = []
            for s in syms:
                nm = s.name()
                vals.append(self.param_values.get(nm, 0.37))
        fn = ca.Function("a", [ca.vertcat(*syms)] if syms else [], [a])
        num = np.array(fn(ca.DM(vals)) if syms else fn()["o0"]).astype(float)
        if num.size and np.linalg.matrix_rank(num) < num.shape[0]:
            raise AlgebraicLoopError(
                f"the loop / dependent-storage equations are singular ({', '.join(who)}): "
                "the storage elements involved are not independent", **(culprits or {}))


def derive(graph: BondGraph | FlatModel) -> EquationSystem:
    """Assign causality and derive the explicit state equations of ``graph``.

    Parameters
    ----------
    graph : BondGraph
        The model (flattened internally).

    Returns
    -------
    EquationSystem

    Raises
    ------
    CausalityConflictError, AlgebraicLoopError, DerivativeCausalityError, ParameterError,
    UnknownElementError, ExpressionError
        Each naming the elements, bonds or parameters involved.
    """
    flat = graph if isinstance(graph, FlatModel) else flatten(graph)
    caus = assign_causality(flat)
    d = _Derivation(flat, caus, _CasadiSym())
    d.run()
    ca = d.S.ca  # type: ignore[attr-defined]
    names = list(d.params)
    p = ca.vertcat(*[d.params[n] for n in names]) if names else ca.SX(0, 1)
    # energy bookkeeping from the graph's own power flows
    energy: dict[str, Any] = {}
    storage_power: dict[str, Any] = {}
    source_power: dict[str, Any] = {}
    diss: dict[str, Any] = {}
    for fe in flat.elements.values():
        if fe.kind in FIELDS:
            power = sum((d.sigma(fe.path, b) * d.bond_e[b] * d.bond_f[b] for b in fe.ports),
                        ca.SX(0))
            if fe.kind == "RF":
                diss[fe.path] = power
            else:
                storage_power[fe.path] = power
                n = len(fe.ports)
                xs = ca.vertcat(*[d.states[f"{fe.path}.{k}"] for k in range(1, n + 1)])
                m = d.field_matrix(fe)
                vec = ca.solve(m, xs) if fe.kind == "IF" else ca.mtimes(m, xs)
                energy[fe.path] = 0.5 * ca.dot(xs, vec)
            continue
        if fe.element.n_ports != 1:
            continue
        b = fe.ports[0]
        sg = d.sigma(fe.path, b)
        power_in = sg * d.bond_e[b] * d.bond_f[b]  # into the element (standard: in)
        if fe.kind in ("Se", "Sf", "MSe", "MSf"):
            source_power[fe.path] = power_in  # sources' standard orientation is out
        elif fe.kind == "R":
            diss[fe.path] = power_in
        elif fe.kind in ("I", "C"):
            storage_power[fe.path] = power_in
            if fe.element.law is None:
                co = sg * d.bond_f[b] if fe.kind == "I" else d.bond_e[b]
                main = d.element_param(fe, "inertance" if fe.kind == "I" else "capacitance")
                energy[fe.path] = 0.5 * main * co * co
    for nm in d.params:
        if nm not in d.param_values:  # pragma: no cover
            raise ParameterError(f"parameter {nm} has no value", parameter=nm)
    sysm = EquationSystem(
        name=flat.name, flat=flat, causality=caus, state_info=d.state_info,
        inputs=list(d.inputs), outputs=d.output_names, params=names,
        param_values=np.array([d.param_values[n] for n in names], dtype=float),
        param_units=d.param_units, positive_params=d.positive,
        x=d.x_vec, u=d.u_vec, p=p, t=d.t, f=d.f_vec, y=d.y_vec,
        bond_names=[b.name for b in flat.bonds], bond_e=d.bond_e, bond_f=d.bond_f,
        energy=energy, source_power=source_power, dissipated_power=diss,
        storage_power=storage_power, loops=d.loops,
        graph=graph if isinstance(graph, BondGraph) else None,
        input_nominal=dict(d.input_nominal),
        derived_params=list(d._derived_params),
    )
    _check_positive(sysm)
    return sysm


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
    signals = ca.vertcat(sysm.x, sysm.u, sysm.t)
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


__all__ = ["EquationSystem", "StateInfo", "derive", "ExpressionError"]
