"""Shared pieces of the FMU tests: skip without a C compiler or FMPy, and a cache of
exported FMUs (each export compiles C; a test session compiles each FMU once)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.fmi import export_fmu, find_compiler

fmpy = pytest.importorskip("fmpy", reason="FMPy is not installed (pip install -e '.[fmi]')")

if find_compiler() is None:
    pytest.skip("no C compiler (cc, gcc or clang, or $CC): FMU export cannot compile",
                allow_module_level=True)


def compiled(graph: fb.BondGraph) -> fb.CompiledModel:
    return fb.compile_model(fb.derive(graph))


def driven_rl(r: float = 2.0, l_: float = 0.5) -> fb.BondGraph:
    """An inductor and a resistor driven by an input voltage ``V``:
    ``i' = (V - R i) / L``; after a step to ``V`` at ``t0``,
    ``i = V/R (1 - exp(-R (t - t0) / L))``."""
    g = fb.BondGraph("rl")
    g.input("V", 0.0, unit="V")
    g.add(fb.MSe("src", input="V"))
    g.add(fb.One("J"))
    g.add(fb.R("R", r))
    g.add(fb.I("L", l_))
    g.connect("src", "J")
    g.connect("J", "R")
    g.connect("J", "L")
    g.output("i", "L.f")
    return g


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


def close(a: np.ndarray, b: np.ndarray, rtol: float = 1e-5) -> None:
    """``a`` matches ``b`` within ``rtol`` relative to each signal's own peak."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(float(np.max(np.abs(b))), 1e-300)
    np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * scale)
