"""The ``featherbond`` command line.

::

    featherbond reproduce [--out DIR] [--feathers-per-wing N] [--only fig12 fig14 ...]
                          [--set section.name=value ...] [--quick] [--single-file]
    featherbond simulate  [--feathers-per-wing N] [--t-end T] [--gust 25] [--out FILE.csv]
    featherbond linearize [--feathers-per-wing N] --out ss.npz [--mat ss.mat]
                          [--inputs NAME ...] [--outputs NAME ...]
    featherbond draw      SUBSYSTEM --out FILE.svg
    featherbond sweep     SPEC.toml [--scheduler ADDRESS] [--out DIR] [--single-file]
    featherbond model     MODEL.toml [--equations] [--latex] [--t-end T] [--csv F]
                          [--linearize F.npz] [--draw F.svg] [--set NAME=VALUE ...]
    featherbond fmu       MODEL --out NAME.fmu [--kind me|cs] [--fmi 3|2]
    featherbond fly       --out DIR [--mode glide|flap] [--feathers-per-wing N] [--strips M]
                          [--speed V] [--gust A] [--gust-length L] [--t-end T] [--lag ...]
                          [--gust-kind one_minus_cosine|front|dryden|von_karman]
                          [--sweep-deg DEG] [--gust-side both|l|r] [--intensity I]
                          [--altitude H] [--seed S] [--seeds N]
                          [--flap-start orbit|featherless_orbit] [--warm-up-periods N]
                          (MODEL: a model file .toml, or vehicle, feather, motor, wing, body)

Errors of the library (:class:`featherbond.bondgraph.errors.BondGraphError` and its
subclasses, and study-file errors) are printed as one line on stderr, exit code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import __version__
from .bondgraph.errors import BondGraphError

SUBSYSTEMS = ("body", "motor", "mechanism", "wing", "feather", "vehicle")


class CLIError(Exception):
    """A usage problem found after parsing (printed like a library error, exit code 2)."""


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    parts = [p.strip().lstrip("- ").strip() for p in text.splitlines() if p.strip()]
    return "; ".join(parts)


def _setup_from(args: argparse.Namespace) -> Any:
    from .studies.paper import PaperSetup
    from .uav.params import parse_assignments

    setup = PaperSetup.quick() if getattr(args, "quick", False) else PaperSetup()
    if getattr(args, "feathers_per_wing", None) is not None:
        setup = setup.with_values({"paper.feathers_per_wing": args.feathers_per_wing})
    if getattr(args, "vehicle", None):
        setup = dataclasses.replace(setup, vehicle_file=str(args.vehicle))
    sets = list(getattr(args, "set", None) or [])
    paper_sets = {}
    vehicle_sets = []
    for item in sets:
        key, sep, val = item.partition("=")
        if sep and key.strip().startswith("paper."):
            paper_sets[key.strip()] = val.strip()
        else:
            vehicle_sets.append(item)
    if paper_sets:
        setup = setup.with_values(paper_sets)
    if vehicle_sets:
        setup = setup.with_values(parse_assignments(vehicle_sets))
    setup.validate()
    setup.params()  # check the overrides now, before any work
    return setup


def _params_from(args: argparse.Namespace) -> Any:
    from .uav import VehicleParameters
    from .uav.params import parse_assignments

    p = VehicleParameters.load(getattr(args, "vehicle", None))
    sets = getattr(args, "set", None)
    return p.override(parse_assignments(list(sets))) if sets else p


def _progress(args: argparse.Namespace) -> bool | None:
    return False if getattr(args, "no_progress", False) else None


# ------------------------------------------------------------------------------------------
def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, list):
        return " : ".join(_fmt(x, digits) for x in v)
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def _headline_text(h: dict[str, Any]) -> str:
    p = h["paper"]
    rows = [("z without GMS (m)", p["z_no_gms_m"], h.get("z_no_gms_m")),
            ("z with GMS (m)", p["z_gms_m"], h.get("z_gms_m")),
            ("mitigation (%)", p["mitigation_pct"], h.get("mitigation_pct")),
            ("roll without GMS (rad)", p["roll_no_gms_rad"], h.get("roll_no_gms_rad")),
            ("roll with GMS (rad)", p["roll_gms_rad"], h.get("roll_gms_rad")),
            ("coil current peaks (A)", "35:25:15", h.get("current_peaks_A")),
            ("current ratio", p["current_ratio"], h.get("current_ratio")),
            ("model order", p["order"], h.get("order")),
            ("A / B / C", "132x132 / 132x34 / 34x132",
             " / ".join("x".join(map(str, h.get(k) or [])) for k in ("A_shape", "B_shape",
                                                                       "C_shape"))),
            ("poles at origin / RHP", f"{p['poles_origin']} / {p['poles_rhp']}",
             f"{_fmt(h.get('poles_origin'))} / {_fmt(h.get('poles_rhp'))}"),
            ("unstable", p["unstable"], h.get("unstable")),
            ("top wing rate (rad/s)", f"about {p['wing_top_angular_velocity_rad_s']:g}",
             h.get("wing_omega_max_rad_s")),
            ("flapping frequency (Hz)", "not stated", h.get("flapping_frequency_hz"))]
    w = max(len(r[0]) for r in rows)
    lines = [f"{'':{w}}  {'paper':>26}  {'ours':>26}"]
    lines += [f"{a:{w}}  {_fmt(b):>26}  {_fmt(c):>26}" for a, b, c in rows]
    return "\n".join(lines)


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .report import reproduce

    setup = _setup_from(args)
    t0 = time.perf_counter()
    quiet = args.quiet

    def log(msg: str) -> None:
        if not quiet:
            print(msg, file=sys.stderr)

    command = "featherbond " + " ".join(args.argv) if getattr(args, "argv", None) else ""
    out = reproduce(setup, args.out, only=args.only, progress=_progress(args), log=log,
                    command=command, single_file=args.single_file)
    print(_headline_text(out.headline))
    for note in out.results.notes():
        print(f"incomplete: {note}")
    print(f"report: {out.index}  ({time.perf_counter() - t0:.1f} s)")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    import numpy as np

    from .bondgraph import simulate
    from .studies.paper import PaperSetup
    from .uav import Vehicle

    p = _params_from(args)
    v = Vehicle.build(p, feathers_per_wing=args.feathers_per_wing, gravity=args.gravity)
    setup = PaperSetup(gust_amplitude=args.gust, gust_length_m=args.gust_length,
                       gust_t_start=args.gust_start, duration=args.t_end, gust_side=args.side,
                       gust_front=args.front, gust_sweep_deg=args.sweep)
    inputs = v.field_inputs(setup.field(p)) if args.gust else None
    x0 = v.steady_flapping(t_warm=args.warm_up) if args.warm_up > 0 else None
    r = simulate(v.model, (0.0, args.t_end), x0=x0, inputs=inputs, n_out=args.n_out,
                 atol=v.atol())
    state = {0: "ok", -1: "solver failure", 1: "diverged"}.get(r.status, str(r.status))
    print(f"{v.system.n_states} states, {args.feathers_per_wing} feathers per wing, "
          f"gravity {args.gravity}, {args.t_end:g} s: {state} ({r.message}) in "
          f"{r.wall_time:.2f} s")
    for name in ("cm_z", "body.roll", f"wing_{args.side}.load"):
        y = np.asarray(r[name])
        print(f"  peak |{name}| = {float(np.max(np.abs(y))):.4g}")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        r.to_csv(str(args.out))
        print(f"wrote {args.out}")
    return 0 if r.status == 0 else 1


def cmd_linearize(args: argparse.Namespace) -> int:
    from .uav import Vehicle

    p = _params_from(args)
    v = Vehicle.build(p, feathers_per_wing=args.feathers_per_wing, gravity=args.gravity)
    inputs = args.inputs or v.controllable_inputs
    outputs = args.outputs or v.conjugate_outputs
    if args.at is not None:
        from .bondgraph import linearize

        lin = linearize(v.model, inputs=inputs, outputs=outputs, at=args.at,
                        simulate_options={"atol": v.atol()})
        print(f"linearized at t = {args.at:g} s of a run from the initial state")
    else:
        lin = v.linearize(inputs=inputs, outputs=outputs)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    lin.save_npz(str(args.out))
    if args.mat:
        lin.save_mat(str(args.mat))
    c = lin.pole_counts()
    sh = lin.shapes
    print(f"A {sh['A'][0]}x{sh['A'][1]}, B {sh['B'][0]}x{sh['B'][1]}, "
          f"C {sh['C'][0]}x{sh['C'][1]}, D {sh['D'][0]}x{sh['D'][1]}; poles: "
          f"{c['origin']} at the origin, {c['rhp']} in the right half plane, {c['lhp']} left")
    print(f"wrote {args.out}" + (f" and {args.mat}" if args.mat else ""))
    return 0


def cmd_draw(args: argparse.Namespace) -> int:
    try:
        from .bondgraph.draw import draw_svg
    except ImportError as exc:
        raise CLIError(f"drawing is not available: {exc}") from None
    from .uav import build_vehicle, mechanism
    from .uav.harness import body_harness, feather_harness, motor_harness, wing_harness

    p = _params_from(args)
    n = args.feathers_per_wing
    # components with external ports are drawn in their harness, so that causality can
    # be assigned and the causal strokes drawn
    graphs = {"body": lambda: body_harness(p), "motor": lambda: motor_harness(p),
              "mechanism": lambda: mechanism(p),
              "wing": lambda: wing_harness(p, n), "feather": lambda: feather_harness(p, max(n, 1)),
              "vehicle": lambda: build_vehicle(p, n)}
    g = graphs[args.subsystem]()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    draw_svg(g, args.out, flatten_components=args.flatten)
    print(f"wrote {args.out}")
    return 0


def cmd_model(args: argparse.Namespace) -> int:
    from .bondgraph import compile_model, derive, linearize, load_model, simulate
    from .uav.params import parse_assignments

    g = load_model(args.file)
    system = derive(g)
    print(f"{system.name}: {system.n_states} states, {len(system.inputs)} inputs, "
          f"{len(system.outputs)} outputs, {len(system.params)} parameters"
          + (f"; dependent storage: {', '.join(system.causality.derivative)}"
             if system.causality.derivative else ""))
    if args.equations:
        print(system)
    if args.latex:
        print(system.latex())
    model = compile_model(system, parse_assignments(args.set) if args.set else None)
    code = 0
    if args.t_end is not None:
        r = simulate(model, (0.0, args.t_end), method=args.method)
        print(f"simulate 0..{args.t_end:g} s ({args.method}): {r.message}")
        for name in system.outputs:
            print(f"  {name}(t_end) = {r[name][-1]:.6g}")
        if args.csv:
            r.to_csv(str(args.csv))
            print(f"wrote {args.csv}")
        code = 0 if r.success else 1
    if args.linearize:
        lin = linearize(model)
        lin.save_npz(str(args.linearize))
        counts = lin.pole_counts()
        print(f"A {lin.A.shape[0]}x{lin.A.shape[1]}, B {lin.B.shape[0]}x{lin.B.shape[1]}; "
              f"poles: {counts['origin']} at the origin, {counts['rhp']} in the right half "
              f"plane; wrote {args.linearize}")
    if args.draw:
        from .bondgraph.draw import draw_svg

        draw_svg(g, str(args.draw))
        print(f"wrote {args.draw}")
    return code


FMU_BUILTINS = ("vehicle", "feather", "motor", "wing", "body")


def cmd_fmu(args: argparse.Namespace) -> int:
    from .bondgraph import compile_model, derive, load_model
    from .fmi import export_fmu

    nominals = None
    if args.model in FMU_BUILTINS:
        from .uav import Vehicle
        from .uav.harness import body_harness, feather_harness, motor_harness, wing_harness

        p = _params_from(args)
        n = args.feathers_per_wing
        if args.model == "vehicle":
            v = Vehicle.build(p, feathers_per_wing=n)
            model, nominals = v.model, v.atol(1.0)  # PZT charges get nominal 1e-6
        else:
            graphs = {"feather": lambda: feather_harness(p, max(n, 1)),
                      "motor": lambda: motor_harness(p),
                      "wing": lambda: wing_harness(p, n), "body": lambda: body_harness(p)}
            model = compile_model(derive(graphs[args.model]()))
    elif args.model.endswith(".toml"):
        from .uav.params import parse_assignments

        model = compile_model(derive(load_model(args.model)),
                              parse_assignments(args.set) if args.set else None)
    else:
        raise CLIError(f"MODEL {args.model!r} is neither a model file (.toml) nor a built-in "
                       f"({', '.join(FMU_BUILTINS)})")
    info = export_fmu(model, args.out, kind=args.kind, fmi_version=args.fmi,
                      nominals=nominals)
    kind = "model exchange" if info.kind == "me" else "co-simulation"
    print(f"wrote {info.path}: FMI {info.fmi_version}.0 {kind}, {info.n_states} states, "
          f"{info.n_inputs} inputs, {info.n_outputs} outputs, {info.n_parameters} parameters "
          f"(generated {info.timings['generate']:.1f} s, compiled "
          f"{info.timings['compile']:.1f} s)")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    try:
        from .studies.runner import run_study
        from .studies.spec import load_study
    except ImportError as exc:
        raise CLIError(f"parameter sweeps are not available yet (featherbond.studies.runner "
                       f"could not be imported: {exc})") from None
    study = load_study(args.spec)
    out = args.out if args.out is not None else Path("results/studies") / study.name
    summary = run_study(study, out, scheduler=args.scheduler, n_workers=args.workers,
                        progress=not args.no_progress, retry_failed=args.retry_failed)
    print(summary)
    print(f"results: {summary.results}")
    from .report.sweep import write_sweep_report
    from .studies.store import collect

    df = collect(out, study, write=False)
    if len(df):
        command = "featherbond " + " ".join(args.argv) if getattr(args, "argv", None) else ""
        page = write_sweep_report(df, out, study.param_names, list(study.metrics), study.name,
                                  command=command, single_file=args.single_file,
                                  timings={"run": summary.run_s, "total": summary.wall_s})
        print(f"report: {page}")
    return 0


# ------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    from .report import SECTIONS

    ap = argparse.ArgumentParser(
        prog="featherbond",
        description="Bond-graph model of a gust-mitigating flapping-wing UAV (Abbasi, "
                    "Mahmood & Khaliq 2021): reproduce the paper, simulate, linearize, draw, "
                    "sweep.")
    ap.add_argument("--version", action="version", version=f"featherbond {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def vehicle_opts(sp: argparse.ArgumentParser, feathers_default: int | None = 8) -> None:
        sp.add_argument("--feathers-per-wing", "-n", type=int, default=feathers_default,
                        metavar="N", help="EM covert feathers per wing (0: without the GMS; "
                                          "default %(default)s)")
        sp.add_argument("--vehicle", metavar="FILE.toml", default=None,
                        help="vehicle file (default: the packaged smartbird.toml)")
        sp.add_argument("--set", action="append", default=[], metavar="section.name=value",
                        help="override a vehicle-file value (repeatable)")

    r = sub.add_parser("reproduce", help="run the paper's Section 4 and write the report",
                       description="Run every scenario of the paper's Figs. 12-17, the "
                                   "linearizations and the sensitivity study; write "
                                   "index.html, PNG and SVG figures, CSVs and headline.json.")
    r.add_argument("--out", "-o", type=Path, default=Path("results/paper"), metavar="DIR",
                   help="output directory (default %(default)s)")
    r.add_argument("--feathers-per-wing", "-n", type=int, default=None, metavar="N",
                   help="feathers per wing of the GMS vehicle (default 8)")
    r.add_argument("--vehicle", metavar="FILE.toml", default=None,
                   help="vehicle file (default: the packaged smartbird.toml)")
    r.add_argument("--only", nargs="+", choices=SECTIONS, metavar="FIG",
                   help=f"make only these figures ({', '.join(SECTIONS)}); the sensitivity "
                        "study runs only with 'sensitivity'")
    r.add_argument("--set", action="append", default=[], metavar="section.name=value",
                   help="override a vehicle-file value, or a scenario setting as "
                        "paper.<field>=value (e.g. paper.duration=5); repeatable")
    r.add_argument("--quick", action="store_true",
                   help="short configuration for tests: 4 s from an 8 s warm-up, a fixed 1 m "
                        "gust (no calibration), one sensitivity key")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--quiet", "-q", action="store_true", help="no stage log on stderr")
    r.add_argument("--single-file", action="store_true",
                   help="inline the figures and data files into index.html (data URIs), so "
                        "the page can be sent on its own")
    r.set_defaults(func=cmd_reproduce)

    s = sub.add_parser("simulate", help="simulate the vehicle under a 1-cosine gust",
                       description="Simulate the vehicle, from steady flapping, under a "
                                   "vertical 1-cosine gust field and print peak values; "
                                   "optionally write every signal as CSV.")
    vehicle_opts(s)
    s.add_argument("--t-end", type=float, default=3.0, metavar="T",
                   help="end time, s (default %(default)s)")
    s.add_argument("--gust", type=float, default=25.0, metavar="M_S",
                   help="peak gust speed, m/s (0: no gust; default %(default)s)")
    s.add_argument("--gust-length", type=float, default=1.0, metavar="M",
                   help="gust length, m (default %(default)s)")
    s.add_argument("--gust-start", type=float, default=0.5, metavar="T0",
                   help="gust onset, s (default %(default)s)")
    s.add_argument("--side", choices=("l", "r"), default="r",
                   help="wing the gust reaches first (default %(default)s)")
    s.add_argument("--front", choices=("swept", "side"), default="swept",
                   help="'swept': the gust over the whole span, its front swept so it "
                        "reaches --side first; 'side': only that side of the vehicle "
                        "(default %(default)s)")
    s.add_argument("--sweep", type=float, default=45.0, metavar="DEG",
                   help="sweep of the swept front, deg (0: both wings at once; default "
                        "%(default)s)")
    s.add_argument("--gravity", choices=("balanced", "world"), default="balanced",
                   help="'balanced': the paper's mean lift balances the weight; 'world': "
                        "gravity on every mass, no lift (default %(default)s)")
    s.add_argument("--warm-up", type=float, default=16.0, metavar="T",
                   help="start from steady flapping reached after T s from rest (0: from "
                        "rest; default %(default)s)")
    s.add_argument("--n-out", type=int, default=601, help="output points (default %(default)s)")
    s.add_argument("--out", "-o", type=Path, default=None, metavar="FILE.csv",
                   help="write every state, output and input as CSV")
    s.set_defaults(func=cmd_simulate)

    lz = sub.add_parser("linearize", help="linearize the vehicle; write A, B, C, D",
                        description="Linearize the vehicle at its initial state (or, with "
                                    "--at T, at the state a run from it reaches at T, as "
                                    "20-SIM linearizes at the current simulation state) and "
                                    "nominal inputs; write A, B, C, D and the state, input "
                                    "and output names (npz, optionally MATLAB .mat). "
                                    "Default: the controllable inputs and their conjugate "
                                    "outputs (the paper's B and C).")
    vehicle_opts(lz)
    lz.add_argument("--out", "-o", type=Path, required=True, metavar="SS.npz",
                    help="output .npz file")
    lz.add_argument("--mat", type=Path, default=None, metavar="SS.mat",
                    help="also write a MATLAB .mat file")
    lz.add_argument("--inputs", nargs="+", metavar="NAME", default=None,
                    help="input names (default: the controllable inputs)")
    lz.add_argument("--outputs", nargs="+", metavar="NAME", default=None,
                    help="output names (default: the conjugate outputs)")
    lz.add_argument("--at", type=float, default=None, metavar="T",
                    help="linearize at time T of a run from the initial state")
    lz.add_argument("--gravity", choices=("balanced", "world"), default="world",
                    help="gravity on every mass ('world', default) or balanced by the mean "
                         "lift")
    lz.set_defaults(func=cmd_linearize)

    d = sub.add_parser("draw", help="draw a subsystem's bond graph as SVG (needs Graphviz)",
                       description="Draw the bond graph of one subsystem as SVG with "
                                   "Graphviz's dot.")
    d.add_argument("subsystem", choices=SUBSYSTEMS, help="the subsystem to draw")
    vehicle_opts(d)
    d.add_argument("--out", "-o", type=Path, required=True, metavar="FILE.svg",
                   help="output SVG file")
    d.add_argument("--flatten", action="store_true",
                   help="draw every element of the flattened model, not one box per component")
    d.set_defaults(func=cmd_draw)

    mo = sub.add_parser("model", help="derive, simulate, linearize or draw any model file",
                        description="The engine on a bond-graph model file (TOML, see "
                                    "docs/model-files.md): print its equations, simulate it, "
                                    "linearize it, draw it.")
    mo.add_argument("file", type=Path, metavar="MODEL.toml", help="model file")
    mo.add_argument("--equations", action="store_true", help="print the derived equations")
    mo.add_argument("--latex", action="store_true", help="print them as LaTeX (small models)")
    mo.add_argument("--t-end", type=float, default=None, metavar="T",
                    help="simulate 0..T s (nominal inputs)")
    mo.add_argument("--method", default="bdf", help="solver (default %(default)s)")
    mo.add_argument("--csv", type=Path, default=None, metavar="FILE.csv",
                    help="write the simulation's signals")
    mo.add_argument("--linearize", type=Path, default=None, metavar="FILE.npz",
                    help="write A, B, C, D and the names at the initial state")
    mo.add_argument("--draw", type=Path, default=None, metavar="FILE.svg",
                    help="draw the bond graph with its causal strokes")
    mo.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a parameter of the derived model (repeatable)")
    mo.set_defaults(func=cmd_model)

    fm = sub.add_parser("fmu", help="export a model as an FMU (FMI 3.0 or 2.0)",
                        description="Export a model file or a built-in subsystem as an FMU "
                                    "(model exchange or co-simulation) for FMPy, Modelica "
                                    "tools, Simulink or 20-SIM (see docs/fmi.md). Needs a C "
                                    "compiler. --set overrides a vehicle-file value for the "
                                    "built-ins, a model parameter for a .toml file.")
    fm.add_argument("model", metavar="MODEL",
                    help=f"a model file (.toml) or a built-in: {', '.join(FMU_BUILTINS)}")
    vehicle_opts(fm)
    fm.add_argument("--out", "-o", type=Path, required=True, metavar="NAME.fmu",
                    help="the FMU to write")
    fm.add_argument("--kind", choices=("me", "cs"), default="me",
                    help="me: model exchange, cs: co-simulation (default %(default)s)")
    fm.add_argument("--fmi", type=int, choices=(3, 2), default=3,
                    help="FMI version (default %(default)s)")
    fm.set_defaults(func=cmd_fmu)

    w = sub.add_parser("sweep", help="run (or resume) a parameter study on Dask",
                       description="Run or resume a parameter study file (see docs/studies.md).")
    w.add_argument("spec", type=Path, metavar="SPEC.toml", help="study file")
    w.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="'serial', or the address of a Dask scheduler (default: a local "
                        "cluster)")
    w.add_argument("--out", "-o", type=Path, default=None, metavar="DIR",
                   help="output directory (default results/studies/<study name>)")
    w.add_argument("--workers", "-j", type=int, default=None,
                   help="workers of the local cluster")
    w.add_argument("--retry-failed", action="store_true", help="rerun the failed cases too")
    w.add_argument("--no-progress", action="store_true", help="no progress bar")
    w.add_argument("--single-file", action="store_true",
                   help="inline the figures and data files into report.html (data URIs)")
    w.set_defaults(func=cmd_sweep)

    fl = sub.add_parser("fly", help="trim or flap the flying vehicle; write flight.json",
                        description="Gliding trim and modes, or the flapping orbit and its "
                                    "Floquet multipliers, and a world-frame gust response "
                                    "(1-cosine, front, Dryden or von Karman) with and without "
                                    "the GMS (see docs/flight.md).")
    fl.add_argument("--out", "-o", type=Path, required=True, metavar="DIR")
    fl.add_argument("--mode", choices=("glide", "flap"), default="glide")
    fl.add_argument("--feathers-per-wing", type=int, default=8)
    fl.add_argument("--strips", type=int, default=8)
    fl.add_argument("--speed", type=float, default=None,
                    help="m/s (default 8 in a glide, 9 flapping)")
    fl.add_argument("--gust-kind", default="one_minus_cosine",
                    choices=("one_minus_cosine", "front", "dryden", "von_karman"),
                    help="the world-frame gust field (default %(default)s)")
    fl.add_argument("--gust", type=float, default=2.0,
                    help="1-cosine peak or front's held wind, m/s (0: no gust; default "
                         "%(default)s)")
    fl.add_argument("--gust-length", type=float, default=2.0,
                    help="m, onset to peak (1-cosine, front)")
    fl.add_argument("--sweep-deg", type=float, default=None, metavar="DEG",
                    help="the gust front's angle to the span, deg, > 0: right wing first "
                         "(default 45 for a front, 0 otherwise)")
    fl.add_argument("--gust-side", choices=("both", "l", "r"), default="both",
                    help="the field covers both wings, or only world y > 0 (l) or y < 0 (r)")
    fl.add_argument("--intensity", default="moderate",
                    help="turbulence: light, moderate, severe or W20 in m/s (default "
                         "%(default)s)")
    fl.add_argument("--altitude", type=float, default=50.0, help="turbulence scales, m")
    fl.add_argument("--seed", type=int, default=0, help="first turbulence seed")
    fl.add_argument("--seeds", type=int, default=1,
                    help="turbulence seeds to run (one seed is one sample; default 1)")
    fl.add_argument("--t-end", type=float, default=3.0, help="gust response duration, s")
    fl.add_argument("--lag", choices=("wagner", "kuessner", "none"), default="wagner")
    fl.add_argument("--flap-start", choices=("orbit", "featherless_orbit"), default="orbit",
                    help="flapping with feathers: start on the vehicle's own orbit, or on "
                         "the featherless orbit carried over and flown on (default "
                         "%(default)s)")
    fl.add_argument("--warm-up-periods", type=int, default=2,
                    help="periods flown from the featherless orbit before the gust")
    fl.set_defaults(func=cmd_fly)

    ct_ = sub.add_parser("control", help="design gust-load alleviation controllers; compare "
                                         "them on the nonlinear vehicle; write control.json",
                         description="LQR, H2 and a hybrid designed on the linearized gliding "
                                     "trim, run as digital controllers on the nonlinear "
                                     "flying vehicle in 1-cosine gusts, against the passive "
                                     "GMS and the vents held shut (see docs/control.md).")
    ct_.add_argument("--out", "-o", type=Path, required=True, metavar="DIR")
    ct_.add_argument("--design", choices=("lqr", "h2", "hybrid", "all"), default="all")
    ct_.add_argument("--controller", metavar="FILE.toml", default=None,
                     help="controller file (default: the packaged control/data/default.toml)")
    ct_.add_argument("--amplitudes", type=float, nargs="+", default=None, metavar="A",
                     help="gust amplitudes, m/s (default 1 5 10 15 20 25)")
    ct_.add_argument("--workers", type=int, default=2, help="Dask workers (default 2)")
    ct_.add_argument("--scheduler", default=None,
                     help="'serial', or the address of a Dask scheduler (default: a local "
                          "cluster of --workers)")
    ct_.add_argument("--no-robustness", action="store_true",
                     help="skip the +-30 %% robustness study")
    ct_.add_argument("--no-comparison", action="store_true",
                     help="only the designs' linear facts (no nonlinear runs)")
    ct_.set_defaults(func=cmd_control)
    return ap


def cmd_fly(args: argparse.Namespace) -> int:
    import json

    from .flight.case import FlightCase, run_case

    if args.feathers_per_wing < 0:
        raise CLIError(f"--feathers-per-wing {args.feathers_per_wing}: must be >= 0")
    speed = args.speed if args.speed is not None else (8.0 if args.mode == "glide" else 9.0)
    intensity: str | float = args.intensity
    try:
        intensity = float(args.intensity)
    except ValueError:
        pass
    case = FlightCase(mode=args.mode, feathers_per_wing=args.feathers_per_wing,
                      strips=args.strips, speed=speed, gust_kind=args.gust_kind,
                      gust_amplitude=args.gust, gust_length_m=args.gust_length,
                      sweep_deg=args.sweep_deg, gust_side=args.gust_side,
                      turbulence_intensity=intensity, altitude_m=args.altitude,
                      seed=args.seed, seeds=args.seeds, duration_s=args.t_end,
                      lag=None if args.lag == "none" else args.lag,
                      flap_start=args.flap_start, warm_up_periods=args.warm_up_periods)
    from .report.fly import write_fly_report

    t0 = time.perf_counter()
    series: dict[str, Any] = {}
    data = run_case(case, series)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "flight.json").write_text(json.dumps(data, indent=2, default=str), encoding="utf-8")
    index = write_fly_report(data, series, out,
                             command="featherbond " + " ".join(getattr(args, "argv", [])))
    if data.get("trim"):
        tr = data["trim"]
        print(f"trim: {tr['status']}, residual {tr['residual']:.2g}, V {tr['speed_m_s']:.3f} "
              f"m/s, gamma {tr['gamma_rad']:.4f} rad, elevator {tr['elevator_rad']:.4f} rad")
        for m in data["modes"]:
            if m["group"] in ("longitudinal", "lateral"):
                print(f"  {m['name']}: period {m['period_s']}, damping {m['damping_ratio']:.3f}"
                      f", time constant {m['time_constant_s']:.3g} s")
    if data.get("orbit"):
        o = data["orbit"]
        print(f"orbit: {o['status']}, residual {o['residual']:.2g}, T {o['period_s']:.4f} s, "
              f"voltage {o['voltage_V']:.3f} V; max |multiplier| {data['floquet_max_abs']}"
              + (" (the vehicle without feathers)" if o.get("feathers_per_wing") == 0
                 and case.feathers_per_wing > 0 else ""))
    start = data.get("flap_start")
    if start:
        print(f"flapping start: {start['status']}: {start['note']}, {start['periods']} "
              f"periods")
    g = data.get("gust")
    if g:
        print(f"gust: {g.get('field')}" + (f" ({g['statistic']})" if "statistic" in g else ""))
        for tag in ("with_gms", "without_gms"):
            r = g.get(tag)
            if r is None:
                print(f"  {g.get('status')}")
                break
            if r.get("status") != "ok":
                print(f"  {tag}: {r.get('status')}")
                continue
            print(f"  {tag}: z {r['deviation_z_m']:.4g} m, y {r['deviation_y_m']:.4g} m, roll "
                  f"{r['roll_rad']:.4g} rad, n peak {r['load_factor_peak']:.4g} (increment "
                  f"{r['load_factor_increment_peak']:.4g}), root moment "
                  f"{r['root_moment_peak_Nm']:.4g} N m")
        if g.get("mitigation"):
            print("  mitigation: " + ", ".join(
                f"{k} {'-' if v is None else f'{100 * v:.1f} %'}"
                for k, v in g["mitigation"].items()))
    print(f"wrote {out / 'flight.json'} and {index}  ({time.perf_counter() - t0:.1f} s)")
    ok = (data.get("trim") or data.get("orbit") or {}).get("status") == "converged"
    ok = ok and (start is None or start["status"] == "ok")
    return 0 if ok else 1


def cmd_control(args: argparse.Namespace) -> int:
    import json

    from .control import CONFIGURATIONS, load_spec
    from .control import closedloop as cl
    from .control.analysis import finite, linear_facts, robustness
    from .control.design import design_h2, design_hybrid, design_lqr
    from .control.plant import design_plant
    from .report.control import write_control_report
    from .studies.control_study import AMPLITUDES, comparison_table, run_comparison

    t0 = time.perf_counter()
    spec = load_spec(args.controller)
    plant = design_plant(spec)
    t1 = time.perf_counter()
    wanted = ["lqr", "h2", "hybrid"] if args.design == "all" else [args.design]
    made: dict[str, Any] = {}
    if "lqr" in wanted or "hybrid" in wanted:
        made["lqr"] = design_lqr(plant)
    if "h2" in wanted or "hybrid" in wanted:
        made["h2"] = design_h2(plant)
    if "hybrid" in wanted:
        made["hybrid"] = design_hybrid(plant, made["lqr"], made["h2"])
    designs = {k: made[k] for k in wanted}
    t2 = time.perf_counter()
    print(f"design plant: {plant.n_kept} -> {plant.n_minimal} states, {len(plant.inputs)} "
          f"inputs, {len(plant.measured)} outputs ({t1 - t0:.1f} s); designs "
          f"{', '.join(designs)} ({t2 - t1:.1f} s)")
    facts = linear_facts(plant, designs)
    for name, f in facts.items():
        print(f"  {name}: closed-loop max Re {f['closed_loop_max_real']:+.4g} 1/s"
              + (f", disk margin (loop at a time) "
                 f"{f['margins']['disk_margin_loop_at_a_time']:.3g}" if f.get("margins") else ""))
    rob = [] if args.no_robustness else robustness(plant, designs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    series: dict[str, Any] = {}
    amps = tuple(args.amplitudes) if args.amplitudes else AMPLITUDES
    configs = [c for c in CONFIGURATIONS if c in ("no_gms", "passive") or c in designs]
    t3 = time.perf_counter()
    if not args.no_comparison:
        summary = run_comparison(out, controller=args.controller, amplitudes=amps,
                                 configs=configs, n_workers=args.workers,
                                 scheduler=args.scheduler)
        print(summary)
        rows = comparison_table(summary.results).to_dict("records")
        a_show = 10.0 if 10.0 in amps else amps[len(amps) // 2]
        st = cl.starts(plant)
        series = {"t": {}, "root": {}, "amplitude": a_show}
        for c in configs:
            res, _ = cl.run(plant, st[c], designs.get(c), a_show)
            o = plant.vehicle.system.outputs
            series["t"][c] = res.t
            series["root"][c] = res["root_moment_l"] - st[c].y0[o.index("root_moment_l")]
    t4 = time.perf_counter()

    def at(cfg: str, amp: float, key: str) -> Any:
        for r in rows:
            if r["config"] == cfg and r["amplitude"] == amp:
                v = r.get(key)
                return None if v is None or (isinstance(v, float) and v != v) else v
        return None

    summary_json: dict[str, Any] = {}
    for cfg in ["passive", *designs]:
        f = facts["passive" if cfg == "passive" else cfg]
        powers = [r["actuator_power_peak_W"] for r in rows if r["config"] == cfg]
        summary_json[cfg] = {
            "closed_loop_max_real": f["closed_loop_max_real"],
            "sampled_max_abs": f["sampled_max_abs"],
            "load_reduction_pct": {"10": at(cfg, 10.0, "load_reduction_pct"),
                                   "20": at(cfg, 20.0, "load_reduction_pct")},
            "settling_s": {"10": at(cfg, 10.0, "settling_s"),
                           "20": at(cfg, 20.0, "settling_s")},
            "actuator_power_peak_W": max(powers) if powers else None,
            "margins": f.get("margins"),
            "lqr_cost": f.get("lqr_cost"),
            **{k: f[k] for k in ("h2_norm_observer", "h2_norm_h2syn", "margins_low_gust",
                                 "lqr_cost_riccati") if k in f},
        }
    data = {
        "design_point": spec.design_point, "controller_file": spec.source,
        "sample_rate_Hz": spec.sample_rate_hz, "inputs": plant.inputs,
        "measured": plant.measured, "performance": plant.performance,
        "n_kept": plant.n_kept, "n_minimal": plant.n_minimal,
        "bias_current_A": plant.bias_current_A, "bias_power_W": plant.bias_power_W,
        "trim": plant.trim.as_dict(), "designs": summary_json,
        "comparison": rows, "robustness": rob,
        "timings_s": {"plant": t1 - t0, "designs": t2 - t1, "comparison": t4 - t3},
        "controller": spec.as_dict(),
    }
    data = finite(data)
    (out / "control.json").write_text(json.dumps(data, indent=2, default=float),
                                      encoding="utf-8")
    index = write_control_report(data, series, out,
                                 command="featherbond " + " ".join(getattr(args, "argv", [])))
    for cfg, d in summary_json.items():
        print(f"  {cfg}: load reduction at 10 / 20 m/s {d['load_reduction_pct']['10']} / "
              f"{d['load_reduction_pct']['20']} %")
    print(f"wrote {out / 'control.json'} and {index}  ({time.perf_counter() - t0:.1f} s)")
    bad = [r for r in rows if r.get("status") != "ok" or r.get("ok") != 1.0]
    return 1 if bad else 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 a simulation that did not
    finish, 2 an error, 3 a sweep's output directory locked by another run, 130
    interrupted)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(args_list)
    args.argv = args_list
    from .studies.spec import StudyError
    from .studies.store import StoreLockedError

    try:
        return int(args.func(args))
    except StoreLockedError as exc:
        print(f"featherbond {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 3
    except (BondGraphError, StudyError, CLIError, OSError) as exc:
        print(f"featherbond {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"featherbond {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
