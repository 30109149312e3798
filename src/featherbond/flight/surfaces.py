"""The flying vehicle's lifting surfaces: a flapping wing of ``M`` strips and a tail.

:func:`strip_wing` is the uav wing (:func:`featherbond.uav.wing`) with its one lumped
flat-plate load replaced by ``M`` strips (:func:`~featherbond.flight.strips.add_strip`).
Strip ``j`` sits at span ``s_j = (j - 1/2) l / M`` on the wing's quarter-chord line
``x = wing_ac_x``, its point ``r = (x_w, side (y_r + s cos theta), s sin theta)``, normal
``n = (0, -side sin theta, cos theta)``, aft direction ``a = (-1, 0, 0)``; the flap hinge
moves it along ``n`` at ``s theta'``. Its wind is the input ``gust{j}`` (the world
vertical wind at its world position, outputs ``s{j}_xn``, ``s{j}_yn``). Each strip's lift
slope comes from a spanwise lifting-line solution of the flat planform
(``featherbond.flight.strips.spanwise_lift_slopes``, ``geom.spanwise_loading``,
Weissinger's by default): one slope for the symmetric load and one for the part of its
incidence that the body's roll rate makes, both falling toward the tip;
``spanwise_loading="strip"`` gives every strip the lifting-line slope of the whole wing's
``AR = b^2 / S`` (``S = b c``).

Twist (``geom.twist_ratio``, SmartBird's active torsion, off by default): strip ``j``'s
incidence is ``i_w + twist_ratio * s_j theta' / twist_speed``, nose down on the downstroke
(``theta' < 0``) by that share of its plunge angle at the design speed, so the outer
strips keep attached flow while their lift tilts forward. The twist is kinematic: its
actuator and the strips' pitch-rate loads are not modelled. Output ``thrust``: the wing's
aerodynamic force along body ``x``.

Feathers: feather ``i`` covers the span ``[(i-1) l/N, i l/N]`` and, open by ``o_i``
(0..1), removes ``area_fraction * o_i`` of the area it covers; strip ``j`` carries
``1 - gms * area_fraction * sum_i overlap_ij o_i`` of its area (``overlap_ij`` the share
of strip ``j`` that feather ``i`` covers). The inertia is the uav wing's (beam, skeleton,
feathers at ``l/2``).

:func:`tail` is a massless all-moving horizontal tail (two strips at ``+-b_t/4``,
incidence ``i_t + elevator``, the input ``elevator`` in rad) and a vertical tail (one
strip at half its height), ``tail_arm`` behind the centre of mass. Unless
``spanwise_loading="strip"``, the horizontal tail's slopes come from the same lifting-line
solution of its own planform, and it sees the wing's downwash
``eps_alpha * w_n,wing`` (:func:`~featherbond.flight.strips.tail_downwash_gradient`, the
wing's relative normal air velocity at its quarter chord, quasi-steady: no downwash lag).
"""

from __future__ import annotations

from ..bondgraph import BondGraph
from ..bondgraph.errors import ParameterError
from ..uav.feather import feather
from ..uav.multibody import body_ports, gravity_parameters
from ..uav.params import VehicleParameters
from ..uav.wing import rigid_wing_body
from .geometry import FlightGeometry
from .strips import (
    StripCoefficients,
    add_strip,
    lifting_line_slope,
    spanwise_lift_slopes,
    tail_downwash_gradient,
)


def check_strips(strips: int) -> int:
    """A whole number of strips >= 1, or a :class:`ParameterError`."""
    if isinstance(strips, bool) or int(strips) != strips or strips < 1:
        raise ParameterError(f"strips = {strips!r} must be a whole number >= 1",
                             parameter="strips")
    return int(strips)


def wing_coefficients(p: VehicleParameters, geom: FlightGeometry) -> StripCoefficients:
    """The wing's strip coefficients of classic strip theory: the lifting-line slope at
    ``AR = b^2 / (b c)`` on every strip."""
    ar = p["wing.span"] / p["wing.chord"]
    return StripCoefficients(lifting_line_slope(ar, e=geom.span_efficiency), geom.cd0, ar,
                             geom.oswald, geom.stall_deg)


