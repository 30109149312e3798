"""SpanwiseFront: stations along the span are hit in turn."""

from __future__ import annotations

import math

import numpy as np
import pytest

from featherbond.gusts import GustError, OneMinusCosineGust, SpanwiseFront, StepGust

POSITIONS = [0.05, 0.12, 0.2, 0.31, 0.4]  # m
SPEED, ORIGIN = 2.5, 0.05  # m/s, m


def test_station_i_is_hit_delay_later():
    base = OneMinusCosineGust(2.0, 0.5, 5.0, t_start=0.3)
    front = SpanwiseFront(base, POSITIONS, SPEED, origin_m=ORIGIN)
    t = np.linspace(-0.5, 2.0, 501)
    assert len(front) == len(POSITIONS)
    for i, y in enumerate(POSITIONS):
        tau = (y - ORIGIN) / SPEED
        assert front.delays[i] == pytest.approx(tau, abs=1e-15)
        np.testing.assert_allclose(front.at(i)(t), base(t - tau), rtol=0, atol=1e-15)


def test_onset_times_follow_positions():
    front = SpanwiseFront(StepGust(1.0, t_start=1.0), POSITIONS, SPEED, origin_m=ORIGIN)
    for i, y in enumerate(POSITIONS):
        onset = 1.0 + (y - ORIGIN) / SPEED
        g = front.at(i)
        assert g(onset - 1e-9) == 0.0
        assert g(onset + 1e-9) == 1.0


def test_all_returns_list_in_station_order_and_sample_stacks():
    front = SpanwiseFront(StepGust(1.0), POSITIONS, SPEED)
    gusts = front.all()
    assert isinstance(gusts, list) and len(gusts) == len(POSITIONS)
    t = np.linspace(0.0, 0.2, 21)
    stacked = front.sample(t)
    assert stacked.shape == (len(POSITIONS), t.size)
    for i, g in enumerate(gusts):
        np.testing.assert_array_equal(stacked[i], g(t))
        np.testing.assert_array_equal(front[i](t), g(t))
    gusts.pop()
    assert len(front.all()) == len(POSITIONS)  # a new list each time


def test_negative_speed_sweeps_towards_minus_y_and_infinite_speed_is_simultaneous():
    back = SpanwiseFront(StepGust(1.0), [0.0, 1.0], -2.0)
    np.testing.assert_allclose(back.delays, [0.0, -0.5])
    same = SpanwiseFront(StepGust(1.0), [0.0, 1.0, 2.0], math.inf)
    np.testing.assert_array_equal(same.delays, [0.0, 0.0, 0.0])


def test_oblique_front_trace_speed_is_airspeed_over_tan_angle():
    g = StepGust(1.0)
    f45 = SpanwiseFront.from_oblique_front(g, [0.0, 1.0], airspeed=4.0, angle_deg=45.0)
    assert f45.speed == pytest.approx(4.0)
    f30 = SpanwiseFront.from_oblique_front(g, [0.0, 1.0], airspeed=4.0, angle_deg=30.0)
    assert f30.delays[1] == pytest.approx(math.tan(math.radians(30.0)) / 4.0)
    f0 = SpanwiseFront.from_oblique_front(g, [0.0, 1.0], airspeed=4.0, angle_deg=0.0)
    np.testing.assert_array_equal(f0.delays, [0.0, 0.0])


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"speed": 0.0}, "speed"),
        ({"speed": math.nan}, "speed"),
        ({"positions_m": []}, "positions_m"),
        ({"positions_m": [0.0, math.nan]}, "positions_m"),
        ({"positions_m": ["a"]}, "positions_m"),
        ({"origin_m": math.inf}, "origin_m"),
        ({"gust": 3.0}, "gust"),
    ],
)
def test_bad_front_parameters_raise_naming_parameter(kwargs, parameter):
    args = {"gust": StepGust(1.0), "positions_m": [0.0, 0.1], "speed": 1.0}
    args.update(kwargs)
    with pytest.raises(GustError) as info:
        SpanwiseFront(**args)
    assert str(info.value).startswith(parameter)
    assert info.value.parameter == parameter


def test_bad_station_index_and_angle_raise():
    front = SpanwiseFront(StepGust(1.0), [0.0, 0.1], 1.0)
    with pytest.raises(GustError, match="^i must be"):
        front.at(2)
    with pytest.raises(GustError, match="^angle_deg"):
        SpanwiseFront.from_oblique_front(StepGust(1.0), [0.0], 4.0, 90.0)
