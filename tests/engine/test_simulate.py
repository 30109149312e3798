"""Simulation: solvers, failure reporting, results, inputs and the energy audit."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex

ALL_METHODS = ["bdf", "adams", "rk45", "radau", "lsoda", "idas"]


def compiled(graph: fb.BondGraph) -> fb.CompiledModel:
    return fb.compile_model(fb.derive(graph))


def growing_rc() -> fb.BondGraph:
    """A capacitor on a negative resistance: ``q' = q``, ``q = exp(t)``."""
    g = fb.BondGraph("grow")
    g.add(fb.Zero("J"))
    g.add(fb.C("C", 1.0, initial=1.0))
    g.add(fb.R("R", law="-f", law_f="-e"))
    g.connect("J", "C")
    g.connect("J", "R")
    return g


def finite_escape() -> fb.BondGraph:
    """A capacitor with ``e = -q**3`` on a unit resistor: ``q' = q^3``, ``q = 1/sqrt(1-2t)``,
    which escapes to infinity at t = 0.5."""
    g = fb.BondGraph("escape")
    g.add(fb.Zero("J"))
    g.add(fb.C("C", 1.0, initial=1.0, law="-q**3"))
    g.add(fb.R("R", 1.0))
    g.connect("J", "C")
    g.connect("J", "R")
    return g


def rc_with_late_fast_forcing(t_on: float = 2.5) -> fb.BondGraph:
    """Series RC (tau = 1, q(0) = 1) under a 10 kHz source switched on at ``t_on``: a
    solver needs far more steps per output interval after ``t_on`` than before."""
    g = fb.BondGraph("late_forcing")
    g.add(fb.Se("E", f"if_else(t > {t_on}, sin(10000*t), 0)"))
    g.add(fb.One("s"))
    g.add(fb.R("R", 1.0))
    g.add(fb.C("C", 1.0, initial=1.0))
    g.connect("E", "s")
    g.connect("s", "R")
    g.connect("s", "C")
    return g


# ---------------------------------------------------------------------------------------
# solvers
# ---------------------------------------------------------------------------------------
def test_every_registered_solver_is_tested():
    assert set(fb.SOLVERS) == set(ALL_METHODS)


