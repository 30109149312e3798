"""The figure helper shared by every report.

* :class:`Series`: one plotted series with the status of the run it comes from.
* :func:`new_figure`: a :class:`~matplotlib.figure.Figure` in the house style, built
  without pyplot (no GUI backend, nothing shown).
* :func:`draw`: a series drawn up to its last point; a run that stopped early ends in a
  cross labelled with its status. :func:`mark_incomplete` adds a red banner and keeps the
  intended time span on the axis, so the truncation shows.
* :func:`series_table`: the plotted series as one table (a column per series).
* :func:`save_figure`: PNG, SVG and a CSV of each table, written atomically, after
  :func:`check_units` made sure every axis with data is labelled with its unit.
"""

from __future__ import annotations

import io
import re
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FixedFormatter, NullFormatter

from .kit import FigureCard, ReportError, write_atomic

C_GMS = "#1f5fa8"
C_NO_GMS = "#c0392b"
C_FREE = "#7f8c8d"
C_SERIES = ("#0b7a5a", "#e08e0b", "#7b4ea3", "#2c3e50", "#b03a77", "#5d6d7e")
C_PAPER = "#444444"
C_BAD = "#b00020"

_UNIT = re.compile(r"\([^()]+\)|\[[^\[\]]+\]")


@dataclass
class Series:
    """One plotted series and the run it came from (``status`` 0: finished)."""

    label: str
    column: str
    t: np.ndarray
    y: np.ndarray
    color: str
    status: int = 0
    status_text: str = "ok"
    t_end: float | None = None
    linestyle: str = "-"

    @property
    def complete(self) -> bool:
        return self.status == 0

    @property
    def stop_label(self) -> str:
        """Empty for a complete run, else its status and where it stopped."""
        if self.complete:
            return ""
        t_stop = float(self.t[-1]) if self.t.size else float("nan")
        return f"{self.status_text}: stopped at t = {t_stop:.3g} s"


def style(ax: Axes) -> None:
    """The house style of an axis: light grid, no top and right spines."""
    ax.grid(True, alpha=0.3, linewidth=0.6)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def new_figure(rows: int = 1, cols: int = 1, size: tuple[float, float] = (7.5, 4.2),
               **kw: Any) -> tuple[Figure, np.ndarray]:
    """A figure and its axes (always a 2-D array) in the house style."""
    fig = Figure(figsize=size, layout="constrained")
    axes: np.ndarray = fig.subplots(rows, cols, squeeze=False, **kw)
    for ax in axes.flat:
        style(ax)
    return fig, axes


def draw(ax: Axes, s: Series, lw: float = 1.6) -> None:
    """Plot ``s`` to its last point; an incomplete run ends in a cross with its status."""
    label = s.label + (f" [{s.stop_label}]" if not s.complete else "")
    if s.t.size:
        ax.plot(s.t, s.y, color=s.color, lw=lw, ls=s.linestyle, label=label)
    if not s.complete and s.t.size:
        ax.plot([s.t[-1]], [s.y[-1]], marker="X", ms=10, color=s.color,
                mec="black", mew=0.8, ls="none", zorder=5)
        ax.annotate(s.stop_label, (s.t[-1], s.y[-1]), xytext=(8, 8),
                    textcoords="offset points", fontsize=8, color=s.color,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": s.color})


def mark_incomplete(fig: Figure, series: Sequence[Series]) -> None:
    """A red banner naming every incomplete run, and the intended time span on every axis
    (so a truncated curve visibly stops short)."""
    bad = [s for s in series if not s.complete]
    if bad:
        text = "incomplete runs: " + "; ".join(
            f"{s.label.split(' (')[0].split(',')[0]}: {s.stop_label}" for s in bad)
        fig.suptitle("\n".join(textwrap.wrap(text, 110)), color=C_BAD, fontsize=9)
    t_end = max((s.t_end for s in series if s.t_end is not None), default=None)
    if t_end:
        for ax in fig.axes:
            ax.set_xlim(-0.01 * t_end, 1.01 * t_end)


def legend(ax: Axes, **kw: Any) -> None:
    ax.legend(fontsize=8, frameon=False, **kw)


def series_table(series: Sequence[Series], index: str = "t_s") -> pd.DataFrame:
    """The series side by side on the union of their times (a run that stopped early
    leaves its cells empty after its last point)."""
    cols = [pd.Series(s.y, index=pd.Index(s.t, name=index), name=s.column) for s in series]
    return pd.concat(cols, axis=1, join="outer").sort_index()


def _categorical(axis: Any) -> bool:
    """Tick labels that are names, not numbers (a linear axis with text ticks)."""
    fmt = axis.get_major_formatter()
    if isinstance(fmt, (FixedFormatter, NullFormatter)):
        return True
    if axis.get_scale() != "linear":
        return False
    labels = [t for t in fmt.format_ticks(list(axis.get_ticklocs())) if t.strip()]
    def numeric(t: str) -> bool:
        try:
            float(t.replace("\u2212", "-"))
        except ValueError:
            return False
        return True
    return bool(labels) and not all(numeric(t) for t in labels)


def check_units(fig: Figure, name: str) -> None:
    """Every axis that shows data is labelled with a unit, in parentheses or brackets
    (a shared axis may take its label from a sibling; a categorical axis needs none).

    Raises
    ------
    ReportError
        Naming the figure and the axis without a unit.
    """
    for k, ax in enumerate(fig.axes):
        if not ax.has_data():
            continue
        for which, shared in (("x", ax.get_shared_x_axes()), ("y", ax.get_shared_y_axes())):
            axis = ax.xaxis if which == "x" else ax.yaxis
            if _categorical(axis):
                continue
            labels = [a.xaxis.get_label_text() if which == "x" else a.yaxis.get_label_text()
                      for a in shared.get_siblings(ax)]
            if not any(_UNIT.search(t) for t in labels):
                raise ReportError(f"figure {name!r}: the {which} axis of panel {k + 1} "
                                  f"({ax.get_title(loc='left') or 'untitled'}) has no unit "
                                  f"(label {axis.get_label_text()!r})", figure=name)


def save_figure(fig: Figure, out_dir: str | Path, stem: str,
                tables: Mapping[str, pd.DataFrame] | None = None, title: str = "",
                dpi: int = 120) -> FigureCard:
    """Write ``stem.png``, ``stem.svg`` and one CSV per table (by file stem), each
    atomically; returns the figure's card (no caption yet).

    Raises
    ------
    ReportError
        When an axis has no unit (nothing is written then).
    """
    check_units(fig, stem)
    out = Path(out_dir)
    for ext, kw in (("png", {"dpi": dpi, "metadata": {"Software": "featherbond"}}),
                    ("svg", {"metadata": {"Date": None}})):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, **kw)
        write_atomic(out / f"{stem}.{ext}", buf.getvalue())
    csv = []
    for name, df in (tables or {}).items():
        write_atomic(out / f"{name}.csv", df.to_csv(index=df.index.name is not None))
        csv.append(f"{name}.csv")
    return FigureCard(stem, title or stem, f"{stem}.png", f"{stem}.svg", csv)


__all__ = ["C_BAD", "C_FREE", "C_GMS", "C_NO_GMS", "C_PAPER", "C_SERIES", "Series",
           "check_units", "draw", "legend", "mark_incomplete", "new_figure", "save_figure",
           "series_table", "style"]
