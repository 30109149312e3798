"""The figures of the reproduction (the paper's Figs. 12-17, the gust and the sensitivity).

Every plot function takes a :class:`~featherbond.studies.paper.PaperResults` and returns a
:class:`matplotlib.figure.Figure` (built without pyplot, so no GUI backend is involved and
nothing is shown), with the helper of :mod:`featherbond.report.plotkit`.
:func:`figure_tables` gives the data of exactly the series a figure
plots, for the CSV files. A run that stopped early is drawn up to its last good point,
ended by a cross and labelled with its status: never padded, never hidden.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.paper import METRICS, PAPER, PaperResults, ScenarioRun, base_metrics
from .plotkit import (
    C_FREE,
    C_GMS,
    C_NO_GMS,
    C_SERIES,
    Series,
    draw,
    legend,
    mark_incomplete,
    new_figure,
    series_table,
    style,
)


def _shade_gust(ax: Axes, res: PaperResults) -> None:
    s = res.setup
    g = s.gust(res.params)
    ax.axvspan(s.gust_t_start, s.gust_t_start + g.duration, color="#f3e9c6",
               alpha=0.6, lw=0, zorder=0, label="gust on")


def _curve(run: ScenarioRun, signal: str, label: str, column: str, color: str,
           linestyle: str = "-") -> Series:
    t, y = run.series(signal)
    return Series(label, column, t, y, color, run.status, run.status_text, run.t_end, linestyle)


# ------------------------------------------------------------------------------------------
def _fig12_curves(res: PaperResults) -> tuple[list[Series], list[Series]]:
    s, run = res.setup, res.runs["fig12"]
    gusts, currents = [], []
    for k, (i, amp) in enumerate(zip(s.fig12_feathers, s.fig12_amplitudes, strict=True)):
        col = C_SERIES[k % len(C_SERIES)]
        f = f"wing_{s.gust_side}.f{i}"
        gusts.append(_curve(run, f"{f}.gust", f"feather {i}: {amp:g} m/s",
                            f"feather{i}_gust_m_s", col))
        currents.append(_curve(run, f"dev:{f}.coil_current",
                               f"feather {i} ({amp:g} m/s), peak "
                               f"{run.peak(f'dev:{f}.coil_current'):.3g} A",
                               f"feather{i}_coil_current_A", col))
    return gusts, currents


def plot_fig12(res: PaperResults) -> Figure:
    """Voice-coil currents of feathers 1-3 under gusts of 35, 25 and 15 m/s."""
    gusts, currents = _fig12_curves(res)
    fig, ax = new_figure(2, 1, (7.5, 5.2), sharex=True, height_ratios=[1, 2.2])
    for c in gusts:
        draw(ax[0, 0], c, 1.3)
    ax[0, 0].set_ylabel("gust on feather (m/s)")
    legend(ax[0, 0], loc="upper right")
    for c in currents:
        draw(ax[1, 0], c)
    ax[1, 0].set_ylabel("voice-coil current, change from flapping (A)")
    ax[1, 0].set_xlabel("time (s)")
    legend(ax[1, 0], loc="upper right")
    ax[0, 0].set_title("Fig. 12: voice-coil actuator currents, feathers 1-3 of the right wing",
                       fontsize=10, loc="left")
    mark_incomplete(fig, currents)
    return fig


def _fig13_curves(res: PaperResults) -> list[Series]:
    s = res.setup
    return [_curve(res.runs["free_gms"], f"mech_{s.gust_side}.theta", "gust-free", "theta_free_rad",
                   C_FREE, "--"),
            _curve(res.runs["gust_gms"], f"mech_{s.gust_side}.theta",
                   f"{s.gust_amplitude:g} m/s gust, with GMS", "theta_gust_gms_rad", C_GMS)]


def plot_fig13(res: PaperResults) -> Figure:
    """The right wing's flapping angle, gust-free and under the gust."""
    curves = _fig13_curves(res)
    fig, ax = new_figure()
    a = ax[0, 0]
    _shade_gust(a, res)
    for c in curves:
        draw(a, c)
    h = res.headline
    if h.get("flapping_frequency_hz") is not None:
        a.text(0.01, 0.02, f"flapping {h['flapping_frequency_hz']:.3g} Hz, amplitude "
                           f"{h.get('flapping_amplitude_rad') or float('nan'):.3g} rad, top wing "
                           f"rate {h.get('wing_omega_max_rad_s') or float('nan'):.3g} rad/s "
                           f"(paper: about {PAPER['wing_top_angular_velocity_rad_s']:g} rad/s)",
               transform=a.transAxes, fontsize=8, color="#333")
    a.set_xlabel("time (s)")
    a.set_ylabel("flapping angle (rad)")
    a.set_title("Fig. 13: flapping angle (right wing)", fontsize=10, loc="left")
    legend(a, loc="upper right")
    mark_incomplete(fig, curves)
    return fig


