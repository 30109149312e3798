"""Textbook bond graphs, used by the tests, the benchmarks and the docs.

Each function returns a :class:`~featherbond.bondgraph.BondGraph`; the law each one
should obey is in its docstring.
"""

from __future__ import annotations

from .elements import GY, MGY, MTF, TF, C, I, One, R, Se, Sf, Zero
from .graph import BondGraph


def rc_circuit(r: float = 1000.0, c: float = 1e-3, v0: float = 1.0) -> BondGraph:
    """A capacitor charged to ``v0`` discharging through a resistor.

    ``v(t) = v0 exp(-t / (R C))``; state ``q_C``, output ``v``.
    """
    g = BondGraph("rc")
    g.parameter("R", r, unit="ohm")
    g.parameter("Cap", c, unit="F", positive=True)
    g.add(Zero("J"))
    g.add(C("C", "Cap", initial=c * v0))
    g.add(R("R", "R"))
    g.connect("J", "C")
    g.connect("J", "R")
    g.output("v", "C.e")
    return g


def rlc_series(r: float = 2.0, l_: float = 0.5, c: float = 0.02, v: float = 1.0) -> BondGraph:
    """Series RLC driven by a voltage step ``v``.

    Natural frequency ``1/sqrt(L C)``, damping ratio ``(R/2) sqrt(C/L)``; steady state
    ``v_C = v``.
    """
    g = BondGraph("rlc")
    g.add(Se("V", v))
    g.add(One("J"))
    g.add(R("R", r))
    g.add(I("L", l_))
    g.add(C("C", c))
    g.connect("V", "J")
    g.connect("J", "R")
    g.connect("J", "L")
    g.connect("J", "C")
    g.output("i", "L.f")
    g.output("vc", "C.e")
    return g


def msd_chain(n: int, m: float = 1.0, k: float = 1.0, b: float = 0.1,
              force: float = 1.0) -> BondGraph:
    """A chain of ``n`` masses: mass ``i`` is tied to mass ``i-1`` (mass 0 to the ground)
    by a spring ``k`` and a damper ``b`` in parallel; a constant force acts on mass 1.

    ``2 n`` states ``p_m{i}``, ``q_k{i}``. Linear, with the A matrix of
    :func:`msd_chain_matrix`.
    """
    g = BondGraph(f"msd_chain_{n}")
    g.parameter("m", m, unit="kg", positive=True)
    g.parameter("k", k, unit="N/m", positive=True)
    g.parameter("b", b, unit="N s/m")
    g.add(Se("F", force))
    for i in range(1, n + 1):
        g.add(One(f"v{i}"))
        g.add(I(f"m{i}", "m"))
        g.connect(f"v{i}", f"m{i}")
        g.add(Zero(f"s{i}"))
        g.add(C(f"k{i}", "1/k"))
        g.add(R(f"b{i}", "b"))
        g.add(One(f"d{i}"))
        g.connect(f"s{i}", f"d{i}")
        g.connect(f"d{i}", f"k{i}")
        g.connect(f"d{i}", f"b{i}")
    g.connect("F", "v1")
    # spring-damper i joins v{i} (flow in) and v{i-1} (flow out); i = 1 joins the ground
    for i in range(1, n + 1):
        g.connect(f"v{i}", f"s{i}")
        if i > 1:
            g.connect(f"s{i}", f"v{i - 1}")
    g.output("x_speed_last", f"m{n}.f")
    return g


def msd_chain_matrix(n: int, m: float = 1.0, k: float = 1.0, b: float = 0.1):
    """The A matrix of :func:`msd_chain` built by hand, states ordered
    ``[p_1..p_n, q_1..q_n]`` (momenta of the masses, elongations of the springs).

    Element ``i`` (spring ``k_i``, damper ``b_i``) has velocity ``v_i - v_{i-1}`` with
    ``v_0 = 0`` and pushes mass ``i`` back and mass ``i-1`` forward.
    """
    import numpy as np

    a = np.zeros((2 * n, 2 * n))
    for i in range(n):
        # spring/damper i: rate v_i - v_{i-1}; force F_i = k q_i + b (v_i - v_{i-1})
        # dq_i/dt = p_i/m - p_{i-1}/m
        a[n + i, i] = 1 / m
        if i > 0:
            a[n + i, i - 1] = -1 / m
        # mass i gets -F_i ; mass i-1 gets +F_i
        for (row, sgn) in ((i, -1.0),) + (((i - 1, 1.0),) if i > 0 else ()):
            a[row, n + i] += sgn * k
            a[row, i] += sgn * b / m
            if i > 0:
                a[row, i - 1] -= sgn * b / m
    return a


def dc_motor(v: float = 7.2, r: float = 5.1, l_: float = 1e-3, k: float = 0.00813,
             j: float = 1e-5, b: float = 0.00068, load: float = 0.0) -> BondGraph:
    """A DC motor: armature ``Se-R-I`` on a 1-junction, gyrator ``k``, rotor ``J`` with
    viscous damping ``b`` and a load torque.

    Steady state: ``omega = (k v - r load) / (k^2 + r b)``, ``i = (b v + k load) /
    (k^2 + r b)``.
    """
    g = BondGraph("dc_motor")
    g.add(Se("V", v))
    g.add(One("i"))
    g.add(R("Ra", r))
    g.add(I("La", l_))
    g.add(GY("K", k))
    g.add(One("w"))
    g.add(I("J", j))
    g.add(R("B", b))
    g.add(Se("load", load))
    g.chain("V", "i")
    g.connect("i", "Ra")
    g.connect("i", "La")
    g.connect("i", "K.1")
    g.connect("K.2", "w")
    g.connect("w", "J")
    g.connect("w", "B")
    g.connect("w", "load")  # a load torque takes power from the rotor
    g.output("current", "La.f")
    g.output("speed", "J.f")
    return g


