"""GustField: a gust profile laid out as a frozen world-frame field."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from featherbond.gusts import DrydenTurbulence, GustError, GustField, OneMinusCosineGust


def _one_cos() -> OneMinusCosineGust:
    return OneMinusCosineGust(25.0, 1.0, 5.0, t_start=0.5, hold=False)


def test_a_point_flying_at_the_field_speed_meets_the_profile_in_time():
    g = _one_cos()
    f = GustField(g, speed=5.0)
    t = np.linspace(0.0, 1.5, 301)
    np.testing.assert_allclose(f(5.0 * t, 0.0, t), g(t), rtol=0, atol=1e-12)


def test_the_field_is_frozen_in_still_air():
    """Without convection the wind at a fixed place does not change with time."""
    f = GustField(_one_cos(), speed=5.0)
    x = np.linspace(0.0, 8.0, 81)
    np.testing.assert_array_equal(f(x, 0.3, 0.0), f(x, 0.3, 7.0))


def test_convection_carries_the_pattern_downwind():
    f = GustField(_one_cos(), speed=5.0, convection=2.0)
    x = np.linspace(0.0, 8.0, 81)
    np.testing.assert_allclose(f(x + 2.0 * 1.5, 0.0, 1.5), f(x, 0.0, 0.0), atol=1e-12)


def test_a_swept_front_reaches_negative_y_first():
    """tau = (x - tan(sweep) y)/V: a station at y = -0.5 meets the front 0.5 tan/V earlier."""
    f = GustField(_one_cos(), speed=5.0, sweep_deg=45.0)
    t = np.linspace(0.0, 1.5, 1501)
    right, left = f(5.0 * t, -0.5, t), f(5.0 * t, 0.5, t)
    first = lambda w: t[np.argmax(w > 0)]  # noqa: E731
    assert first(left) - first(right) == pytest.approx(2 * 0.5 * math.tan(math.radians(45)) / 5.0,
                                                       abs=2e-3)


def test_spanwise_bounds_make_a_one_sided_field():
    f = GustField(_one_cos(), speed=5.0, y_max=0.0, edge=0.01)
    assert f(3.0, -0.5, 0.0) == pytest.approx(12.5, rel=1e-9)  # tau = 0.6: mid-rise
    assert abs(f(3.0, 0.5, 0.0)) < 1e-12
    assert f(3.0, 0.0, 0.0) == pytest.approx(6.25, rel=1e-9)  # half on the edge


@pytest.mark.parametrize("gust", [_one_cos(),
                                  DrydenTurbulence.from_altitude("w", 50.0, "moderate", 5.0,
                                                                 duration=4.0, dt=0.01, seed=3)])
def test_the_casadi_field_equals_the_numpy_field(gust):
    f = GustField(gust, speed=5.0, sweep_deg=20.0, y_min=-0.8)
    xs, ys, ts = (ca.SX.sym(n) for n in ("x", "y", "t"))
    fn = ca.Function("w", [xs, ys, ts], [f.casadi(xs, ys, ts)])
    rng = np.random.default_rng(1)
    for _ in range(20):
        x, y, t = rng.uniform(0, 12), rng.uniform(-1, 1), rng.uniform(0, 2)
        assert float(fn(x, y, t)) == pytest.approx(float(f(x, y, t)), rel=1e-6, abs=1e-9)


def test_breakpoints_and_step_bound_follow_the_profile():
    f = GustField(_one_cos(), speed=5.0, sweep_deg=45.0)
    assert f.time_breakpoints(0.0, 0.0) == pytest.approx((0.5, 0.9))
    # a station at y = -0.5 meets it 0.1 s earlier
    assert f.time_breakpoints(0.0, -0.5) == pytest.approx((0.4, 0.8))
    assert f.max_step() == pytest.approx(0.5 * _one_cos().shortest_feature())


@pytest.mark.parametrize("kw, name", [({"speed": -1.0}, "speed"),
                                      ({"speed": 5.0, "convection": 6.0}, "speed"),
                                      ({"speed": 5.0, "sweep_deg": 95.0}, "sweep_deg"),
                                      ({"speed": 5.0, "y_min": 1.0, "y_max": 0.0}, "y_min"),
                                      ({"speed": 5.0, "y_max": 0.0, "edge": 0.0}, "edge")])
def test_bad_field_parameters_are_named(kw, name):
    with pytest.raises(GustError) as exc:
        GustField(_one_cos(), **kw)
    assert exc.value.parameter == name


def test_a_field_needs_a_gust():
    with pytest.raises(GustError, match="gust"):
        GustField(lambda t: 0.0, speed=5.0)  # type: ignore[arg-type]
