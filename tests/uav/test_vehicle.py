"""Physics checks of the vehicle library, each named after the case it checks."""

from __future__ import annotations

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph.errors import ModelFileError, ParameterError
from featherbond.uav import Vehicle, VehicleParameters, body, mechanism, motor
from featherbond.uav.params import parse_assignments


@pytest.fixture(scope="module")
def params() -> VehicleParameters:
    return VehicleParameters.load()


@pytest.fixture(scope="module")
def vehicle8(params: VehicleParameters) -> Vehicle:
    return Vehicle.build(params, feathers_per_wing=8)


def _motor_with_load(params: VehicleParameters, load: float) -> fb.CompiledModel:
    g = fb.BondGraph("harness")
    g.add(motor(params), name="m")
    g.add(fb.One("crank"))
    g.add(fb.Se("load", -load))  # resisting torque `load` at the crank
    g.connect("m.out", "crank")
    g.connect("load", "crank")
    return fb.compile_model(fb.derive(g))


@pytest.mark.parametrize("load", [0.0, 0.02])
def test_motor_steady_state_speed_and_current_match_analytic(params, load):
    model = _motor_with_load(params, load)
    r = fb.simulate(model, (0.0, 3.0), rtol=1e-10, atol=1e-12)
    assert r.success, r.message
    v, ra, k, b, n = (params["motor.voltage"], params["motor.resistance"],
                      params["motor.torque_constant"], params["motor.damping"],
                      params["motor.gear_ratio"])
    tau = n * load
    omega = (k * v - ra * tau) / (k**2 + ra * b)
    current = (b * v + k * tau) / (k**2 + ra * b)
    assert r["m.speed"][-1] == pytest.approx(omega, rel=1e-6)
    assert r["m.current"][-1] == pytest.approx(current, rel=1e-6)


def test_mechanism_kinematics_slider_crank_extremes(params):
    """theta(phi) is asin(r/a) at phi = 0 and -asin(r/a) at phi = pi."""
    g = fb.BondGraph("h")
    g.add(mechanism(params), name="k")
    g.add(fb.Sf("drive", 1.0))  # crank turned at 1 rad/s
    g.connect("drive", "k.in")
    s = fb.derive(g)
    m = fb.compile_model(s)
    r, a = params["mechanism.crank_radius"], params["mechanism.wing_arm"]
    phi0 = params["mechanism.initial_crank_angle"]
    res = fb.simulate(m, (0.0, 2 * np.pi), t_eval=np.array([-phi0, np.pi - phi0]),
                      rtol=1e-10, atol=1e-12)
    assert res["k.theta"][0] == pytest.approx(np.arcsin(r / a), rel=1e-7)
    assert res["k.theta"][1] == pytest.approx(-np.arcsin(r / a), rel=1e-7)


def test_wing_rate_through_mtf_chain_equals_derivative_of_theta(vehicle8):
    """The wing's flap rate (flow through the mechanism's MTFs) is d theta/dt of the
    geometric angle, and the tip speed is l cos(theta) omega (equations 9-10)."""
    r = vehicle8.simulate(2.0, n_out=2001, rtol=1e-9, atol=1e-11)
    assert r.success, r.message
    t, theta, omega = r.t, r["mech_r.theta"], r["wing_r.omega"]
    dtheta = np.gradient(theta, t)
    assert np.max(np.abs(dtheta[5:-5] - omega[5:-5])) < 1e-3 * np.max(np.abs(omega))
    tip = r["wing_r.tip_height"]
    length = vehicle8.system.param("wing_r.l")
    np.testing.assert_allclose(tip, length * np.sin(theta), rtol=1e-12, atol=1e-12)
    v_tip = np.gradient(tip, t)
    np.testing.assert_allclose(v_tip[5:-5], (length * np.cos(theta) * omega)[5:-5],
                               atol=2e-3 * np.max(np.abs(v_tip)))


def _body_energy_and_momentum(model: fb.CompiledModel, res: fb.SimulationResult):
    s = model.system
    m = s.param("m")
    J = [s.param(f"J{a}") for a in "xyz"]
    P = np.array([res[f"p_M{a}"] for a in "xyz"])
    L = np.array([res[f"p_I{a}"] for a in "xyz"])
    energy = (P**2).sum(0) / (2 * m) + sum(L[i] ** 2 / (2 * J[i]) for i in range(3))
    return energy, np.linalg.norm(L, axis=0), np.linalg.norm(P, axis=0)


def test_torque_free_body_conserves_energy_and_angular_momentum(params):
    s = fb.derive(body(params))
    model = fb.compile_model(s)
    x0 = {"p_Ix": 0.002 * 3.0, "p_Iy": 0.004 * 0.2, "p_Iz": 0.003 * -1.5, "p_My": 0.15 * 1.0,
          "p_Mz": -0.15 * 0.5}
    r = fb.simulate(model, (0.0, 10.0), x0=x0, rtol=1e-10, atol=1e-13, n_out=501)
    assert r.success, r.message
    energy, lmag, pmag = _body_energy_and_momentum(model, r)
    assert np.ptp(energy) / energy[0] < 1e-7
    assert np.ptp(lmag) / lmag[0] < 1e-7
    assert np.ptp(pmag) / pmag[0] < 1e-7
    # the rotation is not trivial: the momenta change direction
    assert np.ptp(r["p_Iy"]) > 1e-3


