"""run_study: sweeps on a LocalCluster, on an existing cluster and serially; failures; resume."""

from __future__ import annotations

import math
import textwrap

import pandas as pd
import pytest

from featherbond.studies import (
    StudyError,
    case_id,
    completed_ids,
    load_study,
    parse_study,
    read_record,
    run_study,
)
from featherbond.studies.store import case_file
from featherbond.studies.toy import peak_displacement

TOY = "featherbond.studies.toy:damped_oscillator"


def toy_study(vary, fixed=None, metrics=("peak", "energy"), case=TOY, name="toy"):
    return parse_study(
        {"study": {"name": name, "case": case, "metrics": list(metrics)},
         "fixed": dict(fixed or {}), "vary": vary}
    )


# mass <= 0 fails; everything else succeeds
MIXED = {
    "mass": [-1.0, 0.0, 1.0, 2.0],
    "stiffness": [1.0, 4.0],
    "damping": [0.0, 0.5],
}


@pytest.fixture(scope="module")
def cluster_sweep(tmp_path_factory):
    """One sweep of 16 toy cases (8 with mass <= 0) on a LocalCluster of 2 workers."""
    out = tmp_path_factory.mktemp("cluster_sweep")
    study = toy_study(MIXED, fixed={"amplitude": 2.0})
    summary = run_study(study, out, n_workers=2, progress=False)
    return study, out, summary


def expected_peak(params):
    return peak_displacement(params["mass"], params["stiffness"], params["damping"],
                             params["amplitude"])


def test_local_cluster_sweep_metrics_match_the_analytic_formula(cluster_sweep):
    study, out, summary = cluster_sweep
    assert (summary.scheduler, summary.n_workers) == ("local", 2)
    assert (summary.n_total, summary.n_skipped) == (16, 0)
    frame = pd.read_parquet(out / "results.parquet")
    ok = frame[frame["status"] == "ok"]
    assert len(ok) == 8
    for row in ok.to_dict("records"):
        peak = expected_peak(row)
        assert row["peak"] == pytest.approx(peak, rel=1e-12)
        assert row["energy"] == pytest.approx(0.5 * row["stiffness"] * peak**2, rel=1e-12)
        assert row["worker"].startswith("tcp://127.0.0.1:")


def test_local_cluster_sweep_writes_one_parquet_row_and_one_record_per_case(cluster_sweep):
    study, out, summary = cluster_sweep
    frame = pd.read_parquet(out / "results.parquet")
    assert list(frame["case_id"]) == [c.id for c in study.cases()]
    assert {"mass", "stiffness", "damping", "amplitude", "peak", "energy", "status",
            "message"} <= set(frame.columns)
    assert completed_ids(out) == {c.id for c in study.cases()}
    assert summary.results == out / "results.parquet"


def test_failing_case_is_recorded_as_failed_with_its_message_and_others_succeed(cluster_sweep):
    study, out, summary = cluster_sweep
    assert (summary.n_ok, summary.n_failed) == (8, 8)
    frame = pd.read_parquet(out / "results.parquet")
    bad = frame[frame["mass"] <= 0]
    good = frame[frame["mass"] > 0]
    assert set(bad["status"]) == {"failed"} and set(good["status"]) == {"ok"}
    for row in bad.to_dict("records"):
        assert row["message"] == f"ValueError: mass must be positive, got {row['mass']!r}"
        assert math.isnan(row["peak"]) and math.isnan(row["energy"])
    assert set(good["message"]) == {""}
    record = read_record(case_file(out, bad["case_id"].iloc[0]))
    assert "Traceback" in record["traceback"] and "damped_oscillator" in record["traceback"]


def test_serial_run_gives_the_same_results_as_the_cluster(cluster_sweep, tmp_path):
    study, out, _ = cluster_sweep
    summary = run_study(study, tmp_path, scheduler="serial", progress=False)
    assert (summary.scheduler, summary.n_ok, summary.n_failed) == ("serial", 8, 8)
    serial = pd.read_parquet(tmp_path / "results.parquet")
    cluster = pd.read_parquet(out / "results.parquet")
    columns = ["case_id", "peak", "energy", "status", "message"]
    pd.testing.assert_frame_equal(serial[columns], cluster[columns])


def test_existing_cluster_is_used_through_its_address(tmp_path):
    from distributed import LocalCluster

    study = toy_study({"stiffness": [1.0, 2.0, 3.0]})
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                      host="127.0.0.1", dashboard_address=None) as cluster:
        summary = run_study(study, tmp_path, scheduler=cluster.scheduler_address,
                            progress=False)
        assert summary.scheduler == cluster.scheduler_address
        assert summary.n_ok == 3
        # the cluster is not ours: it must still be alive
        assert len(cluster.scheduler_info["workers"]) == 1
        with pytest.raises(StudyError, match="no_such_module"):
            run_study(toy_study({"x": [1, 2]}, case="no_such_module:f"), tmp_path / "bad",
                      scheduler=cluster.scheduler_address, progress=False)
    assert completed_ids(tmp_path / "bad") == set()
    frame = pd.read_parquet(tmp_path / "results.parquet")
    assert len(frame) == 3
    for row in frame.to_dict("records"):
        assert row["peak"] == pytest.approx(peak_displacement(1.0, row["stiffness"], 0.1, 1.0))


