"""Resume after SIGKILL: no case lost, none recorded twice, no completed case run again."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pandas as pd
import pytest

from featherbond.studies import completed_ids, load_study

N_CASES = 20
KILL_AFTER = 4  # case files present before the kill

STUDY = """\
[study]
name = "slow"
case = "featherbond.studies.toy:damped_oscillator"
metrics = ["peak", "energy"]

[fixed]
sleep_s = 0.3
run_log = "{log}"

[vary]
stiffness = {{ start = 1.0, stop = {n}.0, num = {n} }}
"""

pytestmark = pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX signals")


def group_members(pgid: int) -> list[int]:
    """Live (non-zombie) processes of a process group, from /proc; [] if unknown."""
    members = []
    for entry in Path("/proc").iterdir() if Path("/proc").is_dir() else []:
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        state, group = fields[0], int(fields[2])
        if group == pgid and state != "Z":
            members.append(int(entry.name))
    return members


def wait_for_group_to_exit(pgid: int, timeout: float = 20.0) -> None:
    """Wait until the killed run's worker processes are gone; force them after ``timeout``."""
    deadline = time.monotonic() + timeout
    while group_members(pgid) and time.monotonic() < deadline:
        time.sleep(0.05)
    if group_members(pgid):
        try:
            os.killpg(pgid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        time.sleep(0.5)


def test_sweep_killed_by_sigkill_resumes_without_losing_or_rerunning_cases(tmp_path):
    log = tmp_path / "run.log"
    spec = tmp_path / "slow.toml"
    spec.write_text(STUDY.format(log=log, n=N_CASES))
    out = tmp_path / "out"
    study = load_study(spec)
    all_ids = {c.id for c in study.cases()}
    assert len(all_ids) == N_CASES
    command = [sys.executable, "-m", "featherbond.studies.runner", str(spec), "--out", str(out),
               "--workers", "2", "--no-progress"]

    # 1. start the sweep; SIGKILL it once a few, but not all, cases are recorded
    with open(tmp_path / "first.stderr", "wb") as err:
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=err,
                                start_new_session=True)
        try:
            deadline = time.monotonic() + 120
            while len(completed_ids(out)) < KILL_AFTER:
                assert proc.poll() is None, "the first run ended before it could be killed"
                assert time.monotonic() < deadline, "the first run recorded too few cases"
                time.sleep(0.02)
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        wait_for_group_to_exit(proc.pid)
    assert proc.returncode == -signal.SIGKILL
    done_before = completed_ids(out)
    assert KILL_AFTER <= len(done_before) < N_CASES
    assert not (out / "results.parquet").exists()
    first_log = log.read_text().split()
    assert set(done_before) <= set(first_log)
    assert max(Counter(first_log).values()) == 1  # no case ran twice within the first run

    # 2. rerun the same command to completion
    second = subprocess.run(command, capture_output=True, text=True, timeout=180)
    assert second.returncode == 0, second.stderr
    assert f"cases, {len(done_before)} skipped, " in second.stdout
    assert f" skipped, {N_CASES - len(done_before)} ok, 0 failed" in second.stdout

    # every case recorded exactly once, none lost
    names = sorted(p.name for p in (out / "cases").iterdir())
    assert names == sorted(f"{i}.json" for i in all_ids)
    frame = pd.read_parquet(out / "results.parquet")
    assert sorted(frame["case_id"]) == sorted(all_ids)
    assert frame["case_id"].is_unique
    assert set(frame["status"]) == {"ok"}

    # no case completed before the kill was run again; each of the others ran once
    second_log = log.read_text().split()[len(first_log):]
    assert not set(second_log) & done_before
    assert Counter(second_log) == Counter(all_ids - done_before)
