"""Property-based tests (Hypothesis): random bond graphs and mutated model files.

For every random bond graph either ``derive`` succeeds, power is conserved by every
junction, TF and GY (to 1e-9), the energy audit balances, and the exact linearization
equals central finite differences; or a featherbond error is raised. For every mutated
model file either it loads or a ``ModelFileError`` naming a line is raised. Never any other
exception. ``make test`` runs the ``fast`` profile, ``make fuzz`` the ``fuzz`` profile.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import event, given, note  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import featherbond.bondgraph as fb  # noqa: E402
from featherbond.bondgraph.dae import consistent_initial  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "models"

# -- random bond graphs ---------------------------------------------------------------------
POSITIVE = st.floats(0.2, 5.0, allow_nan=False)
MODULUS = st.one_of(st.floats(0.3, 3.0), st.floats(-3.0, -0.3), st.just(0.0))
# storage and resistors often, sources (which constrain causality) less often
ELEMENTS = ("I", "C", "R") * 3 + ("Rlaw", "Claw") * 2 + ("Se", "Sf", "MSe", "MSf")


@st.composite
def bond_graphs(draw: st.DrawFn) -> fb.BondGraph:
    """Trees (and, sometimes, loops) of 0- and 1-junctions, joined directly or through a
    TF, GY or MTF, with random elements on random bond directions."""
    g = fb.BondGraph("random")
    n_j = draw(st.integers(1, 4))
    kinds = [draw(st.sampled_from(["0", "1"])) for _ in range(n_j)]
    for i, k in enumerate(kinds):
        g.add(fb.Zero(f"J{i}") if k == "0" else fb.One(f"J{i}"))
    n_tp = 0

    def join(a: str, b: str) -> None:
        nonlocal n_tp
        via = draw(st.sampled_from(["bond", "bond", "TF", "GY", "MTF"]))
        flip = draw(st.booleans())
        if via == "bond":
            g.connect(*((b, a) if flip else (a, b)))
            return
        name = f"T{n_tp}"
        n_tp += 1
        if via == "MTF":
            g.add(fb.MTF(name, f"{draw(st.floats(1.5, 3.0))!r} + sin(t)"))
        else:
            g.add((fb.TF if via == "TF" else fb.GY)(name, draw(MODULUS)))
        g.connect(a, f"{name}.1")
        g.connect(f"{name}.2", b)

    for i in range(1, n_j):
        join(f"J{draw(st.integers(0, i - 1))}", f"J{i}")
    if n_j >= 2 and draw(st.booleans()):  # a loop
        a, b = draw(st.sampled_from([(i, j) for i in range(n_j) for j in range(n_j) if i < j]))
        join(f"J{a}", f"J{b}")
    n_e = 0
    for i in range(n_j):
        for _ in range(draw(st.integers(1, 3))):
            kind = draw(st.sampled_from(ELEMENTS))
            name = f"E{n_e}"
            n_e += 1
            value = draw(POSITIVE)
            if kind == "Rlaw":
                el: fb.Element = fb.R(name, law=f"{value!r}*f + f**3",
                                      law_f=None if draw(st.booleans()) else "e")
            elif kind == "Claw":
                el = fb.C(name, 1.0, law=f"{value!r}*q + q**3",
                          initial=draw(st.floats(-1, 1)))
            elif kind in ("MSe", "MSf"):
                el = getattr(fb, kind)(name, f"{value!r}*sin(t)")
            elif kind in ("I", "C"):
                el = getattr(fb, kind)(name, value, initial=draw(st.floats(-1, 1)))
            else:
                el = getattr(fb, kind)(name, value)
            g.add(el)
            into = draw(st.booleans())
            g.connect(*((f"J{i}", name) if into else (name, f"J{i}")))
    return g


def junction_power_residuals(model: fb.CompiledModel, x: np.ndarray, t: float,
                             floor: float = 1e-12) -> list[float]:
    """Net power into every junction, TF, GY and MTF, relative to the largest bond power
    (at least ``floor``)."""
    s = model.system
    e, f = model.bond_function()(x, s.u0, t, model.param_values)
    e, f = np.asarray(e).ravel(), np.asarray(f).ravel()
    power = e * f  # along each bond's half-arrow
    scale = max(float(np.max(np.abs(power))), floor)
    out = []
    for path, fe in s.flat.elements.items():
        if fe.kind not in ("0", "1", "TF", "GY", "MTF", "MGY"):
            continue
        net = 0.0
        for b in fe.ports:
            bond = s.flat.bonds[b]
            net += power[b] if bond.head[0] == path else -power[b]
        out.append(abs(net) / scale)
    return out


@given(bond_graphs(), st.integers(0, 2**32 - 1))
def test_random_bond_graphs_derive_conserve_power_and_linearize_exactly_or_raise_named(
        graph: fb.BondGraph, seed: int) -> None:
    try:
        system = fb.derive(graph)
        model = fb.compile_model(system)
    except fb.BondGraphError as exc:
        note(f"refused: {type(exc).__name__}: {exc}")
        event(f"refused: {type(exc).__name__}")
        return
    event(f"derived, {min(model.n_states, 3)}+ states")
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, model.n_states)
    t = float(rng.uniform(0, 1))
    xz = x
    if system.kind == "dae":  # the algebraic unknowns at that point (or a named refusal)
        try:
            xz = np.concatenate([x, consistent_initial(model, x, t0=t)])
        except (fb.InconsistentInitialError, fb.DAEIndexError) as exc:
            note(f"DAE point refused: {type(exc).__name__}: {exc}")
            event(f"DAE point refused: {type(exc).__name__}")
            return
        event("derived as a DAE")
    # power conservation of the junctions and two-ports, at a random point
    # (a DAE's unknowns come from Newton: 3e-18 where the exact flow is 0, so powers of
    # 1e-19 W are noise, not a scale)
    res = junction_power_residuals(model, xz, t, 1e-12 if system.kind == "ode" else 1e-9)
    assert max(res, default=0.0) < 1e-9
    # exact linearization equals central finite differences
    lin = fb.linearize(model, x0=x, t0=t)
    a_fd, b_fd = fb.finite_difference_jacobians(model, x, t0=t)
    scale = max(1.0, float(np.max(np.abs(lin.A), initial=0.0)))
    np.testing.assert_allclose(lin.A, a_fd, atol=1e-5 * scale, rtol=1e-5)
    np.testing.assert_allclose(lin.B, b_fd, atol=1e-5 * scale, rtol=1e-5)
    # the energy audit balances over a short run (when the random system can be run)
    audit = fb.energy_audit(model, (0.0, 0.2), n_out=5, rtol=1e-9, atol=1e-11,
                            max_abs=1e6)
    if audit.status == 0:
        # absolute (J): a lossless exchange between storages has a tiny net change, so a
        # residual relative to it would measure only the solver's tolerance
        scale = max(1.0, float(np.max(np.abs(audit.supplied))),
                    float(np.max(np.abs(audit.dissipated))), float(np.max(np.abs(audit.stored))))
        assert float(np.max(np.abs(audit.residual))) < 1e-6 * scale


# -- mutated model files -------------------------------------------------------------------
FILES = {p.name: p.read_text() for p in sorted(EXAMPLES.glob("*.toml"))}
JUNK = st.sampled_from(['"x"', "-1", "0", "1e999", "nan", "[]", "{}", "true", '"1/0"',
                        '"__import__(\'os\')"', '"a.b.c"', "'", '"', "=", "[[bonds]]",
                        "[elements.X]", 'type = "Q"', "9" * 400, '"' + "+".join("q" * 3) + '"'])


@st.composite
def mutated_files(draw: st.DrawFn) -> str:
    text = FILES[draw(st.sampled_from(sorted(FILES)))]
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        op = draw(st.sampled_from(["delete", "duplicate", "value", "key", "truncate",
                                   "insert", "swap"]))
        line = lines[i]
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, line)
        elif op == "value" and "=" in line:
            key = line.split("=", 1)[0]
            lines[i] = f"{key}= {draw(JUNK)}"
        elif op == "key" and "=" in line:
            lines[i] = draw(st.sampled_from(["typo", "type", "from", "to", "law", "x y"])) \
                + " =" + line.split("=", 1)[1]
        elif op == "truncate":
            cut = draw(st.integers(0, max(len(line) - 1, 0)))
            lines = lines[:i] + [line[:cut]]
        elif op == "insert":
            lines.insert(i, draw(JUNK))
        else:
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
    return "\n".join(lines) + "\n"


@given(mutated_files())
def test_mutated_model_files_load_or_raise_model_file_error_with_a_line(text: str) -> None:
    try:
        graph = fb.loads(text, path="mutated.toml")
    except fb.ModelFileError as exc:
        note(str(exc))
        event("ModelFileError")
        assert exc.path == "mutated.toml"
        assert exc.line is None or 1 <= exc.line <= text.count("\n") + 1
        assert exc.line is not None, f"no line in: {exc}"
        return
    assert isinstance(graph, fb.BondGraph)
    event("loaded")
    try:  # a file that loads derives, or is refused by name
        fb.derive(graph)
    except fb.BondGraphError:
        pass


def test_the_example_files_load_unmutated():
    for name, text in FILES.items():
        assert isinstance(fb.loads(text, path=name), fb.BondGraph)


@given(st.floats(allow_nan=False, allow_infinity=False), st.floats(-5, 5))
def test_literal_arithmetic_either_folds_to_a_finite_number_or_is_an_expression_error(
        a: float, b: float) -> None:
    from featherbond.bondgraph.expr import casadi_backend, parse

    text = f"({a!r}) ** ({b!r}) / ({a!r} - 1)"
    try:
        e = parse(text)
    except fb.ExpressionError:
        return
    assert not e.names  # only literals: parse folded it
    v = float(e.evaluate(lambda _n: 0.0, casadi_backend()))
    assert math.isfinite(v)


# -- the fallback parser reads the same language as Python's ---------------------------------
LEAVES = st.sampled_from(["x", "y", "a.b", "2", "0.5", "3e-1", "7"])


def _grow(children: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/", "**"]), children,
                       st.booleans()).map(
        lambda p: f"({p[0]}) {p[1]} {p[2]}" if p[3] else f"{p[0]} {p[1]} {p[2]}")
    return st.one_of(
        binary,
        children.map(lambda c: f"-{c}"),
        children.map(lambda c: f"sin({c})"),
        st.tuples(children, children).map(lambda p: f"atan2({p[0]}, {p[1]})"),
        st.tuples(children, st.sampled_from(["<", "<=", ">", ">="]), children, children,
                  children).map(lambda p: f"if_else({p[0]} {p[1]} {p[2]}, {p[3]}, {p[4]})"),
    )


@given(st.recursive(LEAVES, _grow, max_leaves=12))
def test_the_iterative_parser_and_pythons_agree(text: str) -> None:
    import casadi as ca

    from featherbond.bondgraph.expr import Expr, _check, _parse_long, casadi_backend, parse

    try:
        ref = parse(text)
    except fb.ExpressionError:
        return  # refused (e.g. literal division by zero): nothing to compare
    tree = _parse_long(text, "w")
    names: set[str] = set()
    _check(tree, text, "w", names)
    assert frozenset(names) == ref.names
    env = {"x": ca.DM(0.7), "y": ca.DM(1.3), "a.b": ca.DM(0.4)}
    want = float(ref.evaluate(env.__getitem__, casadi_backend()))
    got = float(Expr(text, tree, frozenset(names)).evaluate(env.__getitem__, casadi_backend()))
    assert got == want or (math.isnan(got) and math.isnan(want))
