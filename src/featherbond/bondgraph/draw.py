"""Drawing bond graphs with Graphviz.

:func:`to_graphviz` builds the DOT source (a :class:`graphviz.Digraph`); it needs only the
``graphviz`` Python package. :func:`draw_svg` renders it, which needs Graphviz's ``dot``
program on ``PATH`` (``apt-get install graphviz``); without it a :class:`DrawingError`
says so.

Rendering conventions (see ``docs/drawing.md``)
-----------------------------------------------
* **Nodes** are labelled ``KIND:name`` (``I:m1``, ``Se:V``), junctions by their kind alone
  (``0``, ``1``; the name is the node's id and tooltip), transformers and gyrators with a
  numeric ratio get it on a second line (``TF:gear`` / ``0.1``). Storage elements in
  derivative causality are drawn in red.
* **Bonds** are edges from the bond's tail to its head, with a half-arrow (``lvee``) on
  the head: positive power flows that way. Ends at a two-port carry its port number.
* **Causal strokes**: the stroke is drawn at the end of the bond that *receives* the
  effort, i.e. the element whose input is the effort (and which computes the flow); the
  other end imposes the effort. A stroke at the head is ``arrowhead="teelvee"``
  (the bar against the node, the half-arrow behind it), a stroke at the tail is
  ``arrowtail="tee"``; edges have ``dir="both"``. Every bond has exactly one stroke. If
  causality cannot be assigned, bonds are drawn without strokes and the error is in the
  graph label.
* **Components**: by default (``flatten_components=False``) the top level is drawn, each
  instance as one box listing its exposed ports, bonds attached to the port they use.
  With ``flatten_components=True`` every element of the flattened model is drawn, inside
  nested clusters (``cluster_<instance path>``) labelled ``instance: definition``.
"""

from __future__ import annotations

import html
import shutil
import textwrap
from pathlib import Path
from typing import Any

import graphviz

from .causality import TAIL, Causality, assign_causality
from .elements import ENERGY_STORAGE, FIELDS, TWO_PORTS, Element
from .errors import BondGraphError
from .graph import BondGraph, FlatModel, Scope, flatten

#: How to get Graphviz's ``dot``.
INSTALL_HINT = ("install Graphviz: `apt-get install graphviz` (Debian/Ubuntu), "
                "`dnf install graphviz`, `brew install graphviz` (macOS) or "
                "`conda install -c conda-forge graphviz`; then check `dot -V`")


class DrawingError(BondGraphError):
    """A drawing could not be rendered (Graphviz's ``dot`` missing or failing)."""


def dot_available() -> bool:
    """Whether Graphviz's ``dot`` program is on ``PATH`` (needed to render, not to build)."""
    return shutil.which("dot") is not None


def _esc(text: str) -> str:
    """Text for a DOT string (``\\n`` line breaks are added by the callers)."""
    return text.replace("\\", "\\\\")


def _number(value: Any) -> float | None:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    return None


def element_label(el: Element) -> str:
    """The node label of an element: ``I:m1``, ``0``, ``TF:gear\\n0.1``."""
    if el.kind in ("0", "1"):
        return el.kind
    label = f"{el.kind}:{_esc(el.name)}"
    if el.kind in ("TF", "GY"):
        ratio = _number(el.params.get("ratio"))
        if ratio is not None:
            label += f"\\n{ratio:g}"
    return label


def _element_tooltip(el: Element, path: str, derivative: bool) -> str:
    if el.kind in ("0", "1"):
        text = f"{el.kind}-junction {path}"
    else:
        params = ", ".join(f"{k} = {v}" for k, v in el.params.items())
        text = f"{el.kind} {path}" + (f": {params}" if params else "")
    if el.law:
        text += f"; law: {el.law}"
    if el.law_f:
        text += f"; law_f: {el.law_f}"
    if derivative:
        text += " (derivative causality)"
    if el.doc:
        text += f" - {el.doc}"
    return _esc(text)


def _add_element(dot: graphviz.Digraph, node_id: str, el: Element, derivative: bool) -> None:
    attrs: dict[str, str] = {"tooltip": _element_tooltip(el, node_id, derivative)}
    if derivative:
        attrs.update(color="red", fontcolor="red")
    dot.node(node_id, element_label(el), **attrs)


