"""The gust-load alleviation designs on the linearized gliding trim."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from featherbond.control import ControlDesignError, design_plant, load_spec
from featherbond.control.analysis import linear_facts, sampled_max_abs
from featherbond.control.design import (
    closed_loop_max_real,
    dryden_filter,
    generalized_plant,
    h2_norm,
    lqr_cost,
    margins,
)
from featherbond.gusts.turbulence import dryden_psd


def test_dryden_forming_filter_matches_the_dryden_psd():
    """|H(j w)|^2 of the forming filter is pi times the one-sided Dryden PSD."""
    sigma, length, speed = 2.0, 10.0, 8.0
    ag, bg, cg = dryden_filter(sigma, length, speed)
    w = np.logspace(-2, 2, 50)
    h = np.array([(cg @ np.linalg.solve(1j * x * np.eye(2) - ag, bg))[0, 0] for x in w])
    np.testing.assert_allclose(np.abs(h) ** 2, math.pi * dryden_psd("w", w, sigma, length, speed),
                               rtol=1e-10)


def test_the_trim_holds_the_feathers_part_open_by_their_bias(small_plant):
    p = small_plant
    o = p.vehicle.system.outputs
    y = p.model.output(p.trim.x, p.trim.u)
    x_open = p.vehicle.params["feather.full_open_deflection"]
    for n in o:
        if n.endswith(".deflection"):
            # the bias deflection (0.3 of full open) plus what the glide's air adds
            assert 0.28 * x_open < y[o.index(n)] < 0.5 * x_open
    assert p.trim.residual < 1e-8
    assert p.bias_power_W > 0


def test_the_reduction_removes_only_unreached_modes(small_plant):
    """The minimal realization has the same transfer from u to y as the kept states (the
    2 conserved quantities per feather and the idle motors removed), to the staircase
    algorithm's accuracy on this stiff model (about 1e-4 of the largest entry)."""
    p = small_plant
    lin = p.linear
    from featherbond.flight.trim import FREE

    keep = [i for i, s in enumerate(lin.states) if s not in FREE and not s.startswith("x_mech_")]
    iu = [lin.inputs.index(n) for n in p.inputs]
    iy = [lin.outputs.index(n) for n in p.measured]
    A = lin.A[np.ix_(keep, keep)]
    B = lin.B[np.ix_(keep, iu)]
    C = lin.C[np.ix_(iy, keep)]
    for w in (0.3, 3.0, 30.0):
        full = C @ np.linalg.solve(1j * w * np.eye(len(keep)) - A, B)
        red = p.Cy @ np.linalg.solve(1j * w * np.eye(p.n_states) - p.A, p.Bu)
        ref = full + lin.D[np.ix_(iy, iu)]
        assert np.abs(red + p.Dyu - ref).max() < 1e-3 * np.abs(ref).max()
    assert p.n_minimal < p.n_kept


def test_the_passive_glider_has_an_unstable_spiral_the_designs_stabilise(small_plant,
                                                                         small_designs):
    assert closed_loop_max_real(small_plant, None) > 0.05
    for name, d in small_designs.items():
        assert closed_loop_max_real(small_plant, d) < 0, name


def test_every_design_is_stable_when_sampled(small_plant, small_designs):
    for name, d in small_designs.items():
        assert sampled_max_abs(small_plant, d) < 1.0, name


def test_lqr_cost_of_the_lqr_design_is_below_the_passive_loops(small_plant, small_designs):
    """From a gust impulse (x0 = Bw, symmetric: the passive loop's unstable spiral is not
    excited), the LQR's infinite-horizon optimum x0' P x0 is below the passive loop's cost
    over 20 s (a lower bound of its infinite-horizon cost)."""
    p, d = small_plant, small_designs["lqr"]
    x0 = p.Bw.ravel()
    j_lqr = float(x0 @ d.info["P"] @ x0)
    np.testing.assert_allclose(lqr_cost(p, x0, d, t_end=200.0), j_lqr, rtol=1e-6)
    assert j_lqr < lqr_cost(p, x0, None)


def test_h2syn_and_the_observer_form_give_the_same_h2_norm(small_designs):
    info = small_designs["h2"].info
    assert info["h2_norm_h2syn"] == pytest.approx(info["h2_norm_observer"], rel=1e-6)


