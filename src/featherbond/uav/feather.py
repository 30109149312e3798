"""The electromechanical covert feather (Sections 2 and 3.5 of the paper).

Physical chain (Fig. 4 of the paper): the gust pushes the *flap* (on its hinge); the
flap drives, through the *mechanical linkage* (TF 0.2) and a *spring*, the
*piezoelectric stack* (mass, spring, electromechanical coupling, capacitance, 5 ohm to
the amplifier); a *local controller* reads the flap's displacement sensor and commands
the *voice coil* (inductance, suspension stiffness), whose force opens the flap further.

Bond graph (standard orientation, SI units)::

    MSf gust (m/s) -> 0_air [R_air: c_f]  -> 1_flap [I flap m_f, C coil_spring 1/k_c]
    1_flap -> TF link (0.2) -> 1_link [MSe F_link] -> 0_spring [C spring 1/k_s]
           -> 1_stack [I stack m_p, C pzt_spring 1/k_p] -> TF pzt (n = 0.478 C/m)
           -> 0_pzt [C pzt_cap C_p, R pzt_R R_p]
    MSf coil_drive (A) = i_cmd + K x_sense -> 0_amp [R amp R_a] -> 1_coil [I coil_L L_c]
           -> GY coil (Bl) -> 1_flap
    x_sense' = v_flap                         (the displacement sensor, the paper's q5)
    vent: R with f = (a s(x_sense)/c_w) e     (port "vent", to the wing's 0-junction)

Eight states, as in the paper: ``p_coil_L, p_flap, p_stack`` (the paper's p1, p2, p3),
``q_coil_spring, q_spring, q_pzt_spring, q_pzt_cap`` (q1..q4) and ``x_x_sense`` (q5).
Inputs: the gust ``gust`` (the paper's Sf), the force on the linkage ``F_link`` (MSe)
and the voice-coil current command ``i_cmd`` added to the local loop (MSf).

Sign convention: velocities and displacements positive in the gust's direction (up);
the flap opens the vent for either sign of deflection, ``s(x) = tanh((sqrt(x^2 + eps^2)
- eps)/x_open)``, ``eps = 0.05 x_open``.

Frame: the feather's base is taken as fixed in the wing and the wing as still in the
feather's own dynamics: its excitation is the gust velocity at its station, and the
reaction of the 18 g flap on the 0.4 kg wing is neglected. The feather acts on the
vehicle only through its vent (the wing's load), which is the effect the paper studies.
The wing's load is computed on its whole area; an open feather removes its share.

Controller: ``K = assist k_c / Bl`` so that, at rest, the voice coil cancels the
fraction ``assist`` of the coil suspension stiffness: the feather opens further under
the same gust. The loop is local: it uses only this feather's own sensor.
"""

from __future__ import annotations

import math

from ..bondgraph import GY, TF, BondGraph, C, I, MSe, MSf, One, R, Zero
from .params import VehicleParameters, declare_parameters


def feather_coefficients(p: VehicleParameters, per_wing: int) -> dict[str, float]:
    """Derived feather quantities for ``per_wing`` feathers per wing.

    ``area``: the flap area (m^2), ``a``: its share of the wing area, ``c_f``: the flap's
    gust-load coefficient (N s/m), ``c_w``: the wing's (N s/m), ``K``: the controller
    gain (A/m).
    """
    wing_len = p["wing.span"] / 2 - p["body.root_offset"]
    s_w = p["wing.chord"] * wing_len
    v_ref = math.hypot(p["flight.speed"], p["wing.reference_gust"])
    q = 0.5 * p["flight.air_density"] * p["wing.normal_force_coefficient"] * v_ref
    a = p["feather.area_fraction"] / per_wing if per_wing else 0.0
    return {"area": a * s_w, "a": a, "c_f": q * a * s_w, "c_w": q * s_w,
            "K": p["feather.controller_assist"] * p["feather.coil_stiffness"]
            / p["feather.coil_force_constant"], "wing_length": wing_len, "wing_area": s_w}


def feather(p: VehicleParameters, per_wing: int = 8) -> BondGraph:
    """Build one EM covert feather component (port ``vent``)."""
    co = feather_coefficients(p, max(per_wing, 1))
    g = BondGraph("feather", doc=__doc__ or "")
    rows = [("m_f", "feather.flap_mass", "kg"), ("L_c", "feather.coil_inductance", "H"),
            ("k_c", "feather.coil_stiffness", "N/m"), ("R_p", "feather.pzt_resistance", "ohm"),
            ("m_p", "feather.pzt_mass", "kg"), ("k_p", "feather.pzt_stiffness", "N/m"),
            ("C_p", "feather.pzt_capacitance", "F"), ("n_p", "feather.pzt_coupling", "C/m"),
            ("k_s", "feather.spring_stiffness", "N/m"), ("n_l", "feather.linkage_ratio", "1"),
            ("Bl", "feather.coil_force_constant", "N/A"),
            ("R_a", "feather.amplifier_resistance", "ohm"),
            ("x_o", "feather.full_open_deflection", "m")]
    declare_parameters(g, p, rows)
    g.parameter("K", co["K"], unit="A/m",
                source="derived: controller_assist x coil_stiffness / coil_force_constant")
    g.parameter("c_f", co["c_f"], unit="N s/m", positive=True,
                source="derived: 0.5 rho C_N V_ref x flap area (the wing's gust-load law)")
    g.parameter("a", co["a"], unit="1", positive=True,
                source="derived: area_fraction / feathers per wing")
    g.parameter("c_w", co["c_w"], unit="N s/m", positive=True,
                source="derived: the wing's gust-load coefficient")
    g.input("gust", 0.0, unit="m/s")
    g.input("i_cmd", 0.0, unit="A")
    g.input("F_link", 0.0, unit="N")
    # gust on the flap
    g.add(MSf("gust_src", input="gust"))
    g.add(Zero("air"))
    g.add(R("R_air", "c_f"))
    g.add(One("flap"))
    g.add(I("I_flap", "m_f"))
    g.add(C("coil_spring", "1/k_c"))
    g.connect("gust_src", "air")
    g.connect("air", "R_air")
    g.connect("air", "flap")
    g.connect("flap", "I_flap")
    g.connect("flap", "coil_spring")
    # linkage, spring, PZT stack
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
    # voice coil with its current amplifier and the local controller
    g.integrator("x_sense", "flap.f")
    g.add(MSf("coil_drive", "i_cmd + K*x_sense"))
    g.add(Zero("amp"))
    g.add(R("R_amp", "R_a"))
    g.add(One("coil"))
    g.add(I("coil_L", "L_c"))
    g.add(GY("coil_gy", "Bl"))
    g.connect("coil_drive", "amp")
    g.connect("amp", "R_amp")
    g.connect("amp", "coil")
    g.connect("coil", "coil_L")
    g.connect("coil", "coil_gy.1")
    g.connect("coil_gy.2", "flap")
    # the vent: flow the open feather lets through the wing (to the wing's 0-junction)
    g.signal("opening", "tanh((sqrt(x_sense**2 + (0.05*x_o)**2) - 0.05*x_o)/x_o)")
    g.add(R("vent", law_f="(a*opening/c_w)*e"))
    g.expose("vent", "vent")
    g.output("coil_current", "coil_L.f")
    g.output("deflection", "x_sense")
    g.output("opening", "opening")
    g.output("pzt_voltage", "pzt_cap.e")
    g.output("drive_voltage", "amp.e")
    g.output("linkage_velocity", "linkage.f")
    g.output("coil_power", "amp.e*coil.f")
    return g
