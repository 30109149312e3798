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
import functools
import math
import re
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
    where : str
        Who owns it (element or parameter name), for messages.
    """

    text: str
    tree: ast.AST = field(repr=False, compare=False)
    names: frozenset[str] = field(compare=False)
    where: str = field(default="", compare=False)

    def evaluate(self, resolve: Callable[[str], Any], backend: Backend) -> Any:
        """Evaluate with ``resolve(name)`` giving the value of each free name."""
        return _Walker(resolve, backend, self.text).visit(self.tree)

    def __str__(self) -> str:
        return self.text


#: Longest expression text accepted (characters); machine-generated laws of large models
#: stay far below it.
MAX_CHARS = 20_000_000


def is_finite(value: Any) -> bool:
    """Whether a number is finite as a float (an integer too large for a float is not)."""
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _quote(text: str, limit: int = 160) -> str:
    """The text for a message: ``repr`` of it, shortened in the middle when long."""
    if len(text) <= limit:
        return repr(text)
    half = limit // 2
    return repr(text[:half] + " ... " + text[-half:]) + f" ({len(text)} characters)"


def parse(text: str | float | int | Expr, *, where: str = "") -> Expr:
    """Parse ``text`` into an :class:`Expr`, rejecting anything unsafe.

    Expressions of any length are accepted (the checker and the evaluator are
    iterative): long machine-generated laws, with hundreds of thousands of terms, parse.
    Arithmetic on literal numbers that cannot give a finite number (``1/0``,
    ``R0*(1/(2-2))``, ``10**400``, ``log(0)``) is refused here, naming the owner.

    Parameters
    ----------
    text : str or number
        The expression. Numbers are accepted and turned into constant expressions.
    where : str
        Who owns the expression (an element or parameter name), used in error messages.

    Raises
    ------
    ExpressionError
        Naming ``where``, the text and what is wrong.
    """
    if isinstance(text, Expr):
        return text
    if isinstance(text, str):
        return _parse_text(text, where)
    if isinstance(text, bool):
        raise ExpressionError(f"{where}: a boolean is not an expression")
    if isinstance(text, (int, float)):
        if not is_finite(text):
            raise ExpressionError(f"{where}: non-finite number {str(text)[:40]}")
        text = repr(float(text))
    if not isinstance(text, str):
        raise ExpressionError(f"{where}: expected an expression string, got {text!r}")
    return _parse_text(text, where)


@functools.lru_cache(maxsize=4096)
def _parse_text(text: str, where: str) -> Expr:
    """:func:`parse` of a string, cached (an :class:`Expr` is immutable): a model's laws
    are parsed once however often the derivation evaluates them."""
    if not text.strip():
        raise ExpressionError(f"{where}: expected an expression string, got {text!r}")
    if len(text) > MAX_CHARS:
        raise ExpressionError(f"{where}: expression of {len(text)} characters is longer than "
                              f"the limit {MAX_CHARS}")
    body = text.strip()
    tree: ast.AST
    try:
        tree = ast.parse(body, mode="eval").body
    except SyntaxError as exc:
        if "too many nested" not in str(exc.msg):
            raise ExpressionError(f"{where}: cannot parse {_quote(text)}: {exc.msg}") from None
        tree = _parse_long(body, where)
    except (RecursionError, MemoryError):
        # Python's own parser refuses very deep trees: read the safe grammar ourselves
        tree = _parse_long(body, where)
    names: set[str] = set()
    _check(tree, text, where, names)
    return Expr(body, tree, frozenset(names), where)


def _children(node: ast.AST) -> tuple[ast.AST, ...]:
    if isinstance(node, ast.BinOp):
        return (node.left, node.right)
    if isinstance(node, ast.UnaryOp):
        return (node.operand,)
    if isinstance(node, ast.Compare):
        return (node.left, *node.comparators)
    if isinstance(node, ast.Call):
        return tuple(node.args)
    return ()


_CONST_FUNCS: dict[str, Callable[..., float]] = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin,
    "acos": math.acos, "atan": math.atan, "atan2": math.atan2, "sinh": math.sinh,
    "cosh": math.cosh, "tanh": math.tanh, "exp": math.exp, "log": math.log,
    "sqrt": math.sqrt, "abs": abs, "sign": lambda v: float((v > 0) - (v < 0)),
    "min": min, "max": max, "if_else": lambda c, a, b: a if c else b,
}
_OPSYM = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}


def _fold(node: ast.AST, args: list[float | None], bad: str) -> float | None:
    """The value of a node whose operands are all constants, else ``None``; arithmetic
    that cannot give a finite real number is an :class:`ExpressionError`."""
    if isinstance(node, ast.Constant):
        try:
            c = float(node.value)  # type: ignore[arg-type]
        except OverflowError:
            raise ExpressionError(bad + f"the number {str(node.value)[:40]} is too large "
                                  f"(not a finite float)") from None
        if not math.isfinite(c):
            raise ExpressionError(bad + f"non-finite number {node.value!r}")
        return c
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) and args[1] == 0.0:
        left = "..." if args[0] is None else repr(args[0])
        raise ExpressionError(bad + f"division by zero ({left} / 0): the value is not finite")
    if not args or any(a is None for a in args):
        return None
    xs = [float(a) for a in args if a is not None]
    what = "a constant sub-expression"
    v: Any
    try:
        if isinstance(node, ast.BinOp):
            a, b = xs
            what = f"{a!r} {_OPSYM[type(node.op)]} {b!r}"
            if isinstance(node.op, ast.Add):
                v = a + b
            elif isinstance(node.op, ast.Sub):
                v = a - b
            elif isinstance(node.op, ast.Mult):
                v = a * b
            elif isinstance(node.op, ast.Div):
                v = a / b
            else:
                v = a**b
        elif isinstance(node, ast.UnaryOp):
            what = repr(xs[0])
            v = -xs[0] if isinstance(node.op, ast.USub) else xs[0]
        elif isinstance(node, ast.Compare):
            a, b = xs
            cmp = node.ops[0]
            v = float(a < b if isinstance(cmp, ast.Lt) else a <= b if isinstance(cmp, ast.LtE)
                      else a > b if isinstance(cmp, ast.Gt) else a >= b)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            what = f"{node.func.id}({', '.join(repr(a) for a in xs)})"
            v = _CONST_FUNCS[node.func.id](*xs)
        else:  # pragma: no cover - _check admits nothing else
            return None
    except ZeroDivisionError:
        raise ExpressionError(bad + f"division by zero in {what}: the value is not "
                              f"finite") from None
    except OverflowError:
        raise ExpressionError(bad + f"{what} overflows: the value is not finite") from None
    except ValueError:
        raise ExpressionError(bad + f"{what} is undefined (outside the function's "
                              f"domain)") from None
    if isinstance(v, complex) or not math.isfinite(float(v)):
        raise ExpressionError(bad + f"{what} is not a finite real number")
    return float(v)


def _check(tree: ast.AST, text: str, where: str, names: set[str]) -> None:
    """Admit only the safe grammar (iteratively: any depth) and fold literal arithmetic."""
    bad = f"{where}: {_quote(text)}: "
    stack: list[tuple[ast.AST, bool, bool]] = [(tree, False, False)]
    const: dict[int, float | None] = {}
    while stack:
        node, allow_compare, done = stack.pop()
        kids = _children(node)
        if done:
            const[id(node)] = _fold(node, [const.pop(id(k), None) for k in kids], bad)
            continue
        _check_node(node, bad, names, allow_compare)
        stack.append((node, allow_compare, True))
        is_if = isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
            and node.func.id == "if_else"
        for i in range(len(kids) - 1, -1, -1):
            stack.append((kids[i], is_if and i == 0, False))


def _check_node(node: ast.AST, bad: str, names: set[str], allow_compare: bool) -> None:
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
        return
    if isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, (ast.USub, ast.UAdd)):
            raise ExpressionError(bad + f"operator {type(node.op).__name__} is not allowed")
        return
    if isinstance(node, ast.Compare):
        if not allow_compare or len(node.ops) != 1 or not isinstance(node.ops[0], _CMPOPS):
            raise ExpressionError(bad + "a comparison may only be the condition of if_else")
        return
    if isinstance(node, ast.Call):
        fname = node.func.id if isinstance(node.func, ast.Name) else None
        if fname not in FUNCTIONS:
            raise ExpressionError(
                bad + f"unknown function {ast.unparse(node.func)[:80]!r}; "
                f"allowed: {', '.join(sorted(FUNCTIONS))}"
            )
        if node.keywords or len(node.args) != FUNCTIONS[fname]:
            raise ExpressionError(bad + f"{fname} takes {FUNCTIONS[fname]} positional argument(s)")
        return
    raise ExpressionError(bad + f"{type(node).__name__} is not allowed in an expression")


# -- a parser for very long expressions (Python's refuses deep trees) ----------------------
_TOKEN = re.compile(r"""
    \s*(?:
      (?P<num>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)
    | (?P<name>[A-Za-z_][A-Za-z_0-9]*(?:\s*\.\s*[A-Za-z_][A-Za-z_0-9]*)*)
    | (?P<op>\*\*|<=|>=|[-+*/<>(),])
    )""", re.VERBOSE)
_BIN = {"+": (2, ast.Add), "-": (2, ast.Sub), "*": (3, ast.Mult), "/": (3, ast.Div),
        "**": (5, ast.Pow)}
_CMP = {"<": ast.Lt, "<=": ast.LtE, ">": ast.Gt, ">=": ast.GtE}
_UNARY_PREC = 4


def _parse_long(text: str, where: str) -> ast.expr:
    """Shunting-yard parse of the safe grammar into :mod:`ast` nodes, without recursion."""
    return _LongParser(text, where).parse()


def _dotted_node(name: str) -> ast.expr:
    node: ast.expr = ast.Name(id=name.split(".")[0])
    for part in name.split(".")[1:]:
        node = ast.Attribute(value=node, attr=part)
    return node


class _LongParser:
    """Operands go to ``out``; operators, parentheses and open calls wait on ``ops``:
    ``("bin", sym)``, ``("un", sym)``, ``("(", None)``, ``("call", [name, 0, base])``."""

    def __init__(self, text: str, where: str):
        self.text = text
        self.bad = f"{where}: cannot parse {_quote(text)}: "
        self.out: list[ast.expr] = []
        self.ops: list[tuple[str, Any]] = []
        self.expect_operand = True

    def fail(self, what: str) -> ExpressionError:
        return ExpressionError(self.bad + what)

    def parse(self) -> ast.expr:
        text, pos = self.text, 0
        while pos < len(text):
            m = _TOKEN.match(text, pos)
            if m is None or m.end() == pos:
                rest = text[pos:].strip()
                if not rest:
                    break
                raise self.fail(f"unexpected {rest[:20]!r}")
            pos = m.end()
            if m.group("num") is not None:
                self.number(m.group("num"))
            elif m.group("name") is not None:
                nxt = _TOKEN.match(text, pos)
                is_call = nxt is not None and nxt.group("op") == "("
                self.name(re.sub(r"\s+", "", m.group("name")), is_call)
                if is_call:
                    assert nxt is not None
                    pos = nxt.end()
            else:
                self.operator(m.group("op"))
        if self.expect_operand:
            raise self.fail("unexpected end")
        while self.ops:
            if self.ops[-1][0] in ("(", "call"):
                raise self.fail("unbalanced '('")
            self.reduce_top()
        if len(self.out) != 1:  # pragma: no cover - the grammar leaves one tree
            raise self.fail("malformed")
        return self.out[0]

    def reduce_top(self) -> None:
        kind, val = self.ops.pop()
        out = self.out
        try:
            if kind == "un":
                out.append(ast.UnaryOp(op=ast.USub() if val == "-" else ast.UAdd(),
                                       operand=out.pop()))
            elif val in _CMP:
                right, left = out.pop(), out.pop()
                out.append(ast.Compare(left=left, ops=[_CMP[val]()], comparators=[right]))
            else:
                right, left = out.pop(), out.pop()
                out.append(ast.BinOp(left=left, op=_BIN[val][1](), right=right))
        except IndexError:
            raise self.fail(f"operator {val!r} lacks an operand") from None

    @staticmethod
    def prec(entry: tuple[str, Any]) -> int:
        kind, val = entry
        if kind == "un":
            return _UNARY_PREC
        return 1 if val in _CMP else _BIN[val][0]

    def number(self, lit: str) -> None:
        if not self.expect_operand:
            raise self.fail(f"unexpected number {lit!r}")
        self.out.append(ast.Constant(value=int(lit) if lit.isdigit() else float(lit)))
        self.expect_operand = False

    def name(self, name: str, is_call: bool) -> None:
        if not self.expect_operand:
            raise self.fail(f"unexpected name {name!r}")
        if is_call:
            self.ops.append(("call", [name, 0, len(self.out)]))
            self.ops.append(("(", None))
            return
        self.out.append(_dotted_node(name))
        self.expect_operand = False

    def operator(self, op: str) -> None:
        ops = self.ops
        if op == "(":
            if not self.expect_operand:
                raise self.fail("unexpected '('")
            ops.append(("(", None))
        elif op in (")", ","):
            self.close(op)
        elif self.expect_operand:
            if op not in ("+", "-"):
                raise self.fail(f"unexpected {op!r}")
            ops.append(("un", op))
        else:
            entry = ("bin", op)
            p, right_assoc = self.prec(entry), op == "**"
            while ops and ops[-1][0] in ("bin", "un") and (
                    self.prec(ops[-1]) > p or (self.prec(ops[-1]) == p and not right_assoc)):
                self.reduce_top()
            ops.append(entry)
            self.expect_operand = True

    def close(self, op: str) -> None:
        """``)`` ends a group or a call; ``,`` ends one argument of a call."""
        ops, out = self.ops, self.out
        empty_call = (op == ")" and len(ops) > 1 and ops[-1][0] == "(" and ops[-2][0] == "call"
                      and len(out) == ops[-2][1][2])
        if self.expect_operand and not empty_call:
            raise self.fail(f"unexpected {op!r}")
        while ops and ops[-1][0] != "(":
            self.reduce_top()
        if not ops:
            raise self.fail(f"unbalanced {op!r}")
        if op == ",":
            if len(ops) < 2 or ops[-2][0] != "call":
                raise self.fail("',' outside a function call")
            self.expect_operand = True
            return
        ops.pop()  # the "("
        if ops and ops[-1][0] == "call":
            fname, _, base = ops.pop()[1]
            args = out[base:]
            del out[base:]
            out.append(ast.Call(func=_dotted_node(fname), args=args, keywords=[]))
        self.expect_operand = False


class Backend:
    """Maps the expression language onto a symbolic library."""

    name = "abstract"
    functions: Mapping[str, Callable[..., Any]] = {}

    def constant(self, value: float) -> Any:
        return value

    def compare(self, op: ast.cmpop, a: Any, b: Any) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def power(self, a: Any, b: Any) -> Any:
        return a**b


class CasadiBackend(Backend):
    """CasADi ``SX`` backend."""

    name = "casadi"

    def __init__(self) -> None:
        import casadi as ca

        from . import simplify as smp  # exp/log pairs and powers removed (see there)

        self.ca, self.smp = ca, smp
        self.functions = {
            "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "asin": ca.asin, "acos": ca.acos,
            "atan": ca.atan, "atan2": ca.atan2, "sinh": ca.sinh, "cosh": ca.cosh,
            "tanh": ca.tanh, "exp": smp.exp, "log": smp.log, "sqrt": smp.sqrt, "abs": ca.fabs,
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

    def power(self, a: Any, b: Any) -> Any:
        return self.smp.power(a, b)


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
    """Evaluates a checked tree bottom-up with an explicit stack (any depth)."""

    def __init__(self, resolve: Callable[[str], Any], backend: Backend, text: str):
        self.resolve = resolve
        self.backend = backend
        self.text = text

    def visit(self, tree: ast.AST) -> Any:
        vals: dict[int, Any] = {}
        stack: list[tuple[ast.AST, bool]] = [(tree, False)]
        while stack:
            node, done = stack.pop()
            kids = _children(node)
            if not done:
                if isinstance(node, ast.Constant):
                    vals[id(node)] = self.backend.constant(float(node.value))  # type: ignore[arg-type]
                elif isinstance(node, (ast.Name, ast.Attribute)):
                    vals[id(node)] = self.resolve(_dotted(node) or "")
                elif kids:
                    stack.append((node, True))
                    stack.extend((k, False) for k in reversed(kids))
                else:
                    raise ExpressionError(f"{self.text!r}: cannot evaluate "
                                          f"{type(node).__name__}")
                continue
            args = [vals.pop(id(k)) for k in kids]
            try:
                vals[id(node)] = self._combine(node, args)
            except (ZeroDivisionError, OverflowError) as exc:
                # plain numbers met at evaluation (names bound to numbers)
                raise ExpressionError(f"{_quote(self.text)}: {exc}: the value is not "
                                      f"finite") from None
        return vals[id(tree)]

    def _combine(self, node: ast.AST, args: list[Any]) -> Any:
        if isinstance(node, ast.BinOp):
            a, b = args
            op = node.op
            if isinstance(op, ast.Add):
                return a + b
            if isinstance(op, ast.Sub):
                return a - b
            if isinstance(op, ast.Mult):
                return a * b
            if isinstance(op, ast.Div):
                return a / b
            return self.backend.power(a, b)
        if isinstance(node, ast.UnaryOp):
            return -args[0] if isinstance(node.op, ast.USub) else args[0]
        if isinstance(node, ast.Compare):
            return self.backend.compare(node.ops[0], args[0], args[1])
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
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
