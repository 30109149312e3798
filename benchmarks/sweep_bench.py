"""Benchmark of featherbond.studies: sweep throughput on Dask and per-case overhead.

A sweep of ``--n`` cases (default 200) of a case function (default the toy damped
oscillator doing a real SciPy ODE solve of about 30 ms per case, ``--work``) is run

* serially in this process (``scheduler="serial"``): the per-case time "alone";
* on a local cluster of 1 and of 2 single-threaded worker processes, ``--repeats``
  times each (default 3) on a warmed-up cluster.

Reported, medians over the repeats:

* throughput (cases/s, from the first submission to the last record written) and
  the ratio 2 workers / 1 worker (goal >= 1.7 on a 2-core machine);
* per-case overhead: the median time of a case inside the cluster (measured in the
  worker around the case function) against the median time of the same cases run
  serially in-process (goal < 10 %), and the "effective" time per case
  (``workers * sweep time / cases``, which adds scheduling and recording).

Usage::

    python benchmarks/sweep_bench.py [--case module:function] [--study FILE]
        [--n 200] [--work 5] [--repeats 3] [--workers 1 2] [--out benchmarks/results/sweep.json]

``--case`` selects another case function (e.g. the vehicle's); its parameters come
from ``--study FILE`` (whose ``case`` it overrides), otherwise the toy's are used.
"""

from __future__ import annotations

import os

