"""Physics checks of the vehicle library, each named after the case it checks."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph.errors import ModelFileError, ParameterError
from featherbond.gusts import GustField, OneMinusCosineGust
from featherbond.uav import Vehicle, VehicleParameters, body
from featherbond.uav.harness import mechanism_harness, motor_harness
from featherbond.uav.params import parse_assignments


@pytest.fixture(scope="module")
def params() -> VehicleParameters:
    return VehicleParameters.load()


@pytest.fixture(scope="module")
def vehicle8(params: VehicleParameters) -> Vehicle:
    return Vehicle.build(params, feathers_per_wing=8, gravity="balanced")


@pytest.fixture(scope="module")
def vehicle0(params: VehicleParameters) -> Vehicle:
    return Vehicle.build(params, feathers_per_wing=0, gravity="balanced")


def _no_air(model: fb.CompiledModel) -> fb.CompiledModel:
    """Every flat-plate coefficient 1e-30 of its value, gravity off."""
    kill = {k: model.param(k) * 1e-30 for k in model.params if k.endswith((".k_w", ".k_f"))}
    kill["body.g_n"] = 0.0
    return model.with_params(kill)


# -- the motor and the mechanism --------------------------------------------------------
@pytest.mark.parametrize("damping_at, reflect", [("rotor", 0), ("intermediate", 1),
                                                 ("gear_output", 2)])
@pytest.mark.parametrize("load", [0.0, 0.02])
def test_motor_steady_state_matches_analytic_for_each_damping_reading(params, damping_at,
                                                                      reflect, load):
    """k i = n tau + b_eff w_m and V = R i + k w_m, with b_eff = b n^reflect (the damping
    on the rotor, the intermediate shaft or the gear output)."""
    from featherbond.uav import motor
    from featherbond.uav.harness import clamp_body

    g = fb.BondGraph("harness")
    m = motor(params, damping_at)
    clamp_body(m)
    g.add(m, name="m")
    g.add(fb.One("crank"))
    g.add(fb.Se("load", -load))  # resisting torque `load` at the crank
    g.connect("m.out", "crank")
    g.connect("load", "crank")
    r = fb.simulate(fb.compile_model(fb.derive(g)), (0.0, 60.0), rtol=1e-10, atol=1e-12)
    assert r.success, r.message
    v, ra, k, b, n = (params["motor.voltage"], params["motor.resistance"],
                      params["motor.torque_constant"], params["motor.damping"],
                      params["motor.gear_ratio"])
    b_eff = b * n**reflect
    omega = (k * v - ra * n * load) / (k**2 + ra * b_eff)
    current = (b_eff * v + k * n * load) / (k**2 + ra * b_eff)
    assert r["m.speed"][-1] == pytest.approx(omega, rel=1e-6)
    assert r["m.current"][-1] == pytest.approx(current, rel=1e-6)


def test_mechanism_kinematics_slider_crank_extremes(params):
    """theta(phi) is asin(r/a) at phi = 0 and -asin(r/a) at phi = pi."""
    m = fb.compile_model(fb.derive(mechanism_harness(params)))
    r, a = params["mechanism.crank_radius"], params["mechanism.wing_arm"]
    phi0 = params["mechanism.initial_crank_angle"]
    res = fb.simulate(m, (0.0, 2 * np.pi), t_eval=np.array([-phi0, np.pi - phi0]),
                      rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    assert res["theta"][0] == pytest.approx(np.arcsin(r / a), rel=1e-7)
    assert res["theta"][1] == pytest.approx(-np.arcsin(r / a), rel=1e-7)


def test_motor_harness_spins_up_on_a_clamped_body(params):
    m = fb.compile_model(fb.derive(motor_harness(params)))
    r = fb.simulate(m, (0.0, 1.0), rtol=1e-8, atol=1e-10)
    assert r.success and r["speed"][-1] > 10.0


def test_wing_rate_through_mtf_chain_equals_derivative_of_theta(vehicle8):
    """The wing's flap rate (flow through the mechanism's MTFs) is d theta/dt of the
    geometric angle, and the tip height is l sin(theta) (equations 9-10)."""
    r = vehicle8.simulate(2.0, n_out=2001, rtol=1e-9, atol=1e-11)
    assert r.success, r.message
    t, theta, omega = r.t, r["mech_r.theta"], r["wing_r.omega"]
    dtheta = np.gradient(theta, t)
    assert np.max(np.abs(dtheta[5:-5] - omega[5:-5])) < 1e-3 * np.max(np.abs(omega))
    tip = r["wing_r.tip_height"]
    length = vehicle8.system.param("wing_r.l")
    np.testing.assert_allclose(tip, length * np.sin(theta), rtol=1e-12, atol=1e-12)


# -- the body ---------------------------------------------------------------------------
def _body_alone(params):
    model = fb.compile_model(fb.derive(body(params)))
    return model.with_params({"g_n": 0.0})


def test_torque_free_body_conserves_energy_and_angular_momentum(params):
    model = _body_alone(params)
    m = params["body.mass"] + 2 * params["motor.mass"]
    J = [params[f"body.J{a}"] for a in "xyz"]
    x0 = {"p_Ix": J[0] * 3.0, "p_Iy": J[1] * 0.2, "p_Iz": J[2] * -1.5, "p_My": m * 1.0,
          "p_Mz": -m * 0.5}
    r = fb.simulate(model, (0.0, 10.0), x0=x0, rtol=1e-10, atol=1e-13, n_out=501)
    assert r.success, r.message
    P = np.array([r[f"p_M{a}"] for a in "xyz"])
    L = np.array([r[f"p_I{a}"] for a in "xyz"])
    energy = (P**2).sum(0) / (2 * m) + sum(L[i] ** 2 / (2 * J[i]) for i in range(3))
    assert np.ptp(energy) / energy[0] < 1e-7
    assert np.ptp(np.linalg.norm(L, axis=0)) / np.linalg.norm(L[:, 0]) < 1e-7
    assert np.ptp(np.linalg.norm(P, axis=0)) / np.linalg.norm(P[:, 0]) < 1e-7
    assert np.ptp(r["p_Iy"]) > 1e-3  # the rotation is not trivial


def test_body_equations_match_paper_equations_3_to_8(params):
    model = _body_alone(params)
    rng = np.random.default_rng(4)
    J = np.array([params[f"body.J{a}"] for a in "xyz"])
    idx = {n: model.state_index(n) for n in ("p_Mx", "p_My", "p_Mz", "p_Ix", "p_Iy", "p_Iz")}
    for _ in range(5):
        x = rng.normal(size=model.n_states)
        f = model.rhs(x)
        P = np.array([x[idx[f"p_M{a}"]] for a in "xyz"])
        L = np.array([x[idx[f"p_I{a}"]] for a in "xyz"])
        w = L / J
        np.testing.assert_allclose([f[idx[f"p_M{a}"]] for a in "xyz"], -np.cross(w, P),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose([f[idx[f"p_I{a}"]] for a in "xyz"], -np.cross(w, L),
                                   rtol=1e-12, atol=1e-12)


def test_gravity_on_the_body_is_world_down_whatever_the_attitude(params):
    """The weight seen in body axes is R^T (0, 0, -m g): at rest, dP/dt = -m g R^T e_z."""
    model = fb.compile_model(fb.derive(body(params)))
    m = params["body.mass"] + 2 * params["motor.mass"]
    phi, theta = 0.7, -0.4
    x = np.zeros(model.n_states)
    x[model.state_index("x_phi")] = phi
    x[model.state_index("x_theta")] = theta
    f = model.rhs(x)
    zb = np.array([-np.sin(theta), np.sin(phi) * np.cos(theta), np.cos(phi) * np.cos(theta)])
    got = np.array([f[model.state_index(f"p_M{a}")] for a in "xyz"])
    np.testing.assert_allclose(got, -m * 9.81 * zb, rtol=1e-12)


# -- the whole vehicle ------------------------------------------------------------------
@pytest.mark.parametrize("per_wing, order", [(0, 17), (8, 145), (16, 273)])
def test_vehicle_order_is_core_plus_eight_per_feather(params, per_wing, order):
    v = Vehicle.build(params, feathers_per_wing=per_wing)
    assert v.system.n_states == order
    assert order - 17 == 16 * per_wing  # exactly 8 states per feather, 2 wings
    assert len(v.controllable_inputs) == 2 + 4 * per_wing
    assert len(v.disturbance_inputs) == 2 + 2 * per_wing
    if per_wing == 8:  # the paper's sizes for B's columns and C's rows
        lin = v.linearize(inputs=v.controllable_inputs, outputs=v.conjugate_outputs)
        assert lin.A.shape == (order, order)
        assert lin.B.shape == (order, 34) and lin.C.shape == (34, order)


def test_newtons_first_law_for_the_whole_flapping_vehicle(vehicle8):
    """No gravity, no air, motors flapping: the centre of mass keeps its world velocity
    and the angular momentum about it is conserved (the masses of the wings, rods,
    cranks and rotors all move relative to the torso)."""
    m = _no_air(vehicle8.model)
    st = vehicle8.system.states
    x0 = vehicle8.steady_flapping(t_warm=6.0)
    mb = m.param("body.m_torso") + 2 * m.param("body.m_motor")
    x0[st.index("p_body.Mz")] += mb * 2.0
    x0[st.index("p_body.Ix")] += m.param("body.Jx") * 5.0
    r = fb.simulate(m, (0.0, 10.0), x0=x0, n_out=1001, rtol=1e-10,
                    atol=vehicle8.atol(1e-12))
    assert r.success, r.message
    assert np.ptp(r["wing_r.theta"]) > 0.5  # the wings do flap
    v = np.array([r["cm_vx"], r["cm_vy"], r["cm_vz"]])
    h = np.array([r["H_x"], r["H_y"], r["H_z"]])
    assert np.max(np.linalg.norm(v - v[:, :1], axis=0)) < 1e-6 * np.linalg.norm(v[:, 0])
    assert np.max(np.linalg.norm(h - h[:, :1], axis=0)) < 1e-6 * np.linalg.norm(h[:, 0])
    # the torso itself does not keep its velocity: the parts push it around
    vb = np.array([r["p_body.Mz"]]) / mb
    assert np.ptp(vb) > 0.1


def test_energy_balance_with_gravity_includes_the_potential_energy(params):
    """Battery + gravity work = stored + dissipated (the bond graph's own powers), and the
    gravity sources' work is exactly minus the change of M g z_cm."""
    v = Vehicle.build(params, feathers_per_wing=1, gravity="world")
    s = v.system
    audit = fb.energy_audit(v.model, (0.0, 1.0), rtol=1e-10, atol=v.atol(1e-12), n_out=2001)
    assert audit.status == 0, audit.message
    assert audit.max_relative_residual < 1e-6
    grav = [k for k in s.source_power if k.endswith(("_gx", "_gy", "_gz"))
            or k.startswith("body.weight_")]
    assert len(grav) == 3 * (1 + 2 + 2)  # torso, two wings, two rods
    pw = ca.Function("pg", [s.x, s.u, s.t, s.p], [sum(s.source_power[k] for k in grav)])
    r = v.simulate(1.0, n_out=2001, rtol=1e-10, atol=1e-12)
    p = np.asarray(pw.map(r.t.size)(r.y, r.u, r.t[None, :], v.model.param_values)).ravel()
    work = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(r.t))])
    e_pot = r["E_pot"] - r["E_pot"][0]
    assert np.ptp(e_pot) > 1.0  # the vehicle does fall
    np.testing.assert_allclose(work, -e_pot, atol=1e-5 * np.ptp(e_pot))


