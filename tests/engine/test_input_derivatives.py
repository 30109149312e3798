"""Storage driven by an input whose derivative is needed (a C across an effort input, an
I behind a flow input): reduced with der(NAME) as an input, opt-in, against hand answers."""

from __future__ import annotations

import numpy as np
import pytest
from engine_graphs import CAP, IND, RES, capacitor_across_a_voltage_input

import featherbond.bondgraph as fb


def test_capacitor_across_a_voltage_input_is_refused_unless_asked():
    with pytest.raises(fb.DerivativeCausalityError, match=r"C C is in derivative causality.*"
                                                          r"input \(V\).*der\(V\)") as info:
        fb.derive(capacitor_across_a_voltage_input())
    assert info.value.elements == ("C",)


def test_capacitor_current_is_c_dv_dt_for_a_sine_input():
    # hand answer: q_C = C V, i_C = C dV/dt = 2 C cos 2t, i_src = i_C + p_L / L
    sysm = fb.derive(capacitor_across_a_voltage_input(), input_derivatives=True)
    assert sysm.inputs == ["V", "der(V)"] and sysm.derivative_inputs == {"der(V)": "V"}
    assert sysm.kind == "ode" and "C is driven by input V" in sysm.kind_reason
    assert "C.capacitance der(V)" in sysm.latex()  # the SymPy backend reduces it too
    m = fb.compile_model(sysm)
    res = fb.simulate(m, (0, 3), inputs={"V": "sin(2*t)"}, rtol=1e-10, atol=1e-12)
    assert res.success
    assert np.allclose(res["der(V)"], 2 * np.cos(2 * res.t), atol=1e-14)
    assert np.allclose(res["q_c"], CAP * np.sin(2 * res.t), atol=1e-14)
    i_c = res["i_src"] - res["p_L"] / IND
    assert np.allclose(i_c, 2 * CAP * np.cos(2 * res.t), atol=1e-12)
    # the L-R branch sees V: p' = V - R p / L, against SciPy on the hand ODE
    from scipy.integrate import solve_ivp

    ref = solve_ivp(lambda t, p: np.sin(2 * t) - RES * p / IND, (0, 3), [0.0],
                    t_eval=res.t, rtol=1e-11, atol=1e-13)
    assert np.allclose(res["p_L"], ref.y[0], atol=1e-8)


def test_a_stated_derivative_and_a_constant_input():
    m = fb.compile_model(fb.derive(capacitor_across_a_voltage_input(),
                                   input_derivatives=True))
    # a callable u(t) with its derivative given by the user
    res = fb.simulate(m, (0, 1), inputs={"V": lambda t: 3 * t, "der(V)": 3.0})
    assert np.allclose(res["i_src"] - res["p_L"] / IND, 3 * CAP, atol=1e-9)
    res = fb.simulate(m, (0, 1), inputs={"V": 2.0})
    assert np.allclose(res["der(V)"], 0.0) and np.allclose(res["q_c"], 2 * CAP)


def test_derivative_of_a_feedback_input_is_refused_by_name():
    m = fb.compile_model(fb.derive(capacitor_across_a_voltage_input(),
                                   input_derivatives=True))
    with pytest.raises(fb.ParameterError, match=r"der\(V\): V reads the states"):
        fb.simulate(m, (0, 1), inputs={"V": "-p_L"})


def test_inertia_behind_a_flow_input_has_force_m_da_dt():
    # Sf input S -> 1 -> (m, R): the mass moves at S(t), its force is m dS/dt
    g = fb.BondGraph("driven")
    g.add(fb.MSf("S"))
    g.add(fb.One("J"))
    g.add(fb.I("m", 2.0))
    g.add(fb.R("R", 1.0))
    g.add(fb.C("k", 1.0))  # a spring in series, to have a state
    g.connect("S", "J")
    g.connect("J", "m")
    g.connect("J", "R")
    g.connect("J", "k")
    g.output("force", "S.e")
    m = fb.compile_model(fb.derive(g, input_derivatives=True))
    res = fb.simulate(m, (0, 2), inputs={"S": "t**2"}, rtol=1e-10, atol=1e-12)
    # e_src = m dv/dt + R v + q_k / C with v = t^2, q_k = t^3 / 3
    hand = 2.0 * 2 * res.t + res.t**2 + res.t**3 / 3
    assert np.allclose(res["q_k"], res.t**3 / 3, atol=1e-8)
    assert np.allclose(res["force"], hand, atol=1e-7)
