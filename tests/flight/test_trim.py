"""Gliding trim and the flight modes, each test named after what it checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from featherbond.bondgraph.errors import ParameterError
from featherbond.flight import FlyingVehicle
from featherbond.flight.trim import (
    flight_modes,
    glide_trim,
    lanchester_period,
    state_at,
    trim_model,
)
from featherbond.uav import VehicleParameters


@pytest.fixture(scope="module")
def params() -> VehicleParameters:
    return VehicleParameters.load()


@pytest.fixture(scope="module")
def glider(params) -> FlyingVehicle:
    return FlyingVehicle.build(params, strips=8)


@pytest.fixture(scope="module")
def trim(glider):
    return glide_trim(glider, 8.0)


def test_glide_trim_residual_is_below_1e_8(glider, trim):
    """Steady gliding at 8 m/s: every trimmed state's derivative vanishes, the vehicle
    descends (gamma < 0) at a glide ratio of a light, draggy glider, with a small
    tail load (the centre of mass sits behind the wing's quarter chord)."""
    assert trim.converged, (trim.status, trim.residual)
    assert trim.residual < 1e-8
    assert trim.speed_m_s == pytest.approx(8.0, abs=1e-9)
    f = trim_model(glider).rhs(trim.x, trim.u)
    st = glider.system.states
    moving = {"x_body.xn", "x_body.zn"}
    for i, s in enumerate(st):
        if s not in moving:
            assert abs(f[i]) < 1e-8, s
    assert trim.gamma_rad < 0
    assert 5.0 < -1.0 / math.tan(trim.gamma_rad) < 25.0
    assert trim.alpha_rad == pytest.approx(trim.theta_rad - trim.gamma_rad, abs=1e-9)
    assert -0.3 < trim.elevator_rad < 0.0
    # lift balances the weight along the path normal: n = cos(gamma) (+ drag's share)
    lf = float(glider.model.output(trim.x, trim.u)[glider.system.outputs.index("load_factor")])
    assert lf == pytest.approx(math.cos(trim.gamma_rad) / math.cos(trim.alpha_rad), rel=0.02)


def test_trim_with_the_unsteady_lag_is_the_steady_trim(params, trim):
    """Jones' lag delays the lift, it does not change it at steady state."""
    fv = FlyingVehicle.build(params, strips=8, lag="wagner")
    r = glide_trim(fv, 8.0)
    assert r.converged and r.residual < 1e-8
    for k in ("elevator_rad", "gamma_rad", "alpha_rad"):
        assert getattr(r, k) == pytest.approx(getattr(trim, k), abs=1e-9)


def test_trim_with_eight_feathers_per_wing_converges(params):
    fv = FlyingVehicle.build(params, feathers_per_wing=8, strips=8)
    r = glide_trim(fv, 8.0)
    assert r.converged and r.residual < 1e-8
    names = {m.name for m in flight_modes(fv, r)}
    assert "feather" in names and "phugoid" in names


def _pitch_acceleration_slope(fv: FlyingVehicle, speed: float, alpha: float) -> float:
    """d(q')/d(alpha) at level attitude: > 0 is statically stable (q > 0 is nose down
    in the body's axes: x forward, y left, z up)."""
    import casadi as ca

    s, m = fv.system, fv.model
    xs = ca.SX.sym("x", s.n_states)
    jac = ca.Function("j", [xs], [ca.jacobian(m.g(xs, s.u0, 0.0, m.param_values), xs)])
    qi = s.outputs.index("q_b")
    out = []
    for a in (alpha - 0.01, alpha + 0.01):
        x = state_at(fv, (speed * math.cos(a), 0.0, -speed * math.sin(a)))
        out.append(float(np.asarray(jac(x))[qi] @ m.rhs(x)))
    return (out[1] - out[0]) / 0.02


def test_static_stability_in_pitch_with_the_tail_and_instability_without(params, glider):
    """A nose-up disturbance of the incidence pitches the tailed glider nose down (Cm_alpha
    < 0) and the tailless one further nose up: its centre of mass is behind the wing's
    quarter chord, the tail moves the neutral point behind the centre of mass."""
    tailless = FlyingVehicle.build(params, strips=8, with_tail=False)
    assert _pitch_acceleration_slope(glider, 8.0, 0.1) > 0
    assert _pitch_acceleration_slope(tailless, 8.0, 0.1) < 0


def test_classic_modes_are_named_with_their_numbers(glider, trim):
    modes = {m.name: m for m in flight_modes(glider, trim)}
    for name in ("phugoid", "short period", "Dutch roll", "roll subsidence", "spiral"):
        assert name in modes, sorted(modes)
    ph, sp = modes["phugoid"], modes["short period"]
    assert ph.period_s is not None and ph.period_s > 5 * (sp.period_s or 0.0)
    assert 0 < ph.damping_ratio < 0.3  # lightly damped
    assert sp.damping_ratio > 0.5  # well damped
    assert modes["roll subsidence"].time_constant_s > 0
    # every eigenvalue of the rigid-body modes is a root of the linearization
    lin = np.linalg.eigvals(np.asarray(glider.model.jac_x(trim.x, trim.u, 0.0,
                                                            glider.model.param_values)))
    for m in modes.values():
        for ev in m.eigenvalues:
            assert np.min(np.abs(lin - ev)) < 1e-6 * (1 + abs(ev))


def test_phugoid_tends_to_lanchester_as_the_vehicle_gets_heavy(params, glider, trim):
    """Lanchester's pi sqrt(2) V / g assumes the phugoid far slower than the pitch
    dynamics (a large mass parameter mu = 2 m / (rho S c)) and the incidence held by a
    stiff pitch. This bird is light (mu = 12) and, with the wing's downwash at the tail,
    its static margin is small (5 % of the chord): its phugoid is about twice
    Lanchester's. Thinning the air tenfold, a hundredfold and a thousandfold (mu x 10,
    x 100, x 1000, same lift coefficient at V sqrt(k)) brings the period monotonically to
    Lanchester's: within 3 % at x 100, 1 % at x 1000."""
    def ratio(fv, r):
        ph = next(m for m in flight_modes(fv, r) if m.name == "phugoid")
        return ph.period_s / lanchester_period(r.speed_m_s)

    nominal = ratio(glider, trim)
    assert nominal > 1.25  # outside 25 %: the reason is the small mass parameter
    got = []
    for k in (10.0, 100.0, 1000.0):
        fv = FlyingVehicle.build(params, strips=8,
                                 overrides={"flight.air_density": 1.225 / k})
        r = glide_trim(fv, 8.0 * math.sqrt(k))
        assert r.converged
        got.append(ratio(fv, r))
    assert nominal > got[0] > got[1] > got[2] > 1.0
    assert abs(got[1] - 1) < 0.03
    assert abs(got[2] - 1) < 0.01


def test_a_glide_below_the_stall_speed_reports_its_failure(glider):
    """At 3 m/s the strips cannot carry the weight: the result says so, with its
    residual and last iterate, never a silent number."""
    r = glide_trim(glider, 3.0, max_iter=15)
    assert not r.converged
    assert r.status in ("stalled", "max_iterations")
    assert r.residual > 1e-8
    assert r.x.shape == (glider.system.n_states,) and np.all(np.isfinite(r.x))
    assert r.as_dict()["status"] == r.status


def test_trim_rejects_bad_requests_by_name(params, glider):
    flap = FlyingVehicle.build(params, strips=2, mode="flap")
    with pytest.raises(ParameterError) as err:
        glide_trim(flap)
    assert err.value.parameter == "mode"
    with pytest.raises(ParameterError) as err:
        glide_trim(glider, -1.0)
    assert err.value.parameter == "speed"
    with pytest.raises(ParameterError) as err:
        glide_trim(glider, vents="ajar")
    assert err.value.parameter == "vents"
