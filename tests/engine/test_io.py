"""Model files (featherbond.bondgraph.io): round trips, shared components, errors."""

from __future__ import annotations

import os
import textwrap
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from featherbond.bondgraph import examples as ex
from featherbond.bondgraph.equations import derive
from featherbond.bondgraph.errors import ModelFileError
from featherbond.bondgraph.graph import BondGraph
from featherbond.bondgraph.io import FORMAT, dump_model, load_model, loads, save_model

MODELS = Path(__file__).resolve().parents[2] / "examples" / "models"


# ---------------------------------------------------------------------------------------
# a nested component example, the same as examples/models/rc_ladder.toml
# ---------------------------------------------------------------------------------------
def rc_cell() -> BondGraph:
    cell = BondGraph("cell")
    cell.parameter("Rv", 100.0, unit="ohm", positive=True)
    cell.parameter("Cv", 1e-3, unit="F", positive=True)
    cell.element("1", "s")
    cell.element("R", "R", "Rv")
    cell.element("0", "p")
    cell.element("C", "C", "Cv")
    cell.connect("s", "R")
    cell.connect("s", "p")
    cell.connect("p", "C")
    cell.expose("a", "s")
    cell.expose("b", "p")
    return cell


def rc_ladder() -> BondGraph:
    cell = rc_cell()
    ladder = BondGraph("ladder", doc="two RC cells; the second has twice the resistance "
                       "of the first")
    ladder.parameter("Rs", 100.0, unit="ohm")
    ladder.parameter("Cs", 1e-3, unit="F")
    ladder.add(cell, "c1", {"Rv": "Rs", "Cv": "Cs"})
    ladder.add(cell, "c2", {"Rv": "2*Rs", "Cv": "Cs"})
    ladder.connect("c1.b", "c2.a")
    ladder.expose("in", "c1.a")
    ladder.expose("out", "c2.b")
    g = BondGraph("rc_ladder", doc="Two two-cell RC ladders in series, loaded by a resistor")
    g.parameter("V0", 1.0, unit="V", doc="supply step")
    g.parameter("R0", 100.0, unit="ohm", positive=True)
    g.parameter("C0", 1e-3, unit="F", positive=True, source="a textbook ladder")
    g.element("Se", "V", "V0")
    g.element("R", "load", "10*R0")
    g.add(ladder, "L1", {"Rs": "R0", "Cs": "C0"})
    g.add(ladder, "L2", {"Rs": "2*R0", "Cs": "C0/2"})
    g.connect("V", "L1.in")
    g.connect("L1.out", "L2.in")
    g.connect("L2.out", "load")
    g.signal("p_load", "load.e*load.f")
    g.output("v_out", "L2.c2.C.e")
    g.output("p_load", "p_load")
    g.integrator("energy", "p_load", 0.0)
    return g


DERIVABLE: dict[str, Callable[[], BondGraph]] = {
    "rc": ex.rc_circuit,
    "rlc": ex.rlc_series,
    "msd_chain_3": lambda: ex.msd_chain(3),
    "dc_motor": ex.dc_motor,
    "pendulum": ex.pendulum,
    "rigid_body": ex.rigid_body,
    "geared_inertias": ex.geared_inertias,
    "resistive_loop": ex.resistive_loop,
    "rc_ladder": rc_ladder,
}
ALL: dict[str, Callable[[], BondGraph]] = {**DERIVABLE,
                                          "two_sources_conflict": ex.two_sources_conflict}


