"""The reproduction's ``index.html``: one self-contained page (inline CSS, images by
relative path) with the headline table first, then the figures with their captions, the
assumptions and their reasons, the sensitivity table, model sizes, solver statuses and
timings.

Plain string templates (no template engine). Every number on the page comes from the
:class:`~featherbond.studies.paper.PaperResults` of the same run; the paper's numbers come
from :data:`~featherbond.studies.paper.PAPER` and are labelled as the paper's.
"""

from __future__ import annotations

import datetime as _dt
import html
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..studies.paper import METRICS, PAPER, PaperResults, base_metrics


@dataclass
class FigureOutput:
    """The files written for one figure."""

    id: str
    title: str
    png: str
    svg: str
    csv: list[str] = field(default_factory=list)
    incomplete: list[str] = field(default_factory=list)


def esc(x: Any) -> str:
    return html.escape(str(x), quote=True)


def num(v: Any, digits: int = 3) -> str:
    """A number with ``digits`` significant digits, or an em dash for missing values."""
    if v is None:
        return "&mdash;"
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    try:
        fv = float(v)
    except (TypeError, ValueError):
        return esc(v)
    if not math.isfinite(fv):
        return "&mdash;"
    if fv != 0 and (abs(fv) >= 1e5 or abs(fv) < 1e-3):
        return f"{fv:.{digits}g}".replace("e", "&thinsp;e")
    return f"{fv:.{digits}g}" if abs(fv) < 10 ** digits else f"{fv:.0f}"


def pct(v: Any) -> str:
    """A small percentage (a deviation): two decimals, or below 0.01."""
    if v is None or not math.isfinite(float(v)):
        return "&mdash;"
    return "&lt; 0.01" if abs(float(v)) < 0.01 else f"{float(v):.2f}"


def _diff(ours: Any, paper: Any, unit: str = "", points: bool = False) -> str:
    if ours is None or paper is None:
        return "&mdash;"
    d = float(ours) - float(paper)
    if points:
        return f"{d:+.3g} points"
    rel = f" ({100 * d / float(paper):+.0f} %)" if float(paper) else ""
    return f"{d:+.3g} {unit}{rel}".replace("  ", " ")


# ------------------------------------------------------------------------------------------
CSS = """
:root { --ink:#1d2330; --muted:#5d6675; --line:#dde2ea; --bg:#f6f7fa; --card:#fff;
        --blue:#1f5fa8; --red:#c0392b; --ok:#1e7b4a; --warn:#a15c00; --bad:#b00020; }
* { box-sizing: border-box; }
body { margin:0; font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
       color: var(--ink); background: var(--bg); }
header { background: linear-gradient(120deg, #16324f, #1f5fa8); color: #fff;
         padding: 28px 32px 22px; }
header h1 { margin: 0 0 4px; font-size: 24px; font-weight: 650; }
header p { margin: 2px 0; color: #dfe8f5; font-size: 14px; }
header code { color: #fff; }
main { max-width: 1240px; margin: 0 auto; padding: 16px 24px 48px; }
nav { position: sticky; top: 0; z-index: 3; background: rgba(246,247,250,.95);
      border-bottom: 1px solid var(--line); padding: 8px 24px; font-size: 13px; }
nav a { margin-right: 14px; color: var(--blue); text-decoration: none; }
section { margin-top: 28px; }
h2 { font-size: 19px; margin: 0 0 10px; padding-bottom: 4px; border-bottom: 2px solid var(--line); }
h3 { font-size: 15px; margin: 18px 0 6px; }
table { border-collapse: collapse; width: 100%; background: var(--card); font-size: 13.5px;
        box-shadow: 0 1px 2px rgba(0,0,0,.05); }
th, td { border-bottom: 1px solid var(--line); padding: 6px 9px; text-align: left;
         vertical-align: top; }
th { background: #eef1f6; font-weight: 600; font-size: 12.5px; color: #333; }
td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.paper { color: #444; }
td.ours { font-weight: 600; }
td.how, td.src { color: var(--muted); font-size: 12.5px; }
table.headline td.q { min-width: 230px; font-weight: 500; }
table.headline td.how { min-width: 300px; }
table.headline td.n { white-space: normal; }
table.assume td.k { white-space: nowrap; width: 1%; }
table.assume td.v { max-width: 320px; overflow-wrap: anywhere; font-size: 12.5px; }
.badge { display:inline-block; padding: 1px 8px; border-radius: 10px; font-size: 12px;
         font-weight: 600; color:#fff; }
.b-ok { background: var(--ok); } .b-warn { background: var(--warn); }
.b-bad { background: var(--bad); }
.note { border-left: 4px solid var(--bad); background: #fdecee; padding: 8px 12px;
        margin: 10px 0; font-size: 13.5px; }
.info { border-left: 4px solid var(--blue); background: #eaf1fb; padding: 8px 12px;
        margin: 10px 0; font-size: 13.5px; }
.figs { display: grid; grid-template-columns: repeat(auto-fill, minmax(540px, 1fr)); gap: 18px; }
figure { margin: 0; background: var(--card); border: 1px solid var(--line); border-radius: 8px;
         padding: 12px; }
figure.wide { grid-column: 1 / -1; }
figure img { width: 100%; height: auto; display: block; }
figcaption { font-size: 13.5px; color: #333; margin-top: 8px; }
figcaption b { color: var(--ink); }
.links { font-size: 12px; margin-top: 6px; }
.links a { color: var(--blue); margin-right: 10px; }
.kv { display: grid; grid-template-columns: max-content 1fr; gap: 2px 14px; font-size: 14px; }
.muted { color: var(--muted); }
footer { margin-top: 36px; font-size: 12px; color: var(--muted); }
code { font-size: 12.5px; background: #eef1f6; padding: 0 3px; border-radius: 3px; }
header code { background: rgba(255,255,255,.15); }
"""

