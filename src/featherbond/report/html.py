"""The reproduction's ``index.html``: the data object :class:`ReproducePage` and the code
that fills it from one run.

The page is the template ``reproduce.html`` over ``base.html`` (see
:mod:`featherbond.report.kit`): the headline table first, then the figures with their
captions, why the numbers differ, the assumptions and their reasons, the sensitivity table,
model sizes, solver statuses and timings. Every number on it comes from the
:class:`~featherbond.studies.paper.PaperResults` of the same run; the words are in
:mod:`featherbond.report.paper_text`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..studies.paper import METRICS, PaperResults, base_metrics
from . import paper_text
from .kit import (
    DASH,
    Badge,
    Cell,
    FigureCard,
    HeadlineRow,
    Page,
    Provenance,
    Rich,
    StatusRow,
    Table,
    nav,
    num,
    render_page,
)

TEMPLATE = "reproduce.html"

#: The scenarios behind each figure (a red note on the figure when one did not finish).
FIGURE_SCENARIOS = {"fig12": ("fig12",), "fig13": ("free_gms", "gust_gms"),
                    "fig14": ("heave_no_gms", "heave_gms"), "fig15": ("gust_no_gms", "gust_gms"),
                    "fig16": ("gust_no_gms", "gust_gms"), "gust": ("gust_no_gms", "gust_gms"),
                    "fig17": (), "sensitivity": ()}
WIDE = ("fig17", "sensitivity")

@dataclass
class ReproducePage(Page):
    """Everything ``reproduce.html`` shows (all of it data: rows, paragraphs, tables)."""

    overall: Badge = field(default_factory=lambda: Badge("all scenarios finished"))
    headline_intro: list[str] = field(default_factory=list)
    headline: list[HeadlineRow] = field(default_factory=list)
    figures_intro: list[str] = field(default_factory=list)
    figures: list[FigureCard] = field(default_factory=list)
    differences: list[str] = field(default_factory=list)
    assumptions_intro: list[str] = field(default_factory=list)
    assumptions: list[Table] = field(default_factory=list)
    sensitivity_intro: list[str] = field(default_factory=list)
    sensitivity: Table | None = None
    sensitivity_missing: list[str] = field(default_factory=list)
    sizes: Table = field(default_factory=lambda: Table([], []))
    sizes_notes: list[str] = field(default_factory=list)
    status: list[StatusRow] = field(default_factory=list)
    timings: Table = field(default_factory=lambda: Table([], []))


NAV = nav(("headline", "headline"), ("figures", "figures"),
          ("differences", "why the numbers differ"), ("assumptions", "assumptions"),
          ("sensitivity", "sensitivity"), ("sizes", "model sizes"), ("status", "solver status"),
          ("timings", "timings"))


# ------------------------------------------------------------------------------------------
def _fmt_value(v: Any) -> str:
    if isinstance(v, list):
        return ", ".join(_fmt_value(x) for x in v) if v else "(none)"
    if isinstance(v, dict):
        return "; ".join(f"{k}: {_fmt_value(x)}" for k, x in v.items()) if v else "(none)"
    if isinstance(v, float):
        return f"{v:g}"
    return "None" if v is None else str(v)


def assumption_tables(res: PaperResults) -> list[Table]:
    """The scenario's settings and the vehicle-file values that are assumptions."""
    a = res.assumptions()
    setup = Table(["setting", "value", "reason"],
                  [[Rich(f"`paper.{k}`"), _fmt_value(v["value"]), v["reason"]]
                   for k, v in a["setup"].items()],
                  ["k", "v", "how"], "assume", Rich("The scenario (`PaperSetup`)"))
    vehicle = Table(["vehicle-file value", "value", "unit", "source and reason"],
                    [[Rich(f"`{k}`"), num(v["value"], 4), v["unit"], v["source"]]
                     for k, v in a["vehicle"].items()],
                    ["k", "n", "", "src"], "assume",
                    Rich("Vehicle-file values that are assumptions "
                         f"(`{res.params.path or 'smartbird.toml'}`)"))
    return [setup, vehicle]


