"""Causality assignment: the Sequential Causality Assignment Procedure (SCAP).

Order, as in 20-SIM and Karnopp, Margolis & Rosenberg:

1. fixed-causality ports (sources and sensors), each followed by propagation through
   the constraint elements (junctions, TF/MTF, GY/MGY);
2. storage elements (I, C) in their preferred integral causality, with propagation; a
   storage element whose causality was already forced the other way is in *derivative
   causality* (dependent storage) and is recorded;
3. resistors (R) not yet assigned, in resistance causality, with propagation: such a
   choice signals a possible *algebraic loop*, recorded;
4. any bond still free (loops of junctions and two-ports), chosen arbitrarily.

A conflict (a fixed port forced against its nature, or a junction with two effort
inputs) raises :class:`~featherbond.bondgraph.errors.CausalityConflictError` naming the
elements and bonds.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .elements import TWO_PORTS
from .errors import CausalityConflictError

if TYPE_CHECKING:  # only for annotations: graph.py imports this module
    from .graph import FlatModel

TAIL, HEAD = 0, 1


@dataclass
class Causality:
    """The causal strokes of a flattened model.

    Attributes
    ----------
    effort_end : list of int
        Per bond: ``TAIL`` (0) if the tail element imposes the effort, ``HEAD`` (1) if
        the head element does.
    derivative : list of str
        Storage elements in derivative causality (dependent storage).
    arbitrary : list of str
        Elements (R) or bonds whose causality was chosen arbitrarily in steps 3-4: the
        places where algebraic loops can arise.
    origin : list of str
        Per bond, the element whose assignment decided it.
    """

    effort_end: list[int]
    derivative: list[str] = field(default_factory=list)
    arbitrary: list[str] = field(default_factory=list)
    origin: list[str] = field(default_factory=list)

    def imposes_effort(self, flat: FlatModel, path: str, bond: int) -> bool:
        """Whether element ``path`` imposes the effort on ``bond``."""
        b = flat.bonds[bond]
        end = TAIL if b.tail[0] == path else HEAD
        return self.effort_end[bond] == end


def _end_of(flat: FlatModel, path: str, bond: int) -> int:
    b = flat.bonds[bond]
    return TAIL if b.tail[0] == path else HEAD


def assign_causality(flat: FlatModel) -> Causality:
    """Assign causality to every bond of ``flat`` by SCAP.

    Returns
    -------
    Causality

    Raises
    ------
    CausalityConflictError
        Naming the elements and bonds in conflict (and the element whose causality was
        being propagated when the conflict was met).
    """
    scap = _Scap(flat)
    scap.sources_and_sensors()
    derivative = scap.storage()
    arbitrary = scap.resistors()
    arbitrary += scap.leftovers()
    return Causality([int(c) for c in scap.cause if c is not None], derivative, arbitrary,
                     scap.origin)


class _Scap:
    """The state of one SCAP run: the causality of each bond, who decided it, and the
    propagation through the constraint elements."""

    FIXED = {"Se": True, "MSe": True, "Df": True, "Sf": False, "MSf": False, "De": False}

    def __init__(self, flat: FlatModel):
        self.flat = flat
        nb = len(flat.bonds)
        self.cause: list[int | None] = [None] * nb
        self.origin = [""] * nb
        # per bond, the element whose own causal need started the propagation that set it
        self.root = [""] * nb
        self.current = ""  # the element whose need is being propagated now

    # -- primitives ---------------------------------------------------------------------
    def other(self, bond: int, path: str) -> str:
        b = self.flat.bonds[bond]
        return b.head[0] if b.tail[0] == path else b.tail[0]

    def imp(self, path: str, bond: int) -> bool | None:
        """Whether ``path`` imposes the effort on ``bond`` (``None``: not decided yet)."""
        c = self.cause[bond]
        if c is None:
            return None
        return c == _end_of(self.flat, path, bond)

    def set_imposes(self, path: str, bond: int, imposes: bool, by: str,
                    queue: deque[str]) -> None:
        flat = self.flat
        end = _end_of(flat, path, bond)
        want = end if imposes else 1 - end
        cur = self.cause[bond]
        if cur is None:
            self.cause[bond] = want
            self.origin[bond] = by
            self.root[bond] = self.current or by
            queue.append(flat.bonds[bond].tail[0])
            queue.append(flat.bonds[bond].head[0])
            return
        if cur != want:
            bname = flat.bonds[bond].name
            first = self.root[bond]
            because = f" (propagating the causality of {first})" \
                if first and first not in (self.origin[bond], by) else ""
            raise CausalityConflictError(
                f"causality conflict on bond {bname}: {by} requires that {path} "
                f"{'imposes' if imposes else 'receives'} its effort, but "
                f"{self.origin[bond]} already decided the opposite{because}",
                elements=sorted({path, by, self.origin[bond], self.other(bond, path),
                                 first} - {""}),
                bonds=[bname])

    def start(self, path: str, bond: int, imposes: bool, by: str | None = None) -> None:
        """Decide one bond for ``path``'s own need and propagate it."""
        self.current = path if by is None else ""
        q: deque[str] = deque()
        self.set_imposes(path, bond, imposes, path if by is None else by, q)
        self.propagate(q)

    # -- propagation --------------------------------------------------------------------
    def propagate(self, queue: deque[str]) -> None:
        while queue:
            path = queue.popleft()
            fe = self.flat.elements[path]
            if fe.kind in ("0", "1"):
                self.junction(path, fe.kind, fe.ports, queue)
            elif fe.kind in TWO_PORTS:
                self.two_port(path, fe.kind, fe.ports, queue)

    def junction(self, path: str, kind: str, ports: list[int], queue: deque[str]) -> None:
        # a 0-junction receives effort on exactly one bond (imposes it on the others); a
        # 1-junction imposes effort on exactly one bond (the one whose flow it receives).
        # "special" is that bond's state, imp() == special.
        flat = self.flat
        special = kind == "1"
        states = [self.imp(path, b) for b in ports]
        chosen = [b for b, s in zip(ports, states, strict=True) if s is special]
        free = [b for b, s in zip(ports, states, strict=True) if s is None]
        what = "receives an effort" if kind == "0" else "receives its flow"
        if len(chosen) > 1:
            names = [flat.bonds[b].name for b in chosen]
            by = "efforts" if kind == "0" else "flows"
            raise CausalityConflictError(
                f"{kind}-junction {path} {what} from more than one bond "
                f"({', '.join(names)}): {by} imposed by "
                f"{', '.join(sorted({self.other(b, path) for b in chosen}))}",
                elements=[path] + [self.other(b, path) for b in chosen], bonds=names)
        if len(chosen) == 1:
            for b in free:
                self.set_imposes(path, b, not special, path, queue)
        elif len(free) == 1:
            self.set_imposes(path, free[0], special, path, queue)
        elif len(free) == 0 and ports:
            hint = ("every bond takes its effort from it (e.g. only flow sources and "
                    "inertias around it)" if kind == "0" else
                    "every bond imposes an effort on it (e.g. only effort sources and "
                    "compliances around it)")
            none = "receives no effort" if kind == "0" else "receives no flow"
            raise CausalityConflictError(
                f"{kind}-junction {path} {none}: {hint}",
                elements=[path] + [self.other(b, path) for b in ports],
                bonds=[flat.bonds[b].name for b in ports])

    def two_port(self, path: str, kind: str, ports: list[int], queue: deque[str]) -> None:
        a, b = ports
        sa, sb = self.imp(path, a), self.imp(path, b)
        same = kind in ("GY", "MGY")
        if sa is not None and sb is None:
            self.set_imposes(path, b, sa if same else not sa, path, queue)
        elif sb is not None and sa is None:
            self.set_imposes(path, a, sb if same else not sb, path, queue)
        elif sa is not None and sb is not None and ((sa == sb) != same):
            names = [self.flat.bonds[a].name, self.flat.bonds[b].name]
            raise CausalityConflictError(
                f"{kind} {path}: its two bonds got incompatible causalities "
                f"({', '.join(names)})", elements=[path], bonds=names)

    # -- the stages of SCAP -------------------------------------------------------------
    def sources_and_sensors(self) -> None:
        """1. Fixed-causality ports, each followed by propagation."""
        for path, fe in self.flat.elements.items():
            if fe.kind in self.FIXED:
                self.start(path, fe.ports[0], self.FIXED[fe.kind])

    def storage(self) -> list[str]:
        """2. Storage in its preferred integral causality; returns those left in
        derivative causality (dependent storage)."""
        elems = self.flat.elements
        for path, fe in elems.items():
            if fe.kind in ("I", "C") and self.imp(path, fe.ports[0]) is None:
                self.start(path, fe.ports[0], fe.kind == "C")  # C imposes effort
        for path, fe in elems.items():  # multiport storage fields: integral on every port
            if fe.kind in ("IF", "CF", "IH", "CH"):
                for b in fe.ports:
                    if self.imp(path, b) is None:
                        self.start(path, b, fe.kind in ("CF", "CH"))
        derivative: list[str] = []
        for path, fe in elems.items():
            if fe.kind in ("I", "C"):
                if self.imp(path, fe.ports[0]) != (fe.kind == "C"):
                    derivative.append(path)
            elif fe.kind in ("IF", "CF", "IH", "CH"):
                if any(self.imp(path, b) != (fe.kind in ("CF", "CH")) for b in fe.ports):
                    derivative.append(path)
        return derivative

    def resistors(self) -> list[str]:
        """3. Resistors not yet assigned, in resistance causality (R fields on every port):
        each such choice may close an algebraic loop; returns them."""
        arbitrary: list[str] = []
        elems = self.flat.elements
        for path, fe in elems.items():
            if fe.kind == "RF" and any(self.imp(path, b) is None for b in fe.ports):
                for b in fe.ports:
                    if self.imp(path, b) is None:
                        self.start(path, b, True)
                arbitrary.append(path)
        for path, fe in elems.items():
            if fe.kind == "R" and self.imp(path, fe.ports[0]) is None:
                el = fe.element
                resist = not (el.law is None and el.law_f is not None)
                self.start(path, fe.ports[0], resist)
                arbitrary.append(path)
        return arbitrary

    def leftovers(self) -> list[str]:
        """4. Any bond still free (loops of junctions and two-ports), chosen arbitrarily."""
        arbitrary: list[str] = []
        for i, c in enumerate(self.cause):
            if c is None:
                fb = self.flat.bonds[i]
                self.start(fb.tail[0], i, True, by=f"arbitrary choice on bond {fb.name}")
                arbitrary.append(fb.name)
        return arbitrary