def assert_same_equations(a: BondGraph, b: BondGraph, trials: int = 4) -> None:
    """Both graphs derive the same x' = f and y = g (names, values, numbers)."""
    sa, sb = derive(a), derive(b)
    assert sa.states == sb.states
    assert sa.inputs == sb.inputs
    assert sa.outputs == sb.outputs
    assert sa.params == sb.params
    np.testing.assert_allclose(sa.param_values, sb.param_values, rtol=0, atol=0)
    np.testing.assert_allclose(sa.x0, sb.x0, rtol=0, atol=0)
    fa = ca.Function("fa", [sa.x, sa.u, sa.t, sa.p], [sa.f, sa.y])
    fb = ca.Function("fb", [sb.x, sb.u, sb.t, sb.p], [sb.f, sb.y])
    rng = np.random.default_rng(7)
    for _ in range(trials):
        x = rng.normal(size=sa.n_states)
        u = rng.normal(size=len(sa.inputs))
        t = float(rng.uniform(0, 10))
        p = sa.param_values * rng.uniform(0.5, 2.0, size=sa.param_values.size)
        for va, vb in zip(fa(x, u, t, p), fb(x, u, t, p), strict=True):
            np.testing.assert_allclose(np.asarray(va), np.asarray(vb), rtol=1e-12, atol=1e-12)


def line_of(text: str, marker: str = "# <-") -> int:
    """1-based line of ``marker`` in ``text``."""
    hits = [i for i, line in enumerate(text.splitlines(), start=1) if marker in line]
    assert len(hits) == 1, f"marker {marker!r} must be on exactly one line"
    return hits[0]


# ---------------------------------------------------------------------------------------
# round trips
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(ALL))
def test_round_trip_text_is_stable(name):
    text = dump_model(ALL[name]())
    assert text.startswith("# featherbond model file")
    assert f'format = "{FORMAT}"' in text
    assert dump_model(loads(text)) == text


@pytest.mark.parametrize("name", sorted(DERIVABLE))
def test_round_trip_derives_the_same_equations(name):
    g = DERIVABLE[name]()
    assert_same_equations(g, loads(dump_model(g)))


def test_round_trip_keeps_every_field():
    g = ex.pendulum()
    g.doc = 'a "quoted"\nmulti-line doc \\ with a backslash'
    g.parameter("extra", "2*l", unit="m", doc="derived", positive=True, source="eq. (3)")
    g.signal("vy_speed", "vy.f")
    g.expose("pivot", "w")
    h = loads(dump_model(g))
    assert h.name == g.name and h.doc == g.doc
    assert {k: vars(v) for k, v in h.parameters.items()} == \
        {k: vars(v) for k, v in g.parameters.items()}
    assert {k: e.to_dict() for k, e in h.elements.items()} == \
        {k: e.to_dict() for k, e in g.elements.items()}
    assert [(b.tail, b.head, b.name) for b in h.bonds] == \
        [(b.tail, b.head, b.name) for b in g.bonds]
    assert h.ports == g.ports and h.signals == g.signals and h.outputs == g.outputs
    assert h.integrators == g.integrators


def test_custom_bond_names_are_kept_and_default_names_omitted():
    g = BondGraph("named")
    g.element("Se", "E", 1.0)
    g.element("1", "J")
    g.element("I", "m", 1.0)
    g.connect("E", "J")
    g.connect("J", "m", name="to_mass")
    text = dump_model(g)
    assert 'name = "to_mass"' in text
    assert 'name = "b1"' not in text
    assert [b.name for b in loads(text).bonds] == ["b1", "to_mass"]


@pytest.mark.parametrize("file, build", [("rc.toml", ex.rc_circuit),
                                         ("dc_motor.toml", ex.dc_motor),
                                         ("rc_ladder.toml", rc_ladder)])
def test_example_files_match_the_python_models(file, build):
    g = load_model(MODELS / file)
    assert_same_equations(build(), g)
    text = dump_model(g)
    assert dump_model(loads(text)) == text


def test_nested_example_file_dumps_like_the_python_model():
    assert dump_model(load_model(MODELS / "rc_ladder.toml")) == dump_model(rc_ladder())