def pendulum(length: float = 1.0, mass: float = 1.0, gravity: float = 9.81,
             theta0: float = 0.1) -> BondGraph:
    """A point-mass pendulum: rotation 1-junction with the rod's inertia
    ``m l^2``, gravity as an effort on the vertical velocity through the MTF
    ``l sin(theta)``; theta is integrated from the angular speed.

    Energy ``p^2/(2 m l^2) + m g l (1 - cos(theta))`` is conserved; small-angle period
    ``2 pi sqrt(l/g)``.
    """
    g = BondGraph("pendulum")
    g.parameter("l", length, unit="m", positive=True)
    g.parameter("m", mass, unit="kg", positive=True)
    g.parameter("g", gravity, unit="m/s^2")
    g.add(One("w"))
    g.add(I("J", "m*l**2"))
    g.add(MTF("arm", "l*sin(theta)"))
    g.add(One("vy"))
    g.add(Se("weight", "-m*g"))
    g.connect("w", "J")
    g.connect("w", "arm.1")
    g.connect("arm.2", "vy")
    g.connect("weight", "vy")
    g.integrator("theta", "J.f", initial=theta0)
    g.output("angle", "theta")
    return g


def rigid_body(jx: float = 0.002, jy: float = 0.004, jz: float = 0.003,
               w0: tuple[float, float, float] = (1.0, 0.2, 0.5)) -> BondGraph:
    """A torque-free rigid body: three rotational inertias coupled by an Euler junction
    structure of three MGYs with moduli the body's angular momenta.

    Euler: ``dL/dt = -omega x L``; energy and ``|L|`` are conserved.
    """
    g = BondGraph("rigid_body")
    js = {"x": jx, "y": jy, "z": jz}
    for ax, jv in js.items():
        g.add(One(f"w{ax}"))
        g.add(I(f"J{ax}", jv, initial=jv * w0["xyz".index(ax)]))
        g.connect(f"w{ax}", f"J{ax}")
    # (y, z) ring member modulated by L_x, etc.: dLx/dt gets Ly wz - Lz wy
    for a, bb, c in (("y", "z", "x"), ("z", "x", "y"), ("x", "y", "z")):
        g.add(MGY(f"ejs_{c}", f"J{c}.p"))
        g.connect(f"w{a}", f"ejs_{c}.1")
        g.connect(f"ejs_{c}.2", f"w{bb}")
    return g


def geared_inertias(j1: float = 2e-3, j2: float = 0.05, n: float = 0.1,
                    torque: float = 0.01, b2: float = 0.02) -> BondGraph:
    """A torque source drives inertia ``J1`` tied to inertia ``J2`` through a gear
    ``TF n`` (``omega2 = n omega1``): ``J2`` is dependent storage.

    Reduced by hand to one state: ``(J1 + n^2 J2) domega1/dt = torque - n^2 b2 omega1``.
    """
    g = BondGraph("geared_inertias")
    g.add(Se("tau", torque))
    g.add(One("w1"))
    g.add(I("J1", j1))
    g.add(TF("gear", n))
    g.add(One("w2"))
    g.add(I("J2", j2))
    g.add(R("b2", b2))
    g.connect("tau", "w1")
    g.connect("w1", "J1")
    g.connect("w1", "gear.1")
    g.connect("gear.2", "w2")
    g.connect("w2", "J2")
    g.connect("w2", "b2")
    g.output("omega1", "J1.f")
    g.output("omega2", "w2.f")
    return g


def two_sources_conflict() -> BondGraph:
    """Two flow sources on one 1-junction: a causality conflict (for the tests)."""
    g = BondGraph("conflict")
    g.add(Sf("S1", 1.0))
    g.add(Sf("S2", 2.0))
    g.add(One("J"))
    g.add(I("m", 1.0))
    g.connect("S1", "J")
    g.connect("S2", "J")
    g.connect("J", "m")
    return g


def resistive_loop(r1: float = 2.0, r2: float = 3.0, r3: float = 6.0,
                   v: float = 12.0, c: float = 0.1) -> BondGraph:
    """An algebraic loop: a capacitor fed through ``R1`` into ``R2 || R3`` (both on a
    0-junction whose effort no storage fixes). Thevenin: ``tau = (R1 + R2 R3/(R2+R3))...``.

    The capacitor sits in series: ``Se - 1[R1, C] - 0[R2, R3]``. Its steady state charge
    is ``C v`` and the time constant is ``C (R1 + R2 R3 / (R2 + R3))``.
    """
    g = BondGraph("resistive_loop")
    g.add(Se("V", v))
    g.add(One("s"))
    g.add(R("R1", r1))
    g.add(C("C", c))
    g.add(Zero("p"))
    g.add(R("R2", r2))
    g.add(R("R3", r3))
    g.connect("V", "s")
    g.connect("s", "R1")
    g.connect("s", "C")
    g.connect("s", "p")
    g.connect("p", "R2")
    g.connect("p", "R3")
    g.output("vc", "C.e")
    return g
