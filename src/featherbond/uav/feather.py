"""The electromechanical covert feather (Sections 2 and 3.5 of the paper).

Physical chain (Fig. 4 of the paper): the air pushes the *flap* (on its hinge); the
flap drives, through the *mechanical linkage* (TF 0.2) and a *spring*, the
*piezoelectric stack* (mass, spring, electromechanical coupling, capacitance, 5 ohm);
the PZT is the *sensor*: the local controller reads its voltage and commands the *voice
coil* (a real moving-coil actuator behind a current-mode amplifier), whose force opens
the flap further.

Bond graph (standard orientation, SI units)::

    MSf air (m/s) -> 0_air [R_air: flat-plate law] -> 1_flap [I flap m_f + m_vc,
                                                           C coil_spring 1/k_c]
    1_flap -> TF link (0.2) -> 1_link [MSe F_link] -> 0_spring [C spring 1/k_s]
           -> 1_stack [I stack m_p, C pzt_spring 1/k_p] -> TF pzt (n = 0.478 C/m)
           -> 0_pzt [C pzt_cap C_p, R pzt_R R_p]                   (the sensor)
    MSe amp (V) -> 1_coil [R coil_R R_vc, I coil_L L_vc] -> GY coil (Bl) -> 1_flap
    xi' = v_pzt                         (the controller's charge integrator, the paper's q5)

The amplifier is a current loop with saturation: ``V = clip(k_amp (i_ref - i), +-V_max)``
with ``i_ref = clip(i_cmd + K x_est, +-I_max)``. The controller estimates the flap's
deflection from the PZT alone: the PZT's current is ``n v_stack = C_p dv/dt + v/R_p``, so
``x_stack = (C_p v + xi/R_p)/n`` exactly, and statically ``x_flap = x_stack (k_s + k_p) /
(k_s n_l)``. ``K = assist k_c / Bl`` cancels, at rest, the fraction ``assist`` of the coil
suspension stiffness: the feather opens further under the same gust.

Eight states, as in the paper: ``p_coil_L, p_I_flap, p_I_stack`` (the paper's p1, p2,
p3), ``q_coil_spring, q_spring, q_pzt_spring, q_pzt_cap`` (q1..q4) and ``x_xi`` (q5).
Inputs: the world vertical wind at the feather's station ``gust`` (the paper's Sf), the
force on the linkage ``F_link`` (MSe) and the current command ``i_cmd`` (the paper's
MSf, here the amplifier's reference).

Air: the flap sees the air's velocity relative to its station normal to the wing,
``gust n_up - v_station`` (``n_up`` the wing normal's world-up component, ``v_station``
the station's normal velocity; the wing sets both, a feather alone has 1 and 0), with
the wing's flat-plate law on the flap's area: ``F = k_f sqrt(v_t^2 + v_rel^2) v_rel``.

Frame: the feather's relative motion is its own dynamics (its base is the wing); its
masses ride with the wing in the multibody vehicle, and the reaction of its internal
forces on the wing (coil, springs, at most a few newtons over millimetres) is neglected:
it acts on the vehicle through its vent, the share of the wing's load it removes when
open, ``s(x) = tanh((sqrt(x^2 + eps^2) - eps)/x_open)``, ``eps = 0.05 x_open``.
"""

from __future__ import annotations

from ..bondgraph import GY, TF, BondGraph, C, I, MSe, MSf, One, R, Zero
from .params import VehicleParameters, declare_parameters


def feather_coefficients(p: VehicleParameters, per_wing: int) -> dict[str, float]:
    """Derived feather quantities for ``per_wing`` feathers per wing.

    ``area``: the flap area (m^2), ``a``: its share of the wing area, ``k_f`` and
    ``k_w``: the flap's and the wing's flat-plate coefficients ``0.5 rho C_N S`` (kg/m),
    ``K``: the controller gain (A/m), ``moving_mass``: what one feather adds to its wing.
    """
    wing_len = p["wing.span"] / 2 - p["body.root_offset"]
    s_w = p["wing.chord"] * wing_len
    half_rho_cn = 0.5 * p["flight.air_density"] * p["wing.normal_force_coefficient"]
    a = p["feather.area_fraction"] / per_wing if per_wing else 0.0
    return {"area": a * s_w, "a": a, "k_f": half_rho_cn * a * s_w, "k_w": half_rho_cn * s_w,
            "K": p["feather.controller_assist"] * p["feather.coil_stiffness"]
            / p["feather.coil_force_constant"], "wing_length": wing_len, "wing_area": s_w,
            "moving_mass": p["feather.flap_mass"] + p["feather.pzt_mass"]
            + p["feather.coil_moving_mass"]}


