"""Benchmark section ``fmi``: FMU export of the 8-per-wing vehicle (code generation and C
compilation), and the FMU simulated by FMPy (its CVODE) against featherbond's own
``simulate`` for the same 10 s run under the 25 m/s 1-cosine gust.

Columns: *build* is ``Vehicle.build`` (build, derive, compile in featherbond), *compile* is
``export_fmu`` (CasADi code generation, the C compiler, zipping), *simulate* the 10 s run
(FMPy's ``simulate_fmu`` for the ``fmu`` row, ``Vehicle.simulate`` for ``featherbond``).

Same run on both: rtol 1e-6; featherbond's per-state atol (1e-9, PZT charges 1e-15) is
given to FMPy's CVODE as nominals (FMPy takes atol = rtol * nominal).
FMPy holds inputs between its communication points, so the gust goes in as a table on a
1 ms grid with FMPy's output interval 1 ms (row ``fmu 1ms``, the faithful run), and once
more on a 50 ms grid (row ``fmu 50ms``: fewer communication points, the gust held in 50 ms
steps). The deviation from featherbond's run, in the goal's note, is computed on the
points FMPy returns.

Goals: export incl. compile < 60 s; FMU under FMPy within 3x featherbond's simulate.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent.parent))

from run import REPO, Context, section, worker_env  # type: ignore[import-not-found]  # noqa: E402

T_END, RTOL = 10.0, 1e-6
DT_FAITHFUL, DT_COARSE = 1e-3, 5e-2  # FMPy input hold and output interval
PER_WING = 8


def _vehicle_and_gust():
    from featherbond.gusts import OneMinusCosineGust
    from featherbond.uav import Vehicle, VehicleParameters

    p = VehicleParameters.load()
    v = Vehicle.build(p, feathers_per_wing=PER_WING)
    gust = OneMinusCosineGust(25.0, 1.0, p["flight.speed"], t_start=0.5, hold=False)
    return v, v.gust_inputs(gust)


def worker(stack: str, dt_in: float = DT_FAITHFUL) -> int:
    """One measurement in its own process (tagged JSON lines, like the other workers)."""
    from peers import Timer, result, single_thread

    single_thread()
    timer = Timer()
    try:
        import numpy as np

        timer.start("build")
        v, inputs = _vehicle_and_gust()
        timer.stop()
        n = v.system.n_states
        if stack == "featherbond":
            timer.start("simulate")
            res = v.simulate(T_END, inputs=inputs, n_out=201, rtol=RTOL, atol=1e-9)
            timer.stop()
            status = "ok" if res.success else f"failed: {res.message}"[:200]
            result("featherbond", PER_WING, n, timer, status=status,
                   final_state=np.asarray(res.y)[:, -1].tolist())
            return 0
        import fmpy

        from featherbond.fmi import export_fmu, find_compiler

        if find_compiler() is None:
            result("fmu", PER_WING, n, timer, status="not available: no C compiler")
            return 0
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "vehicle8.fmu"
            timer.start("compile")
            info = export_fmu(v.model, path, nominals=v.atol(1e-9) / RTOL)
            timer.stop()
            t_in = np.arange(0.0, T_END + dt_in / 2, dt_in)
            names = list(v.model.inputs)
            cols = []
            for i, name in enumerate(names):
                spec = inputs.get(name, float(v.system.u0[i]))
                vals = np.full(t_in.size, float(spec)) if isinstance(spec, (int, float)) \
                    else np.asarray(spec(t_in), dtype=float).reshape(-1)
                cols.append(vals)
            table = np.rec.fromarrays([t_in, *cols], names=["time"] + [
                info.inputs[nm] for nm in names])
            outs = [info.outputs[o] for o in v.model.outputs]
            timer.start("simulate")
            got = fmpy.simulate_fmu(str(path), stop_time=T_END, output_interval=dt_in,
                                    relative_tolerance=RTOL, input=table, output=outs,
                                    record_events=False)
            timer.stop()
        # agreement (not timed): the FMU's outputs against featherbond's on 201 points
        ref = v.simulate(T_END, inputs=inputs, t_eval=got["time"], rtol=RTOL, atol=1e-9)
        worst, where = 0.0, ""
        for o, fo in zip(v.model.outputs, outs, strict=True):
            a = np.asarray(got[fo], dtype=float)
            b = np.asarray(ref[o], dtype=float)
            dev = float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-9))
            if dev > worst:
                worst, where = dev, o
        timer.notes.append(f"max output deviation vs simulate {worst:.2e} of the peak "
                           f"({where}; inputs held over {dt_in:g} s by FMPy)")
        timer.notes.append(f"export: generate {info.timings['generate']:.2f} s, C compiler "
                           f"{info.timings['compile']:.2f} s")
        result("fmu", PER_WING, n, timer, status="ok", deviation=worst)
    except Exception as exc:  # noqa: BLE001 - report, don't crash
        result(stack, PER_WING, 0, timer, status=f"failed: {type(exc).__name__}: {exc}"[:200])
    return 0


@section("fmi", "FMU export of the 8-per-wing vehicle; FMPy (CVODE) vs simulate, 10 s")
def fmi_section(ctx: Context) -> list[dict]:
    env = worker_env([str(REPO / "src")])
    rows = []
    for stack, dt in (("fmu 1ms", DT_FAITHFUL), ("fmu 50ms", DT_COARSE),
                      ("featherbond", None)):
        cmd = [ctx.python, str(HERE), "--stack", stack.split()[0]]
        if dt is not None:
            cmd += ["--dt", str(dt)]
        rows.append(ctx.measure("fmi", stack, PER_WING, cmd, ctx.args.repeats, env))
    fine, coarse, fbr = rows
    exp = fine.get("compile")
    ctx.goals.append({"section": "fmi", "goal": "8/wing vehicle FMU export incl. compile < 60 s",
                      "met": None if exp is None else exp < 60.0,
                      "value": "not measured" if exp is None else f"{exp:.2f} s",
                      "note": next((n for n in fine.get("notes") or [] if "export" in n), "")})
    b = fbr.get("simulate")
    for row, info in ((fine, ""), (coarse, "(info) ")):
        a = row.get("simulate")
        ratio = a / b if a and b else None
        ctx.goals.append({
            "section": "fmi",
            "goal": f"{info}FMU under FMPy (CVODE), {row['stack'].split()[1]} inputs, within "
                    "3x of simulate (10 s run)",
            "met": None if ratio is None else ratio < 3.0,
            "value": "not measured" if ratio is None else
            f"{ratio:.2f}x ({a:.3f} s vs {b:.3f} s)",
            "note": next((n for n in row.get("notes") or [] if "deviation" in n), "")})
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--stack", choices=("fmu", "featherbond"), required=True)
    ap.add_argument("--dt", type=float, default=DT_FAITHFUL)
    a = ap.parse_args()
    sys.exit(worker(a.stack, a.dt))
