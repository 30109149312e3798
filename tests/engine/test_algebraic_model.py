"""A model without states (a source on a resistor) still simulates: Ohm's law."""

import numpy as np

import featherbond.bondgraph as fb


def test_stateless_source_on_resistor_follows_ohms_law():
    g = fb.BondGraph("ohm")
    g.input("u", 2.0)
    g.add(fb.MSe("S", "u"))
    g.add(fb.R("R", 4.0))
    g.connect("S", "R")
    g.output("i", "R.f")
    m = fb.compile_model(fb.derive(g))
    r = fb.simulate(m, (0.0, 1.0), n_out=5, inputs={"u": "3*t"})
    assert r.status == 0
    np.testing.assert_allclose(r["i"], 3 * r.t / 4.0)
