"""`featherbond fmu`: a model file and built-ins to FMUs that FMPy accepts; bad input gets
exit code 2 and no file."""

from __future__ import annotations

from pathlib import Path

import pytest
from fmi_helpers import fmpy
from fmpy.validation import validate_fmu

from featherbond.bondgraph import load_model
from featherbond.cli import main

MODELS = Path(__file__).resolve().parents[2] / "examples" / "models"


def test_fmu_command_on_a_model_file_with_a_parameter_override(tmp_path, capsys):
    out = tmp_path / "rc.fmu"
    assert main(["fmu", str(MODELS / "rc.toml"), "--out", str(out), "--set", "R=500"]) == 0
    assert validate_fmu(str(out)) == []
    md = fmpy.read_model_description(str(out))
    r = next(v for v in md.modelVariables if v.name == "R")
    assert float(r.start) == 500.0
    assert md.modelExchange is not None and md.coSimulation is None
    # tau = R C = 0.5 s after the override: v(0.5) = exp(-1)
    res = fmpy.simulate_fmu(str(out), stop_time=0.5, relative_tolerance=1e-10, output=["v"])
    assert res["v"][-1] == pytest.approx(0.36787944117144233, rel=1e-6)
    assert str(out) in capsys.readouterr().out


@pytest.mark.parametrize("builtin,extra", [("motor", []), ("feather", ["-n", "2"]),
                                           ("wing", ["-n", "1"]), ("body", []),
                                           ("vehicle", ["-n", "1"])])
def test_fmu_command_on_builtins_writes_valid_co_simulation_fmi2(tmp_path, builtin, extra):
    out = tmp_path / f"{builtin}.fmu"
    assert main(["fmu", builtin, *extra, "--out", str(out), "--kind", "cs", "--fmi", "2"]) == 0
    assert validate_fmu(str(out)) == []
    md = fmpy.read_model_description(str(out))
    assert md.fmiVersion == "2.0" and md.coSimulation is not None


def test_fmu_command_names_an_unknown_model_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "x.fmu"
    assert main(["fmu", "no_such_model", "--out", str(out)]) == 2
    assert "no_such_model" in capsys.readouterr().err
    assert not out.exists()


def test_fmu_command_reports_a_bad_target_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "rc.zip"
    assert main(["fmu", str(MODELS / "rc.toml"), "--out", str(out)]) == 2
    assert ".fmu" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_model_file_load_is_unchanged_by_export(tmp_path):
    before = (MODELS / "rc.toml").read_text()
    main(["fmu", str(MODELS / "rc.toml"), "--out", str(tmp_path / "rc.fmu")])
    assert (MODELS / "rc.toml").read_text() == before
    assert load_model(MODELS / "rc.toml").name == "rc"
