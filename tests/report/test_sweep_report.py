"""The sweep report: one plot per metric and the best number of feathers."""

from __future__ import annotations

import pandas as pd

from featherbond.report.sweep import write_sweep_report


def test_sweep_report_has_plots_and_best_feathers(tmp_path):
    df = pd.DataFrame({"feathers_per_wing": [1, 2, 4, 1, 2, 4],
                       "gust_amplitude": [25.0] * 3 + [15.0] * 3,
                       "mitigation_pct": [10.0, 14.0, 12.0, 5.0, 6.0, 9.0],
                       "gms_energy_J": [3.0, 2.0, 1.0, 1.5, 1.0, 0.5],
                       "status": ["ok"] * 5 + ["failed"], "message": [""] * 5 + ["diverged"]})
    page = write_sweep_report(df, tmp_path, ["feathers_per_wing", "gust_amplitude"],
                              ["mitigation_pct", "gms_energy_J"], "feathers")
    text = page.read_text()
    assert (tmp_path / "mitigation_pct.png").stat().st_size > 1000
    assert (tmp_path / "gms_energy_J.svg").exists()
    assert "Best number of feathers per wing" in text
    assert "diverged" in text  # the failed case is listed with its message
    # 25 m/s: best 2 feathers (14 %); 15 m/s: the failed 4-feather case is ignored -> 2
    from featherbond.studies.analysis import best_feathers

    best = {r["gust_amplitude"]: r["best_feathers"] for r in best_feathers(df)}
    assert best == {15.0: 2, 25.0: 2}
    assert "<td>2</td>" in text