@pytest.mark.parametrize("method", ALL_METHODS)
def test_solvers_give_the_same_rc_answer(method):
    m = compiled(ex.rc_circuit())
    res = fb.simulate(m, (0, 5), n_out=51, method=method, rtol=1e-9, atol=1e-14)
    assert res.status == 0, res.message
    assert res.method == method
    np.testing.assert_allclose(res.t, np.linspace(0, 5, 51))
    exact = np.exp(-res.t)
    assert np.max(np.abs(res["v"] - exact) / exact) < 2e-6
    ref = fb.simulate(m, (0, 5), n_out=51, method="bdf", rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(res["v"], ref["v"], rtol=4e-6)


def test_unknown_method_raises_parameter_error_naming_it():
    m = compiled(ex.rc_circuit())
    with pytest.raises(fb.ParameterError, match="'euler'") as info:
        fb.simulate(m, (0, 1), method="euler")
    assert info.value.parameter == "method"
    assert "bdf" in str(info.value)  # the known ones are listed


@pytest.mark.parametrize("method", ALL_METHODS)
def test_diverging_model_stops_with_status_time_and_data(method):
    m = compiled(growing_rc())
    res = fb.simulate(m, (0, 100), n_out=101, method=method, max_abs=1e6, rtol=1e-8)
    assert res.status == 1
    assert not res.success
    # exp(t) passes 1e6 at t = 13.8: the last good output is t = 13, the first bad t = 14
    assert res.t_stop == pytest.approx(13.0)
    assert "t = 14" in res.message and "t = 13" in res.message
    assert "q_C" in res.message
    assert np.all(np.isfinite(res.y)) and np.all(np.abs(res.y) <= 1e6)
    assert res.y.shape == (1, res.t.size) and res.u.shape == (0, res.t.size)
    np.testing.assert_allclose(res.y[0], np.exp(res.t), rtol=1e-5)
    with pytest.raises(fb.SimulationError, match="diverged"):
        res.raise_for_status()


@pytest.mark.parametrize("method", ALL_METHODS)
def test_finite_escape_ends_with_status_time_and_finite_data(method):
    m = compiled(finite_escape())
    res = fb.simulate(m, (0, 1), n_out=101, method=method, max_steps=500)
    assert res.status != 0
    assert 0.4 <= res.t_stop <= 0.5
    assert f"t = {res.t_stop:.6g}" in res.message
    assert np.all(np.isfinite(res.y)) and res.y.shape == (1, res.t.size)
    ok = res.t <= 0.45
    np.testing.assert_allclose(res.y[0, ok], 1 / np.sqrt(1 - 2 * res.t[ok]), rtol=1e-3)


@pytest.mark.parametrize("method", ALL_METHODS)
def test_tiny_max_steps_fails_with_status_minus_one_time_and_data(method):
    m = compiled(rc_with_late_fast_forcing(2.5))
    res = fb.simulate(m, (0, 5), n_out=101, method=method, max_steps=50, rtol=1e-6,
                      atol=1e-9)
    assert res.status == -1, res.message
    assert res.message.startswith(method)
    assert 2.4 <= res.t_stop <= 2.55
    assert f"t = {res.t_stop:.6g}" in res.message
    assert np.all(np.isfinite(res.y)) and res.y.shape == (1, res.t.size)
    assert res.t[-1] == res.t_stop
    np.testing.assert_allclose(res["q_C"][res.t <= 2.5], np.exp(-res.t[res.t <= 2.5]),
                               rtol=1e-4)


@pytest.mark.parametrize("method", ALL_METHODS)
def test_enough_max_steps_lets_the_same_run_finish(method):
    m = compiled(rc_with_late_fast_forcing(2.5))
    res = fb.simulate(m, (0, 2.6), n_out=53, method=method, max_steps=100000)
    assert res.status == 0, res.message
    assert res.t_stop == pytest.approx(2.6)


def test_t_span_must_increase():
    m = compiled(ex.rc_circuit())
    with pytest.raises(fb.ParameterError, match="t_span"):
        fb.simulate(m, (1, 1))


# ---------------------------------------------------------------------------------------
# inputs and overrides
# ---------------------------------------------------------------------------------------
def driven_rl() -> fb.BondGraph:
    g = fb.BondGraph("driven_rl")
    g.add(fb.MSe("V"))
    g.add(fb.One("J"))
    g.add(fb.R("R", 2.0))
    g.add(fb.I("L", 0.5))
    g.connect("V", "J")
    g.connect("J", "R")
    g.connect("J", "L")
    g.output("i", "L.f")
    return g


def test_expression_and_callable_inputs_give_the_same_run():
    m = compiled(driven_rl())
    assert m.inputs == ["V"]
    a = fb.simulate(m, (0, 2), n_out=41, inputs={"V": "3*sin(2*t)"}, rtol=1e-10, atol=1e-12)
    b = fb.simulate(m, (0, 2), n_out=41, inputs={"V": lambda t: 3 * np.sin(2 * t)},
                    input_dt=1e-4, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a["V"], 3 * np.sin(2 * a.t), atol=1e-12)
    np.testing.assert_allclose(a["i"], b["i"], atol=1e-6)
    # i' = (V - R i)/L with V = 3 sin 2t: the exact forced response
    w, r, ln = 2.0, 2.0, 0.5
    tc = ln / r
    amp = 3 / math.hypot(r, w * ln)
    phi = math.atan2(w * ln, r)
    exact = amp * (np.sin(w * a.t - phi) + np.sin(phi) * np.exp(-a.t / tc))
    np.testing.assert_allclose(a["i"], exact, atol=1e-8)


def test_unknown_input_name_is_reported():
    m = compiled(driven_rl())
    with pytest.raises(fb.UnknownElementError, match="'W'"):
        fb.simulate(m, (0, 1), inputs={"W": 1.0})


def test_params_override_changes_the_time_constant():
    m = compiled(ex.rc_circuit())
    res = fb.simulate(m, (0, 1), n_out=11, params={"R": 500.0}, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(res["v"], np.exp(-res.t / 0.5), rtol=1e-6)
    assert m.param("R") == 1000.0  # the model itself is unchanged


def test_x0_mapping_overrides_the_initial_state():
    m = compiled(ex.rc_circuit())
    res = fb.simulate(m, (0, 1), n_out=11, x0={"q_C": 2e-3}, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(res["v"], 2 * np.exp(-res.t), rtol=1e-6)


# ---------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def motor_run() -> fb.SimulationResult:
    m = compiled(ex.dc_motor())
    return fb.simulate(m, (0, 0.1), n_out=21, rtol=1e-9, atol=1e-12)


def test_to_pandas_has_a_column_per_state_and_output(motor_run):
    df = motor_run.to_pandas()
    assert list(df.columns) == ["p_La", "p_J", "current", "speed"]
    assert df.index.name == "t"
    np.testing.assert_allclose(df.index.to_numpy(), motor_run.t)
    np.testing.assert_allclose(df["speed"].to_numpy(), motor_run["speed"])
    np.testing.assert_allclose(df["p_J"].to_numpy(), motor_run.y[1])
    assert df.attrs["status"] == 0 and df.attrs["method"] == "bdf"


def test_to_xarray_has_the_signals_and_the_status(motor_run):
    ds = motor_run.to_xarray()
    assert set(ds.data_vars) == {"p_La", "p_J", "current", "speed"}
    np.testing.assert_allclose(ds["t"].values, motor_run.t)
    np.testing.assert_allclose(ds["current"].values, motor_run["current"])
    assert ds.attrs["status"] == 0


def test_to_csv_round_trips_through_pandas(motor_run, tmp_path):
    path = tmp_path / "run.csv"
    motor_run.to_csv(str(path))
    first = path.read_text().splitlines()[0]
    assert first.startswith("#") and "status=0" in first
    back = pd.read_csv(path, comment="#", index_col="t")
    assert list(back.columns) == ["p_La", "p_J", "current", "speed"]
    np.testing.assert_allclose(back.index.to_numpy(), motor_run.t, rtol=1e-15)
    np.testing.assert_allclose(back.to_numpy(), motor_run.to_pandas().to_numpy(), rtol=1e-15)


def test_bond_signals_by_name(motor_run):
    m = motor_run.model
    assert m is not None and "b1" in m.system.bond_names
    e, f, p = motor_run["e:b1"], motor_run["f:b1"], motor_run["P:b1"]
    # b1 is V -> i: the supply voltage times the armature current
    np.testing.assert_allclose(e, 7.2)
    np.testing.assert_allclose(f, motor_run["current"], rtol=1e-12)
    np.testing.assert_allclose(p, 7.2 * motor_run["current"], rtol=1e-12)
    powers = motor_run.bond_power()
    assert set(powers) == set(m.system.bond_names)
    np.testing.assert_allclose(powers["b1"], p)


def test_unknown_signal_is_an_unknown_element_error(motor_run):
    with pytest.raises(fb.UnknownElementError, match="'P:nope'"):
        motor_run["P:nope"]


# ---------------------------------------------------------------------------------------
# energy audit
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("graph", [ex.dc_motor(), ex.dc_motor(load=0.002), ex.rlc_series()],
                         ids=["dc_motor", "dc_motor_loaded", "rlc"])
def test_energy_audit_supplied_equals_stored_plus_dissipated(graph):
    m = compiled(graph)
    audit = fb.energy_audit(m, (0, 2), n_out=201, rtol=1e-10, atol=1e-12)
    assert audit.status == 0, audit.message
    assert audit.supplied[-1] > 0 and audit.dissipated[-1] > 0
    assert np.all(np.diff(audit.dissipated) >= -1e-15)  # resistors only take energy
    assert audit.max_relative_residual < 1e-5


def test_energy_audit_rc_terms_match_the_analytic_values():
    r, c, v0 = 1000.0, 1e-3, 2.0
    m = compiled(ex.rc_circuit(r=r, c=c, v0=v0))
    audit = fb.energy_audit(m, (0, 10), n_out=101, rtol=1e-10, atol=1e-16)
    e0 = 0.5 * c * v0**2
    decay = np.exp(-2 * audit.t / (r * c))
    np.testing.assert_allclose(audit.supplied, 0.0, atol=1e-15)  # no source
    np.testing.assert_allclose(audit.stored, e0 * decay, rtol=1e-5, atol=1e-12)
    np.testing.assert_allclose(audit.dissipated, e0 * (1 - decay), rtol=1e-5, atol=1e-12)
    # t -> infinity: everything stored at first has been dissipated
    assert audit.dissipated[-1] == pytest.approx(e0, rel=1e-7)
    assert audit.max_relative_residual < 1e-5


def test_energy_audit_loaded_motor_supply_at_steady_state():
    v, r, k, b, load = 7.2, 5.1, 0.00813, 0.00068, 0.002
    m = compiled(ex.dc_motor(v=v, r=r, k=k, b=b, load=load))
    audit = fb.energy_audit(m, (0, 2), n_out=201, rtol=1e-10, atol=1e-12)
    den = k**2 + r * b
    w, i = (k * v - r * load) / den, (b * v + k * load) / den
    late = audit.t >= 0.5  # transients are over (time constants < 15 ms)
    t, sup, dis = audit.t[late], audit.supplied[late], audit.dissipated[late]
    # the sources' net power: the supply's V i less the load's torque times speed
    np.testing.assert_allclose(sup - sup[0], (v * i - load * w) * (t - t[0]), rtol=1e-6)
    np.testing.assert_allclose(dis - dis[0], (r * i**2 + b * w**2) * (t - t[0]), rtol=1e-6)


@pytest.mark.parametrize("graph", [ex.pendulum(theta0=1.0), ex.geared_inertias(),
                                   ex.resistive_loop(), ex.msd_chain(4)],
                         ids=["pendulum_mtf", "dependent_storage", "algebraic_loop", "msd4"])
def test_energy_audit_balances_through_mtf_dependent_storage_and_loops(graph):
    m = compiled(graph)
    audit = fb.energy_audit(m, (0, 3), n_out=151, rtol=1e-10, atol=1e-12)
    assert audit.status == 0, audit.message
    assert np.max(np.abs(audit.stored - audit.stored[0])) > 1e-3 * np.max(np.abs(audit.supplied))
    assert audit.max_relative_residual < 1e-5


def test_energy_audit_of_a_nonlinear_capacitor_integrates_its_power():
    # e = q^3 on a unit resistor: q' = -q^3, q = 1/sqrt(1 + 2t), energy q^4/4
    g = fb.BondGraph("cubic_cap")
    g.add(fb.Zero("J"))
    g.add(fb.C("C", 1.0, initial=1.0, law="q**3"))
    g.add(fb.R("R", 1.0))
    g.connect("J", "C")
    g.connect("J", "R")
    audit = fb.energy_audit(compiled(g), (0, 3), n_out=31, rtol=1e-10, atol=1e-12)
    q = 1 / np.sqrt(1 + 2 * audit.t)
    np.testing.assert_allclose(audit.dissipated, 0.25 - q**4 / 4, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(audit.stored - audit.stored[0], q**4 / 4 - 0.25, rtol=1e-6,
                               atol=1e-12)


def test_per_state_atol_gives_the_same_run():
    m = compiled(ex.dc_motor())
    a = fb.simulate(m, (0, 0.5), n_out=11, rtol=1e-10, atol=1e-13)
    b = fb.simulate(m, (0, 0.5), n_out=11, rtol=1e-10, atol=[1e-13, 1e-15])
    assert b.status == 0, b.message
    np.testing.assert_allclose(b.y, a.y, rtol=1e-7, atol=1e-12)
