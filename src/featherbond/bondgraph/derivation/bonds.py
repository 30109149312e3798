"""Stage: the causal structure. Every bond variable is computed on demand by the element
that causality says computes it (memoised depth-first walk); a variable met again while
being computed is torn (an algebraic loop unknown)."""

from __future__ import annotations

from typing import Any

from ..elements import ENERGY_STORAGE, FIELDS, TWO_PORTS
from ..errors import (
    BondGraphError,
    CausalityConflictError,
    DerivativeCausalityError,
)
from ..graph import FlatElement
from .state import _State, dae_fallback


class _BondVariables(_State):
    """Efforts and flows of the bonds, element by element."""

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
            return self._resistor_var(fe, kind, bond, sg)
        if k in FIELDS or k in ENERGY_STORAGE:
            return self.field_output(fe, kind, bond)
        if k in TWO_PORTS:
            return self._two_port_var(fe, kind, bond)
        if k in ("0", "1"):
            return self._junction_var(fe, kind)
        raise BondGraphError(  # pragma: no cover
            f"cannot compute {kind} of bond {b.name} at {path}")

    def _resistor_var(self, fe: FlatElement, kind: str, bond: int, sg: int) -> Any:
        """The variable an R computes: e(f) in resistance causality, f(e) otherwise."""
        path = fe.path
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

    def _two_port_var(self, fe: FlatElement, kind: str, bond: int) -> Any:
        """The variable a TF/MTF (``e0 = m e1``, ``f1 = m f0``) or GY/MGY (``e0 = m f1``,
        ``e1 = m f0``) computes on ``bond``, in its causality."""
        path, k = fe.path, fe.kind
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

    def _junction_var(self, fe: FlatElement, kind: str) -> Any:
        """A 0-junction's common effort or its flow balance; a 1-junction's common flow or
        its effort balance."""
        path, k = fe.path, fe.kind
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

    def field_matrix(self, fe: FlatElement) -> Any:
        n = len(fe.ports)
        return self.S.matrix([[self.element_param(fe, f"m{i}_{j}") for j in range(1, n + 1)]
                              for i in range(1, n + 1)])

    def field_output(self, fe: FlatElement, kind: str, bond: int) -> Any:
        """Output of a multiport field at one of its ports (all ports computed at once)."""
        path = fe.path
        k = fe.ports.index(bond)
        if fe.kind in ENERGY_STORAGE:
            return self._energy_output(fe, bond)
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

    def energy_of(self, fe: FlatElement) -> tuple[Any, Any]:
        """The energy ``H`` of a CH/IH element and the vector of its states."""
        n = len(fe.ports)
        xs = [self.states[f"{fe.path}.{i}"] for i in range(1, n + 1)]
        names = fe.element.local_names(n)  # type: ignore[attr-defined]
        local = dict(zip(names, xs + xs[:1], strict=False))  # q (p) is q1 (p1) when n = 1
        h = self.evaluate(fe.element.law, fe.scope, f"{fe.path}.energy",
                          {**local, **self._own(fe)})
        return h, self.S.vec(xs)

    def _energy_output(self, fe: FlatElement, bond: int) -> Any:
        """``e_k = dH/dq_k`` (CH) or ``f_k = dH/dp_k`` (IH) at one port (AD of ``H``)."""
        path = fe.path
        if f"{path}.1" not in self.states:
            raise DerivativeCausalityError(
                f"{fe.kind} {path} (storage from its energy) is not in integral causality "
                f"on every port: the engine reduces only linear one-port dependent storage",
                elements=[path])
        if path not in self.field_memo:
            h, x = self.energy_of(fe)
            grad = self.S.jacobian(self.S.vec([h]), x)
            self.field_memo[path] = [grad[0, i] for i in range(len(fe.ports))]
        val = self.field_memo[path][fe.ports.index(bond)]
        return self.sigma(path, bond) * val if fe.kind == "IH" else val

    def _inverse(self, fe: FlatElement) -> str | None:
        from .inverse import invert_law

        return invert_law(fe.element.law, "p" if fe.kind == "I" else "q")

    def dependent_state(self, fe: FlatElement) -> Any:
        """The state (p of an I, q of a C) of a storage element in derivative causality,
        from the co-energy variable imposed on it: ``main * co`` for a linear law, the
        inverse law (SymPy) of a nonlinear one."""
        b = fe.ports[0]
        co = self.sigma(fe.path, b) * self.get(("f", b)) if fe.kind == "I" \
            else self.get(("e", b))
        if fe.element.law is None:
            main = self.element_param(fe, "inertance" if fe.kind == "I" else "capacitance")
            return main * co
        from .inverse import CO

        inv = self._inverse(fe)
        if inv is None and self.dae:  # DAE path: the state is an algebraic unknown
            return self.held_state(fe)
        if inv is None:
            raise self._no_inverse(fe)
        return self.evaluate(inv, fe.scope, f"{fe.path}.law (inverted)",
                             {CO: co, **self._own(fe)})

    def _no_inverse(self, fe: FlatElement) -> BondGraphError:
        el = fe.element
        return dae_fallback(DerivativeCausalityError(
            f"{el.kind} {fe.path} is in derivative causality and has a nonlinear law "
            f"{el.law!r} that SymPy cannot invert uniquely for "
            f"{'p' if el.kind == 'I' else 'q'}: the engine reduces linear dependent "
            f"storage and nonlinear storage with a unique inverse law explicitly "
            f"(derive(..., dae='auto') keeps it as a DAE)", elements=[fe.path]))

    def held_state(self, fe: FlatElement) -> Any:
        """DAE path: the state (p of an I, q of a C) of a dependent storage element whose
        law has no unique inverse, as an algebraic unknown named like a state would be."""
        if fe.path not in self.held:
            kind = "p" if fe.kind == "I" else "q"
            self.held[fe.path] = self.S.sym(f"{kind}_{fe.path}")
        return self.held[fe.path]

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
        if el.law is not None and self._inverse(fe) is None and self.dae:
            self.held_state(fe)  # DAE path: law(state) = imposed co-energy, kept implicit
        elif el.law is not None and self._inverse(fe) is None:
            raise self._no_inverse(fe)
        if path not in self.dependent:
            self.dependent[path] = self.S.sym(f"z_{path}")
        z = self.dependent[path]
        return z if el.kind == "I" else sg * z