# ---------------------------------------------------------------------------------------
# shared and nested definitions
# ---------------------------------------------------------------------------------------
def test_shared_definition_is_written_once_and_shared_on_load():
    text = dump_model(rc_ladder())
    assert text.count("[components.cell]") == 1
    assert text.count("[components.ladder]") == 1
    assert text.index("[components.cell]") < text.index("[components.ladder]")
    g = loads(text)
    l1, l2 = g.instances["L1"].definition, g.instances["L2"].definition
    assert l1 is l2
    assert l1.instances["c1"].definition is l1.instances["c2"].definition
    assert g.instances["L2"].overrides == {"Rs": "2*R0", "Cs": "C0/2"}


def wheel(mass: float, with_damper: bool) -> BondGraph:
    w = BondGraph("wheel")
    w.parameter("m", mass, unit="kg", positive=True)
    w.element("1", "v")
    w.element("I", "M", "m")
    w.connect("v", "M")
    if with_damper:
        w.element("R", "b", 0.5)
        w.connect("v", "b")
    w.expose("hub", "v")
    return w


def test_different_definitions_with_the_same_name_are_disambiguated():
    g = BondGraph("cart")
    g.element("Se", "F", 1.0)
    g.element("0", "split")
    g.connect("F", "split")
    g.add(wheel(1.0, False), "front")
    g.add(wheel(2.0, True), "rear")
    g.connect("split", "front.hub")
    g.connect("split", "rear.hub")
    text = dump_model(g)
    assert "[components.wheel]" in text and "[components.wheel_2]" in text
    assert 'component = "wheel_2"' in text
    h = loads(text)
    front, rear = h.instances["front"].definition, h.instances["rear"].definition
    assert front is not rear
    assert front.name == rear.name == "wheel"
    assert "b" in rear.elements and "b" not in front.elements
    assert dump_model(h) == text
    assert_same_equations(g, h)


NESTED_SCOPES = """\
format = "featherbond-model/1"
[model]
name = "outer"
[elements.E]
type = "Se"
effort = 1.0
[instances.a]
component = "pair"
[[bonds]]
from = "E"
to = "a.p"

[components.pair]
[components.pair.elements.J]
type = "0"
[components.pair.instances.m1]
component = "mass"
[components.pair.instances.m2]
component = "mass"
parameters = { k = 3.0 }
[[components.pair.bonds]]
from = "J"
to = "m1.p"
[[components.pair.bonds]]
from = "J"
to = "m2.p"
[components.pair.ports]
p = "J"

[components.pair.components.mass]        # visible only inside "pair"
[components.pair.components.mass.parameters]
k = 2.0
[components.pair.components.mass.elements.M]
type = "I"
inertance = "k"
[components.pair.components.mass.ports]
p = "M"
"""


def test_component_defined_inside_a_component_is_visible_there():
    g = loads(NESTED_SCOPES)
    pair = g.instances["a"].definition
    assert pair.instances["m1"].definition is pair.instances["m2"].definition
    s = derive(g)
    assert s.states == ["p_a.m1.M", "p_a.m2.M"]


def test_component_defined_inside_a_component_is_not_visible_outside():
    text = NESTED_SCOPES.replace('[instances.a]\ncomponent = "pair"',
                                 '[instances.a]\ncomponent = "mass"  # <-')
    with pytest.raises(ModelFileError, match="unknown component 'mass'") as err:
        loads(text)
    assert err.value.line == line_of(text)


CELL_FILE = """\
format = "featherbond-model/1"
[model]
name = "cell"
[parameters]
Rv = 100.0
Cv = 0.001
[elements.s]
type = "1"
[elements.R]
type = "R"
resistance = "Rv"
[elements.p]
type = "0"
[elements.C]
type = "C"
capacitance = "Cv"
[[bonds]]
from = "s"
to = "R"
[[bonds]]
from = "s"
to = "p"
[[bonds]]
from = "p"
to = "C"
[ports]
a = "s"
b = "p"
"""

TOP_FILE = """\
format = "featherbond-model/1"
[model]
name = "two_cells"
[elements.V]
type = "Se"
effort = 1.0
[elements.load]
type = "R"
resistance = 50.0
[instances.c1]
file = "parts/cell.toml"
[instances.c2]
file = "parts/cell.toml"
parameters = { Rv = 200.0 }
[[bonds]]
from = "V"
to = "c1.a"
[[bonds]]
from = "c1.b"
to = "c2.a"
[[bonds]]
from = "c2.b"
to = "load"
"""