def _world_accel_of_cm(v: Vehicle, model: fb.CompiledModel, x: np.ndarray, u: dict) -> np.ndarray:
    """d/dt of the centre of mass's world velocity at the state x (by the chain rule)."""
    s = v.system
    names = ["cm_vx", "cm_vy", "cm_vz"]
    idx = [s.outputs.index(n) for n in names]
    uvec = np.array(s.u0, dtype=float)
    for k, val in u.items():
        uvec[s.inputs.index(k)] = val
    jac = ca.Function("j", [s.x, s.u, s.t, s.p], [ca.jacobian(s.y[idx], s.x)])
    jx = np.asarray(jac(x, uvec, 0.0, model.param_values))
    return jx @ model.rhs(x, u)


@pytest.mark.parametrize("roll", [0.0, np.pi / 2])
def test_a_vertical_gust_is_vertical_in_the_world_frame(vehicle0, roll):
    """Vehicle at rest, motors off, no gravity, wings at a flap angle: the gust's load
    accelerates the centre of mass along R n (the right wing's normal in the world),
    with magnitude F/M. Rolled 90 deg, the vertical gust becomes a side load."""
    v = vehicle0
    m = v.model.with_params({"body.g_n": 0.0})
    st = v.system.states
    x = v.system.x0.copy()
    x[st.index("p_body.Mx")] = 0.0
    x[st.index("x_body.phi")] = roll
    x[st.index("x_mech_l.phi")] = x[st.index("x_mech_r.phi")] = 0.0  # theta at its top
    u = {"motor_l.V": 0.0, "motor_r.V": 0.0, "wing_r.gust": 10.0}
    y = m.output(x, u)
    theta = y[v.system.outputs.index("wing_r.theta")]
    assert theta > 0.4
    load = y[v.system.outputs.index("wing_r.load")]
    n_body = np.array([0.0, np.sin(theta), np.cos(theta)])  # right wing (side -1)
    rot = np.array([[1, 0, 0], [0, np.cos(roll), -np.sin(roll)], [0, np.sin(roll), np.cos(roll)]])
    n_world = rot @ n_body
    # the wind's normal component: gust * (n . world up)
    assert load == pytest.approx(m.param("wing_r.k_w") * 10.0 * n_world[2]
                                 * abs(10.0 * n_world[2]), rel=1e-9)
    mass = y[v.system.outputs.index("mass")]
    assert mass == pytest.approx(m.param("body.m_torso") + 2 * m.param("body.m_motor") + 2 * (
        m.param("wing_l.m_beam") + m.param("wing_l.m_skel") + m.param("mech_l.mr")))
    acc = _world_accel_of_cm(v, m, x, u)
    np.testing.assert_allclose(acc, load * n_world / mass, rtol=1e-6, atol=1e-9)
    if roll:
        assert abs(acc[1]) > abs(acc[2])  # mostly sideways