def _shade(v: float | None, b: float | None) -> str:
    if v is None or b is None or not math.isfinite(v) or not math.isfinite(b):
        return "#fdecee"
    rel = (v - b) / abs(b) if b else 0.0
    k = min(abs(rel), 1.0)
    if k < 1e-3:
        return ""
    col = (31, 95, 168) if rel < 0 else (224, 142, 11)
    return f"rgba({col[0]},{col[1]},{col[2]},{0.08 + 0.42 * k:.2f})"


def _rel_pct(v: float, b: float) -> str:
    r = 100 * (v - b) / abs(b)
    return "0 %" if abs(r) < 0.5 else f"{r:+.0f} %"


def sensitivity_table(res: PaperResults) -> Table | None:
    """One row per assumed value and step, coloured by the change from the base run."""
    if not res.sensitivity:
        return None
    base = base_metrics(res)
    ok = Badge.for_status(0 if res.complete else -1, "ok" if res.complete else "incomplete")
    first: list[Cell | str] = [Cell("base run", bold=True), "", ""]
    first += [Cell(num(base[m]), bold=True) for m in METRICS]
    rows: list[list[Cell | str]] = [first + [Cell(badges=[ok])]]
    for r in res.sensitivity:
        cells: list[Cell | str] = []
        for m in METRICS:
            v, b = r.metrics.get(m), base.get(m)
            rel = "" if v is None or b is None or not b else _rel_pct(v, b)
            cells.append(Cell(num(v), note=rel, shade=_shade(v, b)))
        if r.error:
            status = Cell(badges=[Badge("error", "bad")], note=r.error)
        elif r.complete:
            status = Cell(badges=[Badge("ok")])
        else:
            bad = ", ".join(f"{k}: {v}" for k, v in r.status.items() if v != 0)
            status = Cell(badges=[Badge("incomplete", "bad")], note=bad)
        lead: list[Cell | str] = [Rich(f"`{r.key}`"), f"{r.step:+.0%}",
                                  Cell(num(r.value, 4), note=f"(base {num(r.base_value, 4)})")]
        rows.append(lead + cells + [status])
    return Table(["assumed value", "step", "value", *METRICS.values(), "status"], rows,
                 ["", "n", "n"] + ["n"] * len(METRICS) + [""])


def sizes_table(res: PaperResults) -> Table:
    """States, inputs and outputs of each vehicle built, and the paper's."""
    rows: list[list[Cell | str]] = []
    for _key, v in sorted(res.vehicles.items(), key=lambda kv: int(kv[0])):
        n = v["feathers_per_wing"]
        rows.append([f"{n} per wing" + (" (without GMS)" if n == 0 else ""),
                     num(v["n_states"]), num(v["core_states"]), num(16 * n), num(v["n_inputs"]),
                     num(v["n_controllable_inputs"]), num(v["n_disturbance_inputs"]),
                     num(v["n_outputs"]),
                     ", ".join(f"{k} {t:.2f} s" for k, t in v["timings_s"].items())])
    rows.append(["paper (8 per wing)", "132", "4", "128", DASH, "34", "17", DASH, DASH])
    return Table(["vehicle", "states", "core", "feathers", "inputs", "controllable",
                  "disturbances", "outputs", "build / derive / compile"], rows,
                 ["", "n", "n", "n", "n", "n", "n", "n", "how"])


def sizes_notes(h: Mapping[str, Any]) -> list[str]:
    def shape(k: str) -> str:
        return "×".join(map(str, h.get(k) or []))

    return [f"Linearized (all controllable inputs to their conjugate outputs): A "
            f"{shape('A_shape')}, B {shape('B_shape')}, C {shape('C_shape')}; Fig. 17's SISO "
            f"model has order {num(h.get('siso_order'))}."]


