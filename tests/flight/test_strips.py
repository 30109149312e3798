"""Physics checks of the strip aerodynamics and the flying vehicle, each named after what
it checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph.errors import ParameterError
from featherbond.flight import FlightGeometry, FlyingVehicle, lifting_line_slope
from featherbond.flight.trim import state_at
from featherbond.uav import VehicleParameters


@pytest.fixture(scope="module")
def params() -> VehicleParameters:
    return VehicleParameters.load()


@pytest.fixture(scope="module")
def glider(params) -> FlyingVehicle:
    return FlyingVehicle.build(params, strips=8)


@pytest.fixture(scope="module")
def wings_only(params) -> FlyingVehicle:
    """The two wings with classic strip theory (one lifting-line slope on every strip)."""
    return FlyingVehicle.build(params, strips=8, with_tail=False,
                               geom=FlightGeometry(spanwise_loading="strip"))


def _out(fv: FlyingVehicle, x: np.ndarray, name: str, u: dict | None = None) -> float:
    return float(fv.model.output(x, u)[fv.system.outputs.index(name)])


def _all_gusts(fv: FlyingVehicle, value: float) -> dict[str, float]:
    return {inp: value for inp, _ in fv.strip_gust_inputs()}


def test_strip_forces_vanish_in_still_air_at_zero_relative_velocity(glider):
    """A vehicle rising at 2 m/s inside air rising at 2 m/s feels no air load; the same
    vehicle in still air does (the check is not vacuous)."""
    x = state_at(glider, (0.0, 0.0, 2.0))
    loads = ("wing_l.normal_force", "wing_r.normal_force", "tail.htail_force", "aero_power",
             "aero_Mx", "aero_My", "aero_Mz", "aero_fz")
    moving_air = _all_gusts(glider, 2.0)
    for name in loads:
        assert abs(_out(glider, x, name, moving_air)) < 1e-9, name
    assert abs(_out(glider, x, "wing_r.normal_force")) > 0.1
    x_rest = state_at(glider, (0.0, 0.0, 0.0))
    for name in loads:
        assert abs(_out(glider, x_rest, name)) < 1e-9, name


def test_every_strip_is_passive_and_its_lift_does_no_work(glider):
    """The air power ``F . w`` is >= 0 at any relative velocity, incidences up to 90 deg
    and beyond included; at a lifting incidence it is far below |F| |w| (lift is normal
    to the relative wind, only drag takes power)."""
    rng = np.random.default_rng(7)
    for _ in range(40):
        vel = rng.normal(scale=6.0, size=3)
        rates = rng.normal(scale=2.0, size=3)
        x = state_at(glider, vel, rates, pitch=rng.uniform(-1, 1), roll=rng.uniform(-1, 1))
        gust = _all_gusts(glider, float(rng.normal(scale=5.0)))
        assert _out(glider, x, "aero_power", gust) >= -1e-12
    x = state_at(glider, (7.0, 0.0, -7.0 * math.sin(0.1)))
    fz = _out(glider, x, "aero_fz")
    power = _out(glider, x, "aero_power")
    assert fz > 5.0
    assert power < 0.1 * fz * 7.0


def test_strip_theory_lift_slope_is_the_lifting_line_slope_of_the_wing(wings_only, params):
    """With ``spanwise_loading="strip"``, dF_z/d(alpha) / (q S) of the two wings at small
    incidence is a + C_D0, with a = 2 pi / (1 + 2 / AR) at AR = b^2 / S = 7.9 (about 5.0
    per rad, the reference)."""
    v, da = 7.0, 0.02
    fz = []
    for alpha in (-da, da):
        x = state_at(wings_only, (v * math.cos(alpha), 0.0, -v * math.sin(alpha)))
        fz.append(_out(wings_only, x, "aero_fz") * math.cos(alpha)
                  - 0.0 * math.sin(alpha))
    area = 2 * params["wing.chord"] * (params["wing.span"] / 2 - params["body.root_offset"])
    q = 0.5 * params["flight.air_density"] * v**2
    slope = (fz[1] - fz[0]) / (2 * da) / (q * area)
    ar = params["wing.span"] / params["wing.chord"]
    a = lifting_line_slope(ar)
    assert a == pytest.approx(5.0, abs=0.05)
    assert slope == pytest.approx(a + FlightGeometry().cd0, rel=0.01)


def test_strip_theory_roll_damping_matches_the_reference_estimate(wings_only, params):
    """With ``spanwise_loading="strip"``, L_p of the two wings at 5 m/s: the reference's
    strip-theory estimate 3.8 N m s/rad (the integral of 0.5 rho V c a y^2 over both
    wings) within 3 %, and the model's own midpoint sum over its 8 strips within 0.5 %."""
    v, dp = 5.0, 0.05
    mx = [_out(wings_only, state_at(wings_only, (v, 0.0, 0.0), (p, 0.0, 0.0)), "aero_Mx")
          for p in (-dp, dp)]
    lp = -(mx[1] - mx[0]) / (2 * dp)
    rho, c = params["flight.air_density"], params["wing.chord"]
    y_r, l = params["body.root_offset"], params["wing.span"] / 2 - params["body.root_offset"]
    a = lifting_line_slope(params["wing.span"] / c) + FlightGeometry().cd0
    m = 8
    ys = y_r + (np.arange(m) + 0.5) / m * l
    midpoint = 2 * 0.5 * rho * v * c * a * float(np.sum(ys**2)) * l / m
    assert lp == pytest.approx(midpoint, rel=5e-3)
    assert lp == pytest.approx(3.8, rel=0.03)


