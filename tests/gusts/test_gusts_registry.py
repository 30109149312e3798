"""make_gust: building gusts from plain dictionaries."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from featherbond.gusts import (
    DrydenTurbulence,
    Gust,
    GustError,
    OneMinusCosineGust,
    PulseGust,
    RampGust,
    StepGust,
    SumGust,
    VonKarmanTurbulence,
    ZeroGust,
    gust_kinds,
    low_altitude_parameters,
    make_gust,
)

T = np.linspace(-1.0, 6.0, 141)

SPECS: list[tuple[dict[str, Any], Gust]] = [
    ({"kind": "step", "amplitude": 2.0, "t_start": 1.0}, StepGust(2.0, 1.0)),
    ({"kind": "ramp", "amplitude": 2.0, "t_start": 1.0, "rise_time": 0.5}, RampGust(2, 1, 0.5)),
    ({"kind": "pulse", "amplitude": 1.0, "t_start": 0.5, "duration": 1.0}, PulseGust(1, 0.5, 1)),
    (
        {"kind": "one_minus_cosine", "amplitude": 25, "length_m": 10, "airspeed": 5},
        OneMinusCosineGust(25.0, 10.0, 5.0),
    ),
    (
        {"kind": "one_minus_cosine", "amplitude": 1, "length_m": 2, "airspeed": 4, "hold": False},
        OneMinusCosineGust(1.0, 2.0, 4.0, hold=False),
    ),
    (
        {
            "kind": "dryden",
            "component": "w",
            "sigma": 1.0,
            "length_m": 10.0,
            "airspeed": 5.0,
            "duration": 6.0,
            "dt": 0.01,
            "seed": 3,
        },
        DrydenTurbulence("w", 1.0, 10.0, 5.0, 6.0, 0.01, 3),
    ),
    (
        {
            "kind": "von_karman",
            "component": "u",
            "sigma": 1.0,
            "length_m": 10.0,
            "airspeed": 5.0,
            "duration": 6.0,
            "dt": 0.01,
            "seed": 3,
        },
        VonKarmanTurbulence("u", 1.0, 10.0, 5.0, 6.0, 0.01, 3),
    ),
    ({"kind": "zero"}, ZeroGust()),
]


@pytest.mark.parametrize(("spec", "expected"), SPECS, ids=[s["kind"] for s, _ in SPECS])
def test_make_gust_builds_the_named_kind(spec, expected):
    g = make_gust(spec)
    assert type(g) is type(expected)
    np.testing.assert_array_equal(g(T), expected(T))


def test_make_gust_named_in_brief_reaches_amplitude():
    g = make_gust({"kind": "one_minus_cosine", "amplitude": 25, "length_m": 10, "airspeed": 5})
    assert g(1.0) == pytest.approx(12.5) and g(2.0) == pytest.approx(25.0)


def test_make_gust_turbulence_from_altitude_and_intensity():
    g = make_gust(
        {
            "kind": "dryden",
            "component": "u",
            "altitude_m": 30.0,
            "intensity": "moderate",
            "airspeed": 5.0,
            "duration": 2.0,
        }
    )
    p = low_altitude_parameters(30.0, "moderate")
    assert isinstance(g, DrydenTurbulence)
    assert g.sigma == p.sigma_u and g.length_m == p.length_u_m
    light = make_gust(
        {
            "kind": "von_karman",
            "component": "w",
            "altitude_m": 30.0,
            "airspeed": 5.0,
            "duration": 2.0,
        }
    )
    assert light.sigma == pytest.approx(low_altitude_parameters(30.0, "light").sigma_w)


def test_make_gust_sum_of_specs():
    g = make_gust(
        {
            "kind": "sum",
            "terms": [
                {"kind": "step", "amplitude": 1.0},
                {"kind": "pulse", "amplitude": 2.0, "t_start": 1, "duration": 1},
            ],
        }
    )
    assert isinstance(g, SumGust)
    np.testing.assert_array_equal(g(np.array([0.5, 1.5, 2.5])), [1.0, 3.0, 1.0])


def test_gust_kinds_lists_all_required_kinds():
    kinds = gust_kinds()
    for k in ("step", "ramp", "pulse", "one_minus_cosine", "dryden", "von_karman"):
        assert k in kinds


def test_unknown_kind_raises_naming_it_and_listing_valid_kinds():
    with pytest.raises(GustError) as info:
        make_gust({"kind": "sharknado", "amplitude": 1})
    msg = str(info.value)
    assert "'sharknado'" in msg
    for k in ("step", "ramp", "pulse", "one_minus_cosine", "dryden", "von_karman"):
        assert k in msg


def test_unknown_key_raises_naming_it_and_listing_valid_keys():
    with pytest.raises(GustError) as info:
        make_gust({"kind": "step", "amplitude": 1.0, "amplitdue": 2.0})
    msg = str(info.value)
    assert "'amplitdue'" in msg and "amplitude" in msg and "t_start" in msg
    assert info.value.parameter == "amplitdue"


def test_missing_key_and_missing_kind_raise():
    with pytest.raises(GustError, match="missing key 'rise_time'"):
        make_gust({"kind": "ramp", "amplitude": 1.0, "t_start": 0.0})
    with pytest.raises(GustError, match="no 'kind'"):
        make_gust({"amplitude": 1.0})
    with pytest.raises(GustError, match="must be a dict"):
        make_gust(["step"])  # type: ignore[arg-type]


def test_turbulence_spec_mixing_altitude_and_sigma_raises():
    base = {"kind": "dryden", "component": "w", "airspeed": 5.0, "duration": 2.0}
    with pytest.raises(GustError, match="sigma"):
        make_gust({**base, "altitude_m": 20.0, "sigma": 1.0})
    with pytest.raises(GustError, match="missing key 'length_m'"):
        make_gust({**base, "sigma": 1.0})
    with pytest.raises(GustError, match="intensity"):
        make_gust({**base, "sigma": 1.0, "length_m": 3.0, "intensity": "light"})


def test_bad_values_in_spec_raise_naming_parameter():
    with pytest.raises(GustError) as info:
        make_gust({"kind": "one_minus_cosine", "amplitude": 1, "length_m": -10, "airspeed": 5})
    assert info.value.parameter == "length_m" and "-10" in str(info.value)
