"""Plots and an HTML page for a sweep's results table."""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..studies.analysis import best_feathers  # noqa: E402


def plot_metric(df: Any, x: str, y: str, hue: str | None = None) -> Any:
    """``y`` against ``x``, one line per value of ``hue``; returns the Figure."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ok = df[df["status"] == "ok"] if "status" in df else df
    groups = ok.groupby(hue) if hue and hue in ok else [(None, ok)]
    for key, grp in groups:
        g = grp.groupby(x)[y].mean().sort_index()
        ax.plot(g.index, g.values, marker="o", label=f"{hue} = {key:g}" if hue else None)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(True, alpha=0.3)
    if hue:
        ax.legend()
    fig.tight_layout()
    return fig


def write_sweep_report(df: Any, out: str | Path, params: list[str], metrics: list[str],
                       title: str = "sweep") -> Path:
    """Write ``out/report.html`` with a plot per metric and, when the table varies the
    number of feathers per wing, the best number for each gust amplitude.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep table (:func:`featherbond.studies.store.collect`): a column per
        parameter and per metric, ``status`` and ``message``.
    params, metrics : list of str
        The study's parameter and metric names.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    flat = df
    mnames = [m for m in metrics if m in df]
    varied = [p for p in params if p in df and df[p].nunique() > 1]
    x = "feathers_per_wing" if "feathers_per_wing" in varied else (varied[0] if varied else None)
    hue = next((p for p in varied if p != x), None)
    parts = [f"<h1>{html.escape(title)}</h1>",
             f"<p>{len(df)} cases; {int((df['status'] == 'ok').sum())} ok, "
             f"{int((df['status'] != 'ok').sum())} failed.</p>"]
    metric = next((m for m in ("load_mitigation_pct", "mitigation_pct") if m in mnames), None)
    if x == "feathers_per_wing" and metric is not None:
        by = hue or "feathers_per_wing"
        rows = best_feathers(flat, metric=metric, by=by)
        parts.append(f"<h2>Best number of feathers per wing (by {html.escape(metric)})</h2>"
                     "<table border=1 cellpadding=4>"
                     "<tr>" + "".join(f"<th>{html.escape(k)}</th>" for k in rows[0]) + "</tr>"
                     + "".join("<tr>" + "".join(f"<td>{v:.4g}</td>" for v in r.values())
                               + "</tr>" for r in rows) + "</table>"
                     "<p>best: the number of feathers with the largest mean mitigation; knee: "
                     "the smallest number within 95 % of it.</p>" if rows else "")
    if x is not None:
        for m in mnames:
            if flat[m].dtype.kind not in "fi":
                continue
            fig = plot_metric(flat, x, m, hue)
            fig.savefig(out / f"{m}.png", dpi=110)
            fig.savefig(out / f"{m}.svg")
            plt.close(fig)
            parts.append(f"<h2>{html.escape(m)}</h2><img src='{m}.png' alt='{m}'>")
    failed = df[df["status"] != "ok"]
    if len(failed):
        parts.append("<h2>Failed cases</h2><ul>" + "".join(
            f"<li>{html.escape(str(r.get('case_id', '')))}: {html.escape(str(r['message']))}</li>"
            for _, r in failed.iterrows()) + "</ul>")
    path = out / "report.html"
    path.write_text("<!doctype html><meta charset=utf-8><title>" + html.escape(title)
                    + "</title><body style='font-family:sans-serif;max-width:60em'>"
                    + "\n".join(parts) + "</body>", encoding="utf-8")
    return path
