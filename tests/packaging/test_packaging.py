"""What the wheel must carry, checked without building it (``.ci/run`` builds it, checks
it with twine, check-wheel-contents and ``.ci/check_dist.py`` and runs it installed)."""

from __future__ import annotations

import fnmatch
import subprocess
import sys
import tomllib
from pathlib import Path

import featherbond

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"


def _package_data_patterns() -> dict[str, list[str]]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return config["tool"]["setuptools"]["package-data"]


def _matches(path: Path, patterns: dict[str, list[str]]) -> bool:
    """Whether setuptools' package-data ships ``path`` (a file under src/featherbond):
    a pattern of its own package or of ``"*"`` (any package), relative to that package."""
    for parent in path.parents:
        if parent == SRC:
            break
        if not (parent / "__init__.py").is_file():
            continue
        package = ".".join(parent.relative_to(SRC).parts)
        rel = path.relative_to(parent).as_posix()
        for pattern in patterns.get(package, []) + patterns.get("*", []):
            if fnmatch.fnmatch(rel, pattern):
                return True
    return False


def test_every_data_file_under_src_is_named_by_package_data() -> None:
    patterns = _package_data_patterns()
    data = [p for p in (SRC / "featherbond").rglob("*")
            if p.is_file() and p.suffix not in {".py", ".pyc"} and "__pycache__" not in p.parts]
    assert any(p.name == "smartbird.toml" for p in data)
    missing = [p.relative_to(ROOT).as_posix() for p in data if not _matches(p, patterns)]
    assert not missing, f"not in [tool.setuptools.package-data]: {missing}"


def test_the_package_data_check_rejects_a_file_outside_the_patterns() -> None:
    path = SRC / "featherbond" / "uav" / "tables" / "x.csv"  # need not exist
    assert not _matches(path, _package_data_patterns())
    assert _matches(SRC / "featherbond" / "uav" / "data" / "x.csv", _package_data_patterns())
    assert _matches(SRC / "featherbond" / "report" / "templates" / "base.html",
                    _package_data_patterns())


def test_python_m_featherbond_is_the_command_line() -> None:
    run = subprocess.run([sys.executable, "-m", "featherbond", "--version"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert featherbond.__version__ in run.stdout
    bad = subprocess.run([sys.executable, "-m", "featherbond", "no-such-command"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert "no-such-command" in bad.stderr
