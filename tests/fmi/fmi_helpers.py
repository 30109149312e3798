"""Shared pieces of the FMU tests; importing this skips the importing module when FMPy or
a C compiler is missing."""

from __future__ import annotations

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.fmi import find_compiler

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


def close(a: np.ndarray, b: np.ndarray, rtol: float = 1e-5) -> None:
    """``a`` matches ``b`` within ``rtol`` relative to each signal's own peak."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(float(np.max(np.abs(b))), 1e-300)
    np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * scale)