def _bond_attrs(name: str, effort_end: int | None, tail_port: str, head_port: str,
                labels: bool) -> dict[str, str]:
    attrs: dict[str, str] = {}
    if effort_end is None:
        attrs.update(dir="forward", arrowhead="lvee")
    elif effort_end == TAIL:  # the head receives the effort: stroke at the head
        attrs.update(dir="both", arrowhead="teelvee", arrowtail="none")
    else:  # the tail receives the effort: stroke at the tail
        attrs.update(dir="both", arrowhead="lvee", arrowtail="tee")
    if labels:
        attrs["label"] = _esc(name)
    attrs["tooltip"] = _esc(f"bond {name}")
    if tail_port:
        attrs["taillabel"] = tail_port
    if head_port:
        attrs["headlabel"] = head_port
    return attrs


def _analyse(graph: BondGraph,
             causality: bool) -> tuple[FlatModel | None, Causality | None, str]:
    """Flatten and (optionally) assign causality; returns the problem text, if any."""
    problems: list[BondGraphError] = []
    try:
        flat = flatten(graph, collect=problems)
    except BondGraphError as exc:  # nested too deep: a component cycle
        return None, None, f"cannot flatten: {exc}"
    if problems:
        return flat, None, "model problems: " + "; ".join(str(p) for p in problems)
    if not causality:
        return flat, None, ""
    try:
        return flat, assign_causality(flat), ""
    except BondGraphError as exc:
        return flat, None, f"causality not assigned: {exc}"


def _graph_label(graph: BondGraph, problem: str) -> str:
    lines = [_esc(graph.name)]
    if problem:
        lines += [_esc(line) for line in textwrap.wrap(problem, 90)]
    return "\\n".join(lines)


def to_graphviz(graph: BondGraph, causality: bool = True, flatten_components: bool = False,
                *, bond_labels: bool = True, rankdir: str = "LR") -> graphviz.Digraph:
    """The Graphviz drawing of ``graph`` (DOT source; rendering it needs ``dot``).

    Parameters
    ----------
    graph : BondGraph
    causality : bool
        Draw causal strokes (from :func:`~featherbond.bondgraph.assign_causality` on the
        flattened model). If causality fails, the bonds are drawn without strokes and the
        error is written in the graph label.
    flatten_components : bool
        ``False``: draw the top level, each component instance as a box with its ports.
        ``True``: draw every element of the flattened model, each instance as a cluster.
    bond_labels : bool
        Label each bond with its name.
    rankdir : str
        Graphviz layout direction (``"LR"`` left to right, ``"TB"`` top to bottom).

    Returns
    -------
    graphviz.Digraph
        ``.source`` is the DOT text; see the module docstring for the conventions.
    """
    if not isinstance(graph, BondGraph):
        raise TypeError(f"to_graphviz() needs a BondGraph, got {type(graph).__name__}")
    flat: FlatModel | None = None
    caus: Causality | None = None
    problem = ""
    if flatten_components or causality:
        flat, caus, problem = _analyse(graph, causality)
    if flatten_components and flat is None:
        raise DrawingError(f"cannot draw {graph.name!r} flattened: {problem}")
    dot = graphviz.Digraph(
        name=graph.name,
        graph_attr={"rankdir": rankdir, "label": _graph_label(graph, problem),
                    "labelloc": "t", "fontname": "Helvetica", "nodesep": "0.4"},
        node_attr={"shape": "plaintext", "fontname": "Helvetica", "fontsize": "12",
                   "height": "0.3", "margin": "0.05"},
        edge_attr={"fontname": "Helvetica", "fontsize": "8", "arrowsize": "0.9"},
    )
    derivative = set(caus.derivative) if caus is not None else set()
    if flatten_components:
        assert flat is not None
        _draw_flat(dot, flat, caus, derivative, bond_labels)
    else:
        _draw_top(dot, graph, flat, caus, derivative, bond_labels)
    return dot


