"""Flight cases in sweeps: ``featherbond.studies.flight_case:flight_case`` on the local
Dask cluster, its example study file, and its honest failures."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest

from featherbond.bondgraph.errors import ParameterError, SimulationError
from featherbond.cli import main
from featherbond.studies import load_study, parse_study, run_study
from featherbond.studies.flight_case import flight_case

ROOT = Path(__file__).resolve().parents[2]
SMALL = {"strips": 2, "lag": "none", "duration_s": 1.0, "gust_start_s": 0.2}
METRICS = ["deviation_z_m", "roll_rad", "load_factor_peak", "root_moment_peak_Nm",
           "mitigation_pct", "roll_rad_mitigation_pct", "load_mitigation_pct"]


def test_a_two_case_flight_sweep_runs_on_the_local_dask_cluster(tmp_path):
    """Feathers 0 and 1 in the same swept front: both cases finish on two workers; the
    featherless one mitigates nothing, both roll, and each row is the case function's own
    result (the sweep adds nothing and loses nothing)."""
    study = parse_study({"study": {"name": "flight2",
                                   "case": "featherbond.studies.flight_case:flight_case",
                                   "metrics": METRICS},
                         "fixed": {**SMALL, "gust_kind": "front", "gust_amplitude": 1.0},
                         "vary": {"feathers_per_wing": [0, 1]}})
    summary = run_study(study, tmp_path, n_workers=2, progress=False)
    assert (summary.scheduler, summary.n_ok, summary.n_failed) == ("local", 2, 0)
    df = pd.read_parquet(tmp_path / "results.parquet").set_index("feathers_per_wing")
    assert list(df["status"]) == ["ok", "ok"]
    assert df.loc[0, "mitigation_pct"] == 0.0 and df.loc[0, "load_mitigation_pct"] == 0.0
    assert (df["roll_rad"] > 1e-2).all() and (df["load_factor_peak"] > 1.0).all()
    direct = flight_case({**SMALL, "gust_kind": "front", "gust_amplitude": 1.0,
                          "feathers_per_wing": 1})
    for k in METRICS:
        assert df.loc[1, k] == pytest.approx(direct[k], rel=1e-9), k


def test_the_example_flight_study_file_loads_with_its_nine_cases():
    study = load_study(ROOT / "examples" / "studies" / "flight_gusts.toml")
    assert study.case == "featherbond.studies.flight_case:flight_case"
    assert len(study.cases()) == 9
    # every fixed and varied parameter is a flight case parameter
    from featherbond.studies.flight_case import flight_case_from
    for c in study.cases():
        flight_case_from(c.params)


def test_a_flight_case_below_the_stall_fails_with_its_trim_status():
    with pytest.raises(SimulationError, match="trim stalled|trim max_iterations"):
        flight_case({**SMALL, "feathers_per_wing": 0, "speed": 3.0})


def test_a_flight_sweep_records_a_stalled_trim_as_a_failed_case(tmp_path, capsys):
    spec = tmp_path / "stall.toml"
    spec.write_text(
        '[study]\nname = "stall"\ncase = "featherbond.studies.flight_case:flight_case"\n'
        'metrics = ["deviation_z_m"]\n[fixed]\nstrips = 2\nlag = "none"\nduration_s = 1.0\n'
        'feathers_per_wing = 0\n[vary]\nspeed = [3.0]\n', encoding="utf-8")
    rc = main(["sweep", str(spec), "--scheduler", "serial", "--out", str(tmp_path / "out"),
               "--no-progress"])
    assert rc == 0  # failed cases are results
    df = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert list(df["status"]) == ["failed"] and "trim" in df["message"][0]
    assert math.isnan(df["deviation_z_m"][0])


def test_an_unknown_flight_case_parameter_is_named():
    with pytest.raises(ParameterError, match="gust_amplitud") as err:
        flight_case({"gust_amplitud": 1.0})
    assert err.value.parameter == "gust_amplitud"
