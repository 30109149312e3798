"""Re-running a compiled model reuses its prepared equations and integrators: every run
still gets its own parameters, initial state and inputs (the answers prove it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex


def driven_rc() -> fb.CompiledModel:
    """Series RC, R = C = 1, source input V: ``v' = V - v``."""
    g = fb.BondGraph("rc")
    g.add(fb.MSe("V"))
    g.add(fb.One("s"))
    g.add(fb.R("R", 1.0))
    g.add(fb.C("C", 1.0))
    g.connect("V", "s")
    g.connect("s", "R")
    g.connect("s", "C")
    g.output("v", "C.e")
    return fb.compile_model(fb.derive(g))


def entries(model: fb.CompiledModel) -> int:
    return len(model.system.__dict__.get("_run_cache", {}))


def test_runs_with_new_parameters_reuse_the_integrator_and_get_their_own_answer():
    m = fb.compile_model(fb.derive(ex.rc_circuit()))
    t = np.linspace(0, 1, 11)
    for r in (1000.0, 500.0, 250.0):
        res = fb.simulate(m, (0, 1), t_eval=t, params={"R": r}, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(res["v"], np.exp(-t / (r * 1e-3)), rtol=1e-6)
    assert entries(m) == 1  # one structure: one prepared run, reused


def test_runs_with_new_initial_states_get_their_own_answer():
    m = fb.compile_model(fb.derive(ex.rc_circuit()))
    for v0 in (1.0, 2.0, -3.0):
        res = fb.simulate(m, (0, 1), n_out=5, x0={"q_C": 1e-3 * v0}, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(res["v"], v0 * np.exp(-res.t), rtol=1e-6)
    assert entries(m) == 1


def test_numeric_inputs_change_without_rebuilding():
    m = driven_rc()
    for volts in (1.0, 5.0, -2.0):
        res = fb.simulate(m, (0, 2), n_out=9, inputs={"V": volts}, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(res["v"], volts * (1 - np.exp(-res.t)), atol=1e-8)
        np.testing.assert_allclose(res["V"], volts)
    assert entries(m) == 1


def test_a_different_input_expression_is_a_different_run():
    m = driven_rc()
    a = fb.simulate(m, (0, 2), n_out=9, inputs={"V": "1.0"}, rtol=1e-10, atol=1e-12)
    b = fb.simulate(m, (0, 2), n_out=9, inputs={"V": "2*sin(t)"}, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a["v"], 1 - np.exp(-a.t), atol=1e-8)
    # v' = 2 sin t - v, v(0) = 0: v = sin t - cos t + e^-t
    np.testing.assert_allclose(b["v"], np.sin(b.t) - np.cos(b.t) + np.exp(-b.t), atol=1e-8)
    assert entries(m) == 2


def test_signal_inputs_with_other_gains_are_other_runs():
    m = driven_rc()
    for k in (1.0, 3.0):
        # V = -k v + 1: v' = 1 - (1 + k) v
        sig = fb.SignalInput(lambda s, k=k: 1.0 - k * s["v"], reads=("v",))
        res = fb.simulate(m, (0, 2), n_out=9, inputs={"V": sig}, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(res["v"], (1 - np.exp(-(1 + k) * res.t)) / (1 + k),
                                   atol=1e-8)


def test_the_same_build_function_reading_changed_state_is_not_stale():
    m = driven_rc()
    gain = {"k": 1.0}
    sig = fb.SignalInput(lambda s: 1.0 - gain["k"] * s["v"], reads=("v",))
    first = fb.simulate(m, (0, 2), n_out=5, inputs={"V": sig}, rtol=1e-10, atol=1e-12)
    gain["k"] = 4.0  # the same object now builds another law
    second = fb.simulate(m, (0, 2), n_out=5, inputs={"V": sig}, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(first["v"], (1 - np.exp(-2 * first.t)) / 2, atol=1e-8)
    np.testing.assert_allclose(second["v"], (1 - np.exp(-5 * second.t)) / 5, atol=1e-8)


def test_sampled_callables_with_other_data_are_other_runs():
    m = driven_rc()
    for amp in (1.0, 2.0):
        res = fb.simulate(m, (0, 2), n_out=5, inputs={"V": lambda t, a=amp: a + 0 * t},
                          rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(res["v"], amp * (1 - np.exp(-res.t)), atol=1e-7)


def test_a_new_grid_gets_its_own_integrator_with_the_right_answer():
    m = fb.compile_model(fb.derive(ex.rc_circuit()))
    for n in (3, 7, 3):
        res = fb.simulate(m, (0, 1), n_out=n, rtol=1e-10, atol=1e-14)
        assert res.t.size == n
        np.testing.assert_allclose(res["v"], np.exp(-res.t), rtol=1e-6)


def test_with_params_copies_share_the_prepared_run():
    m = fb.compile_model(fb.derive(ex.rc_circuit()))
    fb.simulate(m, (0, 1), n_out=3, rtol=1e-10, atol=1e-14)
    fast = m.with_params(R=100.0)
    res = fb.simulate(fast, (0, 1), n_out=3, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(res["v"], np.exp(-res.t / 0.1), rtol=1e-6)
    assert entries(m) == entries(fast) == 1


def test_a_failed_run_does_not_spoil_the_next():
    m = fb.compile_model(fb.derive(ex.rc_circuit()))
    bad = fb.simulate(m, (0, 1), n_out=3, max_steps=1)
    assert bad.status == -1
    good = fb.simulate(m, (0, 1), n_out=3, rtol=1e-10, atol=1e-14)
    assert good.success
    np.testing.assert_allclose(good["v"], np.exp(-good.t), rtol=1e-6)


@pytest.mark.parametrize("method", ["bdf", "adams", "rk45"])
def test_repeated_runs_agree_with_the_first(method):
    m = fb.compile_model(fb.derive(ex.msd_chain(8)))
    a = fb.simulate(m, (0, 5), n_out=21, method=method, rtol=1e-9, atol=1e-12)
    b = fb.simulate(m, (0, 5), n_out=21, method=method, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(a.y, b.y)
    assert math.isfinite(float(a.y.sum()))
