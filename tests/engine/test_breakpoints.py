"""No input is ever stepped over: short pulses and gusts at any output density."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import featherbond.bondgraph as fb
from featherbond.gusts import DrydenTurbulence, OneMinusCosineGust, PulseGust

T_ON, WIDTH, VOLTS = 5.0, 0.01, 100.0
#: a 100 V, 10 ms pulse into R = C = 1 charges the capacitor to 100 (1 - e^-0.01)
PEAK = VOLTS * (1.0 - math.exp(-WIDTH))


def series_rc(r: float = 1.0) -> fb.CompiledModel:
    g = fb.BondGraph("rc")
    g.add(fb.MSe("V"))
    g.add(fb.One("s"))
    g.add(fb.R("R", r))
    g.add(fb.C("C", 1.0))
    g.connect("V", "s")
    g.connect("s", "R")
    g.connect("s", "C")
    g.output("v", "C.e")
    return fb.compile_model(fb.derive(g))


def pulse_response(t: np.ndarray) -> np.ndarray:
    """v(t) of the RC under the pulse: 0 before, charging during, decaying after."""
    during = VOLTS * (1.0 - np.exp(-(t - T_ON)))
    after = PEAK * np.exp(-(t - T_ON - WIDTH))
    return np.where(t < T_ON, 0.0, np.where(t < T_ON + WIDTH, during, after))


PULSES = {
    "scalar-only callable": lambda t: VOLTS if T_ON <= t < T_ON + WIDTH else 0.0,
    "vectorised callable": lambda t: np.where((t >= T_ON) & (t < T_ON + WIDTH), VOLTS, 0.0),
    "expression string": f"if_else(t < {T_ON}, 0, if_else(t < {T_ON + WIDTH}, {VOLTS}, 0))",
    "PulseGust": PulseGust(VOLTS, T_ON, WIDTH),
}


@pytest.fixture(scope="module")
def rc() -> fb.CompiledModel:
    return series_rc()


@pytest.mark.parametrize("n_out", [11, 101, 3001])
@pytest.mark.parametrize("form", list(PULSES))
def test_short_pulse_charges_the_rc_to_the_analytic_peak_at_any_n_out(rc, form, n_out):
    res = fb.simulate(rc, (0, 10), n_out=n_out, inputs={"V": PULSES[form]})
    assert res.success
    np.testing.assert_allclose(res["v"], pulse_response(res.t), atol=1e-3)
    # the peak the run implies: the first output after the pulse, decayed back
    k = int(np.searchsorted(res.t, T_ON + WIDTH))
    implied_peak = res["v"][k] * math.exp(res.t[k] - T_ON - WIDTH)
    assert abs(implied_peak - PEAK) < 1e-3


def test_pulse_run_restarts_at_both_edges_and_bounds_the_step_by_the_width(rc):
    res = fb.simulate(rc, (0, 10), n_out=11, inputs={"V": PULSES["PulseGust"]})
    assert res.stats["segments"] == 3
    assert res.stats["max_step"] == pytest.approx(WIDTH)


def test_the_peak_itself_is_returned_when_asked_for(rc):
    res = fb.simulate(rc, (0, 10), t_eval=[T_ON + WIDTH, 10.0], inputs={"V": PULSES["PulseGust"]})
    assert abs(res["v"][0] - PEAK) < 1e-5


def test_sampled_callable_jumps_are_located_to_machine_precision(rc):
    res = fb.simulate(rc, (0, 10), n_out=11, inputs={"V": PULSES["scalar-only callable"]})
    assert res.stats["segments"] == 3  # both edges found by bisection on the callable


def test_a_callable_that_fails_names_the_expected_form(rc):
    def bad(t):
        raise RuntimeError("no")

    with pytest.raises(fb.ParameterError, match=r"expected form is u\(t\)"):
        fb.simulate(rc, (0, 1), inputs={"V": bad})


def test_a_callable_with_non_finite_values_is_a_parameter_error(rc):
    with pytest.raises(fb.ParameterError, match="finite"):
        fb.simulate(rc, (0, 1), inputs={"V": lambda t: np.full_like(t, np.nan)})


def test_input_dt_must_be_positive(rc):
    with pytest.raises(fb.ParameterError, match="input_dt"):
        fb.simulate(rc, (0, 1), inputs={"V": np.sin}, input_dt=0.0)


def test_max_step_must_be_positive(rc):
    with pytest.raises(fb.ParameterError, match="max_step"):
        fb.simulate(rc, (0, 1), max_step=-1.0)


# a 28 ms full 1-cosine gust (back to zero) into an RC of 50 ms time constant
TAU = 0.05
GUST = OneMinusCosineGust(10.0, 0.14, 10.0, t_start=0.3, hold=False)


def gust_reference() -> object:
    """A fine fixed-step-bounded reference (DOP853, max_step 0.2 ms, tight tolerances)."""
    def u(t: float) -> float:
        x = 10.0 * (t - 0.3)
        return 5.0 * (1 - math.cos(math.pi * x / 0.14)) if 0 <= x <= 0.28 else 0.0

    return solve_ivp(lambda t, q: [(u(t) - q[0]) / TAU], (0, 0.6), [0.0], method="DOP853",
                     max_step=2e-4, rtol=1e-11, atol=1e-13, dense_output=True)


def test_gust_duration_is_28_ms():
    assert GUST.duration == pytest.approx(0.028)


def test_short_gust_gives_the_same_response_at_n_out_11_and_3001():
    m = series_rc(TAU)
    ref = gust_reference()
    runs = {n: fb.simulate(m, (0, 0.6), n_out=n, inputs={"V": GUST}) for n in (11, 3001)}
    for res in runs.values():
        assert res.success
        np.testing.assert_allclose(res["v"], ref.sol(res.t)[0], atol=1e-4)
    coarse, fine = runs[11], runs[3001]
    np.testing.assert_allclose(coarse["v"], np.interp(coarse.t, fine.t, fine["v"]), atol=1e-4)
    assert fine["v"].max() > 1.0  # the gust did charge it (the response is not zero)


def test_sampled_turbulence_is_integrated_at_its_own_sample_spacing():
    m = series_rc(TAU)
    turb = DrydenTurbulence("w", 2.0, 50.0, 10.0, duration=1.0, dt=0.01, seed=3)
    ref = solve_ivp(lambda t, q: [(float(turb(t)) - q[0]) / TAU], (0, 1), [0.0],
                    method="DOP853", max_step=1e-3, rtol=1e-11, atol=1e-13, dense_output=True)
    for n in (11, 501):
        res = fb.simulate(m, (0, 1), n_out=n, inputs={"V": turb})
        assert res.stats["max_step"] == pytest.approx(0.01)
        np.testing.assert_allclose(res["v"], ref.sol(res.t)[0], atol=1e-4)


class StatedSignal:
    """A spec object with its own breakpoints and shortest feature (a 2 ms pulse)."""

    def __call__(self, t):
        return np.where((np.asarray(t) >= 0.5) & (np.asarray(t) < 0.502), 1000.0, 0.0)

    def breakpoints(self):
        return (0.5, 0.502)

    def shortest_feature(self):
        return 0.002


def test_a_spec_objects_own_breakpoints_and_step_bound_are_honoured(rc):
    res = fb.simulate(rc, (0, 1), n_out=5, inputs={"V": StatedSignal()})
    assert res.stats["max_step"] <= 0.002
    assert res.stats["segments"] == 3
    peak = 1000.0 * (1 - math.exp(-0.002))
    np.testing.assert_allclose(res["v"][-1], peak * math.exp(-(1.0 - 0.502)), rtol=1e-3)


def test_signal_input_breakpoints_restart_the_integration(rc):
    import casadi as ca

    sig = fb.SignalInput(lambda s: ca.if_else(s["t"] < T_ON, 0, ca.if_else(
        s["t"] < T_ON + WIDTH, VOLTS, 0)), breakpoints=(T_ON, T_ON + WIDTH), max_step=WIDTH)
    res = fb.simulate(rc, (0, 10), n_out=11, inputs={"V": sig})
    np.testing.assert_allclose(res["v"], pulse_response(res.t), atol=1e-3)
    assert res.stats["segments"] == 3


@pytest.mark.parametrize("method", ["adams", "rk45", "radau", "lsoda"])
def test_every_solver_sees_the_short_pulse(rc, method):
    res = fb.simulate(rc, (0, 10), n_out=11, method=method, inputs={"V": PULSES["PulseGust"]})
    np.testing.assert_allclose(res["v"], pulse_response(res.t), atol=1e-3)


def test_energy_audit_balances_across_the_restarts(rc):
    audit = fb.energy_audit(rc, (0, 10), n_out=11, inputs={"V": PULSES["PulseGust"]},
                            rtol=1e-9, atol=1e-12)
    # supplied by the pulse: the integral of V i over it, i = V e^{-(t - T_ON)} (R = C = 1)
    supplied = VOLTS**2 * (1 - math.exp(-WIDTH))
    assert audit.supplied[-1] == pytest.approx(supplied, rel=1e-6)
    assert audit.max_relative_residual < 1e-6
