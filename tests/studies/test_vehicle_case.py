"""The vehicle sweep case and the best-feathers analysis."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from featherbond.bondgraph.errors import ParameterError
from featherbond.studies.analysis import best_feathers
from featherbond.studies.vehicle_case import build_gust, gust_case


def test_vehicle_case_mitigation_is_relative_to_the_same_gust_without_gms():
    case = {"feathers_per_wing": 2, "t_end": 1.0, "gust_start": 0.2, "warm_up_s": 2.0}
    out = gust_case(case)
    base = gust_case({**case, "gms": 0, "baseline": False})
    assert out["solver_status"] == 0
    assert out["mitigation_pct"] == pytest.approx(100 * (1 - out["peak_z_m"] / base["peak_z_m"]))
    assert out["peak_load_N"] < base["peak_load_N"]
    assert out["gms_energy_J"] > 0  # the amplifiers work (with vents shut too)


def test_vehicle_case_unknown_parameter_is_named():
    with pytest.raises(ParameterError, match="gust_amplitud"):
        gust_case({"gust_amplitud": 3.0})


def test_vehicle_case_rejects_nonphysical_vehicle_value_by_name():
    with pytest.raises(ParameterError, match="wing.mass"):
        gust_case({"wing.mass": -1.0, "t_end": 0.5})


def test_case_gust_one_minus_cosine_peaks_at_amplitude():
    g = build_gust({"gust_amplitude": 20.0, "gust_length_m": 1.0, "gust_start": 0.5}, 5.0, 3.0)
    t = np.linspace(0, 3, 3001)
    assert np.max(g(t)) == pytest.approx(20.0, rel=1e-6)
    assert g(0.4) == 0.0 and g(2.0) == 0.0  # the full pulse lasts 2 d_m / V = 0.4 s


def test_best_feathers_finds_maximum_and_knee():
    df = pd.DataFrame({"feathers_per_wing": [1, 2, 4, 8, 1, 2, 4, 8],
                       "gust_amplitude": [25.0] * 4 + [15.0] * 4,
                       "mitigation_pct": [10, 19.5, 20, 18, 5, 6, 9, 8],
                       "status": ["ok"] * 8})
    rows = {r["gust_amplitude"]: r for r in best_feathers(df)}
    assert rows[25.0]["best_feathers"] == 4 and rows[25.0]["knee_feathers"] == 2
    assert rows[15.0]["best_feathers"] == 4 and rows[15.0]["knee_feathers"] == 4


def test_vehicle_case_without_feathers_mitigates_nothing():
    out = gust_case({"feathers_per_wing": 0, "t_end": 1.0, "gust_start": 0.2, "warm_up_s": 2.0})
    assert out["mitigation_pct"] == 0.0 and out["load_mitigation_pct"] == 0.0
    assert out["peak_load_N"] > 1.0  # the gust did load the wing
