"""The sweep's ``report.html``: a plot per metric, the best number of feathers per wing and
the failed cases (template ``sweep.html`` over ``base.html``, data :class:`SweepPage`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from ..studies.analysis import best_feathers
from ..studies.store import RESULTS_FILE
from .kit import FigureCard, Page, Provenance, Rich, Table, nav, render_page
from .plotkit import C_SERIES, legend, new_figure, save_figure

TEMPLATE = "sweep.html"

#: Units of the parameters the packaged studies vary (anything else: from its name's
#: suffix, see :func:`unit_of`).
UNITS: dict[str, str] = {
    "feathers_per_wing": "count", "gust_amplitude": "m/s", "gust_length_m": "m",
    "t_end": "s", "seed": "index", "altitude_m": "m", "turbulence_intensity": "category",
    "solver_status": "code",
}
_SUFFIX_UNITS = (("_m_s", "m/s"), ("_rad_s", "rad/s"), ("_pct", "%"), ("_hz", "Hz"),
                 ("_rad", "rad"), ("_m", "m"), ("_s", "s"), ("_N", "N"), ("_J", "J"),
                 ("_A", "A"), ("_W", "W"), ("_V", "V"), ("_kg", "kg"))


def unit_of(name: str) -> str:
    """The unit of a study parameter or metric: :data:`UNITS`, else the suffix of its name
    (``peak_load_N``: N, ``mitigation_pct``: %), else ``unit not stated``."""
    if name in UNITS:
        return UNITS[name]
    return next((u for suf, u in _SUFFIX_UNITS if name.endswith(suf)), "unit not stated")


def axis_label(name: str) -> str:
    return f"{name} ({unit_of(name)})"


def _key(v: Any) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


@dataclass
class SweepPage(Page):
    """Everything ``sweep.html`` shows."""

    summary: list[str] = field(default_factory=list)
    best: Table | None = None
    best_metric: str = ""
    best_notes: list[str] = field(default_factory=list)
    figures: list[FigureCard] = field(default_factory=list)
    failed: Table | None = None


def metric_table(df: Any, x: str, y: str, hue: str | None = None) -> pd.DataFrame:
    """The mean of ``y`` over the finished cases for each ``x``, a column per value of
    ``hue``: exactly what :func:`plot_metric` draws."""
    ok = df[df["status"] == "ok"] if "status" in df else df
    groups = ok.groupby(hue) if hue and hue in ok else [(None, ok)]
    cols = []
    for key, grp in groups:
        g = grp.groupby(x)[y].mean().sort_index()
        cols.append(g.rename(f"{y} ({hue} = {_key(key)})" if hue else y))
    table = pd.concat(cols, axis=1) if cols else pd.DataFrame()
    table.index.name = x
    return table


def plot_metric(df: Any, x: str, y: str, hue: str | None = None) -> Figure:
    """``y`` against ``x``, one line per value of ``hue`` (finished cases only); returns
    the Figure."""
    fig, ax = new_figure(1, 1, (6.4, 4.0))
    a = ax[0, 0]
    table = metric_table(df, x, y, hue)
    for k, col in enumerate(table.columns):
        s = table[col].dropna()
        a.plot(s.index, s.to_numpy(), marker="o", color=C_SERIES[k % len(C_SERIES)],
               label=col.split("(", 1)[1].rstrip(")") if hue else None)
    a.set_xlabel(axis_label(x))
    a.set_ylabel(axis_label(y))
    if hue and len(table.columns):
        legend(a)
    return fig


def build_page(df: Any, out: Path, params: list[str], metrics: list[str], title: str,
               command: str = "", timings: Mapping[str, float] | None = None) -> SweepPage:
    """Plot each numeric metric into ``out`` and return the page's data object."""
    mnames = [m for m in metrics if m in df]
    varied = [p for p in params if p in df and df[p].nunique() > 1]
    x = "feathers_per_wing" if "feathers_per_wing" in varied else (varied[0] if varied else None)
    hue = next((p for p in varied if p != x), None)
    n_ok = int((df["status"] == "ok").sum())
    page = SweepPage(title=title, heading=title,
                     provenance=Provenance.now(command=command,
                                               facts=[f"{len(df)} cases",
                                                      "varied: " + (", ".join(varied) or
                                                                    "nothing")],
                                               timings=dict(timings or {})),
                     summary=[f"{len(df)} cases; {n_ok} ok, {len(df) - n_ok} failed."])
    metric = next((m for m in ("load_mitigation_pct", "mitigation_pct") if m in mnames), None)
    if x == "feathers_per_wing" and metric is not None:
        rows = best_feathers(df, metric=metric, by=hue or "feathers_per_wing")
        if rows:
            page.best = Table(list(rows[0]), [[f"{v:.4g}" for v in r.values()] for r in rows],
                              ["n"] * len(rows[0]))
            page.best_metric = metric
            page.best_notes = ["best: the number of feathers with the largest mean "
                               "mitigation; knee: the smallest number within 95 % of it."]
    if x is not None:
        for m in mnames:
            if df[m].dtype.kind not in "fi":
                continue
            fig = plot_metric(df, x, m, hue)
            page.figures.append(save_figure(fig, out, m, {m: metric_table(df, x, m, hue)},
                                            title=m, dpi=110))
            page.figures[-1].caption = Rich(
                f"**{m}** against `{x}`" + (f", one line per `{hue}`" if hue else "")
                + "; mean over the finished cases.")
            fig.clear()
    failed = df[df["status"] != "ok"]
    if len(failed):
        page.failed = Table(["case", "message"],
                            [[str(r.get("case_id", "")), str(r["message"])]
                             for _, r in failed.iterrows()], ["", "how"])
    sections = [("summary", "summary")] + ([("best", "best number of feathers")]
                                           if page.best else [])
    sections += [("figures", "figures")] if page.figures else []
    sections += [("failed", "failed cases")] if page.failed else []
    page.nav = nav(*sections)
    page.files = [c for f in page.figures for c in f.csv]
    if (out / RESULTS_FILE).is_file():
        page.files.append(RESULTS_FILE)
    return page


def write_sweep_report(df: Any, out: str | Path, params: list[str], metrics: list[str],
                       title: str = "sweep", command: str = "",
                       single_file: bool = False,
                       timings: Mapping[str, float] | None = None) -> Path:
    """Write ``out/report.html`` with a plot per metric (PNG, SVG and the CSV of its
    lines) and, when the table varies the number of feathers per wing, the best number for
    each gust amplitude.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep table (:func:`featherbond.studies.store.collect`): a column per
        parameter and per metric, ``status`` and ``message``.
    params, metrics : list of str
        The study's parameter and metric names.
    title : str
        The page's heading (the study's name).
    command : str
        The command line, shown in the header.
    single_file : bool
        Inline the figures and linked files as data URIs.
    timings : mapping, optional
        Stage times in seconds (``total`` is shown in the header).

    Raises
    ------
    ReportError
        When the template fails or a figure's file is missing (no page is written).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    page = build_page(df, out, params, metrics, title, command, timings)
    return render_page(TEMPLATE, page, out / "report.html", single_file=single_file)


__all__ = ["SweepPage", "UNITS", "build_page", "metric_table", "plot_metric", "unit_of",
           "write_sweep_report"]
