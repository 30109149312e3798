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


def _kind(h: Mapping[str, Any], key: str) -> str:
    k = h.get(key)
    return {"turned": "a peak where the curve turns", "settled": "the settled value",
            "rising": "no peak: still rising at the end of the run"}.get(str(k), DASH)


def headline_rows(res: PaperResults, h: Mapping[str, Any]) -> list[HeadlineRow]:
    """The headline table: the paper's number, ours, the difference and how ours is
    computed, for each quantity the paper states (and a few it does not)."""
    s = res.setup
    st = h.get("status", {})
    cal = h.get("calibrated") or {}

    def bad(*names: str) -> list[str]:
        return [n for n in names if st.get(n, {}).get("status", 0) != 0]

    def row(q: str, paper: str, ours: str, diff: str, how: str, runs: tuple[str, ...],
            note: str = "") -> HeadlineRow:
        return HeadlineRow(R(q), R(paper), R(ours), R(diff), R(how), bad(*runs), note)

    peaks = h.get("current_peaks_A") or []
    ratio = h.get("current_ratio")
    amps = ":".join(f"{a:g}" for a in s.fig12_amplitudes)
    readings = (h.get("checks") or {}).get("wing_rate_readings", {})
    rows = [
        row("gust length (m), **calibrated**", "not stated", num(cal.get("value")), DASH,
            f"the ONE calibrated quantity: found so that the z deviation without GMS is the "
            f"paper's {num(cal.get('target'))} m ({cal.get('status') or DASH})",
            ("heave_no_gms",)),
        row("z displacement without GMS (m)", num(PAPER["z_no_gms_m"]), num(h.get("z_no_gms_m")),
            _diff(h.get("z_no_gms_m"), PAPER["z_no_gms_m"], "m"),
            "the calibration target: the centre of mass's z deviation from the undisturbed "
            f"flight under the gust over the whole span; {_kind(h, 'z_peak_kind_no_gms')}",
            ("heave_no_gms", "free_no_gms")),
        row("z displacement with GMS (m)", num(PAPER["z_gms_m"]), num(h.get("z_gms_m")),
            _diff(h.get("z_gms_m"), PAPER["z_gms_m"], "m"),
            f"prediction: the same, vents acting ({s.feathers_per_wing} feathers per wing); "
            f"{_kind(h, 'z_peak_kind_gms')}", ("heave_gms", "free_gms")),
        row("gust mitigation (%)", num(PAPER["mitigation_pct"]), num(h.get("mitigation_pct")),
            _diff(h.get("mitigation_pct"), PAPER["mitigation_pct"], points=True),
            "prediction: 100 (1 - z_{GMS} / z_{no GMS}) of the two values above",
            ("heave_no_gms", "heave_gms"), h.get("mitigation_note") or ""),
        row("peak gust load on the right wing (N): without / with GMS", "not given",
            f"{num(h.get('wing_load_peak_no_gms_N'))} / {num(h.get('wing_load_peak_gms_N'))}",
            f"{num(h.get('load_mitigation_pct'))} % lower with GMS",
            "peak |wing_r.load| (the flat-plate normal force) in the two runs above",
            ("heave_no_gms", "heave_gms")),
        row("roll angle without GMS (rad)", num(PAPER["roll_no_gms_rad"]),
            num(h.get("roll_no_gms_rad")),
            _diff(h.get("roll_no_gms_rad"), PAPER["roll_no_gms_rad"], "rad"),
            f"prediction: the same gust, its front swept {s.gust_sweep_deg:g} deg so it reaches "
            f"the right wing first; {_kind(h, 'roll_peak_kind_no_gms')} (largest "
            f"{num(h.get('roll_largest_no_gms_rad'))} rad)", ("gust_no_gms", "free_no_gms")),
        row("roll angle with GMS (rad)", num(PAPER["roll_gms_rad"]), num(h.get("roll_gms_rad")),
            _diff(h.get("roll_gms_rad"), PAPER["roll_gms_rad"], "rad"),
            f"prediction, swept gust; {_kind(h, 'roll_peak_kind_gms')} (largest "
            f"{num(h.get('roll_largest_gms_rad'))} rad)", ("gust_gms", "free_gms")),
        row("peak gust load on the right wing, swept gust (N): without / with GMS",
            "not given", f"{num(h.get('wing_load_peak_swept_no_gms_N'))} / "
            f"{num(h.get('wing_load_peak_swept_gms_N'))}",
            f"{num(h.get('load_swept_mitigation_pct'))} % lower with GMS",
            "peak |wing_r.load| when the right wing meets the gust alone first",
            ("gust_no_gms", "gust_gms")),
        row("voice-coil current peaks, feathers " + ", ".join(map(str, s.fig12_feathers)),
            f"in proportion {':'.join(f'{a:g}' for a in PAPER['current_ratio'])}",
            " : ".join(num(p) for p in peaks) + " A",
            ("ratio " + " : ".join(num(r, 4) for r in ratio) + f" (max deviation from {amps}: "
             f"{pct(h.get('current_proportionality_error_pct'))} %)") if ratio else DASH,
            f"peak |change of the coil current from steady flapping| under {amps} m/s gusts "
            "at the feathers only; the amplifier's "
            f"{res.params['feather.amplifier_current_limit']:g} A limit caps the larger ones",
            ("fig12",)),
        row("peak voice-coil power per feather (W)", "not given",
            num(h.get("coil_power_peak_W")), "bound: 10 W",
            "max of amp.e x coil.f over every feather and gust scenario (the amplifier's "
            "7.2 V and 1 A bound it at 7.2 W)", ("gust_gms", "fig12", "heave_gms")),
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
        row("right-half-plane poles: our feather / the paper's printed (11)-(18)",
            "some: unstable, diverging step",
            f"{num(h.get('poles_rhp'))} / {num(h.get('poles_rhp_printed'))}",
            "the printed equations add "
            f"{num((h.get('poles_rhp_printed') or 0) - (h.get('poles_rhp') or 0))}",
            "the same vehicle and operating point with each feather variant; the flapping "
            "state is no equilibrium, so some core poles are in the right half plane in both "
            "(see Fig. 17)", ()),
        row("top wing angular velocity (rad/s)",
            f"about {num(PAPER['wing_top_angular_velocity_rad_s'])}",
            num(h.get("wing_omega_max_rad_s")),
            _diff(h.get("wing_omega_max_rad_s"), PAPER["wing_top_angular_velocity_rad_s"],
                  "rad/s"),
            f"max |wing_r.omega| in steady flapping, Table 2's damping on the gear output "
            f"(on the rotor: "
            f"{num((readings.get('rotor') or {}).get('wing_omega_max_rad_s'))}; intermediate "
            f"shaft: {num((readings.get('intermediate') or {}).get('wing_omega_max_rad_s'))}, "
            f"without feathers)", ("free_gms",)),
        row("flapping frequency (Hz)", "not stated", num(h.get("flapping_frequency_hz")), DASH,
            f"mean crank speed {num(h.get('crank_speed_mean_rad_s'))} rad/s / 2π (amplitude "
            f"{num(h.get('flapping_amplitude_rad'))} rad)", ("free_gms",)),
        row("Newton's first law: drift of the centre of mass's velocity", "—",
            num(h.get("momentum_drift_rel")), "bound: 1e-6",
            "force-free check (no air, no gravity, motors flapping): max |v_cm(t) - v_cm(0)| / "
            f"|v_cm(0)|; angular momentum {num(h.get('angular_momentum_drift_rel'))}", ()),
    ]
    return rows


