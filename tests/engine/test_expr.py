"""The safe expression language: what it rejects, what it accepts, how it evaluates."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import featherbond.bondgraph as fb
from featherbond.bondgraph.expr import FUNCTIONS, casadi_backend, parse, sympy_backend


@pytest.mark.parametrize("text, why", [
    ("__import__('os')", "unknown function '__import__'"),
    ("__import__('os').system('ls')", "unknown function"),
    ("os.system('ls')", "unknown function 'os.system'"),
    ("sin(x).real", "only plain dotted names"),
    ("exp(x).conjugate()", "unknown function"),
    ("lambda: 1", "Lambda is not allowed"),
    ("(lambda x: x)(2)", "unknown function"),
    ("a[0]", "Subscript is not allowed"),
    ("'abc'", "constant 'abc' is not a number"),
    ("x + 'abc'", "is not a number"),
    ("min(1, b=2)", "positional argument"),
    ("sin(x=1)", "positional argument"),
    ("foo(1)", "unknown function 'foo'"),
    ("eval('1')", "unknown function 'eval'"),
    ("x if y else z", "IfExp is not allowed"),
    ("a < b", "comparison may only be the condition of if_else"),
    ("sin(x < 1)", "comparison may only be the condition of if_else"),
    ("if_else(a < b < c, 1, 2)", "comparison may only be the condition of if_else"),
    ("[1, 2]", "List is not allowed"),
    ("x % 2", "operator Mod is not allowed"),
    ("True", "constant True is not a number"),
    ("sin", "function 'sin' used as a value"),
    ("atan2(1)", "atan2 takes 2 positional argument"),
    ("1 +", "cannot parse"),
])
def test_parser_rejects_unsafe_text_naming_it(text, why):
    with pytest.raises(fb.ExpressionError, match=re.escape(why)) as info:
        parse(text, where="R1.law")
    msg = str(info.value)
    assert msg.startswith("R1.law:")  # names the owner
    assert text.strip() in msg  # and quotes the offending text


@pytest.mark.parametrize("value", ["", "   ", None, True])
def test_parser_rejects_empty_and_non_expressions(value):
    with pytest.raises(fb.ExpressionError, match="where"):
        parse(value, where="where")


def test_parser_rejects_non_finite_numbers():
    with pytest.raises(fb.ExpressionError, match="non-finite"):
        parse(float("inf"), where="x")


def test_parser_accepts_functions_comparisons_in_if_else_and_dotted_names():
    e = parse("if_else(x > 0.5, sin(x), cos(y)) + 2*wing.J.p**2 - t", where="w")
    assert e.names == frozenset({"x", "y", "wing.J.p", "t"})
    env = {"x": 0.7, "y": 0.3, "wing.J.p": 1.5, "t": 0.25}
    got = float(e.evaluate(env.__getitem__, casadi_backend()))
    assert got == pytest.approx(math.sin(0.7) + 2 * 1.5**2 - 0.25, rel=1e-14)
    env["x"] = 0.2  # the other branch
    got = float(e.evaluate(env.__getitem__, casadi_backend()))
    assert got == pytest.approx(math.cos(0.3) + 2 * 1.5**2 - 0.25, rel=1e-14)


@pytest.mark.parametrize("op, a, b, expected", [("<", 1, 2, 1), ("<=", 2, 2, 1),
                                                (">", 1, 2, 0), (">=", 1, 2, 0)])
def test_if_else_comparisons_in_both_backends(op, a, b, expected):
    e = parse(f"if_else(a {op} b, 1, 0)")
    env = {"a": float(a), "b": float(b)}
    assert float(e.evaluate(env.__getitem__, casadi_backend())) == expected
    assert float(e.evaluate(env.__getitem__, sympy_backend())) == expected


def test_every_function_evaluates_like_math_in_both_backends():
    ref = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin,
           "acos": math.acos, "atan": math.atan, "atan2": math.atan2, "sinh": math.sinh,
           "cosh": math.cosh, "tanh": math.tanh, "exp": math.exp, "log": math.log,
           "sqrt": math.sqrt, "abs": abs, "sign": lambda v: math.copysign(1.0, v),
           "min": min, "max": max}
    assert set(ref) | {"if_else"} == set(FUNCTIONS)
    for name, fn in ref.items():
        names = "ab"[:FUNCTIONS[name]]
        args = (0.3, 0.8)[:len(names)]
        e = parse(f"{name}({', '.join(names)})")
        env = dict(zip(names, args, strict=True))
        want = fn(*args)
        assert float(e.evaluate(env.__getitem__, casadi_backend())) == pytest.approx(want)
        assert float(e.evaluate(env.__getitem__, sympy_backend())) == pytest.approx(want)


def test_numbers_become_constant_expressions():
    e = parse(2.5)
    assert e.names == frozenset()
    assert float(e.evaluate(lambda n: 0.0, casadi_backend())) == 2.5


def test_unsafe_text_in_a_model_is_rejected_naming_the_element():
    g = fb.BondGraph("bad")
    g.add(fb.Se("E", "__import__('os').getcwd()"))
    g.add(fb.One("J"))
    g.add(fb.I("m", 1.0))
    g.connect("E", "J")
    g.connect("J", "m")
    with pytest.raises(fb.ExpressionError, match=r"E\.effort") as info:
        fb.derive(g)
    assert "__import__" in str(info.value)
    assert info.value.elements == ("E",)


def test_unsafe_output_is_rejected_when_declared():
    g = fb.BondGraph("bad")
    with pytest.raises(fb.ExpressionError, match=r"bad\.y.*Lambda"):
        g.output("y", "lambda: 0")


def test_piecewise_resistor_law_with_if_else_in_a_model():
    # a diode-like resistor: 1 ohm forward, 100 ohm backward
    g = fb.BondGraph("diode_rc")
    g.add(fb.Zero("J"))
    g.add(fb.C("C", 1.0))
    g.add(fb.R("D", law="if_else(f > 0, f, 100*f)", law_f="if_else(e > 0, e, e/100)"))
    g.connect("J", "C")
    g.connect("J", "D")
    m = fb.compile_model(fb.derive(g))
    for q in (0.5, -0.5):
        expected = -q if q > 0 else -q / 100  # dq/dt = -f_D(e = q / C)
        assert m.rhs(np.array([q]))[0] == pytest.approx(expected, rel=1e-14)
