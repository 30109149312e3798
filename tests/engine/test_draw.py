"""Drawing bond graphs (featherbond.bondgraph.draw)."""

from __future__ import annotations

import re
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from featherbond.bondgraph import draw
from featherbond.bondgraph import examples as ex
from featherbond.bondgraph.causality import TAIL, assign_causality
from featherbond.bondgraph.draw import DrawingError, draw_svg, to_graphviz
from featherbond.bondgraph.errors import BondGraphError
from featherbond.bondgraph.graph import BondGraph, flatten
from featherbond.bondgraph.io import load_model

MODELS = Path(__file__).resolve().parents[2] / "examples" / "models"


def rc_ladder() -> BondGraph:
    """Nested components: two ladders of two RC cells each."""
    return load_model(MODELS / "rc_ladder.toml")

needs_dot = pytest.mark.skipif(
    shutil.which("dot") is None,
    reason="Graphviz's `dot` is not installed (apt-get install graphviz): cannot render SVG")

EXAMPLES: dict[str, Callable[[], BondGraph]] = {
    "rc": ex.rc_circuit,
    "rlc": ex.rlc_series,
    "msd_chain_3": lambda: ex.msd_chain(3),
    "dc_motor": ex.dc_motor,
    "pendulum": ex.pendulum,
    "rigid_body": ex.rigid_body,
    "geared_inertias": ex.geared_inertias,
    "resistive_loop": ex.resistive_loop,
    "rc_ladder": rc_ladder,
}

_EDGE = re.compile(r"^\s*(\S+) -> (\S+) \[(.*)\]\s*$")


def edges(source: str) -> list[tuple[str, str, str]]:
    """(tail, head, attributes) of every edge statement of a DOT source."""
    out = []
    for line in source.splitlines():
        m = _EDGE.match(line)
        if m:
            out.append((m.group(1), m.group(2), m.group(3)))
    return out


def strokes(attrs: str) -> list[str]:
    """Where the causal strokes of one edge are: 'head' and/or 'tail'."""
    found = []
    head = re.search(r"arrowhead=(\w+)", attrs)
    tail = re.search(r"arrowtail=(\w+)", attrs)
    if head and "tee" in head.group(1):
        found.append("head")
    if tail and "tee" in tail.group(1):
        found.append("tail")
    return found


# ---------------------------------------------------------------------------------------
# DOT source (no dot needed)
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(EXAMPLES))
@pytest.mark.parametrize("flat", [False, True], ids=["top", "flattened"])
def test_source_has_one_causal_stroke_per_bond(name, flat):
    g = EXAMPLES[name]()
    src = to_graphviz(g, flatten_components=flat).source
    es = edges(src)
    n_bonds = len(flatten(g).bonds) if flat else len(g.bonds)
    assert len(es) == n_bonds
    for tail, head, attrs in es:
        assert len(strokes(attrs)) == 1, f"{tail} -> {head}: {attrs}"
        assert "lvee" in attrs and "dir=both" in attrs


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_stroke_is_at_the_end_that_receives_the_effort(name):
    g = EXAMPLES[name]()
    flat = flatten(g)
    caus = assign_causality(flat)
    es = edges(to_graphviz(g, flatten_components=True, bond_labels=True).source)
    by_label = {}
    for _, _, attrs in es:
        m = re.search(r"label=\"?([\w.]+)\"?", attrs)
        assert m is not None
        by_label[m.group(1)] = attrs
    for b in flat.bonds:
        receiver = "head" if caus.effort_end[b.index] == TAIL else "tail"
        assert strokes(by_label[b.name]) == [receiver], b.name


def test_textbook_strokes_of_the_dc_motor():
    es = {(t, h): a for t, h, a in edges(to_graphviz(ex.dc_motor()).source)}
    assert strokes(es[("V", "i")]) == ["head"]  # the source imposes the voltage on i
    assert strokes(es[("i", "La")]) == ["head"]  # the inductor receives effort (integral)
    assert strokes(es[("i", "Ra")]) == ["tail"]  # the resistor then imposes its voltage
    assert strokes(es[("w", "J")]) == ["head"]
    rc = {(t, h): a for t, h, a in edges(to_graphviz(ex.rc_circuit()).source)}
    assert strokes(rc[("J", "C")]) == ["tail"]  # the capacitor imposes its voltage on J
    assert strokes(rc[("J", "R")]) == ["head"]


def test_without_causality_there_are_no_strokes():
    src = to_graphviz(ex.dc_motor(), causality=False).source
    es = edges(src)
    assert len(es) == 8
    assert all(strokes(a) == [] and "arrowhead=lvee" in a for _, _, a in es)


def test_causality_failure_is_drawn_without_strokes_and_reported():
    g = ex.two_sources_conflict()
    src = to_graphviz(g).source
    es = edges(src)
    assert len(es) == 3
    assert all(strokes(a) == [] for _, _, a in es)
    assert "causality not assigned" in src and "causality conflict" in src


def test_unconnected_model_is_drawn_with_its_problems_in_the_label():
    g = BondGraph("loose")
    g.element("I", "m", 1.0)
    g.element("1", "v")
    g.element("C", "k", 1.0)
    g.connect("v", "m")
    src = to_graphviz(g).source
    assert "model problems" in src and "k is not connected" in src
    assert len(edges(src)) == 1


