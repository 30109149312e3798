"""The main body: a 6-DOF rigid body in body axes, equations (1)-(8) of the paper.

Law (Newton-Euler in body axes, about the centre of mass)::

    dP/dt = F - omega x P            P = m v            (3)-(5)
    dL/dt = tau - omega x L          L = diag(Jx, Jy, Jz) omega   (6)-(8)

Bond graph: six 1-junctions (``vx vy vz wx wy wz``) with their I elements, joined by an
Euler junction structure of six MGYs. The rotational ring ``ejs_w{c}`` between ``w_a`` and
``w_b`` has modulus ``L_c``; the translational ring ``ejs_v{c}`` has modulus ``m omega_c``.
Both rings are power-conserving, so a torque-free body keeps its energy and ``|L|``.

Axes and signs: x forward, y to the left, z up (so a positive z displacement is upward,
as in the paper's Fig. 14); roll phi, pitch theta and yaw psi are ZYX Euler angles
integrated from the body rates; world position from the body velocities rotated by
R(psi, theta, phi). Ports: ``surge sway heave roll pitch yaw`` (flows vx vy vz wx wy wz).
"""

from __future__ import annotations

from ..bondgraph import MGY, BondGraph, I, One
from .params import VehicleParameters


def body(p: VehicleParameters) -> BondGraph:
    """Build the 6-DOF rigid body component."""
    g = BondGraph("body", doc=__doc__ or "")
    src = p.item
    g.parameter("m", p["body.mass"], unit="kg", positive=True, source=src("body.mass").source)
    for ax in "xyz":
        key = f"body.J{ax}"
        g.parameter(f"J{ax}", p[key], unit="kg m^2", positive=True, source=src(key).source)
    v0 = p["flight.speed"]
    for ax, port in zip("xyz", ("surge", "sway", "heave"), strict=True):
        g.add(One(f"v{ax}"))
        g.add(I(f"M{ax}", "m", initial=(p["body.mass"] * v0 if ax == "x" else 0.0)))
        g.connect(f"v{ax}", f"M{ax}")
        g.expose(port, f"v{ax}")
    for ax, port in zip("xyz", ("roll", "pitch", "yaw"), strict=True):
        g.add(One(f"w{ax}"))
        g.add(I(f"I{ax}", f"J{ax}"))
        g.connect(f"w{ax}", f"I{ax}")
        g.expose(port, f"w{ax}")
    # rotational Euler junction structure: dL_a/dt gets L_b w_c - L_c w_b
    for a, b, c in (("y", "z", "x"), ("z", "x", "y"), ("x", "y", "z")):
        g.add(MGY(f"ejs_w{c}", f"I{c}.p"))
        g.connect(f"w{a}", f"ejs_w{c}.1")
        g.connect(f"ejs_w{c}.2", f"w{b}")
    # translational: dP_a/dt gets -m w_c v_b, dP_b/dt gets +m w_c v_a
    for a, b, c in (("z", "y", "x"), ("x", "z", "y"), ("y", "x", "z")):
        g.add(MGY(f"ejs_v{c}", f"m*I{c}.f"))
        g.connect(f"v{a}", f"ejs_v{c}.1")
        g.connect(f"ejs_v{c}.2", f"v{b}")
    g.signal("u", "Mx.f")
    g.signal("v", "My.f")
    g.signal("w", "Mz.f")
    g.signal("p", "Ix.f")
    g.signal("q", "Iy.f")
    g.signal("r", "Iz.f")
    # attitude (ZYX Euler angles) and world position
    g.integrator("phi", "p + (q*sin(phi) + r*cos(phi))*tan(theta)")
    g.integrator("theta", "q*cos(phi) - r*sin(phi)")
    g.integrator("psi", "(q*sin(phi) + r*cos(phi))/cos(theta)")
    g.integrator("xn", "cos(theta)*cos(psi)*u"
                       " + (sin(phi)*sin(theta)*cos(psi) - cos(phi)*sin(psi))*v"
                       " + (cos(phi)*sin(theta)*cos(psi) + sin(phi)*sin(psi))*w")
    g.integrator("yn", "cos(theta)*sin(psi)*u"
                       " + (sin(phi)*sin(theta)*sin(psi) + cos(phi)*cos(psi))*v"
                       " + (cos(phi)*sin(theta)*sin(psi) - sin(phi)*cos(psi))*w")
    g.integrator("zn", "-sin(theta)*u + sin(phi)*cos(theta)*v + cos(phi)*cos(theta)*w")
    g.output("z", "zn")
    g.output("roll", "phi")
    g.output("pitch", "theta")
    g.output("yaw", "psi")
    g.output("forward_velocity", "u")
    g.output("vertical_velocity", "w")
    return g
