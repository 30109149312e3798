"""A safe expression language for element laws, moduli and signals.

User text is data: it is parsed with :mod:`ast` into a tree and then *walked*, never passed
to ``eval``. Only these constructs are accepted:

* numbers, names and dotted names (``theta``, ``wing.J.p``, ``t``);
* ``+ - * / **`` and unary ``-``/``+``;
* comparisons ``< <= > >=`` (only as the first argument of ``if_else``);
* calls of the functions in :data:`FUNCTIONS`.

Anything else (attribute access on a call, subscripts, lambdas, keywords, strings...) is
an :class:`~featherbond.bondgraph.errors.ExpressionError` naming the offending text.

The same tree is evaluated by two backends: CasADi ``SX`` (numeric core, automatic
differentiation) and SymPy (printing, LaTeX).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from .errors import ExpressionError

#: Functions usable in expressions, with their number of arguments.
FUNCTIONS: dict[str, int] = {
    "sin": 1, "cos": 1, "tan": 1, "asin": 1, "acos": 1, "atan": 1, "atan2": 2,
    "sinh": 1, "cosh": 1, "tanh": 1, "exp": 1, "log": 1, "sqrt": 1, "abs": 1,
    "sign": 1, "min": 2, "max": 2, "if_else": 3,
}

_BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
_CMPOPS = (ast.Lt, ast.LtE, ast.Gt, ast.GtE)


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return None if base is None else f"{base}.{node.attr}"
    return None


@dataclass(frozen=True)
class Expr:
    """A parsed, safe expression.

    Attributes
    ----------
    text : str
        The source text.
    names : frozenset of str
        Free (possibly dotted) names used by the expression.
    """

    text: str
    tree: ast.AST = field(repr=False, compare=False)
    names: frozenset[str] = field(compare=False)

    def evaluate(self, resolve: Callable[[str], Any], backend: Backend) -> Any:
        """Evaluate with ``resolve(name)`` giving the value of each free name."""
        return _Walker(resolve, backend, self.text).visit(self.tree)

    def __str__(self) -> str:
        return self.text


def parse(text: str | float | int | Expr, *, where: str = "") -> Expr:
    """Parse ``text`` into an :class:`Expr`, rejecting anything unsafe.

    Parameters
    ----------
    text : str or number
        The expression. Numbers are accepted and turned into constant expressions.
    where : str
        Who owns the expression (an element or parameter name), used in error messages.
    """
    if isinstance(text, Expr):
        return text
    if isinstance(text, bool):
        raise ExpressionError(f"{where}: a boolean is not an expression")
    if isinstance(text, (int, float)):
        if not math.isfinite(float(text)):
            raise ExpressionError(f"{where}: non-finite number {text!r}")
        text = repr(float(text))
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError(f"{where}: expected an expression string, got {text!r}")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"{where}: cannot parse {text!r}: {exc.msg}") from None
    names: set[str] = set()
    _check(tree.body, text, where, names, allow_compare=False)
    return Expr(text.strip(), tree.body, frozenset(names))


def _check(node: ast.AST, text: str, where: str, names: set[str], allow_compare: bool) -> None:
    bad = f"{where}: {text!r}: "
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(bad + f"constant {node.value!r} is not a number")
        return
    if isinstance(node, (ast.Name, ast.Attribute)):
        name = _dotted(node)
        if name is None:
            raise ExpressionError(bad + "only plain dotted names may be used")
        if name in FUNCTIONS:
            raise ExpressionError(bad + f"function {name!r} used as a value")
        names.add(name)
        return
    if isinstance(node, ast.BinOp):
        if not isinstance(node.op, _BINOPS):
            raise ExpressionError(bad + f"operator {type(node.op).__name__} is not allowed")
        _check(node.left, text, where, names, False)
        _check(node.right, text, where, names, False)
        return
    if isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, (ast.USub, ast.UAdd)):
            raise ExpressionError(bad + f"operator {type(node.op).__name__} is not allowed")
        _check(node.operand, text, where, names, False)
        return
    if isinstance(node, ast.Compare):
        if not allow_compare or len(node.ops) != 1 or not isinstance(node.ops[0], _CMPOPS):
            raise ExpressionError(bad + "a comparison may only be the condition of if_else")
        _check(node.left, text, where, names, False)
        _check(node.comparators[0], text, where, names, False)
        return
    if isinstance(node, ast.Call):
        fname = node.func.id if isinstance(node.func, ast.Name) else None
        if fname not in FUNCTIONS:
            raise ExpressionError(
                bad + f"unknown function {ast.unparse(node.func)!r}; "
                f"allowed: {', '.join(sorted(FUNCTIONS))}"
            )
        if node.keywords or len(node.args) != FUNCTIONS[fname]:
            raise ExpressionError(bad + f"{fname} takes {FUNCTIONS[fname]} positional argument(s)")
        for i, arg in enumerate(node.args):
            _check(arg, text, where, names, allow_compare=(fname == "if_else" and i == 0))
        return
    raise ExpressionError(bad + f"{type(node).__name__} is not allowed in an expression")


class Backend:
    """Maps the expression language onto a symbolic library."""

    name = "abstract"
    functions: Mapping[str, Callable[..., Any]] = {}

    def constant(self, value: float) -> Any:
        return value

    def compare(self, op: ast.cmpop, a: Any, b: Any) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError


class CasadiBackend(Backend):
    """CasADi ``SX`` backend."""

    name = "casadi"

    def __init__(self) -> None:
        import casadi as ca

        self.ca = ca
        self.functions = {
            "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "asin": ca.asin, "acos": ca.acos,
            "atan": ca.atan, "atan2": ca.atan2, "sinh": ca.sinh, "cosh": ca.cosh,
            "tanh": ca.tanh, "exp": ca.exp, "log": ca.log, "sqrt": ca.sqrt, "abs": ca.fabs,
            "sign": ca.sign, "min": ca.fmin, "max": ca.fmax, "if_else": ca.if_else,
        }

    def compare(self, op: ast.cmpop, a: Any, b: Any) -> Any:
        if isinstance(op, ast.Lt):
            return a < b
        if isinstance(op, ast.LtE):
            return a <= b
        if isinstance(op, ast.Gt):
            return a > b
        return a >= b


class SympyBackend(Backend):
    """SymPy backend, for printing equations."""

    name = "sympy"

    def __init__(self) -> None:
        import sympy as sp

        self.sp = sp
        self.functions = {
            "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "asin": sp.asin, "acos": sp.acos,
            "atan": sp.atan, "atan2": sp.atan2, "sinh": sp.sinh, "cosh": sp.cosh,
            "tanh": sp.tanh, "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt, "abs": sp.Abs,
            "sign": sp.sign, "min": sp.Min, "max": sp.Max,
            "if_else": lambda c, a, b: sp.Piecewise((a, c), (b, True)),
        }

    def constant(self, value: float) -> Any:
        v = float(value)
        return self.sp.Integer(int(v)) if v.is_integer() else self.sp.Float(v)

    def compare(self, op: ast.cmpop, a: Any, b: Any) -> Any:
        sp = self.sp
        table = {ast.Lt: sp.Lt, ast.LtE: sp.Le, ast.Gt: sp.Gt, ast.GtE: sp.Ge}
        return table[type(op)](a, b)


class _Walker:
    def __init__(self, resolve: Callable[[str], Any], backend: Backend, text: str):
        self.resolve = resolve
        self.backend = backend
        self.text = text

    def visit(self, node: ast.AST) -> Any:
        if isinstance(node, ast.Constant):
            return self.backend.constant(float(node.value))  # type: ignore[arg-type]
        if isinstance(node, (ast.Name, ast.Attribute)):
            return self.resolve(_dotted(node) or "")
        if isinstance(node, ast.BinOp):
            a, b = self.visit(node.left), self.visit(node.right)
            op = node.op
            if isinstance(op, ast.Add):
                return a + b
            if isinstance(op, ast.Sub):
                return a - b
            if isinstance(op, ast.Mult):
                return a * b
            if isinstance(op, ast.Div):
                return a / b
            return a**b
        if isinstance(node, ast.UnaryOp):
            v = self.visit(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.Compare):
            return self.backend.compare(
                node.ops[0], self.visit(node.left), self.visit(node.comparators[0])
            )
        if isinstance(node, ast.Call):
            assert isinstance(node.func, ast.Name)  # guaranteed by parse()
            args = [self.visit(a) for a in node.args]
            return self.backend.functions[node.func.id](*args)
        raise ExpressionError(f"{self.text!r}: cannot evaluate {type(node).__name__}")


_CASADI: CasadiBackend | None = None
_SYMPY: SympyBackend | None = None


def casadi_backend() -> CasadiBackend:
    """The shared CasADi backend."""
    global _CASADI
    if _CASADI is None:
        _CASADI = CasadiBackend()
    return _CASADI


def sympy_backend() -> SympyBackend:
    """The shared SymPy backend."""
    global _SYMPY
    if _SYMPY is None:
        _SYMPY = SympyBackend()
    return _SYMPY
