"""One derivation pass: the stages put together (see the package docstring)."""

from __future__ import annotations

from typing import Any

from ..causality import Causality
from ..graph import FlatModel, Scope
from .assembly import _Assembly
from .bonds import _BondVariables
from .naming import _Naming
from .symbolic import _Sym
from .system import StateInfo


class _Derivation(_Assembly, _BondVariables, _Naming):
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
        self.notes: list[str] = []  # how the model was reduced (EquationSystem.notes)
        self.input_derivatives = False
        self.dae = False  # keep loops and dependent storage as a DAE (not reduced)
        self.held: dict[str, Any] = {}  # DAE: element path -> its state as an unknown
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
            elif fe.kind in ("IF", "CF", "IH", "CH") and fe.path not in derivative:
                kind = "p" if fe.kind in ("IF", "IH") else "q"
                inits = getattr(fe.element, "initials", [0.0] * len(fe.ports))
                for k in range(1, len(fe.ports) + 1):
                    key = f"{fe.path}.{k}"
                    self.states[key] = S.sym(f"{kind}_{key}")
                    self.state_info.append(StateInfo(f"{kind}_{key}", key, kind,
                                                     float(inits[k - 1])))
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
