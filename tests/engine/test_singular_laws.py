"""Laws that are singular where the model starts: simplified where cheap (exp/log pairs,
powers), otherwise named before integrating (never a solver failure at t = 0)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import simplify


def species(law: str, q0: float, r_law_f: str | None = None, k: float = 2.0,
            feed: float | None = 1.0) -> fb.BondGraph:
    """A C with the given law on a 0-junction with an R (linear, or ``law_f``) and,
    optionally, a flow source feeding it."""
    g = fb.BondGraph("species")
    g.parameter("k", k)
    g.parameter("r", 0.5)
    g.add(fb.C("A", law=law, initial=q0))
    g.add(fb.Zero("J"))
    g.add(fb.R("out", 1.0) if r_law_f is None else fb.R("out", law_f=r_law_f))
    g.connect("J", "A")
    g.connect("J", "out")
    if feed is not None:
        g.add(fb.Sf("S", feed))
        g.connect("S", "J")
    return g


def test_log_law_at_zero_charge_is_named_before_integrating():
    # C with e = log(k q) at q = 0: e = -inf, the R draws f = e/R = -inf, q' = +inf
    m = fb.compile_model(fb.derive(species("log(k*q)", 0.0)))
    res = fb.simulate(m, (0, 1))
    assert res.status == -1 and not res.success
    assert res.t.tolist() == [0.0]
    msg = res.message
    assert "not finite at the initial state (t = 0)" in msg
    assert "x' of q_A = inf" in msg
    assert "d(q_A')/d(q_A) = -inf" in msg
    assert "produced by C A (law 'log(k*q)'): effort of bond b1 = -inf at q_A = 0" in msg
    assert "solver failed" not in msg
    # the same model from a regular state runs: q' = 1 - log(2 q), equilibrium q = e/2
    res = fb.simulate(m, (0, 30), x0=[1.0], rtol=1e-9, atol=1e-12)
    assert res.success
    assert res.y[0, -1] == pytest.approx(np.e / 2, rel=1e-6)


def test_law_with_an_infinite_slope_at_the_start_is_named():
    # e = sqrt(q) is finite at q = 0 but de/dq is not: the Jacobian entry is named
    m = fb.compile_model(fb.derive(species("sqrt(q)", 0.0)))
    res = fb.simulate(m, (0, 1))
    assert res.status == -1
    assert "Jacobian d(q_A')/d(q_A) = -inf" in res.message
    assert "x' of" not in res.message
    assert "C A (law 'sqrt(q)'): the slope of the effort of bond b1 at q_A = 0" \
        in res.message


def test_energy_audit_of_a_singular_start_reports_it_too():
    m = fb.compile_model(fb.derive(species("log(k*q)", 0.0)))
    audit = fb.energy_audit(m, (0, 1))
    assert audit.status == -1 and "not finite at the initial state" in audit.message


def test_chemostat_exp_of_log_is_simplified_and_decays_from_zero_regularly():
    # A species (e = log(k q)) drained by a reaction f = r exp(e): f = r k q, regular at
    # q = 0 once exp(log(k q)) = k q. Hand answer: q' = -r k q, q = q0 exp(-r k t)
    g = species("log(k*q)", 0.0, r_law_f="r*exp(e)", feed=None)
    sysm = fb.derive(g)
    assert "log" not in str(sysm.f) and "exp" not in str(sysm.f)
    m = fb.compile_model(sysm)
    res = fb.simulate(m, (0, 1))
    assert res.success and np.all(res.y[0] == 0.0)
    res = fb.simulate(m, (0, 2), x0=[0.8], rtol=1e-10, atol=1e-13)
    assert np.allclose(res.y[0], 0.8 * np.exp(-0.5 * 2.0 * res.t), rtol=1e-7)


def test_simplification_rules_on_their_own():
    x, y, k = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("k")
    assert str(simplify.exp(ca.log(k * x))) == "(k*x)"
    # stoichiometry: exp(2 log x + log k - log y + y) = exp(y) x^2 k / y
    e = simplify.exp(2 * ca.log(x) + ca.log(k) - ca.log(y) + y)
    f = ca.Function("f", [x, y, k], [e])
    assert float(f(1.5, 0.3, 2.0)) == pytest.approx(np.exp(0.3) * 1.5**2 * 2.0 / 0.3)
    assert "log" not in str(e)
    assert str(simplify.log(ca.exp(x))) == "x"
    assert str(simplify.power(ca.sqrt(x), 2)) == "x"
    assert str(simplify.sqrt(x * x)) == "fabs(x)"
    assert str(simplify.exp(x)) == "exp(x)"  # nothing to take out


def test_a_regular_start_is_checked_once_per_repeated_run():
    m = fb.compile_model(fb.derive(species("q/k", 1.0)))
    a = fb.simulate(m, (0, 1))
    b = fb.simulate(m, (0, 1))
    assert a.success and b.success and np.array_equal(a.y, b.y)
