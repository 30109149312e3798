"""The ``featherbond`` command line: help, subcommands, files and error handling."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from featherbond.cli import SUBSYSTEMS, main

SUBCOMMANDS = ["reproduce", "simulate", "linearize", "draw", "sweep"]


def _script() -> list[str]:
    exe = Path(sys.executable).with_name("featherbond")
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "featherbond.cli"]


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_help_of_each_subcommand_exits_zero_and_describes_it(sub, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main([sub, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: featherbond {sub}")
    assert "--out" in out or sub == "simulate" and "--t-end" in out


def test_top_level_help_lists_every_subcommand(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for sub in SUBCOMMANDS:
        assert sub in out


def test_linearize_writes_npz_with_matching_shapes_and_names(tmp_path, capsys) -> None:
    out = tmp_path / "ss.npz"
    mat = tmp_path / "ss.mat"
    assert main(["linearize", "--feathers-per-wing", "1", "--out", str(out),
                 "--mat", str(mat)]) == 0
    d = np.load(out, allow_pickle=False)
    n = 17 + 2 * 8
    assert d["A"].shape == (n, n)
    assert d["B"].shape == (n, 2 + 4)
    assert d["C"].shape == (2 + 4, n)
    assert d["D"].shape == (2 + 4, 2 + 4)
    assert len(d["states"]) == n and len(d["inputs"]) == 6 and len(d["outputs"]) == 6
    assert "motor_l.V" in list(d["inputs"]) and "motor_l.current" in list(d["outputs"])
    assert mat.is_file() and mat.stat().st_size > 0
    assert f"A {n}x{n}" in capsys.readouterr().out


def test_linearize_with_chosen_input_and_output(tmp_path) -> None:
    out = tmp_path / "siso.npz"
    assert main(["linearize", "-n", "1", "--out", str(out), "--inputs", "wing_r.gust",
                 "--outputs", "wing_r.load"]) == 0
    d = np.load(out, allow_pickle=False)
    assert d["B"].shape[1] == 1 and d["C"].shape[0] == 1
    assert list(d["inputs"]) == ["wing_r.gust"] and list(d["outputs"]) == ["wing_r.load"]


def test_library_error_gives_exit_code_2_and_one_line(capsys) -> None:
    code = main(["simulate", "--t-end", "0.1", "--set", "motor.inductance=-1"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("featherbond simulate: error:") and "motor.inductance" in err


def test_unknown_name_in_linearize_is_a_one_line_error(tmp_path, capsys) -> None:
    code = main(["linearize", "-n", "1", "--out", str(tmp_path / "x.npz"),
                 "--inputs", "no_such_input"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no_such_input" in err


def test_installed_script_prints_no_traceback_on_a_library_error() -> None:
    proc = subprocess.run([*_script(), "reproduce", "--quick", "--set", "nope.value=1"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and "nope.value" in proc.stderr


def test_simulate_writes_a_csv_of_every_signal(tmp_path, capsys) -> None:
    out = tmp_path / "run.csv"
    assert main(["simulate", "-n", "1", "--t-end", "0.3", "--n-out", "31", "--warm-up", "0",
                 "--out", str(out)]) == 0
    lines = out.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# status=0")
    header = lines[1].split(",")
    assert header[0] == "t" and "cm_z" in header and "wing_r.f1.coil_current" in header
    assert "wing_r.gust" in header  # the gust field as the wing met it
    assert len(lines) == 2 + 31
    assert "peak |cm_z|" in capsys.readouterr().out


def test_linearize_at_a_time_of_a_run(tmp_path, capsys) -> None:
    out = tmp_path / "ss.npz"
    assert main(["linearize", "-n", "0", "--at", "0.5", "--out", str(out)]) == 0
    assert "t = 0.5" in capsys.readouterr().out
    d = np.load(out, allow_pickle=False)
    assert d["A"].shape == (17, 17)


def test_reproduce_from_the_cli_writes_the_report(tmp_path, capsys) -> None:
    out = tmp_path / "paper"
    code = main(["reproduce", "--quick", "--out", str(out), "--only", "fig14", "fig12",
                 "--set", "paper.duration=1.0", "--set", "feather.area_fraction=0.45",
                 "--no-progress", "--quiet"])
    assert code == 0
    h = json.loads((out / "headline.json").read_text(encoding="utf-8"))
    assert set(h["figures"]) == {"fig14", "fig12"}
    assert h["setup"]["duration"] == 1.0
    assert h["assumptions"]["vehicle"]["feather.area_fraction"]["value"] == 0.45
    assert h["sensitivity"] == []
    for stem in ("fig14", "fig12"):
        assert (out / f"{stem}.png").is_file() and (out / f"{stem}.svg").is_file()
    printed = capsys.readouterr().out
    assert "mitigation (%)" in printed and "report:" in printed


def test_reproduce_single_file_inlines_the_figures_into_index_html(tmp_path) -> None:
    out = tmp_path / "paper"
    code = main(["reproduce", "--quick", "--out", str(out), "--only", "fig14",
                 "--single-file", "--no-progress", "--quiet"])
    assert code == 0
    text = (out / "index.html").read_text(encoding="utf-8")
    assert text.count('<img src="data:image/png;base64,') == 1
    assert 'src="fig14.png"' not in text and 'href="headline.json"' not in text
    assert "featherbond reproduce --quick" in text  # the command, in the header


def test_a_failing_template_is_a_one_line_error_naming_it(tmp_path, capsys,
                                                         monkeypatch) -> None:
    import featherbond.report.html as page

    monkeypatch.setattr(page, "TEMPLATE", "no_such_page.html")
    out = tmp_path / "paper"
    code = main(["reproduce", "--quick", "--out", str(out), "--only", "fig14",
                 "--no-progress", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "no_such_page.html" in err
    assert not (out / "index.html").exists()


def test_reproduce_rejects_a_tuple_setting_from_the_cli(tmp_path, capsys) -> None:
    code = main(["reproduce", "--quick", "--out", str(tmp_path),
                 "--set", "paper.fig12_feathers=1"])
    assert code == 2
    assert "paper.fig12_feathers" in capsys.readouterr().err


def _draw_available() -> str | None:
    try:
        from featherbond.bondgraph.draw import draw_svg  # noqa: F401
    except ImportError as exc:
        return f"featherbond.bondgraph.draw.draw_svg is not importable: {exc}"
    if shutil.which("dot") is None:
        return "Graphviz's `dot` is not installed (apt-get install graphviz)"
    return None


@pytest.mark.skipif(_draw_available() is not None, reason=str(_draw_available()))
@pytest.mark.parametrize("sub", SUBSYSTEMS)
def test_draw_writes_an_svg_of_each_subsystem(sub, tmp_path) -> None:
    out = tmp_path / f"{sub}.svg"
    assert main(["draw", sub, "-n", "1", "--out", str(out)]) == 0
    assert "<svg" in out.read_text(encoding="utf-8")[:2000]


def test_sweep_runs_a_study_serially(tmp_path, capsys) -> None:
    spec = tmp_path / "toy.toml"
    spec.write_text('[study]\nname = "toy"\ncase = "featherbond.studies.toy:damped_oscillator"\n'
                    'metrics = ["peak"]\n\n[fixed]\nmass = 1.0\ndamping = 0.1\n'
                    'amplitude = 1.0\n\n[vary]\nstiffness = [1.0, 2.0]\n', encoding="utf-8")
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--scheduler", "serial", "--out", str(out),
                 "--no-progress"]) == 0
    assert (out / "results.parquet").is_file()
    assert (out / "report.html").is_file() and (out / "peak.svg").is_file()
    printed = capsys.readouterr().out
    assert "results:" in printed and "report:" in printed


def test_sweep_with_a_bad_spec_is_a_one_line_error(tmp_path, capsys) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text("[study]\nname = 'x'\n", encoding="utf-8")
    assert main(["sweep", str(spec), "--scheduler", "serial", "--out",
                 str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("featherbond sweep: error:")
