"""Benchmark of featherbond.studies: sweep throughput on Dask and per-case overhead.

A sweep of ``--n`` cases (default 200) of a case function (default the toy damped
oscillator doing a real SciPy ODE solve of about 45 ms per case, ``--work``) is run

* serially in this process (``scheduler="serial"``): the per-case time "alone";
* on a local cluster of 1 and of 2 single-threaded worker processes (the cluster
  ``run_study`` starts, warmed up), ``--repeats`` times each (default 3).

The modes are interleaved repeat by repeat, and a run during which other processes
used more than ``--max-other-cpu`` of the machine is redone, since the machine's
speed drifts and other load slows the workers. Reported, medians over the repeats:

* throughput (cases/s, from the first submission to the last record written) and
  the ratio 2 workers / 1 worker (goal >= 1.7 on a 2-core machine);
* per-case overhead (goal < 10 %): the median time of a case inside the cluster
  sweeps (measured in the worker around the case function) against the median of
  the serial sweep; the "effective" time per case (``workers * sweep time /
  cases``, which adds scheduling and recording); and, paired case by case to
  cancel drift, the same case run alone on a worker vs alone in-process.

Usage::

    python benchmarks/sweep_bench.py [--case module:function] [--study FILE]
        [--n 200] [--work 8] [--repeats 3] [--workers 1 2] [--out benchmarks/results/sweep.json]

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
import contextlib  # noqa: E402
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
from featherbond.studies.runner import (  # noqa: E402
    DEFAULT_WORKER_ENV,
    execute_case,
    local_client,
    run_study,
)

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


def _proc_stat() -> tuple[int, int]:
    """(busy jiffies of all CPUs, jiffies of this process group) from /proc."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    busy = sum(fields) - fields[3] - (fields[4] if len(fields) > 4 else 0)
    ours, group = 0, os.getpgrp()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        rest = stat[stat.rindex(")") + 2 :].split()
        if int(rest[2]) == group:
            ours += int(rest[11]) + int(rest[12])  # utime + stime
    return busy, ours


class CpuMeter:
    """Share of the machine's CPU used by *other* processes during a block (Linux).

    The benchmark's own processes (this one and its worker processes, all in one
    process group) are subtracted; what is left is load from elsewhere that slows
    the workers down. ``None`` where /proc is not available.
    """

    def __enter__(self) -> CpuMeter:
        self.foreign: float | None = None
        self._start: tuple[int, int] | None
        try:
            self._start = _proc_stat()
        except (OSError, ValueError, IndexError):
            self._start = None
        self._t0 = time.monotonic()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._start is None:
            return
        try:
            busy, ours = _proc_stat()
        except (OSError, ValueError, IndexError):
            return
        ticks = os.sysconf("SC_CLK_TCK") * (time.monotonic() - self._t0) * (os.cpu_count() or 1)
        other = (busy - self._start[0]) - (ours - self._start[1])
        self.foreign = max(0.0, other / ticks) if ticks > 0 else None


def idle_share(seconds: float = 1.0) -> float | None:
    """Share of the machine's CPU used by other processes over ``seconds``."""
    with CpuMeter() as meter:
        time.sleep(seconds)
    return meter.foreign


def case_times(out: Path) -> list[float]:
    return [float(r["wall_s"]) for r in iter_records(out) if r.get("status") == "ok"]


def check(summary: Any, n: int) -> None:
    if summary.n_ok == 0:
        raise SystemExit(f"no case of the benchmark sweep succeeded (of {n}): check the case")
    if summary.n_ok != n:
        print(f"warning: {summary.n_failed} failed and {summary.n_lost} lost cases of {n}; "
              "times are of the successful ones", file=sys.stderr)


def one_run(study: Study, out: Path, scheduler: Any) -> dict[str, Any]:
    with CpuMeter() as meter:
        summary = run_study(study, out, scheduler=scheduler, progress=False)
    check(summary, study.n_cases)
    return {"run_s": summary.run_s, "case_times": case_times(out), "foreign_cpu": meter.foreign}


def warm_up(client: Any, study: Study) -> None:
    """Import the case module and run one case on every worker before timing."""
    client.run(import_case, study.case)
    first = study.cases()[0]
    client.run(execute_case, study.case, list(study.metrics), first.id, first.params)