def _draw_top(dot: graphviz.Digraph, graph: BondGraph, flat: FlatModel | None,
              caus: Causality | None, derivative: set[str], labels: bool) -> None:
    for name, el in graph.elements.items():
        _add_element(dot, name, el, name in derivative)
    for name, inst in graph.instances.items():
        d = inst.definition
        ports = list(d.ports) or ["(no ports)"]
        cells = "".join(f'<td port="p_{html.escape(p)}" border="1">{html.escape(p)}</td>'
                        for p in ports)
        title = f"<b>{html.escape(name)}</b>: {html.escape(d.name)}"
        label = (f'<<table border="1" cellborder="0" cellspacing="0" cellpadding="4">'
                 f'<tr><td colspan="{len(ports)}">{title}</td></tr><tr>{cells}</tr></table>>')
        over = ", ".join(f"{k} = {v}" for k, v in inst.overrides.items())
        tip = f"instance {name} of {d.name}" + (f" ({over})" if over else "")
        dot.node(name, label, shape="none", margin="0", tooltip=_esc(tip))
    index = {b.name: b.index for b in flat.bonds} if flat is not None else {}
    for b in graph.bonds:
        ends = []
        for ep in (b.tail, b.head):
            head, _, rest = ep.partition(".")
            if head in graph.instances:
                ends.append((f"{head}:p_{rest}", ""))
            elif head in graph.elements and \
                    graph.elements[head].kind in TWO_PORTS + FIELDS + ENERGY_STORAGE:
                ends.append((head, rest))
            else:
                ends.append((head, ""))
        effort_end = None
        if caus is not None and b.name in index:
            effort_end = caus.effort_end[index[b.name]]
        dot.edge(ends[0][0], ends[1][0],
                 **_bond_attrs(b.name, effort_end, ends[0][1], ends[1][1], labels))


def _draw_flat(dot: graphviz.Digraph, flat: FlatModel, caus: Causality | None,
               derivative: set[str], labels: bool) -> None:
    def emit(container: graphviz.Digraph, scope: Scope) -> None:
        for name, el in scope.graph.elements.items():
            path = scope.full(name)
            _add_element(container, path, el, path in derivative)
        for inst_name, child in scope.children.items():
            with container.subgraph(name=f"cluster_{child.prefix[:-1]}") as sub:
                sub.attr(label=_esc(f"{inst_name}: {child.graph.name}"), style="rounded",
                         color="gray50", fontsize="10",
                         tooltip=_esc(f"instance {child.prefix[:-1]} of {child.graph.name}"))
                emit(sub, child)

    emit(dot, flat.root)
    for b in flat.bonds:
        ports = []
        for path, port in (b.tail, b.head):
            kind = flat.elements[path].kind
            ports.append(str(port + 1) if kind in TWO_PORTS + FIELDS + ENERGY_STORAGE else "")
        effort_end = caus.effort_end[b.index] if caus is not None else None
        dot.edge(b.tail[0], b.head[0], **_bond_attrs(b.name, effort_end, ports[0], ports[1],
                                                     labels))


def draw_svg(graph: BondGraph, path: str | Path | None = None, **kw: Any) -> str:
    """Render ``graph`` to SVG text, and write it to ``path`` if given.

    Keyword arguments go to :func:`to_graphviz` (``causality``, ``flatten_components``,
    ``bond_labels``, ``rankdir``).

    Raises
    ------
    DrawingError
        If Graphviz's ``dot`` is not installed (with how to install it), or fails.
    """
    dot = to_graphviz(graph, **kw)
    if not dot_available():
        raise DrawingError(f"cannot render {graph.name!r}: Graphviz's `dot` program is not "
                           f"installed (not found on PATH); {INSTALL_HINT}. "
                           "to_graphviz(graph).source gives the DOT text without it")
    try:
        svg = dot.pipe(format="svg", encoding="utf-8")
    except graphviz.ExecutableNotFound:
        raise DrawingError(f"cannot render {graph.name!r}: Graphviz's `dot` program could "
                           f"not be run; {INSTALL_HINT}") from None
    except graphviz.CalledProcessError as exc:
        err = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) \
            else str(exc.stderr or exc)
        raise DrawingError(f"Graphviz's dot failed on {graph.name!r}: {err.strip()}") from None
    if path is not None:
        Path(path).write_text(svg, encoding="utf-8")
    return svg


__all__ = ["DrawingError", "INSTALL_HINT", "dot_available", "draw_svg", "element_label",
           "to_graphviz"]
