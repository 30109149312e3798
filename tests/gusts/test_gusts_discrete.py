"""Discrete gusts: step, ramp, pulse and the MIL-F-8785C 1-cosine profile."""

from __future__ import annotations

import math

import numpy as np
import pytest

from featherbond.gusts import (
    DrydenTurbulence,
    GustError,
    OneMinusCosineGust,
    PulseGust,
    RampGust,
    StepGust,
    ZeroGust,
)

VM, DM, V, T0 = 3.0, 2.0, 4.0, 0.5  # m/s, m, m/s, s


def one_minus_cosine_reference(t: float, hold: bool) -> float:
    """The MIL-F-8785C formula written out point by point, independently of the class."""
    x = V * (t - T0)
    if x < 0.0:
        return 0.0
    if hold:
        if x <= DM:
            return VM / 2.0 * (1.0 - math.cos(math.pi * x / DM))
        return VM
    if x <= 2.0 * DM:
        return VM / 2.0 * (1.0 - math.cos(2.0 * math.pi * x / (2.0 * DM)))
    return 0.0


@pytest.mark.parametrize("hold", [True, False])
def test_one_minus_cosine_matches_formula_at_many_points(hold):
    g = OneMinusCosineGust(VM, DM, V, t_start=T0, hold=hold)
    t = np.linspace(-1.0, T0 + 3.0 * DM / V, 1001)
    expected = np.array([one_minus_cosine_reference(ti, hold) for ti in t])
    np.testing.assert_allclose(g(t), expected, rtol=0, atol=1e-12)


def test_one_minus_cosine_is_zero_before_start():
    g = OneMinusCosineGust(VM, DM, V, t_start=T0)
    t = np.linspace(-10.0, T0, 50, endpoint=False)
    assert np.all(g(t) == 0.0)
    assert g(T0) == 0.0


def test_one_minus_cosine_hold_reaches_and_keeps_peak():
    g = OneMinusCosineGust(VM, DM, V, t_start=T0, hold=True)
    t_peak = T0 + DM / V
    assert g(t_peak) == pytest.approx(VM, abs=1e-12)
    assert g(T0 + 0.5 * DM / V) == pytest.approx(VM / 2.0, abs=1e-12)
    after = np.linspace(t_peak, t_peak + 100.0, 200)
    np.testing.assert_array_equal(g(after), np.full_like(after, VM))
    assert g.duration == pytest.approx(DM / V)


def test_one_minus_cosine_full_returns_to_zero_over_two_lengths():
    g = OneMinusCosineGust(VM, DM, V, t_start=T0, hold=False)
    assert g(T0 + DM / V) == pytest.approx(VM, abs=1e-12)  # peak at dm
    assert g(T0 + 2.0 * DM / V) == pytest.approx(0.0, abs=1e-12)
    after = np.linspace(T0 + 2.0 * DM / V + 1e-9, 100.0, 100)
    assert np.all(g(after) == 0.0)
    assert g.duration == pytest.approx(2.0 * DM / V)


def test_one_minus_cosine_default_start_and_hold():
    g = OneMinusCosineGust(25.0, 10.0, 5.0)
    assert g.hold is True and g.t_start == 0.0
    assert g(-0.1) == 0.0
    assert g(1.0) == pytest.approx(12.5)
    assert g(2.0) == pytest.approx(25.0)
    assert g(50.0) == 25.0


def test_step_gust_values():
    g = StepGust(2.5, t_start=1.0)
    np.testing.assert_array_equal(
        g(np.array([-1.0, 0.999, 1.0, 1.001, 1e6])), [0, 0, 2.5, 2.5, 2.5]
    )
    assert StepGust(-1.0)(0.0) == -1.0


def test_ramp_gust_values():
    g = RampGust(4.0, t_start=1.0, rise_time=2.0)
    t = np.array([0.0, 1.0, 1.5, 2.0, 3.0, 10.0])
    np.testing.assert_allclose(g(t), [0.0, 0.0, 1.0, 2.0, 4.0, 4.0], atol=1e-15)