def test_the_gms_lowers_the_gust_load_on_the_wing(vehicle8):
    """Same vehicle, same gust field on the right side: vents open (gms = 1) against vents
    shut (gms = 0); the load law's factor (1 - open share) is what lowers it."""
    field = GustField(OneMinusCosineGust(25.0, 1.0, 5.0, t_start=0.2, hold=False),
                      speed=5.0, y_max=0.0)
    peaks = {}
    for gms in (0.0, 1.0):
        m = vehicle8.model.with_params({"wing_l.gms": gms, "wing_r.gms": gms})
        r = fb.simulate(m, (0.0, 0.8), inputs=vehicle8.field_inputs(field), n_out=401,
                        atol=vehicle8.atol())
        assert r.success, r.message
        peaks[gms] = np.max(r["wing_r.load"])
        if gms:
            share = sum(r[f"wing_r.f{i}.opening"] for i in range(1, 9)) * m.param("wing_r.a")
            assert np.max(share) > 0.05
    assert peaks[0.0] > 10.0
    assert peaks[1.0] < 0.95 * peaks[0.0]


def test_a_short_gust_field_is_not_stepped_over(vehicle0):
    """A 0.05 m gust (a 20 ms pulse) gives the same response whatever the output grid."""
    field = GustField(OneMinusCosineGust(25.0, 0.05, 5.0, t_start=0.3, hold=False),
                      speed=5.0, y_max=0.0)
    ends = []
    for n_out in (11, 3001):
        r = fb.simulate(vehicle0.model, (0.0, 0.6), inputs=vehicle0.field_inputs(field),
                        n_out=n_out, atol=vehicle0.atol(1e-10), rtol=1e-8)
        assert r.success, r.message
        ends.append(np.array([r["cm_vz"][-1], r["body.roll"][-1]]))
    ref = vehicle0.simulate(0.6, n_out=11, atol=1e-10, rtol=1e-8)  # no gust
    assert abs(ends[1][0] - ref["cm_vz"][-1]) > 0.01  # the gust did act
    np.testing.assert_allclose(ends[0], ends[1], rtol=1e-4, atol=1e-7)


