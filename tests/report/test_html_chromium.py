"""The reproduction's page passes the browser check (headless Chromium, see
:mod:`chromium_check`), and the check is not vacuous: a missing image, a broken link and a
script error are each caught."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from featherbond.report import ReproduceOutput, reproduce
from featherbond.report.html import write_index
from featherbond.studies.paper import PaperSetup


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> ReproduceOutput:
    setup = PaperSetup.quick(sensitivity_keys=("feather.area_fraction",),
                             sensitivity_steps=(0.5,))
    return reproduce(setup, tmp_path_factory.mktemp("html"), progress=False)


def _copy(report: ReproduceOutput, tmp_path: Path) -> Path:
    copy = tmp_path / "copy"
    shutil.copytree(report.out, copy)
    return copy


def test_reproduce_page_passes_the_browser_check(report: ReproduceOutput,
                                                 browser_check) -> None:
    check = browser_check(report.index)
    assert check.image_check_ran, "the page's image check did not run"
    assert check.images == len(report.figures) == 8
    assert check.failed_images == [] and check.console == [], check
    assert check.broken_links == [] and check.external == [], check
    # every figure links its SVG and CSVs, the nav its sections, the footer the files
    assert check.links >= 8 * 3 + 8


def test_single_file_page_passes_the_browser_check_on_its_own(report: ReproduceOutput,
                                                              tmp_path: Path,
                                                              browser_check) -> None:
    work = _copy(report, tmp_path)
    page = write_index(report.results, work, report.headline, report.figures,
                       report.timings, single_file=True)
    alone = tmp_path / "mailed" / "report.html"
    alone.parent.mkdir()
    shutil.move(page, alone)  # nothing else next to it
    check = browser_check(alone)
    assert check.images == 8 and check.failed_images == [], check
    assert check.console == [] and check.broken_links == [] and check.external == [], check


def test_a_missing_image_is_caught_by_the_browser_check(report: ReproduceOutput,
                                                        tmp_path: Path, browser_check) -> None:
    copy = _copy(report, tmp_path)
    (copy / report.figures[0].png).unlink()
    check = browser_check(copy / "index.html")
    assert check.failed_images == [report.figures[0].png]
    assert report.figures[0].png in check.broken_links
    assert not check.ok


def test_a_broken_anchor_and_a_script_error_are_caught_by_the_browser_check(
        report: ReproduceOutput, tmp_path: Path, browser_check) -> None:
    copy = _copy(report, tmp_path)
    page = copy / "index.html"
    text = page.read_text(encoding="utf-8")
    assert 'href="#sizes"' in text
    text = text.replace('href="#sizes"', 'href="#nowhere"', 1)
    text = text.replace("</body>", "<script>noSuchFunction();</script></body>")
    page.write_text(text, encoding="utf-8")
    check = browser_check(page)
    assert check.broken_links == ["#nowhere"]
    assert len(check.console) == 1 and "noSuchFunction" in check.console[0]
    assert check.failed_images == [] and not check.ok
