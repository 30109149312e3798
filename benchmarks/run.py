"""featherbond benchmarks: one table of build/derive/compile/simulate times and peak memory.

Run ``python benchmarks/run.py`` (``make bench``); see benchmarks/README.md for what is
measured and the flags.  The script never asserts timings: it prints the goals and whether
each one is met, and writes everything to ``benchmarks/results/bench.json``.

The script is a registry of named *sections* (``chain`` now; ``vehicle`` a placeholder;
more, e.g. ``reproduce`` or ``sweep``, can be added)::

    @section("sweep", "what it measures")
    def sweep_section(ctx: Context) -> list[dict]:
        return [ctx.row("sweep", "featherbond", n=..., simulate=..., status="ok")]

A section gets the parsed options and helpers in ``ctx`` (``ctx.measure`` runs one
measurement per fresh subprocess) and returns rows for the one printed table; it may
append goal verdicts to ``ctx.goals``.  Modules ``benchmarks/sections/*.py`` that register
sections with ``from run import section`` are imported automatically.

Every measurement runs in a fresh subprocess (per stack, N and repeat) with
``OMP_NUM_THREADS=1`` and ``OPENBLAS_NUM_THREADS=1``, so that memory and caches do not
leak between runs; the table shows the median of the repeats.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import platform
import selectors
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
# section modules do ``from run import section``: make that this very module, also when
# it runs as __main__, so that they register in the same SECTIONS
sys.modules.setdefault("run", sys.modules[__name__])

from peers import ATOL, DAMPING, FORCE, MASS, N_OUT, RTOL, STIFFNESS, T_END, TAG  # noqa: E402

DEFAULT_SIZES = (4, 16, 64, 130, 512)
DEFAULT_JSON = HERE / "results" / "bench.json"
BGT_VENV = HERE / ".peers" / "bgt"
BGT_DEFAULT_MAX_N = 16  # BGT takes ~19 s at N=16, ~290 s at N=64: N=64 only with --full
# Measured earlier on this kind of machine (2 cores), used when BGT N=64 is not run.
BGT_REFERENCE_DERIVE = {4: 1.2, 16: 19.0, 64: 290.0}
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
PHASES = ("build", "derive", "compile", "simulate", "repeat")
COLUMNS = ("section", "stack", "N", "states", "build s", "derive s", "compile s",
           "simulate s", "repeat s", "peak MiB", "status")
AGREE_RTOL = 1e-3  # final states of two stacks "agree" within this (relative to max |x|)


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- registry
@dataclass
class Section:
    name: str
    help: str
    func: Callable[[Context], list[dict]]


SECTIONS: dict[str, Section] = {}


def section(name: str, help: str = "") -> Callable:
    """Register ``func(ctx) -> rows`` as the benchmark section ``name``."""

    def deco(func: Callable[[Context], list[dict]]) -> Callable[[Context], list[dict]]:
        SECTIONS[name] = Section(name, help or (func.__doc__ or "").strip().split("\n")[0],
                                 func)
        return func

    return deco


def load_plugin_sections() -> None:
    """Import ``benchmarks/sections/*.py`` so that they can register more sections."""
    folder = HERE / "sections"
    if not folder.is_dir():
        return
    for path in sorted(folder.glob("*.py")):
        if path.name.startswith("_"):
            continue
        try:
            importlib.import_module(f"sections.{path.stem}")
        except Exception as exc:  # noqa: BLE001 - a broken plugin must not stop the rest
            log(f"[bench] could not load section module {path.name}: {exc}")


# --------------------------------------------------------------------------- measuring
@dataclass
class Sample:
    """One measurement (one subprocess)."""

    seconds: dict[str, float | None]
    peak_mib: float | None
    status: str
    states: int | None = None
    fingerprint: list[float] | None = None
    notes: list[str] = field(default_factory=list)
    timed_out: str | None = None  # the phase that timed out
    cpu_seconds: dict[str, float | None] = field(default_factory=dict)


def worker_env(extra_pythonpath: list[str] | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env.update(THREAD_ENV)
    env.setdefault("MPLBACKEND", "Agg")
    if extra_pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(
            extra_pythonpath + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


def run_worker(cmd: list[str], timeout: float, env: dict[str, str]) -> Sample:
    """Run one worker; ``timeout`` applies to each phase (and to start-up)."""
    with tempfile.TemporaryFile(mode="w+") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, env=env,
                                start_new_session=True)
        fd = proc.stdout.fileno()
        sel = selectors.DefaultSelector()
        sel.register(fd, selectors.EVENT_READ)
        phase = "start-up"
        deadline = time.monotonic() + timeout
        final: dict | None = None
        partial: dict[str, float | None] = {p: None for p in PHASES}
        timed_out = None
        buf = b""
        try:
            eof = False
            while not eof:
                left = deadline - time.monotonic()
                if left <= 0:
                    timed_out = phase
                    break
                if not sel.select(timeout=min(left, 1.0)):
                    if proc.poll() is not None:
                        break
                    continue
                chunk = os.read(fd, 65536)  # never blocks after select, unlike readline
                if not chunk:
                    eof = True
                buf += chunk
                *lines, buf = buf.split(b"\n")
                for raw in lines:
                    line = raw.decode("utf-8", "replace")
                    if not line.startswith(TAG):
                        continue
                    try:
                        msg = json.loads(line[len(TAG):])
                    except ValueError:
                        continue
                    if msg.get("event") == "start":
                        phase = msg["phase"]
                        deadline = time.monotonic() + timeout
                    elif msg.get("event") == "phase":
                        partial[msg["phase"]] = msg["seconds"]
                        phase = "after " + msg["phase"]
                        deadline = time.monotonic() + timeout
                    elif msg.get("event") == "result":
                        final = msg
        finally:
            sel.close()
            if proc.poll() is None and (timed_out or final is None):
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            proc.stdout.close()
        err.seek(0)
        stderr = err.read()
    if timed_out:
        return Sample(partial, None, f"timeout ({timed_out} > {timeout:g} s)",
                      timed_out=timed_out)
    if final is None:
        last = [ln for ln in stderr.strip().splitlines() if ln.strip()][-1:]
        why = last[0][:160] if last else f"exit code {proc.returncode}"
        return Sample(partial, None, f"failed: {why}")
    return Sample(final["seconds"], final.get("peak_mib"), final.get("status", "?"),
                  final.get("states"), final.get("fingerprint"), final.get("notes", []),
                  cpu_seconds=final.get("cpu_seconds") or {})


def median_or_none(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


@dataclass
class Context:
    args: argparse.Namespace
    goals: list[dict] = field(default_factory=list)
    python: str = sys.executable

    def row(self, section_name: str, stack: str, n: int | None = None,
            states: int | None = None, status: str = "ok", **extra) -> dict:
        r = {"section": section_name, "stack": stack, "n": n, "states": states,
             "build": None, "derive": None, "compile": None, "simulate": None,
             "repeat": None, "peak_mib": None, "status": status}
        r.update(extra)
        return r

    def measure(self, section_name: str, stack: str, n: int, cmd: list[str], repeats: int,
                env: dict[str, str] | None = None) -> dict:
        """Run ``cmd`` ``repeats`` times, each in a fresh process; return the median row."""
        env = env or worker_env()
        samples: list[Sample] = []
        for r in range(repeats):
            log(f"[bench] {section_name}: {stack} N={n} repeat {r + 1}/{repeats} ...")
            s = run_worker(cmd, self.args.timeout, env)
            samples.append(s)
            times = ", ".join(f"{p} {v:.4g}s" for p, v in s.seconds.items() if v is not None)
            log(f"[bench]   {s.status}: {times}")
            if not s.status.startswith("ok"):
                break
        good = [s for s in samples if s.status.startswith("ok")]
        use = good if len(good) == len(samples) else samples
        status = samples[-1].status if len(good) != len(samples) else good[0].status
        row = self.row(section_name, stack, n, next((s.states for s in use if s.states), None),
                       status)
        for p in PHASES:
            row[p] = median_or_none([s.seconds.get(p) for s in use])
        row["peak_mib"] = median_or_none([s.peak_mib for s in use])
        row["cpu_seconds"] = {p: median_or_none([s.cpu_seconds.get(p) for s in use])
                              for p in PHASES}
        row["repeats"] = len(samples)
        row["samples"] = [{"seconds": s.seconds, "cpu_seconds": s.cpu_seconds,
                           "peak_mib": s.peak_mib, "status": s.status} for s in samples]
        row["notes"] = sorted({note for s in samples for note in s.notes})
        row["fingerprint"] = next((s.fingerprint for s in use if s.fingerprint), None)
        row["timed_out"] = next((s.timed_out for s in samples if s.timed_out), None)
        return row


# --------------------------------------------------------------------------- featherbond worker
def featherbond_worker(n: int) -> int:
    """One featherbond measurement (runs in its own process): prints tagged JSON lines."""
    from peers import Timer, result, single_thread

    single_thread()
    timer = Timer()
    try:
        import numpy as np

        from featherbond.bondgraph import compile_model, derive, simulate
        from featherbond.bondgraph.examples import msd_chain
    except Exception as exc:  # noqa: BLE001 - report, don't crash
        result("featherbond", n, 0, timer,
               status=f"not available: {type(exc).__name__}: {exc}"[:200])
        return 0
    try:
        import featherbond

        timer.notes.append(f"featherbond {getattr(featherbond, '__version__', '?')}")
    except Exception:  # noqa: BLE001
        pass
    try:
        timer.start("build")
        g = msd_chain(n, m=MASS, k=STIFFNESS, b=DAMPING, force=FORCE)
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
        # a repeated run of the same model (shooting, sweeps): the integrator is reused
        timer.repeat("repeat", lambda: simulate(model, (0.0, T_END), t_eval=grid,
                                                rtol=RTOL, atol=ATOL))
    except Exception as exc:  # noqa: BLE001
        result("featherbond", n, 0, timer, status=f"failed: {type(exc).__name__}: {exc}"[:200])
        return 0
    y = np.asarray(res.y)
    ok = bool(res.success) and y.shape[-1] == N_OUT and bool(np.isfinite(y).all())
    status = "ok" if ok else f"failed: status {res.status}: {res.message}"[:200]
    result("featherbond", n, int(y.shape[0]), timer, status=status,
           final_state=y[:, -1].tolist() if ok else None)
    return 0


# --------------------------------------------------------------------------- chain section
def _rel_diff(a: list[float] | None, b: list[float] | None) -> float | None:
    if not a or not b or len(a) != len(b):
        return None
    scale = max(max(abs(x) for x in b), 1e-300)
    return max(abs(x - y) for x, y in zip(a, b, strict=True)) / scale


def fit_exponent(points: list[tuple[int, float]]) -> float | None:
    """Least-squares slope of log(t) against log(N)."""
    pts = [(math.log(n), math.log(t)) for n, t in points if t and t > 0]
    if len(pts) < 2:
        return None
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    if sxx == 0:
        return None
    return sum((x - mx) * (y - my) for x, y in pts) / sxx


def _bgt_ready(ctx: Context) -> tuple[dict | None, str]:
    """Create/reuse the BGT venv; return (status, reason-if-unusable)."""
    setup = HERE / "peers" / "setup_bgt.py"
    cmd = [ctx.python, str(setup), "--venv", str(BGT_VENV)]
    if ctx.args.no_apt:
        cmd.append("--no-apt")
    log("[bench] chain: preparing the BondGraphTools peer venv (benchmarks/.peers/bgt) ...")
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          env=worker_env())
    for line in proc.stdout.splitlines():
        if line.startswith("[setup_bgt]"):
            log("  " + line)
    try:
        status = json.loads(proc.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        status = None
    if not status or not status.get("ok"):
        why = (status or {}).get("reason") or f"setup_bgt.py exit code {proc.returncode}"
        return None, why
    return status, ""


@section("chain", "mass-spring-damper chain: build, derive, compile, simulate 0..10 s")
def chain_section(ctx: Context) -> list[dict]:
    """Chain of N mass-spring-dampers in featherbond, hand-written CasADi and BGT."""
    a = ctx.args
    rows: list[dict] = []
    sizes = sorted(set(a.sizes))
    fb_env = worker_env([str(REPO / "src")])
    here_run = str(Path(__file__).resolve())

    def fb_cmd(n: int) -> list[str]:
        return [ctx.python, here_run, "--worker", "featherbond", "--n", str(n)]

    def ca_cmd(n: int) -> list[str]:
        return [ctx.python, str(HERE / "peers" / "casadi_chain.py"), "--n", str(n)]

    plan: list[tuple[str, list[int], Callable[[int], list[str]], int, dict]] = []
    if "featherbond" in a.stacks:
        plan.append(("featherbond", sizes, fb_cmd, a.repeats, fb_env))
    if "casadi" in a.stacks:
        plan.append(("casadi", sizes, ca_cmd, a.repeats, worker_env()))
    if "bgt" in a.stacks:
        bgt_sizes = sizes if a.full else [n for n in sizes if n <= BGT_DEFAULT_MAX_N]
        if a.full and a.sizes_default:
            bgt_sizes = [n for n in sizes if n <= 64]
        not_run = [n for n in sizes if n not in bgt_sizes]
        if a.skip_peers:
            log("[bench] chain: BondGraphTools skipped (--skip-peers)")
            rows += [ctx.row("chain", "bgt", n, 2 * n, "skipped (--skip-peers)")
                     for n in bgt_sizes]
        else:
            status, why = _bgt_ready(ctx)
            if status is None:
                log(f"[bench] chain: SKIPPING BondGraphTools: {why}")
                rows += [ctx.row("chain", "bgt", n, 2 * n, f"skipped: {why}")
                         for n in bgt_sizes]
            else:
                py = str(BGT_VENV / "bin" / "python")
                no_sim = "" if status.get("sim") else status.get("sim_reason", "no solver")
                if no_sim:
                    log(f"[bench] chain: BondGraphTools simulate column skipped: {no_sim}")

                def bgt_cmd(n: int, no_sim: str = no_sim) -> list[str]:
                    cmd = [py, str(HERE / "peers" / "bgt_chain.py"), "--n", str(n)]
                    return cmd + (["--no-sim", no_sim] if no_sim else [])

                plan.append(("bgt", bgt_sizes, bgt_cmd, a.slow_repeats, worker_env()))
        if not_run:
            log(f"[bench] chain: BondGraphTools not run for N={not_run} "
                f"({'> 64' if a.full else '> 16; --full adds N=64'})")

    for stack, stack_sizes, cmd, repeats, env in plan:
        stopped_at = None
        for n in stack_sizes:
            if stopped_at is not None:
                rows.append(ctx.row("chain", stack, n, 2 * n,
                                    f"skipped (timeout at N={stopped_at})"))
                continue
            row = ctx.measure("chain", stack, n, cmd(n), repeats, env)
            row["states"] = row["states"] or 2 * n
            rows.append(row)
            if row.get("timed_out"):
                stopped_at = n

    _check_agreement(rows)
    _chain_goals(ctx, rows, sizes)
    return rows


def _check_agreement(rows: list[dict]) -> None:
    """Compare each stack's final state with the CasADi reference (same chain?)."""
    ref = {r["n"]: r.get("fingerprint") for r in rows
           if r["stack"] == "casadi" and r.get("fingerprint")}
    for r in rows:
        if r["stack"] == "casadi" or not r.get("fingerprint") or r["n"] not in ref:
            continue
        d = _rel_diff(r["fingerprint"], ref[r["n"]])
        r["diff_vs_casadi"] = d
        if d is not None and d > AGREE_RTOL and r["status"].startswith("ok"):
            r["status"] = f"ok, but x(10) differs from casadi by {d:.1e}"


def _get(rows: list[dict], stack: str, n: int, key: str) -> float | None:
    for r in rows:
        if r["stack"] == stack and r["n"] == n and r["status"].startswith("ok"):
            return r.get(key)
    return None


def _chain_goals(ctx: Context, rows: list[dict], sizes: list[int]) -> None:
    goals = ctx.goals

    def add(name: str, met: bool | None, value: str, note: str = "") -> None:
        goals.append({"section": "chain", "goal": name, "met": met, "value": value,
                      "note": note})

    # 1. derivation >= 1000x faster than BondGraphTools at N=64
    fb64 = _get(rows, "featherbond", 64, "derive")
    bgt64 = _get(rows, "bgt", 64, "derive")
    note = "BGT measured at N=64"
    if bgt64 is None:
        pts = [(r["n"], r["derive"]) for r in rows
               if r["stack"] == "bgt" and r["status"].startswith("ok") and r["derive"]]
        expo = fit_exponent(pts)
        if expo is not None:
            nmax, tmax = max(pts)
            extrap = tmax * (64 / nmax) ** expo
            note = (f"BGT N=64 not run (--full runs it): using the earlier reference "
                    f"{BGT_REFERENCE_DERIVE[64]:g} s; extrapolated from this run's BGT "
                    f"N={[p[0] for p in pts]} (exponent {expo:.2f}): {extrap:.0f} s")
        else:
            note = (f"BGT N=64 not run: using the earlier reference "
                    f"{BGT_REFERENCE_DERIVE[64]:g} s")
        bgt64 = BGT_REFERENCE_DERIVE[64]
    if fb64 is None:
        add("derive >= 1000x faster than BondGraphTools at N=64", None,
            "featherbond N=64 not measured", note)
    else:
        ratio = bgt64 / fb64
        add("derive >= 1000x faster than BondGraphTools at N=64", ratio >= 1000,
            f"{ratio:.0f}x ({bgt64:.4g} s / {fb64:.4g} s)", note)

    # 2. N=130 (260 states) derived in under 2 s
    fb130 = _get(rows, "featherbond", 130, "derive")
    add("N=130 (260 states) derived in < 2 s", None if fb130 is None else fb130 < 2.0,
        "not measured" if fb130 is None else f"{fb130:.3f} s")

    # 3. simulation within 2x of hand-written CasADi + CVODES, at every N measured.
    # featherbond's simulate() creates its CVODES integrator inside the call (grid and
    # tolerances are simulate() arguments), so the like-for-like CasADi time is
    # compile (integrator creation) + simulate (the call); the strict ratio is printed too.
    like, strict = [], []
    for n in sizes:
        f = _get(rows, "featherbond", n, "simulate")
        c_sim = _get(rows, "casadi", n, "simulate")
        c_int = _get(rows, "casadi", n, "compile")
        if f is not None and c_sim:
            strict.append((n, f / c_sim))
            if c_int is not None:
                like.append((n, f / (c_sim + c_int)))
    name = "simulate within 2x of CasADi + CVODES (every N)"
    if like:
        worst = max(r for _, r in like)
        add(name, worst <= 2.0,
            f"worst {worst:.2f}x; " + ", ".join(f"N={n}: {r:.2f}x" for n, r in like),
            "vs CasADi integrator creation + call, as featherbond's simulate() does both")
        add("(info) simulate vs CasADi integrator call alone", None,
            ", ".join(f"N={n}: {r:.2f}x" for n, r in strict))
    else:
        add(name, None, "not measured")

    # 3b. a repeated simulate (same model, new run) within 1.3x of CasADi's integrator call
    for n in (64, 512):
        f_rep = _get(rows, "featherbond", n, "repeat")
        c_sim = _get(rows, "casadi", n, "simulate")
        c_rep = _get(rows, "casadi", n, "repeat")
        gname = f"repeated simulate within 1.3x of the CasADi integrator call at N={n}"
        if f_rep is None or not c_sim:
            add(gname, None, "not measured")
            continue
        ratio = f_rep / c_sim
        note = "featherbond repeat column / casadi simulate column (one call)"
        if c_rep:
            note += f"; vs casadi's own repeated call: {f_rep / c_rep:.2f}x"
        add(gname, ratio <= 1.3, f"{ratio:.2f}x ({f_rep:.4g} s / {c_sim:.4g} s)", note)
    first = [(n, _get(rows, "featherbond", n, "simulate"), _get(rows, "featherbond", n,
                                                                  "repeat")) for n in sizes]
    pairs = [f"N={n}: {a / b:.1f}x" for n, a, b in first if a and b]
    if pairs:
        add("(info) featherbond first simulate / repeated simulate", None, ", ".join(pairs))

    # 4. cost roughly linear in N: fitted exponents (N >= 16, fixed overheads hide N=4)
    for stack in ("featherbond", "casadi", "bgt"):
        for phase in ("derive", "simulate"):
            pts = [(r["n"], r[phase]) for r in rows if r["stack"] == stack
                   and r["status"].startswith("ok") and r.get(phase)]
            big = [p for p in pts if p[0] >= 16]
            use = big if len(big) >= 2 else pts
            expo = fit_exponent(use)
            if stack == "featherbond":
                add(f"{phase} cost roughly linear in N (fitted exponent <= 1.3)",
                    None if expo is None else expo <= 1.3,
                    "not measured" if expo is None else f"exponent {expo:.2f}",
                    f"log-log fit over N={[p[0] for p in use]}")
            elif expo is not None:
                add(f"(info) {stack} {phase} exponent", None, f"{expo:.2f}",
                    f"N={[p[0] for p in use]}")


# --------------------------------------------------------------------------- vehicle section
# --------------------------------------------------------------------------- output
def fmt_seconds(v: float | None) -> str:
    if v is None:
        return "-"
    if v < 1:
        return f"{v:.4f}"
    if v < 100:
        return f"{v:.2f}"
    return f"{v:.1f}"


def table_lines(rows: list[dict]) -> list[str]:
    cells = [list(COLUMNS)]
    for r in rows:
        cells.append([
            r["section"], r["stack"], "-" if r["n"] is None else str(r["n"]),
            "-" if r["states"] is None else str(r["states"]),
            *(fmt_seconds(r.get(p)) for p in PHASES),
            "-" if r.get("peak_mib") is None else f"{r['peak_mib']:.1f}",
            r["status"],
        ])
    widths = [max(len(c[i]) for c in cells) for i in range(len(COLUMNS))]
    right = {2, 3, 4, 5, 6, 7, 8, 9}

    def fmt(c: list[str]) -> str:
        return "  ".join(c[i].rjust(widths[i]) if i in right else c[i].ljust(widths[i])
                         for i in range(len(c))).rstrip()

    lines = [fmt(cells[0]), "  ".join("-" * w for w in widths)]
    lines += [fmt(c) for c in cells[1:]]
    return lines


def goal_lines(goals: list[dict]) -> list[str]:
    out = []
    for g in goals:
        mark = {True: "MET    ", False: "NOT MET", None: "n/a    "}[g["met"]]
        if g["goal"].startswith("(info)"):
            mark = "info   "
        line = f"  [{mark}] {g['goal'].removeprefix('(info) ')}: {g['value']}"
        if g.get("note"):
            line += f"  ({g['note']})"
        out.append(line)
    return out


def environment() -> dict:
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    info = {
        "loadavg_at_end": load,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "threads_env": THREAD_ENV,
    }
    for mod in ("numpy", "scipy", "sympy", "casadi", "featherbond"):
        try:
            info[mod] = importlib.import_module(mod).__version__
        except Exception:  # noqa: BLE001
            info[mod] = None
    return info


# --------------------------------------------------------------------------- CLI
def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    argv = sys.argv[1:] if argv is None else argv
    if "--worker" not in argv:
        load_plugin_sections()
    ap = argparse.ArgumentParser(
        description="featherbond benchmarks (see benchmarks/README.md)",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--sections",
                    default="chain,vehicle,reproduce,sweep,fmi,flight,dae,control",
                    help=f"comma-separated sections to run; known: {', '.join(SECTIONS)}")
    ap.add_argument("--sizes", default=None,
                    help="comma-separated chain sizes N (default "
                         f"{','.join(map(str, DEFAULT_SIZES))})")
    ap.add_argument("--repeats", type=int, default=3,
                    help="repeats per (stack, N) for featherbond and casadi (median shown)")
    ap.add_argument("--slow-repeats", type=int, default=1,
                    help="repeats per N for the slow peer BondGraphTools")
    ap.add_argument("--stacks", default="featherbond,casadi,bgt",
                    help="comma-separated stacks for the chain section")
    ap.add_argument("--full", action="store_true",
                    help="also run BondGraphTools at N=64 (about 5 min; with --sizes: "
                         "at every size given)")
    ap.add_argument("--skip-peers", action="store_true",
                    help="skip BondGraphTools (no venv set-up); CasADi stays")
    ap.add_argument("--no-apt", action="store_true",
                    help="never apt-get install SUNDIALS for the BGT solver")
    ap.add_argument("--timeout", type=float, default=400.0,
                    help="seconds allowed per phase (derive, ...) of one measurement; on "
                         "timeout larger N are skipped for that stack")
    ap.add_argument("--json", type=Path, default=DEFAULT_JSON, help="where to write results")
    ap.add_argument("--list", action="store_true", help="list the sections and exit")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--n", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    args.sizes_default = args.sizes is None
    args.sizes = list(DEFAULT_SIZES) if args.sizes is None else [
        int(s) for s in args.sizes.split(",") if s.strip()]
    args.stacks = [s.strip() for s in args.stacks.split(",") if s.strip()]
    args.sections = [s.strip() for s in args.sections.split(",") if s.strip()]
    if args.repeats < 1 or args.slow_repeats < 1:
        ap.error("--repeats and --slow-repeats must be >= 1")
    unknown = [s for s in args.stacks if s not in ("featherbond", "casadi", "bgt")]
    if unknown:
        ap.error(f"unknown stack(s) {unknown}; known: featherbond, casadi, bgt")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.worker:
        if args.worker == "featherbond" and args.n:
            return featherbond_worker(args.n)
        print(f"unknown worker {args.worker}", file=sys.stderr)
        return 2
    if args.list:
        for s in SECTIONS.values():
            print(f"{s.name:12s} {s.help}")
        return 0
    for var, val in THREAD_ENV.items():
        os.environ[var] = val

    ctx = Context(args)
    rows: list[dict] = []
    t0 = time.time()
    try:
        load0 = os.getloadavg()
    except OSError:
        load0 = None
    for name in args.sections:
        sec = SECTIONS.get(name)
        if sec is None:
            log(f"[bench] unknown section {name!r}; known: {', '.join(SECTIONS)}")
            rows.append(ctx.row(name, "-", status="not available: unknown section"))
            continue
        try:
            rows += sec.func(ctx)
        except Exception as exc:  # noqa: BLE001 - one broken section must not lose the rest
            log(f"[bench] section {name} crashed: {type(exc).__name__}: {exc}")
            rows.append(ctx.row(name, "-", status=f"failed: {type(exc).__name__}: {exc}"))

    print()
    print(f"featherbond benchmarks: chain 0..{T_END:g} s, rtol {RTOL:g}, atol {ATOL:g}, "
          f"m={MASS:g} k={STIFFNESS:g} b={DAMPING:g} F={FORCE:g}; median of "
          f"{args.repeats} (BGT {args.slow_repeats}) fresh-process runs; peak = max RSS")
    if load0 is not None and load0[0] > (os.cpu_count() or 1) * 0.75:
        print(f"note: load average {load0[0]:.1f} on {os.cpu_count()} cores at the start: "
              "wall times are inflated (the JSON also has CPU times)")
    for line in table_lines(rows):
        print(line)
    if ctx.goals:
        print()
        print("goals (printed, never asserted):")
        for line in goal_lines(ctx.goals):
            print(line)

    args.json.parent.mkdir(parents=True, exist_ok=True)
    out = {
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "wall_seconds": time.time() - t0,
        "loadavg_at_start": load0,
        "argv": sys.argv[1:] if argv is None else argv,
        "settings": {"sizes": args.sizes, "repeats": args.repeats,
                     "slow_repeats": args.slow_repeats, "stacks": args.stacks,
                     "full": args.full, "skip_peers": args.skip_peers,
                     "timeout_per_phase_s": args.timeout, "sections": args.sections,
                     "chain": {"m": MASS, "k": STIFFNESS, "b": DAMPING, "force": FORCE,
                               "t_end": T_END, "n_out": N_OUT, "rtol": RTOL, "atol": ATOL}},
        "environment": environment(),
        "columns": list(COLUMNS),
        "rows": rows,
        "goals": ctx.goals,
    }
    args.json.write_text(json.dumps(out, indent=1) + "\n")
    print(f"\nwritten {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
