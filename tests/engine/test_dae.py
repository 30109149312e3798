"""The DAE path (issue 15 item 1): models whose explicit reduction is impossible kept as
``x' = f(x, z, u)``, ``0 = g(x, z, u)`` and run on IDAS from consistent initial
conditions, against hand answers and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from engine_graphs import CAP, CB, IND, R_, RES, A, K, capacitor_across_a_voltage_input, chemostat
from scipy.integrate import solve_ivp
from scipy.special import lambertw

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex
from featherbond.bondgraph.dae import consistent_initial

RL = 1.5  # the parallel pair of the cubic loop: R2 || R3 = 3 || 3


def cubic_loop(v_nominal: float = 1.0) -> fb.BondGraph:
    """examples.resistive_loop with R1 cubic (e = f**3): the loop V = i^3 + RL i + q/C
    is not linear in its torn flow. V is an input."""
    g = fb.BondGraph("cubic_loop")
    g.input("V", v_nominal)
    g.add(fb.MSe("src", input="V"))
    g.add(fb.One("s"))
    g.add(fb.R("R1", law="f**3", law_f="e**3"))
    g.add(fb.C("C", 1.0))
    g.add(fb.Zero("p"))
    g.add(fb.R("R2", 3.0))
    g.add(fb.R("R3", 3.0))
    g.connect("src", "s")
    g.connect("s", "R1")
    g.connect("s", "C")
    g.connect("s", "p", name="link")
    g.connect("p", "R2")
    g.connect("p", "R3")
    g.output("i", "R1.f")
    g.output("vc", "C.e")
    return g


def cardano(w: np.ndarray | float) -> np.ndarray:
    """The real root i of i^3 + RL i = w (closed form)."""
    w = np.asarray(w, dtype=float)
    d = np.sqrt(w**2 / 4 + RL**3 / 27)
    return np.cbrt(w / 2 + d) + np.cbrt(w / 2 - d)


def held_by_a_source(law: str, effort: float | str = 0.0, initial: float = 0.0
                     ) -> fb.BondGraph:
    """A C with ``law`` across an Se (derivative causality), an R-C branch beside it."""
    g = fb.BondGraph("held")
    g.add(fb.Se("E", effort))
    g.add(fb.Zero("J"))
    g.add(fb.C("Cn", law=law, initial=initial))
    g.add(fb.One("S"))
    g.add(fb.R("R", 1.0))
    g.add(fb.C("B", 1.0))
    g.connect("E", "J")
    g.connect("J", "Cn")
    g.connect("J", "S")
    g.connect("S", "R")
    g.connect("S", "B")
    g.output("qn", "Cn.q")
    g.output("fn", "Cn.f")
    return g


# ---------------------------------------------------------------------------------------
# which path, and why
# ---------------------------------------------------------------------------------------
def test_the_explicit_ode_stays_the_default_where_it_exists():
    for g in (ex.rc_circuit(), ex.resistive_loop(), chemostat()):
        assert fb.derive(g).kind == "ode"


def test_a_nonlinear_loop_falls_back_to_the_dae_and_says_why():
    s = fb.derive(cubic_loop())
    assert s.kind == "dae" and s.algebraic == ["z_f_link"] and s.n_states == 1
    assert "not linear in their unknowns" in s.kind_reason and "link" in s.kind_reason
    assert "0 = " in str(s) and "(z_f_link: f of bond link)" in str(s)
    with pytest.raises(fb.AlgebraicLoopError, match=r"not linear.*link"):
        fb.derive(cubic_loop(), dae="never")


def test_an_unknown_dae_option_is_refused_by_name():
    with pytest.raises(fb.ParameterError, match=r"dae must be .*'sometimes'") as info:
        fb.derive(ex.rc_circuit(), dae="sometimes")
    assert info.value.parameter == "dae"


def test_dae_always_on_a_reducible_model_matches_the_ode():
    ode = fb.compile_model(fb.derive(ex.resistive_loop()))
    dae = fb.compile_model(fb.derive(ex.resistive_loop(), dae="always"))
    assert dae.system.kind == "dae" and dae.system.algebraic  # the linear loop kept
    r0 = fb.simulate(ode, (0, 2), rtol=1e-10, atol=1e-12)
    r1 = fb.simulate(dae, (0, 2), rtol=1e-10, atol=1e-12)
    assert r1.success and r1.method == "idas"
    np.testing.assert_allclose(r1["vc"], r0["vc"], atol=1e-8)
    np.testing.assert_allclose(fb.linearize(dae).A, fb.linearize(ode).A, rtol=1e-12)


def test_a_dae_refuses_an_ode_solver_by_name():
    m = fb.compile_model(fb.derive(cubic_loop()))
    with pytest.raises(fb.ParameterError, match=r"DAE.*'idas', not 'rk45'"):
        fb.simulate(m, (0, 1), method="rk45")


# ---------------------------------------------------------------------------------------
# the refused cases, against hand answers
# ---------------------------------------------------------------------------------------
def test_capacitor_in_parallel_with_an_input_driven_source_keeps_q_equal_c_u():
    # hand answer: q_C = C V(t) exactly, i_C = C dV/dt, the L-R branch p' = V - R p / L
    s = fb.derive(capacitor_across_a_voltage_input(), dae="always")
    assert s.kind == "dae" and "der(V)" in s.inputs
    m = fb.compile_model(s)
    res = fb.simulate(m, (0, 3), inputs={"V": "sin(2*t)"}, rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    assert np.allclose(res["q_c"], CAP * np.sin(2 * res.t), atol=1e-14)
    i_c = res["i_src"] - res["p_L"] / IND
    assert np.allclose(i_c, 2 * CAP * np.cos(2 * res.t), atol=1e-8)
    ref = solve_ivp(lambda t, p: np.sin(2 * t) - RES * p / IND, (0, 3), [0.0],
                    t_eval=res.t, rtol=1e-11, atol=1e-13)
    assert np.allclose(res["p_L"], ref.y[0], atol=1e-7)


def test_nonlinear_capacitor_across_an_input_keeps_its_law():
    # q + q^3 = V(t) has one real root but three complex ones: no unique inverse, so the
    # default path is the DAE; hand answer q = the real root, f = V' / (1 + 3 q^2)
    g = capacitor_across_a_voltage_input()
    g.elements["C"] = fb.C("C", law="q + q**3")
    s = fb.derive(g)
    assert s.kind == "dae" and "q_C" in s.algebraic and "no unique inverse" in s.kind_reason
    m = fb.compile_model(s)
    res = fb.simulate(m, (0, 3), inputs={"V": "2*sin(t)"}, rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    v = 2 * np.sin(res.t)
    q = np.array([np.real(r[np.abs(np.imag(r)) < 1e-9][0])
                  for r in (np.roots([1, 0, 1, -vk]) for vk in v)])
    assert np.allclose(res["q_c"], q, atol=1e-9)
    i_c = res["i_src"] - res["p_L"] / IND
    assert np.allclose(i_c, 2 * np.cos(res.t) / (1 + 3 * q**2), atol=1e-7)


def test_chemostat_species_whose_law_has_no_closed_inverse():
    # e = log(k q) + q fixed by mu = a t: q e^q = e^mu / k, so q = W(e^mu / k) (Lambert W,
    # not in the expression language: SymPy's inverse is refused); dq/dt = a q / (1 + q)
    g = chemostat()
    g.elements["A"] = fb.C("A", law="log(k*q) + q", initial=0.3)
    s = fb.derive(g)
    assert s.kind == "dae" and s.algebraic == ["q_A", "z_A"]
    m = fb.compile_model(s)
    res = fb.simulate(m, (0, 2), rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    t = res.t
    q = np.real(lambertw(np.exp(A * t) / K))
    assert np.allclose(res["qA"], q, atol=1e-10)
    assert np.allclose(res["fA"], A * q / (1 + q), atol=1e-8)
    tau = R_ * CB  # B fills through r exactly as in the invertible case
    assert np.allclose(res["q_B"], A * CB * (t - tau * (1 - np.exp(-t / tau))), atol=1e-8)
    # the element's initial 0.3 was only a guess: repaired to W(1/k) and said so
    given, fixed = res.stats["repaired"]["q_A"]
    assert given == 0.3 and fixed == pytest.approx(float(np.real(lambertw(1 / K))), abs=1e-12)


def test_invertible_chemostat_on_the_dae_path_matches_the_explicit_one():
    ode = fb.simulate(fb.compile_model(fb.derive(chemostat())), (0, 2), rtol=1e-10,
                      atol=1e-12)
    dae = fb.simulate(fb.compile_model(fb.derive(chemostat(), dae="always")), (0, 2),
                      rtol=1e-10, atol=1e-12)
    assert dae.success
    for name in ("qA", "fA", "q_B", "f_source"):
        np.testing.assert_allclose(dae[name], ode[name], atol=1e-8)


# ---------------------------------------------------------------------------------------
# a nonlinear algebraic loop against a closed form
# ---------------------------------------------------------------------------------------
def test_nonlinear_algebraic_loop_against_cardanos_closed_form():
    # the loop current solves i^3 + RL i = V - q/C (Cardano) and q' = i
    m = fb.compile_model(fb.derive(cubic_loop()))
    res = fb.simulate(m, (0, 4), inputs={"V": 1.0}, rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    q = res["q_C"]
    assert np.allclose(res["i"], cardano(1.0 - q), atol=1e-9)
    assert np.allclose(res["z_f_link"], cardano(1.0 - q), atol=1e-9)
    ref = solve_ivp(lambda t, x: cardano(1.0 - x), (0, 4), [0.0], t_eval=res.t,
                    rtol=1e-12, atol=1e-14)
    assert np.allclose(q, ref.y[0], atol=1e-8)
    assert np.allclose(m.rhs([0.25]), cardano(0.75), atol=1e-12)  # the reduced dynamics


def test_a_loop_run_across_an_input_step_restarts_consistently():
    m = fb.compile_model(fb.derive(cubic_loop()))
    res = fb.simulate(m, (0, 2), inputs={"V": "if_else(t >= 1, 2, 1)"}, rtol=1e-10, atol=1e-12)
    assert res.success and res.stats["segments"] == 2
    v = 1.0 + (res.t >= 1)
    inside = res.t != 1.0  # at the breakpoint: the first segment's end, input's next value
    assert np.allclose(res["i"][inside], cardano(v - res["q_C"])[inside], atol=1e-9)
    assert res["q_C"][-1] > res["q_C"][res.t == 1.0][0]  # charging on after the step


# ---------------------------------------------------------------------------------------
# index above 1, inconsistent initial conditions
# ---------------------------------------------------------------------------------------
def test_index_above_one_is_refused_naming_the_element():
    # a C whose law does not depend on q is an effort source: across another one, its
    # charge is fixed by nothing (structurally singular g_z)
    with pytest.raises(fb.DAEIndexError, match=r"index above 1.*elements Cn") as info:
        fb.derive(held_by_a_source("2.0"))
    assert info.value.elements == ("Cn",)
    assert isinstance(info.value, fb.AlgebraicLoopError)


def test_index_above_one_at_the_start_is_a_named_failure():
    # e = q^3 held at e = 0: dq/de is infinite at q = 0, g_z is singular there
    m = fb.compile_model(fb.derive(held_by_a_source("q**3", 0.0)))
    res = fb.simulate(m, (0, 1))
    assert res.status == -1 and "index above 1" in res.message and "Cn" in res.message
    assert res.t.size == 1  # the start is kept
    with pytest.raises(fb.DAEIndexError, match="Cn") as info:
        fb.linearize(m)
    assert info.value.elements == ("Cn",)
    # held at e = 8 instead, the same law is regular: q = 2, the guess 1 repaired
    good = fb.compile_model(fb.derive(held_by_a_source("q**3", 8.0)))
    r = fb.simulate(good, (0, 1), x0={"q_Cn": 1.0}, rtol=1e-10, atol=1e-12)
    assert r.success and np.allclose(r["qn"], 2.0, atol=1e-10)
    assert r.stats["repaired"]["q_Cn"] == (1.0, pytest.approx(2.0, abs=1e-12))


def test_inconsistent_initial_conditions_that_cannot_be_repaired_are_named():
    # e = q^2 + 1 can never be 0: no charge is consistent with the source
    m = fb.compile_model(fb.derive(held_by_a_source("q**2 + 1", 0.0)))
    with pytest.raises(fb.InconsistentInitialError, match=r"no solution.*Cn") as info:
        consistent_initial(m)
    assert info.value.elements == ("Cn",)
    res = fb.simulate(m, (0, 1))
    assert res.status == -1 and "cannot be made consistent" in res.message
    assert "Cn" in res.message and res.t.size == 1
    with pytest.raises(fb.SimulationError, match="Cn"):
        res.raise_for_status()


# ---------------------------------------------------------------------------------------
# linearization
# ---------------------------------------------------------------------------------------
def test_dae_linearization_against_a_hand_matrix_and_finite_differences():
    # i^3 + RL i = V - q  =>  di/dq = -1/(3 i^2 + RL), di/dV = 1/(3 i^2 + RL);
    # q' = i, outputs i and vc = q
    m = fb.compile_model(fb.derive(cubic_loop(v_nominal=2.0)))
    q0 = 0.4
    i0 = float(cardano(2.0 - q0))
    k = 1.0 / (3 * i0**2 + RL)
    lin = fb.linearize(m, x0=[q0], u0={"V": 2.0})
    assert np.allclose(lin.A, [[-k]], rtol=1e-10)
    assert np.allclose(lin.B, [[k]], rtol=1e-10)
    assert np.allclose(lin.C, [[-k], [1.0]], rtol=1e-10)
    assert np.allclose(lin.D, [[k], [0.0]], atol=1e-14, rtol=1e-10)
    a_fd, b_fd = fb.finite_difference_jacobians(m, [q0], {"V": 2.0})
    np.testing.assert_allclose(lin.A, a_fd, rtol=1e-7)
    np.testing.assert_allclose(lin.B, b_fd, rtol=1e-7)
    # the implicit-function-theorem Jacobian of the compiled reduced dynamics agrees
    np.testing.assert_allclose(np.asarray(m.jac_x([q0], [2.0], 0.0, m.param_values)),
                               lin.A, rtol=1e-12)


def test_dae_linearization_along_a_trajectory_uses_the_runs_unknowns():
    m = fb.compile_model(fb.derive(cubic_loop()))
    lin = fb.linearize(m, at=1.0)
    q1 = fb.simulate(m, (0, 1), t_eval=[1.0], rtol=1e-10, atol=1e-12)["q_C"][-1]
    k = 1.0 / (3 * float(cardano(1.0 - q1)) ** 2 + RL)
    assert lin.time == 1.0 and np.allclose(lin.A, [[-k]], rtol=1e-5)


# ---------------------------------------------------------------------------------------
# energy
# ---------------------------------------------------------------------------------------
def test_energy_audit_balances_on_a_dae():
    m = fb.compile_model(fb.derive(cubic_loop()))
    audit = fb.energy_audit(m, (0, 3), rtol=1e-10, atol=1e-12)
    assert audit.status == 0
    assert audit.dissipated[-1] > 0 and audit.max_relative_residual < 1e-7
    held = fb.compile_model(fb.derive(held_by_a_source("q + q**3", "sin(t)")))
    audit = fb.energy_audit(held, (0, 3), rtol=1e-10, atol=1e-12)
    assert audit.status == 0 and audit.max_relative_residual < 1e-7


def test_a_solver_failure_on_the_dae_path_keeps_the_data_computed():
    # e = q^3 held at e = 1 - t: q = cbrt(1 - t) has an infinite slope at t = 1 (index
    # above 1 there): IDAS stops, the result keeps every output time before
    m = fb.compile_model(fb.derive(held_by_a_source("q**3", "1 - t")))
    res = fb.simulate(m, (0, 2), x0={"q_Cn": 1.0}, n_out=21)
    assert res.status == -1 and res.message.startswith("idas: solver failed")
    assert 0.8 <= res.t_stop <= 1.0 + 1e-12
    before = res.t < 0.95
    assert np.allclose(res["qn"][before], np.cbrt(1 - res.t[before]), atol=1e-6)
