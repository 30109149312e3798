"""FMU export checked by an independent FMI implementation (FMPy): validation, the same
trajectories as featherbond's own ``simulate``, parameters and inputs set through FMPy."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
from fmi_helpers import close, compiled, driven_rl, fmpy
from fmpy.validation import validate_fmu

import featherbond.bondgraph as fb
from featherbond.bondgraph import examples as ex
from featherbond.bondgraph import load_model
from featherbond.fmi import fmi_name

MODELS = {
    "rc": lambda: compiled(ex.rc_circuit()),
    "rlc": lambda: compiled(ex.rlc_series()),
    "dc_motor": lambda: compiled(load_model("examples/models/dc_motor.toml")),
    "rl_driven": lambda: compiled(driven_rl()),
}
END = {"rc": 3.0, "rlc": 2.0, "dc_motor": 0.05, "rl_driven": 1.0}
VARIANTS = [(3, "me"), (3, "cs"), (2, "me"), (2, "cs")]


def fmi_type(kind: str) -> str:
    return "ModelExchange" if kind == "me" else "CoSimulation"


def run_fmu(path, kind: str, t_end: float, outputs, n: int = 201, **kw):
    return fmpy.simulate_fmu(str(path), stop_time=t_end, output_interval=t_end / (n - 1),
                             relative_tolerance=kw.pop("relative_tolerance", 1e-10),
                             fmi_type=fmi_type(kind), output=list(outputs), record_events=False,
                             **kw)


@pytest.fixture(autouse=True, scope="module")
def _in_repo(request: pytest.FixtureRequest) -> None:
    import os

    os.chdir(request.config.rootpath)


@pytest.mark.parametrize("version,kind", VARIANTS)
@pytest.mark.parametrize("name", list(MODELS))
def test_fmpy_validate_fmu_finds_no_problem(exported, name, version, kind):
    path = exported(name, MODELS[name](), fmi_version=version, kind=kind)
    assert validate_fmu(str(path)) == []


@pytest.mark.parametrize("version,kind", VARIANTS)
@pytest.mark.parametrize("name", ["rc", "rlc", "dc_motor"])
def test_fmpy_simulation_matches_featherbond_simulate(exported, name, version, kind):
    model = MODELS[name]()
    t_end = END[name]
    path = exported(name, model, fmi_version=version, kind=kind)
    got = run_fmu(path, kind, t_end, model.outputs)
    ref = fb.simulate(model, (0.0, t_end), t_eval=got["time"], rtol=1e-11, atol=1e-13)
    assert ref.success
    for out in model.outputs:
        close(got[out], ref[out])


@pytest.mark.parametrize("version,kind", VARIANTS)
def test_rc_discharge_under_fmpy_is_the_exponential(exported, version, kind):
    model = MODELS["rc"]()  # tau = R C = 1 s, v0 = 1 V
    got = run_fmu(exported("rc", model, fmi_version=version, kind=kind), kind, 2.0, ["v"])
    close(got["v"], np.exp(-got["time"]), rtol=1e-6)


@pytest.mark.parametrize("version,kind", VARIANTS)
def test_parameter_set_through_fmpy_start_values_acts_as_with_params(exported, version, kind):
    model = MODELS["rlc"]()
    path = exported("rlc", model, fmi_version=version, kind=kind)
    new = {"R.resistance": 0.5, "C.capacitance": 0.05}
    got = run_fmu(path, kind, 2.0, model.outputs, start_values=new)
    nominal = run_fmu(path, kind, 2.0, model.outputs)
    ref = fb.simulate(model.with_params(new), (0.0, 2.0), t_eval=got["time"], rtol=1e-11,
                      atol=1e-13)
    for out in model.outputs:
        close(got[out], ref[out])
    # and the change is real: the nominal run is far from the changed one
    assert np.max(np.abs(nominal["i"] - got["i"])) > 0.1 * np.max(np.abs(got["i"]))


@pytest.mark.parametrize("version,kind", VARIANTS)
def test_input_table_step_drives_the_rl_circuit(exported, version, kind):
    """A 3 V step at t0 = 0.2 s from FMPy's input table: i = V/R (1 - exp(-R (t-t0)/L))."""
    model = MODELS["rl_driven"]()
    path = exported("rl_driven", model, fmi_version=version, kind=kind)
    t0, v = 0.2, 3.0
    table = np.array([(0.0, 0.0), (t0, 0.0), (t0, v), (1.0, v)],
                     dtype=[("time", float), ("V", float)])
    got = run_fmu(path, kind, 1.0, ["i"], input=table)
    t = got["time"]
    want = np.where(t < t0, 0.0, v / 2.0 * (1 - np.exp(-2.0 * np.clip(t - t0, 0, None) / 0.5)))
    close(got["i"], want, rtol=1e-6)
    ref = fb.simulate(model, (0.0, 1.0), t_eval=t, inputs={"V": f"{v}*if_else(t>={t0},1,0)"},
                      rtol=1e-11, atol=1e-13)
    close(got["i"], ref["i"])


def test_model_description_names_units_and_starts_as_the_model_declares(exported):
    model = MODELS["rc"]()
    md = fmpy.read_model_description(str(exported("rc", model, fmi_version=3, kind="me")))
    v = {var.name: var for var in md.modelVariables}
    assert v["R"].causality == "parameter" and v["R"].variability == "tunable"
    assert v["R"].unit == "ohm" and float(v["R"].start) == model.param("R")
    assert v["Cap"].unit == "F" and float(v["Cap"].start) == model.param("Cap")
    assert float(v["q_C"].start) == pytest.approx(model.x0[0])
    assert v["der(q_C)"].derivative is v["q_C"]
    assert v["v"].causality == "output"
    assert md.variableNamingConvention == "structured"