def _max_theta_change(res: PaperResults) -> float | None:
    side = res.setup.gust_side
    t0, a = res.runs["free_gms"].series(f"mech_{side}.theta")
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
    gust = (f"a vertical 1-cosine gust of {s.gust_amplitude:g} m/s, {s.gust_length_m:.3g} m "
            f"long (calibrated), met at {g.airspeed:g} m/s: {g.duration:.3g} s from "
            f"t = {s.gust_t_start:g} s")
    peaks = h.get("current_peaks_A") or []
    ratio = h.get("current_ratio") or []
    d = _max_theta_change(res)
    c = res.linear.counts
    out = {
        "fig12": (
            f"**Voice-coil currents of feathers {', '.join(map(str, s.fig12_feathers))}** of "
            f"the right wing, each feather's own station meeting a gust of "
            f"{', '.join(f'{a:g}' for a in s.fig12_amplitudes)} m/s (the wing itself gets no "
            f"gust), drawn as the change from steady flapping (which excites the feathers "
            f"too). Peaks {', '.join(num(x) for x in peaks)} A, in the ratio "
            f"{' : '.join(num(r, 4) for r in ratio)} (max deviation "
            f"{pct(h.get('current_proportionality_error_pct'))} %). The paper reports peaks "
            f"'directly proportional to the gust force'; ours are not, for two physical "
            f"reasons: the air load on the flap is the flat plate's, quadratic at these "
            f"incidences, and the amplifier's current limit "
            f"({p['feather.amplifier_current_limit']:g} A) caps the larger gusts."),
        "fig13": (
            f"**Flapping angle** of the right wing (`mech_r.theta`), undisturbed and under "
            f"{gust} (swept front), with the GMS. The flapping is not an input: it comes out "
            f"of the motors (7.2 V), the gear and the slider-crank, started from rest and run "
            f"to steady flapping ({s.warm_up_s:g} s) before every scenario. Mean crank speed "
            f"{num(h.get('crank_speed_mean_rad_s'))} rad/s: "
            f"{num(h.get('flapping_frequency_hz'))} Hz; amplitude "
            f"{num(h.get('flapping_amplitude_rad'))} rad (set by the assumed crank radius and "
            f"arm); top wing angular velocity {num(h.get('wing_omega_max_rad_s'))} rad/s "
            f"against the paper's 'about {PAPER['wing_top_angular_velocity_rad_s']:g} rad/s', "
            f"with Table 2's damping read as acting on the gear's output shaft (the reading "
            f"table is in [why the numbers differ](#differences)). "
            + (f"The gust changes the angle by at most {num(d)} rad." if d is not None else "")),
        "fig14": (
            f"**z displacement**: the deviation of the vehicle's centre of mass from its "
            f"undisturbed flight under {gust}, over the whole span (pure heave), vents shut "
            f"and vents acting. {num(h.get('z_no_gms_m'))} m without (the calibration target, "
            f"the paper's {PAPER['z_no_gms_m']:g} m) and {num(h.get('z_gms_m'))} m with the "
            f"GMS ({num(h.get('mitigation_pct'))} % mitigation against the paper's "
            f"{PAPER['mitigation_pct']:g} %; paper's values dotted). The gust lifts the "
            f"vehicle; the wings' own normal force damps the climb, so z settles."),
        "fig15": (
            f"**Roll angle** under the same gust with its front swept {s.gust_sweep_deg:g} "
            f"deg, so that the right wing meets it before the left one: "
            f"{num(h.get('roll_no_gms_rad'))} rad without and {num(h.get('roll_gms_rad'))} rad "
            f"with the GMS (largest {num(h.get('roll_largest_no_gms_rad'))} and "
            f"{num(h.get('roll_largest_gms_rad'))} rad) against the paper's "
            f"{PAPER['roll_no_gms_rad']:g} and {PAPER['roll_gms_rad']:g} rad (dotted). The "
            f"right wing's gust load, alone for a fraction of a second, acts on a roll inertia "
            f"dominated by the wings (about {num(_roll_inertia(res))} kg m^{{2}}) through its "
            f"aerodynamic centre's lever; nothing restores roll, the wings' normal force only "
            f"damps it."),
        "fig16": (
            f"**Forward velocity** (body axis u) under the swept gust, without and with the "
            f"GMS. It starts at the assumed flight speed ({p['flight.speed']:g} m/s); the "
            f"model has no thrust or drag (the paper neglects both), so what changes it is "
            f"the roll and the flapping, not the gust. The paper compares its curve with an "
            f"experiment, reference [41], which is not identified (nor is its Table 1 legible "
            f"in our copy): no experimental curve is plotted."),
        "fig17": (
            f"**Pole-zero map and step response** of the linearization from "
            f"`{res.linear.input}` (the world vertical wind at the right wing's aerodynamic "
            f"centre, the paper's Sf) to `{res.linear.output}` (the force on the wing), at the "
            f"{s.linearize_at}. Order {num(h.get('siso_order'))} (paper: 132); "
            f"{c.get('origin', 0)} poles at the origin, {c.get('rhp', 0)} in the right half "
            f"plane (max Re = {num(h.get('max_pole_real'), 2)}). A flapping vehicle is a "
            f"periodic orbit, not an equilibrium: linearizing at one instant gives poles of "
            f"the orbit's phase and of the unrestored roll, not a stability statement (that "
            f"is Floquet's, for the flight issue). With the paper's printed feather equations "
            f"(11)-(18) the same model has {num(h.get('poles_rhp_printed'))} right-half-plane "
            f"poles: two per feather, the unstable pair near +0.0095 ± 0.73j that the printed "
            f"signs produce. Left: full range (symlog real axis); middle: |s| < 200."),
        "gust": (
            f"**The gust and the load it puts on the right wing.** Top: the world vertical "
            f"wind at the right wing's aerodynamic centre ({gust}, swept front). Bottom: the "
            f"right wing's flat-plate load, without the GMS (peak "
            f"{num(h.get('wing_load_peak_swept_no_gms_N'))} N) and with it (peak "
            f"{num(h.get('wing_load_peak_swept_gms_N'))} N). The feathers' vents lower the "
            f"load only once they open; their opening depends on the flap deflection, which "
            f"lags the gust."),
        "sensitivity": (
            "**Sensitivity** of the mitigation and of the z deviation with the GMS when each "
            "assumed value moves by -50 % (blue) and +50 % (orange), one at a time, the gust "
            "length held at its calibrated value; the vertical line is the base run. A cross "
            "marks a case without a number; a black edge a case with an incomplete run. The "
            "full table is below."),
    }
    return {k: R(v) for k, v in out.items()}