def test_instance_of_a_model_file_is_loaded_once_and_shared(tmp_path):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "cell.toml").write_text(CELL_FILE)
    (tmp_path / "top.toml").write_text(TOP_FILE)
    g = load_model(tmp_path / "top.toml")
    assert g.instances["c1"].definition is g.instances["c2"].definition
    assert derive(g).states == ["q_c1.C", "q_c2.C"]
    text = dump_model(g)
    assert text.count("[components.cell]") == 1
    assert_same_equations(g, loads(text))


def test_error_in_an_included_file_names_that_file_and_line(tmp_path):
    (tmp_path / "parts").mkdir()
    bad = CELL_FILE.replace('type = "0"', 'type = "O"  # <-')
    (tmp_path / "parts" / "cell.toml").write_text(bad)
    (tmp_path / "top.toml").write_text(TOP_FILE)
    with pytest.raises(ModelFileError, match="unknown element type 'O'") as err:
        load_model(tmp_path / "top.toml")
    assert err.value.path.endswith(os.path.join("parts", "cell.toml"))
    assert err.value.line == line_of(bad)


def test_missing_included_file_names_the_instance_line(tmp_path):
    text = TOP_FILE.replace('[instances.c1]\nfile = "parts/cell.toml"',
                            '[instances.c1]\nfile = "parts/cell.toml"  # <-')
    (tmp_path / "top.toml").write_text(text)
    with pytest.raises(ModelFileError, match="cannot read model file") as err:
        load_model(tmp_path / "top.toml")
    assert err.value.path == str(tmp_path / "top.toml")
    assert err.value.line == line_of(text)  # c1, the first use


def test_model_file_including_itself_is_an_error(tmp_path):
    text = ("[model]\nname = \"loop\"\n[instances.me]\nfile = \"loop.toml\"  # <-\n")
    (tmp_path / "loop.toml").write_text(text)
    with pytest.raises(ModelFileError, match="includes itself") as err:
        load_model(tmp_path / "loop.toml")
    assert err.value.line == line_of(text)


# ---------------------------------------------------------------------------------------
# accepted spellings
# ---------------------------------------------------------------------------------------
def test_alternative_spellings_load_the_same_model():
    text = textwrap.dedent("""\
        [model]
        name = "rc"
        [parameters.R]
        value = 1000.0
        unit = "ohm"
        [parameters.Cap]
        value = 0.001
        unit = "F"
        positive = true
        [elements]
        J = { type = "0" }
        C = { type = "C", capacitance = "Cap", initial = 0.001 }
        R.type = "R"
        R.resistance = "R"
        [[bonds]]
        from = "J"
        to = "C"
        [[bonds]]
        from = "J"
        to = "R"
        [outputs]
        v = "C.e"
        """)
    assert dump_model(loads(text)) == dump_model(ex.rc_circuit())


def test_integrator_shorthand_starts_at_zero():
    text = dump_model(ex.pendulum()).replace('theta = { expr = "J.f", initial = 0.1 }',
                                             'theta = "J.f"')
    assert loads(text).integrators["theta"] == ("J.f", 0.0)


def test_model_name_defaults_to_the_file_stem(tmp_path):
    text = dump_model(ex.rc_circuit()).replace('[model]\nname = "rc"\n', "")
    (tmp_path / "my_rc.toml").write_text(text)
    assert load_model(tmp_path / "my_rc.toml").name == "my_rc"
    assert loads(text).name == "model"


# ---------------------------------------------------------------------------------------
# errors name their line
# ---------------------------------------------------------------------------------------
HEAD = 'format = "featherbond-model/1"\n[model]\nname = "m"\n'
BASE = HEAD + """\
[parameters]
Cap = 0.001
[elements.J]
type = "0"
[elements.C]
type = "C"
capacitance = "Cap"
[elements.T]
type = "TF"
ratio = 2.0
[elements.K]
type = "I"
inertance = 1.0
[[bonds]]
from = "J"
to = "C"
[[bonds]]
from = "J"
to = "T.1"
[[bonds]]
from = "T.2"
to = "K"
"""