def test_printed_feather_equations_have_two_rhp_poles_per_feather(params):
    """The paper's (11)-(18) as printed are unstable (a pair near +0.0095 +- 0.73j per
    feather); the feather derived from the graph is not. (The vehicle's core, linearized
    at its initial state, which is no equilibrium, has its own right-half-plane poles:
    the same in both variants.)"""
    counts = {}
    for variant in ("printed", "graph"):
        v = Vehicle.build(params, feathers_per_wing=1, feather_variant=variant)
        lin = v.linearize(inputs=["wing_r.gust"], outputs=["wing_r.load"])
        counts[variant] = lin.pole_counts()["rhp"]
        lam = lin.poles()
        pairs = lam[(lam.real > 1e-3) & (np.abs(lam.imag) > 0.1)]
        if variant == "printed":
            np.testing.assert_allclose(np.abs(pairs.imag), 0.7258, rtol=1e-3)
            np.testing.assert_allclose(pairs.real, 0.00947, rtol=1e-2)
            assert pairs.size == 4
        else:
            assert pairs.size == 0
    assert counts["printed"] - counts["graph"] == 4


def test_independent_drive_trains_lose_their_phase(params):
    """The paper's two independent motors: a tiny roll kick makes the left and right cranks
    drift apart (the free vehicle's antisymmetric instability); on one crankshaft they
    cannot."""
    drift = {}
    for sync in (False, True):
        v = Vehicle.build(params, feathers_per_wing=0, gravity="balanced", synchronized=sync)
        x = v.system.x0.copy()
        x[v.system.states.index("p_body.Ix")] = 1e-6
        r = fb.simulate(v.model, (0.0, 3.0), x0=x, n_out=301, rtol=1e-9, atol=v.atol(1e-12))
        assert r.success, r.message
        drift[sync] = float(np.max(np.abs(r["mech_l.crank_angle"] - r["mech_r.crank_angle"])))
    assert drift[True] < 1e-9
    assert drift[False] > 1e-2


def test_steady_flapping_is_mirror_symmetric_and_cached(vehicle0):
    x = vehicle0.steady_flapping(t_warm=4.0)
    st = vehicle0.system.states
    for n in ("p_body.My", "p_body.Ix", "p_body.Iz", "x_body.phi", "x_body.psi"):
        assert x[st.index(n)] == 0.0
    assert x[st.index("x_mech_l.phi")] == x[st.index("x_mech_r.phi")]
    again = vehicle0.steady_flapping(t_warm=4.0)
    np.testing.assert_array_equal(x, again)


# -- bad input --------------------------------------------------------------------------
@pytest.mark.parametrize("kw, name", [({"gravity": "moon"}, "gravity"),
                                      ({"damping_at": "wing"}, "damping_at"),
                                      ({"feather_variant": "drawn"}, "feather_variant")])
def test_unknown_vehicle_option_is_named(params, kw, name):
    with pytest.raises(ParameterError, match=name):
        Vehicle.build(params, feathers_per_wing=0, **kw)


def test_field_inputs_reject_a_plain_gust(vehicle0):
    with pytest.raises(ParameterError, match="field"):
        vehicle0.field_inputs(OneMinusCosineGust(1.0, 1.0, 5.0))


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
