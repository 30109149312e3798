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

Stages, one module each: :mod:`.naming` (what names mean), :mod:`.bonds` (the causal
structure: bond variables on demand, loop tearing), :mod:`.assembly` (dependent storage
and algebraic loops, then x' and y), :mod:`.checks` (physical parameter rules);
:mod:`.symbolic` holds the two backends and :mod:`.system` the result.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..causality import assign_causality
from ..elements import ENERGY_STORAGE, FIELDS
from ..errors import AlgebraicLoopError, DerivativeCausalityError, ExpressionError, ParameterError
from ..graph import BondGraph, FlatModel, flatten
from .checks import _check_positive, rule_violated
from .core import _Derivation
from .symbolic import _CasadiSym
from .system import EquationSystem, StateInfo


def derive(graph: BondGraph | FlatModel, *, input_derivatives: bool = False,
           dae: str = "auto") -> EquationSystem:
    """Assign causality and derive the state equations of ``graph``: the explicit ODE
    wherever it exists, else (``dae="auto"``) the semi-explicit DAE.

    Parameters
    ----------
    graph : BondGraph
        The model (flattened internally).
    dae : {"auto", "never", "always"}
        ``"auto"`` (default): the explicit ODE ``x' = f(x, u, t)``; only where its
        reduction is impossible (an algebraic loop not linear in its unknowns, a nonlinear
        storage law in derivative causality with no unique inverse) the semi-explicit DAE
        ``x' = f(x, z, u, t)``, ``0 = g(x, z, u, t)`` that :func:`simulate` integrates with
        IDAS. ``"never"``: those models are refused (the errors below). ``"always"``: the
        DAE for every model (the loop and dependent-storage unknowns are not solved
        symbolically). :attr:`EquationSystem.kind` says which (``"ode"`` or ``"dae"``) and
        :attr:`EquationSystem.kind_reason` why. The DAE path takes the ``der(NAME)``
        input of an input that drives dependent storage, as ``input_derivatives`` does.
    input_derivatives : bool
        Reduce dependent storage driven by an input (a C across an effort input, an I
        behind a flow input) by taking the input's time derivative as one more input,
        ``der(NAME)``; :func:`simulate` computes it from the input's spec (exact for an
        expression of ``t``; 0 for a number; the slope of a sampled callable's
        interpolant) unless ``der(NAME)`` is given too. Off by default: such a model is
        then a :class:`DerivativeCausalityError` naming the element.

    Returns
    -------
    EquationSystem

    Raises
    ------
    CausalityConflictError, AlgebraicLoopError, DerivativeCausalityError, ParameterError,
    UnknownElementError, ExpressionError
        Each naming the elements, bonds or parameters involved.
    DAEIndexError
        On the DAE path, an algebraic Jacobian ``g_z`` that is structurally singular
        (index above 1), naming the elements whose unknowns make it so.
    """
    if dae not in ("auto", "never", "always"):
        raise ParameterError(f"dae must be 'auto', 'never' or 'always', got {dae!r}",
                             parameter="dae")
    flat = graph if isinstance(graph, FlatModel) else flatten(graph)
    caus = assign_causality(flat)
    d = _Derivation(flat, caus, _CasadiSym())
    d.input_derivatives = bool(input_derivatives)
    reason = ""
    if dae == "always":
        d.dae, d.input_derivatives = True, True
        reason = "dae='always' asked for"
        d.run()
    else:
        try:
            d.run()
        except (AlgebraicLoopError, DerivativeCausalityError) as exc:
            if dae == "never" or not getattr(exc, "dae_fallback", False):
                raise
            d = _Derivation(flat, caus, _CasadiSym())
            d.dae, d.input_derivatives = True, True
            reason = f"the explicit reduction is impossible: {exc.message}"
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
        if fe.kind in ENERGY_STORAGE:  # the energy audit uses H itself
            storage_power[fe.path] = sum((d.sigma(fe.path, b) * d.bond_e[b] * d.bond_f[b]
                                          for b in fe.ports), ca.SX(0))
            energy[fe.path] = d.energy_of(fe)[0]
            continue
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
        notes=list(d.notes), input_derivatives=bool(d.input_derivatives),
    )
    if d.dae:
        sysm.z, sysm.alg = d.z_vec, d.alg_vec
        zs = [d.z_vec[i] for i in range(d.z_vec.numel())]
        sysm.algebraic = [z.name() for z in zs]
        sysm.algebraic_elements = [e for e, _ in d.unknown_sites]
        sysm.algebraic_meaning = list(d.loops[0]) if d.loops else []
        held = {v.name(): k for k, v in d.held.items()}
        sysm.z_guess = np.array([float(flat.elements[held[n]].element.initial)
                                 if n in held else 0.0 for n in sysm.algebraic], dtype=float)
        sysm.dae_reason = reason
    _check_positive(sysm)
    return sysm


__all__ = ["EquationSystem", "StateInfo", "derive", "ExpressionError", "rule_violated"]
