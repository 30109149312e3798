"""Storage defined by its energy (CH: H(q), IH: H(p)): port variables by differentiating
H, checked against hand-derived laws; the energy audit uses H itself."""

from __future__ import annotations

import numpy as np
import pytest

import featherbond.bondgraph as fb

K, A, M = 4.0, 2.0, 1.5


def oscillator(spring: fb.Element, mass: fb.Element, damping: float | None = None
               ) -> fb.BondGraph:
    """A mass and a spring on one 1-junction (with a damper if ``damping``)."""
    g = fb.BondGraph("osc")
    g.add(fb.One("J"))
    g.add(mass)
    g.add(spring)
    g.connect("J", mass.name)
    g.connect("J", spring.name)
    if damping is not None:
        g.add(fb.R("b", damping))
        g.connect("J", "b")
    return g


def test_hardening_spring_from_its_energy_matches_the_hand_law():
    # H = k q^2/2 + a q^4/4  =>  e = dH/dq = k q + a q^3 (the C's hand law)
    from_h = oscillator(fb.CH("s", "k*q**2/2 + a*q**4/4", k=K, a=A, initial=0.7),
                        fb.IH("m", "p**2/(2*mass)", mass=M), damping=0.3)
    by_hand = oscillator(fb.C("s", law=f"{K}*q + {A}*q**3", initial=0.7),
                         fb.I("m", M), damping=0.3)
    sh, sc = fb.derive(from_h), fb.derive(by_hand)
    assert sh.states == ["p_m.1", "q_s.1"] and sc.states == ["p_m", "q_s"]
    mh, mc = fb.compile_model(sh), fb.compile_model(sc)
    for x in ([0.3, -1.2], [-2.0, 0.4], [0.0, 0.0]):
        assert np.allclose(mh.rhs(x), mc.rhs(x), rtol=1e-14, atol=0)
    rh = fb.simulate(mh, (0, 5), rtol=1e-10, atol=1e-12)
    rc = fb.simulate(mc, (0, 5), rtol=1e-10, atol=1e-12)
    assert np.allclose(rh.y, rc.y, atol=1e-8)


def test_coupled_two_port_storage_against_hand_relations():
    # H = q1^2/(2 c1) + q2^2/(2 c2) + q1 q2 / cm:
    # e1 = q1/c1 + q2/cm, e2 = q2/c2 + q1/cm; each port drained by a resistor
    c1, c2, cm, r1, r2 = 0.5, 2.0, 4.0, 3.0, 0.7
    g = fb.BondGraph("pair")
    g.add(fb.CH("s", "q1**2/(2*c1) + q2**2/(2*c2) + q1*q2/cm", ports=2, c1=c1, c2=c2,
                cm=cm, initial=[1.0, -0.5]))
    g.add(fb.R("R1", r1))
    g.add(fb.R("R2", r2))
    g.connect("s.1", "R1")  # out of the storage: its flow enters with sign -1
    g.connect("s.2", "R2")
    g.output("e1", "s.e1")
    g.output("e2", "s.e2")
    m = fb.compile_model(fb.derive(g))
    assert m.states == ["q_s.1", "q_s.2"]
    assert m.x0.tolist() == [1.0, -0.5]
    for q1, q2 in ((1.0, -0.5), (-0.3, 2.2)):
        e1, e2 = q1 / c1 + q2 / cm, q2 / c2 + q1 / cm
        assert np.allclose(m.output([q1, q2]), [e1, e2], rtol=1e-14)
        assert np.allclose(m.rhs([q1, q2]), [-e1 / r1, -e2 / r2], rtol=1e-14)
    # linear, so the linearization is the hand matrix
    lin = fb.linearize(m)
    stiffness = np.array([[1 / c1, 1 / cm], [1 / cm, 1 / c2]])
    assert np.allclose(lin.A, -np.diag([1 / r1, 1 / r2]) @ stiffness, rtol=1e-12)


def test_lossless_oscillator_from_energies_conserves_h():
    g = oscillator(fb.CH("s", "k*q**2/2 + a*q**4/4", k=K, a=A, initial=0.9),
                   fb.IH("m", "p**2/(2*mass)", mass=M, initial=0.2))
    m = fb.compile_model(fb.derive(g))
    h0 = K * 0.9**2 / 2 + A * 0.9**4 / 4 + 0.2**2 / (2 * M)
    audit = fb.energy_audit(m, (0, 20), rtol=1e-11, atol=1e-13)
    assert audit.status == 0
    assert audit.stored[0] == pytest.approx(h0, rel=1e-14)  # H itself, not a quadrature
    assert np.max(np.abs(audit.stored - h0)) < 1e-7 * h0
    assert np.all(audit.supplied == 0) and np.all(audit.dissipated == 0)


def test_damped_energy_storage_balances_the_audit():
    g = oscillator(fb.CH("s", "k*q**2/2 + a*q**4/4", k=K, a=A, initial=0.9),
                   fb.IH("m", "p**2/(2*mass)", mass=M), damping=0.4)
    audit = fb.energy_audit(fb.compile_model(fb.derive(g)), (0, 10), rtol=1e-10,
                            atol=1e-12)
    assert audit.dissipated[-1] > 0.5 * audit.stored[0]
    assert audit.max_relative_residual < 1e-6


def test_energy_storage_in_derivative_causality_is_refused_by_name():
    g = fb.BondGraph("held")
    g.add(fb.Se("E", 1.0))
    g.add(fb.Zero("J"))
    g.add(fb.CH("s", "q**2/2"))
    g.add(fb.R("R", 1.0))
    g.connect("E", "J")
    g.connect("J", "s")
    g.connect("J", "R")
    with pytest.raises(fb.DerivativeCausalityError, match="CH s") as info:
        fb.derive(g)
    assert "s" in info.value.elements


def test_bad_energy_storage_arguments_are_named():
    with pytest.raises(fb.ParameterError, match="needs energy"):
        fb.CH("s", "")
    with pytest.raises(fb.ParameterError, match="initial must be 2"):
        fb.CH("s", "q1*q2", ports=2, initial=[1.0, 2.0, 3.0])
    with pytest.raises(fb.ParameterError, match="q1 are its states"):
        fb.CH("s", "q1**2", q1=2.0)
    with pytest.raises(fb.ExpressionError):
        fb.IH("m", "p**")
    g = oscillator(fb.CH("s", "q**2/2"), fb.I("m", 1.0))
    with pytest.raises(fb.ModelFileError, match=r"do not hold storage defined by its energy"):
        fb.dump_model(g)
