"""The feather's linearization against a hand derivation of its bond graph.

The feather (``featherbond.uav.feather``) is linearized alone, at rest, with its vent
loaded by an effort source (the wing's load, zero here). The 8x8 ``A`` matrix is written
below by hand from the bond graph and the laws of the module docstring:

* ``1_flap`` (flap velocity ``v_f = p_f/m_f``): gust damper ``c_f (w - v_f)``, coil
  suspension ``-k_c q_c``, linkage spring through TF n_l ``-n_l k_s q_s``, the linkage
  force ``+n_l F_link`` and the voice coil's force through GY Bl ``+Bl i``;
* ``0_spring``: ``q_s' = n_l v_f - v_s`` (linkage side minus stack side);
* ``1_stack`` (``v_s = p_s/m_p``): ``k_s q_s - k_p q_p - n_p e_pzt``, ``e_pzt = q_e/C_p``;
* ``0_pzt``: ``q_e' = n_p v_s - e_pzt/R_p``;
* ``1_coil`` (``i = lambda/L_c``): ``lambda' = R_a (i_cmd + K x - i) - Bl v_f`` (current
  source with shunt R_a, back-emf through the gyrator);
* the sensor and the coil spring both integrate the flap velocity: ``x' = q_c' = v_f``.
"""

from __future__ import annotations

import numpy as np
import pytest

from featherbond.bondgraph import MSe, compile_model, derive, linearize
from featherbond.uav import VehicleParameters, feather, feather_coefficients

PER_WING = 8
STATES = {  # our state name -> the paper's symbol (docs/uav/paper-equations.md)
    "p_I_flap": "p2", "q_coil_spring": "q1", "q_spring": "q2", "p_I_stack": "p3",
    "q_pzt_spring": "q3", "q_pzt_cap": "q4", "p_coil_L": "p1", "x_x_sense": "q5",
}


def _feather_alone(p: VehicleParameters):
    g = feather(p, PER_WING)
    g.input("F_wing", 0.0, unit="N")
    g.add(MSe("wing_load", input="F_wing"))
    g.connect("wing_load", "vent")
    return linearize(compile_model(derive(g)))


def _hand(p: VehicleParameters, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """A and the gust column of B, by hand, in the order ``names``."""
    co = feather_coefficients(p, PER_WING)
    m_f, m_p = p["feather.flap_mass"], p["feather.pzt_mass"]
    k_c, k_s, k_p = (p["feather.coil_stiffness"], p["feather.spring_stiffness"],
                     p["feather.pzt_stiffness"])
    n_l, n_p = p["feather.linkage_ratio"], p["feather.pzt_coupling"]
    C_p, R_p = p["feather.pzt_capacitance"], p["feather.pzt_resistance"]
    L_c, Bl, R_a = (p["feather.coil_inductance"], p["feather.coil_force_constant"],
                    p["feather.amplifier_resistance"])
    c_f = co["c_f"]
    K = p["feather.controller_assist"] * k_c / Bl
    i = {n: k for k, n in enumerate(names)}
    pf, qc, qs, ps, qp, qe, lam, xs = (i[n] for n in STATES)
    A = np.zeros((8, 8))
    A[pf, pf] = -c_f / m_f
    A[pf, qc] = -k_c
    A[pf, qs] = -n_l * k_s
    A[pf, lam] = Bl / L_c
    A[qc, pf] = 1 / m_f
    A[qs, pf] = n_l / m_f
    A[qs, ps] = -1 / m_p
    A[ps, qs] = k_s
    A[ps, qp] = -k_p
    A[ps, qe] = -n_p / C_p
    A[qp, ps] = 1 / m_p
    A[qe, ps] = n_p / m_p
    A[qe, qe] = -1 / (R_p * C_p)
    A[lam, pf] = -Bl / m_f
    A[lam, lam] = -R_a / L_c
    A[lam, xs] = R_a * K
    A[xs, pf] = 1 / m_f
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


def test_feather_sensor_row_equals_coil_spring_row(lin):
    """The displacement sensor (the paper's q5) integrates the flap velocity exactly as
    the coil suspension (q1) does: identical rows, so x - q_c is conserved."""
    names = _local(lin.states)
    xs, qc = names.index("x_x_sense"), names.index("q_coil_spring")
    np.testing.assert_array_equal(lin.A[xs], lin.A[qc])
    np.testing.assert_array_equal(lin.B[xs], lin.B[qc])
    assert np.any(lin.A[xs] != 0)


def test_feather_at_rest_has_two_origin_poles_and_is_otherwise_stable(lin):
    ev = np.linalg.eigvals(lin.A)
    scale = np.abs(ev).max()
    at_origin = np.abs(ev) < 1e-12 * scale
    assert at_origin.sum() == 2
    assert np.all(ev[~at_origin].real < 0)
    assert np.linalg.matrix_rank(lin.A) == 6
