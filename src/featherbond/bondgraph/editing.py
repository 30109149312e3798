"""Editing a bond graph in place: :meth:`BondGraph.disconnect`, :meth:`~BondGraph.remove`,
:meth:`~BondGraph.swap` and the checks of :meth:`~BondGraph.expose`.

Every edit is a transaction. The graph is changed, then checked for the problems the edit
*introduced*: a bond or an exposed port that no longer resolves, a port used twice, an
expression naming an attribute (``m.p``) of an element that is gone or no longer has it.
If there is any, the graph is put back exactly as it was and a :class:`ModelEditError`
lists them. A port left free is not such a problem: editing often goes through a graph
that is incomplete (disconnect, then connect elsewhere), and :meth:`BondGraph.validate`
reports free ports as it always does.

Edits see one graph, the one edited: a parent graph that instantiates it is not visible
from it, so ports that parents may use are kept (an element an exposed port resolves to
cannot be removed).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .elements import ENERGY_STORAGE, FIELDS, JUNCTIONS, TWO_PORTS, Element
from .errors import (
    BondGraphError,
    ExpressionError,
    ModelEditError,
    UnconnectedPortError,
    UnknownElementError,
)
from .expr import parse

if TYPE_CHECKING:  # pragma: no cover
    from .graph import Bond, BondGraph


# ---------------------------------------------------------------------------------------
# what an edit may not introduce
# ---------------------------------------------------------------------------------------
def _expression_texts(g: BondGraph) -> list[tuple[str, str]]:
    """Every expression text of ``g`` with who owns it."""
    out: list[tuple[str, str]] = []
    for el in g.elements.values():
        for key, val in el.params.items():
            if isinstance(val, str):
                out.append((f"{el.name}.{key}", val))
        for key, val in (("law", el.law), ("law_f", el.law_f)):
            if val is not None:
                out.append((f"{el.name}.{key}", val))
    out += [(f"parameter {n}", p.value) for n, p in g.parameters.items()
            if isinstance(p.value, str)]
    out += [(f"signal {n}", v) for n, v in g.signals.items()]
    out += [(f"output {n}", v) for n, v in g.outputs.items()]
    out += [(f"integrator {n}", v[0]) for n, v in g.integrators.items()]
    for inst in g.instances.values():
        out += [(f"{inst.name}.{k} (override)", v) for k, v in inst.overrides.items()
                if isinstance(v, str)]
    return out


def has_attribute(el: Element, attr: str) -> bool:
    """Whether an expression may name ``X.attr`` of element ``el`` (see the derivation's
    attribute rules)."""
    kind = el.kind
    if attr in el.params:
        return True
    if kind in ("I", "C"):
        return attr in ("e", "f", "p" if kind == "I" else "q")
    if kind in FIELDS or kind in ENERGY_STORAGE:
        n = el.n_ports or 1
        head, num = attr[:1], attr[1:]
        state = {"IF": "p", "CF": "q", "IH": "p", "CH": "q"}.get(kind)
        return num.isdigit() and 1 <= int(num) <= n and head in ("e", "f", state)
    if kind in TWO_PORTS:
        return attr in ("e1", "f1", "e2", "f2")
    if kind in JUNCTIONS:
        return attr == ("e" if kind == "0" else "f")
    return attr in ("e", "f")


def _dangling_names(g: BondGraph, names: set[str]) -> list[BondGraphError]:
    """Expressions of ``g`` that name an attribute of one of ``names`` that it lacks."""
    problems: list[BondGraphError] = []
    for where, text in _expression_texts(g):
        try:
            ex = parse(text, where=where)
        except ExpressionError:
            continue  # an old problem: validate() reports it
        for nm in sorted(ex.names):
            head, _, attr = nm.partition(".")
            if not attr or head not in names:
                continue
            el = g.elements.get(head)
            if head in g.instances:
                continue  # an instance's own names are checked in it
            if el is None:
                problems.append(ExpressionError(
                    f"{where} names {nm!r}, but {head} would no longer exist",
                    elements=[head]))
            elif not has_attribute(el, attr.split(".")[0]):
                problems.append(ExpressionError(
                    f"{where} names {nm!r}, which a {el.kind} element has not",
                    elements=[head]))
    return problems


def _structure_problems(g: BondGraph) -> list[BondGraphError]:
    """The structural problems of ``g`` that flattening finds, free ports aside."""
    from .graph import flatten

    found: list[BondGraphError] = []
    try:
        flatten(g, collect=found)
    except BondGraphError as exc:  # pragma: no cover - flatten collects
        found.append(exc)
    return [p for p in found if not isinstance(p, UnconnectedPortError)]


class _Snapshot:
    """Everything an edit may change, to put back when it is refused."""

    def __init__(self, g: BondGraph) -> None:
        self.g = g
        self.elements = dict(g.elements)
        self.instances = dict(g.instances)
        self.bonds = list(g.bonds)
        self.bond_names = set(g._bond_names)
        self.ports = dict(g.ports)
        self.el_names = {k: v.name for k, v in g.elements.items()}
        self.before = {str(p) for p in _structure_problems(g)}

    def restore(self) -> None:
        g = self.g
        g.elements, g.instances, g.bonds = self.elements, self.instances, self.bonds
        g._bond_names, g.ports = self.bond_names, self.ports
        for k, nm in self.el_names.items():
            g.elements[k].name = nm

    def commit(self, what: str, names: set[str]) -> None:
        """Keep the edit, or undo it and raise if it introduced problems."""
        new = [p for p in _structure_problems(self.g) if str(p) not in self.before]
        new += _dangling_names(self.g, names)
        if not new:
            return
        self.restore()
        elements = list(dict.fromkeys(e for p in new for e in p.elements)) or sorted(names)
        bonds = list(dict.fromkeys(b for p in new for b in p.bonds))
        reasons = "; ".join(str(p) for p in new)
        raise ModelEditError(f"{self.g.name}: {what} refused, it would break the graph "
                             f"({reasons}); nothing was changed", elements=elements,
                             bonds=bonds)


# ---------------------------------------------------------------------------------------
# the edits
# ---------------------------------------------------------------------------------------
def _head(endpoint: str) -> str:
    return endpoint.partition(".")[0]


def find_bonds(g: BondGraph, a: str, b: str | None) -> list[Bond]:
    """The bond named ``a`` (``b`` None), or the bonds between endpoints ``a`` and ``b``
    (either direction; an element name matches all its ports)."""
    if b is None:
        hits = [x for x in g.bonds if x.name == a]
        if not hits:
            raise UnknownElementError(
                f"{g.name}: no bond named {a!r}; bonds: "
                f"{', '.join(x.name for x in g.bonds[:12]) or 'none'}"
                f"{' ...' if len(g.bonds) > 12 else ''}", bonds=[a])
        return hits

    def match(ep: str, want: str) -> bool:
        return ep == want or ("." not in want and _head(ep) == want)

    hits = [x for x in g.bonds if (match(x.tail, a) and match(x.head, b))
            or (match(x.tail, b) and match(x.head, a))]
    if not hits:
        raise UnknownElementError(f"{g.name}: no bond between {a!r} and {b!r}",
                                  elements=[_head(a), _head(b)])
    if len(hits) > 1:
        raise ModelEditError(
            f"{g.name}: {len(hits)} bonds join {a!r} and {b!r} "
            f"({', '.join(x.name for x in hits)}): name the one to disconnect",
            elements=[_head(a), _head(b)], bonds=[x.name for x in hits])
    return hits


def disconnect(g: BondGraph, a: str, b: str | None = None) -> Bond:
    """Remove one bond (see :meth:`BondGraph.disconnect`)."""
    bond = find_bonds(g, a, b)[0]
    snap = _Snapshot(g)
    g.bonds = [x for x in g.bonds if x is not bond]
    g._bond_names = g._bond_names - {bond.name}
    snap.commit(f"disconnecting bond {bond.name}", set())
    return bond


def remove(g: BondGraph, name: str) -> list[Bond]:
    """Remove an element or instance and its bonds (see :meth:`BondGraph.remove`)."""
    if name not in g.elements and name not in g.instances:
        raise UnknownElementError(
            f"{g.name}: no element or component named {name!r}", elements=[name])
    exposed = [p for p, ep in g.ports.items() if _head(ep) == name]
    if exposed:
        raise ModelEditError(
            f"{g.name}: cannot remove {name}: the port(s) {', '.join(exposed)} of "
            f"{g.name} are exposed on it, and graphs that use {g.name} bond to them; "
            f"nothing was changed", elements=[name])
    snap = _Snapshot(g)
    gone = [x for x in g.bonds if name in (_head(x.tail), _head(x.head))]
    g.bonds = [x for x in g.bonds if x not in gone]
    g._bond_names = g._bond_names - {x.name for x in gone}
    g.elements = {k: v for k, v in g.elements.items() if k != name}
    g.instances = {k: v for k, v in g.instances.items() if k != name}
    snap.commit(f"removing {name}", {name})
    return gone


def swap(g: BondGraph, name: str, new: Element) -> Element:
    """Replace an element, keeping its bonds (see :meth:`BondGraph.swap`)."""
    if name not in g.elements:
        what = "a component instance" if name in g.instances else "no element"
        raise UnknownElementError(f"{g.name}: {name!r} is {what}; swap replaces an element",
                                  elements=[name])
    if not isinstance(new, Element):
        raise ModelEditError(f"{g.name}: swap({name!r}, ...) needs an Element, got "
                             f"{type(new).__name__}", elements=[name])
    if any(v is new for k, v in g.elements.items() if k != name):
        raise ModelEditError(f"{g.name}: the new element is already {new.name!r} in this "
                             f"graph", elements=[name, new.name])
    snap = _Snapshot(g)
    old = g.elements[name]
    new_name = new.name
    new.name = name
    g.elements = {k: (new if k == name else v) for k, v in g.elements.items()}
    try:
        snap.commit(f"swapping {name} ({old.kind}) for a {new.kind}", {name})
    except ModelEditError:
        new.name = new_name
        raise
    return old


def check_expose(g: BondGraph, port: str, endpoint: str) -> None:
    """Refuse to expose an endpoint that exists but cannot be a port (a two-port without
    its port number, an element port that does not exist, a component port that its
    component lacks). Endpoints not added yet are accepted as before (validate checks)."""
    if not isinstance(endpoint, str) or not endpoint:
        raise ModelEditError(f"{g.name}: port {port!r} needs an endpoint name, got "
                             f"{endpoint!r}")
    head = _head(endpoint)
    if head not in g.elements and head not in g.instances:
        return
    from .graph import Scope, _resolve_endpoint, flatten

    try:
        if head in g.elements:
            scope = Scope("", g, None, {})
            _resolve_endpoint(scope, endpoint, {}, f"port {port}")
        else:
            flat: Any = flatten(g, collect=[])
            _resolve_endpoint(flat.root, endpoint, flat.elements, f"port {port}")
    except BondGraphError as exc:
        raise ModelEditError(f"{g.name}: cannot expose {endpoint!r} as port {port!r}: "
                             f"{exc.message}", elements=exc.elements or [head]) from None


__all__ = ["check_expose", "disconnect", "find_bonds", "has_attribute", "remove", "swap"]
