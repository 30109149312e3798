"""Printable equations: the SymPy form of a small graph equals the hand-written one."""

from __future__ import annotations

import sympy as sp

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex


def test_series_rlc_sympy_equations_equal_hand_derivation():
    s = fb.derive(ex.rlc_series())
    f, y = s.to_sympy()
    p, q = sp.Symbol("p_L"), sp.Symbol("q_C")
    V, R, L, C = (sp.Symbol(n) for n in ("V.effort", "R.resistance", "L.inertance",
                                          "C.capacitance"))
    assert s.states == ["p_L", "q_C"]
    assert sp.simplify(f[0] - (V - R * p / L - q / C)) == 0
    assert sp.simplify(f[1] - p / L) == 0
    assert sp.simplify(y[0] - p / L) == 0


def test_latex_names_every_state_and_output():
    text = fb.derive(ex.rc_circuit()).latex()
    assert r"\dot{\mathrm{q\_C}}" in text
    assert r"\mathrm{v}" in text
    assert r"\frac" in text
