"""Benchmark section ``sweep``: a 200-case study on Dask with 1 and 2 workers (runs
``benchmarks/sweep_bench.py`` and folds its JSON into the one table).

Goals: 2 workers at least 1.7x the throughput of one; per-case overhead in a worker
under 10 % of the same case run alone in-process.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent.parent))

from run import REPO, Context, section, worker_env  # type: ignore[import-not-found]  # noqa: E402


@section("sweep", "200-case Dask sweep: throughput with 1 and 2 workers, per-case overhead")
def sweep_section(ctx: Context) -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sweep.json"
        cmd = [ctx.python, str(REPO / "benchmarks" / "sweep_bench.py"), "--out", str(out),
               "--repeats", str(max(1, ctx.args.repeats))]
        proc = subprocess.run(cmd, capture_output=True, text=True,
                              env=worker_env([str(REPO / "src")]))
        if proc.returncode != 0 or not out.exists():
            last = (proc.stderr.strip().splitlines() or ["?"])[-1][:150]
            return [ctx.row("sweep", "featherbond", 200, None, f"failed: {last}")]
        data = json.loads(out.read_text())
    rows = []
    serial = data["serial"]
    rows.append(ctx.row("sweep", "serial", data["n_cases"], None, "ok",
                        simulate=serial["run_s_median"]))
    for k, c in data["clusters"].items():
        rows.append(ctx.row("sweep", f"dask {k} worker(s)", data["n_cases"], None,
                            f"ok: {c['throughput']:.1f} cases/s, overhead "
                            f"{100 * c.get('overhead_in_worker', 0.0):+.1f} %",
                            simulate=c["run_s_median"]))
    sp = data.get("speedup_2w_over_1w")
    ctx.goals.append({"section": "sweep", "goal": "2 workers >= 1.7x one worker",
                      "met": None if sp is None else sp >= 1.7,
                      "value": "not measured" if sp is None else f"{sp:.2f}x", "note": ""})
    over = data["clusters"].get("2", {}).get("overhead_in_worker")
    ctx.goals.append({"section": "sweep", "goal": "per-case overhead < 10 %",
                      "met": None if over is None else over < 0.10,
                      "value": "not measured" if over is None else f"{100 * over:+.1f} %",
                      "note": "2 workers, median case time in the cluster vs alone serially"})
    return rows