#: Writes into the page whether every image decoded (read by the headless-browser test and
#: shown in the footer).
IMG_CHECK_JS = """
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var el = document.getElementById('img-check');
  el.setAttribute('data-total', String(imgs.length));
  el.setAttribute('data-failed', String(bad.length));
  el.setAttribute('data-ok', bad.length === 0 ? 'true' : 'false');
  el.textContent = bad.length === 0
    ? 'all ' + imgs.length + ' figures loaded'
    : bad.length + ' of ' + imgs.length + ' figures failed to load: ' +
      bad.map(function (i) { return i.getAttribute('src'); }).join(', ');
});
"""


# ------------------------------------------------------------------------------------------
def _status_badge(status: int | None, text: str) -> str:
    cls = "b-ok" if status == 0 else ("b-warn" if status == 1 else "b-bad")
    return f'<span class="badge {cls}">{esc(text)}</span>'


def _headline_rows(res: PaperResults, h: Mapping[str, Any]) -> list[tuple[str, ...]]:
    s = res.setup
    dur = f"0-{s.duration:g} s"
    st = h.get("status", {})

    def flag(*names: str) -> str:
        bad = [n for n in names if st.get(n, {}).get("status", 0) != 0]
        return ("" if not bad else
                f' <span class="badge b-bad" title="from an incomplete run">'
                f'incomplete: {esc(", ".join(bad))}</span>')

    rows: list[tuple[str, ...]] = []
    rows.append(("z displacement without GMS (m)", num(PAPER["z_no_gms_m"]),
                 num(h.get("z_no_gms_m")) + flag("gust_no_gms"),
                 _diff(h.get("z_no_gms_m"), PAPER["z_no_gms_m"], "m"),
                 f"peak |body.z| over {dur} (z up; our peak is "
                 f"{'downward' if (h.get('z_final_no_gms_m') or 0) < 0 else 'upward'}, "
                 f"largest upward z {num(h.get('z_up_no_gms_m'))} m)"))
    rows.append(("z displacement with GMS (m)", num(PAPER["z_gms_m"]),
                 num(h.get("z_gms_m")) + flag("gust_gms"),
                 _diff(h.get("z_gms_m"), PAPER["z_gms_m"], "m"),
                 f"peak |body.z| over {dur}, {s.feathers_per_wing} feathers per wing "
                 f"(largest upward z {num(h.get('z_up_gms_m'))} m)"))
    rows.append(("gust mitigation (%)", num(PAPER["mitigation_pct"]),
                 num(h.get("mitigation_pct")) + flag("gust_no_gms", "gust_gms")
                 + (f'<br><span class="muted">{esc(h["mitigation_note"])}</span>'
                    if h.get("mitigation_note") else ""),
                 _diff(h.get("mitigation_pct"), PAPER["mitigation_pct"], points=True),
                 "100 (1 - z<sub>GMS</sub> / z<sub>no GMS</sub>) of the two peaks above"))
    rows.append(("peak gust load on the right wing (N): without / with GMS", "not given",
                 f"{num(h.get('wing_load_peak_no_gms_N'))} / {num(h.get('wing_load_peak_gms_N'))}"
                 + flag("gust_no_gms", "gust_gms"),
                 f"{num(h.get('load_mitigation_pct'))} % lower with GMS",
                 "peak |wing_r.load| (the wing's 0-junction effort) in the two runs above"))
    rows.append(("z displacement, gust on both wings (pure heave): without / with GMS (m)",
                 "not given",
                 f"{num(h.get('z_heave_no_gms_m'))} / {num(h.get('z_heave_gms_m'))}"
                 + flag("heave_no_gms", "heave_gms"),
                 f"{num(h.get('heave_mitigation_pct'))} % mitigation",
                 "peak |body.z| with the same gust on both wings: no roll, so no tumbling "
                 "blurs the comparison"))
    rows.append(("roll angle without GMS (rad)", num(PAPER["roll_no_gms_rad"]),
                 num(h.get("roll_no_gms_rad")) + flag("gust_no_gms"),
                 _diff(h.get("roll_no_gms_rad"), PAPER["roll_no_gms_rad"], "rad"),
                 f"peak |body.roll| over {dur}"))
    rows.append(("roll angle with GMS (rad)", num(PAPER["roll_gms_rad"]),
                 num(h.get("roll_gms_rad")) + flag("gust_gms"),
                 _diff(h.get("roll_gms_rad"), PAPER["roll_gms_rad"], "rad"),
                 f"peak |body.roll| over {dur}"))
    peaks = h.get("current_peaks_A") or []
    ratio = h.get("current_ratio")
    amps = ":".join(f"{a:g}" for a in s.fig12_amplitudes)
    rows.append(("voice-coil current peaks, feathers "
                 + ", ".join(str(i) for i in s.fig12_feathers),
                 f"in proportion {':'.join(f'{a:g}' for a in PAPER['current_ratio'])}",
                 " : ".join(num(p) for p in peaks) + " A" + flag("fig12"),
                 ("ratio " + " : ".join(num(r, 4) for r in ratio) +
                  f" (max deviation from {amps}: "
                  f"{pct(h.get('current_proportionality_error_pct'))} %)") if ratio
                 else "&mdash;",
                 f"peak |coil current| under {amps} m/s gusts on the feathers only"))
    a_shape = h.get("A_shape")
    rows.append(("model order", num(PAPER["order"]), num(h.get("order")) + flag("linearization"),
                 _diff(h.get("order"), PAPER["order"]),
                 "states of the linearized model (see <a href='#sizes'>model sizes</a>)"))
    for mat in ("A", "B", "C"):
        ours = h.get(f"{mat}_shape")
        rows.append((f"{mat} matrix", "&times;".join(str(x) for x in PAPER[f"{mat}_shape"]),
                     "&times;".join(str(x) for x in ours) if ours else "&mdash;",
                     "same" if ours == PAPER[f"{mat}_shape"] else "differs",
                     "controllable inputs (2 motors, N i_cmd and N F_link per wing) to their "
                     "conjugate outputs" if mat != "A" else
                     f"linearized at the {esc(s.linearize_at)}"))
    del a_shape
    unstable = h.get("unstable")
    rows.append(("poles at the origin (gust &rarr; wing load)", esc(PAPER["poles_origin"]),
                 num(h.get("poles_origin")), "&mdash;",
                 "LinearModel.pole_counts(): |&lambda;| &le; 1e-8 max|&lambda;|"))
    rows.append(("right-half-plane poles / stability", "some: unstable, diverging step",
                 f"{num(h.get('poles_rhp'))}: "
                 + ("unstable" if unstable else "not unstable (marginally stable)"
                    if unstable is not None else "&mdash;"),
                 "same" if unstable is True else "differs",
                 f"max Re(&lambda;) = {num(h.get('max_pole_real'), 2)}; step response ends at "
                 f"{num(h.get('step_final'))} N (max {num(h.get('step_max_abs'))} N)"))
    rows.append(("top wing angular velocity (rad/s)",
                 f"about {num(PAPER['wing_top_angular_velocity_rad_s'])}",
                 num(h.get("wing_omega_max_rad_s")) + flag("free"),
                 _diff(h.get("wing_omega_max_rad_s"),
                       PAPER["wing_top_angular_velocity_rad_s"], "rad/s"),
                 "max |wing_r.omega| in the gust-free run"))
    rows.append(("flapping frequency (Hz)", "not stated",
                 num(h.get("flapping_frequency_hz")) + flag("free"), "&mdash;",
                 f"mean crank speed {num(h.get('crank_speed_mean_rad_s'))} rad/s over the "
                 f"second half of the gust-free run, / 2&pi; (amplitude "
                 f"{num(h.get('flapping_amplitude_rad'))} rad)"))
    return rows


