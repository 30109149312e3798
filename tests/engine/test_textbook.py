"""Textbook bond graphs (featherbond.bondgraph.examples) against their analytic laws."""

from __future__ import annotations

import math

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex


def compiled(graph: fb.BondGraph) -> fb.CompiledModel:
    return fb.compile_model(fb.derive(graph))


def zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times where ``y`` changes sign, linearly interpolated between samples."""
    k = np.nonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)[0]
    return t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])


# ---------------------------------------------------------------------------------------
# RC
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("r, c, v0", [(1000.0, 1e-3, 1.0), (10.0, 0.05, 3.0)])
def test_rc_decay_follows_exp_minus_t_over_rc(r, c, v0):
    m = compiled(ex.rc_circuit(r=r, c=c, v0=v0))
    tau = r * c
    # the state is the charge q = C v: atol scaled to its size (C v0 1e-10)
    res = fb.simulate(m, (0, 5 * tau), n_out=101, method="bdf", rtol=1e-8, atol=c * v0 * 1e-10)
    assert res.status == 0, res.message
    exact = v0 * np.exp(-res.t / tau)
    assert np.max(np.abs(res["v"] - exact) / exact) < 1e-5
    assert res["q_C"][0] == pytest.approx(c * v0)


# ---------------------------------------------------------------------------------------
# series RLC
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("r, l_, c", [(2.0, 0.5, 0.02), (10.0, 0.1, 1e-3), (50.0, 0.5, 0.02)])
def test_rlc_poles_give_natural_frequency_and_damping(r, l_, c):
    lin = fb.linearize(compiled(ex.rlc_series(r=r, l_=l_, c=c)))
    lam = lin.poles()
    assert lam.shape == (2,)
    wn = math.sqrt(float(np.real(np.prod(lam))))
    zeta = -float(np.real(np.sum(lam))) / (2 * wn)
    assert wn == pytest.approx(1 / math.sqrt(l_ * c), rel=1e-10)
    assert zeta == pytest.approx(r / 2 * math.sqrt(c / l_), rel=1e-10)


def test_rlc_step_response_overshoots_and_settles_at_the_source_voltage():
    r, l_, c, v = 2.0, 0.5, 0.02, 1.5
    m = compiled(ex.rlc_series(r=r, l_=l_, c=c, v=v))
    res = fb.simulate(m, (0, 12), n_out=4001, rtol=1e-10, atol=1e-12)
    assert res.status == 0, res.message
    zeta = r / 2 * math.sqrt(c / l_)
    assert res["vc"][-1] == pytest.approx(v, rel=1e-7)
    assert abs(res["i"][-1]) < 1e-7
    peak = v * (1 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)))
    assert np.max(res["vc"]) == pytest.approx(peak, rel=1e-4)


# ---------------------------------------------------------------------------------------
# DC motor
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("load", [0.0, 0.005, -0.003])
def test_dc_motor_steady_state_speed_and_current(load):
    v, r, k, b = 7.2, 5.1, 0.00813, 0.00068
    m = compiled(ex.dc_motor(v=v, r=r, k=k, b=b, load=load))
    res = fb.simulate(m, (0, 2), n_out=201, method="bdf", rtol=1e-10, atol=1e-12)
    assert res.status == 0, res.message
    den = k**2 + r * b
    assert res["speed"][-1] == pytest.approx((k * v - r * load) / den, rel=1e-7)
    assert res["current"][-1] == pytest.approx((b * v + k * load) / den, rel=1e-7)


def test_dc_motor_load_torque_slows_the_rotor():
    free = fb.simulate(compiled(ex.dc_motor()), (0, 2), rtol=1e-8)
    loaded = fb.simulate(compiled(ex.dc_motor(load=0.005)), (0, 2), rtol=1e-8)
    assert loaded["speed"][-1] < free["speed"][-1]
    assert loaded["current"][-1] > free["current"][-1]


# ---------------------------------------------------------------------------------------
# chain of mass-spring-dampers
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 4, 16, 64])
def test_msd_chain_matrix_equals_the_hand_built_one(n):
    mass, k, b = 2.0, 3.0, 0.25
    m = compiled(ex.msd_chain(n, m=mass, k=k, b=b))
    assert m.n_states == 2 * n
    order = [f"p_m{i}" for i in range(1, n + 1)] + [f"q_k{i}" for i in range(1, n + 1)]
    assert sorted(m.states) == sorted(order)
    idx = [m.state_index(s) for s in order]
    a = fb.linearize(m).A[np.ix_(idx, idx)]
    hand = ex.msd_chain_matrix(n, m=mass, k=k, b=b)
    np.testing.assert_allclose(a, hand, rtol=1e-12, atol=1e-12)
    # eigenvalues of the derived (unordered) A against the hand-built matrix's
    lam = np.linalg.eigvals(fb.linearize(m).A)
    ref = np.linalg.eigvals(hand)
    dist = np.abs(lam[:, None] - ref[None, :])
    scale = max(1.0, float(np.max(np.abs(ref))))
    assert np.max(dist.min(axis=1)) < 1e-8 * scale
    assert np.max(dist.min(axis=0)) < 1e-8 * scale
    assert np.all(lam.real < 0)  # every mode damped


def test_msd_chain_steady_state_stretches_only_the_first_spring():
    n, k, force = 3, 4.0, 2.0
    m = compiled(ex.msd_chain(n, k=k, b=2.0, force=force))
    res = fb.simulate(m, (0, 200), n_out=11, rtol=1e-10, atol=1e-12)
    assert res.status == 0, res.message
    # the force pushes mass 1; springs 2..n carry nothing at rest, spring 1 holds F
    assert res["q_k1"][-1] == pytest.approx(force / k, rel=1e-6)
    for i in range(2, n + 1):
        assert abs(res[f"q_k{i}"][-1]) < 1e-6


# ---------------------------------------------------------------------------------------
# pendulum through an MTF
# ---------------------------------------------------------------------------------------
def pendulum_energy(m: fb.CompiledModel, p: np.ndarray, theta: np.ndarray) -> np.ndarray:
    ln, mass, g = m.param("l"), m.param("m"), m.param("g")
    return p**2 / (2 * mass * ln**2) + mass * g * ln * (1 - np.cos(theta))


def test_pendulum_conserves_energy_at_large_amplitude():
    m = compiled(ex.pendulum(length=0.8, mass=1.3, theta0=1.2))
    res = fb.simulate(m, (0, 10), n_out=1001, rtol=1e-10, atol=1e-12)
    assert res.status == 0, res.message
    e = pendulum_energy(m, res["p_J"], res["x_theta"])
    assert e[0] == pytest.approx(1.3 * 9.81 * 0.8 * (1 - math.cos(1.2)))
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-6
    assert np.min(res["angle"]) < -1.1  # it really swings to the other side


def test_pendulum_small_angle_period_is_2_pi_sqrt_l_over_g():
    length, g = 0.5, 9.81
    m = compiled(ex.pendulum(length=length, gravity=g, theta0=0.01))
    t0 = 2 * math.pi * math.sqrt(length / g)
    res = fb.simulate(m, (0, 10 * t0), n_out=8001, rtol=1e-10, atol=1e-12)
    assert res.status == 0, res.message
    tc = zero_crossings(res.t, res["x_theta"])
    assert tc.size >= 19
    periods = 2 * np.diff(tc)
    assert np.mean(periods) == pytest.approx(t0, rel=1e-4)
    assert np.ptp(periods) < 1e-4 * t0


def test_pendulum_large_amplitude_period_is_longer():
    length, g, theta0 = 1.0, 9.81, 1.0
    m = compiled(ex.pendulum(length=length, gravity=g, theta0=theta0))
    t0 = 2 * math.pi * math.sqrt(length / g)
    res = fb.simulate(m, (0, 6 * t0), n_out=6001, rtol=1e-10, atol=1e-12)
    periods = 2 * np.diff(zero_crossings(res.t, res["x_theta"]))
    # series of the exact period: T0 (1 + theta0^2/16 + 11 theta0^4/3072 + ...)
    series = t0 * (1 + theta0**2 / 16 + 11 * theta0**4 / 3072 + 173 * theta0**6 / 737280)
    assert np.mean(periods) == pytest.approx(series, rel=2e-4)


# ---------------------------------------------------------------------------------------
# torque-free rigid body
# ---------------------------------------------------------------------------------------
def rigid_body_inertias(m: fb.CompiledModel) -> np.ndarray:
    return np.array([m.param(f"J{a}.inertance") for a in "xyz"])


def test_rigid_body_conserves_kinetic_energy_and_angular_momentum():
    # spin mostly about the intermediate axis (z): it tumbles, every component varies
    m = compiled(ex.rigid_body(jx=0.002, jy=0.004, jz=0.003, w0=(0.05, 0.05, 3.0)))
    res = fb.simulate(m, (0, 30), n_out=3001, rtol=1e-10, atol=1e-14)
    assert res.status == 0, res.message
    j = rigid_body_inertias(m)
    lv = np.vstack([res[f"p_J{a}"] for a in "xyz"])
    energy = np.sum(lv**2 / (2 * j[:, None]), axis=0)
    norm = np.linalg.norm(lv, axis=0)
    assert np.max(np.abs(energy - energy[0])) / energy[0] < 1e-7
    assert np.max(np.abs(norm - norm[0])) / norm[0] < 1e-7
    assert np.min(res["p_Jz"]) < 0 < np.max(res["p_Jz"])  # the flip happened


def test_rigid_body_equations_are_eulers_at_random_points():
    rng = np.random.default_rng(11)
    base = compiled(ex.rigid_body())
    for _ in range(10):
        j = rng.uniform(1e-3, 1e-2, size=3)
        m = base.with_params({f"J{a}.inertance": float(v) for a, v in zip("xyz", j, strict=True)})
        lv = rng.normal(size=3) * 1e-2
        idx = [m.state_index(f"J{a}") for a in "xyz"]
        x = np.zeros(3)
        x[idx] = lv
        omega = lv / j
        euler = np.cross(lv, omega)  # dL/dt = -omega x L (no torque)
        np.testing.assert_allclose(m.rhs(x)[idx], euler, rtol=1e-12, atol=1e-15)


# ---------------------------------------------------------------------------------------
# dependent inertias through a gear
# ---------------------------------------------------------------------------------------
def test_geared_inertias_reduce_to_one_state_with_j2_dependent():
    s = fb.derive(ex.geared_inertias())
    assert s.states == ["p_J1"]
    assert s.causality.derivative == ["J2"]


def test_geared_inertias_rhs_equals_the_hand_reduced_one():
    rng = np.random.default_rng(5)
    base = compiled(ex.geared_inertias())
    for _ in range(10):
        j1, j2, n, tau, b2 = rng.uniform(0.01, 2.0, size=5)
        m = base.with_params({"J1.inertance": j1, "J2.inertance": j2, "gear.ratio": n,
                              "tau.effort": tau, "b2.resistance": b2})
        p1 = float(rng.normal())
        w1 = p1 / j1
        dw1 = (tau - n**2 * b2 * w1) / (j1 + n**2 * j2)
        assert m.rhs([p1])[0] == pytest.approx(j1 * dw1, rel=1e-12)
        omega1, omega2 = m.output([p1])
        assert omega1 == pytest.approx(w1, rel=1e-12)
        assert omega2 == pytest.approx(n * w1, rel=1e-12)


def test_geared_inertias_spin_up_with_the_reflected_inertia():
    j1, j2, n, tau, b2 = 2e-3, 0.05, 0.1, 0.01, 0.02
    m = compiled(ex.geared_inertias(j1=j1, j2=j2, n=n, torque=tau, b2=b2))
    tc = (j1 + n**2 * j2) / (n**2 * b2)
    res = fb.simulate(m, (0, 3 * tc), n_out=61, rtol=1e-10, atol=1e-12)
    exact = tau / (n**2 * b2) * (1 - np.exp(-res.t / tc))
    np.testing.assert_allclose(res["omega1"], exact, rtol=1e-6, atol=1e-9)


# ---------------------------------------------------------------------------------------
# resistive algebraic loop
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("r1, r2, r3, v, c", [(2.0, 3.0, 6.0, 12.0, 0.1),
                                              (1.0, 10.0, 0.5, 5.0, 2.0)])
def test_resistive_loop_is_solved_with_thevenin_time_constant(r1, r2, r3, v, c):
    m = compiled(ex.resistive_loop(r1=r1, r2=r2, r3=r3, v=v, c=c))
    assert m.system.loops  # the loop was torn and solved
    assert m.n_states == 1
    tau = c * (r1 + r2 * r3 / (r2 + r3))
    lin = fb.linearize(m)
    assert lin.A[0, 0] == pytest.approx(-1 / tau, rel=1e-12)
    res = fb.simulate(m, (0, 20 * tau), n_out=201, rtol=1e-10, atol=1e-12)
    assert res.status == 0, res.message
    np.testing.assert_allclose(res["vc"], v * (1 - np.exp(-res.t / tau)), rtol=1e-6,
                               atol=1e-8 * v)
    assert res["q_C"][-1] == pytest.approx(c * v, rel=1e-7)
