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

from .elements import TWO_PORTS
from .errors import CausalityConflictError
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
    """
    nb = len(flat.bonds)
    cause: list[int | None] = [None] * nb
    origin = [""] * nb
    # per bond, the element whose own causal need started the propagation that set it
    root = [""] * nb
    current = [""]  # the element whose need is being propagated now
    elems = flat.elements

    def other(bond: int, path: str) -> str:
        b = flat.bonds[bond]
        return b.head[0] if b.tail[0] == path else b.tail[0]

    def set_imposes(path: str, bond: int, imposes: bool, by: str, queue: deque[str]) -> None:
        end = _end_of(flat, path, bond)
        want = end if imposes else 1 - end
        cur = cause[bond]
        if cur is None:
            cause[bond] = want
            origin[bond] = by
            root[bond] = current[0] or by
            queue.append(flat.bonds[bond].tail[0])
            queue.append(flat.bonds[bond].head[0])
            return
        if cur != want:
            bname = flat.bonds[bond].name
            first = root[bond]
            because = f" (propagating the causality of {first})" \
                if first and first not in (origin[bond], by) else ""
            raise CausalityConflictError(
                f"causality conflict on bond {bname}: {by} requires that {path} "
                f"{'imposes' if imposes else 'receives'} its effort, but {origin[bond]} "
                f"already decided the opposite{because}",
                elements=sorted({path, by, origin[bond], other(bond, path), first} - {""}),
                bonds=[bname])

    def imp(path: str, bond: int) -> bool | None:
        c = cause[bond]
        if c is None:
            return None
        return c == _end_of(flat, path, bond)

    def propagate(queue: deque[str]) -> None:
        while queue:
            path = queue.popleft()
            fe = elems[path]
            kind = fe.kind
            ports = fe.ports
            if kind in ("0", "1"):
                # a 0-junction receives effort on exactly one bond (imposes it on the
                # others); a 1-junction imposes effort on exactly one bond (the one whose
                # flow it receives). "special" is that bond's state, imp() == special.
                special = kind == "1"
                states = [imp(path, b) for b in ports]
                chosen = [b for b, s in zip(ports, states, strict=True) if s is special]
                free = [b for b, s in zip(ports, states, strict=True) if s is None]
                what = "receives an effort" if kind == "0" else "receives its flow"
                if len(chosen) > 1:
                    names = [flat.bonds[b].name for b in chosen]
                    by = "efforts" if kind == "0" else "flows"
                    raise CausalityConflictError(
                        f"{kind}-junction {path} {what} from more than one bond "
                        f"({', '.join(names)}): {by} imposed by "
                        f"{', '.join(sorted({other(b, path) for b in chosen}))}",
                        elements=[path] + [other(b, path) for b in chosen], bonds=names)
                if len(chosen) == 1:
                    for b in free:
                        set_imposes(path, b, not special, path, queue)
                elif len(free) == 1:
                    set_imposes(path, free[0], special, path, queue)
                elif len(free) == 0 and ports:
                    hint = ("every bond takes its effort from it (e.g. only flow sources and "
                            "inertias around it)" if kind == "0" else
                            "every bond imposes an effort on it (e.g. only effort sources and "
                            "compliances around it)")
                    none = "receives no effort" if kind == "0" else "receives no flow"
                    raise CausalityConflictError(
                        f"{kind}-junction {path} {none}: {hint}",
                        elements=[path] + [other(b, path) for b in ports],
                        bonds=[flat.bonds[b].name for b in ports])
            elif kind in TWO_PORTS:
                a, b = ports
                sa, sb = imp(path, a), imp(path, b)
                same = kind in ("GY", "MGY")
                if sa is not None and sb is None:
                    set_imposes(path, b, sa if same else not sa, path, queue)
                elif sb is not None and sa is None:
                    set_imposes(path, a, sb if same else not sb, path, queue)
                elif sa is not None and sb is not None and ((sa == sb) != same):
                    raise CausalityConflictError(
                        f"{kind} {path}: its two bonds got incompatible causalities "
                        f"({flat.bonds[a].name}, {flat.bonds[b].name})",
                        elements=[path], bonds=[flat.bonds[a].name, flat.bonds[b].name])

    fixed = {"Se": True, "MSe": True, "Df": True, "Sf": False, "MSf": False, "De": False}
    # 1. sources and sensors
    for path, fe in elems.items():
        if fe.kind in fixed:
            q: deque[str] = deque()
            current[0] = path
            set_imposes(path, fe.ports[0], fixed[fe.kind], path, q)
            propagate(q)
    # 2. storage, preferred integral causality
    derivative: list[str] = []
    for path, fe in elems.items():
        if fe.kind in ("I", "C"):
            want = fe.kind == "C"  # C imposes effort, I imposes flow
            s = imp(path, fe.ports[0])
            if s is None:
                q = deque()
                current[0] = path
                set_imposes(path, fe.ports[0], want, path, q)
                propagate(q)
    for path, fe in elems.items():  # multiport storage fields: integral on every port
        if fe.kind in ("IF", "CF"):
            want = fe.kind == "CF"
            for b in fe.ports:
                if imp(path, b) is None:
                    q = deque()
                    current[0] = path
                    set_imposes(path, b, want, path, q)
                    propagate(q)
    for path, fe in elems.items():
        if fe.kind in ("I", "C"):
            if imp(path, fe.ports[0]) != (fe.kind == "C"):
                derivative.append(path)
        elif fe.kind in ("IF", "CF"):
            if any(imp(path, b) != (fe.kind == "CF") for b in fe.ports):
                derivative.append(path)
    # 3. resistors (an R field in resistance causality on every port)
    arbitrary: list[str] = []
    for path, fe in elems.items():
        if fe.kind == "RF" and any(imp(path, b) is None for b in fe.ports):
            for b in fe.ports:
                if imp(path, b) is None:
                    q = deque()
                    current[0] = path
                    set_imposes(path, b, True, path, q)
                    propagate(q)
            arbitrary.append(path)
    for path, fe in elems.items():
        if fe.kind == "R" and imp(path, fe.ports[0]) is None:
            el = fe.element
            resist = not (el.law is None and el.law_f is not None)
            q = deque()
            current[0] = path
            set_imposes(path, fe.ports[0], resist, path, q)
            propagate(q)
            arbitrary.append(path)
    # 4. whatever is left
    for i, c in enumerate(cause):
        if c is None:
            fb = flat.bonds[i]
            q = deque()
            current[0] = ""
            set_imposes(fb.tail[0], i, True, f"arbitrary choice on bond {fb.name}", q)
            propagate(q)
            arbitrary.append(fb.name)
    return Causality([int(c) for c in cause if c is not None], derivative, arbitrary, origin)
