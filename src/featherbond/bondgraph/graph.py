"""Bond graphs and components.

A :class:`BondGraph` is at once a model and a reusable *component definition*: it holds
elements, instances of other bond graphs (sub-components, nested to any depth), bonds,
named external ports, parameters (with units and defaults), signals, outputs and signal
integrators. One definition may be instantiated many times, each instance with its own
parameter overrides; the flattened model addresses everything by dotted names
(``wing_r.feather3.pzt.C``).

Endpoints of a bond, written in the component that holds the bond:

* ``"X"`` an element (a junction gets a new port; a one-port uses its port);
* ``"X.1"`` / ``"X.2"`` port 1 or 2 of a two-port (TF, MTF, GY, MGY);
* ``"sub.port"`` the exposed port ``port`` of the instance ``sub``.

Bond direction (the half-arrow) goes from the first endpoint to the second: positive
power flows that way.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from .elements import ENERGY_STORAGE, FIELDS, TWO_PORTS, Element, make_element
from .errors import (
    BondGraphError,
    ConnectionError_,
    DuplicateNameError,
    ExpressionError,
    ModelValidationError,
    ParameterError,
    UnconnectedPortError,
    UndeclaredInputWarning,
    UnknownElementError,
)
from .expr import Expr, is_finite, parse

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
RESERVED = {"t"}


def _check_name(name: str, what: str) -> None:
    if not isinstance(name, str) or not _NAME.match(name) or name in RESERVED:
        raise ParameterError(f"{what} name {name!r} must be an identifier (not 't')",
                             parameter=str(name))


@dataclass
class Parameter:
    """A component parameter: a default value (number or expression), unit, description."""

    name: str
    value: Any
    unit: str = ""
    doc: str = ""
    positive: bool = False
    source: str = ""


@dataclass
class Bond:
    """A bond from ``tail`` to ``head`` (the half-arrow points at ``head``)."""

    tail: str
    head: str
    name: str


@dataclass
class Instance:
    """A use of a component definition inside another graph."""

    name: str
    definition: BondGraph
    overrides: dict[str, Any] = field(default_factory=dict)


class BondGraph:
    """A bond graph, usable as a model or as a component of another graph.

    Parameters
    ----------
    name : str
        Name of the graph (the definition's name; instances get their own names).
    doc : str
        Description.

    Examples
    --------
    >>> g = BondGraph("rc")
    >>> g.add(Se("E", 1.0)); g.add(Zero("J")); g.add(R("R", "Rv")); g.add(C("C", 1e-3))
    >>> g.parameter("Rv", 1000.0, unit="ohm")
    >>> g.connect("E", "J"); g.connect("J", "R"); g.connect("J", "C")
    """

    def __init__(self, name: str, doc: str = "") -> None:
        _check_name(name, "graph")
        self.name = name
        self.doc = doc
        self.elements: dict[str, Element] = {}
        self.instances: dict[str, Instance] = {}
        self.bonds: list[Bond] = []
        self._bond_names: set[str] = set()
        self.ports: dict[str, str] = {}
        self.parameters: dict[str, Parameter] = {}
        self.signals: dict[str, str] = {}
        self.outputs: dict[str, str] = {}
        self.integrators: dict[str, tuple[str, float]] = {}
        self.inputs: dict[str, float] = {}
        self.input_units: dict[str, str] = {}

    # -- building ------------------------------------------------------------------------
    def _taken(self, name: str) -> bool:
        return name in self.elements or name in self.instances

    def add(self, item: Element | BondGraph, name: str | None = None,
            params: Mapping[str, Any] | None = None) -> str:
        """Add an element, or an instance of the component definition ``item``.

        Parameters
        ----------
        item : Element or BondGraph
            The element, or the component definition to instantiate.
        name : str, optional
            Instance name (defaults to the element's or definition's name).
        params : mapping, optional
            Parameter overrides of an instance; values are numbers or expressions in the
            names of *this* graph.

        Returns
        -------
        str
            The local name used.
        """
        if isinstance(item, Element):
            nm = name or item.name
            if name and name != item.name:
                item.name = name
            _check_name(nm, "element")
            if self._taken(nm):
                raise DuplicateNameError(f"{self.name}: name {nm!r} is already used",
                                         elements=[nm])
            if params:
                raise ParameterError(f"{nm}: params= is for component instances only",
                                     parameter=nm, elements=[nm])
            self.elements[nm] = item
            return nm
        if isinstance(item, BondGraph):
            nm = name or item.name
            _check_name(nm, "instance")
            if self._taken(nm):
                raise DuplicateNameError(f"{self.name}: name {nm!r} is already used",
                                         elements=[nm])
            if item is self:
                raise ConnectionError_(f"{self.name}: a graph cannot contain itself")
            over = dict(params or {})
            for key in over:
                if key not in item.parameters:
                    raise ParameterError(
                        f"{self.name}.{nm}: component {item.name!r} has no parameter {key!r}; "
                        f"it has: {', '.join(item.parameters) or 'none'}",
                        parameter=f"{nm}.{key}", elements=[nm])
            self.instances[nm] = Instance(nm, item, over)
            return nm
        raise TypeError(f"cannot add {type(item).__name__} to a bond graph")

    def element(self, kind: str, name: str, *args: Any, **kw: Any) -> str:
        """Shorthand: ``g.element("I", "m1", 2.0)`` adds ``make_element("I", "m1", ...)``."""
        if args:
            kw["value"] = args[0]
        return self.add(make_element(kind, name, **kw))

    def connect(self, tail: str, head: str, name: str | None = None) -> Bond:
        """Add a bond whose half-arrow points from ``tail`` to ``head``."""
        if name is None:  # the next free b<k> (after disconnect/remove, b<len+1> may be taken)
            k = len(self.bonds) + 1
            while f"b{k}" in self._bond_names:
                k += 1
            nm = f"b{k}"
        else:
            nm = name
        _check_name(nm, "bond")
        if nm in self._bond_names:
            raise DuplicateNameError(f"{self.name}: bond name {nm!r} is already used",
                                     bonds=[nm])
        if tail == head:
            raise ConnectionError_(f"{self.name}: bond {nm} connects {tail!r} to itself",
                                   bonds=[nm], elements=[tail])
        bond = Bond(tail, head, nm)
        self.bonds.append(bond)
        self._bond_names.add(nm)
        return bond

    def chain(self, *endpoints: str) -> list[Bond]:
        """Connect ``a -> b -> c ...`` with one bond between each pair."""
        return [self.connect(a, b) for a, b in zip(endpoints[:-1], endpoints[1:], strict=True)]

    def expose(self, port: str, endpoint: str) -> None:
        """Make ``endpoint`` (a junction, a free element port or a sub-port) a port.

        Raises
        ------
        DuplicateNameError
            A port of that name is already exposed.
        ModelEditError
            ``endpoint`` names an existing element or component that cannot be a port
            that way (a two-port without ``.1``/``.2``, a port its component lacks).
            An endpoint not added yet is accepted; :meth:`validate` checks it.
        """
        from .editing import check_expose

        _check_name(port, "port")
        if port in self.ports:
            raise DuplicateNameError(f"{self.name}: port {port!r} is already exposed")
        check_expose(self, port, endpoint)
        self.ports[port] = endpoint

    # -- editing -------------------------------------------------------------------------
    def disconnect(self, bond: str, other: str | None = None) -> Bond:
        """Remove a bond, by name (``"b3"``) or as the one bond between two endpoints
        (``"J", "m"``, either direction); its ports are left free. Returns the bond.

        Raises
        ------
        UnknownElementError
            No such bond.
        ModelEditError
            Several bonds join the two endpoints (name the one meant); nothing changed.
        """
        from .editing import disconnect

        return disconnect(self, bond, other)

    def remove(self, name: str) -> list[Bond]:
        """Remove an element or component instance with its bonds; returns the bonds.

        Raises
        ------
        UnknownElementError
            No such element or instance.
        ModelEditError
            A port of this graph is exposed on it, or an expression of this graph names
            one of its attributes (``m.p``); nothing is changed and the message says which.
        """
        from .editing import remove

        return remove(self, name)

    def swap(self, name: str, element: Element) -> Element:
        """Replace the element ``name`` by ``element``, keeping its bonds and ports.

        ``element`` takes the name ``name``. Returns the element replaced.

        Raises
        ------
        UnknownElementError
            No element of that name.
        ModelEditError
            ``element`` cannot take the bonds (a one-port for a junction with three
            bonds, a one-port where bonds use ``X.1``/``X.2``), or an expression names
            an attribute it lacks; nothing is changed and the message says why.
        """
        from .editing import swap

        return swap(self, name, element)

    def parameter(self, name: str, value: Any, unit: str = "", doc: str = "",
                  positive: bool = False, source: str = "") -> None:
        """Declare a parameter with its default ``value`` (number or expression)."""
        _check_name(name, "parameter")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not is_finite(value):
                raise ParameterError(f"{self.name}.{name} = {value!r} is not finite",
                                     parameter=name)
        self.parameters[name] = Parameter(name, value, unit, doc, positive, source)

    def signal(self, name: str, expr: str) -> None:
        """Declare a named signal: an expression usable by other expressions."""
        _check_name(name, "signal")
        parse(expr, where=f"{self.name}.{name}")
        self.signals[name] = expr

    def output(self, name: str, expr: str) -> None:
        """Declare a model output ``y = expr``."""
        _check_name(name, "output")
        parse(expr, where=f"{self.name}.{name}")
        self.outputs[name] = expr

    def input(self, name: str, default: float = 0.0, unit: str = "") -> None:
        """Declare a named external input (usable in expressions and by MSe/MSf).

        ``default`` is its nominal value: used by simulations that do not set it and as
        the operating point of linearizations.
        """
        _check_name(name, "input")
        if not is_finite(default):
            raise ParameterError(f"{self.name}: input {name} default {default!r} is not finite",
                                 parameter=name)
        self.inputs[name] = float(default)
        self.input_units[name] = unit

    def integrator(self, name: str, expr: str, initial: float = 0.0) -> None:
        """Declare a non-energetic state ``x_name' = expr`` (positions, attitudes)."""
        _check_name(name, "integrator")
        parse(expr, where=f"{self.name}.{name}")
        self.integrators[name] = (expr, float(initial))

    # -- checks --------------------------------------------------------------------------
    def validate(self) -> None:
        """Check the whole model; gather every problem and raise them together.

        Raises
        ------
        ModelValidationError
            Listing every problem, each naming its elements, bonds or parameters.
        """
        problems: list[BondGraphError] = []
        try:
            flat = flatten(self, collect=problems)
        except BondGraphError as exc:  # pragma: no cover - flatten collects
            problems.append(exc)
            flat = None
        if flat is not None:
            _warn_undeclared_inputs(flat)
        if flat is not None and not problems:
            from .causality import assign_causality

            try:
                assign_causality(flat)
            except BondGraphError as exc:
                problems.append(exc)
        if problems:
            raise ModelValidationError(problems)

    # -- introspection -------------------------------------------------------------------
    def walk(self, prefix: str = "") -> Iterator[tuple[str, BondGraph]]:
        """Yield ``(dotted path, definition)`` for this graph and every nested instance."""
        yield prefix, self
        for inst in self.instances.values():
            yield from inst.definition.walk(f"{prefix}{inst.name}.")

    def __repr__(self) -> str:
        return (f"BondGraph({self.name!r}: {len(self.elements)} elements, "
                f"{len(self.instances)} instances, {len(self.bonds)} bonds)")


def _warn_undeclared_inputs(flat: FlatModel) -> None:
    """Warn about modulated sources reading an input that no graph declares."""
    import warnings

    for path, fe in flat.elements.items():
        el = fe.element
        if fe.kind in ("MSe", "MSf") and el.input is not None \
                and el.input not in fe.scope.graph.inputs:
            full = fe.scope.full(el.input)
            warnings.warn(
                f"{fe.kind} {path} reads input {full!r}, which is not declared: it is created "
                f"with nominal value 0, so a run that does not set inputs={{{full!r}: ...}} "
                f"applies 0 (declare it with BondGraph.input({el.input!r}, default) to give "
                f"a nominal value)", UndeclaredInputWarning, stacklevel=3)


# ---------------------------------------------------------------------------------------
# Flattening
# ---------------------------------------------------------------------------------------
@dataclass
class Scope:
    """One instance in the flattened model: where its expressions' names resolve."""

    prefix: str  # "" for the root, else "a.b."
    graph: BondGraph
    parent: Scope | None
    overrides: dict[str, Any]
    children: dict[str, Scope] = field(default_factory=dict)

    def full(self, local: str) -> str:
        return self.prefix + local


@dataclass
class FlatElement:
    """An element of the flattened model."""

    path: str
    element: Element
    scope: Scope
    ports: list[int] = field(default_factory=list)  # bond indices, in port order

    @property
    def kind(self) -> str:
        return self.element.kind


@dataclass
class FlatBond:
    """A bond of the flattened model; ``tail``/``head`` are (element path, port index)."""

    index: int
    name: str
    tail: tuple[str, int]
    head: tuple[str, int]


@dataclass
class FlatModel:
    """The flattened graph: every element and bond with a dotted name."""

    name: str
    root: Scope
    elements: dict[str, FlatElement]
    bonds: list[FlatBond]
    scopes: dict[str, Scope]

    def bond_by_name(self, name: str) -> FlatBond:
        for b in self.bonds:
            if b.name == name:
                return b
        raise UnknownElementError(f"no bond named {name!r}", bonds=[name])


def _resolve_endpoint(scope: Scope, endpoint: str, flat_elems: dict[str, FlatElement],
                      where: str) -> tuple[str, int | None]:
    """Turn an endpoint of ``scope`` into (element path, two-port index or None)."""
    g = scope.graph
    head, _, rest = endpoint.partition(".")
    if head in g.elements:
        el = g.elements[head]
        path = scope.full(head)
        if el.kind in TWO_PORTS:
            if rest not in ("1", "2"):
                raise ConnectionError_(
                    f"{where}: two-port {path} needs a port: write {head}.1 or {head}.2",
                    elements=[path])
            return path, int(rest) - 1
        if el.kind in FIELDS or el.kind in ENERGY_STORAGE:
            n = el.n_ports or 1
            if not rest and n == 1 and el.kind in ENERGY_STORAGE:
                return path, 0
            if not rest.isdigit() or not 1 <= int(rest) <= n:
                raise ConnectionError_(
                    f"{where}: {el.kind} field {path} has ports 1..{n}: write {head}.1 ... "
                    f"{head}.{n}", elements=[path])
            return path, int(rest) - 1
        if rest:
            raise ConnectionError_(f"{where}: element {path} has no port {rest!r}",
                                   elements=[path])
        return path, None
    if head in g.instances:
        child = scope.children[head]
        port = rest
        if port not in child.graph.ports:
            raise ConnectionError_(
                f"{where}: component {child.prefix[:-1]} ({child.graph.name}) has no port "
                f"{port!r}; its ports: {', '.join(child.graph.ports) or 'none'}",
                elements=[child.prefix[:-1]])
        return _resolve_endpoint(child, child.graph.ports[port], flat_elems,
                                 f"{where} -> {child.prefix}{port}")
    raise UnknownElementError(
        f"{where}: {scope.full(endpoint)!r} is not an element or component port",
        elements=[scope.full(endpoint)])


def flatten(graph: BondGraph, collect: list[BondGraphError] | None = None) -> FlatModel:
    """Flatten ``graph`` into a :class:`FlatModel`.

    Parameters
    ----------
    graph : BondGraph
        The model.
    collect : list, optional
        If given, problems are appended to it instead of raised (used by ``validate``).
    """

    def problem(exc: BondGraphError) -> None:
        if collect is None:
            raise exc
        collect.append(exc)

    scopes: dict[str, Scope] = {}
    root = _build_scopes(graph, "", None, {}, 0, scopes)
    elems: dict[str, FlatElement] = {}
    for sc in scopes.values():
        for name, el in sc.graph.elements.items():
            n = el.n_ports
            elems[sc.full(name)] = FlatElement(sc.full(name), el, sc,
                                               [-1] * n if n is not None else [])
    bonds: list[FlatBond] = []
    for sc in scopes.values():
        for b in sc.graph.bonds:
            _place_bond(sc, b, elems, bonds, problem)
    _check_ports(elems, problem)
    for sc in scopes.values():
        _check_scope(sc, elems, problem)
    return FlatModel(graph.name, root, elems, bonds, scopes)


def _build_scopes(g: BondGraph, prefix: str, parent: Scope | None, over: dict[str, Any],
                  depth: int, scopes: dict[str, Scope]) -> Scope:
    """The scope of ``g`` and, recursively, of its instances (registered in ``scopes``)."""
    if depth > 64:
        raise ConnectionError_(f"components nested deeper than 64 at {prefix!r}: a cycle?")
    sc = Scope(prefix, g, parent, over)
    scopes[prefix] = sc
    for inst in g.instances.values():
        sc.children[inst.name] = _build_scopes(inst.definition, f"{prefix}{inst.name}.", sc,
                                               inst.overrides, depth + 1, scopes)
    return sc


def _place_bond(sc: Scope, b: Bond, elems: dict[str, FlatElement], bonds: list[FlatBond],
                problem: Any) -> None:
    """Resolve both ends of a bond and take the element ports it uses (or report why not,
    leaving no half-placed bond)."""
    bname = sc.full(b.name)
    ends = []
    for ep in (b.tail, b.head):
        try:
            ends.append(_resolve_endpoint(sc, ep, elems, f"bond {bname}"))
        except BondGraphError as exc:
            exc.bonds = exc.bonds + (bname,)
            problem(exc)
            return
    idx = len(bonds)
    placed: list[tuple[str, int]] = []
    for path, two in ends:
        fe = elems[path]
        if fe.element.n_ports is None:
            fe.ports.append(idx)
            placed.append((path, len(fe.ports) - 1))
            continue
        port = two if two is not None else 0
        if fe.ports[port] != -1:
            other = bonds[fe.ports[port]].name
            problem(ConnectionError_(
                f"bond {bname}: port {port + 1} of {path} already has bond {other}",
                elements=[path], bonds=[bname, other]))
            break
        fe.ports[port] = idx
        placed.append((path, port))
    if len(placed) == 2:
        bonds.append(FlatBond(idx, bname, placed[0], placed[1]))
        return
    for path, port in placed:  # undo a half-placed bond
        fe = elems[path]
        if fe.element.n_ports is None:
            fe.ports.pop()
        else:
            fe.ports[port] = -1


def _check_ports(elems: dict[str, FlatElement], problem: Any) -> None:
    """Every port bonded, every junction with at least one bond."""
    for path, fe in elems.items():
        if fe.element.n_ports is None:
            if len(fe.ports) == 0:
                problem(UnconnectedPortError(f"junction {path} has no bonds", elements=[path]))
            continue
        for i, bi in enumerate(fe.ports):
            if bi == -1:
                what = f"port {i + 1} of " if (fe.element.n_ports or 1) > 1 else ""
                problem(UnconnectedPortError(f"{what}{fe.kind} element {path} is not connected",
                                             elements=[path]))


def _check_scope(sc: Scope, elems: dict[str, FlatElement], problem: Any) -> None:
    """A scope's exposed ports resolve, and every expression it holds parses."""
    for pname, ep in sc.graph.ports.items():
        try:
            _resolve_endpoint(sc, ep, elems, f"port {sc.full(pname)}")
        except BondGraphError as exc:
            problem(exc)
    for el in sc.graph.elements.values():
        texts = dict(el.params)
        texts.update({k: v for k, v in (("law", el.law), ("law_f", el.law_f)) if v is not None})
        for key, val in texts.items():
            try:
                parse(val, where=f"{sc.full(el.name)}.{key}")
            except ExpressionError as exc:
                exc.elements = (sc.full(el.name),)
                problem(exc)
    # parameters, signals, outputs and integrators given as expressions
    declared = [(f"parameter {sc.full(n)}", p.value) for n, p in sc.graph.parameters.items()
                if isinstance(p.value, str)]
    declared += [(sc.full(n), v) for n, v in sc.graph.signals.items()]
    declared += [(sc.full(n), v) for n, v in sc.graph.outputs.items()]
    declared += [(sc.full(n), v[0]) for n, v in sc.graph.integrators.items()]
    for where, val in declared:
        try:
            parse(val, where=where)
        except ExpressionError as exc:
            exc.elements = (where.split(" ")[-1],)
            problem(exc)


__all__ = ["Bond", "BondGraph", "FlatBond", "FlatElement", "FlatModel", "Instance",
           "Parameter", "Scope", "flatten", "Expr"]
