"""The ``featherbond control`` page passes the browser check (headless Chromium) and
shows a diverged comparison row as such."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from featherbond.cli import main
from featherbond.report.control import write_control_report


@pytest.fixture(scope="module")
def control_page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("control")
    ctl = out / "small.toml"
    ctl.write_text("[design_point]\nfeathers_per_wing = 1\nstrips = 2\n"
                   "[digital]\nsample_rate_Hz = 100.0\n")
    rc = main(["control", "--out", str(out / "page"), "--design", "h2", "--controller",
               str(ctl), "--amplitudes", "5", "--scheduler", "serial", "--no-robustness"])
    assert rc == 0
    return out / "page"


def test_control_page_passes_the_browser_check(control_page: Path, browser_check) -> None:
    check = browser_check(control_page / "index.html")
    assert check.image_check_ran, "the page's image check did not run"
    assert check.images == 2  # the load reduction and the root-load history
    assert check.failed_images == [] and check.console == [], check
    assert check.broken_links == [] and check.external == [], check


def test_a_diverged_row_is_shown_as_diverged(control_page: Path, tmp_path: Path) -> None:
    data = json.loads((control_page / "control.json").read_text())
    row = next(r for r in data["comparison"] if r["config"] == "h2")
    row["ok"], row["status"] = 0.0, "ok"
    (tmp_path / "control.json").write_text(json.dumps(data))
    out = write_control_report(data, {}, tmp_path)
    html = out.read_text(encoding="utf-8")
    assert "diverged/failed" in html
