"""Multiport fields (IF, CF, RF): textbook checks against hand-built matrices."""

from __future__ import annotations

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph.errors import ConnectionError_, DerivativeCausalityError
from featherbond.bondgraph.io import dump_model, loads


def _two_mass_cfield(k1=2.0, k2=3.0, m1=1.0, m2=2.0, b=None) -> fb.BondGraph:
    """Two masses; springs ground-m1 (k1) and m1-m2 (k2) as one stiffness-matrix CF;
    optionally a damping-matrix RF in parallel."""
    g = fb.BondGraph("two_mass")
    for i, m in ((1, m1), (2, m2)):
        g.add(fb.One(f"v{i}"))
        g.add(fb.I(f"m{i}", m, initial=0.3 * i * m))
        g.connect(f"v{i}", f"m{i}")
    g.add(fb.CF("K", [[k1 + k2, -k2], [-k2, k2]]))
    g.connect("v1", "K.1")
    g.connect("v2", "K.2")
    if b is not None:
        g.add(fb.RF("B", b))
        g.connect("v1", "B.1")
        g.connect("v2", "B.2")
    return g


def test_two_mass_stiffness_field_natural_frequencies():
    k1, k2, m1, m2 = 2.0, 3.0, 1.0, 2.0
    m = fb.compile_model(fb.derive(_two_mass_cfield(k1, k2, m1, m2)))
    w = np.sort(np.abs(fb.linearize(m).poles().imag))[::2]
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    expected = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(np.diag([m1, m2]), K))))
    np.testing.assert_allclose(w, expected, rtol=1e-12)


def test_stiffness_field_equals_two_separate_springs():
    k1, k2 = 2.0, 3.0
    field = fb.compile_model(fb.derive(_two_mass_cfield(k1, k2)))
    g = fb.BondGraph("springs")
    for i, m in ((1, 1.0), (2, 2.0)):
        g.add(fb.One(f"v{i}"))
        g.add(fb.I(f"m{i}", m))
        g.connect(f"v{i}", f"m{i}")
    g.add(fb.C("s1", 1 / k1))
    g.add(fb.C("s2", 1 / k2))
    g.add(fb.One("rel"))
    g.add(fb.Zero("n2"))
    g.connect("v1", "s1")
    g.connect("n2", "v1")
    g.connect("v2", "n2")  # v_rel = v2 - v1 at 0-junction n2
    g.connect("n2", "rel")
    g.connect("rel", "s2")
    springs = fb.compile_model(fb.derive(g))
    rng = np.random.default_rng(1)
    for _ in range(5):
        p1, p2, x1, x2 = rng.normal(size=4)
        # field states: q_K.1 = x1, q_K.2 = x2; springs: q_s1 = x1, q_s2 = x2 - x1
        xf = np.zeros(4)
        for name, v in (("p_m1", p1), ("p_m2", p2), ("q_K.1", x1), ("q_K.2", x2)):
            xf[field.state_index(name)] = v
        xs = np.zeros(4)
        for name, v in (("p_m1", p1), ("p_m2", p2), ("q_s1", x1), ("q_s2", x2 - x1)):
            xs[springs.state_index(name)] = v
        ff, fs = field.rhs(xf), springs.rhs(xs)
        for name in ("p_m1", "p_m2"):
            assert ff[field.state_index(name)] == pytest.approx(fs[springs.state_index(name)],
                                                               rel=1e-12, abs=1e-12)


def test_inertia_field_mass_matrix_and_energy_conservation():
    """A mass matrix M coupled to a diagonal stiffness: frequencies from eig(M^-1 K) and
    energy p'M^-1 p/2 + q'Kq/2 conserved."""
    M = [[3.0, 1.0], [1.0, 2.0]]
    g = fb.BondGraph("mass_matrix")
    g.add(fb.IF("M", M))
    for i, k in ((1, 4.0), (2, 1.5)):
        g.add(fb.One(f"v{i}"))
        g.add(fb.C(f"k{i}", 1 / k, initial=0.1 * i))
        g.connect(f"v{i}", f"k{i}")
        g.connect(f"v{i}", f"M.{i}")
    s = fb.derive(g)
    assert [x for x in s.states if x.startswith("p_")] == ["p_M.1", "p_M.2"]
    m = fb.compile_model(s)
    K = np.diag([4.0, 1.5])
    expected = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(np.array(M), K)).real))
    w = np.sort(np.abs(fb.linearize(m).poles().imag))[::2]
    np.testing.assert_allclose(w, expected, rtol=1e-10)
    audit = fb.energy_audit(m, (0.0, 10.0), rtol=1e-10, atol=1e-12)
    assert audit.stored[0] > 0
    assert np.ptp(audit.stored) < 1e-7 * audit.stored[0]


def test_resistance_field_dissipation_balances_the_energy():
    B = [[0.4, -0.1], [-0.1, 0.3]]
    m = fb.compile_model(fb.derive(_two_mass_cfield(b=B)))
    audit = fb.energy_audit(m, (0.0, 20.0), rtol=1e-10, atol=1e-12)
    assert audit.dissipated[-1] > 0.5 * audit.stored[0]
    assert audit.max_relative_residual < 1e-6


def test_field_port_must_be_named_and_in_range():
    g = _two_mass_cfield()
    g.connect("v1", "K.3")
    with pytest.raises(ConnectionError_, match="ports 1..2"):
        fb.derive(g)


def test_inertia_field_in_derivative_causality_is_named():
    g = fb.BondGraph("bad")
    g.add(fb.Sf("drive", 1.0))
    g.add(fb.IF("M", [[1.0]]))
    g.connect("drive", "M.1")
    with pytest.raises(DerivativeCausalityError, match="M"):
        fb.derive(g)


def test_fields_round_trip_through_model_files():
    g = _two_mass_cfield(b=[[0.4, -0.1], [-0.1, 0.3]])
    text = dump_model(g)
    assert 'type = "CF"' in text and "m1_2" in text
    g2 = loads(text)
    assert dump_model(g2) == text
    a = fb.linearize(fb.compile_model(fb.derive(g))).A
    b = fb.linearize(fb.compile_model(fb.derive(g2))).A
    np.testing.assert_allclose(a, b)
