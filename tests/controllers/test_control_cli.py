"""``featherbond control`` end to end on a small design point."""

from __future__ import annotations

import json

from featherbond.cli import main
from featherbond.studies.control_case import control_case


def test_control_writes_control_json_and_the_report(tmp_path):
    ctl = tmp_path / "small.toml"
    ctl.write_text("[design_point]\nfeathers_per_wing = 2\nstrips = 4\n"
                   "[digital]\nsample_rate_Hz = 200.0\n")
    out = tmp_path / "out"
    code = main(["control", "--out", str(out), "--design", "lqr", "--controller", str(ctl),
                 "--amplitudes", "10", "--scheduler", "serial", "--no-robustness"])
    assert code == 0
    data = json.loads((out / "control.json").read_text())
    assert set(data["designs"]) == {"passive", "lqr"}
    for name in ("passive", "lqr"):
        d = data["designs"][name]
        for key in ("closed_loop_max_real", "load_reduction_pct", "settling_s",
                    "actuator_power_peak_W", "margins"):
            assert key in d, (name, key)
        assert d["load_reduction_pct"]["10"] is not None
    assert data["designs"]["lqr"]["closed_loop_max_real"] < 0 < \
        data["designs"]["passive"]["closed_loop_max_real"]
    rows = {r["config"]: r for r in data["comparison"]}
    assert set(rows) == {"no_gms", "passive", "lqr"}
    assert abs(rows["no_gms"]["load_reduction_pct"]) < 1e-12
    assert (out / "index.html").exists() and (out / "load_reduction.png").exists()


def test_control_refuses_a_bad_controller_file_with_exit_2(tmp_path, capsys):
    ctl = tmp_path / "bad.toml"
    ctl.write_text("[weights]\ni_cmd = -1.0\n")
    assert main(["control", "--out", str(tmp_path / "o"), "--controller", str(ctl)]) == 2
    err = capsys.readouterr().err
    assert "[weights] i_cmd" in err and "positive" in err
    assert not (tmp_path / "o").exists()


def test_the_study_case_refuses_unknown_parameters():
    import pytest

    from featherbond.bondgraph.errors import ParameterError

    with pytest.raises(ParameterError, match="config"):
        control_case({"config": "pid", "amplitude": 1.0})
    with pytest.raises(ParameterError, match="colour"):
        control_case({"config": "lqr", "amplitude": 1.0, "colour": "red"})