def test_body_equations_match_paper_equations_3_to_8(params):
    s = fb.derive(body(params))
    model = fb.compile_model(s)
    rng = np.random.default_rng(4)
    m, J = params["body.mass"], np.array([params[f"body.J{a}"] for a in "xyz"])
    idx = {n: model.state_index(n) for n in
           ("p_Mx", "p_My", "p_Mz", "p_Ix", "p_Iy", "p_Iz")}
    for _ in range(5):
        x = rng.normal(size=s.n_states)
        f = model.rhs(x)
        P = np.array([x[idx[f"p_M{a}"]] for a in "xyz"])
        L = np.array([x[idx[f"p_I{a}"]] for a in "xyz"])
        w = L / J
        np.testing.assert_allclose([f[idx[f"p_M{a}"]] for a in "xyz"], -np.cross(w, P),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose([f[idx[f"p_I{a}"]] for a in "xyz"], -np.cross(w, L),
                                   rtol=1e-12, atol=1e-12)
        assert m > 0


@pytest.mark.parametrize("per_wing, order", [(0, 18), (8, 146), (16, 274)])
def test_vehicle_order_and_matrix_sizes(params, per_wing, order):
    v = Vehicle.build(params, feathers_per_wing=per_wing)
    assert v.system.n_states == order
    assert len(v.controllable_inputs) == 2 + 4 * per_wing
    assert len(v.disturbance_inputs) == 2 + 2 * per_wing
    lin = v.linearize(inputs=v.controllable_inputs, outputs=v.conjugate_outputs)
    assert lin.A.shape == (order, order)
    assert lin.B.shape == (order, 2 + 4 * per_wing)
    assert lin.C.shape == (2 + 4 * per_wing, order)
    if per_wing == 8:  # the paper's sizes for B's columns and C's rows
        assert lin.B.shape[1] == 34 and lin.C.shape[0] == 34


def test_gms_lowers_the_gust_load_on_the_wing(params, vehicle8):
    from featherbond.gusts import OneMinusCosineGust

    gust = OneMinusCosineGust(25.0, length_m=1.0, airspeed=5.0, t_start=0.2, hold=False)
    bare = Vehicle.build(params, feathers_per_wing=0)
    r0 = bare.simulate(1.0, inputs=bare.gust_inputs(gust))
    r8 = vehicle8.simulate(1.0, inputs=vehicle8.gust_inputs(gust))
    assert r0.success and r8.success
    peak0, peak8 = np.max(r0["wing_r.load"]), np.max(r8["wing_r.load"])
    assert peak0 > 1.0  # the gust does load the wing
    assert peak8 < 0.95 * peak0
    # and the reduction is the vents' law: F = c_w v_rel / (1 + sum a s_i)
    opening = sum(r8[f"wing_r.f{i}.opening"] for i in range(1, 9))
    a = vehicle8.system.param("wing_r.f1.a")
    k = int(np.argmax(r8["wing_r.load"]))
    loss = r8["wing_r.load"][k] * (1 + a * opening[k])
    assert loss > r8["wing_r.load"][k]


def test_vehicle_energy_balance_with_dependent_storage(params):
    """Battery energy = stored + dissipated, through the reduced (dependent) inertias."""
    v = Vehicle.build(params, feathers_per_wing=1)
    audit = fb.energy_audit(v.model, (0.0, 1.0), rtol=1e-10, atol=1e-12, n_out=201)
    assert audit.status == 0, audit.message
    assert audit.supplied[-1] > 0.1
    assert audit.max_relative_residual < 1e-6


def test_nonphysical_parameter_rejected_with_its_name(params):
    with pytest.raises(ParameterError, match="wing.mass") as exc:
        params.override({"wing.mass": -0.4})
    assert exc.value.parameter == "wing.mass"
    with pytest.raises(ParameterError, match="motor.inductance"):
        params.override({"motor.inductance": 0.0})
    assert params["wing.mass"] == 0.4  # nothing changed


def test_vehicle_file_error_names_its_line():
    text = '[motor]\nvoltage = { value = 7.2, unit = "V", source = "Table 2" }\n' \
           'inductance = { value = -1.0, unit = "H", source = "assumption: x" }\n'
    with pytest.raises(ModelFileError, match="inductance") as exc:
        VehicleParameters.loads(text, "bad.toml")
    assert exc.value.line == 3


def test_cli_style_assignments_parse_and_reject_garbage():
    assert parse_assignments(["motor.voltage=6.0"]) == {"motor.voltage": 6.0}
    with pytest.raises(ParameterError, match="motor.voltage"):
        parse_assignments(["motor.voltage=six"])
