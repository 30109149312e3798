"""Gusts in flight: the frame of the wind, the symmetries of the response, its linearity,
the turbulence's seeds and the named errors of bad gust input. Each test is named after
the case it checks; small vehicles (2 strips per wing, at most 1 feather) and short runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from featherbond.bondgraph.errors import ParameterError
from featherbond.flight import FlyingVehicle
from featherbond.flight.case import PEAK_KEYS, FlightCase, build_vehicle, run_case
from featherbond.flight.trim import state_at
from featherbond.gusts import GustField, make_gust

LOADS = ("aero_fz", "aero_Mx", "aero_My", "aero_Mz", "root_moment_l", "root_moment_r",
         "aero_power")
SMALL = {"strips": 2, "lag": None, "duration_s": 1.2, "gust_start_s": 0.2}


@pytest.fixture(scope="module")
def glider() -> FlyingVehicle:
    return FlyingVehicle.build(strips=2)


@pytest.fixture(scope="module")
def feathered() -> FlyingVehicle:
    return build_vehicle(FlightCase(feathers_per_wing=1, **SMALL))


@pytest.fixture(scope="module")
def bare() -> FlyingVehicle:
    return build_vehicle(FlightCase(feathers_per_wing=0, **SMALL))


def _world_up_in_body(roll: float, pitch: float) -> np.ndarray:
    # zb = R^T e_z with the body's theta = -pitch (y left, z up)
    return np.array([math.sin(pitch), math.sin(roll) * math.cos(pitch),
                     math.cos(roll) * math.cos(pitch)])


def _out(fv: FlyingVehicle, x: np.ndarray, u: dict | None = None) -> np.ndarray:
    y = fv.model.output(x, u)
    return np.array([y[fv.system.outputs.index(n)] for n in LOADS])


def test_a_vertical_wind_loads_a_banked_pitched_vehicle_as_its_opposite_world_velocity(
        glider):
    """At 0.5 rad of bank and 0.3 rad of pitch, a world vertical wind W at every strip
    gives the loads of the same vehicle in still air with its velocity shifted by -W along
    the world vertical (Galileo). Shifting it along the body's z axis instead gives other
    loads: the wind input is the world's vertical, not the body's."""
    roll, pitch, w = 0.5, 0.3, 2.0
    v, rates = np.array([8.0, 0.5, -1.0]), (0.2, -0.1, 0.3)
    x = state_at(glider, v, rates, pitch=pitch, roll=roll)
    updraft = {inp: w for inp, _ in glider.strip_gust_inputs()}
    loaded = _out(glider, x, updraft)
    boosted = _out(glider, state_at(glider, v - w * _world_up_in_body(roll, pitch), rates,
                                    pitch=pitch, roll=roll))
    np.testing.assert_allclose(loaded, boosted, rtol=1e-10, atol=1e-10)
    body_z = _out(glider, state_at(glider, v - w * np.array([0.0, 0.0, 1.0]), rates,
                                   pitch=pitch, roll=roll))
    assert np.max(np.abs(body_z - loaded)) > 1.0


def test_flight_in_a_uniform_updraft_field_is_still_air_flight_boosted_by_the_wind(glider):
    """Sampled through ``field_inputs`` at every strip's world position, a uniform world
    updraft of 2 m/s: the banked vehicle's attitude history is that of the vehicle in
    still air started with the wind taken off its velocity, and its height gains W t."""
    roll, pitch, w = 0.5, 0.3, 2.0
    v, rates = np.array([8.0, 0.5, -1.0]), (0.2, -0.1, 0.3)
    x = state_at(glider, v, rates, pitch=pitch, roll=roll)
    x_still = state_at(glider, v - w * _world_up_in_body(roll, pitch), rates, pitch=pitch,
                       roll=roll)
    field = GustField(make_gust({"kind": "step", "amplitude": w, "t_start": -50.0}), speed=8.0)
    r = glider.simulate(0.5, inputs=glider.field_inputs(field), x0=x, rtol=1e-9, atol=1e-11)
    r0 = glider.simulate(0.5, x0=x_still, rtol=1e-9, atol=1e-11)
    assert r.success and r0.success
    for name in ("body.roll", "body.pitch", "cm_x", "cm_y"):
        assert np.max(np.abs(r[name] - r0[name])) < 1e-7, name
    assert np.max(np.abs(r["cm_z"] - r0["cm_z"] - w * r.t)) < 1e-7
    assert np.max(np.abs(r["body.roll"] - r["body.roll"][0])) > 1e-2  # it does manoeuvre


def test_a_symmetric_gust_rolls_nothing_and_mirrored_fronts_roll_oppositely(feathered):
    """The vehicle is mirror-symmetric: a 1-cosine met by both wings at once leaves roll
    and sideslip at rounding level; a front swept at +45 deg (right wing first) rolls it,
    and the front swept at -45 deg rolls it by exactly the mirrored history."""
    sym: dict = {}
    d = run_case(FlightCase(feathers_per_wing=1, gust_amplitude=2.0, **SMALL), sym,
                 vehicle=feathered)["gust"]
    for tag in ("with_gms", "without_gms"):
        assert d[tag]["roll_rad"] < 1e-9 and d[tag]["deviation_y_m"] < 1e-9
        assert d[tag]["deviation_z_m"] > 0.05
    right: dict = {}
    left: dict = {}
    dr = run_case(FlightCase(feathers_per_wing=1, gust_kind="front", sweep_deg=45.0,
                             **SMALL), right, vehicle=feathered)["gust"]
    dl = run_case(FlightCase(feathers_per_wing=1, gust_kind="front", sweep_deg=-45.0,
                             **SMALL), left, vehicle=feathered)["gust"]
    for tag in ("with_gms", "without_gms"):
        assert dr[tag]["roll_rad"] > 1e-2
        roll = right[f"roll_{tag}"]
        np.testing.assert_allclose(left[f"roll_{tag}"], -roll, atol=1e-6 * np.max(np.abs(roll)))
        np.testing.assert_allclose(left[f"dz_{tag}"], right[f"dz_{tag}"], atol=1e-8)
        for k in PEAK_KEYS:
            assert dl[tag][k] == pytest.approx(dr[tag][k], rel=1e-5, abs=1e-9), k
    # the front holds: the vehicle rises with the air, farther than in the 1-cosine
    assert dr["without_gms"]["deviation_z_m"] > d["without_gms"]["deviation_z_m"]


def test_a_small_gust_response_is_linear_in_its_amplitude_and_odd_in_its_sign(bare):
    """Without feathers (the GMS then changes nothing: with and without are the same
    runs) and far from the stall, the response to 0.05, 0.1 and -0.1 m/s 1-cosine gusts
    scales with the amplitude and changes sign with it (to the flight's own curvature)."""
    runs = {}
    for a in (0.05, 0.1, -0.1):
        s: dict = {}
        g = run_case(FlightCase(feathers_per_wing=0, gust_amplitude=a, **SMALL), s,
                     vehicle=bare)["gust"]
        assert g["with_gms"] == g["without_gms"]
        assert all(v in (0.0, None) for v in g["mitigation"].values())
        runs[a] = (g["with_gms"], s)
    p1, s1 = runs[0.05]
    p2, s2 = runs[0.1]
    pm, sm = runs[-0.1]
    for k in ("deviation_z_m", "load_factor_increment_peak"):
        assert p2[k] / p1[k] == pytest.approx(2.0, rel=0.01), k
        assert pm[k] == pytest.approx(p2[k], rel=0.02), k
    dz = s2["dz_with_gms"]
    peak = np.max(np.abs(dz))
    assert np.max(np.abs(sm["dz_with_gms"] + dz)) < 0.02 * peak
    assert np.max(np.abs(2 * s1["dz_with_gms"] - dz)) < 0.01 * peak


def test_one_seed_of_turbulence_is_one_sample_and_several_seeds_give_their_mean(feathered):
    """Dryden turbulence is a random process: one seed is reported as one sample, two as
    the mean of the two samples (with their spread); each sample is reproducible (seed 1
    alone is the second sample of seeds 0 and 1) and the two seeds differ."""
    base = {"feathers_per_wing": 1, "gust_kind": "dryden", **SMALL}
    one = run_case(FlightCase(seed=1, **base), vehicle=feathered)["gust"]
    two = run_case(FlightCase(seed=0, seeds=2, **base), vehicle=feathered)["gust"]
    assert "one sample" in one["statistic"] and one["seeds"] == [1]
    assert two["statistic"] == "mean over 2 seeds" and two["seeds"] == [0, 1]
    s0, s1 = two["samples"]
    for tag in ("with_gms", "without_gms"):
        for k in PEAK_KEYS:
            assert one["samples"][0][tag][k] == pytest.approx(s1[tag][k], rel=1e-9), k
        for k in PEAK_KEYS:
            assert two[tag][k] == pytest.approx(0.5 * (s0[tag][k] + s1[tag][k]), rel=1e-12)
            assert two["spread"][tag][k] == pytest.approx(
                abs(s0[tag][k] - s1[tag][k]) / math.sqrt(2), rel=1e-9)
        assert s0[tag]["deviation_z_m"] != pytest.approx(s1[tag]["deviation_z_m"], rel=1e-3)
        assert one["spread"][tag]["deviation_z_m"] is None


def test_von_karman_turbulence_flies_with_its_status_and_a_stated_statistic(feathered):
    g = run_case(FlightCase(feathers_per_wing=1, gust_kind="von_karman",
                            turbulence_intensity="light", **SMALL), vehicle=feathered)["gust"]
    assert g["with_gms"]["status"] == "ok" and g["without_gms"]["status"] == "ok"
    assert g["with_gms"]["deviation_z_m"] > 0 and "one sample" in g["statistic"]
    assert "von_karman" in g["field"] and "light" in g["field"]


def test_the_vehicle_of_another_case_is_refused_by_name(bare):
    with pytest.raises(ParameterError, match="vehicle") as err:
        run_case(FlightCase(feathers_per_wing=1, **SMALL), vehicle=bare)
    assert err.value.parameter == "vehicle"


@pytest.mark.parametrize("kw, name", [
    ({"gust_kind": "gale"}, "gust_kind"),
    ({"sweep_deg": 90.0}, "sweep_deg"),
    ({"gust_side": "up"}, "gust_side"),
    ({"seeds": 0}, "seeds"),
    ({"seed": -1}, "seed"),
    ({"gust_kind": "dryden", "turbulence_intensity": "strong"}, "intensity"),
    ({"gust_kind": "dryden", "altitude_m": -5.0}, "altitude_m"),
    ({"gust_amplitude": math.nan}, "gust_amplitude"),
    ({"gust_length_m": 0.0}, "gust_length_m"),
    ({"duration_s": -1.0}, "duration_s"),
])
def test_bad_gust_input_gets_a_named_error(kw, name):
    with pytest.raises(ParameterError, match=name) as err:
        FlightCase(**kw)
    assert err.value.parameter == name
