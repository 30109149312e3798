"""A gust's exact expression (used by the simulator) agrees with its samples."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from featherbond.bondgraph.expr import casadi_backend, parse
from featherbond.gusts import (
    DrydenTurbulence,
    OneMinusCosineGust,
    PulseGust,
    RampGust,
    StepGust,
)


def _eval(text: str, t: np.ndarray) -> np.ndarray:
    ts = ca.SX.sym("t")
    f = ca.Function("g", [ts], [parse(text).evaluate(lambda _n: ts, casadi_backend())])
    return np.array([float(f(ti)) for ti in t])


GUSTS = [
    StepGust(3.0, t_start=0.4),
    RampGust(2.0, t_start=0.2, rise_time=0.5),
    PulseGust(-4.0, t_start=0.3, duration=0.25),
    OneMinusCosineGust(25.0, length_m=1.0, airspeed=5.0, t_start=0.5, hold=False),
    OneMinusCosineGust(25.0, length_m=1.0, airspeed=5.0, t_start=0.5, hold=True),
    OneMinusCosineGust(10.0, 2.0, 4.0).delayed(0.3) * 2.0 + StepGust(1.0, 0.7),
]


@pytest.mark.parametrize("gust", GUSTS, ids=[repr(g)[:40] for g in GUSTS])
def test_gust_expression_matches_samples(gust):
    t = np.linspace(-0.5, 2.5, 1201)
    text = gust.expression()
    assert text is not None
    np.testing.assert_allclose(_eval(text, t), gust.sample(t), rtol=1e-12, atol=1e-12)


def test_turbulence_has_no_expression_and_is_sampled():
    g = DrydenTurbulence("w", sigma=1.0, length_m=50.0, airspeed=5.0, duration=2.0, seed=1)
    assert g.expression() is None
    assert (OneMinusCosineGust(1.0, 1.0, 1.0) + g).expression() is None