ERROR_CASES = {
    "unknown_element_type": (
        BASE + '[elements.X]\ntype = "Q"  # <-\n', "unknown element type 'Q'"),
    "missing_type": (
        BASE + '[elements.X]  # <-\ninertance = 1.0\n', "has no 'type'"),
    "unknown_key_in_element": (
        BASE + '[elements.X]\ntype = "C"\ncapacitanse = 1.0  # <-\n', "unknown key 'capacitanse'"),
    "key_not_used_by_the_kind": (
        BASE + '[elements.X]\ntype = "C"\ncapacitance = 1.0\nlaw_f = "e"  # <-\n',
        "unknown key 'law_f' in an element of type C"),
    "missing_main_parameter": (
        BASE + '[elements.X]  # <-\ntype = "R"\n', "needs 'resistance'"),
    "bond_to_unknown_element": (
        BASE + '[[bonds]]\nfrom = "J"\nto = "nowhere"  # <-\n', "no element or instance 'nowhere'"),
    "bond_from_unknown_element": (
        BASE + '[[bonds]]\nfrom = "ghost"  # <-\nto = "J"\n', "'ghost'"),
    "bond_without_to": (
        BASE + '[[bonds]]  # <-\nfrom = "J"\n', "a bond needs 'to'"),
    "bond_to_two_port_without_port": (
        BASE.replace('to = "T.1"', 'to = "T"  # <-'), "two-port"),
    "bond_to_unknown_instance_port": (
        BASE + '[instances.sub]\ncomponent = "c"\n[[bonds]]\nfrom = "J"\nto = "sub.q"  # <-\n'
        '[components.c.elements.M]\ntype = "I"\ninertance = 1.0\n[components.c.ports]\np = "M"\n',
        "has no port 'q'"),
    "unknown_key_in_bond": (
        BASE + '[[bonds]]\nfrom = "J"\nto = "K"\nhead = "x"  # <-\n', "unknown key 'head'"),
    "bad_expression_syntax": (
        BASE.replace('capacitance = "Cap"', 'capacitance = "1/(2*Cap"  # <-'), "cannot parse"),
    "bad_expression_function": (
        BASE.replace('capacitance = "Cap"', 'capacitance = "open(Cap)"  # <-'),
        "unknown function 'open'"),
    "bad_expression_in_output": (
        BASE + '[outputs]\nv = "C.e"\nw = "C.e[0]"  # <-\n', "not allowed"),
    "bad_expression_in_override": (
        BASE + '[instances.sub]\ncomponent = "c"\nparameters = { k = "k +* 2" }  # <-\n'
        '[components.c.parameters]\nk = 1.0\n', "cannot parse"),
    "instance_of_unknown_component": (
        BASE + '[instances.sub]\ncomponent = "nope"  # <-\n', "unknown component 'nope'"),
    "instance_override_of_unknown_parameter": (
        BASE + '[instances.sub]\ncomponent = "c"\nparameters = { zz = 1.0 }  # <-\n'
        '[components.c.parameters]\nk = 1.0\n', "has no parameter 'zz'"),
    "instance_without_component": (
        BASE + '[instances.sub]  # <-\nparameters = { k = 1.0 }\n', "exactly one of"),
    "wrong_type_initial": (
        BASE.replace('capacitance = "Cap"', 'capacitance = "Cap"\ninitial = "full"  # <-'),
        "expected a number"),
    "wrong_type_parameter_value": (
        BASE.replace("Cap = 0.001", "Cap = true  # <-"), "expected a number or an expression"),
    "wrong_type_positive": (
        BASE.replace("Cap = 0.001", 'Cap = { value = 0.001, positive = "yes" }  # <-'),
        "expected true or false"),
    "wrong_type_element_table": (
        BASE + '[elements]\nX = 3  # <-\n', "expected an element table"),
    "non_finite_number": (
        BASE.replace('ratio = 2.0', 'ratio = inf  # <-'), "not a finite number"),
    "unknown_top_level_table": (
        BASE + '[element.X]  # <-\ntype = "C"\n', "unknown key 'element'"),
    "unknown_key_in_parameter": (
        BASE.replace("Cap = 0.001", 'Cap = { value = 0.001, units = "F" }  # <-'),
        "unknown key 'units'"),
    "element_name_not_an_identifier": (
        BASE + '[elements."a b"]  # <-\ntype = "0"\n', "must be an identifier"),
    "element_and_instance_share_a_name": (
        BASE + '[instances.C]  # <-\ncomponent = "c"\n[components.c.elements.J]\ntype = "0"\n',
        "already used"),
    "error_inside_a_component": (
        BASE + '[components.c.elements.M]\ntype = "I"\ninertance = 1.0\n'
        '[components.c.elements.N]\ntype = "Z"  # <-\n', "unknown element type 'Z'"),
    "bond_error_in_a_component_array": (
        BASE + '[components.c.elements.M]\ntype = "I"\ninertance = 1.0\n'
        '[components.c.elements.J]\ntype = "1"\n'
        '[[components.c.bonds]]\nfrom = "J"\nto = "M"\n'
        '[[components.c.bonds]]\nfrom = "J"\nto = "Q"  # <-\n', "no element or instance 'Q'"),
    "component_containing_itself": (
        BASE + '[instances.sub]\ncomponent = "a"\n[components.a.instances.x]\ncomponent = "b"\n'
        '[components.b.instances.y]\ncomponent = "a"  # <-\n', "contains itself (a -> b -> a)"),
    "unsupported_format": (
        'format = "featherbond-model/9"  # <-\n' + BASE.split("\n", 1)[1], "unsupported format"),
    "port_to_unknown_element": (
        BASE + '[ports]\nout = "J"\nnope = "zz"  # <-\n', "no element or instance 'zz'"),
    "integrator_without_expr": (
        BASE + '[integrators.x]  # <-\ninitial = 1.0\n', "needs 'expr'"),
    "error_after_a_multiline_string": (
        BASE.replace('name = "m"', 'name = "m"\ndoc = """\n[elements.fake]\ntype = "Q"\n"""')
        + '[elements.X]\ntype = "Q"  # <-\n', "unknown element type 'Q'"),
    "error_after_a_multiline_array": (
        BASE + '[components.c.elements.J]\ntype = "0"\n[components.c.elements.M]\ntype = "I"\n'
        'inertance = 1.0\n[components.c]\nbonds = [\n'
        '  { from = "J", to = "M", name = "[elements.X]" },\n  # [elements.X]\n]\n'
        '[elements.X]\ntype = "Q"  # <-\n', "unknown element type 'Q'"),
}


