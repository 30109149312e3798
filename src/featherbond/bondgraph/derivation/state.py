"""The state every stage of a derivation pass shares, and the causal helpers."""

from __future__ import annotations

from typing import Any

from ..causality import Causality
from ..elements import standard_into
from ..errors import BondGraphError
from ..graph import FlatElement, FlatModel, Scope
from .symbolic import _Sym
from .system import StateInfo


def dae_fallback(exc: BondGraphError) -> BondGraphError:
    """Mark ``exc`` as a refusal of the explicit reduction that the DAE path can take
    instead (``derive(..., dae="auto")`` then retries as a DAE)."""
    exc.dae_fallback = True  # type: ignore[attr-defined]
    return exc


class _State:
    """Attributes of one derivation pass, and what every stage asks of the causality."""

    # shared state of one derivation pass (assigned in _Derivation.__init__)
    flat: FlatModel
    caus: Causality
    S: _Sym
    t: Any
    memo: dict[tuple[str, int], Any]
    visiting: set[tuple[str, int]]
    tears: dict[tuple[str, int], Any]
    residuals: list[tuple[Any, Any, str]]
    tear_sites: list[tuple[str, str]]
    dependent: dict[str, Any]
    params: dict[str, Any]
    param_values: dict[str, float]
    param_units: dict[str, str]
    positive: dict[str, str]
    param_memo: dict[str, Any]
    param_visiting: set[str]
    signal_memo: dict[str, Any]
    signal_visiting: set[str]
    inputs: dict[str, Any]
    notes: list[str]
    input_derivatives: bool
    states: dict[str, Any]
    state_info: list[StateInfo]
    field_memo: dict[str, list[Any]]
    integrators: list[tuple[Scope, str]]
    input_nominal: dict[str, float]
    _derived_params: list[tuple[str, Any]]
    dae: bool
    held: dict[str, Any]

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

    # provided by the stages (declared here so that each stage type-checks alone)
    def get(self, var: tuple[str, int]) -> Any:  # pragma: no cover - see bonds.py
        raise NotImplementedError

    def element_param(self, fe: FlatElement, pname: str) -> Any:  # pragma: no cover
        raise NotImplementedError

    def evaluate(self, text: Any, scope: Scope, where: str,
                 local: dict[str, Any] | None = None) -> Any:  # pragma: no cover
        raise NotImplementedError

    def divides_by(self, fe: FlatElement, pname: str, m: Any) -> None:  # pragma: no cover
        raise NotImplementedError

    def source_value(self, fe: FlatElement) -> Any:  # pragma: no cover - see naming.py
        raise NotImplementedError

    def resolve(self, scope: Scope, name: str, where: str) -> Any:  # pragma: no cover
        raise NotImplementedError

    def storage_output(self, fe: FlatElement, kind: str, sg: int) -> Any:  # pragma: no cover
        raise NotImplementedError

    def dependent_state(self, fe: FlatElement) -> Any:  # pragma: no cover - see bonds.py
        raise NotImplementedError

    def held_state(self, fe: FlatElement) -> Any:  # pragma: no cover - see bonds.py
        raise NotImplementedError

    def _own(self, fe: FlatElement) -> dict[str, Any]:  # pragma: no cover - see bonds.py
        raise NotImplementedError
