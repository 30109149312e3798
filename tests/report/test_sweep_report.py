"""The sweep report: one plot per metric (PNG, SVG, CSV of its lines, units on the axes),
the best number of feathers, the failed cases; the browser check; single-file pages."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from pagefacts import page_facts, table_rows

from featherbond.report.sweep import metric_table, plot_metric, unit_of, write_sweep_report
from featherbond.studies.analysis import best_feathers

BEFORE = json.loads((Path(__file__).parent / "data" / "before_kit.json").read_text("utf-8"))
PARAMS = ["feathers_per_wing", "gust_amplitude"]
METRICS = ["mitigation_pct", "gms_energy_J"]


@pytest.fixture
def df() -> pd.DataFrame:
    return pd.DataFrame({"feathers_per_wing": [1, 2, 4, 1, 2, 4],
                         "gust_amplitude": [25.0] * 3 + [15.0] * 3,
                         "mitigation_pct": [10.0, 14.0, 12.0, 5.0, 6.0, 9.0],
                         "gms_energy_J": [3.0, 2.0, 1.0, 1.5, 1.0, 0.5],
                         "status": ["ok"] * 5 + ["failed"],
                         "message": [""] * 5 + ["diverged"]})


def test_sweep_report_has_plots_and_best_feathers(df: pd.DataFrame, tmp_path: Path) -> None:
    page = write_sweep_report(df, tmp_path, PARAMS, METRICS, "feathers")
    text = page.read_text(encoding="utf-8")
    assert (tmp_path / "mitigation_pct.png").stat().st_size > 1000
    assert (tmp_path / "gms_energy_J.svg").exists()
    assert "Best number of feathers per wing (by mitigation_pct)" in text
    # 25 m/s: best 2 feathers (14 %); 15 m/s: the failed 4-feather case is ignored -> 2
    best = {r["gust_amplitude"]: r["best_feathers"] for r in best_feathers(df)}
    assert best == {15.0: 2, 25.0: 2}
    rows = table_rows(text, "best")
    assert [r[:2] for r in rows] == [["15", "2"], ["25", "2"]]
    failed = table_rows(text, "failed")
    assert len(failed) == 1 and failed[0][1] == "diverged"  # listed with its message
    assert "6 cases; 5 ok, 1 failed." in text


def test_sweep_page_keeps_every_number_image_and_link_of_the_page_before_the_kit(
        df: pd.DataFrame, tmp_path: Path) -> None:
    before = BEFORE["sweep"]["facts"]
    now = page_facts(write_sweep_report(df, tmp_path, PARAMS, METRICS, "feathers")
                     .read_text(encoding="utf-8"))
    shown = {n for k, v in now.items() if k.startswith("numbers:") for n in v}
    assert set(before["numbers:page"]) <= shown
    assert set(before["images"]) == set(now["images"])
    assert set(before["links"]) <= set(now["links"])


def test_each_sweep_figure_has_its_svg_and_the_csv_of_its_lines(df: pd.DataFrame,
                                                                tmp_path: Path) -> None:
    write_sweep_report(df, tmp_path, PARAMS, METRICS, "feathers")
    csv = pd.read_csv(tmp_path / "mitigation_pct.csv", index_col=0)
    assert csv.index.name == "feathers_per_wing"
    col25 = "mitigation_pct (gust_amplitude = 25)"
    col15 = "mitigation_pct (gust_amplitude = 15)"
    assert csv[col25].tolist() == [10.0, 14.0, 12.0]
    assert csv[col15].dropna().tolist() == [5.0, 6.0]  # the failed 4-feather case is left out
    text = (tmp_path / "report.html").read_text(encoding="utf-8")
    for m in METRICS:
        assert f'href="{m}.svg"' in text and f'href="{m}.csv"' in text


def test_sweep_axes_carry_units(df: pd.DataFrame) -> None:
    fig = plot_metric(df, "feathers_per_wing", "gms_energy_J", "gust_amplitude")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "feathers_per_wing (count)"
    assert ax.get_ylabel() == "gms_energy_J (J)"
    assert [unit_of(n) for n in ("peak_load_N", "mitigation_pct", "peak_z_m", "mystery")] == [
        "N", "%", "m", "unit not stated"]


def test_metric_table_ignores_failed_cases_and_averages_repeats() -> None:
    df = pd.DataFrame({"n": [1, 1, 2, 2], "y": [1.0, 3.0, 5.0, 100.0],
                       "status": ["ok", "ok", "ok", "failed"]})
    assert metric_table(df, "n", "y")["y"].tolist() == [2.0, 5.0]


def test_sweep_page_passes_the_browser_check(df: pd.DataFrame, tmp_path: Path,
                                             browser_check) -> None:
    page = write_sweep_report(df, tmp_path / "out", PARAMS, METRICS, "feathers")
    check = browser_check(page)
    assert check.images == 2 and check.failed_images == [], check
    assert check.console == [] and check.broken_links == [] and check.external == [], check


def test_single_file_sweep_page_passes_the_browser_check_alone(df: pd.DataFrame,
                                                               tmp_path: Path,
                                                               browser_check) -> None:
    page = write_sweep_report(df, tmp_path / "out", PARAMS, METRICS, "feathers",
                              single_file=True)
    alone = tmp_path / "mailed" / "report.html"
    alone.parent.mkdir()
    shutil.move(page, alone)
    text = alone.read_text(encoding="utf-8")
    assert text.count('<img src="data:image/png;base64,') == 2
    check = browser_check(alone)
    assert check.images == 2 and check.failed_images == [], check
    assert check.console == [] and check.broken_links == [] and check.external == [], check


def test_sweep_header_shows_the_command_and_total_time(df: pd.DataFrame,
                                                      tmp_path: Path) -> None:
    page = write_sweep_report(df, tmp_path, PARAMS, METRICS, "feathers",
                              command="featherbond sweep feathers.toml",
                              timings={"run": 10.0, "total": 12.5})
    header = page.read_text(encoding="utf-8").split("</header>")[0]
    assert "total 12.5 s" in header and "<code>featherbond sweep feathers.toml</code>" in header
    assert "6 cases" in header and "varied: feathers_per_wing, gust_amplitude" in header
