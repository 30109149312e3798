"""Fixtures of the report tests: the one browser check (:mod:`chromium_check`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from chromium_check import CHROMIUM, MISSING, PageCheck, check_page


@pytest.fixture
def browser_check(tmp_path: Path) -> Callable[[Path], PageCheck]:
    """``browser_check(page)`` loads the page in headless Chromium and returns what it
    found; the test is skipped, with the reason, where Chromium is missing."""
    if CHROMIUM is None:
        pytest.skip(MISSING)
    count = iter(range(1000))
    return lambda page: check_page(page, tmp_path / f"profile{next(count)}")