def _roll_inertia(res: PaperResults) -> float | None:
    """The vehicle's roll inertia at level wings: torso, wings about their centres of mass
    and their masses at their lever arms (the rods' and rotors' are small)."""
    p = res.params
    n = res.setup.feathers_per_wing
    m_w = p["wing.mass"] + p["feather.skeleton_mass"] + n * (
        p["feather.flap_mass"] + p["feather.pzt_mass"] + p["feather.coil_moving_mass"])
    d = p["body.root_offset"] + (p["wing.span"] / 2 - p["body.root_offset"]) / 2
    j_w = p["wing.inertia"] * m_w / p["wing.mass"]
    return p["body.Jx"] + 2 * (j_w + m_w * d * d)


def differences(res: PaperResults, h: Mapping[str, Any]) -> list[str]:
    """Why our numbers differ from the paper's, one paragraph per topic."""
    n = res.setup.feathers_per_wing
    core = res.vehicles.get(str(n), {}).get("core_states")
    p = res.params
    readings = (h.get("checks") or {}).get("wing_rate_readings", {})

    def rd(k: str, q: str) -> str:
        return num((readings.get(k) or {}).get(q))

    cal = h.get("calibrated") or {}
    paras = [
        f"**A consistent multibody vehicle.** Every mass of Table 2 moves in all six degrees "
        f"of freedom: the torso with its two motors, each wing with the GMS skeleton and its "
        f"feathers, the rods, the cranks and the rotors, each a body of its own tied to the "
        f"torso by its kinematics; the engine reduces them into the vehicle's mass matrix. "
        f"Newton's first law holds to {num(h.get('momentum_drift_rel'))} (centre of mass) and "
        f"{num(h.get('angular_momentum_drift_rel'))} (angular momentum) over the force-free "
        f"check. The gust is a world-frame field, met by each wing and feather where it is; "
        f"the load is the flat plate's normal force from the air's velocity relative to the "
        f"wing, along its normal. Gravity is balanced by the mean lift (the paper's "
        f"assumption, a named option: with world gravity the vehicle falls, as it has no "
        f"lift model here).",
        f"**One calibrated number.** The paper gives no gust profile. Its length is calibrated "
        f"(only it): {num(cal.get('value'))} m makes the z deviation without GMS "
        f"{num(h.get('z_no_gms_m'))} m, the paper's {PAPER['z_no_gms_m']:g} m. Everything else "
        f"here is a prediction.",
        f"**Mitigation.** Ours is {num(h.get('mitigation_pct'))} % in z (paper: "
        f"{PAPER['mitigation_pct']:g} %) and {num(h.get('load_mitigation_pct'))} % in the "
        f"peak wing load. Open feathers remove their share of the wing's area (at most "
        f"{100 * p['feather.area_fraction']:g} %, all fully open), and only while they are "
        f"open: the vents lower the load's peak more than its impulse, and the impulse is "
        f"what displaces the vehicle. The paper's 32 % rests on a feather-to-load law it does "
        f"not give.",
        f"**Roll.** Ours is {num(h.get('roll_no_gms_rad'))} rad (paper "
        f"{PAPER['roll_no_gms_rad']:g}). A gust that meets both wings at once cannot roll a "
        f"symmetric vehicle; we sweep its front {res.setup.gust_sweep_deg:g} deg so the right "
        f"wing meets it first. A {res.setup.gust_amplitude:g} m/s vertical gust at "
        f"{p['flight.speed']:g} m/s flight speed is an incidence of about "
        f"{np.degrees(np.arctan2(res.setup.gust_amplitude, p['flight.speed'])):.0f} deg: "
        f"tens of newtons on one wing for a fraction of a second, against a roll inertia of "
        f"about {num(_roll_inertia(res))} kg m^{{2}} and no restoring moment. The paper's "
        f"0.31 rad needs a much weaker one-sided load than any flat-plate law gives at this "
        f"incidence.",
        f"**Flapping: where Table 2's damping acts.** Steady flapping, top wing rate (rad/s) "
        f"and frequency (Hz) without feathers: on the rotor {rd('rotor', 'wing_omega_max_rad_s')}"
        f" ({rd('rotor', 'flapping_frequency_hz')} Hz), on the gear's intermediate shaft "
        f"{rd('intermediate', 'wing_omega_max_rad_s')} ("
        f"{rd('intermediate', 'flapping_frequency_hz')} Hz), on its output shaft "
        f"{rd('gear_output', 'wing_omega_max_rad_s')} ("
        f"{rd('gear_output', 'flapping_frequency_hz')} Hz). Only the last is near the paper's "
        f"12 rad/s: we read the damping as acting on the gear's output (the crank), in "
        f"N m s/rad (Table 2 prints N s/m). With {n} feathers per wing the wings are heavier "
        f"and the vehicle flaps at {num(h.get('flapping_frequency_hz'))} Hz, top rate "
        f"{num(h.get('wing_omega_max_rad_s'))} rad/s.",
        "**Two motors, one crankshaft.** The paper has two motors and two slider-cranks. "
        "Driven independently, the two sides of the free vehicle lose their phase: a "
        "1e-6 rad/s roll kick grows into a left-right phase difference of a radian within a "
        "second (the option `synchronized=False` shows it). We let both motors drive one "
        "crankshaft (SmartBird has a single crank): the wings flap in phase.",
        f"**The actuator.** Table 2's voice-coil inductance (0.89 H) is read as 0.89 mH, a "
        f"moving-coil actuator's; Bl, the coil's resistance and moving mass and the "
        f"amplifier's limits are those of a miniature voice-coil class (vehicle file). The "
        f"PZT is the sensor: the local controller reads its voltage. The peak coil power is "
        f"{num(h.get('coil_power_peak_W'))} W per feather.",
        f"**Model order {num(h.get('order'))} against 132.** Our core has {num(core)} states "
        f"(the torso's 6 momenta, 6 attitude and position integrators, the two armature "
        f"currents, one rotor momentum, the two crank angles) plus exactly 8 per feather "
        f"({16 * n} in all); the paper's 132 is 4 + 128. B and C have the paper's 34 inputs "
        f"and outputs; the 2 + {2 * n} gust inputs are disturbances, not in B.",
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
                          "table measures how much each matters. Only the gust length is "
                          "calibrated (against one paper number).")],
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
             f"{s.gust_amplitude:g} m/s 1-cosine gust, {s.gust_length_m:.3g} m (calibrated) at "
             f"{g.airspeed:g} m/s, from t = {s.gust_t_start:g} s",
             f"{s.duration:g} s simulated from steady flapping"]
    return ("featherbond: reproduction of Abbasi, Mahmood & Khaliq (2021)",
            "Feathered flapping-wing UAV in a gust: the paper, reproduced", [cite], facts)


__all__ = ["captions", "differences", "header_lines", "headline_rows", "intros"]
