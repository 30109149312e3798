"""Rigid beam wing: a body of its own, its aerodynamic load and its feathers (Sections
3.4, 3.7 of the paper).

Kinematics (equations (9) and (10) of the paper, in 3D). The wing is a rigid beam of
length ``l`` hinged at ``(0, side y_r, 0)`` in body axes and flapped by the angle
``theta`` about ``side e_x`` (both wings rise for ``theta > 0``). Its span direction is
``e_s = (0, side cos theta, sin theta)``, its normal ``n = (0, -side sin theta,
cos theta)``, a station at ``s`` along the span sits at ``r(s) = (0, side (y_r + s cos
theta), s sin theta)`` and moves normal to the wing at::

    v_n(s) = n . (v + omega x r(s)) + s theta' = -side sin(theta) v_y + cos(theta) v_z
             + side (y_r cos(theta) + s) omega_x + s theta'

(the paper's ``V = (x cos theta) omega`` is the flap term for a level body).

Inertia. The wing carries its beam (Table 2), the GMS skeleton and its feathers' flaps,
stacks and coils (their relative motion of a few mm is the feathers' own dynamics; as
masses they ride with the wing). All sit at the centre of mass ``d = l/2``; the beam's
inertia ``J_w`` about the flap axis through the centre of mass is scaled with the mass
(the same radius of gyration), the span-axis inertia is ``m c^2 / 12`` and the normal
one their sum (a plate). The wing is a :func:`~featherbond.uav.multibody.point_mass` and
a :func:`~featherbond.uav.multibody.turning_body`: the engine reduces both (derivative
causality) into the vehicle's mass matrix.

Load (a flat plate's normal force, Hoerner). The air's velocity relative to the
aerodynamic centre ``x1 = l/2``, in body axes, is ``W_b - v_ac`` with ``W_b = R^T W``
the world-frame wind ``W = (0, 0, gust)`` seen through the attitude (input ``gust``: the
world vertical wind at the aerodynamic centre, m/s). Its normal and chordwise parts
``V_n``, ``V_t`` give the normal force along ``n``::

    F = k_w (1 - gms sum_i a s_i) sqrt(V_t^2 + V_n^2) V_n,   k_w = 0.5 rho C_N S

a resistor (``R_aero``, power ``F V_n >= 0``) at the 0-junction ``aero``, where the
wind's normal component (MSf ``gust_src``) meets the aerodynamic centre's normal velocity
(MTFs from the body's velocities and the flap). Each open feather removes its share
``a = area_fraction / N`` of the area (``s_i`` its opening, 0..1); ``gms = 0`` holds
every vent shut (the same vehicle without mitigation). For small incidence the law is
linear in the incidence with slope ``C_N`` per rad; at the paper's gust (about 79 deg) it
is the flat plate's cross-flow force.
"""

from __future__ import annotations

from ..bondgraph import BondGraph, MSf, One, R, Zero
from ..bondgraph.errors import ParameterError
from .feather import FEATHER_VARIANTS, feather, feather_coefficients, feather_printed
from .multibody import body_ports, flow_into, gravity_parameters, point_mass, turning_body
from .params import VehicleParameters


def normal_velocity(s: str) -> str:
    """The normal velocity (m/s) of the wing's station at span position ``s``
    (expression), in terms of the wing component's junction flows."""
    return (f"(-side*sin(theta)*vy.f + cos(theta)*vz.f + side*(y_r*cos(theta) + ({s}))*wx.f"
            f" + ({s})*w.f)")


def chordwise_air(s: str) -> str:
    """The air's velocity relative to the station at ``s`` along body x (m/s)."""
    r_y, r_z = f"side*(y_r + ({s})*cos(theta))", f"({s})*sin(theta)"
    return f"(gust_w*zb_x - (vx.f + wy.f*{r_z} - wz.f*{r_y}))"


