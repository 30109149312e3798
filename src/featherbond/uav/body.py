"""The main body: a 6-DOF rigid body in body axes, equations (1)-(8) of the paper.

Law (Newton-Euler in body axes, about the body's own centre of mass)::

    dP/dt = F - omega x P            P = m v                          (3)-(5)
    dL/dt = tau - omega x L          L = diag(Jx, Jy, Jz) omega       (6)-(8)

Bond graph: six 1-junctions (``vx vy vz wx wy wz``) with their I elements, joined by an
Euler junction structure of six MGYs. The rotational ring ``ejs_w{c}`` between ``w_a`` and
``w_b`` has modulus ``L_c``; the translational ring ``ejs_v{c}`` has modulus ``m omega_c``.
Both rings are power-conserving, so a torque-free body keeps its energy and ``|L|``.
``m`` is the torso with the two motors it carries (Table 2: 0.15 kg + 2 x 0.021 kg);
every part that moves relative to it (wings, rods, cranks, rotors) is a body of its own,
attached through the ports (see :mod:`featherbond.uav.multibody`), and the forces
``F``, ``tau`` of (3)-(8) are what those parts and gravity exert on the torso.

Gravity is a world-frame force: ``m g_n`` along world down, seen in body axes through the
attitude as ``-m g_n zb`` with ``zb = R^T e_z = (-sin theta, sin phi cos theta,
cos phi cos theta)`` (the signals ``zb_x zb_y zb_z``); ``g_n = 0`` is the paper's
"gravity balanced by the mean lift" (the vehicle's ``gravity="balanced"`` option).

Axes and signs: x forward, y to the left, z up (so a positive z displacement is upward,
as in the paper's Fig. 14); roll phi, pitch theta and yaw psi are ZYX Euler angles
integrated from the body rates; world position ``(xn, yn, zn)`` of the torso's centre of
mass from the body velocities rotated by ``R(psi, theta, phi)`` (signals ``R11 ... R33``,
body to world). Ports: ``surge sway heave roll pitch yaw`` (flows vx vy vz wx wy wz).
"""

from __future__ import annotations

from ..bondgraph import MGY, BondGraph, I, MSe, One
from .params import VehicleParameters


def body(p: VehicleParameters) -> BondGraph:
    """Build the 6-DOF rigid body component."""
    g = BondGraph("body", doc=__doc__ or "")
    src = p.item
    g.parameter("m_torso", p["body.mass"], unit="kg", positive=True,
                source=src("body.mass").source)
    g.parameter("m_motor", p["motor.mass"], unit="kg", positive=True,
                source=src("motor.mass").source)
    g.parameter("m", "m_torso + 2*m_motor", unit="kg",
                source="derived: the torso carries both motors (fixed in it)")
    g.parameter("g_n", p["flight.gravity"], unit="m/s^2", source=src("flight.gravity").source)
    for ax in "xyz":
        key = f"body.J{ax}"
        g.parameter(f"J{ax}", p[key], unit="kg m^2", positive=True, source=src(key).source)
    v0 = p["flight.speed"]
    m0 = p["body.mass"] + 2 * p["motor.mass"]
    for ax, port in zip("xyz", ("surge", "sway", "heave"), strict=True):
        g.add(One(f"v{ax}"))
        g.add(I(f"M{ax}", "m", initial=(m0 * v0 if ax == "x" else 0.0)))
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
    # world up in body axes, and gravity on the torso
    g.signal("zb_x", "-sin(theta)")
    g.signal("zb_y", "sin(phi)*cos(theta)")
    g.signal("zb_z", "cos(phi)*cos(theta)")
    for ax in "xyz":
        g.add(MSe(f"weight_{ax}", f"-m*g_n*zb_{ax}"))
        g.connect(f"weight_{ax}", f"v{ax}")
    # body-to-world rotation R = Rz(psi) Ry(theta) Rx(phi)
    rot = {"R11": "cos(theta)*cos(psi)",
           "R12": "sin(phi)*sin(theta)*cos(psi) - cos(phi)*sin(psi)",
           "R13": "cos(phi)*sin(theta)*cos(psi) + sin(phi)*sin(psi)",
           "R21": "cos(theta)*sin(psi)",
           "R22": "sin(phi)*sin(theta)*sin(psi) + cos(phi)*cos(psi)",
           "R23": "cos(phi)*sin(theta)*sin(psi) - sin(phi)*cos(psi)",
           "R31": "-sin(theta)", "R32": "sin(phi)*cos(theta)", "R33": "cos(phi)*cos(theta)"}
    for k, v in rot.items():
        g.signal(k, v)
    # attitude (ZYX Euler angles) and world position
    g.integrator("phi", "p + (q*sin(phi) + r*cos(phi))*tan(theta)")
    g.integrator("theta", "q*cos(phi) - r*sin(phi)")
    g.integrator("psi", "(q*sin(phi) + r*cos(phi))/cos(theta)")
    g.integrator("xn", "R11*u + R12*v + R13*w")
    g.integrator("yn", "R21*u + R22*v + R23*w")
    g.integrator("zn", "R31*u + R32*v + R33*w")
    g.output("z", "zn")
    g.output("roll", "phi")
    g.output("pitch", "theta")
    g.output("yaw", "psi")
    g.output("forward_velocity", "u")
    g.output("vertical_velocity", "w")
    return g