def test_the_h2_design_beats_the_lqr_on_the_h2_norm(small_plant, small_designs):
    """The H2 design is optimal for its generalized plant: any other stabilising
    controller (the LQR's, on the same footing) has a larger closed-loop H2 norm."""
    P, ny, nu = generalized_plant(small_plant)
    lqr = small_designs["lqr"]
    bare = type(lqr)("lqr", np.hstack([lqr.K, np.zeros((lqr.K.shape[0], 2))]),
                     np.vstack([lqr.L, np.zeros((2, lqr.L.shape[1]))]),
                     small_designs["h2"].Ah, small_designs["h2"].Bh, small_designs["h2"].Ch,
                     np.zeros_like(small_plant.Dyu))
    assert h2_norm(P, bare.controller(), ny, nu) > small_designs["h2"].info["h2_norm_observer"]


def test_margins_are_positive_and_the_loop_at_a_time_bounds_the_unstructured(small_plant,
                                                                             small_designs):
    for d in small_designs.values():
        m = margins(small_plant, d)
        assert 0 < m["disk_margin"] <= m["disk_margin_loop_at_a_time"] + 1e-12
        assert m["channel"] in small_plant.inputs


def test_disk_margin_of_a_siso_loop_matches_python_control():
    """The balanced disk margin formula against python-control's own on a SISO loop."""
    from featherbond.control.design import Design
    from featherbond.control.plant import DesignPlant

    a = np.array([[0.0, 1.0], [-2.0, -0.4]])
    b = np.array([[0.0], [1.0]])
    c = np.array([[1.0, 0.0]])
    k = np.array([[3.0, 1.0]])
    lgain = np.array([[4.0], [5.0]])
    d = Design("t", k, lgain, a, b, c, np.zeros((1, 1)))
    plant = DesignPlant.__new__(DesignPlant)
    plant.A, plant.Bu, plant.Cy, plant.Dyu = a, b, c, np.zeros((1, 1))
    plant.inputs = ["u"]
    w = np.logspace(-2, 3, 2000)
    ours = margins(plant, d, omega=w)["disk_margin"]
    loop = -d.controller() * ct.ss(a, b, c, 0)
    theirs = ct.disk_margins(loop, w, skew=0.0)[0]
    assert ours == pytest.approx(float(theirs), rel=1e-3)


def test_elevator_alone_cannot_stabilise_the_spiral_and_says_what_is_missing(small):
    spec = load_spec(overrides={**small, "signals": {"inputs": ["elevator"]}})
    with pytest.raises(ControlDesignError, match="not stabilisable") as err:
        design_plant(spec)
    assert "i_cmd" in str(err.value)
    assert any("body" in s for s in err.value.states)
    assert err.value.modes and err.value.modes[0].real > 0


def test_airspeed_alone_cannot_see_the_spiral_and_says_what_is_missing(small):
    spec = load_spec(overrides={**small, "signals": {"outputs": ["airspeed"]}})
    with pytest.raises(ControlDesignError, match="not detectable") as err:
        design_plant(spec)
    assert "body_rates" in str(err.value)


def test_linear_facts_report_every_design(small_plant, small_designs):
    facts = linear_facts(small_plant, small_designs)
    assert set(facts) == {"passive", "lqr", "h2", "hybrid"}
    assert facts["passive"]["closed_loop_max_real"] > 0
    assert facts["lqr"]["lqr_cost_riccati"] < facts["passive"]["lqr_cost"]
    assert "margins_low_gust" in facts["hybrid"]


def test_robustness_covers_the_feather_parameters_and_the_lift_slope(small_plant,
                                                                     small_designs):
    from featherbond.control.analysis import default_cases, robustness

    cases = default_cases(small_plant)
    labels = [c[0] for c in cases]
    assert "wing lift slope x1.3" in labels and "feather.coil_stiffness x0.7" in labels
    rows = robustness(small_plant, {"h2": small_designs["h2"]},
                      [c for c in cases if c[0].startswith("wing lift slope")])
    assert [r["case"] for r in rows] == ["wing lift slope x0.7", "wing lift slope x1.3"]
    for r in rows:
        assert r["passive"] > 0  # the spiral stays unstable without control
        assert np.isfinite(r["h2"])
    # a different lift slope is a different plant: its open-loop poles moved
    assert rows[0]["passive"] != pytest.approx(rows[1]["passive"], rel=1e-3)