def test_node_labels_show_kind_name_and_numeric_ratio():
    src = to_graphviz(ex.geared_inertias()).source
    assert 'label="I:J1"' in src
    assert 'label="Se:tau"' in src
    assert 'label="TF:gear\\n0.1"' in src
    assert re.search(r"\bw1 \[label=1\b", src)  # junctions by their kind
    pend = to_graphviz(ex.pendulum()).source
    assert 'label="MTF:arm"' in pend  # symbolic modulus: no number


def test_two_port_ends_carry_their_port_number():
    es = {(t, h): a for t, h, a in edges(to_graphviz(ex.dc_motor()).source)}
    assert "headlabel=1" in es[("i", "K")]
    assert "taillabel=2" in es[("K", "w")]


def test_derivative_storage_is_drawn_in_red():
    src = to_graphviz(ex.geared_inertias()).source
    line = next(s for s in src.splitlines() if s.strip().startswith("J2 "))
    assert "color=red" in line
    line = next(s for s in src.splitlines() if s.strip().startswith("J1 "))
    assert "color=red" not in line


def test_top_level_draws_instances_as_boxes_with_ports():
    src = to_graphviz(rc_ladder()).source
    assert "cluster" not in src
    assert re.search(r"^\s*L1 \[label=<<table", src, re.M)
    assert 'port="p_in"' in src and 'port="p_out"' in src
    assert ("V", "L1:p_in") in {(t, h) for t, h, _ in edges(src)}
    assert ("L1:p_out", "L2:p_in") in {(t, h) for t, h, _ in edges(src)}


def test_flattened_drawing_puts_instances_in_nested_clusters() -> None:
    g = rc_ladder()
    src = to_graphviz(g, flatten_components=True).source
    parent: dict[str, str] = {}
    where: dict[str, str] = {}  # node -> innermost cluster
    stack = [""]
    for line in src.splitlines():
        m = re.match(r'^\s*subgraph "?([\w.]+)"? \{', line)
        if m:
            parent[m.group(1)] = stack[-1]
            stack.append(m.group(1))
        elif line.strip() == "}":
            stack.pop()
        elif (n := re.match(r'^\s*"?([\w.]+)"? \[label=', line)):
            where[n.group(1)] = stack[-1]
    assert parent == {"cluster_L1": "", "cluster_L1.c1": "cluster_L1",
                      "cluster_L1.c2": "cluster_L1", "cluster_L2": "",
                      "cluster_L2.c1": "cluster_L2", "cluster_L2.c2": "cluster_L2"}
    assert set(where) == set(flatten(g).elements)
    for path, cluster in where.items():
        scope = path.rpartition(".")[0]
        assert cluster == (f"cluster_{scope}" if scope else ""), path


def test_to_graphviz_works_without_dot(monkeypatch):
    monkeypatch.setenv("PATH", "")
    monkeypatch.setattr(shutil, "which", lambda *a, **k: None)
    src = to_graphviz(ex.rlc_series()).source
    assert len(edges(src)) == 4


def test_missing_dot_is_a_clear_drawing_error(monkeypatch):
    monkeypatch.setattr(draw.shutil, "which", lambda *a, **k: None)
    with pytest.raises(DrawingError, match="apt-get install graphviz") as err:
        draw_svg(ex.rc_circuit())
    assert isinstance(err.value, BondGraphError)
    assert "dot" in str(err.value)


def test_flattening_a_component_cycle_is_a_drawing_error():
    a, b = BondGraph("a"), BondGraph("b")
    a.add(b, "x")
    b.add(a, "y")
    top = BondGraph("top")
    top.add(a, "z")
    with pytest.raises(DrawingError, match="cannot draw"):
        to_graphviz(top, flatten_components=True)
    assert "cannot flatten" in to_graphviz(top).source  # the top level is still drawable


# ---------------------------------------------------------------------------------------
# rendering (needs dot)
# ---------------------------------------------------------------------------------------
def svg_titles(svg: str, cls: str) -> list[str]:
    return re.findall(rf'<g id="\w+" class="{cls}">\s*<title>([^<]*)</title>', svg)


@needs_dot
@pytest.mark.parametrize("name", sorted(EXAMPLES))
@pytest.mark.parametrize("flat", [False, True], ids=["top", "flattened"])
def test_svg_has_every_element_and_one_edge_per_bond(name, flat):
    g = EXAMPLES[name]()
    svg = draw_svg(g, flatten_components=flat)
    assert svg.lstrip().startswith("<?xml") and "</svg>" in svg
    nodes = svg_titles(svg, "node")
    expected = list(flatten(g).elements) if flat else list(g.elements) + list(g.instances)
    assert sorted(nodes) == sorted(expected)
    assert len(svg_titles(svg, "edge")) == (len(flatten(g).bonds) if flat else len(g.bonds))
    for el in g.elements.values():
        if el.kind not in ("0", "1"):
            assert f"{el.kind}:{el.name}" in svg


@needs_dot
def test_svg_of_a_flattened_model_has_its_clusters():
    svg = draw_svg(rc_ladder(), flatten_components=True)
    clusters = svg_titles(svg, "cluster")
    assert sorted(clusters) == sorted(["cluster_L1", "cluster_L1.c1", "cluster_L1.c2",
                                       "cluster_L2", "cluster_L2.c1", "cluster_L2.c2"])


@needs_dot
def test_draw_svg_writes_the_file(tmp_path):
    path = tmp_path / "motor.svg"
    svg = draw_svg(ex.dc_motor(), path)
    assert path.read_text(encoding="utf-8") == svg
