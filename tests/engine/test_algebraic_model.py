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


def test_t_eval_after_t0_returns_only_the_requested_times():
    from featherbond.bondgraph import examples as ex

    m = fb.compile_model(fb.derive(ex.rc_circuit()))
    r = fb.simulate(m, (0.0, 3.0), t_eval=[1.0, 2.0, 3.0], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(r.t, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(r["v"], np.exp(-r.t), rtol=1e-6)
    audit = fb.energy_audit(m, (0.0, 3.0), t_eval=[1.0, 2.0, 3.0], rtol=1e-10, atol=1e-14)
    assert audit.dissipated[0] == 0.0
    assert audit.max_relative_residual < 1e-6