def _pair(res: PaperResults, signal: str, stem: str, kind: str = "gust") -> list[Series]:
    """The same signal without and with the GMS, in the swept-gust (``kind="gust"``) or the
    pure-heave (``"heave"``) scenarios."""
    s = res.setup
    return [_curve(res.runs[f"{kind}_no_gms"], signal, "without GMS (vents shut)",
                   f"{stem}_no_gms", C_NO_GMS),
            _curve(res.runs[f"{kind}_gms"], signal,
                   f"with GMS ({s.feathers_per_wing} feathers per wing)", f"{stem}_gms", C_GMS)]


def _plot_pair(res: PaperResults, curves: list[Series], ylabel: str, title: str,
               paper_keys: tuple[str, str] | None, ours_keys: tuple[str, str] | None,
               unit: str) -> Figure:
    fig, ax = new_figure()
    a = ax[0, 0]
    _shade_gust(a, res)
    for c in curves:
        draw(a, c)
    if paper_keys:
        for key, col, lab in ((paper_keys[0], C_NO_GMS, "without"), (paper_keys[1], C_GMS,
                                                                     "with")):
            a.axhline(PAPER[key], color=col, ls=":", lw=1.1,
                      label=f"paper, {lab} GMS: {PAPER[key]:g} {unit}")
    if ours_keys:
        for c, key in zip(curves, ours_keys, strict=True):
            val = res.headline.get(key)
            if val is not None and c.y.size:
                k = int(np.argmax(np.abs(c.y)))
                a.plot([c.t[k]], [c.y[k]], "o", color=c.color, ms=5, zorder=6)
                a.annotate(f"{val:.3g} {unit}", (c.t[k], c.y[k]), xytext=(-10, 6),
                           textcoords="offset points", ha="right", fontsize=8, color=c.color)
    a.set_xlabel("time (s)")
    a.set_ylabel(ylabel)
    a.set_title(title, fontsize=10, loc="left")
    legend(a, loc="best")
    mark_incomplete(fig, curves)
    return fig


def plot_fig14(res: PaperResults) -> Figure:
    """z displacement with and without the GMS (the paper's peaks as dotted lines)."""
    curves = _pair(res, "dev:cm_z", "z_m", "heave")
    return _plot_pair(res, curves, "z deviation of the centre of mass (m, up)",
                      f"Fig. 14: z displacement under the {res.setup.gust_amplitude:g} m/s gust "
                      "(whole span, pure heave)",
                      ("z_no_gms_m", "z_gms_m"), ("z_no_gms_m", "z_gms_m"), "m")


def plot_fig15(res: PaperResults) -> Figure:
    """Roll angle with and without the GMS (the paper's peaks as dotted lines)."""
    curves = _pair(res, "dev:body.roll", "roll_rad")
    return _plot_pair(res, curves, "roll angle (rad)",
                      f"Fig. 15: roll angle under the {res.setup.gust_amplitude:g} m/s gust "
                      "(swept front, right wing first)",
                      ("roll_no_gms_rad", "roll_gms_rad"), ("roll_no_gms_rad", "roll_gms_rad"),
                      "rad")


def plot_fig16(res: PaperResults) -> Figure:
    """Forward velocity with and without the GMS (no experimental curve: ref. [41] is not
    identified)."""
    curves = _pair(res, "body.forward_velocity", "forward_velocity_m_s")
    curves[1].linestyle = "--"  # the two often coincide: keep both visible
    fig = _plot_pair(res, curves, "forward velocity (m/s)",
                     "Fig. 16: forward velocity", None, None, "m/s")
    a = fig.axes[0]
    a.text(0.01, 0.02, "the paper's experimental curve (ref. [41]) is not identified: "
                       "not plotted", transform=a.transAxes, fontsize=8, color="#555",
           style="italic")
    return fig


def _gust_curves(res: PaperResults) -> tuple[list[Series], list[Series]]:
    s = res.setup
    inp = [_curve(res.runs["gust_gms"], f"wing_{s.gust_side}.gust",
                  f"gust on the right wing ({s.gust_amplitude:g} m/s peak)", "gust_m_s", "#8e6c00")]
    load = _pair(res, f"wing_{s.gust_side}.load", "wing_load_N")
    return inp, load


