"""`featherbond model` on a model file: simulate, linearize, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from featherbond.cli import main

MODELS = Path(__file__).resolve().parents[2] / "examples" / "models"


def test_model_command_dc_motor_reaches_the_analytic_speed(tmp_path):
    csv, npz = tmp_path / "run.csv", tmp_path / "ss.npz"
    code = main(["model", str(MODELS / "dc_motor.toml"), "--t-end", "3", "--csv", str(csv),
                 "--linearize", str(npz)])
    assert code == 0
    df = pd.read_csv(csv, comment="#", index_col=0)
    from featherbond.bondgraph import derive, load_model

    s = derive(load_model(MODELS / "dc_motor.toml"))
    k, v, r, b = (s.param(n) for n in ("K.ratio", "V.effort", "Ra.resistance",
                                       "B.resistance"))
    assert df["speed"].iloc[-1] == pytest.approx(k * v / (k**2 + r * b), rel=1e-4)
    d = np.load(npz)
    assert d["A"].shape == (2, 2) and list(d["states"]) == ["p_La", "p_J"]


def test_model_command_unknown_parameter_is_an_error_with_exit_code_2(capsys):
    code = main(["model", str(MODELS / "rc.toml"), "--set", "nonsense=1", "--t-end", "1"])
    assert code == 2
    assert "nonsense" in capsys.readouterr().err
