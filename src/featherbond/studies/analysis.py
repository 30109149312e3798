"""Post-processing of sweep tables (no plotting here: see :mod:`featherbond.report`)."""

from __future__ import annotations

from typing import Any

import numpy as np


def best_feathers(df: Any, metric: str = "mitigation_pct", by: str = "gust_amplitude",
                  fraction: float = 0.95) -> list[dict[str, float]]:
    """The answer to "how many feathers per wing?" for each value of ``by``.

    For each group: the number of feathers with the largest ``metric`` (``best``), the
    smallest number reaching ``fraction`` of that value (``knee``: more feathers than
    this buy little), and the metric at both. Failed cases are ignored.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep table with columns ``feathers_per_wing``, ``metric``, ``status``.
    """
    ok = df[df["status"] == "ok"] if "status" in df else df
    rows: list[dict[str, float]] = []
    groups = ok.groupby(by) if by in ok and by != "feathers_per_wing" else [(np.nan, ok)]
    for key, grp in groups:
        g = grp.groupby("feathers_per_wing")[metric].mean().sort_index()
        if g.empty:
            continue
        best_n = int(g.idxmax())
        best = float(g.max())
        knee_n = int(g[g >= fraction * best].index.min()) if best > 0 else best_n
        rows.append({by: float(key), "best_feathers": best_n, f"best_{metric}": best,
                     "knee_feathers": knee_n, f"knee_{metric}": float(g[knee_n])})
    return rows
