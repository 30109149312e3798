"""Benchmark section for the gust-load alleviation controllers (featherbond.control).

(The file is not named control.py: run as a script, its folder is first on sys.path and
it would shadow python-control.)

``designs``: the design plant at 8 feathers per wing (vehicle, biased trim, linearization,
reduction: the ``build`` column) and the three designs, LQR, H2 (with h2syn's check) and
the hybrid (the ``simulate`` column). ``comparison``: the full comparison, 5
configurations x 6 gust amplitudes on the nonlinear vehicle with the digital controllers,
through the Dask sweeps on 2 workers (``simulate``: its wall time, cluster start-up and
every worker's own plant and designs included). Goals (2-core machine, issue 11): all
designs < 10 s, the comparison < 2 minutes. Never asserted.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent.parent))

from run import REPO, Context, section, worker_env  # type: ignore[import-not-found]  # noqa: E402

CASES = ["designs", "comparison"]
GOALS = {"designs": 10.0, "comparison": 120.0}


def worker(kind: str) -> int:
    """One measurement in its own process (tagged JSON lines)."""
    from peers import Timer, result, single_thread

    single_thread()
    timer = Timer()
    n = 0
    try:
        from featherbond.control import design_plant, load_spec
        from featherbond.control.design import design_h2, design_hybrid, design_lqr

        status = "ok"
        if kind == "designs":
            timer.start("build")
            plant = design_plant(load_spec())
            timer.stop()
            n = plant.n_states
            timer.start("simulate")
            lqr = design_lqr(plant)
            h2 = design_h2(plant)
            design_hybrid(plant, lqr, h2)
            timer.stop()
        else:
            from featherbond.studies.control_study import run_comparison

            with tempfile.TemporaryDirectory() as tmp:
                timer.start("simulate")
                s = run_comparison(tmp, n_workers=2)
                timer.stop()
            n = s.n_total
            status = "ok" if s.n_ok == s.n_total else f"failed: {s}"
    except Exception as exc:  # noqa: BLE001 - report, don't crash
        result(kind, 8, 0, timer, status=f"failed: {type(exc).__name__}: {exc}"[:200])
        return 0
    result(kind, 8, n, timer, status=status)
    return 0


@section("control", "controllers: the designs at F = 8, the 5 x 6 comparison on 2 workers")
def control_section(ctx: Context) -> list[dict]:
    rows = []
    env = worker_env([str(REPO / "src")])
    for kind in CASES:
        cmd = [ctx.python, str(HERE), "--kind", kind]
        repeats = 1 if kind == "comparison" else ctx.args.repeats
        row = ctx.measure("control", kind, 8, cmd, repeats, env)
        rows.append(row)
        lim, s = GOALS[kind], row.get("simulate")
        ok = str(row.get("status", "")).startswith("ok")
        ctx.goals.append({"section": "control", "goal": f"{kind} < {lim} s",
                          "met": None if s is None or not ok else s < lim,
                          "value": "not measured" if s is None else f"{s:.2f} s",
                          "note": row.get("status", "")})
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--kind", choices=CASES, required=True)
    a = ap.parse_args()
    sys.exit(worker(a.kind))
