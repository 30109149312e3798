"""Slider-crank flapping mechanism (Section 3.3 of the paper).

Geometry (all lengths in m, angles in rad): a crank of radius ``r`` turns by ``phi``; a
connecting rod of length ``L`` joins the crank pin to a slider on the line ``y = 0``;
its centre of mass sits at ``1/rod_ratio`` of its length from the pin (rod_ratio = 2:
the paper's "transformer ratio of connecting rod"). With ``sin(beta) = r sin(phi)/L``::

    s       = r cos(phi) + L cos(beta)                slider position
    x_g     = r cos(phi) + (L/rod_ratio) cos(beta)    rod centre of mass
    y_g     = r sin(phi) (1 - 1/rod_ratio)
    theta   = asin(linkage_ratio (s - L) / a)          flapping angle, arm a

Bond graph: the crank's 1-junction (``crank``, I = crank inertia) drives four MTFs whose
moduli are the exact derivatives ``dx_g/dphi``, ``dy_g/dphi``, ``dbeta/dphi`` (rod mass
twice and rod inertia) and ``ds/dphi`` (slider), then the linkage TF (ratio 1) and the
MTF ``1/(a cos(theta))`` from the arm's speed to the wing's angular velocity, port
``wing``. The crank angle ``phi`` is integrated from the crank speed. Every inertia here
is rigidly tied to the motor rotor: the engine reduces them (derivative causality) to
the rotor's single state, as 20-SIM does.
"""

from __future__ import annotations

from ..bondgraph import MTF, TF, BondGraph, I, One
from ..bondgraph.errors import ParameterError
from .params import VehicleParameters, declare_parameters


def mechanism(p: VehicleParameters) -> BondGraph:
    """Build one slider-crank component with ports ``in`` (crank) and ``wing``."""
    r, L, a = p["mechanism.crank_radius"], p["mechanism.rod_length"], p["mechanism.wing_arm"]
    if r >= L:
        raise ParameterError(f"mechanism.crank_radius = {r} must be below rod_length = {L}",
                             parameter="mechanism.crank_radius")
    if r * p["mechanism.linkage_ratio"] >= a:
        raise ParameterError(f"mechanism.crank_radius x linkage_ratio = "
                             f"{r * p['mechanism.linkage_ratio']} must be below wing_arm = {a}: "
                             "the wing would pass 90 degrees", parameter="mechanism.wing_arm")
    g = BondGraph("mechanism", doc=__doc__ or "")
    rows = [("Jc", "mechanism.crank_inertia", "kg m^2"), ("mr", "mechanism.rod_mass", "kg"),
            ("Jrod", "mechanism.rod_inertia", "kg m^2"), ("rho", "mechanism.rod_ratio", "1"),
            ("nl", "mechanism.linkage_ratio", "1"), ("r", "mechanism.crank_radius", "m"),
            ("L", "mechanism.rod_length", "m"), ("a", "mechanism.wing_arm", "m")]
    declare_parameters(g, p, rows)
    g.add(One("crank"))
    g.add(I("Ic", "Jc"))
    g.connect("crank", "Ic")
    g.expose("in", "crank")
    g.integrator("phi", "crank.f", initial=p["mechanism.initial_crank_angle"])
    g.signal("cb", "sqrt(1 - (r*sin(phi)/L)**2)")
    g.signal("dbeta", "r*cos(phi)/(L*cb)")
    g.signal("dxg", "-r*sin(phi) - (r*sin(phi)/rho)*dbeta")
    g.signal("dyg", "r*cos(phi)*(1 - 1/rho)")
    g.signal("dsdphi", "-r*sin(phi)*(1 + dbeta)")
    g.signal("s", "r*cos(phi) + L*cb")
    g.signal("theta", "asin(nl*(s - L)/a)")
    for name, modulus, inertia in (("rod_x", "dxg", "mr"), ("rod_y", "dyg", "mr"),
                                   ("rod_a", "dbeta", "Jrod")):
        g.add(MTF(f"T_{name}", modulus))
        g.add(One(name))
        g.add(I(f"I_{name}", inertia))
        g.connect("crank", f"T_{name}.1")
        g.connect(f"T_{name}.2", name)
        g.connect(name, f"I_{name}")
    g.add(MTF("T_slider", "dsdphi"))
    g.add(One("slider"))
    g.add(TF("linkage", "nl"))
    g.add(One("arm"))
    g.add(MTF("T_arm", "1/(a*cos(theta))"))
    g.add(One("wing"))
    g.chain("crank", "T_slider.1")
    g.connect("T_slider.2", "slider")
    g.connect("slider", "linkage.1")
    g.connect("linkage.2", "arm")
    g.connect("arm", "T_arm.1")
    g.connect("T_arm.2", "wing")
    g.expose("wing", "wing")
    g.output("theta", "theta")
    g.output("crank_angle", "phi")
    g.output("crank_speed", "crank.f")
    return g