def test_pulse_gust_values_are_left_closed_right_open():
    g = PulseGust(-3.0, t_start=2.0, duration=0.5)
    t = np.array([1.99, 2.0, 2.25, 2.4999, 2.5, 3.0])
    np.testing.assert_array_equal(g(t), [0.0, -3.0, -3.0, -3.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("factory", "parameter", "bad"),
    [
        (lambda v: OneMinusCosineGust(1.0, v, 5.0), "length_m", -3.0),
        (lambda v: OneMinusCosineGust(1.0, v, 5.0), "length_m", 0.0),
        (lambda v: OneMinusCosineGust(1.0, 2.0, v), "airspeed", 0.0),
        (lambda v: OneMinusCosineGust(1.0, 2.0, v), "airspeed", -5.0),
        (lambda v: OneMinusCosineGust(v, 2.0, 5.0), "amplitude", math.inf),
        (lambda v: OneMinusCosineGust(v, 2.0, 5.0), "amplitude", math.nan),
        (lambda v: OneMinusCosineGust(1.0, 2.0, 5.0, t_start=v), "t_start", math.nan),
        (lambda v: OneMinusCosineGust(1.0, 2.0, 5.0, hold=v), "hold", "yes"),
        (lambda v: StepGust(v), "amplitude", math.nan),
        (lambda v: StepGust(v), "amplitude", "3"),
        (lambda v: RampGust(1.0, 0.0, v), "rise_time", 0.0),
        (lambda v: RampGust(1.0, 0.0, v), "rise_time", -1.0),
        (lambda v: PulseGust(1.0, 0.0, v), "duration", -0.5),
        (lambda v: PulseGust(v, 0.0, 1.0), "amplitude", -math.inf),
    ],
)
def test_bad_discrete_parameters_raise_naming_parameter(factory, parameter, bad):
    with pytest.raises(GustError) as info:
        factory(bad)
    message = str(info.value)
    assert message.startswith(parameter)
    assert repr(bad) in message or str(bad) in message
    assert info.value.parameter == parameter
    assert isinstance(info.value, ValueError)


# -- breakpoints and shortest features (what a simulator restarts at and bounds its step by)


@pytest.mark.parametrize("gust, bps, feature", [
    (StepGust(2.0, 1.0), (1.0,), None),
    (RampGust(2.0, 1.0, 0.5), (1.0, 1.5), 0.5),
    (PulseGust(2.0, 1.0, 0.01), (1.0, 1.01), 0.01),
    (OneMinusCosineGust(3.0, 2.0, 10.0, t_start=1.0), (1.0, 1.2), 0.2),
    (OneMinusCosineGust(3.0, 2.0, 10.0, t_start=1.0, hold=False), (1.0, 1.4), 0.2),
    (ZeroGust(), (), None),
])
def test_discrete_gust_states_its_breakpoints_and_shortest_feature(gust, bps, feature):
    np.testing.assert_allclose(gust.breakpoints(), bps, rtol=1e-12)
    assert gust.shortest_feature() == (None if feature is None else pytest.approx(feature))


@pytest.mark.parametrize("gust", [StepGust(2.0, 1.0), PulseGust(2.0, 1.0, 0.01),
                                  RampGust(2.0, 1.0, 0.5)])
def test_the_value_or_slope_changes_at_each_breakpoint(gust):
    # the one-sided slopes differ at a breakpoint (a jump shows as a huge slope)
    h = 1e-7
    for b in gust.breakpoints():
        left = (gust(b - h) - gust(b - 2 * h)) / h
        right = (gust(b + 2 * h) - gust(b + h)) / h
        jump = abs(gust(b + h) - gust(b - h))
        assert jump > 1e-3 or abs(right - left) > 1e-3


def test_combinators_carry_breakpoints_and_features():
    p = PulseGust(1.0, 1.0, 0.01)
    r = RampGust(1.0, 2.0, 0.5)
    np.testing.assert_allclose(p.delayed(0.5).breakpoints(), (1.5, 1.51))
    assert p.scaled(3.0).breakpoints() == p.breakpoints()
    total = p + r
    np.testing.assert_allclose(total.breakpoints(), (1.0, 1.01, 2.0, 2.5))
    assert total.shortest_feature() == pytest.approx(0.01)
    assert (StepGust(1.0) + ZeroGust()).shortest_feature() is None


def test_turbulence_feature_is_its_sample_spacing():
    d = DrydenTurbulence("w", 1.0, 50.0, 10.0, duration=2.0, dt=0.02, seed=0, t_start=0.5)
    assert d.shortest_feature() == pytest.approx(0.02)
    assert d.breakpoints() == (pytest.approx(0.5), pytest.approx(d.t_end))
