"""Rigid beam wing with its gust load and the feathers' vents (Sections 3.4, 3.7).

The wing is a rigid beam of length ``l`` pivoted at the body (hinge at the lateral
offset ``y_r``), flapping angle ``theta`` from the mechanism. Kinematics (equations (9)
and (10) of the paper)::

    y_tip = l sin(theta)            V = (x cos(theta)) omega       tau = (x cos(theta)) F

Bond graph:

* ``1_w`` (flap rate omega) carries the wing's rotational inertia ``J_w`` about its own
  centre of mass (the mass at ``d`` adds ``m d^2`` about the hinge);
* the wing's mass sits at ``d = l/2`` and moves with ``v_cg = w + side (y_r + d cos
  theta) p + d cos(theta) omega``: a 0-junction summing the body heave ``w`` (port
  ``heave``), the roll rate ``p`` through an MTF (port ``roll``) and the flap through the
  MTF ``d cos(theta)``. The mass is rigidly tied to the body and the mechanism: the
  engine reduces it (derivative causality);
* the gust: a flow source ``gust`` (m/s) at the wing's 0-junction ``aero``, whose
  common effort is the gust load ``F``. Its other flows are the velocity of the
  aerodynamic centre ``x1 = l/2`` (heave, roll through MTF ``side (y_r + x1 cos theta)``,
  flap through MTF ``x1 cos theta``), the flow into the wing's aerodynamic resistance
  ``R_aero`` (``F = c_w v_rel``) and **the flow each open feather lets through the
  wing** (its ``vent``, ``f_i = (a s_i / c_w) F``). Hence::

      F = c_w (w_gust - v_ac) / (1 + sum_i a s_i)

  the GMS lowers the load by opening vents; with no feathers ``F = c_w (w_gust - v_ac)``.
  The loop through the vents is an algebraic loop that the engine solves.

``c_w = 0.5 rho C_N S sqrt(V^2 + w_ref^2)``: the normal force of a flat plate at high
incidence, linearised about the reference gust (an assumption; loads then scale with
the gust speed, as the paper's feather currents do).
"""

from __future__ import annotations

from ..bondgraph import MTF, BondGraph, I, MSf, One, R, Zero
from .feather import feather, feather_coefficients
from .params import VehicleParameters


def wing(p: VehicleParameters, side: int, feathers: int = 0) -> BondGraph:
    """Build one wing (``side`` +1 left, -1 right) carrying ``feathers`` feathers.

    Ports ``hinge`` (flap rate, from the mechanism), ``heave`` and ``roll`` (to the body).
    The flapping angle is the parameter ``theta``: the vehicle sets it to the
    mechanism's signal.
    """
    co = feather_coefficients(p, max(feathers, 1))
    g = BondGraph("wing", doc=__doc__ or "")
    g.parameter("J_w", p["wing.inertia"], unit="kg m^2", positive=True,
                source=p.item("wing.inertia").source)
    g.parameter("m_w", p["wing.mass"], unit="kg", positive=True,
                source=p.item("wing.mass").source)
    g.parameter("l", co["wing_length"], unit="m", positive=True,
                source="derived: span/2 - body.root_offset")
    g.parameter("y_r", p["body.root_offset"], unit="m", source=p.item("body.root_offset").source)
    g.parameter("c_w", co["c_w"], unit="N s/m", positive=True,
                source="derived: 0.5 rho C_N S sqrt(V^2 + w_ref^2)")
    g.parameter("d", "0.5*l", unit="m", source="derived: the centre of mass of a uniform "
                "beam, l/2 from the hinge")
    g.parameter("x1", "0.5*l", unit="m", source="derived: the paper's x1, the aerodynamic "
                "centre of a uniform gust load on a rectangular wing, l/2 from the hinge")
    g.parameter("side", float(side), unit="1", source="+1 left wing, -1 right wing")
    g.parameter("theta", 0.0, unit="rad", source="set by the vehicle to the mechanism's angle")
    g.input("gust", 0.0, unit="m/s")
    g.add(One("w"))
    g.add(I("I_w", "J_w"))
    g.connect("w", "I_w")
    g.expose("hinge", "w")
    g.add(One("vz"))
    g.add(One("p"))
    g.expose("heave", "vz")
    g.expose("roll", "p")
    # the wing's mass at its centre of mass
    g.add(Zero("cg"))
    g.add(MTF("T_cg_roll", "side*(y_r + d*cos(theta))"))
    g.add(MTF("T_cg_flap", "d*cos(theta)"))
    g.add(I("mass", "m_w"))
    g.connect("vz", "cg")
    g.connect("p", "T_cg_roll.1")
    g.connect("T_cg_roll.2", "cg")
    g.connect("w", "T_cg_flap.1")
    g.connect("T_cg_flap.2", "cg")
    g.connect("cg", "mass")
    # the gust load at the aerodynamic centre
    g.add(MSf("gust_src", input="gust"))
    g.add(Zero("aero"))
    g.add(MTF("T_ac_roll", "side*(y_r + x1*cos(theta))"))
    g.add(MTF("T_ac_flap", "x1*cos(theta)"))
    g.add(R("R_aero", "c_w"))
    g.connect("gust_src", "aero")
    g.connect("aero", "vz")
    g.connect("aero", "T_ac_roll.2")
    g.connect("T_ac_roll.1", "p")
    g.connect("aero", "T_ac_flap.2")
    g.connect("T_ac_flap.1", "w")
    g.connect("aero", "R_aero")
    if feathers:
        fdef = feather(p, feathers)
        for i in range(1, feathers + 1):
            g.add(fdef, name=f"f{i}")
            g.connect("aero", f"f{i}.vent")
    g.output("theta", "theta")
    g.output("omega", "w.f")
    g.output("tip_height", "l*sin(theta)")
    g.output("load", "aero.e")
    return g
