"""Figures and HTML reports (the only layer that plots).

:func:`reproduce` runs the paper's scenarios (:func:`featherbond.studies.paper.run_paper`)
and writes, into one directory: ``index.html``, every figure as PNG and SVG, a CSV of every
plotted series and ``headline.json``.

Examples
--------
>>> from featherbond.report import reproduce                      # doctest: +SKIP
>>> from featherbond.studies.paper import PaperSetup
>>> out = reproduce(PaperSetup.quick(), "results/quick")
>>> out.headline["mitigation_pct"], out.index
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..studies.paper import PaperResults, PaperSetup, run_paper
from .figures import FIGURES, figure_tables
from .html import write_index
from .kit import FigureCard, ReportError, write_atomic
from .plotkit import save_figure

#: The names ``--only`` accepts: the figures (``sensitivity`` also runs the study).
SECTIONS: tuple[str, ...] = tuple(FIGURES)


@dataclass
class ReproduceOutput:
    """What :func:`reproduce` wrote, and the results behind it."""

    out: Path
    index: Path
    headline_path: Path
    headline: dict[str, Any]
    figures: list[FigureCard]
    results: PaperResults
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return self.results.complete


def reproduce(setup: PaperSetup | None = None, out: str | Path = "results/paper",
              only: Iterable[str] | None = None, progress: bool | None = None,
              log: Callable[[str], None] | None = None, command: str = "",
              single_file: bool = False) -> ReproduceOutput:
    """Run the paper's scenarios and write the report into ``out``.

    Parameters
    ----------
    setup : PaperSetup, optional
        The assumed values (default :class:`PaperSetup()`).
    out : path
        Output directory (created).
    only : names, optional
        Figures to make (from :data:`SECTIONS`); the sensitivity study runs only when
        ``"sensitivity"`` is among them or ``only`` is not given. The headline numbers are
        always computed: they need every scenario anyway.
    progress : bool, optional
        tqdm bar for the sensitivity study (``None``: only on a terminal).
    log : callable, optional
        Receives one line per stage.
    command : str
        The command line, shown in the page's header.
    single_file : bool
        Inline the figures (and every linked file) into ``index.html`` as data URIs, so
        the page can be sent on its own.

    Raises
    ------
    ParameterError
        For an unknown figure name or an inconsistent setup.
    ReportError
        When the page's template fails or a figure's file is missing (no page is written).
    """
    from ..bondgraph.errors import ParameterError

    t_all = time.perf_counter()
    setup = setup or PaperSetup()
    chosen = list(SECTIONS) if only is None else list(dict.fromkeys(only))
    unknown = [c for c in chosen if c not in FIGURES]
    if unknown:
        raise ParameterError(f"unknown figure {unknown[0]!r} for --only; known: "
                             f"{', '.join(SECTIONS)}", parameter="only")
    say = log or (lambda _m: None)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    res = run_paper(setup, sensitivity_study="sensitivity" in chosen, progress=progress,
                    log=say)
    timings = dict(res.timings)
    t0 = time.perf_counter()
    figures: list[FigureCard] = []
    for fid in chosen:
        spec = FIGURES[fid]
        if spec.needs_sensitivity and not res.sensitivity:
            continue
        fig = spec.plot(res)
        figures.append(save_figure(fig, out_dir, fid, figure_tables(res, fid), spec.title))
        fig.clear()
    timings["figures"] = time.perf_counter() - t0
    say(f"figures: {len(figures)} in {timings['figures']:.1f} s")
    headline = res.headline_json()
    headline["figures"] = {f.id: {"title": f.title, "png": f.png, "svg": f.svg, "csv": f.csv}
                           for f in figures}
    timings["total"] = time.perf_counter() - t_all
    headline["timings"] = timings
    headline_path = out_dir / "headline.json"
    t1 = time.perf_counter()
    write_atomic(headline_path, json.dumps(headline, indent=2, allow_nan=False) + "\n")
    index = write_index(res, out_dir, headline, figures, timings, command, single_file)
    timings["write"] = time.perf_counter() - t1
    timings["total"] = time.perf_counter() - t_all
    say(f"report: {index} ({timings['total']:.1f} s in all)")
    return ReproduceOutput(out_dir, index, headline_path, headline, figures, res, timings)


__all__ = ["SECTIONS", "ReportError", "ReproduceOutput", "reproduce"]
