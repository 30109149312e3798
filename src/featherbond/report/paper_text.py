"""The words of the reproduction's page: headline rows, figure captions, the paragraphs
on why the numbers differ, and the section introductions.

Everything here is data (:class:`~featherbond.report.kit.HeadlineRow` and
:class:`~featherbond.report.kit.Rich` paragraphs in the kit's inline syntax) computed from
one :class:`~featherbond.studies.paper.PaperResults` and its ``headline.json``; the paper's
numbers come from :data:`~featherbond.studies.paper.PAPER` and are labelled as the paper's.
The template ``reproduce.html`` lays them out. When the scenarios change, this is the
module to edit; no markup is involved.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..studies.paper import PAPER, PaperResults
from .kit import DASH, HeadlineRow, Rich, num, pct

R = Rich


def _diff(ours: Any, paper: Any, unit: str = "", points: bool = False) -> str:
    if ours is None or paper is None:
        return DASH
    d = float(ours) - float(paper)
    if points:
        return f"{d:+.3g} points"
    rel = f" ({100 * d / float(paper):+.0f} %)" if float(paper) else ""
    return f"{d:+.3g} {unit}{rel}".replace("  ", " ")


def headline_rows(res: PaperResults, h: Mapping[str, Any]) -> list[HeadlineRow]:
    """The headline table: the paper's number, ours, the difference and how ours is
    computed, for each quantity the paper states (and a few it does not)."""
    s = res.setup
    dur = f"0-{s.duration:g} s"
    st = h.get("status", {})

    def bad(*names: str) -> list[str]:
        return [n for n in names if st.get(n, {}).get("status", 0) != 0]

    def row(q: str, paper: str, ours: str, diff: str, how: str, runs: tuple[str, ...],
            note: str = "") -> HeadlineRow:
        return HeadlineRow(R(q), R(paper), R(ours), R(diff), R(how), bad(*runs), note)

    down = "downward" if (h.get("z_final_no_gms_m") or 0) < 0 else "upward"
    peaks = h.get("current_peaks_A") or []
    ratio = h.get("current_ratio")
    amps = ":".join(f"{a:g}" for a in s.fig12_amplitudes)
    unstable = h.get("unstable")
    rows = [
        row("z displacement without GMS (m)", num(PAPER["z_no_gms_m"]), num(h.get("z_no_gms_m")),
            _diff(h.get("z_no_gms_m"), PAPER["z_no_gms_m"], "m"),
            f"peak |body.z| over {dur} (z up; our peak is {down}, largest upward z "
            f"{num(h.get('z_up_no_gms_m'))} m)", ("gust_no_gms",)),
        row("z displacement with GMS (m)", num(PAPER["z_gms_m"]), num(h.get("z_gms_m")),
            _diff(h.get("z_gms_m"), PAPER["z_gms_m"], "m"),
            f"peak |body.z| over {dur}, {s.feathers_per_wing} feathers per wing (largest "
            f"upward z {num(h.get('z_up_gms_m'))} m)", ("gust_gms",)),
        row("gust mitigation (%)", num(PAPER["mitigation_pct"]), num(h.get("mitigation_pct")),
            _diff(h.get("mitigation_pct"), PAPER["mitigation_pct"], points=True),
            "100 (1 - z_{GMS} / z_{no GMS}) of the two peaks above",
            ("gust_no_gms", "gust_gms"), h.get("mitigation_note") or ""),
        row("peak gust load on the right wing (N): without / with GMS", "not given",
            f"{num(h.get('wing_load_peak_no_gms_N'))} / {num(h.get('wing_load_peak_gms_N'))}",
            f"{num(h.get('load_mitigation_pct'))} % lower with GMS",
            "peak |wing_r.load| (the wing's 0-junction effort) in the two runs above",
            ("gust_no_gms", "gust_gms")),
        row("z displacement, gust on both wings (pure heave): without / with GMS (m)",
            "not given", f"{num(h.get('z_heave_no_gms_m'))} / {num(h.get('z_heave_gms_m'))}",
            f"{num(h.get('heave_mitigation_pct'))} % mitigation",
            "peak |body.z| with the same gust on both wings: no roll, so no tumbling blurs "
            "the comparison", ("heave_no_gms", "heave_gms")),
        row("roll angle without GMS (rad)", num(PAPER["roll_no_gms_rad"]),
            num(h.get("roll_no_gms_rad")),
            _diff(h.get("roll_no_gms_rad"), PAPER["roll_no_gms_rad"], "rad"),
            f"peak |body.roll| over {dur}", ("gust_no_gms",)),
        row("roll angle with GMS (rad)", num(PAPER["roll_gms_rad"]), num(h.get("roll_gms_rad")),
            _diff(h.get("roll_gms_rad"), PAPER["roll_gms_rad"], "rad"),
            f"peak |body.roll| over {dur}", ("gust_gms",)),
        row("voice-coil current peaks, feathers " + ", ".join(map(str, s.fig12_feathers)),
            f"in proportion {':'.join(f'{a:g}' for a in PAPER['current_ratio'])}",
            " : ".join(num(p) for p in peaks) + " A",
            ("ratio " + " : ".join(num(r, 4) for r in ratio) + f" (max deviation from {amps}: "
             f"{pct(h.get('current_proportionality_error_pct'))} %)") if ratio else DASH,
            f"peak |coil current| under {amps} m/s gusts on the feathers only", ("fig12",)),
        row("model order", num(PAPER["order"]), num(h.get("order")),
            _diff(h.get("order"), PAPER["order"]),
            "states of the linearized model (see [model sizes](#sizes))", ("linearization",)),
    ]
    for mat in ("A", "B", "C"):
        ours = h.get(f"{mat}_shape")
        rows.append(row(
            f"{mat} matrix", "×".join(str(x) for x in PAPER[f"{mat}_shape"]),
            "×".join(str(x) for x in ours) if ours else DASH,
            "same" if ours == PAPER[f"{mat}_shape"] else "differs",
            "controllable inputs (2 motors, N i_cmd and N F_link per wing) to their conjugate "
            "outputs" if mat != "A" else f"linearized at the {s.linearize_at}", ()))
    rows += [
        row("poles at the origin (gust → wing load)", str(PAPER["poles_origin"]),
            num(h.get("poles_origin")), DASH,
            "LinearModel.pole_counts(): |λ| ≤ 1e-8 max|λ|", ()),
        row("right-half-plane poles / stability", "some: unstable, diverging step",
            f"{num(h.get('poles_rhp'))}: " + ("unstable" if unstable else
                                              "not unstable (marginally stable)"
                                              if unstable is not None else DASH),
            "same" if unstable is True else "differs",
            f"max Re(λ) = {num(h.get('max_pole_real'), 2)}; step response ends at "
            f"{num(h.get('step_final'))} N (max {num(h.get('step_max_abs'))} N)", ()),
        row("top wing angular velocity (rad/s)",
            f"about {num(PAPER['wing_top_angular_velocity_rad_s'])}",
            num(h.get("wing_omega_max_rad_s")),
            _diff(h.get("wing_omega_max_rad_s"), PAPER["wing_top_angular_velocity_rad_s"],
                  "rad/s"), "max |wing_r.omega| in the gust-free run", ("free",)),
        row("flapping frequency (Hz)", "not stated", num(h.get("flapping_frequency_hz")), DASH,
            f"mean crank speed {num(h.get('crank_speed_mean_rad_s'))} rad/s over the second "
            f"half of the gust-free run, / 2π (amplitude {num(h.get('flapping_amplitude_rad'))} "
            f"rad)", ("free",)),
    ]
    return rows


def _max_theta_change(res: PaperResults) -> float | None:
    side = res.setup.gust_side
    t0, a = res.runs["free"].series(f"mech_{side}.theta")
    t1, b = res.runs["gust_gms"].series(f"mech_{side}.theta")
    n = min(a.size, b.size)
    if n == 0 or not np.allclose(t0[:n], t1[:n]):
        return None
    return float(np.max(np.abs(a[:n] - b[:n])))


def captions(res: PaperResults, h: Mapping[str, Any]) -> dict[str, str]:
    """The caption of each figure: what it shows, and how it compares with the paper."""
    s = res.setup
    g = s.gust(res.params)
    p = res.params
    gust = (f"a 1-cosine gust of {s.gust_amplitude:g} m/s (length {s.gust_length_m:g} m flown "
            f"at {g.airspeed:g} m/s: {g.duration:.3g} s from t = {s.gust_t_start:g} s) on the "
            f"right wing (its 0-junction and every right-wing feather)")
    peaks = h.get("current_peaks_A") or []
    ratio = h.get("current_ratio") or []
    d = _max_theta_change(res)
    c = res.linear.counts
    out = {
        "fig12": (
            f"**Voice-coil currents of feathers {', '.join(map(str, s.fig12_feathers))}** of "
            f"the right wing, each feather's own gust input driven by a 1-cosine gust of "
            f"{', '.join(f'{a:g}' for a in s.fig12_amplitudes)} m/s (the wing itself gets no "
            f"gust). Peaks {', '.join(num(x) for x in peaks)} A, in the ratio "
            f"{' : '.join(num(r, 4) for r in ratio)} (max deviation "
            f"{pct(h.get('current_proportionality_error_pct'))} %). The paper reports peaks "
            f"'directly proportional to the gust force': reproduced, and exact here because "
            f"the feather's equations are linear in the gust. The paper's absolute current "
            f"values are not legible in our copy of the text, so only the proportion is "
            f"compared."),
        "fig13": (
            f"**Flapping angle** of the right wing (`mech_r.theta`), gust-free and under "
            f"{gust}, with the GMS. The flapping frequency is not an input: it comes out of the "
            f"motor (7.2 V), the gear and the slider-crank. Mean crank speed "
            f"{num(h.get('crank_speed_mean_rad_s'))} rad/s over the second half of the "
            f"gust-free run: {num(h.get('flapping_frequency_hz'))} Hz; amplitude "
            f"{num(h.get('flapping_amplitude_rad'))} rad (set by the assumed crank radius and "
            f"arm); top wing angular velocity {num(h.get('wing_omega_max_rad_s'))} rad/s "
            f"against the paper's 'about {PAPER['wing_top_angular_velocity_rad_s']:g} rad/s'. "
            f"The rate is set by Table 2's motor: its damping ({p['motor.damping']:g} N m s/rad) "
            f"dwarfs the electrical damping k^{{2}}/R = "
            f"{num(h.get('motor_electrical_damping_Nms'))} N m s/rad, so even unloaded the "
            f"motor turns at only k V/(k^{{2}} + R b) = {num(h.get('motor_free_speed_rad_s'))} "
            f"rad/s, the crank at {num(h.get('crank_free_speed_rad_s'))} rad/s through the "
            f"gear. " + (f"The gust changes the angle by at most {num(d)} rad."
                         if d is not None else "")),
        "fig14": (
            f"**z displacement** (world z, up) under {gust}, without the GMS (no feathers) "
            f"and with it ({s.feathers_per_wing} feathers per wing). Peak |z|: "
            f"{num(h.get('z_no_gms_m'))} m without and {num(h.get('z_gms_m'))} m with the GMS "
            f"({num(h.get('mitigation_pct'))} % mitigation) against the paper's "
            f"{PAPER['z_no_gms_m']:g} m and {PAPER['z_gms_m']:g} m "
            f"({PAPER['mitigation_pct']:g} %), the dotted lines. The gust lifts the vehicle "
            f"first (largest upward z {num(h.get('z_up_no_gms_m'))} m and "
            f"{num(h.get('z_up_gms_m'))} m), but it also rolls it over (Fig. 15); the "
            f"body-axis sway velocity picked up during the fast roll "
            f"({num(h.get('sway_velocity_final_no_gms_m_s'))} m/s without the GMS at the end; "
            f"nothing damps sway in this model, as in the paper, which neglects drag) then "
            f"carries it along world z, so |z| keeps growing until the end of the run: the "
            f"peak depends on the assumed duration (see the sensitivity table)."),
        "fig15": (
            f"**Roll angle** under the same gust, without and with the GMS. Peak |roll| "
            f"{num(h.get('roll_no_gms_rad'))} rad and {num(h.get('roll_gms_rad'))} rad against "
            f"the paper's {PAPER['roll_no_gms_rad']:g} and {PAPER['roll_gms_rad']:g} rad "
            f"(dotted). The one-sided gust load on the right wing acts on the small roll "
            f"inertia of Table 2 (Jx = {p['body.Jx']:g} kg m^{{2}}) through the lever of the "
            f"aerodynamic centre; the roll settles at {num(h.get('roll_final_no_gms_rad'))} rad "
            f"and {num(h.get('roll_final_gms_rad'))} rad once the gust is over. The GMS lowers "
            f"it by {num(h.get('roll_mitigation_pct'))} %."),
        "fig16": (
            f"**Forward velocity** (body axis u), without and with the GMS. It starts at the "
            f"assumed flight speed ({p['flight.speed']:g} m/s) and ends at "
            f"{num(h.get('forward_velocity_final_no_gms_m_s'))} and "
            f"{num(h.get('forward_velocity_final_gms_m_s'))} m/s: the model has no thrust or "
            f"drag (the paper neglects both) and the vertical gust has no forward component. "
            f"The paper compares its curve with an experiment, reference [41], which is not "
            f"identified (nor is its Table 1 legible in our copy): no experimental curve is "
            f"plotted. For scale only: small ornithopters fly forward at roughly 2-5 m/s (the "
            f"H2Bird averages about 2 m/s) and SmartBird's flight speed is not published "
            f"(project reference notes, `reference.md`)."),
        "fig17": (
            f"**Pole-zero map and step response** of the linearization from "
            f"`{res.linear.input}` (the gust on the right wing's 0-junction, the paper's Sf) to "
            f"`{res.linear.output}` (the force on the wing), at the {s.linearize_at}. Order "
            f"{num(h.get('siso_order'))} (paper: 132); {c.get('origin', 0)} poles at the "
            f"origin, {c.get('rhp', 0)} in the right half plane (max Re = "
            f"{num(h.get('max_pole_real'), 2)}). The paper finds poles at the origin and in "
            f"the right half plane and a diverging step response. Our poles at the origin are "
            f"the integrators (attitude, position, crank angles) and the feathers' conserved "
            f"displacements; none is unstable and the step response settles at "
            f"{num(h.get('step_final'))} N: our feather is a bond graph of passive elements "
            f"(the only active part, the local controller, cancels less than the coil "
            f"stiffness), while the paper's printed feather equations are unstable for any "
            f"positive parameters, which suggests a sign slip in print (see [why the numbers "
            f"differ](#differences)). Left: full range (symlog real axis); middle: |s| < 200."),
        "gust": (
            f"**The gust and the load it puts on the right wing.** Top: the gust input "
            f"({gust}). Bottom: the right wing's gust load (the effort of its 0-junction), "
            f"without the GMS (peak {num(h.get('wing_load_peak_no_gms_N'))} N) and with it "
            f"(peak {num(h.get('wing_load_peak_gms_N'))} N). The feathers' vents lower the "
            f"load only once they open; their opening depends on the feather deflection, which "
            f"lags the gust."),
        "sensitivity": (
            "**Sensitivity** of the mitigation and of the peak |z| with the GMS when each "
            "assumed value moves by -50 % (blue) and +50 % (orange), one at a time; the "
            "vertical line is the base run. A cross marks a case without a number; a black "
            "edge a case with an incomplete run. The full table is below."),
    }
    return {k: R(v) for k, v in out.items()}


def differences(res: PaperResults, h: Mapping[str, Any]) -> list[str]:
    """Why our numbers differ from the paper's, one paragraph per topic."""
    n = res.setup.feathers_per_wing
    core = res.vehicles.get(str(n), {}).get("core_states")
    p = res.params
    amp, jx, af = res.setup.gust_amplitude, p["body.Jx"], p["feather.area_fraction"]
    paras = [
        f"**Model order {num(h.get('order'))} against 132.** Our core has {num(core)} states: "
        f"the body's 6 momenta (3 linear, 3 angular), 6 integrators for its attitude (roll, "
        f"pitch, yaw) and position (x, y, z), and for each side the motor current, the rotor "
        f"momentum (the crank, rod and wing inertias are rigidly tied to it and reduced onto "
        f"it, as 20-SIM does) and the crank angle; plus 8 states per feather ({n} per wing, "
        f"{2 * n} in all: {16 * n} states). The paper's 132 is 4 + 128: the same 8 per feather, "
        f"but a core of only 4 states; its text does not list them. Body position and attitude "
        f"must be integrated to plot z and roll (Figs. 14, 15), and the crank angle to get the "
        f"flapping angle (Fig. 13), so we keep them.",
        f"**B and C.** Both have the paper's 34 inputs and outputs: the 2 motor voltages (Se), "
        f"{2 * n} voice-coil current commands (MSf) and {2 * n} linkage forces (MSe); C takes "
        f"their power-conjugate outputs (motor currents, coil drive voltages, linkage "
        f"velocities). The 17 + 1 gust inputs are disturbances, not in B.",
        "**Stability.** As printed, the paper's feather equations (11)-(18) are unstable for "
        "any positive parameters (their characteristic polynomial is λ^{3} times a quintic "
        "with negative coefficients); flipping one sign makes them stable. Our feather is "
        "derived from its bond graph, which is passive: no right-half-plane pole, a step "
        "response that settles. The paper's instability is most likely that sign slip, not a "
        "property of the design.",
        f"**z and roll.** Neither the gust time profile, nor its length, nor the simulation "
        f"duration is stated in the paper; the peak |z| of a model without restoring force in "
        f"z grows with the duration, and both numbers scale with the assumed gust length and "
        f"the wing's normal-force coefficient (sensitivity table). Our roll under a one-sided "
        f"{amp:g} m/s gust is large ({num(h.get('roll_no_gms_rad'))} rad): the gust moment "
        f"acts on Table 2's Jx = {jx:g} kg m^{{2}} with nothing but the wings' own gust-load "
        f"law to resist it.",
        f"**Mitigation.** Our GMS lowers the wing load through the vents that open feathers "
        f"leave: the load is c_{{w}} (w_{{gust}} - v_{{ac}}) / (1 + Σ a s_{{i}}), so with the "
        f"assumed feather area fraction {af:g} fully open vents divide it by at most "
        f"{1 + af:g} ({100 * (1 - 1 / (1 + af)):.0f} % less load at the same relative air "
        f"speed), and less while the feathers are still opening. The paper's 32 % (and the "
        f"50 % of its earlier rigid-wing study) rest on a feather-to-load law it does not "
        f"give.",
        f"**Flapping.** Table 2's motor (gyrator ratio {p['motor.torque_constant']:g}, damping "
        f"{p['motor.damping']:g}) turns, even unloaded, at only "
        f"{num(h.get('motor_free_speed_rad_s'))} rad/s at {p['motor.voltage']:g} V, so the "
        f"crank turns at about {num(h.get('crank_free_speed_rad_s'))} rad/s (mean "
        f"{num(h.get('crank_speed_mean_rad_s'))} rad/s in the run): "
        f"{num(h.get('flapping_frequency_hz'))} Hz flapping and a top wing rate of "
        f"{num(h.get('wing_omega_max_rad_s'))} rad/s, not the paper's 12 rad/s. The printed "
        f"damping unit (N s/m) suggests the value may not be the rotational damping it is read "
        f"as.",
    ]
    return [R(x) for x in paras]