def plot_gust(res: PaperResults) -> Figure:
    """The gust input and the right wing's gust load, with and without the GMS."""
    inp, load = _gust_curves(res)
    fig, ax = new_figure(2, 1, (7.5, 5.0), sharex=True, height_ratios=[1, 1.6])
    for c in inp:
        draw(ax[0, 0], c)
    ax[0, 0].set_ylabel("gust (m/s)")
    g = res.setup.gust(res.params)
    ax[0, 0].set_title(f"Gust input: 1-cosine, length {g.length_m:g} m at {g.airspeed:g} m/s "
                       f"({g.duration:.3g} s)", fontsize=10, loc="left")
    legend(ax[0, 0], loc="upper right")
    _shade_gust(ax[1, 0], res)
    for c in load:
        draw(ax[1, 0], c)
    ax[1, 0].set_ylabel("right-wing gust load (N)")
    ax[1, 0].set_xlabel("time (s)")
    legend(ax[1, 0], loc="upper right")
    mark_incomplete(fig, inp + load)
    return fig


def plot_fig17(res: PaperResults) -> Figure:
    """Pole-zero map of gust -> wing load (full range and near the origin) and the step
    response of the same SISO model."""
    lin = res.linear
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    axes = fig.subplots(1, 3, width_ratios=[1.25, 1, 1.1])
    for a in axes:
        style(a)
    if not lin.ok:
        for a in axes:
            a.text(0.5, 0.5, f"linearization failed:\n{lin.error}", ha="center", va="center",
                   transform=a.transAxes, color="#b00020", fontsize=8, wrap=True)
        return fig
    p, z = lin.poles, lin.zeros
    a = axes[0]
    a.scatter(z.real, z.imag, s=36, facecolors="none", edgecolors="#0b7a5a", lw=1.1,
              label=f"zeros ({z.size})", zorder=3)
    a.scatter(p.real, p.imag, s=30, marker="x", color=C_NO_GMS, lw=1.1,
              label=f"poles ({p.size})", zorder=4)
    a.set_xscale("symlog", linthresh=1.0)
    a.axvline(0, color="black", lw=0.7)
    a.set_xlabel("real part (1/s, symlog)")
    a.set_ylabel("imaginary part (rad/s)")
    c = lin.counts
    a.set_title(f"Fig. 17: pole-zero map, {lin.input} -> {lin.output}", fontsize=10, loc="left")
    a.text(0.02, 0.98, f"order {p.size}\n{c.get('origin', 0)} poles at the origin\n"
                       f"{c.get('rhp', 0)} in the right half plane\n"
                       f"max Re(pole) = {float(np.max(p.real)):.2g}",
           transform=a.transAxes, va="top", fontsize=8,
           bbox={"boxstyle": "round", "fc": "white", "ec": "#bbb"})
    legend(a, loc="lower left")
    b = axes[1]
    near_p = p[np.abs(p) < 200]
    near_z = z[np.abs(z) < 200]
    b.scatter(near_z.real, near_z.imag, s=36, facecolors="none", edgecolors="#0b7a5a", lw=1.1,
              zorder=3)
    b.scatter(near_p.real, near_p.imag, s=30, marker="x", color=C_NO_GMS, lw=1.1, zorder=4)
    b.axvline(0, color="black", lw=0.7)
    b.axhline(0, color="black", lw=0.4)
    lo, hi = b.get_xlim()
    hi = max(hi, 0.06 * (hi - lo))
    b.set_xlim(lo, hi)
    b.axvspan(0, hi, color="#fde2e2", alpha=0.7, lw=0, zorder=0, label="right half plane")
    legend(b, loc="lower left")
    b.set_xlabel("real part (1/s)")
    b.set_ylabel("imaginary part (rad/s)")
    b.set_title("near the origin (|s| < 200)", fontsize=10, loc="left")
    s = axes[2]
    s.plot(lin.step_t, lin.step_y, color=C_GMS, lw=1.6)
    s.set_xlabel("time (s)")
    s.set_ylabel(f"{lin.output} (N per m/s)")
    s.set_title("step response (unit gust on the right wing)", fontsize=10, loc="left")
    return fig


