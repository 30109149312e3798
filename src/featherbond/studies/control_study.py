"""The controllers' comparison: configurations x gust amplitudes on the Dask sweeps.

:func:`run_comparison` writes a study file (``OUT/comparison.toml``, the case function
:func:`featherbond.studies.control_case.control_case`) and runs it with
:func:`~featherbond.studies.runner.run_study` (resumable: rerunning skips the cases that
have a record). :func:`comparison_table` reads the results back, one row per case, with
each configuration's reductions against ``no_gms`` at the same amplitude.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..control import CONFIGURATIONS
from .control_case import METRICS
from .runner import SweepSummary, run_study

#: the authors' vertical gusts 0-20 m/s and the paper's 25 m/s
AMPLITUDES = (1.0, 5.0, 10.0, 15.0, 20.0, 25.0)


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def comparison_file(out: Path, *, controller: str | None = None,
                    amplitudes: Sequence[float] = AMPLITUDES,
                    configs: Sequence[str] = CONFIGURATIONS,
                    fixed: Mapping[str, Any] | None = None) -> Path:
    """Write the comparison's study file and return its path."""
    out.mkdir(parents=True, exist_ok=True)
    lines = ["[study]", 'name = "control_comparison"',
             'case = "featherbond.studies.control_case:control_case"',
             "metrics = [" + ", ".join(f'"{m}"' for m in METRICS) + "]",
             'description = "gust-load alleviation: configurations x 1-cosine gust amplitudes"',
             "", "[fixed]"]
    fx = dict(fixed or {})
    if controller:
        fx["controller"] = str(Path(controller).resolve())
    for k, v in fx.items():
        lines.append(f'"{k}" = {_toml_value(v)}')
    lines += ["", "[vary]",
              "config = [" + ", ".join(f'"{c}"' for c in configs) + "]",
              "amplitude = [" + ", ".join(repr(float(a)) for a in amplitudes) + "]", ""]
    path = out / "comparison.toml"
    path.write_text("\n".join(lines))
    return path


def run_comparison(out: str | Path, *, controller: str | None = None,
                   amplitudes: Sequence[float] = AMPLITUDES,
                   configs: Sequence[str] = CONFIGURATIONS,
                   fixed: Mapping[str, Any] | None = None, n_workers: int = 2,
                   scheduler: Any = None, progress: bool = False) -> SweepSummary:
    """Run the comparison into ``OUT/comparison/`` (see the module docstring)."""
    out = Path(out)
    path = comparison_file(out, controller=controller, amplitudes=amplitudes,
                           configs=configs, fixed=fixed)
    return run_study(path, out / "comparison", scheduler=scheduler, n_workers=n_workers,
                     progress=progress)


def comparison_table(results: str | Path) -> pd.DataFrame:
    """The comparison's results (``results.parquet``) with, per row, the reductions
    against ``no_gms`` at the same amplitude: ``load_reduction_pct`` (root load peak),
    ``z_reduction_pct``, ``load_factor_reduction_pct``."""
    df = pd.read_parquet(results)
    keep = [c for c in ("config", "amplitude", "status", *METRICS, "error") if c in df.columns]
    df = df[keep].copy()
    base = df[df["config"] == "no_gms"].set_index("amplitude")
    for col, src in (("load_reduction_pct", "root_load_peak_Nm"),
                     ("z_reduction_pct", "deviation_z_m"),
                     ("load_factor_reduction_pct", "load_factor_peak")):
        if src not in df.columns:
            continue
        ref = df["amplitude"].map(base[src]) if len(base) else float("nan")
        df[col] = 100.0 * (1.0 - df[src] / ref)
    order = {c: i for i, c in enumerate(CONFIGURATIONS)}
    df["_o"] = df["config"].map(order)
    return df.sort_values(["_o", "amplitude"]).drop(columns="_o").reset_index(drop=True)
