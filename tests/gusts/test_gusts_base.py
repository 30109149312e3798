"""The Gust base class: evaluation contract and the delay / scale / sum combinators."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from featherbond.bondgraph.errors import BondGraphError, ParameterError
from featherbond.gusts import (
    Gust,
    GustError,
    OneMinusCosineGust,
    PulseGust,
    RampGust,
    StepGust,
    SumGust,
    ZeroGust,
)


def test_gust_is_abstract():
    with pytest.raises(TypeError):
        Gust()  # type: ignore[abstract]


@pytest.mark.parametrize("shape", [(), (7,), (3, 4)])
def test_call_returns_float64_with_shape_of_t(shape):
    g = RampGust(2.0, 0.0, 1.0)
    t = np.full(shape, 0.25) if shape else 0.25
    out = g(t)
    assert np.shape(out) == shape
    assert np.asarray(out).dtype == np.float64
    np.testing.assert_allclose(out, 0.5)


def test_scalar_call_returns_numpy_float_and_accepts_ints_and_lists():
    g = StepGust(1.5, t_start=1.0)
    assert isinstance(g(2), np.float64) and g(2) == 1.5
    np.testing.assert_array_equal(g([0, 1, 2]), [0.0, 1.5, 1.5])


def test_sample_always_returns_array():
    g = StepGust(1.0)
    s = g.sample(3.0)
    assert isinstance(s, np.ndarray) and s.shape == () and s.dtype == np.float64
    assert g.sample([1.0, -1.0]).tolist() == [1.0, 0.0]


def test_delayed_shifts_later_in_time():
    g = OneMinusCosineGust(2.0, 3.0, 6.0, t_start=0.2)
    tau = 0.75
    d = g.delayed(tau)
    t = np.linspace(-1.0, 3.0, 401)
    np.testing.assert_allclose(d(t), g(t - tau), rtol=0, atol=0)
    assert d(0.2 + tau - 1e-9) == 0.0
    assert d(0.2 + tau + 0.5) > 0.0


def test_delayed_twice_adds_delays_and_negative_delay_advances():
    g = StepGust(1.0, t_start=1.0)
    assert g.delayed(0.5).delayed(0.25)(1.74) == 0.0
    assert g.delayed(0.5).delayed(0.25)(1.75) == 1.0
    assert g.delayed(-1.0)(0.0) == 1.0
    assert g.delayed(-1.0)(-0.01) == 0.0


def test_scaled_multiplies_velocity():
    g = RampGust(2.0, 0.0, 1.0)
    t = np.linspace(-0.5, 2.0, 11)
    np.testing.assert_allclose(g.scaled(-1.5)(t), -1.5 * g(t))
    np.testing.assert_allclose((3.0 * g)(t), 3.0 * g(t))
    np.testing.assert_allclose((g * 3.0)(t), 3.0 * g(t))
    np.testing.assert_allclose((-g)(t), -g(t))


def test_sum_of_two_gusts_adds_pointwise():
    g1 = StepGust(1.0, t_start=0.5)
    g2 = PulseGust(2.0, t_start=1.0, duration=1.0)
    t = np.array([0.0, 0.6, 1.2, 2.5])
    np.testing.assert_allclose((g1 + g2)(t), [0.0, 1.0, 3.0, 1.0])
    np.testing.assert_allclose((g1 - g2)(t), [0.0, 1.0, -1.0, 1.0])
    np.testing.assert_allclose(sum([g1, g2, g1])(t), 2 * g1(t) + g2(t))


def test_nested_sums_flatten():
    a, b, c = StepGust(1.0), StepGust(2.0), StepGust(4.0)
    s = (a + b) + c
    assert isinstance(s, SumGust) and len(s.terms) == 3
    assert s(1.0) == 7.0


def test_adding_a_non_gust_is_a_type_error():
    with pytest.raises(TypeError):
        StepGust(1.0) + 2.0  # type: ignore[operator]


def test_zero_gust_is_zero_everywhere():
    t = np.linspace(-5, 5, 11)
    assert np.all(ZeroGust()(t) == 0.0)


def test_combinators_reject_bad_factors_naming_them():
    g = StepGust(1.0)
    with pytest.raises(GustError, match="tau"):
        g.delayed(math.nan)
    with pytest.raises(GustError, match="^k must be finite"):
        g.scaled(math.inf)
    with pytest.raises(GustError, match=r"gusts\[1\]"):
        SumGust([g, 3.0])  # type: ignore[list-item]


def test_gust_error_belongs_to_engine_hierarchy():
    assert issubclass(GustError, ParameterError)
    assert issubclass(GustError, BondGraphError)
    assert issubclass(GustError, ValueError)


def test_gusts_pickle_round_trip_to_identical_values():
    g = (StepGust(1.0, 0.3) + OneMinusCosineGust(2.0, 1.0, 4.0, hold=False)).delayed(0.1)
    g2 = pickle.loads(pickle.dumps(g))
    t = np.linspace(-1, 2, 301)
    np.testing.assert_array_equal(g2(t), g(t))


def test_evaluation_is_pure_in_call_order():
    g = OneMinusCosineGust(2.0, 1.0, 4.0).delayed(0.2) + RampGust(1.0, 0.0, 0.3)
    t = np.linspace(0, 1, 51)
    first = g(t)
    backwards = np.array([g(ti) for ti in t[::-1]])[::-1]
    np.testing.assert_array_equal(first, backwards)
    np.testing.assert_array_equal(g(t), first)


def test_nan_time_gives_nan_for_every_kind_of_gust():
    t = np.array([0.5, np.nan, 2.0])
    for g in (StepGust(1.0), RampGust(1.0, 0.0, 1.0), PulseGust(1.0, 0.0, 1.0), ZeroGust()):
        out = g(t)
        assert np.isnan(out[1]) and not np.isnan(out[0]) and not np.isnan(out[2])
