"""Exact linearization (CasADi AD) against finite differences and analytic Jacobians."""

from __future__ import annotations

import math

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex


def compiled(graph: fb.BondGraph) -> fb.CompiledModel:
    return fb.compile_model(fb.derive(graph))


def driven_pendulum() -> fb.BondGraph:
    """The textbook pendulum with an input torque on its shaft and a nonlinear output."""
    g = ex.pendulum(length=0.7, mass=1.5, theta0=0.0)
    g.add(fb.MSe("tau"))
    g.connect("tau", "w")
    g.output("height", "l*(1 - cos(theta))")
    return g


def test_pendulum_linearization_at_0_7_matches_finite_differences():
    m = compiled(ex.pendulum(length=0.9, mass=1.2))
    x0 = np.zeros(2)
    x0[m.state_index("p_J")] = 0.3
    x0[m.state_index("x_theta")] = 0.7
    lin = fb.linearize(m, x0=x0)
    a_fd, b_fd = fb.finite_difference_jacobians(m, x0)
    np.testing.assert_allclose(lin.A, a_fd, rtol=1e-7, atol=1e-9)
    assert lin.B.shape == b_fd.shape == (2, 0)
    # and against the hand Jacobian: p' = -m g l sin(theta), theta' = p / (m l^2)
    ln, mass, g = m.param("l"), m.param("m"), m.param("g")
    ip, it = m.state_index("p_J"), m.state_index("x_theta")
    assert lin.A[ip, it] == pytest.approx(-mass * g * ln * math.cos(0.7), rel=1e-12)
    assert lin.A[it, ip] == pytest.approx(1 / (mass * ln**2), rel=1e-12)
    assert lin.A[ip, ip] == 0 and lin.A[it, it] == 0


def test_linearization_depends_on_the_operating_point():
    m = compiled(ex.pendulum())
    it, ip = m.state_index("x_theta"), m.state_index("p_J")
    down = fb.linearize(m, x0={"x_theta": 0.0})
    up = fb.linearize(m, x0={"x_theta": math.pi})
    assert down.A[ip, it] < 0 < up.A[ip, it]
    assert down.pole_counts()["rhp"] == 0
    assert up.pole_counts()["rhp"] == 1  # the inverted pendulum is unstable


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_rigid_body_linearization_at_a_random_state_matches_finite_differences(seed):
    m = compiled(ex.rigid_body())
    x0 = np.random.default_rng(seed).normal(size=3) * 5e-3
    lin = fb.linearize(m, x0=x0)
    a_fd, _ = fb.finite_difference_jacobians(m, x0)
    np.testing.assert_allclose(lin.A, a_fd, rtol=1e-6, atol=1e-10)
    assert np.max(np.abs(lin.A)) > 1e-3  # not trivially zero


