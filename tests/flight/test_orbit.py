"""Flapping flight as a periodic orbit: shooting and Floquet multipliers."""

from __future__ import annotations

import numpy as np
import pytest

from featherbond.bondgraph.errors import ParameterError
from featherbond.flight import FlyingVehicle
from featherbond.flight.orbit import flapping_vehicle, periodic_orbit


@pytest.fixture(scope="module")
def orbit():
    fv = flapping_vehicle(strips=4)
    return fv, periodic_orbit(fv, 9.0)


def test_flapping_orbit_closes_after_one_period_at_the_asked_speed(orbit):
    """x(T) = x(0) (crank angles one turn on) to 1e-8 and mean forward speed 9 m/s, with
    the motor voltage and the elevator as unknowns; re-simulating the orbit with the
    ordinary integrator closes it too."""
    fv, r = orbit
    assert r.converged, (r.status, r.residual, r.history)
    assert r.residual < 1e-8
    assert 0.3 < r.period_s < 3.0
    assert r.voltage_V > 0
    res = fv.simulate(r.period_s, x0=r.x0, n_out=3, rtol=1e-10, atol=1e-12,
                      inputs={"tail.elevator": r.elevator_rad, "motor_l.V": r.voltage_V,
                              "motor_r.V": r.voltage_V})
    st = fv.system.states
    xf = res.y[:, -1]
    for i, s in enumerate(st):
        if s in ("x_body.xn", "x_body.yn", "x_body.zn", "x_body.psi"):
            continue
        want = r.x0[i] + (2 * np.pi if s.startswith("x_mech_") else 0.0)
        assert xf[i] == pytest.approx(want, abs=1e-5 * (1 + abs(want))), s
    assert (xf[st.index("x_body.xn")] - r.x0[st.index("x_body.xn")]) / r.period_s == \
        pytest.approx(9.0, rel=1e-5)
    # the forward velocity swings over the flapping cycle around the mean
    assert np.ptp(r.forward_velocity) > 0.05
    assert r.forward_velocity[0] == pytest.approx(r.forward_velocity[-1], abs=1e-5)


def test_an_autonomous_orbit_has_a_floquet_multiplier_at_one(orbit):
    """The phase of a motor-driven (autonomous) orbit is neutral: one multiplier is 1."""
    _, r = orbit
    assert np.min(np.abs(r.multipliers - 1.0)) < 1e-4
    k = int(np.argmin(np.abs(r.multipliers - 1.0)))
    assert r.multiplier_groups[k] == "drive"
    assert r.max_multiplier == pytest.approx(
        np.max(np.abs(np.delete(r.multipliers, k))), rel=1e-12)


def test_the_orbit_needs_a_flapping_vehicle(params=None):
    fv = FlyingVehicle.build(strips=2)
    with pytest.raises(ParameterError) as err:
        periodic_orbit(fv, 9.0)
    assert err.value.parameter == "mode"