def paired_overhead(client: Any, study: Study, n: int = 20) -> dict[str, Any]:
    """The same case alone in-process, alone on a worker, alone in-process again.

    Interleaving case by case cancels the drift in machine speed that separate
    runs suffer from; the ratio worker / in-process (median over ``n`` cases)
    is the cost of running a case inside a worker, without any contention.
    """
    cases = study.cases()[:: max(1, study.n_cases // n)][:n]
    ratios = []
    for c in cases:
        before = execute_case(study.case, study.metrics, c.id, c.params)["wall_s"]
        fut = client.submit(execute_case, study.case, list(study.metrics), c.id, c.params,
                            pure=False)
        inside = fut.result()["wall_s"]
        fut.release()
        after = execute_case(study.case, study.metrics, c.id, c.params)["wall_s"]
        ratios.append(inside / (0.5 * (before + after)))
    quartiles = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
    return {"n": len(ratios), "overhead": statistics.median(ratios) - 1.0,
            "quartiles": [q - 1.0 for q in quartiles]}


def summarize(runs: list[dict[str, Any]], n_cases: int, n_workers: int) -> dict[str, Any]:
    run_s = statistics.median(r["run_s"] for r in runs)
    foreign = [r["foreign_cpu"] for r in runs if r["foreign_cpu"] is not None]
    return {
        "n_workers": n_workers,
        "run_s": [r["run_s"] for r in runs],
        "run_s_median": run_s,
        "throughput": statistics.median(n_cases / r["run_s"] for r in runs),
        "case_median_s": statistics.median(t for r in runs for t in r["case_times"]),
        "effective_case_s": n_workers * run_s / n_cases,
        "foreign_cpu": foreign,
        "foreign_cpu_max": max(foreign) if foreign else None,
    }


def bench(
    study: Study, root: Path, workers: list[int], repeats: int, max_other: float, attempts: int
) -> dict[str, Any]:
    """Serial and cluster runs, interleaved repeat by repeat so that load that comes
    and goes on the machine affects all modes alike. A run during which other
    processes used more than ``max_other`` of the machine is redone (up to
    ``attempts`` times in all; the last one is kept)."""
    runs: dict[str, list[dict[str, Any]]] = {"serial": []}
    runs.update({str(k): [] for k in workers})
    with contextlib.ExitStack() as stack:
        clients = {k: stack.enter_context(local_client(k)) for k in workers}
        for client in clients.values():
            warm_up(client, study)
        import_case(study.case)
        schedulers: dict[str, Any] = {"serial": "serial"} | {str(k): c for k, c in clients.items()}
        for r in range(repeats):
            for name, scheduler in schedulers.items():
                for attempt in range(1, attempts + 1):
                    run = one_run(study, root / f"{name}-{r}-{attempt}", scheduler)
                    if run["foreign_cpu"] is None or run["foreign_cpu"] <= max_other:
                        break
                    print(f"  {name} run {r + 1}: other processes used "
                          f"{run['foreign_cpu']:.0%} of the CPUs, redoing", file=sys.stderr)
                run["attempts"] = attempt
                runs[name].append(run)
        paired = paired_overhead(clients[min(clients)], study) if clients else None
    result: dict[str, Any] = {
        name: summarize(rs, study.n_cases, 1 if name == "serial" else int(name))
        for name, rs in runs.items()
    }
    result["paired"] = paired
    for name, rs in runs.items():
        result[name]["repeats"] = repeats
        result[name]["attempts"] = [r["attempts"] for r in rs]
    return result


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", default=None, help=f"case function module:function (default {TOY})")
    p.add_argument("--study", type=Path, default=None,
                   help="study file giving the parameters (default: a toy sweep)")
    p.add_argument("--n", type=int, default=200, help="cases of the toy sweep (default 200)")
    p.add_argument("--work", type=float, default=8.0,
                   help="toy ODE work: natural periods integrated per case (default 8, ~45 ms)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="JSON results file")
    p.add_argument("--max-other-cpu", type=float, default=0.05, metavar="FRACTION",
                   help="redo a run during which other processes used more than this "
                        "share of the CPUs (default 0.05)")
    p.add_argument("--attempts", type=int, default=4,
                   help="runs at most per repeat and mode (default 4)")
    p.add_argument("--wait-idle", type=float, default=0.0, metavar="SECONDS",
                   help="first wait up to SECONDS for the CPUs to be less than 10%% busy")
    args = p.parse_args(argv)

    if args.study is not None:
        study = load_study(args.study)
        if args.case:
            study = dataclasses.replace(study, case=args.case)
    else:
        study = toy_study(args.n, args.work, args.case or TOY)

    busy_before = idle_share()
    deadline = time.monotonic() + args.wait_idle
    while busy_before is not None and busy_before > 0.1 and time.monotonic() < deadline:
        busy_before = idle_share(2.0)
    print(f"sweep of {study.n_cases} cases of {study.case} on {os.cpu_count()} CPUs, "
          f"{args.repeats} repeats", file=sys.stderr)
    if busy_before is not None and busy_before > 0.1:
        print(f"warning: other processes use {busy_before:.0%} of the CPUs; "
              "they will slow the workers down", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp:
        t0 = time.perf_counter()
        modes = bench(study, Path(tmp), args.workers, args.repeats, args.max_other_cpu,
                      args.attempts)
        total_s = time.perf_counter() - t0

    serial = modes.pop("serial")
    paired = modes.pop("paired")
    clusters = {int(k): v for k, v in modes.items()}
    alone = serial["case_median_s"]
    for c in clusters.values():
        c["overhead_in_worker"] = c["case_median_s"] / alone - 1.0
        c["overhead_effective"] = c["effective_case_s"] / alone - 1.0
    speedup = None
    if 1 in clusters and 2 in clusters:
        speedup = clusters[2]["throughput"] / clusters[1]["throughput"]

    def pct(x: float | None) -> str:
        return "" if x is None else f"{x:+.1%}"

    print(f"{'':<10} {'cases/s':>8} {'case [ms]':>10} {'overhead':>9} "
          f"{'eff. [ms]':>10} {'eff. ovh':>9} {'other CPU':>10}")
    rows = [("serial", serial, None, None)] + [
        (f"{k} worker" + ("s" if k > 1 else ""), c, c["overhead_in_worker"],
         c["overhead_effective"]) for k, c in clusters.items()
    ]
    for name, c, ov, eff in rows:
        other = c["foreign_cpu_max"]
        print(f"{name:<10} {c['throughput']:>8.1f} {c['case_median_s'] * 1e3:>10.2f} "
              f"{pct(ov):>9} {c['effective_case_s'] * 1e3:>10.2f} {pct(eff):>9} "
              f"{'' if other is None else f'{other:.0%}':>10}")
    if speedup is not None:
        verdict = "ok" if speedup >= GOAL_SPEEDUP else "BELOW GOAL"
        print(f"throughput 2 workers / 1 worker: {speedup:.2f} (goal >= {GOAL_SPEEDUP}: {verdict})")
    worst = max(c["overhead_in_worker"] for c in clusters.values())
    print(f"per-case overhead in the sweeps (worst): {worst:+.1%} "
          f"(goal < {GOAL_OVERHEAD:.0%}: {'ok' if worst < GOAL_OVERHEAD else 'ABOVE GOAL'})")
    if paired is not None:
        ok = paired["overhead"] < GOAL_OVERHEAD
        q1, _, q3 = paired["quartiles"]
        print(f"per-case overhead, same case alone in a worker vs in-process (paired, "
              f"{paired['n']} cases): {paired['overhead']:+.1%} (quartiles {q1:+.1%} .. "
              f"{q3:+.1%}; goal < {GOAL_OVERHEAD:.0%}: {'ok' if ok else 'ABOVE GOAL'})")
    busy_after = idle_share()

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
        "paired_overhead": paired,
        "goals": {
            "speedup_2w_over_1w": GOAL_SPEEDUP,
            "overhead_in_worker": GOAL_OVERHEAD,
            "speedup_met": None if speedup is None else speedup >= GOAL_SPEEDUP,
            "overhead_in_sweep_met": worst < GOAL_OVERHEAD,
            "overhead_paired_met": None if paired is None else paired["overhead"] < GOAL_OVERHEAD,
        },
        "total_s": total_s,
        "other_cpu_before": busy_before,
        "other_cpu_after": busy_after,
        "loadavg_after": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