def _table(head: Sequence[str], rows: Sequence[Sequence[str]],
           classes: Sequence[str] | None = None, table_class: str = "") -> str:
    th = "".join(f"<th>{c}</th>" for c in head)
    body = []
    for r in rows:
        cells = []
        for i, c in enumerate(r):
            cls = f' class="{classes[i]}"' if classes and classes[i] else ""
            cells.append(f"<td{cls}>{c}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    tc = f' class="{table_class}"' if table_class else ""
    return f"<table{tc}><thead><tr>{th}</tr></thead><tbody>{''.join(body)}</tbody></table>"


# ------------------------------------------------------------------------------------------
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
    gust = (f"a 1-cosine gust of {s.gust_amplitude:g} m/s (length {s.gust_length_m:g} m flown "
            f"at {g.airspeed:g} m/s: {g.duration:.3g} s from t = {s.gust_t_start:g} s) on the "
            f"right wing (its 0-junction and every right-wing feather)")
    peaks = h.get("current_peaks_A") or []
    ratio = h.get("current_ratio") or []
    out: dict[str, str] = {}
    out["fig12"] = (
        f"<b>Voice-coil currents of feathers {', '.join(map(str, s.fig12_feathers))}</b> of the "
        f"right wing, each feather's own gust input driven by a 1-cosine gust of "
        f"{', '.join(f'{a:g}' for a in s.fig12_amplitudes)} m/s (the wing itself gets no gust). "
        f"Peaks {', '.join(num(p) for p in peaks)} A, in the ratio "
        f"{' : '.join(num(r, 4) for r in ratio)} (max deviation "
        f"{pct(h.get('current_proportionality_error_pct'))} %). The paper reports peaks "
        f"'directly proportional to the gust force': reproduced, and exact here because the "
        f"feather's equations are linear in the gust. The paper's absolute current values are "
        f"not legible in our copy of the text, so only the proportion is compared.")
    d = _max_theta_change(res)
    out["fig13"] = (
        f"<b>Flapping angle</b> of the right wing (<code>mech_r.theta</code>), gust-free and "
        f"under {gust}, with the GMS. The flapping frequency is not an input: it comes out of "
        f"the motor (7.2 V), the gear and the slider-crank. Mean crank speed "
        f"{num(h.get('crank_speed_mean_rad_s'))} rad/s over the second half of the gust-free "
        f"run: {num(h.get('flapping_frequency_hz'))} Hz; amplitude "
        f"{num(h.get('flapping_amplitude_rad'))} rad (set by the assumed crank radius and arm); "
        f"top wing angular velocity {num(h.get('wing_omega_max_rad_s'))} rad/s against the "
        f"paper's 'about {PAPER['wing_top_angular_velocity_rad_s']:g} rad/s'. The rate is set "
        f"by Table 2's motor: its damping ({res.params['motor.damping']:g} N m s/rad) dwarfs "
        f"the electrical damping k&sup2;/R = {num(h.get('motor_electrical_damping_Nms'))} "
        f"N m s/rad, so even unloaded the motor turns at only k V/(k&sup2; + R b) = "
        f"{num(h.get('motor_free_speed_rad_s'))} rad/s, the crank at "
        f"{num(h.get('crank_free_speed_rad_s'))} rad/s through the gear. "
        + (f"The gust changes the angle by at most {num(d)} rad." if d is not None else ""))
    out["fig14"] = (
        f"<b>z displacement</b> (world z, up) under {gust}, without the GMS (no feathers) and "
        f"with it ({s.feathers_per_wing} feathers per wing). Peak |z|: "
        f"{num(h.get('z_no_gms_m'))} m without and {num(h.get('z_gms_m'))} m with the GMS "
        f"({num(h.get('mitigation_pct'))} % mitigation) against the paper's "
        f"{PAPER['z_no_gms_m']:g} m and {PAPER['z_gms_m']:g} m ({PAPER['mitigation_pct']:g} %), "
        f"the dotted lines. The gust lifts the vehicle first (largest upward z "
        f"{num(h.get('z_up_no_gms_m'))} m and {num(h.get('z_up_gms_m'))} m), but it also rolls "
        f"it over (Fig. 15); the body-axis sway velocity picked up during the fast roll "
        f"({num(h.get('sway_velocity_final_no_gms_m_s'))} m/s without the GMS at the end; "
        f"nothing damps sway in this model, as in the paper, which neglects drag) then carries "
        f"it along world z, so |z| keeps growing until the end of the run: the peak depends on "
        f"the assumed duration (see the sensitivity table).")
    out["fig15"] = (
        f"<b>Roll angle</b> under the same gust, without and with the GMS. Peak |roll| "
        f"{num(h.get('roll_no_gms_rad'))} rad and {num(h.get('roll_gms_rad'))} rad against the "
        f"paper's {PAPER['roll_no_gms_rad']:g} and {PAPER['roll_gms_rad']:g} rad (dotted). The "
        f"one-sided gust load on the right wing acts on the small roll inertia of Table 2 "
        f"(Jx = {res.params['body.Jx']:g} kg m&sup2;) through the lever of the aerodynamic "
        f"centre; the roll settles at {num(h.get('roll_final_no_gms_rad'))} rad and "
        f"{num(h.get('roll_final_gms_rad'))} rad once the gust is over. The GMS lowers it by "
        f"{num(h.get('roll_mitigation_pct'))} %.")
    out["fig16"] = (
        f"<b>Forward velocity</b> (body axis u), without and with the GMS. It starts at the "
        f"assumed flight speed ({res.params['flight.speed']:g} m/s) and ends at "
        f"{num(h.get('forward_velocity_final_no_gms_m_s'))} and "
        f"{num(h.get('forward_velocity_final_gms_m_s'))} m/s: the model has no thrust or drag "
        f"(the paper neglects both) and the vertical gust has no forward component. The "
        f"paper compares its curve with an experiment, reference [41], which is not identified "
        f"(nor is its Table 1 legible in our copy): no experimental curve is plotted. For scale "
        f"only: small ornithopters fly forward at roughly 2-5 m/s (the H2Bird averages about "
        f"2 m/s) and SmartBird's flight speed is not published (project reference notes, "
        f"<code>reference.md</code>).")
    c = res.linear.counts
    out["fig17"] = (
        f"<b>Pole-zero map and step response</b> of the linearization from "
        f"<code>{esc(res.linear.input)}</code> (the gust on the right wing's 0-junction, the "
        f"paper's Sf) to <code>{esc(res.linear.output)}</code> (the force on the wing), at the "
        f"{esc(s.linearize_at)}. Order {num(h.get('siso_order'))} (paper: 132); "
        f"{c.get('origin', 0)} poles at the origin, {c.get('rhp', 0)} in the right half plane "
        f"(max Re = {num(h.get('max_pole_real'), 2)}). The paper finds poles at the origin and "
        f"in the right half plane and a diverging step response. Our poles at the origin are "
        f"the integrators (attitude, position, crank angles) and the feathers' conserved "
        f"displacements; none is unstable and the step response settles at "
        f"{num(h.get('step_final'))} N: our feather is a bond graph of passive elements (the "
        f"only active part, the local controller, cancels less than the coil stiffness), while "
        f"the paper's printed feather equations are unstable for any positive parameters, "
        f"which suggests a sign slip in print (see <a href='#differences'>why the numbers "
        f"differ</a>). Left: full range (symlog real axis); middle: |s| &lt; 200.")
    out["gust"] = (
        f"<b>The gust and the load it puts on the right wing.</b> Top: the gust input "
        f"({gust}). Bottom: the right wing's gust load (the effort of its 0-junction), "
        f"without the GMS (peak {num(h.get('wing_load_peak_no_gms_N'))} N) and with it (peak "
        f"{num(h.get('wing_load_peak_gms_N'))} N). The feathers' vents lower the load only once "
        f"they open; their opening depends on the feather deflection, which lags the gust.")
    out["sensitivity"] = (
        "<b>Sensitivity</b> of the mitigation and of the peak |z| with the GMS when each "
        "assumed value moves by -50 % (blue) and +50 % (orange), one at a time; the vertical "
        "line is the base run. A cross marks a case without a number; a black edge a case "
        "with an incomplete run. The full table is below.")
    return out


def _differences(res: PaperResults, h: Mapping[str, Any]) -> str:
    vinfo = res.vehicles.get(str(res.setup.feathers_per_wing), {})
    n = res.setup.feathers_per_wing
    core = vinfo.get("core_states")
    amp, jx = res.setup.gust_amplitude, res.params["body.Jx"]
    af = res.params["feather.area_fraction"]
    return f"""
<ul>
<li><b>Model order {num(h.get('order'))} against 132.</b> Our core has {num(core)} states:
the body's 6 momenta (3 linear, 3 angular), 6 integrators for its attitude (roll, pitch, yaw)
and position (x, y, z), and for each side the motor current, the rotor momentum (the crank,
rod and wing inertias are rigidly tied to it and reduced onto it, as 20-SIM does) and the
crank angle; plus 8 states per feather ({n} per wing, {2 * n} in all: {16 * n} states). The
paper's 132 is 4 + 128: the same 8 per feather, but a core of only 4 states; its text does not
list them. Body position and attitude must be integrated to plot z and roll (Figs. 14, 15),
and the crank angle to get the flapping angle (Fig. 13), so we keep them.</li>
<li><b>B and C.</b> Both have the paper's 34 inputs and outputs: the 2 motor voltages (Se),
{2 * n} voice-coil current commands (MSf) and {2 * n} linkage forces (MSe); C takes their
power-conjugate outputs (motor currents, coil drive voltages, linkage velocities). The
17 + 1 gust inputs are disturbances, not in B.</li>
<li><b>Stability.</b> As printed, the paper's feather equations (11)-(18) are unstable for any
positive parameters (their characteristic polynomial is &lambda;<sup>3</sup> times a quintic
with negative coefficients); flipping one sign makes them stable. Our feather is derived from
its bond graph, which is passive: no right-half-plane pole, a step response that settles. The
paper's instability is most likely that sign slip, not a property of the design.</li>
<li><b>z and roll.</b> Neither the gust time profile, nor its length, nor the simulation
duration is stated in the paper; the peak |z| of a model without restoring force in z grows
with the duration, and both numbers scale with the assumed gust length and the wing's
normal-force coefficient (sensitivity table). Our roll under a one-sided
{amp:g} m/s gust is large ({num(h.get('roll_no_gms_rad'))} rad): the gust
moment acts on Table 2's Jx = {jx:g} kg m&sup2; with nothing but the
wings' own gust-load law to resist it.</li>
<li><b>Mitigation.</b> Our GMS lowers the wing load through the vents that open feathers
leave: the load is c<sub>w</sub> (w<sub>gust</sub> - v<sub>ac</sub>) /
(1 + &Sigma; a s<sub>i</sub>), so with the assumed feather area fraction {af:g} fully
open vents divide it by at most {1 + af:g} ({100 * (1 - 1 / (1 + af)):.0f} % less load at
the same relative air speed), and less while the feathers are still opening. The paper's 32 %
(and the 50 % of its earlier rigid-wing study) rest on a feather-to-load law it does not
give.</li>
<li><b>Flapping.</b> Table 2's motor (gyrator ratio {res.params['motor.torque_constant']:g},
damping {res.params['motor.damping']:g}) turns, even unloaded, at only
{num(h.get('motor_free_speed_rad_s'))} rad/s at {res.params['motor.voltage']:g} V, so the crank
turns at about {num(h.get('crank_free_speed_rad_s'))} rad/s (mean
{num(h.get('crank_speed_mean_rad_s'))} rad/s in the run): {num(h.get('flapping_frequency_hz'))}
Hz flapping and a top wing rate of {num(h.get('wing_omega_max_rad_s'))} rad/s, not the paper's
12 rad/s. The printed damping unit (N s/m) suggests the value may not be the rotational
damping it is read as.</li>
</ul>"""


def _assumption_tables(res: PaperResults) -> str:
    a = res.assumptions()
    rows = [(f"<code>paper.{esc(k)}</code>", esc(_fmt_value(v["value"])), esc(v["reason"]))
            for k, v in a["setup"].items()]
    t1 = _table(["setting", "value", "reason"], rows, ["k", "v", "how"], "assume")
    rows2 = [(f"<code>{esc(k)}</code>", num(v["value"], 4), esc(v["unit"]), esc(v["source"]))
             for k, v in a["vehicle"].items()]
    t2 = _table(["vehicle-file value", "value", "unit", "source and reason"], rows2,
                ["k", "n", "", "src"], "assume")
    return (f"<h3>The scenario (<code>PaperSetup</code>)</h3>{t1}"
            f"<h3>Vehicle-file values that are assumptions "
            f"(<code>{esc(res.params.path or 'smartbird.toml')}</code>)</h3>{t2}")


def _fmt_value(v: Any) -> str:
    if isinstance(v, list):
        return ", ".join(_fmt_value(x) for x in v) if v else "(none)"
    if isinstance(v, dict):
        return "; ".join(f"{k}: {_fmt_value(x)}" for k, x in v.items()) if v else "(none)"
    if isinstance(v, float):
        return f"{v:g}"
    return "None" if v is None else str(v)


def _cell_color(v: float | None, b: float | None) -> str:
    if v is None or b is None or not math.isfinite(v) or not math.isfinite(b):
        return "background:#fdecee"
    rel = (v - b) / abs(b) if b else 0.0
    k = min(abs(rel), 1.0)
    if k < 1e-3:
        return ""
    col = (31, 95, 168) if rel < 0 else (224, 142, 11)
    return f"background:rgba({col[0]},{col[1]},{col[2]},{0.08 + 0.42 * k:.2f})"


def _rel_pct(v: float, b: float) -> str:
    r = 100 * (v - b) / abs(b)
    return "0 %" if abs(r) < 0.5 else f"{r:+.0f} %"


def _sensitivity_table(res: PaperResults) -> str:
    if not res.sensitivity:
        return '<p class="muted">Not run (use <code>--only sensitivity</code> or no ' \
               '<code>--only</code>).</p>'
    base = base_metrics(res)
    head = ["assumed value", "step", "value"] + [esc(v) for v in METRICS.values()] + ["status"]
    rows = [("<b>base run</b>", "", "") + tuple(f"<b>{num(base[m])}</b>" for m in METRICS)
            + (_status_badge(0 if res.complete else -1, "ok" if res.complete else
                             "incomplete"),)]
    for r in res.sensitivity:
        cells = []
        for m in METRICS:
            v = r.metrics.get(m)
            b = base.get(m)
            rel = "" if v is None or b is None or not b else \
                f'<br><span class="muted">{_rel_pct(v, b)}</span>'
            cells.append(f'<span style="display:block;{_cell_color(v, b)}">{num(v)}{rel}</span>')
        if r.error:
            status = _status_badge(-1, "error") + f" <span class='muted'>{esc(r.error)}</span>"
        elif r.complete:
            status = _status_badge(0, "ok")
        else:
            bad = ", ".join(f"{k}: {v}" for k, v in r.status.items() if v != 0)
            status = _status_badge(-1, "incomplete") + f" <span class='muted'>{esc(bad)}</span>"
        rows.append((f"<code>{esc(r.key)}</code>", f"{r.step:+.0%}",
                     f"{num(r.value, 4)} <span class='muted'>(base {num(r.base_value, 4)})"
                     f"</span>") + tuple(cells) + (status,))
    return _table(head, rows, ["", "n", "n"] + ["n"] * len(METRICS) + [""])


def _sizes_table(res: PaperResults, h: Mapping[str, Any]) -> str:
    rows = []
    for key, v in sorted(res.vehicles.items(), key=lambda kv: int(kv[0])):
        rows.append((f"{v['feathers_per_wing']} per wing" + (" (without GMS)" if
                                                           v["feathers_per_wing"] == 0 else ""),
                     num(v["n_states"]), num(v["core_states"]),
                     num(16 * v["feathers_per_wing"]), num(v["n_inputs"]),
                     num(v["n_controllable_inputs"]), num(v["n_disturbance_inputs"]),
                     num(v["n_outputs"]),
                     ", ".join(f"{k} {t:.2f} s" for k, t in v["timings_s"].items())))
        del key
    rows.append(("paper (8 per wing)", "132", "4", "128", "&mdash;", "34", "17", "&mdash;",
                 "&mdash;"))
    t = _table(["vehicle", "states", "core", "feathers", "inputs", "controllable",
                "disturbances", "outputs", "build / derive / compile"], rows,
               ["", "n", "n", "n", "n", "n", "n", "n", "how"])
    lin = (f"<p>Linearized (all controllable inputs to their conjugate outputs): A "
           f"{'&times;'.join(map(str, h.get('A_shape') or []))}, B "
           f"{'&times;'.join(map(str, h.get('B_shape') or []))}, C "
           f"{'&times;'.join(map(str, h.get('C_shape') or []))}; Fig. 17's SISO model has "
           f"order {num(h.get('siso_order'))}.</p>")
    return t + lin


def _status_table(res: PaperResults) -> str:
    rows = []
    for r in res.runs.values():
        rows.append((f"<code>{esc(r.name)}</code>", esc(r.description),
                     _status_badge(r.status, r.status_text),
                     f"{r.t_stop:.4g} / {r.t_end:g} s", str(r.result.t.size),
                     f"{r.wall_s:.2f} s", esc(r.message)))
    lin = res.linear
    rows.append(("<code>linearization</code>", f"{esc(lin.input)} &rarr; {esc(lin.output)}; "
                 "controllable inputs &rarr; conjugate outputs",
                 _status_badge(0 if lin.ok else -1, "ok" if lin.ok else "failed"), "&mdash;",
                 "&mdash;", f"{lin.wall_s:.2f} s", esc(lin.error or "linearized")))
    return _table(["scenario", "what", "status", "stopped at / end", "points", "wall",
                   "solver message"], rows, ["", "", "", "n", "n", "n", "how"])


def _timings_table(timings: Mapping[str, float]) -> str:
    rows = []
    for k, v in timings.items():
        rows.append((esc(k), f"{v:.0f}" if k == "vehicles built" else f"{v:.2f} s"))
    return _table(["stage", "time"], rows, ["", "n"])


def _figure_html(fo: FigureOutput, caption: str, notes: Sequence[str]) -> str:
    wide = ' class="wide"' if fo.id in ("fig17", "sensitivity") else ""
    warn = "".join(f'<div class="note">{esc(n)}</div>' for n in notes)
    csv = " ".join(f'<a href="{esc(c)}">{esc(c)}</a>' for c in fo.csv)
    return (f'<figure id="figure-{esc(fo.id)}"{wide}>{warn}'
            f'<img src="{esc(fo.png)}" alt="{esc(fo.title)}" loading="eager">'
            f"<figcaption>{caption}</figcaption>"
            f'<div class="links"><a href="{esc(fo.svg)}">SVG</a> data: {csv}</div></figure>')


FIGURE_SCENARIOS = {"fig12": ("fig12",), "fig13": ("free", "gust_gms"),
                    "fig14": ("gust_no_gms", "gust_gms"), "fig15": ("gust_no_gms", "gust_gms"),
                    "fig16": ("gust_no_gms", "gust_gms"), "gust": ("gust_no_gms", "gust_gms"),
                    "fig17": (), "sensitivity": ()}


def render(res: PaperResults, headline: Mapping[str, Any], figures: Sequence[FigureOutput],
           timings: Mapping[str, float], command: str = "") -> str:
    """The page as text."""
    s = res.setup
    h = headline
    g = s.gust(res.params)
    notes = res.notes()
    caps = captions(res, h)
    n_bad = len(notes)
    overall = (_status_badge(0, "all scenarios finished") if not n_bad
               else _status_badge(-1, f"{n_bad} scenario(s) incomplete"))
    note_html = "".join(f'<div class="note"><b>Incomplete:</b> {esc(n)}</div>' for n in notes)
    head_rows = _headline_rows(res, h)
    headline_tbl = _table(["quantity", "paper", "ours", "difference", "how ours is computed"],
                          head_rows, ["q", "n paper", "n ours", "n", "how"], "headline")
    figs = []
    for fo in figures:
        fnotes = [r.note for n in FIGURE_SCENARIOS.get(fo.id, ())
                  if (r := res.runs.get(n)) is not None and not r.complete]
        if fo.id == "fig17" and not res.linear.ok:
            fnotes.append(f"linearization failed: {res.linear.error}")
        figs.append(_figure_html(fo, caps.get(fo.id, ""), fnotes))
    now = _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    total = timings.get("total", sum(v for k, v in timings.items() if k != "vehicles built"))
    files = ["headline.json"] + [c for fo in figures for c in fo.csv]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>featherbond: reproduction of Abbasi, Mahmood &amp; Khaliq (2021)</title>
<style>{CSS}</style></head>
<body>
<header>
<h1>Feathered flapping-wing UAV in a gust: the paper, reproduced</h1>
<p>S. H. Abbasi, A. Mahmood, A. Khaliq, "Bioinspired Feathered Flapping Wing UAV Design for
Operation in Gusty Environment", <i>Journal of Robotics</i> 2021, 8923599: Section 4,
Figs. 12-17.</p>
<p>featherbond {esc(__version__)} &middot; {esc(now)} &middot; {s.feathers_per_wing} feathers
per wing &middot; {s.gust_amplitude:g} m/s 1-cosine gust, {s.gust_length_m:g} m at
{g.airspeed:g} m/s, from t = {s.gust_t_start:g} s &middot; {s.duration:g} s simulated
&middot; total {total:.1f} s{(' &middot; <code>' + esc(command) + '</code>') if command else ''}</p>
</header>
<nav><a href="#headline">headline</a><a href="#figures">figures</a>
<a href="#differences">why the numbers differ</a><a href="#assumptions">assumptions</a>
<a href="#sensitivity">sensitivity</a><a href="#sizes">model sizes</a>
<a href="#status">solver status</a><a href="#timings">timings</a></nav>
<main>
<section id="headline"><h2>Headline numbers {overall}</h2>
{note_html}
<p class="muted">"Paper" is the paper's own published number (Sections 3.6 and 4); "ours" is
computed in this run. Every number is also in <a href="headline.json">headline.json</a>.</p>
{headline_tbl}
</section>
<section id="figures"><h2>Figures</h2>
<p class="muted">The shaded band marks the gust. A run that stopped early is drawn up to its
last good point, ended by a cross and labelled with its status. Each figure links its SVG and
the CSV of every series it plots.</p>
<div class="figs">{''.join(figs)}</div>
</section>
<section id="differences"><h2>Why the numbers differ</h2>{_differences(res, h)}</section>
<section id="assumptions"><h2>Assumptions</h2>
<p class="muted">The paper does not state its simulation duration, gust time profile,
flapping frequency or amplitude, nor several vehicle values. Each choice made here, with its
reason; the sensitivity table measures how much each matters.</p>
{_assumption_tables(res)}</section>
<section id="sensitivity"><h2>Sensitivity of the headline numbers</h2>
<p class="muted">Each assumed value moved by {', '.join(f'{x:+.0%}' for x in
s.sensitivity_steps)}, one at a time, everything else at its base value; cells are coloured by
the change from the base run (blue lower, orange higher). Moving the flight speed also changes
the gust's duration (the vehicle flies through it) and the wing's gust-load coefficient.</p>
{_sensitivity_table(res)}</section>
<section id="sizes"><h2>Model sizes</h2>{_sizes_table(res, h)}</section>
<section id="status"><h2>Solver status</h2>{_status_table(res)}</section>
<section id="timings"><h2>Timings</h2>{_timings_table(timings)}</section>
<footer><p id="img-check" data-ok="pending">checking figures&hellip;</p>
<p>Files: {' '.join(f'<a href="{esc(f)}">{esc(f)}</a>' for f in files)}</p></footer>
</main>
<script>{IMG_CHECK_JS}</script>
</body></html>
"""


def write_index(res: PaperResults, out_dir: str | Path, headline: Mapping[str, Any],
                figures: Sequence[FigureOutput], timings: Mapping[str, float],
                command: str = "") -> Path:
    """Write ``index.html`` into ``out_dir``; returns its path."""
    path = Path(out_dir) / "index.html"
    path.write_text(render(res, headline, figures, timings, command), encoding="utf-8")
    return path


__all__ = ["CSS", "FigureOutput", "IMG_CHECK_JS", "captions", "render", "write_index"]