@pytest.mark.parametrize("version", [3, 2])
def test_model_structure_follows_the_jacobian_sparsity(exported, version):
    """Series RLC: q_C' = p_L / L depends on p_L only; p_L' on both states; the output
    ``i`` = p_L / L on p_L only."""
    model = MODELS["rlc"]()
    md = fmpy.read_model_description(str(exported("rlc", model, fmi_version=version,
                                                  kind="me")))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.derivatives}
    assert deps == {"der(p_L)": ["p_L", "q_C"], "der(q_C)": ["p_L"]}
    outs = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert outs == {"i": ["p_L"], "vc": ["q_C"]}


@pytest.mark.parametrize("version", [3, 2])
def test_fmu_ships_sources_headers_and_their_licence(exported, version):
    path = exported("rc", MODELS["rc"](), fmi_version=version, kind="me")
    names = set(zipfile.ZipFile(path).namelist())
    hdr = "fmi3Functions.h" if version == 3 else "fmi2Functions.h"
    for f in ("sources/fb_model.c", f"sources/fmi{version}_wrapper.c", "sources/fb_core.h",
              "sources/fb_config.h", f"sources/{hdr}", "sources/LICENSE-FMI-headers.txt",
              "documentation/licenses/FMI-headers-BSD-2-Clause.txt", "modelDescription.xml"):
        assert f in names
    assert any(n.startswith("binaries/") and n.endswith((".so", ".dylib", ".dll"))
               for n in names)
    lic = zipfile.ZipFile(path).read("sources/LICENSE-FMI-headers.txt").decode()
    assert "2-Clause BSD License" in lic


def test_structured_names_keep_dotted_names_and_quote_the_rest():
    assert fmi_name("wing_r.f1.gust") == "wing_r.f1.gust"
    assert fmi_name("p_body.1") == "p_body.'1'"
    assert fmi_name("a.b c") == "a.'b c'"


def test_a_parameter_and_an_output_of_one_name_get_distinct_fmi_names(exported):
    """featherbond keeps parameters and outputs apart; FMI has one namespace."""
    g = ex.rc_circuit()
    g.output("R", "R")  # an output named like the parameter R
    model = compiled(g)
    path = exported("rc_clash", model, fmi_version=3, kind="me")
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    v = {var.name: var for var in md.modelVariables}
    assert v["R"].causality == "output" and v["R_parameter"].causality == "parameter"
    got = run_fmu(path, "me", 1.0, ["R"], start_values={"R_parameter": 250.0})
    assert np.allclose(got["R"], 250.0)


def two_masses_on_a_stiffness_field() -> fb.BondGraph:
    """Two masses on a 2-port stiffness field: its states ``q_K.1``, ``q_K.2`` have parts
    that are not identifiers, so their FMI names are quoted."""
    g = fb.BondGraph("two_mass")
    for i, m in ((1, 1.0), (2, 2.0)):
        g.add(fb.One(f"v{i}"))
        g.add(fb.I(f"m{i}", m, initial=0.3 * i * m))
        g.connect(f"v{i}", f"m{i}")
    g.add(fb.CF("K", [[5.0, -3.0], [-3.0, 3.0]]))
    g.connect("v1", "K.1")
    g.connect("v2", "K.2")
    g.output("v1", "m1.f")
    return g


@pytest.mark.parametrize("version", [3, 2])
def test_field_states_get_quoted_names_that_validate_and_simulate(exported, version):
    model = compiled(two_masses_on_a_stiffness_field())
    assert "q_K.1" in model.states
    path = exported("two_mass", model, fmi_version=version, kind="me")
    assert validate_fmu(str(path)) == []
    names = {v.name for v in fmpy.read_model_description(str(path)).modelVariables}
    assert {"q_K.'1'", "der(q_K.'1')"} <= names
    got = run_fmu(path, "me", 3.0, ["v1"])
    ref = fb.simulate(model, (0.0, 3.0), t_eval=got["time"], rtol=1e-11, atol=1e-13)
    close(got["v1"], ref["v1"])


@pytest.mark.parametrize("version", [3, 2])
def test_a_model_without_states_follows_ohms_law_from_the_input_table(exported, version):
    """A stateless model (an input voltage on a 4 ohm resistor): i = u / 4 at every
    communication point, the FMU's zero-length state vector included."""
    g = fb.BondGraph("ohm")
    g.input("u", 2.0, unit="V")
    g.add(fb.MSe("S", "u"))
    g.add(fb.R("R", 4.0))
    g.connect("S", "R")
    g.output("i", "R.f")
    model = compiled(g)
    assert model.n_states == 0
    path = exported("ohm", model, fmi_version=version, kind="me")
    assert validate_fmu(str(path)) == []
    table = np.array([(0.0, 2.0), (0.5, 2.0), (0.5, 8.0), (1.0, 8.0)],
                     dtype=[("time", float), ("u", float)])
    got = run_fmu(path, "me", 1.0, ["i"], n=5, input=table)
    np.testing.assert_allclose(got["i"], [0.5, 0.5, 2.0, 2.0, 2.0], rtol=1e-15)