def wing(p: VehicleParameters, side: int, feathers: int = 0,
         feather_variant: str = "graph") -> BondGraph:
    """Build one wing (``side`` +1 left, -1 right) carrying ``feathers`` feathers.

    Ports ``hinge`` (flap rate, from the mechanism) and ``surge sway heave roll pitch
    yaw`` (to the body). The flapping angle is the parameter ``theta``, the attitude the
    parameters ``zb_*``: the vehicle sets them to the mechanism's and the body's signals.
    """
    if feather_variant not in FEATHER_VARIANTS:
        raise ParameterError(f"feather_variant = {feather_variant!r}: choose one of "
                             f"{', '.join(FEATHER_VARIANTS)}", parameter="feather_variant")
    co = feather_coefficients(p, max(feathers, 1))
    fdef = (feather if feather_variant == "graph" else feather_printed)(p, feathers)
    g = BondGraph("wing", doc=__doc__ or "")
    rigid_wing_body(g, p, side, feathers)
    g.parameter("k_w", co["k_w"], unit="kg/m", positive=True,
                source="derived: 0.5 rho C_N S (flat-plate normal force)")
    g.parameter("x1", "0.5*l", unit="m", source="derived: the paper's x1, the aerodynamic "
                "centre of a uniform load on a rectangular wing, l/2 from the hinge")
    g.parameter("gms", 1.0, unit="1", source="1: the feathers' vents act; 0: held shut")
    g.input("gust", 0.0, unit="m/s")
    g.signal("gust_w", "gust")
    # the aerodynamic load at the aerodynamic centre
    g.signal("n_up", "-side*sin(theta)*zb_y + cos(theta)*zb_z")  # n . (world up)
    g.add(MSf("gust_src", "gust*n_up"))
    g.add(Zero("aero"))
    g.connect("gust_src", "aero")
    for j, mod in (("vy", "side*sin(theta)"), ("vz", "-cos(theta)"),
                   ("wx", "-side*(y_r*cos(theta) + x1)"), ("w", "-x1")):
        flow_into(g, f"T_ac_{j}", mod, j, "aero")
    vents = " + ".join(f"f{i}.opening" for i in range(1, feathers + 1)) or "0"
    g.parameter("a", co["a"] if feathers else 0.0, unit="1",
                source="derived: area_fraction / feathers per wing (0 without feathers)")
    g.signal("open_share", f"gms*a*({vents})")
    g.signal("v_t", chordwise_air("x1"))
    g.add(R("R_aero", law="k_w*(1 - open_share)*sqrt(v_t**2 + f**2)*f"))
    g.connect("aero", "R_aero")
    for i in range(1, feathers + 1):
        s = f"{(i - 0.5) / feathers:.12g}*l"
        g.add(fdef, name=f"f{i}",
              params={"n_up": "n_up", "v_station": normal_velocity(s),
                      "v_t": chordwise_air(s)})
        g.signal(f"s{i}", s)
    # world x, y of the aerodynamic centre and of each feather's station (gust fields
    # are sampled there); the vehicle sets the body's position and attitude
    g.parameter("xn0", 0.0, unit="m", source="set by the vehicle: the body's world x")
    g.parameter("yn0", 0.0, unit="m", source="set by the vehicle: the body's world y")
    for row in (1, 2):
        for col in (1, 2, 3):
            g.parameter(f"R{row}{col}", 1.0 if row == col else 0.0, unit="1",
                        source="set by the vehicle: the body-to-world rotation")
    for tag, span in [("ac", "x1")] + [(f"f{i}", f"s{i}") for i in range(1, feathers + 1)]:
        r_y, r_z = f"side*(y_r + {span}*cos(theta))", f"{span}*sin(theta)"
        g.output(f"{tag}_xn", f"xn0 + R12*{r_y} + R13*{r_z}")
        g.output(f"{tag}_yn", f"yn0 + R22*{r_y} + R23*{r_z}")
    g.output("theta", "theta")
    g.output("omega", "w.f")
    g.output("tip_height", "l*sin(theta)")
    g.output("load", "aero.e")
    g.output("incidence", "atan2(R_aero.f, -v_t)")
    return g


def rigid_wing_body(g: BondGraph, p: VehicleParameters, side: int, feathers: int) -> None:
    """The wing as a rigid body on the torso, added to ``g``: its mass and inertia
    parameters (beam + GMS skeleton + feathers' moving masses; ``m_w``, ``J_w``, ``J_span``,
    ``l``, ``y_r``, ``d``, ``side``, ``theta``), gravity, the six body ports, the hinge
    1-junction ``w`` (port ``hinge``), the turning body ``rot`` and the point mass ``cg``.
    Shared by this wing and the strip wing of :mod:`featherbond.flight`."""
    co = feather_coefficients(p, max(feathers, 1))
    src = p.item
    g.parameter("m_beam", p["wing.mass"], unit="kg", positive=True, source=src("wing.mass").source)
    g.parameter("m_skel", p["feather.skeleton_mass"], unit="kg", positive=True,
                source=src("feather.skeleton_mass").source)
    g.parameter("m_feathers", feathers * co["moving_mass"], unit="kg",
                source="derived: feathers per wing x (flap + stack + coil moving mass)")
    g.parameter("m_w", "m_beam + m_skel + m_feathers", unit="kg",
                source="derived: beam + GMS skeleton + feathers")
    g.parameter("J_beam", p["wing.inertia"], unit="kg m^2", positive=True,
                source=src("wing.inertia").source)
    g.parameter("c", p["wing.chord"], unit="m", positive=True, source=src("wing.chord").source)
    g.parameter("J_w", "J_beam*m_w/m_beam", unit="kg m^2",
                source="derived: Table 2's beam inertia about the flap axis through the "
                       "centre of mass, scaled with the carried mass")
    g.parameter("J_span", "m_w*c**2/12", unit="kg m^2",
                source="derived: a plate of chord c about its span axis")
    g.parameter("l", co["wing_length"], unit="m", positive=True,
                source="derived: span/2 - body.root_offset")
    g.parameter("y_r", p["body.root_offset"], unit="m", source=src("body.root_offset").source)
    g.parameter("d", "0.5*l", unit="m", source="derived: the centre of mass of a uniform "
                "beam, l/2 from the hinge")
    g.parameter("side", float(side), unit="1", source="+1 left wing, -1 right wing")
    g.parameter("theta", 0.0, unit="rad", source="set by the vehicle to the mechanism's angle")
    gravity_parameters(g)
    body_ports(g)
    g.add(One("w"))
    g.expose("hinge", "w")
    # the turning body first: where the wing alone carries the flap's state (a harness
    # driving its hinge by a torque), SCAP then picks the flap-axis inertia, whose modulus
    # never vanishes, rather than a centre-of-mass component that is singular at theta = 0
    turning_body(g, "rot", ("J_w", "J_span", "J_w + J_span"), q="theta", sigma="side",
                 rate="w")
    point_mass(g, "cg", "m_w", ("0", "side*(y_r + d*cos(theta))", "d*sin(theta)"),
               dr=("0", "-side*d*sin(theta)", "d*cos(theta)"), rate="w")