# one thread per worker process: set before numpy/scipy are imported anywhere
os.environ["OMP_NUM_THREADS"] = "1"
os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["MKL_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

from featherbond.studies import Study, import_case, iter_records, load_study, parse_study  # noqa: E402
from featherbond.studies.runner import DEFAULT_WORKER_ENV, local_client, run_study  # noqa: E402

TOY = "featherbond.studies.toy:damped_oscillator"
GOAL_SPEEDUP = 1.7
GOAL_OVERHEAD = 0.10
DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "sweep.json"


def toy_study(n: int, work: float, case: str) -> Study:
    """A sweep of exactly ``n`` toy cases: stiffness x damping (x amplitude if needed)."""
    n_k = max(1, int(round(n**0.5)))
    while n % n_k:
        n_k -= 1
    n_c = n // n_k
    vary: dict[str, Any] = {
        "stiffness": {"start": 1.0, "stop": 10.0, "num": n_k},
        "damping": {"start": 0.05, "stop": 0.9, "num": n_c},
    }
    return parse_study(
        {
            "study": {"name": "sweep-bench", "case": case, "metrics": ["peak", "energy"]
                      + (["peak_ode"] if work > 0 and case == TOY else [])},
            "fixed": {"mass": 1.0, "amplitude": 1.0, "work": work},
            "vary": vary,
        },
        source="<sweep_bench>",
    )


def cpu_busy(seconds: float = 1.0) -> float | None:
    """Fraction of all CPUs busy over ``seconds`` (Linux /proc/stat), before we start.

    Other processes on the machine slow the workers down; a value well above 0
    means the numbers are not those of an idle machine.
    """

    def sample() -> tuple[int, int]:
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
        idle = fields[3] + (fields[4] if len(fields) > 4 else 0)
        return sum(fields), idle

    try:
        total0, idle0 = sample()
        time.sleep(seconds)
        total1, idle1 = sample()
    except (OSError, ValueError, IndexError):
        return None
    span = total1 - total0
    return None if span <= 0 else 1.0 - (idle1 - idle0) / span


def case_times(out: Path) -> list[float]:
    return [float(r["wall_s"]) for r in iter_records(out) if r.get("status") == "ok"]


def check(summary: Any, n: int) -> None:
    if summary.n_ok != n:
        raise SystemExit(
            f"benchmark sweep had {summary.n_failed} failed / {summary.n_lost} lost cases "
            f"of {n}: fix the case function first"
        )


def bench_serial(study: Study, root: Path) -> dict[str, Any]:
    out = root / "serial"
    summary = run_study(study, out, scheduler="serial", progress=False)
    check(summary, study.n_cases)
    times = case_times(out)
    return {
        "run_s": summary.run_s,
        "throughput": study.n_cases / summary.run_s,
        "case_median_s": statistics.median(times),
    }


def bench_cluster(study: Study, root: Path, n_workers: int, repeats: int) -> dict[str, Any]:
    runs = []
    with local_client(n_workers) as client:
        # warm up: import the case module and run one case on every worker
        client.run(import_case, study.case)
        first = study.cases()[0]
        from featherbond.studies.runner import execute_case

        client.run(execute_case, study.case, list(study.metrics), first.id, first.params)
        for r in range(repeats):
            out = root / f"w{n_workers}-r{r}"
            summary = run_study(study, out, scheduler=client, progress=False)
            check(summary, study.n_cases)
            runs.append({"run_s": summary.run_s, "case_times": case_times(out),
                         "workers": summary.n_workers})
    run_s = statistics.median(r["run_s"] for r in runs)
    all_times = [t for r in runs for t in r["case_times"]]
    return {
        "n_workers": n_workers,
        "repeats": repeats,
        "run_s": [r["run_s"] for r in runs],
        "run_s_median": run_s,
        "throughput": statistics.median(study.n_cases / r["run_s"] for r in runs),
        "case_median_s": statistics.median(all_times),
        "effective_case_s": n_workers * run_s / study.n_cases,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", default=None, help=f"case function module:function (default {TOY})")
    p.add_argument("--study", type=Path, default=None,
                   help="study file giving the parameters (default: a toy sweep)")
    p.add_argument("--n", type=int, default=200, help="cases of the toy sweep (default 200)")
    p.add_argument("--work", type=float, default=5.0,
                   help="toy ODE work: natural periods integrated per case (default 5)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="JSON results file")
    p.add_argument("--wait-idle", type=float, default=0.0, metavar="SECONDS",
                   help="first wait up to SECONDS for the CPUs to be less than 10%% busy")
    args = p.parse_args(argv)

    if args.study is not None:
        study = load_study(args.study)
        if args.case:
            study = dataclasses.replace(study, case=args.case)
    else:
        study = toy_study(args.n, args.work, args.case or TOY)

    busy_before = cpu_busy()
    deadline = time.monotonic() + args.wait_idle
    while busy_before is not None and busy_before > 0.1 and time.monotonic() < deadline:
        busy_before = cpu_busy(2.0)
    print(f"sweep of {study.n_cases} cases of {study.case} on {os.cpu_count()} CPUs",
          file=sys.stderr)
    if busy_before is not None and busy_before > 0.1:
        print(f"warning: the CPUs were {busy_before:.0%} busy before the benchmark started; "
              "other processes will slow the workers down", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        serial = bench_serial(study, root)
        clusters = {k: bench_cluster(study, root, k, args.repeats) for k in args.workers}
        total_s = time.perf_counter() - t0
    busy_after = cpu_busy()

    alone = serial["case_median_s"]
    for c in clusters.values():
        c["overhead_in_worker"] = c["case_median_s"] / alone - 1.0
        c["overhead_effective"] = c["effective_case_s"] / alone - 1.0
    speedup = None
    if 1 in clusters and 2 in clusters:
        speedup = clusters[2]["throughput"] / clusters[1]["throughput"]

    rows = [("serial", serial["throughput"], alone * 1e3, None, None)]
    rows += [(f"{k} worker" + ("s" if k > 1 else ""), c["throughput"], c["case_median_s"] * 1e3,
              c["overhead_in_worker"], c["overhead_effective"]) for k, c in clusters.items()]
    print(f"{'':<10} {'cases/s':>9} {'case [ms]':>10} {'overhead':>9} {'effective':>10}")
    for name, thr, ms, ov, eff in rows:
        ov_s = "" if ov is None else f"{ov:+.1%}"
        eff_s = "" if eff is None else f"{eff:+.1%}"
        print(f"{name:<10} {thr:>9.1f} {ms:>10.2f} {ov_s:>9} {eff_s:>10}")
    if speedup is not None:
        verdict = "ok" if speedup >= GOAL_SPEEDUP else "BELOW GOAL"
        print(f"throughput 2 workers / 1 worker: {speedup:.2f} (goal >= {GOAL_SPEEDUP}: {verdict})")
    worst = max(c["overhead_in_worker"] for c in clusters.values())
    print(f"worst per-case overhead in a worker: {worst:+.1%} "
          f"(goal < {GOAL_OVERHEAD:.0%}: {'ok' if worst < GOAL_OVERHEAD else 'ABOVE GOAL'})")

    import dask
    import distributed

    result = {
        "case": study.case,
        "n_cases": study.n_cases,
        "work": None if args.study else args.work,
        "repeats": args.repeats,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "dask": dask.__version__,
        "distributed": distributed.__version__,
        "worker_env": DEFAULT_WORKER_ENV,
        "serial": serial,
        "clusters": {str(k): c for k, c in clusters.items()},
        "speedup_2w_over_1w": speedup,
        "goals": {
            "speedup_2w_over_1w": GOAL_SPEEDUP,
            "overhead_in_worker": GOAL_OVERHEAD,
            "speedup_met": None if speedup is None else speedup >= GOAL_SPEEDUP,
            "overhead_met": worst < GOAL_OVERHEAD,
        },
        "total_s": total_s,
        "cpu_busy_before": busy_before,
        "cpu_busy_after": busy_after,
        "loadavg_after": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