def feather(p: VehicleParameters, per_wing: int = 8) -> BondGraph:
    """Build one EM covert feather component."""
    co = feather_coefficients(p, max(per_wing, 1))
    g = BondGraph("feather", doc=__doc__ or "")
    rows = [("m_f", "feather.flap_mass", "kg"), ("m_vc", "feather.coil_moving_mass", "kg"),
            ("L_vc", "feather.coil_inductance", "H"), ("R_vc", "feather.coil_resistance", "ohm"),
            ("k_c", "feather.coil_stiffness", "N/m"), ("R_p", "feather.pzt_resistance", "ohm"),
            ("m_p", "feather.pzt_mass", "kg"), ("k_p", "feather.pzt_stiffness", "N/m"),
            ("C_p", "feather.pzt_capacitance", "F"), ("n_p", "feather.pzt_coupling", "C/m"),
            ("k_s", "feather.spring_stiffness", "N/m"), ("n_l", "feather.linkage_ratio", "1"),
            ("Bl", "feather.coil_force_constant", "N/A"),
            ("k_amp", "feather.amplifier_gain", "V/A"),
            ("V_max", "feather.amplifier_voltage_limit", "V"),
            ("I_max", "feather.amplifier_current_limit", "A"),
            ("x_o", "feather.full_open_deflection", "m")]
    declare_parameters(g, p, rows)
    g.parameter("K", co["K"], unit="A/m",
                source="derived: controller_assist x coil_stiffness / coil_force_constant")
    g.parameter("k_f", co["k_f"], unit="kg/m", positive=True,
                source="derived: 0.5 rho C_N x flap area (the wing's flat-plate law)")
    g.parameter("n_up", 1.0, unit="1", source="set by the wing: its normal's world-up part")
    g.parameter("v_station", 0.0, unit="m/s", source="set by the wing: the station's normal "
                "velocity")
    g.parameter("v_t", 0.0, unit="m/s", source="set by the wing: chordwise air speed")
    g.input("gust", 0.0, unit="m/s")
    g.input("i_cmd", 0.0, unit="A")
    g.input("F_link", 0.0, unit="N")
    # the air on the flap
    g.add(MSf("gust_src", "gust*n_up - v_station"))
    g.add(Zero("air"))
    g.add(R("R_air", law="k_f*sqrt(v_t**2 + f**2)*f"))
    g.add(One("flap"))
    g.add(I("I_flap", "m_f + m_vc"))
    g.add(C("coil_spring", "1/k_c"))
    g.connect("gust_src", "air")
    g.connect("air", "R_air")
    g.connect("air", "flap")
    g.connect("flap", "I_flap")
    g.connect("flap", "coil_spring")
    # linkage, spring, PZT stack (the sensor)
    g.add(TF("link", "n_l"))
    g.add(One("linkage"))
    g.add(MSe("F_link_src", input="F_link"))
    g.add(Zero("spring_j"))
    g.add(C("spring", "1/k_s"))
    g.add(One("stack"))
    g.add(I("I_stack", "m_p"))
    g.add(C("pzt_spring", "1/k_p"))
    g.add(TF("pzt", "n_p"))
    g.add(Zero("pzt_e"))
    g.add(C("pzt_cap", "C_p"))
    g.add(R("pzt_R", "R_p"))
    g.connect("flap", "link.1")
    g.connect("link.2", "linkage")
    g.connect("F_link_src", "linkage")
    g.connect("linkage", "spring_j")
    g.connect("spring_j", "spring")
    g.connect("spring_j", "stack")
    g.connect("stack", "I_stack")
    g.connect("stack", "pzt_spring")
    g.connect("stack", "pzt.1")
    g.connect("pzt.2", "pzt_e")
    g.connect("pzt_e", "pzt_cap")
    g.connect("pzt_e", "pzt_R")
    # the local controller reads the PZT, the amplifier drives the voice coil
    g.integrator("xi", "pzt_cap.e")
    g.signal("x_est", "(C_p*pzt_cap.e + xi/R_p)/n_p*(k_s + k_p)/(k_s*n_l)")
    g.signal("i_ref", "min(max(i_cmd + K*x_est, -I_max), I_max)")
    g.add(MSe("amp", "min(max(k_amp*(i_ref - coil_L.f), -V_max), V_max)"))
    g.add(One("coil"))
    g.add(R("coil_R", "R_vc"))
    g.add(I("coil_L", "L_vc"))
    g.add(GY("coil_gy", "Bl"))
    g.connect("amp", "coil")
    g.connect("coil", "coil_R")
    g.connect("coil", "coil_L")
    g.connect("coil", "coil_gy.1")
    g.connect("coil_gy.2", "flap")
    # the vent: the share of the wing's area the open feather removes (read by the wing)
    g.signal("deflection", "coil_spring.q")
    g.signal("opening", "tanh((sqrt(deflection**2 + (0.05*x_o)**2) - 0.05*x_o)/x_o)")
    g.output("coil_current", "coil_L.f")
    g.output("deflection", "deflection")
    g.output("opening", "opening")
    g.output("pzt_voltage", "pzt_cap.e")
    g.output("drive_voltage", "amp.e")
    g.output("linkage_velocity", "linkage.f")
    g.output("coil_power", "amp.e*coil.f")
    g.output("saturated", "if_else(abs(k_amp*(i_ref - coil_L.f)) > V_max, 1, 0)"
             " + if_else(abs(i_cmd + K*x_est) > I_max, 1, 0)")
    return g