def status_rows(res: PaperResults) -> list[StatusRow]:
    """Every scenario's solver status, and the linearization's."""
    rows = [StatusRow(r.name, r.description, Badge.for_status(r.status, r.status_text),
                      f"{r.t_stop:.4g} / {r.t_end:g} s", str(r.result.t.size),
                      f"{r.wall_s:.2f} s", r.message) for r in res.runs.values()]
    lin = res.linear
    rows.append(StatusRow("linearization", f"{lin.input} → {lin.output}; controllable inputs "
                          "→ conjugate outputs",
                          Badge.for_status(0 if lin.ok else -1, "ok" if lin.ok else "failed"),
                          wall=f"{lin.wall_s:.2f} s", message=lin.error or "linearized"))
    return rows


def timings_table(timings: Mapping[str, float]) -> Table:
    return Table(["stage", "time"],
                 [[k, f"{v:.0f}" if k == "vehicles built" else f"{v:.2f} s"]
                  for k, v in timings.items()], ["", "n"])


def figure_cards(res: PaperResults, h: Mapping[str, Any],
                 figures: Sequence[FigureCard]) -> list[FigureCard]:
    """The figures with their captions and a red note for each run behind them that did
    not finish."""
    caps = paper_text.captions(res, h)
    out = []
    for fo in figures:
        notes = [r.note for n in FIGURE_SCENARIOS.get(fo.id, ())
                 if (r := res.runs.get(n)) is not None and not r.complete]
        if fo.id == "fig17" and not res.linear.ok:
            notes.append(f"linearization failed: {res.linear.error}")
        out.append(replace(fo, caption=caps.get(fo.id, fo.caption), notes=fo.notes + notes,
                           wide=fo.wide or fo.id in WIDE))
    return out


def build_page(res: PaperResults, headline: Mapping[str, Any], figures: Sequence[FigureCard],
               timings: Mapping[str, float], command: str = "") -> ReproducePage:
    """The data object of the page, from one run."""
    h = headline
    notes = res.notes()
    overall = (Badge("all scenarios finished") if not notes
               else Badge(f"{len(notes)} scenario(s) incomplete", "bad"))
    title, heading, lines, facts = paper_text.header_lines(res)
    facts.append(f"model: {num(h.get('order'))} states")
    text = paper_text.intros(res)
    return ReproducePage(
        title=title, heading=heading, lines=lines, nav=NAV, notes=notes,
        provenance=Provenance.now(command=command, facts=facts, timings=dict(timings)),
        files=["headline.json"] + [c for fo in figures for c in fo.csv],
        overall=overall, headline_intro=text["headline"],
        headline=paper_text.headline_rows(res, h), figures_intro=text["figures"],
        figures=figure_cards(res, h, figures), differences=paper_text.differences(res, h),
        assumptions_intro=text["assumptions"], assumptions=assumption_tables(res),
        sensitivity_intro=text["sensitivity"], sensitivity=sensitivity_table(res),
        sensitivity_missing=text["sensitivity_missing"], sizes=sizes_table(res),
        sizes_notes=sizes_notes(h), status=status_rows(res), timings=timings_table(timings))


def write_index(res: PaperResults, out_dir: str | Path, headline: Mapping[str, Any],
                figures: Sequence[FigureCard], timings: Mapping[str, float],
                command: str = "", single_file: bool = False) -> Path:
    """Write ``index.html`` into ``out_dir`` (atomically); returns its path.

    Raises
    ------
    ReportError
        When the template fails or a figure's file is missing.
    """
    page = build_page(res, headline, figures, timings, command)
    return render_page(TEMPLATE, page, Path(out_dir) / "index.html", single_file=single_file)


__all__ = ["FIGURE_SCENARIOS", "ReproducePage", "assumption_tables",
           "build_page", "figure_cards", "sensitivity_table", "sizes_table", "status_rows",
           "timings_table", "write_index"]