def wing_strip_slopes(p: VehicleParameters, geom: FlightGeometry,
                      strips: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The wing strips' lift slopes (symmetric, rolling), root to tip, of
    ``geom.spanwise_loading`` on the vehicle's planform (span, chord, root offset), times
    ``geom.lift_slope_scale`` (1 but in a robustness study)."""
    k = geom.lift_slope_scale
    if geom.spanwise_loading == "strip":
        a = wing_coefficients(p, geom).slope * k
        return (a,) * strips, (a,) * strips
    sym, roll = spanwise_lift_slopes(p["wing.span"], p["wing.chord"], p["body.root_offset"],
                                     strips, geom.spanwise_loading)
    return tuple(k * v for v in sym), tuple(k * v for v in roll)


def _overlap(i: int, n: int, j: int, m: int) -> float:
    """Share of strip ``j`` (of ``m``) covered by feather ``i`` (of ``n``), 1-based."""
    lo, hi = max((i - 1) / n, (j - 1) / m), min(i / n, j / m)
    return max(0.0, hi - lo) * m


def strip_wing(p: VehicleParameters, side: int, strips: int = 8, feathers: int = 0,
               geom: FlightGeometry | None = None, lag: str | None = None) -> BondGraph:
    """One flapping wing of ``strips`` strips carrying ``feathers`` feathers.

    Parameters
    ----------
    p : VehicleParameters
    side : {1, -1}
        +1 left, -1 right.
    strips : int
        Spanwise strips (>= 1).
    feathers : int
        Feathers on the wing (>= 0).
    geom : FlightGeometry, optional
    lag : {None, "wagner", "kuessner"}
        Jones' unsteady lag on every strip.

    Returns
    -------
    BondGraph
        Ports ``hinge`` and ``surge sway heave roll pitch yaw``; parameters ``theta``,
        ``zb_*``, ``g_n``, ``xn0 yn0 R1* R2*`` set by the vehicle.
    """
    m_strips = check_strips(strips)
    if side not in (1, -1):
        raise ParameterError(f"side = {side!r}: +1 (left) or -1 (right)", parameter="side")
    if isinstance(feathers, bool) or int(feathers) != feathers or feathers < 0:
        raise ParameterError(f"feathers = {feathers!r} must be a whole number >= 0",
                             parameter="feathers")
    geom = geom or FlightGeometry()
    g = BondGraph("strip_wing", doc=__doc__ or "")
    src = p.item
    rigid_wing_body(g, p, side, feathers)
    g.parameter("x_w", geom.wing_ac_x, unit="m", source="flight geometry: wing_ac_x")
    g.parameter("i_w", geom.wing_incidence, unit="rad", source="flight geometry: wing_incidence")
    g.parameter("rho", p["flight.air_density"], unit="kg/m^3", positive=True,
                source=src("flight.air_density").source)
    g.parameter("gms", 1.0, unit="1", source="1: the feathers' vents act; 0: held shut")
    if geom.twist_ratio:
        g.parameter("twist", geom.twist_ratio, unit="1", source="flight geometry: twist_ratio")
        g.parameter("twist_speed", geom.twist_speed, unit="m/s", positive=True,
                    source="flight geometry: twist_speed")
    g.parameter("a_f", p["feather.area_fraction"] if feathers else 0.0, unit="1",
                source="feather.area_fraction (0 without feathers)")
    g.signal("n_up", "-side*sin(theta)*zb_y + cos(theta)*zb_z")
    wc = wing_coefficients(p, geom)
    slopes, roll_slopes = wing_strip_slopes(p, geom, m_strips)
    n_vec = ("0", "-side*sin(theta)", "cos(theta)")
    a_vec = ("-1", "0", "0")
    g.parameter("xn0", 0.0, unit="m", source="set by the vehicle: the body's world x")
    g.parameter("yn0", 0.0, unit="m", source="set by the vehicle: the body's world y")
    for i in (1, 2):
        for j in (1, 2, 3):
            g.parameter(f"R{i}{j}", 1.0 if i == j else 0.0, unit="1",
                        source="set by the vehicle: the body-to-world rotation")
    fdef = feather(p, max(feathers, 1))
    for i in range(1, feathers + 1):
        s = f"{(i - 0.5) / feathers:.12g}*l"
        vn = (f"(-side*sin(theta)*vy.f + cos(theta)*vz.f + side*(y_r*cos(theta) + {s})*wx.f"
              f" - x_w*cos(theta)*wy.f - side*x_w*sin(theta)*wz.f + {s}*w.f)")
        vt = f"(-(vx.f + wy.f*{s}*sin(theta) - wz.f*side*(y_r + {s}*cos(theta))))"
        g.add(fdef, name=f"f{i}", params={"n_up": "n_up", "v_station": vn, "v_t": vt})
        g.signal(f"sf{i}", s)
        ry, rz = f"side*(y_r + {s}*cos(theta))", f"{s}*sin(theta)"
        g.output(f"f{i}_xn", f"xn0 + R11*x_w + R12*({ry}) + R13*({rz})")
        g.output(f"f{i}_yn", f"yn0 + R21*x_w + R22*({ry}) + R23*({rz})")
    dl = f"l/{m_strips}"
    g.signal("strip_width", dl)
    root_terms, force_terms = [], []
    for j in range(1, m_strips + 1):
        s = f"{(j - 0.5) / m_strips:.12g}*l"
        g.input(f"gust{j}", 0.0, unit="m/s")
        vents = [f"{_overlap(i, feathers, j, m_strips):.12g}*f{i}.opening"
                 for i in range(1, feathers + 1) if _overlap(i, feathers, j, m_strips) > 0]
        factor = f"1 - gms*a_f*({' + '.join(vents)})" if vents else "1"
        r = ("x_w", f"side*(y_r + {s}*cos(theta))", f"{s}*sin(theta)")
        cj = StripCoefficients(slopes[j - 1], wc.cd0, wc.aspect_ratio, wc.oswald, wc.stall_deg)
        delta = f"i_w + twist*({s})*w.f/twist_speed" if geom.twist_ratio else "i_w"
        add_strip(g, f"s{j}", r=r, n=n_vec, a=a_vec, area=f"c*{dl}", chord="c", coeffs=cj,
                  wind_up=f"gust{j}", delta=delta, lag=lag, flap={"w": s},
                  area_factor=factor, roll_slope=roll_slopes[j - 1])
        g.output(f"s{j}_xn", f"xn0 + R11*x_w + R12*({r[1]}) + R13*({r[2]})")
        g.output(f"s{j}_yn", f"yn0 + R21*x_w + R22*({r[1]}) + R23*({r[2]})")
        root_terms.append(f"s{j}_Rn.e*({s})")
        force_terms.append(f"s{j}_Rn.e")
    for c in "xyz":
        g.output(f"aero_M{c}", " + ".join(f"s{j}_M{c}" for j in range(1, m_strips + 1)))
    g.output("normal_force", " + ".join(force_terms))
    g.output("thrust", "-(" + " + ".join(f"s{j}_Ra.e" for j in range(1, m_strips + 1)) + ")")
    g.output("root_moment", " + ".join(root_terms))
    g.output("aero_power", " + ".join(f"s{j}_power" for j in range(1, m_strips + 1)))
    g.output("theta", "theta")
    g.output("omega", "w.f")
    return g


def tail(p: VehicleParameters, geom: FlightGeometry | None = None,
         lag: str | None = None) -> BondGraph:
    """The massless tail: an all-moving horizontal tail and a vertical tail.

    Ports ``surge sway heave roll pitch yaw``; input ``elevator`` (rad, nose-down tail
    load for positive values is a trailing-edge-up all-moving tail's negative incidence:
    the tail's incidence is ``htail_incidence + elevator``), inputs ``gust_h1 gust_h2
    gust_v`` (world vertical wind at its strips).
    """
    geom = geom or FlightGeometry()
    g = BondGraph("tail", doc=__doc__ or "")
    g.parameter("rho", p["flight.air_density"], unit="kg/m^3", positive=True,
                source=p.item("flight.air_density").source)
    g.parameter("l_t", geom.tail_arm, unit="m", positive=True, source="flight geometry: tail_arm")
    g.parameter("b_t", geom.htail_span, unit="m", positive=True,
                source="flight geometry: htail_span")
    g.parameter("c_t", geom.htail_chord, unit="m", positive=True,
                source="flight geometry: htail_chord")
    g.parameter("i_t", geom.htail_incidence, unit="rad", source="flight geometry")
    g.parameter("h_v", geom.vtail_height, unit="m", positive=True,
                source="flight geometry: vtail_height")
    g.parameter("c_v", geom.vtail_chord, unit="m", positive=True,
                source="flight geometry: vtail_chord")
    gravity_parameters(g)
    body_ports(g)
    g.input("elevator", 0.0, unit="rad")
    if geom.spanwise_loading == "strip":
        ht_slope = lifting_line_slope(geom.htail_aspect_ratio, e=geom.span_efficiency)
        ht_roll, eps_alpha = None, 0.0
    else:
        (ht_slope,), (ht_roll,) = spanwise_lift_slopes(geom.htail_span, geom.htail_chord, 0.0,
                                                       1, geom.spanwise_loading)
        eps_alpha = tail_downwash_gradient(p["wing.span"], p["wing.chord"],
                                           geom.tail_arm + geom.wing_ac_x, geom.htail_span,
                                           geom.spanwise_loading)
    g.parameter("x_w", geom.wing_ac_x, unit="m", source="flight geometry: wing_ac_x")
    g.parameter("i_w", geom.wing_incidence, unit="rad", source="flight geometry: wing_incidence")
    g.parameter("eps_alpha", eps_alpha, unit="1",
                source=f"d(epsilon)/d(alpha) of the wing's {geom.spanwise_loading} loading "
                       f"at the tail (tail_downwash_gradient)")
    ht = StripCoefficients(ht_slope, geom.cd0, geom.htail_aspect_ratio, geom.oswald,
                           geom.stall_deg)
    vt = StripCoefficients(lifting_line_slope(geom.vtail_aspect_ratio,
                                              e=geom.span_efficiency),
                           geom.cd0, geom.vtail_aspect_ratio, geom.oswald, geom.stall_deg)
    g.parameter("xn0", 0.0, unit="m", source="set by the vehicle")
    g.parameter("yn0", 0.0, unit="m", source="set by the vehicle")
    for i in (1, 2):
        for j in (1, 2, 3):
            g.parameter(f"R{i}{j}", 1.0 if i == j else 0.0, unit="1", source="set by the vehicle")
    pts = {"h1": ("-l_t", "b_t/4", "0"), "h2": ("-l_t", "-b_t/4", "0"),
           "v": ("-l_t", "0", "h_v/2")}
    for tag in ("h1", "h2"):
        g.input(f"gust_{tag}", 0.0, unit="m/s")
        # the wing's relative air at its quarter chord, with the wind at this strip (a
        # world-fixed field reaches the tail when the wing's downwash of it does)
        wn_w = f"(gust_{tag}*zb_z - vz.f + x_w*wy.f)"
        wa_w = f"(vx.f - gust_{tag}*zb_x)"
        add_strip(g, tag, r=pts[tag], n=("0", "0", "1"), a=("-1", "0", "0"),
                  area="b_t*c_t/2", chord="c_t", coeffs=ht, wind_up=f"gust_{tag}",
                  delta="i_t + elevator", lag=lag, roll_slope=ht_roll,
                  downwash=f"eps_alpha*({wn_w}*cos(i_w) + {wa_w}*sin(i_w))")
    g.input("gust_v", 0.0, unit="m/s")
    add_strip(g, "v", r=pts["v"], n=("0", "1", "0"), a=("-1", "0", "0"), area="h_v*c_v",
              chord="c_v", coeffs=vt, wind_up="gust_v", lag=lag)
    for tag, r in pts.items():
        g.output(f"{tag}_xn", f"xn0 + R11*({r[0]}) + R12*({r[1]}) + R13*({r[2]})")
        g.output(f"{tag}_yn", f"yn0 + R21*({r[0]}) + R22*({r[1]}) + R23*({r[2]})")
    for c in "xyz":
        g.output(f"aero_M{c}", f"h1_M{c} + h2_M{c} + v_M{c}")
    g.output("htail_force", "h1_Rn.e + h2_Rn.e")
    g.output("aero_power", "h1_power + h2_power + v_power")
    return g
