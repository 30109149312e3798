"""The designs as digital controllers on the nonlinear flying vehicle."""

from __future__ import annotations

import numpy as np
import pytest

from featherbond.control import closedloop as cl


@pytest.fixture(scope="module")
def starts(small_plant):
    return cl.starts(small_plant)


def test_nonlinear_closed_loop_matches_the_linear_one_in_a_small_gust(small_plant,
                                                                       small_designs, starts):
    """0.1 m/s uniform gust: the peak root-load excursion of the nonlinear vehicle with the
    digital LQR equals the linear sampled loop's within 5 %, and so do the histories.

    (At 1 m/s this slow glider's wing, trimmed at 7 deg, is taken 7 deg further, to its
    14 deg stall: the nonlinear peak is then about 20 % below the linear one; see
    docs/control.md.)"""
    p, d = small_plant, small_designs["lqr"]
    res, _ = cl.run(p, starts["lqr"], d, 0.1, duration=1.0, uniform=True, rtol=1e-8)
    assert res.success, res.message
    lin = cl.linear_run(p, d, 0.1, duration=1.0)
    o = p.vehicle.system.outputs
    nl = res["root_moment_l"] - starts["lqr"].y0[o.index("root_moment_l")]
    z = lin["z"][p.performance.index("root_moment_l")]
    np.testing.assert_allclose(res.t, lin["t"], atol=1e-9)
    peak_nl, peak_lin = np.max(np.abs(nl)), np.max(np.abs(z))
    assert peak_nl == pytest.approx(peak_lin, rel=0.05)
    assert np.max(np.abs(nl - z)) < 0.05 * peak_lin


def test_the_undisturbed_closed_loop_stays_at_its_trim(small_plant, small_designs, starts):
    for name in ("lqr", "h2", "hybrid"):
        assert cl.undisturbed_check(small_plant, starts[name], small_designs[name],
                                    duration=0.2) < 1e-6, name
    assert cl.undisturbed_check(small_plant, starts["passive"], None, duration=0.2) < 1e-6


def test_saturation_is_reached_and_handled_at_20_m_s(small_plant, small_designs, starts):
    p, d = small_plant, small_designs["lqr"]
    res, ctrl = cl.run(p, starts["lqr"], d, 20.0, duration=1.0)
    assert res.success, res.message
    m = cl.measures(p, starts["lqr"], res, ctrl)
    assert m["saturation_s"] > 0.0
    lim = p.vehicle.params["feather.amplifier_current_limit"]
    for n in p.inputs:
        if n.endswith(".i_cmd"):
            assert np.max(np.abs(res[n])) <= lim + 1e-12
    # the amplifiers' own limits hold inside the plant
    o = p.vehicle.system.outputs
    vmax = p.vehicle.params["feather.amplifier_voltage_limit"]
    for n in o:
        if n.endswith(".drive_voltage"):
            assert np.max(np.abs(res[n])) <= vmax + 1e-9


def test_the_hybrid_switches_to_h2_in_a_large_gust_and_stays_lqr_in_a_small(small_plant,
                                                                             small_designs,
                                                                             starts):
    p, d = small_plant, small_designs["hybrid"]
    _, small_ctrl = cl.run(p, starts["hybrid"], d, 1.0, duration=0.8)
    _, big_ctrl = cl.run(p, starts["hybrid"], d, 10.0, duration=0.8)
    assert max(small_ctrl.log["schedule"]) == 0.0
    assert max(big_ctrl.log["schedule"]) == 1.0
    # the gust estimate follows the gust: near its 10 m/s peak, not wildly off
    assert 5.0 < max(np.abs(big_ctrl.log["gust_estimate"])) < 20.0


def test_measures_of_a_finished_run_are_complete(small_plant, small_designs, starts):
    res, ctrl = cl.run(small_plant, starts["h2"], small_designs["h2"], 5.0, duration=0.8)
    m = cl.measures(small_plant, starts["h2"], res, ctrl)
    assert m["status"] == "ok"
    for k in ("root_load_peak_Nm", "deviation_z_m", "roll_rad", "load_factor_peak",
              "actuator_power_peak_W", "actuator_energy_J", "saturation_s"):
        assert np.isfinite(m[k]) and m[k] >= 0, k
    # a symmetric gust rolls nothing
    assert m["roll_rad"] < 1e-6


def test_a_closed_loop_that_fails_keeps_its_status_and_says_where(small_plant, small_designs,
                                                                  starts):
    import dataclasses

    K = small_designs["lqr"].K.copy()
    K[0, 0] = np.nan
    broken = dataclasses.replace(small_designs["lqr"], name="broken", K=K)
    res, ctrl = cl.run(small_plant, starts["lqr"], broken, 1.0, duration=0.5)
    assert res.status == -1
    assert "broken controller" in res.message and "finite" in res.message
    m = cl.measures(small_plant, starts["lqr"], res, ctrl)
    assert m["status"].startswith("failed")


def test_an_unstable_design_saturates_and_is_shown_so(small_plant, small_designs, starts):
    """The LQR gain with its sign flipped: linearly unstable; on the vehicle the clipped
    commands bound it, and the measures show the saturation for most of the time after
    the gust's onset (0.2 s), where the nominal design in the same gust saturates none."""
    import dataclasses

    from featherbond.control.design import closed_loop_max_real

    flipped = dataclasses.replace(small_designs["lqr"], name="flipped",
                                  K=-3.0 * small_designs["lqr"].K)
    assert closed_loop_max_real(small_plant, flipped) > 1.0
    res, ctrl = cl.run(small_plant, starts["lqr"], flipped, 1.0, duration=1.0)
    m = cl.measures(small_plant, starts["lqr"], res, ctrl)
    assert m["saturation_s"] > 0.5
    res0, ctrl0 = cl.run(small_plant, starts["lqr"], small_designs["lqr"], 1.0, duration=1.0)
    assert cl.measures(small_plant, starts["lqr"], res0, ctrl0)["saturation_s"] == 0.0