def test_energy_balance_holds_with_aerodynamic_power(params):
    """Gliding from 5 m/s under gravity: the sources' work (gravity, wind, the crank
    clamp) equals stored + dissipated, the strips' dissipation included, to 1e-6."""
    fv = FlyingVehicle.build(params, strips=4)
    x0 = state_at(fv, (5.0, 0.0, -0.5))
    audit = fb.energy_audit(fv.model, (0.0, 1.0), x0=x0, rtol=1e-10, atol=fv.atol(1e-12),
                            n_out=1001)
    assert audit.status == 0, audit.message
    assert audit.max_relative_residual < 1e-6
    assert audit.dissipated[-1] > 0.1  # the air takes real power


def test_energy_balance_holds_with_the_unsteady_lag_in_a_gust(params):
    """The same balance with Jones' lag on every strip and a vertical gust (the wind
    sources do work)."""
    fv = FlyingVehicle.build(params, strips=4, lag="wagner")
    x0 = state_at(fv, (5.0, 0.0, -0.5))
    gust = {k: "2.0*sin(3*t)" for k, _ in fv.strip_gust_inputs()}
    audit = fb.energy_audit(fv.model, (0.0, 1.0), x0=x0, inputs=gust, rtol=1e-10,
                            atol=fv.atol(1e-12), n_out=1001)
    assert audit.status == 0, audit.message
    assert audit.max_relative_residual < 1e-6


def test_newtons_first_law_with_the_air_off_in_flapping_flight(params):
    """No gravity, no air (density 1e-30 of its value), motors flapping the strip wings:
    the centre of mass keeps its world velocity and the angular momentum about it is
    conserved."""
    fv = FlyingVehicle.build(params, strips=4, mode="flap", gravity=False)
    m = fv.model.with_params({k: fv.model.param(k) * 1e-30 for k in fv.model.params
                              if k.endswith(".rho") and not k.startswith("mech")})
    st = fv.system.states
    x0 = np.array(fv.system.x0, dtype=float)
    x0[st.index("p_body.Mz")] += 0.3
    x0[st.index("p_body.Ix")] += 0.01
    r = fb.simulate(m, (0.0, 3.0), x0=x0, n_out=301, rtol=1e-10, atol=fv.atol(1e-12))
    assert r.success, r.message
    assert np.ptp(r["wing_r.theta"]) > 0.2  # the wings do move (spinning up from rest)
    v = np.array([r["cm_vx"], r["cm_vy"], r["cm_vz"]])
    h = np.array([r["H_x"], r["H_y"], r["H_z"]])
    assert np.max(np.linalg.norm(v - v[:, :1], axis=0)) < 1e-6 * np.linalg.norm(v[:, 0])
    assert np.max(np.linalg.norm(h - h[:, :1], axis=0)) < 1e-6 * np.linalg.norm(h[:, 0])


def test_feather_vents_unload_the_strips_they_cover(params):
    """With every feather's opening forced, the strips lose area_fraction of their load;
    with gms = 0 nothing changes (the vents held shut)."""
    fv = FlyingVehicle.build(params, feathers_per_wing=2, strips=4)
    x = state_at(fv, (7.0, 0.0, -0.7))
    base = _out(fv, x, "wing_r.normal_force")
    assert base > 1.0
    st = fv.system.states
    opened = x.copy()
    for s in ("wing_r.f1", "wing_r.f2"):  # the flaps far past their full-open point
        opened[st.index(f"q_{s}.coil_spring")] = 1.0
    assert _out(fv, opened, "wing_r.f1.opening") == pytest.approx(1.0, abs=1e-6)
    share = params["feather.area_fraction"]
    assert _out(fv, opened, "wing_r.normal_force") == pytest.approx((1 - share) * base,
                                                                    rel=1e-5)
    assert _out(fv, opened, "wing_l.normal_force") == pytest.approx(base, rel=1e-9)
    shut = fv.model.with_params({"wing_r.gms": 0.0})
    y = shut.output(opened)[fv.system.outputs.index("wing_r.normal_force")]
    assert y == pytest.approx(base, rel=1e-9)


@pytest.mark.parametrize("kw, name", [({"strips": 0}, "strips"), ({"strips": 2.5}, "strips"),
                                      ({"feathers_per_wing": -1}, "feathers_per_wing"),
                                      ({"mode": "hover"}, "mode"), ({"lag": "theodorsen"}, "lag"),
                                      ({"hold_angle": 1.2}, "hold_angle")])
def test_nonphysical_flight_options_get_a_named_error(params, kw, name):
    with pytest.raises(ParameterError) as err:
        FlyingVehicle.build(params, **kw)
    assert err.value.parameter == name


@pytest.mark.parametrize("kw, name", [({"tail_arm": -0.1}, "tail_arm"),
                                      ({"stall_deg": 95.0}, "stall_deg"),
                                      ({"cd0": float("nan")}, "cd0")])
def test_nonphysical_geometry_gets_a_named_error(kw, name):
    with pytest.raises(ParameterError) as err:
        FlightGeometry(**kw)
    assert err.value.parameter == name


def test_lifting_line_slope_rejects_a_nonphysical_aspect_ratio():
    with pytest.raises(ParameterError):
        lifting_line_slope(0.0)
    assert lifting_line_slope(1e9) == pytest.approx(2 * math.pi, rel=1e-6)
