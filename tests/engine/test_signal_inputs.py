"""State-dependent inputs: SignalInput and expression strings that read states and outputs."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from engine_graphs import K0, KD, KP, M, mass_on_spring

import featherbond.bondgraph as fb


@pytest.fixture(scope="module")
def plant() -> fb.CompiledModel:
    return fb.compile_model(fb.derive(mass_on_spring()))


def closed_loop_position(t: np.ndarray) -> np.ndarray:
    """``M x'' + KD x' + (K0 + KP) x = 0``, ``x(0) = 1``, ``x'(0) = 0``: poles
    ``-sigma +- i omega`` with ``sigma = KD / (2 M)``, ``omega = sqrt((K0+KP)/M - sigma^2)``."""
    sigma = KD / (2 * M)
    omega = math.sqrt((K0 + KP) / M - sigma**2)
    return np.exp(-sigma * t) * (np.cos(omega * t) + sigma / omega * np.sin(omega * t))


def test_open_loop_plant_oscillates_at_its_own_frequency(plant):
    res = fb.simulate(plant, (0, 3), n_out=61, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["x"], np.cos(math.sqrt(K0 / M) * res.t), atol=1e-7)


def test_pd_signal_input_gives_the_closed_loop_poles_by_hand(plant):
    pd = fb.SignalInput(lambda s: -KP * s["x"] - KD * s["p_m"] / M, reads=("x", "p_m"),
                        description="PD on position and velocity")
    res = fb.simulate(plant, (0, 6), n_out=121, inputs={"F": pd}, rtol=1e-10, atol=1e-12)
    assert res.success
    np.testing.assert_allclose(res["x"], closed_loop_position(res.t), atol=1e-7)
    # the applied force is recorded as the controller computed it
    np.testing.assert_allclose(res["F"], -KP * res["x"] - KD * res["vel"], atol=1e-9)


def test_pd_expression_string_reading_outputs_matches_the_signal_input(plant):
    res = fb.simulate(plant, (0, 6), n_out=121, inputs={"F": f"-{KP}*x - {KD}*vel"},
                      rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["x"], closed_loop_position(res.t), atol=1e-7)


def test_signal_input_reads_a_state_by_its_element_path(plant):
    # "k" is the spring element, whose state is q_k = x
    pd = fb.SignalInput(lambda s: -KP * s["k"] - KD * s["vel"], reads=("k", "vel"))
    res = fb.simulate(plant, (0, 6), n_out=61, inputs={"F": pd}, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["x"], closed_loop_position(res.t), atol=1e-7)


def test_signal_input_uses_time_and_casadi_functions(plant):
    # a feed-forward sin(t) term with the full PD: x'' solves a forced, damped oscillator;
    # compare with SciPy on the same closed loop
    from scipy.integrate import solve_ivp

    sig = fb.SignalInput(lambda s: -KP * s["x"] - KD * s["vel"] + ca.sin(s["t"]),
                         reads=("x", "vel"))
    res = fb.simulate(plant, (0, 5), n_out=51, inputs={"F": sig}, rtol=1e-10, atol=1e-12)
    ref = solve_ivp(lambda t, z: [z[1], (-(K0 + KP) * z[0] - KD * z[1] + math.sin(t)) / M],
                    (0, 5), [1.0, 0.0], t_eval=res.t, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(res["x"], ref.y[0], atol=1e-7)


def test_signal_input_feedback_enters_the_energy_audit(plant):
    # a pure damper by feedback, F = -KD v, takes energy out: supplied is negative and the
    # balance closes
    damper = fb.SignalInput(lambda s: -KD * s["vel"], reads=("vel",))
    audit = fb.energy_audit(plant, (0, 4), n_out=81, inputs={"F": damper}, rtol=1e-10,
                            atol=1e-12)
    assert audit.supplied[-1] < -0.1 * 0.5 * K0
    assert audit.max_relative_residual < 1e-6


def test_unknown_name_read_is_an_unknown_element_error_listing_names(plant):
    sig = fb.SignalInput(lambda s: -s["pos"], reads=("pos",))
    with pytest.raises(fb.UnknownElementError, match=r"'pos'.*states: .*p_m.*outputs: .*x"):
        fb.simulate(plant, (0, 1), inputs={"F": sig})


def test_unknown_name_in_an_input_expression_is_an_unknown_element_error(plant):
    with pytest.raises(fb.UnknownElementError, match="'speed'"):
        fb.simulate(plant, (0, 1), inputs={"F": "-2*speed"})


def input_feeds_output() -> fb.BondGraph:
    g = mass_on_spring()
    g.output("force", "F.e")  # depends on the input F itself
    return g


def test_reading_an_output_that_depends_on_an_input_is_an_algebraic_loop_error():
    m = fb.compile_model(fb.derive(input_feeds_output()))
    sig = fb.SignalInput(lambda s: 0.5 * s["force"], reads=("force",))
    with pytest.raises(fb.AlgebraicLoopError, match=r"'force'.*depends on the input.*F"):
        fb.simulate(m, (0, 1), inputs={"F": sig})
    with pytest.raises(fb.AlgebraicLoopError, match="'force'"):
        fb.simulate(m, (0, 1), inputs={"F": "0.5*force"})


def test_build_that_returns_a_vector_is_a_parameter_error(plant):
    sig = fb.SignalInput(lambda s: ca.vertcat(s["x"], s["x"]), reads=("x",))
    with pytest.raises(fb.ParameterError, match="scalar"):
        fb.simulate(plant, (0, 1), inputs={"F": sig})


def test_build_with_foreign_symbols_is_a_parameter_error(plant):
    other = ca.SX.sym("z")
    sig = fb.SignalInput(lambda s: s["x"] * other, reads=("x",))
    with pytest.raises(fb.ParameterError, match="not the model's"):
        fb.simulate(plant, (0, 1), inputs={"F": sig})


@pytest.mark.parametrize("kw, match", [
    ({"build": 3.0}, "callable"),
    ({"build": lambda s: s["t"], "breakpoints": (float("nan"),)}, "finite"),
    ({"build": lambda s: s["t"], "max_step": 0.0}, "positive"),
    ({"build": lambda s: s["t"], "reads": (1,)}, "names"),
])
def test_bad_signal_input_fields_are_parameter_errors(kw, match):
    with pytest.raises(fb.ParameterError, match=match):
        fb.SignalInput(**kw)


def test_a_callable_of_t_x_y_is_refused_with_the_form_to_use(plant):
    with pytest.raises(fb.ParameterError, match="SignalInput"):
        fb.simulate(plant, (0, 1), inputs={"F": lambda t, x, y: -x[0]})


def test_controller_block_inside_the_graph_gives_the_closed_loop_poles_by_hand():
    # the PD law as a signal of the graph, applied by an MSe: the feedback is part of the
    # derived equations, so linearize gives the closed-loop poles directly (exact AD)
    g = fb.BondGraph("closed")
    g.parameter("kp", KP)
    g.parameter("kd", KD)
    g.signal("u_pd", "-kp*k.q - kd*m.f")
    g.add(fb.MSe("F", effort="u_pd"))
    g.add(fb.One("v"))
    g.add(fb.I("m", M))
    g.add(fb.C("k", 1.0 / K0, initial=1.0))
    g.connect("F", "v")
    g.connect("v", "m")
    g.connect("v", "k")
    g.output("x", "k.q")
    m = fb.compile_model(fb.derive(g))
    assert m.inputs == []
    sigma = KD / (2 * M)
    omega = math.sqrt((K0 + KP) / M - sigma**2)
    poles = sorted(fb.linearize(m).poles(), key=lambda z: z.imag)
    assert np.allclose(poles, [-sigma - 1j * omega, -sigma + 1j * omega], atol=1e-12)
    res = fb.simulate(m, (0, 5), rtol=1e-10, atol=1e-12)
    assert np.allclose(res["x"], closed_loop_position(res.t), atol=1e-7)
    # the gains are parameters: a sweep changes them without deriving again
    stiff = fb.linearize(m.with_params({"kp": 3 * KP})).poles()
    assert np.allclose(sorted(np.abs(stiff)), [math.sqrt((K0 + 3 * KP) / M)] * 2)
