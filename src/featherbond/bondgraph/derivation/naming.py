"""Stage: what names mean. Parameters (leaves and expressions, with their physical
rules), signals, outputs, integrators, inputs and element attributes, resolved scope by
scope."""

from __future__ import annotations

import math
from typing import Any

from ..elements import ENERGY_STORAGE, FIELDS, TWO_PORTS
from ..errors import (
    AlgebraicLoopError,
    ParameterError,
    UnknownElementError,
)
from ..expr import parse
from ..graph import FlatElement, Scope
from .state import _State


class _Naming(_State):
    """Resolving the names of expressions into symbols and bond variables."""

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
                key = "output " + scope.full(name)
                if key in self.signal_visiting:
                    raise AlgebraicLoopError(f"output {scope.full(name)} depends on itself",
                                             elements=[scope.full(name)])
                self.signal_visiting.add(key)
                try:
                    return self.evaluate(g.outputs[name], scope, scope.full(name))
                finally:
                    self.signal_visiting.discard(key)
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
            return self.dependent_state(fe)
        if (kind in FIELDS or kind in ENERGY_STORAGE) and attr[:1] in ("p", "q", "e", "f") \
                and attr[1:].isdigit() \
                and 1 <= int(attr[1:]) <= len(fe.ports):
            k = int(attr[1:])
            b = fe.ports[k - 1]
            if attr[0] in ("p", "q"):
                key = f"{fe.path}.{k}"
                if key not in self.states or attr[0] != ("p" if kind in ("IF", "IH") else "q"):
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
