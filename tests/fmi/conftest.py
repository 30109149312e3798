"""Fixtures of the FMU tests: a session cache of exported FMUs (each export compiles C, so
a test session compiles each FMU once)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import featherbond.bondgraph as fb
from featherbond.fmi import export_fmu


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fmus")


_CACHE: dict[Any, Path] = {}


@pytest.fixture(scope="session")
def exported(fmu_dir: Path):
    """``exported(key, model, **options)``: the FMU of ``model``, exported once per key."""

    def get(key: str, model: fb.CompiledModel, **kw: Any) -> Path:
        k = (key, tuple(sorted(kw.items())))
        if k not in _CACHE:
            tag = "_".join(f"{a}{b}" for a, b in sorted(kw.items()) if a != "nominals")
            path = fmu_dir / f"{key}_{tag}.fmu"
            export_fmu(model, path, **kw)
            _CACHE[k] = path
        return _CACHE[k]

    return get