def test_driven_pendulum_b_c_d_match_finite_differences_and_hand_values():
    m = compiled(driven_pendulum())
    assert m.inputs == ["tau"]
    x0 = np.zeros(2)
    x0[m.state_index("p_J")] = -0.4
    x0[m.state_index("x_theta")] = 0.7
    lin = fb.linearize(m, x0=x0, u0={"tau": 0.3})
    a_fd, b_fd = fb.finite_difference_jacobians(m, x0, u0=[0.3])
    np.testing.assert_allclose(lin.A, a_fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin.B, b_fd, rtol=1e-7, atol=1e-9)
    b = np.zeros((2, 1))
    b[m.state_index("p_J"), 0] = 1.0  # the torque drives dp/dt directly
    np.testing.assert_allclose(lin.B, b, atol=1e-12)
    iy = lin.outputs.index("height")
    c = np.zeros(2)
    c[m.state_index("x_theta")] = 0.7 * math.sin(0.7)
    np.testing.assert_allclose(lin.C[iy], c, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(lin.D, 0.0)


def test_select_keeps_the_named_inputs_and_outputs():
    lin = fb.linearize(compiled(driven_pendulum()))
    sub = lin.select(inputs=["tau"], outputs=["height"])
    assert sub.shapes == {"A": (2, 2), "B": (2, 1), "C": (1, 2), "D": (1, 1)}
    assert sub.outputs == ["height"]
    with pytest.raises(fb.UnknownElementError, match="'nope'"):
        lin.select(outputs=["nope"])


# ---------------------------------------------------------------------------------------
# LinearModel utilities
# ---------------------------------------------------------------------------------------
def driven_rlc() -> fb.BondGraph:
    g = fb.BondGraph("driven_rlc")
    g.add(fb.MSe("V"))
    g.add(fb.One("J"))
    g.add(fb.R("R", 2.0))
    g.add(fb.I("L", 0.5))
    g.add(fb.C("C", 0.02))
    g.connect("V", "J")
    g.connect("J", "R")
    g.connect("J", "L")
    g.connect("J", "C")
    g.output("i", "L.f")
    g.output("vc", "C.e")
    return g


def test_rlc_current_has_a_zero_at_the_origin_and_unit_dc_gain_to_vc():
    lin = fb.linearize(compiled(driven_rlc()))
    z = lin.select(outputs=["i"]).zeros()
    assert z.size == 1 and abs(z[0]) < 1e-9  # i = C s V / (L C s^2 + R C s + 1)
    assert lin.select(outputs=["vc"]).zeros().size == 0
    vc = lin.select(outputs=["vc"])
    mag, _ = vc.bode([1e-6])
    assert mag[0] == pytest.approx(1.0, rel=1e-9)
    mag, _ = vc.bode([10.0])  # at resonance: |H| = 1 / (2 zeta) = 2.5
    assert mag[0] == pytest.approx(2.5, rel=1e-9)


def test_to_control_keeps_names_and_matrices():
    lin = fb.linearize(compiled(driven_rlc()))
    sys = lin.to_control()
    np.testing.assert_allclose(sys.A, lin.A)
    np.testing.assert_allclose(sys.B, lin.B)
    assert sys.input_labels == ["V"]
    assert sys.output_labels == ["i", "vc"]
    assert sys.state_labels == lin.states


def test_save_npz_round_trip(tmp_path):
    lin = fb.linearize(compiled(driven_rlc()))
    path = tmp_path / "lin.npz"
    lin.save_npz(str(path))
    back = fb.LinearModel.load_npz(str(path))
    for k in "ABCD":
        np.testing.assert_array_equal(getattr(back, k), getattr(lin, k))
    assert (back.states, back.inputs, back.outputs) == (lin.states, lin.inputs, lin.outputs)


def test_save_mat_is_readable_by_scipy(tmp_path):
    from scipy.io import loadmat

    lin = fb.linearize(compiled(driven_rlc()))
    path = tmp_path / "lin.mat"
    lin.save_mat(str(path))
    d = loadmat(str(path))
    np.testing.assert_allclose(d["A"], lin.A)
    np.testing.assert_allclose(d["C"], lin.C)
    names = [str(np.asarray(s).ravel()[0]) for s in np.asarray(d["states"]).ravel()]
    assert names == lin.states


def test_to_control_keeps_dotted_names_as_double_underscores():
    from featherbond.bondgraph.linearize import LinearModel

    lin = LinearModel(np.array([[-1.0]]), np.array([[1.0]]), np.array([[2.0]]),
                      np.zeros((1, 1)), ["p_a.m"], ["a.u"], ["a.y"], "sys.x")
    ss = lin.to_control()
    assert ss.input_labels == ["a__u"] and ss.output_labels == ["a__y"]
    resp = lin.step_response(np.linspace(0, 10, 101))
    assert np.asarray(resp.outputs).ravel()[-1] == pytest.approx(2.0, rel=1e-3)


# ---------------------------------------------------------------------------------------
# linearization along a trajectory (at=T) and conversion of input- or output-less models
# ---------------------------------------------------------------------------------------
G_L = 9.81  # gravity over length, 1/s^2 (unit inertia)


def torque_pendulum() -> fb.BondGraph:
    """A pendulum of unit inertia, ``theta'' = -G_L sin(theta) - 0.1 theta' + T``: a
    capacitor with the law ``e = G_L sin(q)`` on a 1-junction with the inertia."""
    g = fb.BondGraph("pendulum")
    g.add(fb.MSe("T"))
    g.add(fb.One("w"))
    g.add(fb.I("J", 1.0, initial=0.0))
    g.add(fb.C("k", 1.0, initial=2.0, law=f"{G_L}*sin(q)"))
    g.add(fb.R("b", 0.1))
    for e in ("T", "J", "k", "b"):
        g.connect("w", e) if e != "T" else g.connect("T", "w")
    g.output("theta", "k.q")
    return g


def test_linearize_at_a_time_uses_the_state_the_run_reached():
    m = fb.compile_model(fb.derive(torque_pendulum()))
    drive = "0.5*sin(3*t)"
    lin = fb.linearize(m, at=1.3, signals={"T": drive},
                       simulate_options={"rtol": 1e-10, "atol": 1e-12})
    run = fb.simulate(m, (0, 1.3), t_eval=[1.3], inputs={"T": drive}, rtol=1e-10, atol=1e-12)
    assert lin.time == 1.3
    np.testing.assert_allclose(lin.x0, run.y[:, -1], rtol=1e-12)
    np.testing.assert_allclose(lin.u0, [0.5 * math.sin(3 * 1.3)], rtol=1e-12)
    # the operating point moved (theta started at 2 rad): the model is not the t = 0 one
    q = lin.x0[m.state_index("q_k")]
    assert abs(q - 2.0) > 0.1
    # physics: d(p')/dq = -G_L cos(theta) at the point reached; exact, also by differences
    i_p, i_q = m.state_index("p_J"), m.state_index("q_k")
    assert lin.A[i_p, i_q] == pytest.approx(-G_L * math.cos(q), rel=1e-12)
    A_fd, B_fd = fb.finite_difference_jacobians(m, lin.x0, lin.u0, lin.time)
    np.testing.assert_allclose(lin.A, A_fd, atol=1e-6)
    np.testing.assert_allclose(lin.B, B_fd, atol=1e-6)
    at0 = fb.linearize(m)
    assert at0.A[i_p, i_q] == pytest.approx(-G_L * math.cos(2.0), rel=1e-12)
    assert at0.time == 0.0


def test_linearize_at_the_start_time_is_the_plain_linearization():
    m = fb.compile_model(fb.derive(torque_pendulum()))
    np.testing.assert_allclose(fb.linearize(m, at=0.0).A, fb.linearize(m).A)


def test_linearize_at_before_t0_or_signals_without_at_are_parameter_errors():
    m = fb.compile_model(fb.derive(torque_pendulum()))
    with pytest.raises(fb.ParameterError, match="at"):
        fb.linearize(m, t0=1.0, at=0.5)
    with pytest.raises(fb.ParameterError, match="at=T"):
        fb.linearize(m, signals={"T": 1.0})
    with pytest.raises(fb.ParameterError, match="t_eval"):
        fb.linearize(m, at=1.0, simulate_options={"t_eval": [1.0]})


def test_linearize_at_a_time_the_run_cannot_reach_is_a_simulation_error():
    m = fb.compile_model(fb.derive(torque_pendulum()))
    with pytest.raises(fb.SimulationError, match="at = 1"):
        fb.linearize(m, at=1.0, simulate_options={"max_steps": 2})


def test_model_without_inputs_converts_to_python_control():
    # the README's RLC: a constant source, so no inputs, one output
    control = pytest.importorskip("control")
    lin = fb.linearize(fb.compile_model(fb.derive(ex.rlc_series())))
    assert lin.B.shape[1] == 0
    sys = lin.to_control()
    assert (sys.ninputs, sys.noutputs, sys.nstates) == (0, len(lin.outputs), 2)
    np.testing.assert_allclose(np.sort_complex(control.poles(sys)),
                               np.sort_complex(lin.poles()), rtol=1e-12)
    one = lin.select(outputs=["i"]).to_control()
    assert (one.ninputs, one.noutputs) == (0, 1)
    assert one.output_labels == ["i"]
    # the free response from a charged capacitor: python-control against the nonlinear run
    x0 = np.array([0.0, 0.02])  # q_C = C * 1 V
    t = np.linspace(0, 1, 11)
    resp = control.initial_response(one, T=t, X0=x0)
    m = fb.compile_model(fb.derive(ex.rlc_series(v=0.0)))
    run = fb.simulate(m, (0, 1), t_eval=t, x0=x0, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(np.ravel(resp.outputs), run["i"], atol=1e-6)


def test_model_without_outputs_converts_to_python_control():
    pytest.importorskip("control")
    lin = fb.linearize(fb.compile_model(fb.derive(torque_pendulum()))).select(outputs=[])
    sys = lin.to_control()
    assert (sys.ninputs, sys.noutputs) == (1, 0)
