"""Benchmark sections for the vehicle: derive/compile/simulate at N feathers per wing (10 s
from rest under the 25 m/s gust field with a swept front, sampled at every wing and
feather), and the whole ``featherbond reproduce``.

Goals (2-core machine): the 8-per-wing vehicle derived in < 1 s and simulated over 10 s
in < 0.3 s; 16 per wing in < 2 s and 0.6 s; 64 per wing in < 10 s and 3 s; the whole
``reproduce`` in < 60 s.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent.parent))

from run import REPO, Context, section, worker_env  # type: ignore[import-not-found]  # noqa: E402

GOALS = {8: (1.0, 0.3), 16: (2.0, 0.6), 64: (10.0, 3.0)}


def worker(per_wing: int) -> int:
    """One measurement in its own process (tagged JSON lines, like the chain workers)."""
    from peers import Timer, result, single_thread

    single_thread()
    timer = Timer()
    try:
        from featherbond.bondgraph import compile_model, derive
        from featherbond.gusts import GustField, OneMinusCosineGust
        from featherbond.uav import Vehicle, VehicleParameters, build_vehicle

        p = VehicleParameters.load()
        timer.start("build")
        p = p.override({"flight.gravity": 0.0})  # the paper's balanced gravity
        g = build_vehicle(p, per_wing)
        timer.stop()
        timer.start("derive")
        system = derive(g)
        timer.stop()
        timer.start("compile")
        model = compile_model(system)
        timer.stop()
        v = Vehicle(p, per_wing, g, system, model)
        gust = OneMinusCosineGust(25.0, 1.0, p["flight.speed"], t_start=0.5, hold=False)
        field = GustField(gust, speed=p["flight.speed"], sweep_deg=45.0)
        timer.start("simulate")
        res = v.simulate(10.0, inputs=v.field_inputs(field), n_out=201)
        timer.stop()
    except Exception as exc:  # noqa: BLE001 - report, don't crash
        result("featherbond", per_wing, 0, timer,
               status=f"failed: {type(exc).__name__}: {exc}"[:200])
        return 0
    status = "ok" if res.success else f"failed: {res.message}"[:200]
    result("featherbond", per_wing, system.n_states, timer, status=status)
    return 0


@section("vehicle", "flapping-wing UAV: derive, compile, simulate 10 s at 8/16/64 feathers")
def vehicle_section(ctx: Context) -> list[dict]:
    rows = []
    env = worker_env([str(REPO / "src")])
    for n in (8, 16, 64):
        cmd = [ctx.python, str(HERE), "--per-wing", str(n)]
        row = ctx.measure("vehicle", "featherbond", n, cmd, ctx.args.repeats, env)
        rows.append(row)
        dmax, smax = GOALS[n]
        d, s = row.get("derive"), row.get("simulate")
        ctx.goals.append({"section": "vehicle", "goal": f"{n}/wing derived < {dmax} s",
                          "met": None if d is None else d < dmax,
                          "value": "not measured" if d is None else f"{d:.3f} s", "note": ""})
        ctx.goals.append({"section": "vehicle", "goal": f"{n}/wing simulated 10 s < {smax} s",
                          "met": None if s is None else s < smax,
                          "value": "not measured" if s is None else f"{s:.3f} s", "note": ""})
    return rows


@section("reproduce", "the whole `featherbond reproduce` (paper report), wall time")
def reproduce_section(ctx: Context) -> list[dict]:
    import tempfile

    exe = Path(ctx.python).with_name("featherbond")
    cmd = [str(exe) if exe.exists() else ctx.python] + ([] if exe.exists() else
                                                         ["-m", "featherbond.cli"])
    times = []
    status = "ok"
    for _ in range(max(1, ctx.args.slow_repeats)):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            proc = subprocess.run(cmd + ["reproduce", "--out", out], capture_output=True,
                                  text=True, env=worker_env([str(REPO / "src")]))
            times.append(time.perf_counter() - t0)
        if proc.returncode != 0:
            status = f"failed: {(proc.stderr.strip().splitlines() or ['?'])[-1][:150]}"
            break
    times.sort()
    med = times[len(times) // 2]
    ctx.goals.append({"section": "reproduce", "goal": "featherbond reproduce < 60 s",
                      "met": med < 60 if status == "ok" else None, "value": f"{med:.1f} s",
                      "note": ""})
    return [ctx.row("reproduce", "featherbond", None, None, status, simulate=med)]


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-wing", type=int, required=True)
    sys.exit(worker(ap.parse_args().per_wing))
