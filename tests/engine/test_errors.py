"""Every engine error, provoked by a bad model, names its culprit."""

from __future__ import annotations

import re

import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex


def series_mass(extra: fb.Element | None = None) -> fb.BondGraph:
    """Se -> 1 -> I, R: a good model, optionally with one more (unconnected) element."""
    g = fb.BondGraph("g")
    g.add(fb.Se("E", 1.0))
    g.add(fb.One("J"))
    g.add(fb.I("m", 1.0))
    g.add(fb.R("R", 1.0))
    g.connect("E", "J")
    g.connect("J", "m")
    g.connect("J", "R")
    if extra is not None:
        g.add(extra)
    return g


def test_every_error_is_a_bond_graph_error():
    for cls in (fb.UnconnectedPortError, fb.CausalityConflictError, fb.DuplicateNameError,
                fb.UnknownElementError, fb.ParameterError, fb.ConnectionError_,
                fb.AlgebraicLoopError, fb.DerivativeCausalityError, fb.ModelValidationError,
                fb.ExpressionError, fb.SimulationError, fb.ModelFileError):
        assert issubclass(cls, fb.BondGraphError)
    assert issubclass(fb.ParameterError, ValueError)
    assert issubclass(fb.UnknownElementError, KeyError)
    assert str(fb.UnknownElementError("no x")) == "no x"  # not quoted like a KeyError


# ---------------------------------------------------------------------------------------
# UnconnectedPortError
# ---------------------------------------------------------------------------------------
def test_unconnected_inertia_is_named():
    g = series_mass(fb.I("loose", 1.0))
    with pytest.raises(fb.UnconnectedPortError, match=r"\bloose\b") as info:
        fb.derive(g)
    assert info.value.elements == ("loose",)


def test_unconnected_second_port_of_a_transformer_is_named():
    g = series_mass(fb.TF("T", 2.0))
    g.connect("J", "T.1")
    with pytest.raises(fb.UnconnectedPortError, match=r"port 2 of TF element T\b") as info:
        fb.derive(g)
    assert info.value.elements == ("T",)


def test_junction_without_bonds_is_named():
    g = series_mass(fb.Zero("lonely"))
    with pytest.raises(fb.UnconnectedPortError, match=r"junction lonely has no bonds"):
        fb.derive(g)


# ---------------------------------------------------------------------------------------
# CausalityConflictError
# ---------------------------------------------------------------------------------------
def test_two_flow_sources_on_one_junction_conflict():
    with pytest.raises(fb.CausalityConflictError) as info:
        fb.derive(ex.two_sources_conflict())
    msg = str(info.value)
    assert re.search(r"\bS[12]\b", msg), msg
    assert re.search(r"\bJ\b", msg), msg
    assert "J" in info.value.elements
    assert {"S1", "S2"} & set(info.value.elements)
    assert info.value.bonds  # the bond where it happened


def test_two_effort_sources_on_a_zero_junction_conflict():
    g = fb.BondGraph("efforts")
    g.add(fb.Se("Ea", 1.0))
    g.add(fb.Se("Eb", 2.0))
    g.add(fb.Zero("node"))
    g.add(fb.C("cap", 1.0))
    g.connect("Ea", "node")
    g.connect("Eb", "node")
    g.connect("node", "cap")
    with pytest.raises(fb.CausalityConflictError, match=r"\bnode\b") as info:
        fb.derive(g)
    assert re.search(r"\bE[ab]\b", str(info.value))
    assert "node" in info.value.elements


# ---------------------------------------------------------------------------------------
# DuplicateNameError
# ---------------------------------------------------------------------------------------
def test_duplicate_element_name():
    g = series_mass()
    with pytest.raises(fb.DuplicateNameError, match=r"'m' is already used") as info:
        g.add(fb.C("m", 1.0))
    assert info.value.elements == ("m",)
    assert isinstance(g.elements["m"], fb.I)  # the first one is kept


def test_duplicate_bond_name():
    g = series_mass()
    g.add(fb.C("k", 1.0))
    with pytest.raises(fb.DuplicateNameError, match=r"bond name 'b2'") as info:
        g.connect("J", "k", name="b2")
    assert info.value.bonds == ("b2",)


def test_instance_name_clashing_with_an_element():
    g = series_mass()
    with pytest.raises(fb.DuplicateNameError, match=r"'R' is already used"):
        g.add(ex.rc_circuit(), "R")


# ---------------------------------------------------------------------------------------
# UnknownElementError
# ---------------------------------------------------------------------------------------
def test_expression_naming_a_missing_parameter():
    g = series_mass()
    g.elements["E"].params["effort"] = "2*Vmissing"
    with pytest.raises(fb.UnknownElementError, match=r"E\.effort.*'Vmissing'") as info:
        fb.derive(g)
    assert info.value.elements == ("E.effort",)


def test_output_naming_a_missing_element():
    g = series_mass()
    g.output("ghost_speed", "ghost.f")
    with pytest.raises(fb.UnknownElementError, match=r"ghost_speed.*'ghost\.f'"):
        fb.derive(g)