def test_unimportable_case_raises_study_error_and_records_nothing(tmp_path):
    study = toy_study({"x": [1, 2]}, case="featherbond.studies.toy:no_such_function")
    with pytest.raises(StudyError) as info:
        run_study(study, tmp_path, scheduler="serial", progress=False)
    assert info.value.key == "study.case"
    assert "no_such_function" in str(info.value)
    assert completed_ids(tmp_path) == set()


def test_missing_metric_fails_the_case_naming_the_metric(tmp_path):
    study = toy_study({"stiffness": [1.0]}, metrics=("peak", "lift"))
    summary = run_study(study, tmp_path, scheduler="serial", progress=False)
    assert (summary.n_ok, summary.n_failed) == (0, 1)
    record = read_record(case_file(tmp_path, study.cases()[0].id))
    assert record["status"] == "failed"
    assert "missing metric 'lift'" in record["message"]
    assert record["metrics"]["peak"] == pytest.approx(peak_displacement(1.0, 1.0, 0.1, 1.0))
    assert record["metrics"]["lift"] is None


def test_resume_runs_only_the_cases_without_a_record(tmp_path):
    log = tmp_path / "runs.log"
    small = toy_study({"stiffness": [1.0, 2.0]}, fixed={"run_log": str(log)})
    big = toy_study({"stiffness": [1.0, 2.0, 3.0, 4.0]}, fixed={"run_log": str(log)})
    first = run_study(small, tmp_path / "out", scheduler="serial", progress=False)
    second = run_study(big, tmp_path / "out", scheduler="serial", progress=False)
    third = run_study(big, tmp_path / "out", scheduler="serial", progress=False)
    assert (first.n_ok, second.n_skipped, second.n_ok, third.n_skipped, third.n_run) == (
        2, 2, 2, 4, 0)
    assert log.read_text().split() == [c.id for c in big.cases()]
    assert len(pd.read_parquet(tmp_path / "out" / "results.parquet")) == 4


def test_retry_failed_reruns_only_the_failed_cases(tmp_path):
    log = tmp_path / "runs.log"
    study = toy_study({"mass": [-1.0, 1.0]}, fixed={"run_log": str(log)})
    run_study(study, tmp_path / "out", scheduler="serial", progress=False)
    again = run_study(study, tmp_path / "out", scheduler="serial", progress=False,
                      retry_failed=True)
    assert (again.n_skipped, again.n_failed, again.n_ok) == (1, 1, 0)
    bad = case_id({"run_log": str(log), "mass": -1.0})
    good = case_id({"run_log": str(log), "mass": 1.0})
    assert log.read_text().split() == [bad, good, bad]


def test_case_that_kills_its_worker_is_failed_without_rerun_and_others_succeed(
    tmp_path, monkeypatch
):
    module = tmp_path / "crashing_case.py"
    module.write_text(textwrap.dedent("""
        import os, time

        def case(params):
            with open(params["log"], "a") as fh:
                fh.write(f"{params['x']}\\n")
            time.sleep(0.05)
            if params["x"] == 2:
                os._exit(3)  # the worker process dies
            return {"y": 2.0 * params["x"]}
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # for the spawned worker processes
    log = tmp_path / "calls.log"
    study = toy_study({"x": list(range(6))}, fixed={"log": str(log)}, metrics=("y",),
                      case="crashing_case:case")
    summary = run_study(study, tmp_path / "out", n_workers=2, progress=False)
    assert (summary.n_ok, summary.n_failed, summary.n_lost) == (5, 1, 0)
    frame = pd.read_parquet(tmp_path / "out" / "results.parquet").set_index("x")
    assert frame.loc[2, "status"] == "failed"
    assert "worker died" in frame.loc[2, "message"]
    assert frame.drop(index=2)["y"].tolist() == [0.0, 2.0, 6.0, 8.0, 10.0]
    calls = log.read_text().split()
    assert sorted(calls) == sorted(str(x) for x in range(6))  # each case ran exactly once


def test_study_file_path_is_accepted_and_study_json_is_written(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        f'[study]\nname = "p"\ncase = "{TOY}"\nmetrics = ["peak"]\n[vary]\nstiffness = [2.0]\n'
    )
    summary = run_study(path, tmp_path / "out", scheduler="serial", progress=False)
    assert summary.n_ok == 1 and summary.complete
    assert load_study(path).cases()[0].id in completed_ids(tmp_path / "out")
    assert (tmp_path / "out" / "study.json").exists()


def test_command_line_runs_serially_and_reports_study_errors_with_exit_code_2(tmp_path, capsys):
    from featherbond.studies.runner import main

    good = tmp_path / "good.toml"
    good.write_text(
        f'[study]\nname = "g"\ncase = "{TOY}"\nmetrics = ["peak"]\n[vary]\nmass = [1.0, -1.0]\n'
    )
    assert main([str(good), "--out", str(tmp_path / "out"), "--scheduler", "serial",
                 "--no-progress"]) == 0
    assert "g: 2 cases, 0 skipped, 1 ok, 1 failed" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text('[study]\nname = "b"\ncase = "a:b"\nmetrics = ["m"]\n[vary]\nx = []\n')
    assert main([str(bad), "--out", str(tmp_path / "bad"), "--scheduler", "serial"]) == 2
    err = capsys.readouterr().err
    assert "bad.toml, line 6, key 'vary.x'" in err and "empty" in err
