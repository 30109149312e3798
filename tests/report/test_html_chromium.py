"""The report opens in a real browser and every figure decodes (headless Chromium).

``index.html`` carries a small onload script that writes into the page (element
``#img-check``) how many images it has and how many failed to decode
(``naturalWidth == 0``); Chromium's ``--dump-dom`` prints the DOM after the load event.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from featherbond.report import ReproduceOutput, reproduce
from featherbond.studies.paper import PaperSetup

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="Chromium is not installed (apt-get install chromium): cannot check that the "
           "report's images load in a browser")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--disable-extensions", "--disable-dev-shm-usage", "--mute-audio",
         "--virtual-time-budget=15000"]


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> ReproduceOutput:
    setup = PaperSetup.quick(sensitivity_keys=("feather.area_fraction",),
                             sensitivity_steps=(0.5,))
    return reproduce(setup, tmp_path_factory.mktemp("html"), progress=False)


def _dump_dom(page: Path, profile: Path) -> str:
    assert CHROMIUM is not None
    cmd = [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--dump-dom", page.as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    assert proc.returncode == 0, f"chromium failed ({proc.returncode}): {proc.stderr[-2000:]}"
    return proc.stdout


def _check(dom: str) -> dict[str, str]:
    m = re.search(r'<p id="img-check"([^>]*)>([^<]*)</p>', dom)
    assert m, "the page's image check did not run (no #img-check element in the DOM)"
    attrs = dict(re.findall(r'(data-[a-z]+)="([^"]*)"', m.group(1)))
    attrs["text"] = m.group(2)
    return attrs


def test_every_image_of_the_report_loads_in_headless_chromium(report: ReproduceOutput,
                                                             tmp_path: Path) -> None:
    dom = _dump_dom(report.index, tmp_path / "profile")
    check = _check(dom)
    assert check.get("data-ok") == "true", check
    assert check["data-failed"] == "0"
    assert int(check["data-total"]) == len(report.figures) == 8


def test_a_missing_image_is_detected_by_the_same_check(report: ReproduceOutput,
                                                      tmp_path: Path) -> None:
    """The check is not vacuous: a copy of the report with one PNG removed fails it."""
    copy = tmp_path / "copy"
    shutil.copytree(report.out, copy)
    (copy / report.figures[0].png).unlink()
    check = _check(_dump_dom(copy / "index.html", tmp_path / "profile"))
    assert check.get("data-ok") == "false", check
    assert check["data-failed"] == "1"
    assert report.figures[0].png in check["text"]
