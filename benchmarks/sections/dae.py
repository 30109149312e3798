"""Benchmark section ``dae``: the DAE path against the explicit one on the chain.

The chain of the ``chain`` section (``examples.msd_chain``, 0..10 s, rtol 1e-6, atol
1e-9, 201 outputs) with one more inertia ``mx`` rigidly on the last mass (its 1-junction),
so ``mx`` is in derivative causality:

``linear``
    ``mx`` linear (``I("mx", "m")``): reduced explicitly, an ODE (the reference);
``dae``
    ``mx`` with the nonlinear law ``f = p/m + 0.1 p^3`` that has no unique inverse: kept as
    a DAE (two algebraic unknowns, ``p_mx`` and its effort) and run on IDAS;
``plain``
    the chain alone (the ``chain`` section's model), for scale.

Goal (issue 15 item 1, printed, never asserted): at N = 64 the DAE's ``simulate`` and
``repeat`` within 3x of the ``linear`` row's (the same chain with its dependent inertia
reduced explicitly). Every measurement is a fresh process, median of ``--repeats``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent.parent))

from run import REPO, Context, section, worker_env  # type: ignore[import-not-found]  # noqa: E402

SIZES = (16, 64)
GOAL_N, GOAL_FACTOR = 64, 3.0
LAW = "p/m + 0.1*p**3"


def worker(variant: str, n: int) -> int:
    """One measurement in its own process (tagged JSON lines)."""
    from peers import ATOL, N_OUT, RTOL, T_END, Timer, result, single_thread

    single_thread()
    timer = Timer()
    stack = f"chain+{variant}"
    try:
        import numpy as np

        from featherbond.bondgraph import I, compile_model, derive, simulate
        from featherbond.bondgraph.examples import msd_chain

        timer.start("build")
        g = msd_chain(n)
        if variant != "plain":
            g.add(I("mx", "m") if variant == "linear" else I("mx", law=LAW))
            g.connect(f"v{n}", "mx")
        timer.stop()
        timer.start("derive")
        system = derive(g)
        timer.stop()
        timer.start("compile")
        model = compile_model(system)
        timer.stop()
        grid = np.linspace(0.0, T_END, N_OUT)
        timer.start("simulate")
        res = simulate(model, (0.0, T_END), t_eval=grid, rtol=RTOL, atol=ATOL)
        timer.stop()
        timer.repeat("repeat", lambda: simulate(model, (0.0, T_END), t_eval=grid,
                                                rtol=RTOL, atol=ATOL))
    except Exception as exc:  # noqa: BLE001 - report, don't crash
        result(stack, n, 0, timer, status=f"failed: {type(exc).__name__}: {exc}"[:200])
        return 0
    ok = bool(res.success)
    want = "dae" if variant == "dae" else "ode"
    status = "ok" if ok and system.kind == want else \
        f"failed: {system.kind} (wanted {want}), status {res.status}: {res.message}"[:200]
    timer.notes.append(f"{system.kind}: {system.n_states} states, "
                       f"{system.n_algebraic} algebraic")
    result(stack, n, system.n_states, timer, status=status,
           final_state=np.asarray(res.y)[:system.n_states, -1].tolist() if ok else None)
    return 0


@section("dae", "chain with one nonlinear dependent inertia: DAE path vs explicit")
def dae_section(ctx: Context) -> list[dict]:
    rows = []
    env = worker_env([str(REPO / "src")])
    for n in SIZES:
        for variant in ("plain", "linear", "dae"):
            cmd = [ctx.python, str(HERE), "--variant", variant, "--n", str(n)]
            rows.append(ctx.measure("dae", f"chain+{variant}", n, cmd, ctx.args.repeats, env))

    def get(variant: str, key: str) -> float | None:
        for r in rows:
            if r["stack"] == f"chain+{variant}" and r["n"] == GOAL_N \
                    and str(r.get("status", "")).startswith("ok"):
                return r.get(key)
        return None

    for key in ("simulate", "repeat"):
        lin, dae = get("linear", key), get("dae", key)
        ratio = None if lin is None or dae is None or lin <= 0 else dae / lin
        ctx.goals.append({
            "section": "dae", "goal": f"DAE {key} within {GOAL_FACTOR:g}x of explicit, "
                                      f"N={GOAL_N}",
            "met": None if ratio is None else ratio <= GOAL_FACTOR,
            "value": "not measured" if ratio is None else f"{ratio:.2f}x",
            "note": "vs the same chain with a linear dependent inertia reduced explicitly"})
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--variant", choices=("plain", "linear", "dae"), required=True)
    ap.add_argument("--n", type=int, required=True)
    a = ap.parse_args()
    sys.exit(worker(a.variant, a.n))
