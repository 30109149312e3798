"""The result store: atomic case records, completed ids, the results table."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from featherbond.studies import collect, completed_ids, parse_study, read_record, write_record
from featherbond.studies.store import (
    StoreLockedError,
    case_file,
    failed_ids,
    lock_out,
    make_record,
    remove_stale_temp_files,
)

STUDY = parse_study(
    {
        "study": {"name": "s", "case": "featherbond.studies.toy:damped_oscillator",
                  "metrics": ["peak", "energy"]},
        "fixed": {"mass": 1.0},
        "vary": {"stiffness": [1.0, 2.0, 4.0]},
    }
)


def record_for(case, status="ok", **metrics):
    values = {"peak": 1.0, "energy": 2.0, **metrics} if status == "ok" else {}
    message = "" if status == "ok" else "ValueError: mass must be positive"
    return make_record(case.id, case.params, values, status, message, 0.01, "w1")


def test_write_record_leaves_only_the_final_file_with_the_record(tmp_path):
    case = STUDY.cases()[0]
    path = write_record(tmp_path, record_for(case))
    assert path == case_file(tmp_path, case.id)
    assert [p.name for p in path.parent.iterdir()] == [f"{case.id}.json"]
    data = read_record(path)
    assert data["params"] == case.params
    assert data["metrics"] == {"peak": 1.0, "energy": 2.0}
    assert (data["status"], data["worker"], data["wall_s"]) == ("ok", "w1", 0.01)
    assert json.loads(path.read_text())["id"] == case.id


def test_write_record_replaces_an_existing_record(tmp_path):
    case = STUDY.cases()[0]
    write_record(tmp_path, record_for(case, status="failed"))
    write_record(tmp_path, record_for(case, peak=7.0))
    assert read_record(case_file(tmp_path, case.id))["metrics"]["peak"] == 7.0
    assert len(list(case_file(tmp_path, case.id).parent.iterdir())) == 1


def test_completed_ids_ignore_temporary_files_of_interrupted_writes(tmp_path):
    cases = STUDY.cases()
    write_record(tmp_path, record_for(cases[0]))
    write_record(tmp_path, record_for(cases[1], status="failed"))
    stale = case_file(tmp_path, cases[2].id).parent / f".{cases[2].id}.x1y2.tmp"
    stale.write_text('{"id": "trunc')
    assert completed_ids(tmp_path) == {cases[0].id, cases[1].id}
    assert failed_ids(tmp_path) == {cases[1].id}
    assert remove_stale_temp_files(tmp_path) == 1
    assert not stale.exists()
    assert completed_ids(tmp_path / "nothing-here") == set()


def test_collect_writes_one_row_per_case_with_param_and_metric_columns(tmp_path):
    cases = STUDY.cases()
    for case in cases[:2]:
        write_record(tmp_path, record_for(case, peak=case.params["stiffness"]))
    write_record(tmp_path, record_for(cases[2], status="failed"))
    frame = collect(tmp_path, STUDY)
    assert list(frame.columns) == [
        "case_id", "mass", "stiffness", "peak", "energy", "status", "message", "wall_s", "worker"
    ]
    assert list(frame["case_id"]) == [c.id for c in cases]
    assert list(frame["stiffness"]) == [1.0, 2.0, 4.0]
    assert list(frame["status"]) == ["ok", "ok", "failed"]
    assert frame["peak"].iloc[:2].tolist() == [1.0, 2.0]
    assert math.isnan(frame["peak"].iloc[2])
    assert "mass must be positive" in frame["message"].iloc[2]
    table = pd.read_parquet(tmp_path / "results.parquet")
    pd.testing.assert_frame_equal(table, frame, check_dtype=False)


def test_collect_with_a_study_keeps_only_its_cases_and_without_keeps_all(tmp_path):
    cases = STUDY.cases()
    for case in cases:
        write_record(tmp_path, record_for(case))
    other = make_record("0123456789ab", {"x": 1}, {"y": 3.0}, "ok")
    write_record(tmp_path, other)
    assert len(collect(tmp_path, STUDY, write=False)) == 3
    everything = collect(tmp_path, write=False)
    assert len(everything) == 4
    assert {"x", "y", "stiffness", "peak"} <= set(everything.columns)
    assert not (tmp_path / "results.parquet").exists()


def test_second_run_on_the_same_output_directory_is_refused(tmp_path):
    with lock_out(tmp_path):
        with pytest.raises(StoreLockedError, match="another run"):
            with lock_out(tmp_path):
                pass
    with lock_out(tmp_path):  # released again
        pass
