"""Sampled-data feedback (a digital controller with a zero-order hold) against the exact
discretization of the plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sl
from engine_graphs import K0, KD, KP, M, mass_on_spring

import featherbond.bondgraph as fb


@pytest.fixture(scope="module")
def plant() -> fb.CompiledModel:
    return fb.compile_model(fb.derive(mass_on_spring()))


def zoh_closed_loop(period: float, n: int) -> np.ndarray:
    """Position at the samples of the PD loop closed through a zero-order hold: the
    plant ``(q, p)`` with ``q' = p/M``, ``p' = -K0 q + F`` discretized exactly
    (``Phi = e^{A T}``, ``Gamma = int_0^T e^{A s} B ds``), ``F_k = -KP q_k - KD p_k/M``."""
    a = np.array([[0.0, 1.0 / M], [-K0, 0.0]])
    b = np.array([[0.0], [1.0]])
    big = sl.expm(np.block([[a, b], [np.zeros((1, 3))]]) * period)
    phi, gam = big[:2, :2], big[:2, 2:]
    k = np.array([[KP, KD / M]])
    x = np.array([1.0, 0.0])
    out = [x[0]]
    for _ in range(n):
        x = (phi - gam @ k) @ x
        out.append(x[0])
    return np.array(out)


def test_sampled_pd_matches_the_exact_zoh_discretization(plant):
    period = 0.05
    st = plant.system.states
    iq, ip = st.index("q_k"), st.index("p_m")
    law = fb.SampledFeedback(period, ("F",), lambda t, x, y: [-KP * x[iq] - KD * x[ip] / M])
    res = fb.simulate_sampled(plant, (0.0, 3.0), law, rtol=1e-11, atol=1e-13)
    assert res.success, res.message
    assert res.stats["samples"] == 60
    np.testing.assert_allclose(res.t, period * np.arange(61), atol=1e-12)
    np.testing.assert_allclose(res["x"], zoh_closed_loop(period, 60), atol=1e-8)
    # the applied force is the held value of each interval
    np.testing.assert_allclose(res["F"][:-1], -KP * res["x"][:-1] - KD * res["vel"][:-1],
                               atol=1e-9)


def test_slow_sampling_destabilizes_what_the_continuous_loop_damps(plant):
    """The continuous PD loop is damped; held for too long (T beyond the ZOH loop's
    stability limit) the same gains make it grow, as the discrete eigenvalues say."""
    period = 1.0
    a = np.array([[0.0, 1.0 / M], [-K0, 0.0]])
    b = np.array([[0.0], [1.0]])
    big = sl.expm(np.block([[a, b], [np.zeros((1, 3))]]) * period)
    rho = max(abs(np.linalg.eigvals(big[:2, :2] - big[:2, 2:] @ np.array([[KP, KD / M]]))))
    assert rho > 1.0
    st = plant.system.states
    iq, ip = st.index("q_k"), st.index("p_m")
    law = fb.SampledFeedback(period, ("F",), lambda t, x, y: [-KP * x[iq] - KD * x[ip] / M])
    res = fb.simulate_sampled(plant, (0.0, 10.0), law, rtol=1e-10, atol=1e-12)
    assert abs(res["x"][-1]) > 5.0 * abs(res["x"][0])


def test_law_reads_outputs_by_position(plant):
    ix = plant.system.outputs.index("x")
    iv = plant.system.outputs.index("vel")
    law = fb.SampledFeedback(0.01, ("F",), lambda t, x, y: [-KP * y[ix] - KD * y[iv]])
    res = fb.simulate_sampled(plant, (0.0, 6.0), law, rtol=1e-10, atol=1e-12)
    sigma = KD / (2 * M)
    omega = math.sqrt((K0 + KP) / M - sigma**2)
    exact = np.exp(-sigma * res.t) * (np.cos(omega * res.t) + sigma / omega * np.sin(omega * res.t))
    # a 100 Hz hold on a 0.3 Hz loop: close to the continuous loop
    assert np.max(np.abs(res["x"] - exact)) < 0.02


def test_other_inputs_breakpoints_split_the_sample_interval(plant):
    """A force step at t = 0.125 (inside a 0.1 s interval) is not stepped over."""
    law = fb.SampledFeedback(0.1, ("F",), lambda t, x, y: [0.0])
    g = mass_on_spring()
    g2 = fb.BondGraph("plant2")
    g2.add(g, name="a")
    g2.add(fb.MSe("push"))
    g2.add(fb.One("j"))
    g2.add(fb.I("m2", 1.0))
    g2.connect("push", "j")
    g2.connect("j", "m2")
    m2 = fb.compile_model(fb.derive(g2))
    law = fb.SampledFeedback(0.1, ("a.F",), lambda t, x, y: [0.0])
    res = fb.simulate_sampled(m2, (0.0, 0.5), law, inputs={"push": "if_else(t > 0.125, 1, 0)"},
                              rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    assert np.any(np.isclose(res.t, 0.125))
    ip = m2.system.states.index("p_m2")
    np.testing.assert_allclose(res.y[ip, -1], 0.5 - 0.125, atol=1e-8)


def test_a_law_that_raises_keeps_the_samples_computed(plant):
    def law(t, x, y):
        if t > 0.25:
            raise ValueError("sensor lost")
        return [0.0]

    res = fb.simulate_sampled(plant, (0.0, 1.0), fb.SampledFeedback(0.1, ("F",), law))
    assert res.status == -1
    assert "sensor lost" in res.message and "t = 0.3" in res.message
    assert res.t[-1] == pytest.approx(0.3)


def test_a_law_returning_nan_is_named(plant):
    res = fb.simulate_sampled(plant, (0.0, 1.0),
                              fb.SampledFeedback(0.1, ("F",), lambda t, x, y: [math.nan]))
    assert res.status == -1 and "finite" in res.message and "F" in res.message


def test_bad_feedback_is_refused_with_the_culprit(plant):
    with pytest.raises(fb.ParameterError, match="period"):
        fb.SampledFeedback(0.0, ("F",), lambda t, x, y: [0.0])
    with pytest.raises(fb.ParameterError, match="twice"):
        fb.SampledFeedback(0.1, ("F", "F"), lambda t, x, y: [0.0, 0.0])
    law = fb.SampledFeedback(0.1, ("nope",), lambda t, x, y: [0.0])
    with pytest.raises(fb.UnknownElementError, match="nope"):
        fb.simulate_sampled(plant, (0.0, 1.0), law)
    law = fb.SampledFeedback(0.1, ("F",), lambda t, x, y: [0.0])
    with pytest.raises(fb.ParameterError, match="also given"):
        fb.simulate_sampled(plant, (0.0, 1.0), law, inputs={"F": 1.0})


def test_initial_held_values_are_what_the_first_sample_reads(plant):
    seen = []

    def law(t, x, y):
        seen.append(y[plant.system.outputs.index("x")])
        return [3.0]

    fb.simulate_sampled(plant, (0.0, 0.2), fb.SampledFeedback(0.1, ("F",), law,
                                                              initial=(3.0,)))
    res = fb.simulate_sampled(plant, (0.0, 0.2), fb.SampledFeedback(0.1, ("F",), law,
                                                                    initial=(3.0,)))
    assert res.u[plant.system.inputs.index("F"), 0] == 3.0
    with pytest.raises(fb.ParameterError, match="initial"):
        fb.SampledFeedback(0.1, ("F",), law, initial=(1.0, 2.0))


def test_a_dae_model_is_refused_by_name():
    g = fb.BondGraph("loop")
    g.add(fb.MSe("F"))
    g.add(fb.One("j"))
    g.add(fb.I("m", 1.0))
    g.add(fb.R("r", law="f + f**3"))
    g.connect("F", "j")
    g.connect("j", "m")
    g.connect("j", "r")
    m = fb.compile_model(fb.derive(g, dae="always"))
    assert m.system.kind == "dae"
    law = fb.SampledFeedback(0.1, ("F",), lambda t, x, y: [0.0])
    with pytest.raises(fb.ParameterError, match="dae"):
        fb.simulate_sampled(m, (0.0, 1.0), law)