#: The feather variants a vehicle can be built with.
FEATHER_VARIANTS = ("graph", "printed")


def feather_printed(p: VehicleParameters, per_wing: int = 8) -> BondGraph:
    """The paper's equations (11)-(18) as printed, typed in literally (a variant).

    **Not power-consistent**: the printed equations have dimensionally wrong terms
    (``ic p3 + ic q3``, ``p3' = q5``, ``-p1/I`` in ``q3'``, ``-(R/C2) q4``) and, as printed,
    are unstable for any positive parameters (a pair near ``+0.0095 +- 0.73j`` per feather).
    They are here so that the right-half-plane poles the paper reports can be seen and
    counted; every result of featherbond's reproduction uses :func:`feather`.

    Symbols (the mapping of ``shared/reference.md``): ``ic = m = pzt_coupling``,
    ``l = linkage_ratio``, ``I1 = flap_mass``, ``I = 0.89`` (Table 2's coil inductance as
    printed, in H), ``C = 1/coil_stiffness``, ``C1 = 1/spring_stiffness``,
    ``C2 = pzt_capacitance``, ``R = pzt_resistance``. The disturbance ``Sf`` is the air's
    normal velocity relative to the station, as for :func:`feather`; ``q1`` (``q1' =
    p2/I1``, the flap's displacement) opens the vent. The inputs ``i_cmd`` and ``F_link``
    are declared (the paper counts them in B) but do not appear in (11)-(18).
    """
    g = BondGraph("feather_printed", doc=feather_printed.__doc__ or "")
    rows = [("ic", "feather.pzt_coupling", "1"), ("l", "feather.linkage_ratio", "1"),
            ("I1", "feather.flap_mass", "kg"), ("k_c", "feather.coil_stiffness", "N/m"),
            ("k_s", "feather.spring_stiffness", "N/m"), ("C2", "feather.pzt_capacitance", "F"),
            ("R", "feather.pzt_resistance", "ohm"), ("x_o", "feather.full_open_deflection", "m")]
    declare_parameters(g, p, rows)
    g.parameter("I", 0.89, unit="H", source="Table 2: voice coil inductance, as printed")
    g.parameter("C", "1/k_c", unit="m/N", source="derived: 1/coil_stiffness")
    g.parameter("C1", "1/k_s", unit="m/N", source="derived: 1/spring_stiffness")
    g.parameter("m", "ic", unit="1", source="the paper's m: the coupling ratio")
    g.parameter("n_up", 1.0, unit="1", source="set by the wing: its normal's world-up part")
    g.parameter("v_station", 0.0, unit="m/s", source="set by the wing")
    g.parameter("v_t", 0.0, unit="m/s", source="set by the wing (unused by (11)-(18))")
    g.input("gust", 0.0, unit="m/s")
    g.input("i_cmd", 0.0, unit="A")
    g.input("F_link", 0.0, unit="N")
    g.signal("Sf", "gust*n_up - v_station")
    g.integrator("p1", "ic*p3 + ic*q3")                                        # (11)
    g.integrator("q1", "p2/I1")                                               # (12)
    g.integrator("p2", "(ic/l)*p3 + (ic/l)*q3 - q1/C - q2/C1 - (m/C2)*q4")    # (13)
    g.integrator("q2", "p2/I1")                                               # (14)
    g.integrator("p3", "q5")                                                  # (15)
    g.integrator("q3", "Sf - p2/(l*I1) - p1/I")                               # (16)
    g.integrator("q4", "(m/I1)*p2 - (R/C2)*q4")                               # (17)
    g.integrator("q5", "p2/(l*I1)")                                           # (18)
    g.signal("deflection", "q1")
    g.signal("opening", "tanh((sqrt(q1**2 + (0.05*x_o)**2) - 0.05*x_o)/x_o)")
    g.output("coil_current", "p1/I")
    g.output("deflection", "q1")
    g.output("opening", "opening")
    g.output("drive_voltage", "0*p1")
    g.output("linkage_velocity", "p2/(l*I1)")
    return g