def intros(res: PaperResults) -> dict[str, list[str]]:
    """The short introduction of each section (shown muted under its heading)."""
    steps = ", ".join(f"{x:+.0%}" for x in res.setup.sensitivity_steps)
    return {
        "headline": [R('"Paper" is the paper\'s own published number (Sections 3.6 and 4); '
                       '"ours" is computed in this run. Every number is also in '
                       '[headline.json](headline.json).')],
        "figures": [R("The shaded band marks the gust. A run that stopped early is drawn up "
                      "to its last good point, ended by a cross and labelled with its status. "
                      "Each figure links its SVG and the CSV of every series it plots.")],
        "assumptions": [R("The paper does not state its simulation duration, gust time "
                          "profile, flapping frequency or amplitude, nor several vehicle "
                          "values. Each choice made here, with its reason; the sensitivity "
                          "table measures how much each matters.")],
        "sensitivity": [R(f"Each assumed value moved by {steps}, one at a time, everything "
                          f"else at its base value; cells are coloured by the change from the "
                          f"base run (blue lower, orange higher). Moving the flight speed also "
                          f"changes the gust's duration (the vehicle flies through it) and the "
                          f"wing's gust-load coefficient.")],
        "sensitivity_missing": [R("Not run (use `--only sensitivity` or no `--only`).")],
    }


def header_lines(res: PaperResults) -> tuple[str, str, list[str], list[str]]:
    """Title, heading, citation lines and the run's facts for the page header."""
    s = res.setup
    g = s.gust(res.params)
    cite = R('S. H. Abbasi, A. Mahmood, A. Khaliq, "Bioinspired Feathered Flapping Wing UAV '
             'Design for Operation in Gusty Environment", *Journal of Robotics* 2021, 8923599: '
             'Section 4, Figs. 12-17.')
    facts = [f"{s.feathers_per_wing} feathers per wing",
             f"{s.gust_amplitude:g} m/s 1-cosine gust, {s.gust_length_m:g} m at "
             f"{g.airspeed:g} m/s, from t = {s.gust_t_start:g} s",
             f"{s.duration:g} s simulated"]
    return ("featherbond: reproduction of Abbasi, Mahmood & Khaliq (2021)",
            "Feathered flapping-wing UAV in a gust: the paper, reproduced", [cite], facts)


__all__ = ["captions", "differences", "header_lines", "headline_rows", "intros"]
