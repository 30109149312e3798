"""Nonlinear storage in derivative causality, reduced through its inverse law (SymPy):
a chemical species held by a chemostat, against hand answers."""

from __future__ import annotations

import numpy as np
import pytest
from engine_graphs import CB, R_, A, K, chemostat

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex
from featherbond.bondgraph.derivation.inverse import invert_law


def test_species_held_by_a_chemostat_follows_the_inverse_law():
    # hand answer: q_A = exp(mu)/k, f_A = dq_A/dt = a exp(a t)/k; B fills through r
    sysm = fb.derive(chemostat())
    assert sysm.causality.derivative == ["A"] and sysm.states == ["q_B"]
    assert sysm.kind == "ode" and "A (nonlinear, derivative causality)" in sysm.kind_reason
    m = fb.compile_model(sysm)
    res = fb.simulate(m, (0, 2), rtol=1e-10, atol=1e-12)
    assert res.success
    t = res.t
    assert np.allclose(res["qA"], np.exp(A * t) / K, rtol=1e-14)
    assert np.allclose(res["fA"], A * np.exp(A * t) / K, rtol=1e-14)
    # B: q' = (a t - q/CB)/r, q(0) = 0  =>  q = a CB (t - tau (1 - exp(-t/tau))), tau = r CB
    tau = R_ * CB
    assert np.allclose(res["q_B"], A * CB * (t - tau * (1 - np.exp(-t / tau))), atol=1e-8)
    # the source feeds both: f_source = f_A + f_r
    f_r = (A * t - res["q_B"] / CB) / R_
    assert np.allclose(res["f_source"], res["fA"] + f_r, atol=1e-12)


def test_law_form_of_a_linear_dependent_inertia_matches_the_parameter_form():
    plain = fb.compile_model(fb.derive(ex.geared_inertias()))
    g = ex.geared_inertias()
    g.elements["J2"].law = "p/0.05"  # the same inertia as a law: inverse p = 0.05 f
    lawful = fb.compile_model(fb.derive(g))
    for x in ([0.0], [0.3], [-1.7]):
        assert np.allclose(lawful.rhs(x), plain.rhs(x), rtol=1e-14)
        assert np.allclose(lawful.output(x), plain.output(x), rtol=1e-14)


def test_law_without_a_unique_inverse_is_refused_by_name_without_the_dae_path():
    g = ex.geared_inertias()
    g.elements["J2"].law = "p**2"  # two inverses
    with pytest.raises(fb.DerivativeCausalityError, match=r"I J2 .*nonlinear law 'p\*\*2' "
                                                          r"that SymPy cannot invert"):
        fb.derive(g, dae="never")
    assert fb.derive(g).kind == "dae"  # the default keeps it as a DAE (tests/engine/test_dae.py)


def test_inverse_laws_found_and_refused():
    assert invert_law("log(k*q)", "q") == "exp(co_in)/k"
    assert invert_law("q/c + q0", "q") is not None
    assert invert_law("q**2", "q") is None
    assert invert_law("k*sinh(q)", "q") is None  # asinh is not in the language
