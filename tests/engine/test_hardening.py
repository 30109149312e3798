"""Every bad input a named error (issue 9, items 1 and 3): unsafe or non-finite
expressions, huge machine-generated expressions, zero moduli the engine divides by,
messages that name every culprit, and the API's rough edges."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex
from featherbond.bondgraph.expr import parse


def rc(resistance: object = 1.0, law: str | None = None) -> fb.BondGraph:
    g = fb.BondGraph("rc")
    g.parameter("R0", 2.0)
    g.add(fb.Zero("J"))
    g.add(fb.C("C", 1.0, initial=1.0, law=law))
    g.add(fb.R("R", resistance))
    g.connect("J", "C")
    g.connect("J", "R")
    return g


# -- validate() checks every expression ---------------------------------------------------
def test_validate_rejects_an_unsafe_law_naming_the_element():
    g = fb.BondGraph("bad")
    g.add(fb.Zero("J"))
    g.add(fb.C("C", 1.0))
    g.add(fb.R("R", law="__import__('os').system('id')", law_f="e"))
    g.connect("J", "C")
    g.connect("J", "R")
    with pytest.raises(fb.ModelValidationError, match=r"R\.law.*__import__") as info:
        g.validate()
    (problem,) = info.value.problems
    assert isinstance(problem, fb.ExpressionError)
    assert problem.elements == ("R",)


def test_validate_checks_parameters_given_as_expressions():
    g = rc()
    g.parameter("bad", "R0*(1/(2-2))")
    with pytest.raises(fb.ModelValidationError, match=r"parameter bad.*division by zero"):
        g.validate()


# -- literal arithmetic that cannot be finite ---------------------------------------------
@pytest.mark.parametrize("text, why", [
    ("1/0", "division by zero"),
    ("R0*(1/(2-2))", "division by zero"),
    ("R0/0", "division by zero"),
    ("10**400", "overflows"),
    ("1e400", "non-finite"),
    ("log(0)*R0", "undefined"),
    ("sqrt(-1)", "undefined"),
    ("0**-1", "division by zero"),
    ("(-8)**0.5", "not a finite real number"),
])
def test_literal_arithmetic_that_is_not_finite_is_an_expression_error(text, why):
    with pytest.raises(fb.ExpressionError, match=why) as info:
        fb.derive(rc(resistance=text))
    assert "R.resistance" in str(info.value)  # the element and parameter
    assert text in str(info.value)  # and the text


def test_finite_literal_arithmetic_is_kept():
    res = fb.simulate(fb.compile_model(fb.derive(rc(resistance="R0*(1/(4-2))"))), (0, 1),
                      n_out=3, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["q_C"], np.exp(-res.t), rtol=1e-7)


MODEL_FILE = """\
format = "featherbond-model/1"
[model]
name = "rc"
[parameters]
R0 = 2.0
[elements.J]
type = "0"
[elements.C]
type = "C"
capacitance = 1.0
[elements.R]
type = "R"
resistance = "{resistance}"
[[bonds]]
from = "J"
to = "C"
[[bonds]]
from = "J"
to = "R"
"""


@pytest.mark.parametrize("text, why", [("1/0", "division by zero"),
                                       ("R0*(1/(2-2))", "division by zero"),
                                       ("10**400", "overflows")])
def test_non_finite_literal_arithmetic_in_a_model_file_names_the_line(text, why):
    src = MODEL_FILE.format(resistance=text)
    with pytest.raises(fb.ModelFileError, match=why) as info:
        fb.loads(src)
    assert info.value.line == src.splitlines().index(f'resistance = "{text}"') + 1
    assert text in str(info.value)


def test_a_derived_parameter_that_overflows_says_it_is_not_finite():
    g = rc(resistance="big*big")
    g.parameter("big", 1e200)
    with pytest.raises(fb.ParameterError, match=r"R\.resistance = inf is not finite"):
        fb.derive(g)


# -- long machine-generated expressions ----------------------------------------------------
def test_an_expression_of_100000_terms_parses_and_validates():
    text = "+".join(["q"] * 100_000)
    e = parse(text, where="C.law")
    assert e.names == frozenset({"q"})
    g = rc(law=text)
    g.output("y", "+".join(["C.q"] * 1000))
    g.validate()


def test_a_long_law_derives_and_simulates_like_its_short_form():
    n = 4000
    g = rc(law="+".join([f"{1 / n!r}*q"] * n))
    res = fb.simulate(fb.compile_model(fb.derive(g)), (0, 1), n_out=5, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["q_C"], np.exp(-res.t), rtol=1e-6)


def test_deeply_nested_parentheses_parse():
    depth = 5000
    e = parse("(" * depth + "q + 1" + ")" * depth)
    import casadi as ca

    assert float(e.evaluate(lambda _n: ca.DM(2.0), fb.expr.casadi_backend())) == 3.0


def test_a_model_file_with_a_1500_term_law_loads():
    law = "+".join(["q"] * 1500)
    src = MODEL_FILE.format(resistance="R0").replace(
        'capacitance = 1.0', f'capacitance = 1.0\nlaw = "{law}"')
    g = fb.loads(src)
    assert g.elements["C"].law == law


def test_a_broken_long_expression_is_an_expression_error_naming_the_owner():
    text = "+".join(["q"] * 5000) + "+"
    with pytest.raises(fb.ExpressionError, match=r"^C\.law: cannot parse") as info:
        parse(text, where="C.law")
    assert len(str(info.value)) < 600  # the text is quoted shortened, not in full


def test_long_text_falls_back_to_the_iterative_parser_with_the_same_meaning():
    # a long expression mixing every construct gives the same value as its short pieces
    piece = "-sin(a)*2**-b/3 + if_else(a < b, atan2(a, b), max(a, -b))"
    short = parse(piece)
    long = parse(" + ".join([f"({piece})"] * 3000))
    import casadi as ca

    env = {"a": ca.DM(0.3), "b": ca.DM(0.8)}
    one = float(short.evaluate(env.__getitem__, fb.expr.casadi_backend()))
    many = float(long.evaluate(env.__getitem__, fb.expr.casadi_backend()))
    assert many == pytest.approx(3000 * one, rel=1e-12)


# -- zero moduli the engine divides by ------------------------------------------------------
def two_port(kind: type, modulus: object, storage: type = fb.C) -> fb.BondGraph:
    g = fb.BondGraph("tp")
    g.add(storage("S", 1.0, initial=1.0))
    g.add(kind("T", modulus))
    g.add(fb.R("R", 1.0))
    g.connect("S", "T.1")
    g.connect("T.2", "R")
    return g


@pytest.mark.parametrize("kind", [fb.TF, fb.GY])
def test_a_zero_modulus_the_equations_divide_by_is_named_before_any_numbers(kind):
    with pytest.raises(fb.ParameterError, match=r"T\.ratio = 0 must not be zero") as info:
        fb.derive(two_port(kind, 0.0))
    assert "T" in info.value.elements


def test_a_zero_modulus_given_by_a_parameter_is_named_too():
    g = two_port(fb.TF, "n")
    g.parameter("n", 0.0)
    with pytest.raises(fb.ParameterError, match=r"T\.ratio = 0 must not be zero"):
        fb.derive(g)


@pytest.mark.parametrize("kind", [fb.TF, fb.GY])
def test_a_zero_modulus_that_only_multiplies_is_allowed(kind):
    # with an inertia on port 1 the equations multiply by the modulus: 0 decouples
    m = fb.compile_model(fb.derive(two_port(kind, 0.0, storage=fb.I)))
    res = fb.simulate(m, (0, 1), n_out=3)
    np.testing.assert_allclose(res["p_S"], 1.0)  # no load reaches the inertia


def test_with_params_refuses_a_zero_modulus_it_divides_by():
    m = fb.compile_model(fb.derive(two_port(fb.TF, 2.0)))
    with pytest.raises(fb.ParameterError, match=r"T\.ratio = 0 must not be zero"):
        m.with_params({"T.ratio": 0.0})
    assert m.param("T.ratio") == 2.0


# -- messages that name every culprit --------------------------------------------------------
def test_a_conflict_between_two_flow_sources_names_both():
    g = fb.BondGraph("ff")
    g.add(fb.Sf("A", 1.0))
    g.add(fb.Sf("B", 2.0))
    g.add(fb.One("J"))
    g.connect("A", "J")
    g.connect("B", "J")
    with pytest.raises(fb.CausalityConflictError, match=r"\bB\b.*\bA\b") as info:
        fb.derive(g)
    assert {"A", "B", "J"} <= set(info.value.elements)


def test_an_unknown_element_type_is_an_unknown_element_error():
    with pytest.raises(fb.UnknownElementError, match="unknown element type 'Q'"):
        fb.make_element("Q", "x")


# -- API rough edges -------------------------------------------------------------------------
def test_results_read_a_state_by_its_integrator_or_element_name():
    m = fb.compile_model(fb.derive(ex.pendulum(theta0=0.3)))
    res = fb.simulate(m, (0, 1), n_out=5)
    np.testing.assert_array_equal(res["theta"], res["x_theta"])
    np.testing.assert_array_equal(res["J"], res["p_J"])
    with pytest.raises(fb.UnknownElementError, match=r"'nothing'.*states: .*x_theta"):
        res["nothing"]


def test_result_y_is_the_states_and_outputs_are_separate():
    m = fb.compile_model(fb.derive(ex.rc_circuit()))
    res = fb.simulate(m, (0, 1), n_out=3)
    assert res.y is res.x
    assert res.y.shape == (len(res.state_names), 3)
    assert res.outputs.shape == (len(res.output_names), 3)


def test_validate_warns_about_an_input_never_given_a_value():
    g = fb.BondGraph("drive")
    g.add(fb.MSe("V"))
    g.add(fb.One("J"))
    g.add(fb.I("L", 1.0))
    g.connect("V", "J")
    g.connect("J", "L")
    with pytest.warns(fb.UndeclaredInputWarning, match=r"MSe V reads input 'V'"):
        g.validate()
    g.input("V", 3.0)  # declared with a nominal value: no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", fb.UndeclaredInputWarning)
        g.validate()


def test_loads_is_exported():
    g = fb.loads(MODEL_FILE.format(resistance="R0"))
    assert isinstance(g, fb.BondGraph)
    assert "loads" in fb.__all__
