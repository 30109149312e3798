"""BondGraphTools 0.4.6 model of the benchmark chain (runs INSIDE benchmarks/.peers/bgt).

Usage: ``benchmarks/.peers/bgt/bin/python benchmarks/peers/bgt_chain.py --n 16 [--no-sim]``;
prints tagged JSON lines (see ``benchmarks/peers/__init__.py``).

Phases:

build     ``bgt.new`` / ``bgt.add`` / ``bgt.connect`` of the chain's 1- and 0-junctions,
          I, C, R and Se components
derive    ``model.constitutive_relations``: BondGraphTools' reduction of the bond graph to
          the implicit ODE ``dx_i + f_i(x) = 0`` (one relation per state)
compile   BondGraphTools' own residual builder ``sim_tools._bondgraph_to_residuals`` (the
          sympy substitution and ``lambdify`` that ``bgt.simulate`` does), fed with the
          relations from ``derive`` so that they are not derived a second time
simulate  what the rest of ``bgt.simulate`` does: consistent dx(0) (``_fetch_ic``) and
          scikits.odes IDA on the 201-point grid 0..10 s, with the benchmark's rtol/atol
          (``bgt.simulate`` itself has no tolerance arguments)
"""

from __future__ import annotations

import argparse
import io
import os
import sys
from contextlib import redirect_stdout

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from peers import (  # noqa: E402
    ATOL,
    DAMPING,
    FORCE,
    MASS,
    N_OUT,
    RTOL,
    STIFFNESS,
    T_END,
    Timer,
    result,
    single_thread,
)


def build_chain(bgt, n: int, m: float, k: float, b: float, force: float):
    """The benchmark chain as a BondGraphTools model.

    1-junction ``v{i}`` per mass (with ``I`` = m); ``Se`` on mass 0; a spring ``C`` (= 1/k)
    and damper ``R`` (= b) on the 1-junction of mass 0 (ground tie, same velocity); between
    masses i and i+1 a 0-junction ``z{i+1}`` whose third bond goes to a 1-junction
    ``dv{i+1}`` (relative velocity) carrying a ``C`` and an ``R`` in parallel.
    """
    model = bgt.new(name="chain")
    se = bgt.new("Se", name="F", value=force)
    bgt.add(model, se)
    masses = []
    for i in range(n):
        junction = bgt.new("1", name=f"v{i}")
        inertia = bgt.new("I", name=f"m{i}", value=m)
        bgt.add(model, junction, inertia)
        bgt.connect(junction, inertia)
        masses.append(junction)
    bgt.connect(se, masses[0])
    spring = bgt.new("C", name="k0", value=1.0 / k)
    damper = bgt.new("R", name="b0", value=b)
    bgt.add(model, spring, damper)
    bgt.connect(masses[0], spring)
    bgt.connect(masses[0], damper)
    for i in range(n - 1):
        zero = bgt.new("0", name=f"z{i + 1}")
        rel = bgt.new("1", name=f"dv{i + 1}")
        spring = bgt.new("C", name=f"k{i + 1}", value=1.0 / k)
        damper = bgt.new("R", name=f"b{i + 1}", value=b)
        bgt.add(model, zero, rel, spring, damper)
        bgt.connect(masses[i], zero)
        bgt.connect(zero, masses[i + 1])
        bgt.connect(zero, rel)
        bgt.connect(rel, spring)
        bgt.connect(rel, damper)
    return model


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, required=True)
    ap.add_argument("--no-sim", default="", metavar="REASON",
                    help="skip the compile and simulate phases, giving the reason")
    args = ap.parse_args(argv)
    single_thread()
    n = args.n
    timer = Timer()

    with redirect_stdout(io.StringIO()) as banner:  # "Warning - scikit.odes not found ..."
        import BondGraphTools as bgt
        import numpy as np
        from BondGraphTools import sim_tools
    timer.notes.append(f"BondGraphTools {bgt.version}")
    banner_text = banner.getvalue().strip()
    if banner_text:
        timer.notes.append(banner_text)

    timer.start("build")
    model = build_chain(bgt, n, MASS, STIFFNESS, DAMPING, FORCE)
    timer.stop()

    timer.start("derive")
    relations = model.constitutive_relations
    timer.stop()
    states = len(model.state_vars)
    if len(relations) != states:
        result("bgt", n, states, timer, status=f"failed: {len(relations)} relations "
               f"for {states} states")
        return 0

    no_sim = args.no_sim or ("" if hasattr(sim_tools, "dae") else
                             "scikits.odes not importable in the BGT venv")
    if no_sim:
        timer.notes.append(f"simulate skipped: {no_sim}")
        result("bgt", n, states, timer, status=f"ok (simulate skipped: {no_sim})"[:160])
        return 0

    timer.start("compile")
    cls = type(model)
    original = cls.constitutive_relations
    cls.constitutive_relations = property(lambda self: relations)
    try:
        residual, _ = sim_tools._bondgraph_to_residuals(model)
    finally:
        cls.constitutive_relations = original
    timer.stop()

    timer.start("simulate")
    t = np.linspace(0.0, T_END, N_OUT)
    try:
        x0, dx0 = sim_tools._fetch_ic(np.zeros(states), None, model, residual, t[0])
        with redirect_stdout(io.StringIO()):  # "No module named 'scikits_odes_daepack'"
            solver = sim_tools.dae("ida", residual, rtol=RTOL, atol=ATOL)
        sol = solver.solve(t, x0, dx0)
        y = np.asarray(sol.values.y)
        ok = bool(sol.flag >= 0) and y.shape == (N_OUT, states) and bool(np.isfinite(y).all())
    except Exception as exc:  # noqa: BLE001 - a solver failure is a result, not a crash
        timer.stop()
        result("bgt", n, states, timer, status=f"failed: simulate {type(exc).__name__}: {exc}")
        return 0
    timer.stop()
    result("bgt", n, states, timer, status="ok" if ok else f"failed: IDA flag {sol.flag}",
           final_state=y[-1].tolist() if ok else None)
    return 0


if __name__ == "__main__":
    sys.exit(main())
