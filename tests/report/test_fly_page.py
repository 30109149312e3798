"""The ``featherbond fly`` page passes the browser check (headless Chromium, see
:mod:`chromium_check`) with a swept gust front's figures, and a failed trim is shown on
it as failed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from featherbond.cli import main

SMALL = ["--strips", "2", "--lag", "none", "--t-end", "1.0"]


@pytest.fixture(scope="module")
def front_page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fly_front")
    rc = main(["fly", "--out", str(out), "--feathers-per-wing", "1", "--gust-kind", "front",
               "--gust", "1.5", "--sweep-deg", "30", *SMALL])
    assert rc == 0
    return out


def test_fly_page_with_a_swept_front_passes_the_browser_check(front_page: Path,
                                                              browser_check) -> None:
    check = browser_check(front_page / "index.html")
    assert check.image_check_ran, "the page's image check did not run"
    assert check.images == 3  # z deviation, roll, load factor
    assert check.failed_images == [] and check.console == [], check
    assert check.broken_links == [] and check.external == [], check


def test_fly_page_names_the_front_and_shows_each_gust_figure_with_and_without_gms(
        front_page: Path) -> None:
    html = (front_page / "index.html").read_text(encoding="utf-8")
    assert "front 1.5 m/s over 2 m, sweep 30 deg" in html
    for stem in ("gust_dz", "gust_roll", "gust_load_factor"):
        assert f'src="{stem}.png"' in html or f"{stem}.png" in html
        header = (front_page / f"{stem}.csv").read_text(encoding="utf-8").splitlines()[0]
        assert "with_gms" in header and "without_gms" in header, header
    d = json.loads((front_page / "flight.json").read_text())
    assert d["gust"]["kind"] == "front" and d["gust"]["sweep_deg"] == 30.0
    assert d["gust"]["with_gms"]["roll_rad"] > 1e-2


@pytest.fixture(scope="module")
def failed_page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fly_stall")
    rc = main(["fly", "--out", str(out), "--feathers-per-wing", "0", "--speed", "3",
               "--gust-kind", "dryden", *SMALL])
    assert rc == 1
    return out


def test_fly_page_shows_a_failed_trim_as_failed(failed_page: Path) -> None:
    html = (failed_page / "index.html").read_text(encoding="utf-8")
    assert "not run: no trim or orbit to start from" in html
    trim_table = html.split("Gliding trim")[1].split("</table>")[0]
    assert "stalled" in trim_table or "max_iterations" in trim_table
    assert ">converged<" not in trim_table


def test_fly_page_of_a_failed_trim_passes_the_browser_check(failed_page: Path,
                                                            browser_check) -> None:
    check = browser_check(failed_page / "index.html")
    assert check.image_check_ran and check.images == 0, check
    assert check.console == [] and check.broken_links == [] and check.external == [], check
