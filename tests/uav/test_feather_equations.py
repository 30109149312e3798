"""The feather's linearization against a hand derivation of its bond graph.

The feather (``featherbond.uav.feather``) is linearized alone, at rest on a still wing,
its flap seeing the flight speed ``V`` as chordwise air (``feather_harness``), so that its
air damping is the flat-plate law linearised there, ``c_f = k_f V``. The 8x8 ``A`` matrix
is written below by hand from the bond graph and the laws of the module docstring:

* ``1_flap`` (flap velocity ``v_f = p_f/m``, ``m = m_f + m_vc``): air ``c_f (w - v_f)``,
  coil suspension ``-k_c q_c``, linkage spring through TF n_l ``-n_l k_s q_s``, the
  linkage force ``+n_l F_link`` and the voice coil's force through GY Bl ``+Bl i``;
* ``0_spring``: ``q_s' = n_l v_f - v_s`` (linkage side minus stack side);
* ``1_stack`` (``v_s = p_s/m_p``): ``k_s q_s - k_p q_p - n_p e_pzt``, ``e_pzt = q_e/C_p``;
* ``0_pzt``: ``q_e' = n_p v_s - e_pzt/R_p``;
* ``1_coil`` (``i = lambda/L``): ``lambda' = V - R_vc i - Bl v_f`` with the amplifier's
  current loop ``V = k_amp (i_cmd + K x_est - i)`` (inside its limits) and the PZT
  estimate ``x_est = (q_e + xi/R_p)/n_p (k_s + k_p)/(k_s n_l)``;
* the controller's charge integrator: ``xi' = e_pzt``.
"""

from __future__ import annotations

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import compile_model, derive, linearize
from featherbond.uav import VehicleParameters, feather_coefficients
from featherbond.uav.harness import feather_harness

PER_WING = 8
STATES = {  # our state name -> the paper's symbol (docs/uav/paper-equations.md)
    "p_I_flap": "p2", "q_coil_spring": "q1", "q_spring": "q2", "p_I_stack": "p3",
    "q_pzt_spring": "q3", "q_pzt_cap": "q4", "p_coil_L": "p1", "x_xi": "q5",
}


def _feather_alone(p: VehicleParameters):
    return linearize(compile_model(derive(feather_harness(p, PER_WING))))


