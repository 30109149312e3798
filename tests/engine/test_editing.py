"""Model editing: disconnect, remove, swap, expose. An edit that would break the graph is
refused, changes nothing and says why; a good edit gives the physics of the edited graph."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex


def _shape(g: fb.BondGraph):
    """Everything an edit may change, as plain data (to prove nothing changed)."""
    return (sorted((k, v.kind, v.name, dict(v.params)) for k, v in g.elements.items()),
            sorted(g.instances), [(b.tail, b.head, b.name) for b in g.bonds],
            sorted(g._bond_names), dict(g.ports))


def rc_with_probe() -> fb.BondGraph:
    """0 -> R, C with outputs reading C.e (the example's) and C.q."""
    g = ex.rc_circuit(r=1000.0, c=1e-3, v0=1.0)
    g.output("charge", "C.q")
    return g


def driven_rc(e: float = 2.0, r: float = 1000.0, c: float = 1e-3) -> fb.BondGraph:
    """E -> 1 -> R, C: a source charging a capacitor through a resistor."""
    g = fb.BondGraph("driven_rc")
    g.add(fb.Se("E", e))
    g.add(fb.One("J"))
    g.add(fb.R("R", r))
    g.add(fb.C("C", c))
    g.chain("E", "J", "R")
    g.connect("J", "C")
    return g


def test_disconnect_by_name_and_by_endpoints_leaves_the_ports_free():
    g = ex.rc_circuit()
    first = g.bonds[0]
    bond = g.disconnect(first.name)
    assert bond is first and first not in g.bonds
    with pytest.raises(fb.ModelValidationError, match="not connected"):
        g.validate()
    g.connect(first.tail, first.head)  # the next default name is free again
    g.validate()
    tail, head = g.bonds[0].tail, g.bonds[0].head
    g.disconnect(head, tail)  # either direction
    assert [b.name for b in g.bonds] == ["b3"]


def test_disconnect_of_an_unknown_or_ambiguous_bond_changes_nothing():
    g = ex.rc_circuit()
    before = _shape(g)
    with pytest.raises(fb.UnknownElementError, match="no bond named 'nope'"):
        g.disconnect("nope")
    with pytest.raises(fb.UnknownElementError, match="no bond between 'C' and 'R'"):
        g.disconnect("C", "R")
    assert _shape(g) == before
    g2 = fb.BondGraph("twice")
    g2.add(fb.Zero("J"))
    g2.add(fb.Zero("K"))
    g2.connect("J", "K")
    g2.connect("K", "J")
    snap = _shape(g2)
    with pytest.raises(fb.ModelEditError, match="2 bonds join 'J' and 'K'") as info:
        g2.disconnect("J", "K")
    assert info.value.bonds == ("b1", "b2")
    assert _shape(g2) == snap


def test_remove_of_the_source_leaves_a_capacitor_discharging_through_the_resistor():
    # E -> 1 -> R, C ; without the source, C discharges through R, tau = R C = 1 s
    g = driven_rc()
    gone = g.remove("E")
    assert [b.tail for b in gone] == ["E"] and "E" not in g.elements
    g.validate()  # the 1-junction keeps R and C: a closed RC loop
    m = fb.compile_model(fb.derive(g))
    q0 = 1e-3
    res = fb.simulate(m, (0, 2.0), x0=[q0], rtol=1e-9, atol=1e-12)
    assert np.allclose(res.y[0], q0 * np.exp(-res.t / 1.0), rtol=1e-5, atol=1e-12)


def test_remove_of_an_element_an_expression_reads_is_refused_and_changes_nothing():
    g = rc_with_probe()
    cap = next(k for k, v in g.elements.items() if v.kind == "C")
    before = _shape(g)
    with pytest.raises(fb.ModelEditError, match=r"output charge names 'C.q'.*nothing was "
                                                r"changed") as info:
        g.remove(cap)
    assert cap in info.value.elements
    assert _shape(g) == before
    g.validate()


def test_remove_of_an_exposed_junction_is_refused():
    cell = fb.BondGraph("cell")
    cell.add(fb.Zero("s"))
    cell.add(fb.C("c", 1.0))
    cell.connect("s", "c")
    cell.expose("a", "s")
    before = _shape(cell)
    with pytest.raises(fb.ModelEditError, match="port.*a.*exposed on it"):
        cell.remove("s")
    assert _shape(cell) == before


def test_remove_of_an_instance_takes_the_bonds_to_its_ports():
    cell = fb.BondGraph("cell")
    cell.add(fb.Zero("s"))
    cell.add(fb.C("c", 1.0))
    cell.connect("s", "c")
    cell.expose("a", "s")
    top = fb.BondGraph("top")
    top.add(fb.Se("E", 1.0))
    top.add(fb.Zero("J"))
    top.add(fb.R("R", 2.0))
    top.add(cell, "k")
    top.chain("E", "J", "R")
    top.connect("J", "k.a")
    gone = top.remove("k")
    assert [b.head for b in gone] == ["k.a"] and "k" not in top.instances
    top.validate()


def test_swap_keeps_the_bonds_and_a_mass_becomes_a_spring():
    # Se -> 1 -> I, R; swapping the I for a C gives the RC step response
    g = fb.BondGraph("g")
    g.add(fb.Se("E", 2.0))
    g.add(fb.One("J"))
    g.add(fb.I("m", 1.0))
    g.add(fb.R("R", 0.5))
    g.chain("E", "J", "m")
    g.connect("J", "R")
    old = g.swap("m", fb.C("spring", 0.25))
    assert old.kind == "I" and g.elements["m"].kind == "C" and g.elements["m"].name == "m"
    g.validate()
    sysm = fb.derive(g)
    assert sysm.states == ["q_m"]
    res = fb.simulate(fb.compile_model(sysm), (0, 1.0), rtol=1e-9, atol=1e-12)
    tau = 0.5 * 0.25
    assert np.allclose(res.y[0], 2.0 * 0.25 * (1 - np.exp(-res.t / tau)), atol=1e-8)


def test_swap_that_cannot_take_the_bonds_is_refused_and_changes_nothing():
    g = ex.rc_circuit()
    j = next(k for k, v in g.elements.items() if v.kind == "0")
    before = _shape(g)
    new = fb.C("cap", 1.0)
    with pytest.raises(fb.ModelEditError, match=r"swapping .* for a C refused.*already has "
                                                r"bond") as info:
        g.swap(j, new)
    assert j in info.value.elements
    assert _shape(g) == before and new.name == "cap"
    t = fb.BondGraph("tf")
    t.add(fb.Se("E", 1.0))
    t.add(fb.TF("T", 2.0))
    t.add(fb.R("R", 1.0))
    t.connect("E", "T.1")
    t.connect("T.2", "R")
    before = _shape(t)
    with pytest.raises(fb.ModelEditError, match="no port '1'"):
        t.swap("T", fb.R("R2", 1.0))
    assert _shape(t) == before


def test_swap_for_an_element_lacking_an_attribute_read_is_refused():
    g = rc_with_probe()
    cap = next(k for k, v in g.elements.items() if v.kind == "C")
    before = _shape(g)
    with pytest.raises(fb.ModelEditError, match="names 'C.q', which a R element has not"):
        g.swap(cap, fb.R("r", 1.0))
    assert _shape(g) == before
    with pytest.raises(fb.UnknownElementError, match="no element"):
        g.swap("ghost", fb.R("r", 1.0))


def test_expose_of_an_existing_junction_and_refusals():
    g = fb.BondGraph("cell")
    g.add(fb.Zero("s"))
    g.add(fb.TF("T", 2.0))
    g.add(fb.C("c", 1.0))
    g.connect("s", "T.1")
    g.connect("T.2", "c")
    g.expose("a", "s")
    with pytest.raises(fb.ModelEditError, match="two-port T needs a port"):
        g.expose("b", "T")
    with pytest.raises(fb.ModelEditError, match="element c has no port 'x'"):
        g.expose("b", "c.x")
    assert g.ports == {"a": "s"}
    g.expose("later", "not_yet_added")  # as before: validate() checks it
    with pytest.raises(fb.ModelValidationError, match="not_yet_added"):
        g.validate()
    top = fb.BondGraph("top")
    top.add(copy.deepcopy(g), "k")
    with pytest.raises(fb.ModelEditError, match="has no port 'zz'"):
        top.expose("p", "k.zz")