@pytest.mark.parametrize("case", sorted(ERROR_CASES))
def test_semantic_error_names_its_line(case):
    text, message = ERROR_CASES[case]
    expected = line_of(text)
    with pytest.raises(ModelFileError) as err:
        loads(text, path="model.toml")
    e = err.value
    assert message in str(e)
    assert e.path == "model.toml"
    assert e.line == expected, f"{case}: {e}"
    assert str(e).startswith(f"model.toml:{expected}: ")


def test_the_base_of_the_error_cases_is_valid():
    assert derive(loads(BASE)).states == ["q_C", "p_K"]


@pytest.mark.parametrize("text, line", [
    (HEAD + "[elements.C]\ntype = \n", 5),
    (HEAD + "[elements.C]\ntype = \"C\"\n[elements.C]\ntype = \"I\"\n", 6),
    (HEAD + 'x = "unterminated\n', 4),
])
def test_toml_syntax_error_names_its_line(text, line):
    with pytest.raises(ModelFileError, match="invalid TOML") as err:
        loads(text, path="bad.toml")
    assert err.value.line == line
    assert err.value.path == "bad.toml"


@pytest.mark.parametrize("where", ["effort", "law", "parameter", "signal", "override"])
def test_expressions_are_never_evaluated(monkeypatch: pytest.MonkeyPatch, where: str) -> None:
    calls: list[str] = []

    def fake_system(cmd: str) -> int:
        calls.append(cmd)
        return 0

    monkeypatch.setattr(os, "system", fake_system)
    evil = "__import__('os').system('x')"
    texts = {
        "effort": BASE + f'[elements.E]\ntype = "Se"\neffort = "{evil}"\n',
        "law": BASE + f'[elements.X]\ntype = "R"\nlaw = "{evil}"\n',
        "parameter": BASE.replace("Cap = 0.001", f'Cap = "{evil}"'),
        "signal": BASE + f'[signals]\ns = "{evil}"\n',
        "override": BASE + f'[instances.sub]\ncomponent = "c"\nparameters = {{ k = "{evil}" }}\n'
                           '[components.c.parameters]\nk = 1.0\n',
    }
    text = texts[where]
    with pytest.raises(ModelFileError, match="__import__") as err:
        loads(text)
    assert err.value.line == line_of(text, evil)
    assert calls == []


