"""Slider-crank flapping mechanism (Section 3.3 of the paper), a set of bodies moving
inside the main body.

Geometry (all lengths in m, angles in rad): a crank of radius ``r`` turns by ``phi``; a
connecting rod of length ``L`` joins the crank pin to a slider on the mechanism's axis;
its centre of mass sits at ``1/rod_ratio`` of its length from the pin (rod_ratio = 2:
the paper's "transformer ratio of connecting rod"). With ``sin(beta) = r sin(phi)/L``::

    s       = r cos(phi) + L cos(beta)                slider position
    x_g     = r cos(phi) + (L/rod_ratio) cos(beta)    rod centre of mass (along the axis)
    y_g     = r sin(phi) (1 - 1/rod_ratio)            (across it)
    theta   = asin(linkage_ratio (s - L) / a)          flapping angle, arm a

Placement: the mechanism of side ``sigma`` lies in the body's y-z plane, the crank
turning about ``sigma e_x`` around ``(0, sigma y_m, z_m)``, the slider's axis along body
z, the rod's centre of mass at ``(0, sigma (y_m + y_g), z_m + x_g)``.

Bond graph: the crank's relative rate is the 1-junction ``crank`` (port ``in``, from the
gear). The crank is an axial rotor (its absolute spin ``omega_x + sigma phi'``, with the
gyroscopic coupling on the body), the rod a point mass at its centre of mass (velocity
``v + omega x r_g + (dr_g/dphi) phi'``) and an axial rotor turning at ``-sigma beta'``,
and the slider (``ds/dphi``), the linkage TF (ratio 1) and the MTF ``1/(a cos(theta))``
give the wing's relative flap rate, port ``wing``. Every inertia here is rigidly tied to
the motor rotor and the body: the engine reduces them (derivative causality), as 20-SIM
does. The crank's mass is not given (Table 2 gives its inertia only): not modelled as a
translating mass. The rod's inertia acts about the crank axis only (a planar rod).
"""

from __future__ import annotations

from ..bondgraph import MTF, TF, BondGraph, One
from ..bondgraph.errors import ParameterError
from .multibody import axial_rotor, body_ports, gravity_parameters, point_mass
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
    g.parameter("y_m", p["mechanism.lateral_position"], unit="m",
                source=p.item("mechanism.lateral_position").source)
    g.parameter("z_m", p["mechanism.vertical_position"], unit="m",
                source=p.item("mechanism.vertical_position").source)
    g.parameter("side", 1.0, unit="1", source="set by the vehicle: +1 left, -1 right")
    gravity_parameters(g)
    body_ports(g)
    g.add(One("crank"))
    g.expose("in", "crank")
    g.integrator("phi", "crank.f", initial=p["mechanism.initial_crank_angle"])
    g.signal("cb", "sqrt(1 - (r*sin(phi)/L)**2)")
    g.signal("dbeta", "r*cos(phi)/(L*cb)")
    g.signal("xg", "r*cos(phi) + (L/rho)*cb")
    g.signal("yg", "r*sin(phi)*(1 - 1/rho)")
    g.signal("dxg", "-r*sin(phi) - (r*sin(phi)/rho)*dbeta")
    g.signal("dyg", "r*cos(phi)*(1 - 1/rho)")
    g.signal("dsdphi", "-r*sin(phi)*(1 + dbeta)")
    g.signal("s", "r*cos(phi) + L*cb")
    g.signal("theta", "asin(nl*(s - L)/a)")
    axial_rotor(g, "crank_body", "Jc", "side", rate="crank")
    point_mass(g, "rod", "mr", ("0", "side*(y_m + yg)", "z_m + xg"),
               dr=("0", "side*dyg", "dxg"), rate="crank")
    g.add(MTF("T_rod_a", "dbeta"))
    g.add(One("rod_a"))
    g.connect("crank", "T_rod_a.1")
    g.connect("T_rod_a.2", "rod_a")
    axial_rotor(g, "rod_rot", "Jrod", "-side", rate="rod_a")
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
