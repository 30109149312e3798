"""Bodies attached to the main body: the bond-graph pieces of the multibody vehicle.

Every moving part of the vehicle (wing, connecting rod, crank, motor rotor) is a rigid
body whose motion is fixed by the main body's six velocities and one internal rate
``q'`` (flap, crank or rotor angle). Following Karnopp, Margolis & Rosenberg (the
chapter on 3D rigid bodies), each part keeps its own inertia elements and its own Euler
junction structure, and a joint ties its velocities to the main body's through MTFs whose
moduli are the kinematics. The engine then reduces the parts' inertias (derivative
causality) into the configuration-dependent mass matrix of the whole vehicle.

Frames and signs: body axes x forward, y left, z up. A part of side ``sigma`` (+1 left,
-1 right) turns about ``sigma * e_x`` by its angle ``q`` (mirror symmetry: both wings
rise for ``q > 0``, both cranks turn in mirrored senses).

Pieces, each added to a component that has the six local 1-junctions of :func:`body_ports`
(``vx vy vz wx wy wz``, exposed as ``surge sway heave roll pitch yaw``):

:func:`point_mass`
    a mass ``m`` at ``r(q)`` (body axes). Its centre-of-mass velocity is
    ``v_c = v + omega x r + (dr/dq) q'``, a 0-junction per axis summing the main body's
    velocity, six MTFs for ``omega x r`` and three MTFs ``dr/dq`` from the rate junction;
    its momentum obeys ``dP/dt = F - omega x P`` (a translational Euler junction structure
    of MGYs with moduli ``m omega_c``); gravity ``m g_b`` acts on it (MSe, world down seen
    in body axes).
:func:`turning_body`
    a rigid body turning about ``sigma e_x`` by ``q``, with principal inertias
    ``(J_x, J_y, J_z)`` about its own centre of mass in its own axes. Its angular velocity
    in its axes is ``R_x(sigma q)^T (omega + sigma q' e_x)`` (0-junctions and MTFs) and its
    angular momentum obeys Euler's equations in those axes (MGY ring, moduli ``J_c w_c``).
:func:`axial_rotor`
    an axisymmetric rotor on a body-fixed axis ``sigma e_x`` (its absolute spin rate
    ``omega_x + sigma q'``): one I on the spin, and the gyroscopic coupling
    ``omega x (H e_x)`` as an MGY between the main body's pitch and yaw junctions.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..bondgraph import MGY, MTF, TF, BondGraph, I, MSe, One, Zero

AXES = "xyz"
PORTS = {"vx": "surge", "vy": "sway", "vz": "heave", "wx": "roll", "wy": "pitch", "wz": "yaw"}
#: (a, b, c): the ring between axes a and b whose modulus carries axis c
_RING_W = (("y", "z", "x"), ("z", "x", "y"), ("x", "y", "z"))
_RING_V = (("z", "y", "x"), ("x", "z", "y"), ("y", "x", "z"))


def body_ports(g: BondGraph, which: Sequence[str] = tuple(PORTS)) -> None:
    """Add the local 1-junctions of the main body's velocities and expose them as ports."""
    for j in which:
        g.add(One(j))
        g.expose(PORTS[j], j)


def gravity_parameters(g: BondGraph) -> None:
    """Declare ``g_n`` (gravity, m/s^2) and ``zb_x zb_y zb_z`` (world up in body axes);
    the vehicle sets them to the body's (level and 9.81 m/s^2 when used alone)."""
    g.parameter("g_n", 9.81, unit="m/s^2", source="set by the vehicle to body.g_n")
    for c, v in zip(AXES, (0.0, 0.0, 1.0), strict=True):
        g.parameter(f"zb_{c}", v, unit="1", source="set by the vehicle: world up in body axes")


def flow_into(g: BondGraph, name: str, modulus: str, src: str, dst: str) -> None:
    """Flow ``modulus * src.f`` into the 0-junction ``dst`` (force back onto ``src``)."""
    g.add(MTF(name, modulus))
    g.connect(src, f"{name}.1")
    g.connect(f"{name}.2", dst)


