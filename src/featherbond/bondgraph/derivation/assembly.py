"""Stage: assembly. Dependent storage and algebraic loops solved together (linear in
their unknowns), then the state equations, outputs, bond variables and energies."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from ..errors import (
    AlgebraicLoopError,
    DAEIndexError,
    DerivativeCausalityError,
)
from .state import _State, dae_fallback
from .symbolic import _CasadiSym


class _Assembly(_State):
    """Solving the loop and dependent-storage unknowns and assembling x', y."""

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
        xdot = self._state_derivatives()
        outputs: list[tuple[str, Any]] = []
        for sc in sorted(self.flat.scopes.values(), key=lambda s: s.prefix.count(".")):
            for oname, text in sc.graph.outputs.items():
                outputs.append((sc.full(oname), self.evaluate(text, sc, f"output "
                                                               f"{sc.full(oname)}")))
        bond_e = [self.get(("e", i)) for i in range(len(self.flat.bonds))]
        bond_f = [self.get(("f", i)) for i in range(len(self.flat.bonds))]
        for fe in self.flat.elements.values():  # make sure every parameter is registered
            for pn in fe.element.params:
                self.element_param(fe, pn)
        order = [s.element for s in self.state_info]
        x = S.vec([self.states[e] for e in order])
        f_vec = S.vec([xdot[e] for e in order])
        u_vec = S.vec(list(self.inputs.values()))
        unknowns, res, who = self._loop_equations(x, f_vec, u_vec)
        u_vec = S.vec(list(self.inputs.values()))  # with any der(NAME) inputs added
        self.loops = [who] if who else []
        outs = S.vec([v for _, v in outputs])
        be, bf = S.vec(bond_e), S.vec(bond_f)
        self.solution: tuple[Any, Any] | None = None
        self.z_vec: Any = None
        self.alg_vec: Any = None
        if self.dae:  # the semi-explicit DAE: the unknowns stay, their equations are g
            self.z_vec, self.alg_vec = S.vec(unknowns), S.vec(res)
            self.loops = [who] if who else []
            self._check_index(unknowns, res, who)
        elif unknowns:
            zv, sol = self._solve_loops(unknowns, res, who, f_vec)
            f_vec, outs = S.substitute(f_vec, zv, sol), S.substitute(outs, zv, sol)
            be, bf = S.substitute(be, zv, sol), S.substitute(bf, zv, sol)
            self.solution = (zv, sol)
        self.x_vec, self.f_vec, self.y_vec = x, f_vec, outs
        self.output_names = [n for n, _ in outputs]
        self.bond_e, self.bond_f = be, bf
        self.u_vec = u_vec

    def _state_derivatives(self) -> dict[str, Any]:
        """x' of every state: storage (single and multiport) and integrators."""
        xdot: dict[str, Any] = {}
        for fe in self.flat.elements.values():
            if fe.path in self.states and fe.kind in ("I", "C"):
                b = fe.ports[0]
                if fe.kind == "I":
                    xdot[fe.path] = self.get(("e", b))
                else:
                    xdot[fe.path] = self.sigma(fe.path, b) * self.get(("f", b))
        for fe in self.flat.elements.values():
            if fe.kind in ("IF", "CF", "IH", "CH") and f"{fe.path}.1" in self.states:
                for k, b in enumerate(fe.ports, 1):
                    if fe.kind in ("IF", "IH"):
                        xdot[f"{fe.path}.{k}"] = self.get(("e", b))
                    else:
                        xdot[f"{fe.path}.{k}"] = self.sigma(fe.path, b) * self.get(("f", b))
        for sc, iname in self.integrators:
            full = sc.full(iname)
            xdot[full] = self.evaluate(sc.graph.integrators[iname][0], sc, f"integrator {full}")
        return xdot

    def _loop_equations(self, x: Any, f_vec: Any, u_vec: Any
                        ) -> tuple[list[Any], list[Any], list[str]]:
        """The unknowns and residuals of the torn loops and of the dependent storage
        (``z = main * d/dt co(x)``, through the chain rule on x')."""
        S = self.S
        unknowns: list[Any] = []
        res: list[Any] = []
        who: list[str] = []
        self._dep_terms: list[tuple[Any, Any, Any]] = []
        self.unknown_sites: list[tuple[str, str | None]] = []  # (element, torn bond)
        for (z, val, w), (site, bname) in zip(self.residuals, self.tear_sites, strict=True):
            unknowns.append(z)
            res.append(z - val)
            who.append(w)
            self.unknown_sites.append((site, bname))
        for path, z in self.dependent.items():
            fe = self.flat.elements[path]
            b = fe.ports[0]
            main: Any
            if fe.kind == "I":
                co = self.sigma(path, b) * self.get(("f", b))
                main = self.element_param(fe, "inertance") if fe.element.law is None else 1.0
            else:
                co = self.get(("e", b))
                main = self.element_param(fe, "capacitance") if fe.element.law is None \
                    else 1.0
            co_v = S.vec([co])
            if path in self.held:  # DAE: law(s) = co kept, and law'(s) z = d co/dt
                s_held = self.held[path]
                law_val = self.evaluate(fe.element.law, fe.scope, f"{path}.law",
                                        {("p" if fe.kind == "I" else "q"): s_held,
                                         **self._own(fe)})
                slope = S.entries(S.jacobian(S.vec([law_val]), S.vec([s_held])))[0]
                j_co, dco_t = S.jacobian(co_v, x), S.jacobian(co_v, S.vec([self.t]))
                if S.depends_on(co_v, u_vec):
                    dco_t = dco_t + self._input_rate(fe, co_v)
                dco = S.mtimes(j_co, f_vec) + dco_t
                unknowns += [s_held, z]
                res += [law_val - co, slope * z - S.entries(dco)[0]]
                who += [f"state of {path} (its law held implicitly)",
                        f"dependent storage {path}"]
                self.unknown_sites += [(path, None), (path, None)]
                self.notes.append(f"{path} (nonlinear, derivative causality, no unique "
                                  f"inverse) kept as a DAE: law(state) = imposed "
                                  f"{'flow' if fe.kind == 'I' else 'effort'}")
                continue
            if fe.element.law is not None:  # nonlinear: the state from the inverse law
                co_v, main = S.vec([self.dependent_state(fe)]), 1.0
                self.notes.append(f"{path} (nonlinear, derivative causality) reduced "
                                  f"through its inverse law")
            j_co, dco_t = S.jacobian(co_v, x), S.jacobian(co_v, S.vec([self.t]))
            if S.depends_on(co_v, u_vec):  # the inputs' rates belong with d/dt, not x'
                dco_t = dco_t + self._input_rate(fe, co_v)
            dco = S.mtimes(j_co, f_vec) + dco_t
            unknowns.append(z)
            res.append(z - main * S.entries(dco)[0])
            who.append(f"dependent storage {path}")
            self.unknown_sites.append((path, None))
            self._dep_terms.append((main, j_co, dco_t))
        return unknowns, res, who

    def _input_rate(self, fe: Any, co_v: Any) -> Any:
        """``d co/du * du/dt`` for a dependent storage element driven by inputs: each
        input's derivative becomes an input ``der(NAME)`` (opt-in, see ``derive``)."""
        S = self.S
        path = fe.path
        names = [n for n, sym in self.inputs.items()
                 if not n.startswith("der(") and S.depends_on(co_v, S.vec([sym]))]
        if not getattr(self, "input_derivatives", False):
            raise DerivativeCausalityError(
                f"{fe.kind} {path} is in derivative causality and its "
                f"{'flow' if fe.kind == 'I' else 'effort'} depends on an input "
                f"({', '.join(names)}): reducing it needs the input's time derivative; "
                f"derive(..., input_derivatives=True) takes it as an input "
                f"der({names[0]}), computed by simulate from the input's expression",
                elements=[path])
        total: Any = None
        for n in names:
            key = f"der({n})"
            if key not in self.inputs:
                self.inputs[key] = S.sym(key)
                self.input_nominal[key] = 0.0
                self.notes.append(f"{path} is driven by input {n}: its derivative is "
                                  f"the input {key}")
            du = S.vec([self.inputs[key]])
            term = S.mtimes(S.jacobian(co_v, S.vec([self.inputs[n]])), du)
            total = term if total is None else total + term
        return total

    def _solve_loops(self, unknowns: list[Any], res: list[Any], who: list[str],
                     f_vec: Any = None) -> tuple[Any, Any]:
        """Solve the (linear) loop and dependent-storage equations for their unknowns."""
        S = self.S
        culprits = {"elements": list(dict.fromkeys([e for e, _ in self.tear_sites]
                                                   + list(self.dependent))),
                    "bonds": [bn for _, bn in self.tear_sites]}
        zv = S.vec(unknowns)
        rv = S.vec(res)
        a = S.jacobian(rv, zv)
        if S.depends_on(a, zv):
            raise dae_fallback(AlgebraicLoopError(
                "the loop / dependent-storage equations are not linear in their unknowns "
                f"({', '.join(who)}; elements {', '.join(culprits['elements'])}): the "
                "engine cannot reduce them explicitly (derive(..., dae='auto') keeps them "
                "as a DAE)", **culprits))
        b0 = S.substitute(rv, zv, S.vec([0.0] * len(unknowns)))
        self._check_regular(a, who, culprits)
        small = self._solve_through_states(zv, f_vec) if f_vec is not None else None
        return zv, small if small is not None else S.solve(a, -b0)

    def _check_index(self, unknowns: list[Any], res: list[Any], who: list[str]) -> None:
        """Refuse a DAE whose algebraic Jacobian ``g_z`` is structurally singular (index
        above 1), naming the elements whose unknowns no equation determines."""
        if not unknowns or not isinstance(self.S, _CasadiSym):
            return
        ca = self.S.ca
        gz = ca.jacobian(ca.vertcat(*res), ca.vertcat(*unknowns))
        n = len(unknowns)
        if ca.sprank(gz.sparsity()) >= n:
            return
        rows, cols = gz.sparsity().get_triplet()
        free = [j for j in range(n) if j not in set(cols)]
        empty = [i for i in range(n) if i not in set(rows)]
        idx = free or empty or list(range(n))
        sites = [self.unknown_sites[j] for j in idx]
        elements = list(dict.fromkeys(e for e, _ in sites))
        bonds = [b for _, b in sites if b is not None]
        raise DAEIndexError(
            f"the DAE has index above 1: its algebraic Jacobian is structurally singular "
            f"({n - ca.sprank(gz.sparsity())} of {n} unknowns undetermined: "
            f"{', '.join(who[j] for j in idx)}; elements {', '.join(elements)}): those "
            f"unknowns are not fixed by the states and inputs", elements=elements,
            bonds=bonds)

    def _solve_through_states(self, zv: Any, f_vec: Any) -> Any:
        """The dependent-storage unknowns through the few state derivatives they feed.

        With only dependent storage (no torn loop), ``z = main (J_co x' + dco/dt)`` and
        ``x'`` depends on ``z`` only in the rows ``S`` of the states the dependent storage is
        tied to (a rigid mechanism: the independent momenta). So ``z = c + P x'_S`` and
        ``x'_S = f0_S + F_S z`` give ``(1 - F_S P) x'_S = f0_S + F_S c``: a linear system of
        the size of ``S`` (the mass matrix of the mechanism's degrees of freedom) instead of
        one per dependent storage element. The same solution, far smaller expressions.
        Returns ``None`` where it does not apply (then the unknowns are solved directly).
        """
        S = self.S
        if self.residuals or not isinstance(S, _CasadiSym) or not self._dep_terms:
            return None
        import casadi as ca

        n_z = zv.numel()
        F = ca.jacobian(f_vec, zv)
        rows = sorted(set(F.sparsity().get_triplet()[0]))
        if not rows or len(rows) >= n_z:
            return None
        other = [i for i in range(f_vec.numel()) if i not in set(rows)]
        f0 = ca.substitute(f_vec, zv, ca.densify(ca.SX.zeros(n_z, 1)))
        J = ca.vertcat(*[m * j for m, j, _ in self._dep_terms])
        c = ca.vertcat(*[m * d for m, _, d in self._dep_terms])
        if other:
            c = c + ca.mtimes(J[:, other], f0[other])
        P = J[:, rows]
        FS = F[rows, :]
        fs = ca.solve(ca.SX.eye(len(rows)) - ca.mtimes(FS, P), f0[rows] + ca.mtimes(FS, c))
        return ca.densify(c + ca.mtimes(P, fs))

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
        if num.size and not np.all(np.isfinite(num)):
            raise AlgebraicLoopError(
                f"the loop / dependent-storage equations ({', '.join(who)}) are not finite at "
                "the nominal parameters: a zero modulus or parameter divides them",
                **(culprits or {}))
        if num.size and np.linalg.matrix_rank(num) < num.shape[0]:
            raise AlgebraicLoopError(
                f"the loop / dependent-storage equations are singular ({', '.join(who)}): "
                "the storage elements involved are not independent", **(culprits or {}))