def test_output_naming_a_missing_attribute():
    g = series_mass()
    g.output("y", "m.q")  # an inertia has p, not q
    with pytest.raises(fb.UnknownElementError, match=r"element m \(I\) has no attribute 'q'"):
        fb.derive(g)


def test_bond_to_a_missing_element():
    g = series_mass()
    g.connect("J", "nowhere")
    with pytest.raises(fb.UnknownElementError, match=r"'nowhere'") as info:
        fb.derive(g)
    assert "b4" in info.value.bonds


def test_unknown_state_name():
    m = fb.compile_model(fb.derive(series_mass()))
    with pytest.raises(fb.UnknownElementError, match=r"'p_nothing'"):
        m.state_index("p_nothing")


# ---------------------------------------------------------------------------------------
# ParameterError
# ---------------------------------------------------------------------------------------
def test_negative_mass_is_rejected_by_derive():
    g = series_mass()
    g.elements["m"].params["inertance"] = -1.0
    with pytest.raises(fb.ParameterError, match=r"m\.inertance = -1 must be positive") as info:
        fb.derive(g)
    assert info.value.parameter == "m.inertance"
    assert info.value.elements == ("m",)


def test_negative_mass_through_a_graph_parameter_is_rejected_by_derive():
    g = fb.BondGraph("g")
    g.parameter("mass", -2.0, unit="kg")
    g.add(fb.Se("E", 1.0))
    g.add(fb.One("J"))
    g.add(fb.I("m", "mass"))
    g.connect("E", "J")
    g.connect("J", "m")
    with pytest.raises(fb.ParameterError, match=r"m\.inertance = -2 must be positive") as info:
        fb.derive(g)
    assert info.value.parameter == "m.inertance"


def test_negative_mass_is_rejected_by_with_params_and_nothing_changes():
    m = fb.compile_model(fb.derive(ex.dc_motor()))
    with pytest.raises(fb.ParameterError, match=r"J\.inertance = -1e-05 must be positive") as info:
        m.with_params({"J.inertance": -1e-5})
    assert info.value.parameter == "J.inertance"
    assert m.param("J.inertance") == 1e-5


def test_negative_resistance_is_rejected_by_with_params():
    m = fb.compile_model(fb.derive(ex.dc_motor()))
    with pytest.raises(fb.ParameterError, match=r"Ra\.resistance = -1 must not be negative"):
        m.with_params({"Ra.resistance": -1.0})
    assert m.with_params({"Ra.resistance": 0.0}).param("Ra.resistance") == 0.0


def test_unknown_parameter_in_with_params():
    m = fb.compile_model(fb.derive(ex.dc_motor()))
    with pytest.raises(fb.ParameterError, match=r"no parameter 'J\.nothing'") as info:
        m.with_params({"J.nothing": 1.0})
    assert info.value.parameter == "J.nothing"


def test_non_finite_parameter_in_with_params():
    m = fb.compile_model(fb.derive(ex.dc_motor()))
    with pytest.raises(fb.ParameterError, match=r"B\.resistance = nan is not finite"):
        m.with_params(**{"B.resistance": float("nan")})


def test_element_without_its_main_parameter():
    with pytest.raises(fb.ParameterError, match=r"I element 'm' needs 'inertance'") as info:
        fb.I("m")
    assert info.value.parameter == "m.inertance"


def test_element_with_an_unknown_keyword():
    with pytest.raises(fb.ParameterError, match=r"'k'.*unknown parameter\(s\) stiffness"):
        fb.C("k", 1.0, stiffness=2.0)


def test_non_finite_element_value():
    with pytest.raises(fb.ParameterError, match=r"m\.inertance = inf is not finite"):
        fb.I("m", float("inf"))


def test_unknown_element_type():
    with pytest.raises(fb.UnknownElementError, match=r"'X'.*unknown element type 'Q'"):
        fb.make_element("Q", "X")


# ---------------------------------------------------------------------------------------
# ConnectionError_
# ---------------------------------------------------------------------------------------
def test_two_port_used_without_a_port_number():
    g = series_mass(fb.TF("T", 2.0))
    g.add(fb.One("K"))
    g.add(fb.I("m2", 1.0))
    g.connect("J", "T")
    g.connect("T.2", "K")
    g.connect("K", "m2")
    with pytest.raises(fb.ConnectionError_, match=r"two-port T needs a port.*T\.1 or T\.2") as info:
        fb.derive(g)
    assert info.value.elements == ("T",)


def test_port_used_twice():
    g = series_mass()
    g.add(fb.One("K"))
    g.connect("K", "m", name="second")
    with pytest.raises(fb.ConnectionError_, match=r"port 1 of m already has bond b2") as info:
        fb.derive(g)
    assert info.value.elements == ("m",)
    assert set(info.value.bonds) == {"second", "b2"}


def test_one_port_given_a_port_number():
    g = series_mass(fb.C("k", 1.0))
    g.connect("J", "k.1")
    with pytest.raises(fb.ConnectionError_, match=r"element k has no port '1'"):
        fb.derive(g)


def test_self_loop_bond():
    g = series_mass()
    with pytest.raises(fb.ConnectionError_, match=r"connects 'J' to itself"):
        g.connect("J", "J")


