"""The result of a derivation: :class:`EquationSystem` (named states, inputs, outputs,
parameters and their CasADi expressions)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..causality import Causality
from ..errors import (
    UnknownElementError,
)
from ..graph import BondGraph, FlatModel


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
    z, alg : casadi.SX or None
        The DAE path only (``kind == "dae"``): the algebraic unknowns and their equations
        ``0 = alg(x, z, u, t, p)``; ``f``, ``y`` and the bond variables then depend on
        ``z`` too. ``None`` for an explicit ODE.
    algebraic : list of str
        Names of the algebraic unknowns (``z`` order): ``z_<element>`` for the output of
        dependent storage, ``q_<element>`` / ``p_<element>`` for the state of a dependent
        storage element whose law has no unique inverse, ``z_<e|f>_<bond>`` for a torn
        loop variable.
    algebraic_elements, algebraic_meaning : list of str
        For each unknown, the element it belongs to and what it stands for.
    z_guess : numpy.ndarray
        Starting guesses of the unknowns for the consistent initialisation (the element's
        ``initial`` for a held state, else 0).
    dae_reason : str
        Why the DAE path was taken.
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
    #: how the model was reduced, beyond the plain causal walk (input derivatives taken)
    notes: list[str] = field(default_factory=list)
    input_derivatives: bool = False
    z: Any = None
    alg: Any = None
    algebraic: list[str] = field(default_factory=list)
    algebraic_elements: list[str] = field(default_factory=list)
    algebraic_meaning: list[str] = field(default_factory=list)
    z_guess: np.ndarray = field(default_factory=lambda: np.zeros(0))
    dae_reason: str = ""

    @property
    def kind(self) -> str:
        """The form of the equations: ``"ode"`` (explicit ``x' = f(x, u, t)``, the default
        wherever it exists) or ``"dae"`` (semi-explicit ``x' = f(x, z, u, t)``,
        ``0 = g(x, z, u, t)``); :attr:`kind_reason` says how it was reached."""
        return "ode" if self.z is None else "dae"

    @property
    def n_algebraic(self) -> int:
        """Number of algebraic unknowns (0 for an explicit ODE)."""
        return len(self.algebraic)

    @property
    def xz(self) -> Any:
        """``x`` followed by the algebraic unknowns ``z`` (just ``x`` for an ODE): the
        vector that outputs, bond variables and energies are functions of."""
        if self.z is None or not self.z.numel():
            return self.x
        import casadi as ca

        return ca.vertcat(self.x, self.z)

    @property
    def kind_reason(self) -> str:
        """Why the equations have the form :attr:`kind`."""
        if self.kind == "dae":
            parts = [f"semi-explicit DAE with {self.n_algebraic} algebraic unknown(s), "
                     f"integrated by IDAS: {self.dae_reason}"]
            return "; ".join(parts + self.notes)
        parts = ["explicit ODE: every storage element reduced"]
        if self.loops:
            parts.append(f"{sum(len(w) for w in self.loops)} loop / dependent-storage "
                         f"unknown(s) solved linearly")
        parts += self.notes
        return "; ".join(parts)

    @property
    def derivative_inputs(self) -> dict[str, str]:
        """``der(NAME) -> NAME`` for every input that is another input's derivative."""
        return {n: n[4:-1] for n in self.inputs if n.startswith("der(") and n.endswith(")")}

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
        for i, s in enumerate(self.algebraic):  # a DAE's algebraic equations
            lines.append(f"  0 = {self.alg[i]}  ({s}: {self.algebraic_meaning[i]})")
        return "\n".join(lines)

    def to_sympy(self) -> tuple[Any, Any]:
        """The equations as SymPy matrices ``(f, y)`` (re-derived with the SymPy backend).

        Meant for small graphs: the symbolic simplification costs grow fast.
        """
        from .core import _Derivation
        from .symbolic import _SympySym

        d = _Derivation(self.flat, self.causality, _SympySym())
        d.input_derivatives = self.input_derivatives
        d.dae = self.kind == "dae"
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