def plot_sensitivity(res: PaperResults) -> Figure:
    """Tornado charts: change of mitigation and of peak |z| with GMS for each assumed value
    moved by -50 % and +50 % (a bar far beyond the others is clipped and labelled)."""
    from matplotlib.patches import Patch

    rows = res.sensitivity
    base = base_metrics(res)
    keys = list(dict.fromkeys(r.key for r in rows))
    fig, ax = new_figure(1, 2, (11.0, max(3.0, 0.42 * len(keys) + 1.4)), sharey=True)
    for a, metric in zip(ax[0], ("mitigation_pct", "z_gms_m"), strict=True):
        b0 = base.get(metric)
        deltas = sorted(abs(v - b0) for r in rows if (v := r.metrics.get(metric)) is not None
                        and b0 is not None)
        clip = None
        if len(deltas) > 1 and deltas[-1] > 3 * deltas[-2] > 0:
            clip = 1.6 * deltas[-2]
        for yi, key in enumerate(keys):
            for r in (r for r in rows if r.key == key):
                v = r.metrics.get(metric)
                y = yi + (-0.2 if r.step < 0 else 0.2)
                if v is None or b0 is None:
                    a.plot([b0 or 0.0], [y], marker="X", color="#b00020", ms=8, ls="none")
                    continue
                col = "#5b8def" if r.step < 0 else "#f39c4a"
                d = v - b0
                shown = d if clip is None else max(-clip, min(clip, d))
                a.barh(y, shown, left=b0, height=0.38, color=col,
                       edgecolor="black" if not r.complete else col, lw=0.6)
                if shown != d:
                    a.text(b0 + shown, y, f" {v:.3g} (clipped) ", va="center", fontsize=7,
                           ha="right" if d > 0 else "left", color="#222")
        if b0 is not None:
            a.axvline(b0, color="black", lw=0.9)
            if clip is not None:
                a.set_xlim(b0 - 1.45 * clip, b0 + 1.45 * clip)
        a.set_xlabel(METRICS[metric] + (f"  (base {b0:.3g})" if b0 is not None else ""))
    ax[0, 0].invert_yaxis()
    ax[0, 0].set_yticks(range(len(keys)), [k.replace("paper.", "setup: ") for k in keys],
                        fontsize=8)
    ax[0, 1].legend(handles=[Patch(color="#5b8def", label="-50 %"),
                             Patch(color="#f39c4a", label="+50 %")],
                    fontsize=8, frameon=False, loc="lower right")
    fig.suptitle("Sensitivity of the headline numbers to each assumed value (one at a time)",
                 fontsize=10)
    return fig


# ------------------------------------------------------------------------------------------
def figure_tables(res: PaperResults, fig_id: str) -> dict[str, pd.DataFrame]:
    """The plotted data of a figure, by CSV file stem (a column per plotted series; a run
    that stopped early leaves its cells empty after its last point)."""
    if fig_id == "fig12":
        g, c = _fig12_curves(res)
        return {"fig12": series_table(g + c)}
    if fig_id == "fig13":
        return {"fig13": series_table(_fig13_curves(res))}
    if fig_id == "fig14":
        return {"fig14": series_table(_pair(res, "dev:cm_z", "z_m", "heave"))}
    if fig_id == "fig15":
        return {"fig15": series_table(_pair(res, "dev:body.roll", "roll_rad"))}
    if fig_id == "fig16":
        return {"fig16": series_table(_pair(res, "body.forward_velocity", "forward_velocity_m_s"))}
    if fig_id == "gust":
        i, ld = _gust_curves(res)
        return {"gust": series_table(i + ld)}
    if fig_id == "fig17":
        lin = res.linear
        pz = pd.DataFrame({"kind": ["pole"] * lin.poles.size + ["zero"] * lin.zeros.size,
                           "real": np.concatenate([lin.poles.real, lin.zeros.real]),
                           "imag": np.concatenate([lin.poles.imag, lin.zeros.imag])})
        step = pd.DataFrame({f"{lin.output}_step_N": lin.step_y},
                            index=pd.Index(lin.step_t, name="t_s"))
        return {"fig17_poles_zeros": pz, "fig17_step": step}
    if fig_id == "sensitivity":
        recs = []
        for r in res.sensitivity:
            rec = {"key": r.key, "step": r.step, "base_value": r.base_value, "value": r.value}
            rec.update({m: r.metrics.get(m) for m in METRICS})
            rec.update({f"status_{k}": v for k, v in r.status.items()})
            rec["error"] = r.error
            recs.append(rec)
        return {"sensitivity": pd.DataFrame(recs)}
    raise KeyError(f"unknown figure {fig_id!r}; known: {', '.join(FIGURES)}")


@dataclass(frozen=True)
class FigureSpec:
    id: str
    title: str
    plot: Callable[[PaperResults], Figure]
    needs_sensitivity: bool = False


FIGURES: dict[str, FigureSpec] = {f.id: f for f in (
    FigureSpec("fig12", "Fig. 12: voice-coil currents of feathers 1-3", plot_fig12),
    FigureSpec("fig13", "Fig. 13: flapping angle", plot_fig13),
    FigureSpec("fig14", "Fig. 14: z displacement, with and without GMS", plot_fig14),
    FigureSpec("fig15", "Fig. 15: roll angle, with and without GMS", plot_fig15),
    FigureSpec("fig16", "Fig. 16: forward velocity, with and without GMS", plot_fig16),
    FigureSpec("fig17", "Fig. 17: pole-zero map and step response", plot_fig17),
    FigureSpec("gust", "The gust and the right wing's load", plot_gust),
    FigureSpec("sensitivity", "Sensitivity to the assumed values", plot_sensitivity, True),
)}


__all__ = ["FIGURES", "FigureSpec", "figure_tables", "plot_fig12", "plot_fig13",
           "plot_fig14", "plot_fig15", "plot_fig16", "plot_fig17", "plot_gust",
           "plot_sensitivity"]