# ---------------------------------------------------------------------------------------
# AlgebraicLoopError
# ---------------------------------------------------------------------------------------
def nonlinear_resistive_loop() -> fb.BondGraph:
    """examples.resistive_loop with cubic resistors: the loop is nonlinear."""
    g = fb.BondGraph("cubic_loop")
    g.add(fb.Se("V", 1.0))
    g.add(fb.One("s"))
    g.add(fb.R("R1", law="f**3", law_f="e**3"))
    g.add(fb.C("C", 1.0))
    g.add(fb.Zero("p"))
    g.add(fb.R("R2", law="f**3", law_f="e**3"))
    g.add(fb.R("R3", law="f**3", law_f="e**3"))
    g.connect("V", "s")
    g.connect("s", "R1")
    g.connect("s", "C")
    g.connect("s", "p", name="link")
    g.connect("p", "R2")
    g.connect("p", "R3")
    return g


def test_nonlinear_algebraic_loop_is_rejected_naming_the_torn_bond():
    # refused when the explicit ODE is required (the default dae="auto" keeps a DAE)
    with pytest.raises(fb.AlgebraicLoopError, match=r"not linear.*\blink\b") as info:
        fb.derive(nonlinear_resistive_loop(), dae="never")
    assert info.value.bonds == ("link",)
    assert info.value.elements  # the element computing the torn variable
    assert set(info.value.elements) <= {"s", "p"}
    assert all(e in str(info.value) for e in info.value.elements)


def test_the_same_loop_with_linear_resistors_is_solved():
    g = nonlinear_resistive_loop()
    for name in ("R1", "R2", "R3"):
        g.elements[name] = fb.R(name, 1.0)
    s = fb.derive(g)
    assert s.loops and s.n_states == 1


# ---------------------------------------------------------------------------------------
# DerivativeCausalityError
# ---------------------------------------------------------------------------------------
def test_inertia_driven_by_a_flow_input_is_rejected():
    g = fb.BondGraph("driven")
    g.add(fb.MSf("S"))  # input named S
    g.add(fb.One("J"))
    g.add(fb.I("m", 1.0))
    g.add(fb.R("R", 1.0))
    g.connect("S", "J")
    g.connect("J", "m")
    g.connect("J", "R")
    with pytest.raises(fb.DerivativeCausalityError, match=r"I m is in derivative.*input") as info:
        fb.derive(g)
    assert info.value.elements == ("m",)


def test_a_constant_flow_source_on_an_inertia_is_reduced():
    g = fb.BondGraph("driven")
    g.add(fb.Sf("S", 2.0))
    g.add(fb.One("J"))
    g.add(fb.I("m", 1.0))
    g.connect("S", "J")
    g.connect("J", "m")
    s = fb.derive(g)
    assert s.causality.derivative == ["m"] and s.n_states == 0


def test_nonlinear_dependent_storage_is_rejected():
    g = ex.geared_inertias()
    g.elements["J2"].law = "p/0.05 + p**3"
    with pytest.raises(fb.DerivativeCausalityError, match=r"I J2 .*nonlinear law") as info:
        fb.derive(g, dae="never")
    assert info.value.elements == ("J2",)


# ---------------------------------------------------------------------------------------
# ModelValidationError
# ---------------------------------------------------------------------------------------
def test_validate_gathers_every_problem():
    g = series_mass(fb.I("loose", 1.0))
    g.add(fb.C("spare", 1.0))
    with pytest.raises(fb.ModelValidationError, match=r"2 problem\(s\)") as info:
        g.validate()
    msg = str(info.value)
    assert "loose" in msg and "spare" in msg
    assert [type(p) for p in info.value.problems] == [fb.UnconnectedPortError] * 2
    assert set(info.value.elements) == {"loose", "spare"}


def test_validate_gathers_problems_of_different_kinds():
    g = series_mass(fb.I("loose", 1.0))
    g.add(fb.TF("T", 1.0))
    g.add(fb.One("K"))
    g.connect("J", "T")  # no port number
    g.connect("T.2", "K")
    g.elements["E"].params["effort"] = "lambda: 1"
    with pytest.raises(fb.ModelValidationError) as info:
        g.validate()
    kinds = {type(p) for p in info.value.problems}
    assert {fb.UnconnectedPortError, fb.ConnectionError_, fb.ExpressionError} <= kinds
    msg = str(info.value)
    assert "loose" in msg and "T.1 or T.2" in msg and "E.effort" in msg


def test_validate_reports_a_causality_conflict():
    with pytest.raises(fb.ModelValidationError, match="CausalityConflictError") as info:
        ex.two_sources_conflict().validate()
    assert isinstance(info.value.problems[0], fb.CausalityConflictError)
    assert "J" in info.value.elements


@pytest.mark.parametrize("build", [ex.rc_circuit, ex.rlc_series, ex.dc_motor, ex.pendulum,
                                   ex.rigid_body, ex.geared_inertias, ex.resistive_loop,
                                   lambda: ex.msd_chain(3), series_mass])
def test_validate_raises_nothing_for_a_good_model(build):
    assert build().validate() is None
