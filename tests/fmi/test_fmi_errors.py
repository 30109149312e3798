"""Bad input to the FMU export: a named error before any file is written; a failed compile
keeps its sources and reports the compiler's message; no half-written FMU at the target."""

from __future__ import annotations

import dataclasses
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from fmi_helpers import compiled, driven_rl

from featherbond.bondgraph import examples as ex
from featherbond.bondgraph.errors import BondGraphError
from featherbond.fmi import FMUCompileError, UnsupportedModelError, export_fmu


@pytest.fixture
def rc():
    return compiled(ex.rc_circuit())


def test_an_input_with_no_numeric_value_is_named_and_nothing_is_written(tmp_path):
    model = compiled(driven_rl())
    system = dataclasses.replace(model.system, input_nominal={"V": math.nan})
    bad = dataclasses.replace(model, system=system)
    target = tmp_path / "rl.fmu"
    with pytest.raises(UnsupportedModelError, match="input 'V'") as err:
        export_fmu(bad, target)
    assert err.value.culprit == "V"
    assert list(tmp_path.iterdir()) == []


def test_a_non_finite_parameter_is_named_before_writing(tmp_path, rc):
    vals = rc.param_values.copy()
    vals[rc.params.index("R")] = np.inf
    bad = dataclasses.replace(rc, param_values=vals)
    with pytest.raises(UnsupportedModelError, match="parameter 'R'"):
        export_fmu(bad, tmp_path / "rc.fmu")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kw,culprit", [({"kind": "se"}, "kind"),
                                        ({"fmi_version": 1}, "fmi_version"),
                                        ({"nominals": [1.0, 2.0]}, "nominals"),
                                        ({"nominals": {"q_C": -1.0}}, "q_C"),
                                        ({"nominals": {"nope": 1.0}}, "nope")])
def test_bad_options_are_named(tmp_path, rc, kw, culprit):
    with pytest.raises(UnsupportedModelError) as err:
        export_fmu(rc, tmp_path / "rc.fmu", **kw)
    assert err.value.culprit == culprit
    assert isinstance(err.value, BondGraphError)
    assert list(tmp_path.iterdir()) == []


def test_a_target_that_is_not_an_fmu_file_is_refused(tmp_path, rc):
    with pytest.raises(UnsupportedModelError, match=r"\.fmu"):
        export_fmu(rc, tmp_path / "rc.zip")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_compile_keeps_the_sources_and_the_old_file(tmp_path, rc):
    target = tmp_path / "rc.fmu"
    target.write_bytes(b"the previous FMU")
    with pytest.raises(FMUCompileError) as err:
        export_fmu(rc, target, compiler="cc -include featherbond_no_such_header.h")
    e = err.value
    assert "featherbond_no_such_header.h" in e.compiler_output
    assert "featherbond_no_such_header.h" in str(e)
    kept = {p.name for p in Path(e.sources).iterdir()}
    assert {"fb_model.c", "fb_config.h", "fmi3_wrapper.c", "fmi3Functions.h"} <= kept
    assert target.read_bytes() == b"the previous FMU"
    assert [p.name for p in tmp_path.iterdir()] == ["rc.fmu"]  # no temporary left behind
    shutil.rmtree(Path(e.sources).parents[1])


def test_a_missing_compiler_is_reported_before_writing(tmp_path, rc, monkeypatch):
    import featherbond.fmi.export as exp

    monkeypatch.setattr(exp, "find_compiler", lambda: None)
    with pytest.raises(FMUCompileError, match="no C compiler"):
        export_fmu(rc, tmp_path / "rc.fmu")
    assert list(tmp_path.iterdir()) == []
