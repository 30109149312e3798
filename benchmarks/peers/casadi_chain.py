"""Hand-written CasADi + CVODES model of the benchmark chain (one measurement per process).

Usage: ``python benchmarks/peers/casadi_chain.py --n 64``; prints tagged JSON lines (see
``benchmarks/peers/__init__.py``).

Phases:

build     the symbols: states ``x = [p_1..p_N, q_0..q_{N-1}]`` (``casadi.SX.sym``)
derive    the explicit ODE expressions ``xdot = f(x)`` written out by hand
compile   ``casadi.integrator("F", "cvodes", ..., 0.0, tgrid, opts)``
simulate  one call of the integrator from x(0) = 0 on the 201-point grid 0..10 s
repeat    the median of 5 further calls of the same integrator
"""

from __future__ import annotations

import argparse
import os
import sys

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


def chain_ode(x, n: int, m: float, k: float, b: float, force: float):
    """Right-hand side of the chain for the SX state ``x = [p_1..p_N, q_0..q_{N-1}]``.

    ``q_0`` is the ground spring of mass 1, ``q_j`` (j >= 1) the coupling between masses j
    and j+1; each spring has a damper ``b`` in parallel (same relative velocity).
    """
    import casadi as ca

    xs = ca.vertsplit(x)
    p, q = xs[:n], xs[n:]
    v = [pi / m for pi in p]
    # f[0]: ground spring-damper on mass 1; f[j]: coupling j between mass j and j+1
    dv = [v[0]] + [v[j - 1] - v[j] for j in range(1, n)]
    f = [k * q[j] + b * dv[j] for j in range(n)]
    dp = []
    for i in range(n):
        rhs = force - f[0] if i == 0 else f[i]
        if i + 1 < n:
            rhs = rhs - f[i + 1]
        dp.append(rhs)
    return ca.vertcat(*dp, *dv)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, required=True)
    args = ap.parse_args(argv)
    single_thread()
    n = args.n
    timer = Timer()

    import casadi as ca
    import numpy as np

    timer.start("build")
    x = ca.SX.sym("x", 2 * n)
    tgrid = np.linspace(0.0, T_END, N_OUT)
    timer.stop()

    timer.start("derive")
    f = chain_ode(x, n, MASS, STIFFNESS, DAMPING, FORCE)
    timer.stop()

    timer.start("compile")
    integ = ca.integrator(
        "F", "cvodes", {"x": x, "ode": f}, 0.0, tgrid, {"reltol": RTOL, "abstol": ATOL}
    )
    timer.stop()

    timer.start("simulate")
    out = integ(x0=np.zeros(2 * n))
    timer.stop()
    timer.repeat("repeat", lambda: integ(x0=np.zeros(2 * n)))

    xf = np.asarray(out["xf"])
    status = "ok" if xf.shape == (2 * n, N_OUT) and np.all(np.isfinite(xf)) else "failed"
    timer.notes.append(f"casadi {ca.__version__}")
    result(
        "casadi",
        n,
        2 * n,
        timer,
        status=status,
        final_state=xf[:, -1].tolist(),
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