def _hand(p: VehicleParameters, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """A and the gust column of B, by hand, in the order ``names``."""
    co = feather_coefficients(p, PER_WING)
    m = p["feather.flap_mass"] + p["feather.coil_moving_mass"]
    m_p = p["feather.pzt_mass"]
    k_c, k_s, k_p = (p["feather.coil_stiffness"], p["feather.spring_stiffness"],
                     p["feather.pzt_stiffness"])
    n_l, n_p = p["feather.linkage_ratio"], p["feather.pzt_coupling"]
    C_p, R_p = p["feather.pzt_capacitance"], p["feather.pzt_resistance"]
    L, Bl, R_vc = (p["feather.coil_inductance"], p["feather.coil_force_constant"],
                   p["feather.coil_resistance"])
    k_amp = p["feather.amplifier_gain"]
    c_f = co["k_f"] * p["flight.speed"]
    K = p["feather.controller_assist"] * k_c / Bl
    g_s = (k_s + k_p) / (k_s * n_l)
    i = {n: k for k, n in enumerate(names)}
    pf, qc, qs, ps, qp, qe, lam, xi = (i[n] for n in STATES)
    A = np.zeros((8, 8))
    A[pf, pf] = -c_f / m
    A[pf, qc] = -k_c
    A[pf, qs] = -n_l * k_s
    A[pf, lam] = Bl / L
    A[qc, pf] = 1 / m
    A[qs, pf] = n_l / m
    A[qs, ps] = -1 / m_p
    A[ps, qs] = k_s
    A[ps, qp] = -k_p
    A[ps, qe] = -n_p / C_p
    A[qp, ps] = 1 / m_p
    A[qe, ps] = n_p / m_p
    A[qe, qe] = -1 / (R_p * C_p)
    A[lam, pf] = -Bl / m
    A[lam, lam] = -(k_amp + R_vc) / L
    A[lam, qe] = k_amp * K * g_s / n_p
    A[lam, xi] = k_amp * K * g_s / (n_p * R_p)
    A[xi, qe] = 1 / C_p
    b_gust = np.zeros(8)
    b_gust[pf] = c_f
    return A, b_gust


@pytest.fixture(scope="module")
def params() -> VehicleParameters:
    return VehicleParameters.load()


@pytest.fixture(scope="module")
def lin(params):
    return _feather_alone(params)


def _local(names: list[str]) -> list[str]:
    return [n.replace("feather.", "") for n in names]


def test_feather_alone_has_the_papers_eight_states(lin):
    assert sorted(_local(lin.states)) == sorted(STATES)


def test_feather_A_at_rest_equals_hand_derivation(lin, params):
    A_hand, _ = _hand(params, _local(lin.states))
    np.testing.assert_allclose(lin.A, A_hand, rtol=1e-9, atol=0.0)


def test_feather_A_hand_derivation_detects_a_changed_parameter(params):
    """The comparison is sharp: 1 % more coil stiffness in the model is caught."""
    other = _feather_alone(params.override({"feather.coil_stiffness": 589.0 * 1.01}))
    A_hand, _ = _hand(params, _local(other.states))
    assert not np.allclose(other.A, A_hand, rtol=1e-9, atol=0.0)


def test_feather_B_gust_column_equals_hand_derivation(lin, params):
    _, b_hand = _hand(params, _local(lin.states))
    col = lin.inputs.index("gust")
    np.testing.assert_allclose(lin.B[:, col], b_hand, rtol=1e-9, atol=0.0)


def test_pzt_estimate_equals_flap_deflection_at_rest_under_a_steady_gust(params):
    """Charge conservation in the PZT branch makes the controller's estimate exact at
    equilibrium: under a steady gust the estimate equals the flap's true deflection."""
    m = compile_model(derive(feather_harness(params, PER_WING)))
    r = fb.simulate(m, (0.0, 20.0), inputs={"gust": 3.0}, n_out=11, rtol=1e-10,
                    atol=np.where(np.array([n.endswith("pzt_cap") for n in m.states]),
                                  1e-18, 1e-12))
    assert r.success, r.message
    defl = r["deflection"][-1]
    assert abs(defl) > 1e-4
    y = m.system
    est = r["x_est"][-1] if "x_est" in r.output_names else None
    if est is None:  # x_est is a signal: evaluate it from the states
        x = r.y[:, -1]
        g = (params["feather.spring_stiffness"] + params["feather.pzt_stiffness"]) / (
            params["feather.spring_stiffness"] * params["feather.linkage_ratio"])
        q_e, xi = x[y.states.index("q_pzt_cap")], x[y.states.index("x_xi")]
        est = (q_e + xi / params["feather.pzt_resistance"]) / params["feather.pzt_coupling"] * g
    assert est == pytest.approx(defl, rel=1e-6)


def test_coil_power_is_bounded_by_the_amplifier_limits(params):
    """A large current command saturates the amplifier: |V| <= V_max, and the electrical
    power never exceeds V_max times the largest current reached."""
    m = compile_model(derive(feather_harness(params, PER_WING)))
    r = fb.simulate(m, (0.0, 0.2), inputs={"i_cmd": "if_else(t > 0.05, 10.0, 0.0)"},
                    n_out=401, rtol=1e-8, atol=1e-12)
    assert r.success, r.message
    v_max = params["feather.amplifier_voltage_limit"]
    assert np.max(np.abs(r["drive_voltage"])) <= v_max * (1 + 1e-9)
    assert np.max(r["saturated"]) >= 1
    i_max = params["feather.amplifier_current_limit"]
    # the current loop's proportional gain leaves the current just under its limit
    k_amp, r_vc = params["feather.amplifier_gain"], params["feather.coil_resistance"]
    assert np.max(np.abs(r["coil_current"])) <= i_max
    assert np.max(np.abs(r["coil_current"])) >= 0.95 * i_max * k_amp / (k_amp + r_vc)
    assert np.max(r["coil_power"]) <= v_max * np.max(np.abs(r["coil_current"])) * (1 + 1e-9)


def test_feather_at_rest_has_two_origin_poles_and_is_otherwise_stable(lin):
    ev = np.linalg.eigvals(lin.A)
    scale = np.abs(ev).max()
    at_origin = np.abs(ev) < 1e-12 * scale
    assert at_origin.sum() == 2
    assert np.all(ev[~at_origin].real < 0)
