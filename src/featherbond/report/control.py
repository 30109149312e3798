"""The ``featherbond control`` page: the designs' linear facts, the comparison over gust
amplitudes on the nonlinear vehicle, the robustness study, and the authors' published
figures beside ours (see :mod:`featherbond.control`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .kit import Badge, Cell, FigureCard, Page, Provenance, Rich, Table, nav, num, render_page
from .plotkit import Series, draw, new_figure, save_figure, series_table

COLOURS = {"no_gms": "#7f7f7f", "passive": "#2ca02c", "lqr": "#1f5fa8", "h2": "#c0392b",
           "hybrid": "#8e44ad"}
#: the authors' published figures (../shared/reference.md)
PUBLISHED = [
    ("LQR (LQR Controller for Stabilization of Bio-Inspired Flapping Wing UAV)",
     "up to 50 % mitigation", "reduced-order GMS model"),
    ("H2 vs LQR (PLOS One 2026, kestrel-inspired ornithopter)",
     "up to 32 % force reduction, settling about 1.1-1.5 s", "vertical gusts 0-20 m/s"),
    ("hybrid LQR/H2 (Biomimetics 11(2):109, 2026)", "settling under 1.4 s",
     "LQR up to 3 m/s, H2 from 4 m/s"),
]


@dataclass
class ControlPage(Page):
    """Data of the control page."""

    summary: list[str] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    figures: list[FigureCard] = field(default_factory=list)


def _v(x: Any, digits: int = 3) -> str:
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return num(x, digits)


def _linear_table(data: dict[str, Any]) -> Table:
    rows: list[list[Cell | str]] = []
    for name, d in data["designs"].items():
        mx = d["closed_loop_max_real"]
        stable = isinstance(mx, float) and mx < 0
        m = d.get("margins") or {}
        rows.append([name, Cell(_v(mx, 4), badges=[Badge("stable" if stable else "unstable",
                                                           "ok" if stable else "bad")]),
                     _v(d.get("sampled_max_abs"), 5), _v(m.get("disk_margin"), 3),
                     _v(m.get("disk_margin_loop_at_a_time"), 3),
                     _v(m.get("gain_margin_loop_at_a_time_dB"), 3),
                     _v(m.get("phase_margin_loop_at_a_time_deg"), 3), m.get("channel", "—"),
                     _v(d.get("lqr_cost"), 4)])
    return Table(["design", "closed-loop max Re (1/s)", "sampled |z| max", "disk margin (all)",
                  "disk margin (loop at a time)", "gain margin (dB)", "phase margin (deg)",
                  "weakest loop", "LQR cost (gust impulse)"], rows,
                 heading="Designs on the linearized gliding trim")


def _comparison_table(rows: list[dict[str, Any]]) -> Table:
    out: list[list[Cell | str]] = []
    for r in rows:
        ok = r.get("ok") == 1.0 and r.get("status") == "ok"
        out.append([r["config"], _v(r["amplitude"], 3),
                    Cell("ok" if ok else "diverged/failed",
                         badges=[Badge("ok" if ok else "bad", "ok" if ok else "bad")]),
                    _v(r.get("root_load_peak_Nm")), _v(r.get("load_reduction_pct")),
                    _v(r.get("deviation_z_m")), _v(r.get("roll_rad")),
                    _v(r.get("load_factor_peak")),
                    _v(r.get("settling_s")) + ("" if r.get("settled") == 1.0 else " (not settled)"),
                    _v(r.get("actuator_power_peak_W")), _v(r.get("actuator_energy_J")),
                    _v(r.get("saturation_s"))])
    return Table(["configuration", "gust (m/s)", "run", "root load peak (N m)",
                  "load reduction (%)", "z deviation (m)", "roll (rad)", "load factor peak",
                  "settling (s)", "actuator power peak (W)", "actuator energy (J)",
                  "saturation (s)"], out, heading="Comparison on the nonlinear vehicle")


def _robust_table(rows: list[dict[str, Any]], designs: list[str]) -> Table:
    out: list[list[Cell | str]] = []
    for r in rows:
        if "error" in r:
            out.append([r["case"], "—", r["error"]] + ["—"] * len(designs))
            continue
        at = "own trim" if r.get("at", "own trim") == "own trim" else "nominal trim's state"
        cells: list[Cell | str] = [r["case"], at, _v(r["passive"], 4)]
        for d in designs:
            v = r[d]
            cells.append(Cell(_v(v, 4), badges=[Badge("stable" if v < 0 else "unstable",
                                                      "ok" if v < 0 else "bad")]))
        out.append(cells)
    return Table(["perturbed plant", "linearized at", "passive"] + designs, out,
                 heading="Robustness: closed-loop max Re (1/s) of the nominal designs on "
                         "perturbed plants")


def _figures(rows: list[dict[str, Any]], series: dict[str, Any], out: Path) -> list[FigureCard]:
    cards = []
    fig, ax = new_figure()
    curves = []
    for cfg in COLOURS:
        pts = sorted((r["amplitude"], r.get("load_reduction_pct")) for r in rows
                     if r["config"] == cfg and r.get("load_reduction_pct") is not None)
        if cfg == "no_gms" or not pts:
            continue
        s = Series(cfg, f"load_reduction_{cfg}_pct", np.array([p[0] for p in pts]),
                   np.array([p[1] for p in pts]),
                   COLOURS[cfg])
        draw(ax[0, 0], s)
        curves.append(s)
    ax[0, 0].set_xlabel("gust amplitude (m/s)")
    ax[0, 0].set_ylabel("root load peak reduction vs no GMS (%)")
    ax[0, 0].axhline(0.0, color="#999", lw=0.8)
    ax[0, 0].legend()
    card = save_figure(fig, out, "load_reduction", {"load_reduction": series_table(curves)},
                       title="Wing-root load reduction against the gust amplitude")
    card.caption = Rich("**Reduction of the peak wing-root load** (the aerodynamic hinge "
                        "moment's excursion from the trim) against the vents held shut, for "
                        "each configuration, over the 1-cosine gust's amplitude.")
    cards.append(card)
    for amp_key, t_key in (("root", "t"),):
        if t_key not in series:
            continue
        fig, ax = new_figure()
        curves = []
        for cfg in COLOURS:
            if cfg in series.get(amp_key, {}):
                s = Series(cfg, f"root_{cfg}_Nm", np.asarray(series[t_key][cfg]),
                           np.asarray(series[amp_key][cfg]),
                           COLOURS[cfg])
                draw(ax[0, 0], s)
                curves.append(s)
        ax[0, 0].set_xlabel("time (s)")
        ax[0, 0].set_ylabel("root moment - trim (N m)")
        ax[0, 0].legend()
        card = save_figure(fig, out, "root_history", {"root_history": series_table(curves)},
                           title=f"Wing-root load in the {series.get('amplitude')} m/s gust")
        card.caption = Rich("**Left wing's aerodynamic root moment** minus its trim value, "
                            "over time, for each configuration.")
        cards.append(card)
    return cards


def write_control_report(data: dict[str, Any], series: dict[str, Any], out: str | Path,
                         command: str = "") -> Path:
    """Write ``index.html`` (and its figures) for a ``featherbond control`` run."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dp = data["design_point"]
    rows = data.get("comparison", [])
    summary = [
        f"Design point: gliding trim at {dp['speed']} m/s, {dp['feathers_per_wing']} feathers "
        f"per wing, {dp['strips']} strips per wing, the feathers biased to "
        f"{dp['bias_deflection']} of full open ({_v(data['bias_current_A'])} A each, "
        f"{_v(data['bias_power_W'])} W of coil power at the trim for all of them).",
        f"Design plant: {data['n_kept']} states, {data['n_minimal']} after removing what the "
        f"inputs and outputs do not reach; {len(data['inputs'])} inputs, "
        f"{len(data['measured'])} measured outputs; sample rate "
        f"{data['sample_rate_Hz']} Hz.",
        "Every number on this page is computed by `featherbond control` from the model; "
        "the authors' figures are quoted from shared/reference.md for comparison only (their "
        "vehicles, gusts and measures differ from ours).",
    ]
    tables = [_linear_table(data)]
    if rows:
        tables.append(_comparison_table(rows))
    if data.get("robustness"):
        tables.append(_robust_table(data["robustness"], list(data["designs"])))
    tables.append(Table(["source", "reported", "setting"], [list(p) for p in PUBLISHED],
                        heading="The authors' published figures"))
    page = ControlPage(title="featherbond control", heading="Gust-load alleviation control",
                       nav=nav(("summary", "summary"), ("tables", "tables"),
                               ("figures", "figures")),
                       provenance=Provenance.now(command=command), summary=summary,
                       tables=tables, figures=_figures(rows, series, out) if rows else [],
                       files=["control.json"])
    return render_page("control.html", page, out / "index.html")