def test_error_names_the_file_it_was_loaded_from(tmp_path):
    path = tmp_path / "broken.toml"
    text = BASE + '[elements.X]\ntype = "Q"  # <-\n'
    path.write_text(text)
    with pytest.raises(ModelFileError) as err:
        load_model(path)
    assert err.value.path == str(path)
    assert str(err.value).startswith(f"{path}:{line_of(text)}: ")
    with pytest.raises(ModelFileError) as err:
        load_model(str(path))
    assert err.value.path == str(path)


def test_missing_file_is_a_model_file_error(tmp_path):
    with pytest.raises(ModelFileError, match="cannot read model file"):
        load_model(tmp_path / "nope.toml")


def test_failed_load_returns_nothing_and_the_next_load_is_clean():
    bad = BASE + '[[bonds]]\nfrom = "J"\nto = "nowhere"\n'
    with pytest.raises(ModelFileError):
        loads(bad)
    g = loads(BASE)
    assert len(g.bonds) == 3 and "nowhere" not in g.elements


# ---------------------------------------------------------------------------------------
# API
# ---------------------------------------------------------------------------------------
def test_load_model_accepts_a_path_a_path_string_or_text(tmp_path):
    text = dump_model(ex.dc_motor())
    path = tmp_path / "m.toml"
    path.write_text(text)
    for source in (path, str(path), text):
        assert dump_model(load_model(source)) == text


def test_save_model_writes_the_dump(tmp_path):
    path = tmp_path / "saved.toml"
    out = save_model(rc_ladder(), path)
    assert out == path
    assert path.read_text() == dump_model(rc_ladder())
    assert_same_equations(rc_ladder(), load_model(path))
    assert [p.name for p in tmp_path.iterdir()] == ["saved.toml"]


def test_save_model_does_not_touch_the_file_when_dump_fails(tmp_path):
    path = tmp_path / "keep.toml"
    path.write_text("old")
    g = ex.rc_circuit()
    g.parameters["R"].value = [1, 2]
    with pytest.raises(ModelFileError, match="cannot be saved"):
        save_model(g, path)
    assert path.read_text() == "old"


def test_dump_rejects_element_fields_the_kind_does_not_use():
    g = ex.rc_circuit()
    g.elements["R"].input = "u"  # only modulated sources have inputs
    with pytest.raises(ModelFileError, match="does not use 'input'"):
        dump_model(g)


def test_dump_rejects_a_component_cycle():
    a, b = BondGraph("a"), BondGraph("b")
    a.add(b, "x")
    b.add(a, "y")
    top = BondGraph("top")
    top.add(a, "z")
    with pytest.raises(ModelFileError, match="contains itself"):
        dump_model(top)