def point_mass(g: BondGraph, name: str, mass: str, r: Sequence[str],
               dr: Sequence[str] | None = None, rate: str | None = None,
               gravity: bool = True) -> None:
    """Attach a point mass ``mass`` at ``r = (rx, ry, rz)`` (expressions, m, body axes).

    ``dr`` are the derivatives ``dr/dq`` and ``rate`` the 1-junction carrying ``q'``; the
    mass's velocity components are the flows of the 1-junctions ``{name}_vx ...``.
    """
    rx, ry, rz = (f"({e})" for e in r)
    # omega x r: x gets w_y r_z - w_z r_y; y gets w_z r_x - w_x r_z; z gets w_x r_y - w_y r_x
    cross = {"x": (("wy", rz), ("wz", f"-{ry}")), "y": (("wz", rx), ("wx", f"-{rz}")),
             "z": (("wx", ry), ("wy", f"-{rx}"))}
    for k, c in enumerate(AXES):
        s, v = f"{name}_s{c}", f"{name}_v{c}"
        g.add(Zero(s))
        g.add(One(v))
        g.add(I(f"{name}_m{c}", mass))
        g.connect(f"v{c}", s)
        for w, mod in cross[c]:
            if mod.strip("-() ") not in ("0", "0.0"):
                flow_into(g, f"{name}_T{c}{w}", mod, w, s)
        if dr is not None and rate is not None and dr[k].strip() not in ("0", "0.0"):
            flow_into(g, f"{name}_T{c}q", dr[k], rate, s)
        g.connect(s, v)
        g.connect(v, f"{name}_m{c}")
        if gravity:
            g.add(MSe(f"{name}_g{c}", f"-({mass})*g_n*zb_{c}"))
            g.connect(f"{name}_g{c}", v)
    for a, b, c in _RING_V:
        g.add(MGY(f"{name}_ejs{c}", f"({mass})*w{c}.f"))
        g.connect(f"{name}_v{a}", f"{name}_ejs{c}.1")
        g.connect(f"{name}_ejs{c}.2", f"{name}_v{b}")


def turning_body(g: BondGraph, name: str, inertia: Sequence[str], q: str, sigma: str,
                 rate: str) -> None:
    """Attach a rigid body turning about ``sigma e_x`` by the angle ``q`` (expression),
    its relative rate the flow of the 1-junction ``rate``; ``inertia`` are its principal
    moments about its centre of mass in its own axes (x along the turning axis). Its
    angular velocity components (own axes) are the flows of ``{name}_wx ...``."""
    c, s = f"cos({q})", f"({sigma})*sin({q})"
    # own-axes angular velocity: (w_x + sigma q', c w_y + s w_z, -s w_y + c w_z)
    terms = {"x": (("wx", None),), "y": (("wy", c), ("wz", s)),
             "z": (("wy", f"-{s}"), ("wz", c))}
    for k, ax in enumerate(AXES):
        sj, wj = f"{name}_s{ax}", f"{name}_w{ax}"
        g.add(Zero(sj))
        g.add(One(wj))
        g.add(I(f"{name}_J{ax}", inertia[k]))
        for src, mod in terms[ax]:
            if mod is None:
                g.connect(src, sj)
            else:
                flow_into(g, f"{name}_T{ax}{src}", mod, src, sj)
        if ax == "x":
            g.add(TF(f"{name}_Tq", sigma))
            g.connect(rate, f"{name}_Tq.1")
            g.connect(f"{name}_Tq.2", sj)
        g.connect(sj, wj)
        g.connect(wj, f"{name}_J{ax}")
    for a, b, ax in _RING_W:
        g.add(MGY(f"{name}_ejs{ax}", f"({inertia['xyz'.index(ax)]})*{name}_w{ax}.f"))
        g.connect(f"{name}_w{a}", f"{name}_ejs{ax}.1")
        g.connect(f"{name}_ejs{ax}.2", f"{name}_w{b}")


def axial_rotor(g: BondGraph, name: str, inertia: str, sigma: str, rate: str) -> None:
    """Attach an axisymmetric rotor spinning about ``sigma e_x`` at ``rate`` relative to the
    body. Its absolute spin rate ``omega_x + sigma q'`` is the flow of ``{name}_spin``; its
    transverse inertia is lumped into the main body's (documented by the caller)."""
    sj, wj = f"{name}_s", f"{name}_spin"
    g.add(Zero(sj))
    g.add(One(wj))
    g.add(I(f"{name}_J", inertia))
    g.connect("wx", sj)
    g.add(TF(f"{name}_Tq", sigma))
    g.connect(rate, f"{name}_Tq.1")
    g.connect(f"{name}_Tq.2", sj)
    g.connect(sj, wj)
    g.connect(wj, f"{name}_J")
    # omega x (H e_x) = (0, w_z H, -w_y H): the body's ring between pitch and yaw
    g.add(MGY(f"{name}_gyro", f"({inertia})*{wj}.f"))
    g.connect("wy", f"{name}_gyro.1")
    g.connect(f"{name}_gyro.2", "wz")
