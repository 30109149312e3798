"""Benchmark section for the flying vehicle (featherbond.flight): the gliding trim, 10 s
of flapping flight with Jones' lag on every strip, and the periodic orbit, at several
strip counts M and feathers per wing F, so that the table shows how each cost grows.

The ``simulate`` column holds the timed operation: the trim's Newton solve (``trim``),
the 10 s run (``fly10``) or the shooting (``orbit``); build/derive/compile are the
vehicle's. Goals (2-core machine, issue 10): trim at F = 8 < 2 s, orbit < 30 s, 10 s of
flight at M = 8 with the lag < 1 s. Never asserted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent.parent))

from run import REPO, Context, section, worker_env  # type: ignore[import-not-found]  # noqa: E402

#: (kind, strips M, feathers per wing F)
CASES = [("trim", 8, 0), ("trim", 8, 8), ("trim", 16, 8), ("trim", 8, 16),
         ("fly10", 4, 0), ("fly10", 8, 0), ("fly10", 16, 0), ("fly10", 8, 8),
         ("orbit", 8, 0)]
GOALS = {("trim", 8, 8): 2.0, ("fly10", 8, 0): 1.0, ("fly10", 8, 8): 1.0, ("orbit", 8, 0): 30.0}


def worker(kind: str, strips: int, feathers: int) -> int:
    """One measurement in its own process (tagged JSON lines)."""
    from peers import Timer, result, single_thread

    single_thread()
    timer = Timer()
    stack = f"{kind} M={strips} F={feathers}"
    try:
        from featherbond.bondgraph import compile_model, derive
        from featherbond.flight import FlyingVehicle, build_flying_vehicle, crank_angle_for
        from featherbond.flight.orbit import GEAR_RATIO, periodic_orbit
        from featherbond.flight.trim import glide_trim, state_at
        from featherbond.uav import VehicleParameters

        p = VehicleParameters.load()
        mode = "glide" if kind == "trim" else "flap"
        lag = "wagner" if kind == "fly10" else None
        if mode == "glide":
            p = p.override({"mechanism.initial_crank_angle": crank_angle_for(p, 0.0)})
        else:
            p = p.override({"motor.gear_ratio": GEAR_RATIO})
        timer.start("build")
        g = build_flying_vehicle(p, feathers, strips, mode=mode, lag=lag)
        timer.stop()
        timer.start("derive")
        system = derive(g)
        timer.stop()
        timer.start("compile")
        model = compile_model(system)
        timer.stop()
        from featherbond.flight.geometry import FlightGeometry

        fv = FlyingVehicle(p, feathers, strips, mode, lag, True, FlightGeometry(), g, system,
                           model)
        status = "ok"
        timer.start("simulate")
        if kind == "trim":
            r = glide_trim(fv, 8.0)
            status = "ok" if r.converged else f"failed: trim {r.status} {r.residual:.2g}"
        elif kind == "fly10":
            res = fv.simulate(10.0, x0=state_at(fv, (8.0, 0.0, -0.8)), n_out=201,
                              inputs={"tail.elevator": -0.07})
            status = "ok" if res.success else f"failed: {res.message}"[:200]
        else:
            o = periodic_orbit(fv, 9.0)
            status = "ok" if o.converged else f"failed: orbit {o.status} {o.residual:.2g}"
        timer.stop()
    except Exception as exc:  # noqa: BLE001 - report, don't crash
        result(stack, strips, 0, timer, status=f"failed: {type(exc).__name__}: {exc}"[:200])
        return 0
    result(stack, strips, system.n_states, timer, status=status)
    return 0


@section("flight", "flying vehicle: trim, 10 s of flapping flight with the lag, orbit")
def flight_section(ctx: Context) -> list[dict]:
    rows = []
    env = worker_env([str(REPO / "src")])
    for kind, m, f in CASES:
        cmd = [ctx.python, str(HERE), "--kind", kind, "--strips", str(m), "--feathers", str(f)]
        row = ctx.measure("flight", f"{kind} M={m} F={f}", m, cmd, ctx.args.repeats, env)
        rows.append(row)
        if (kind, m, f) in GOALS:
            lim, s = GOALS[(kind, m, f)], row.get("simulate")
            ctx.goals.append({"section": "flight", "goal": f"{kind} M={m} F={f} < {lim} s",
                              "met": None if s is None else s < lim,
                              "value": "not measured" if s is None else f"{s:.3f} s",
                              "note": row.get("status", "")})
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--kind", choices=("trim", "fly10", "orbit"), required=True)
    ap.add_argument("--strips", type=int, required=True)
    ap.add_argument("--feathers", type=int, required=True)
    a = ap.parse_args()
    sys.exit(worker(a.kind, a.strips, a.feathers))
