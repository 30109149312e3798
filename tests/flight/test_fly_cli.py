"""`featherbond fly`: flight.json with the issue's keys, honest statuses."""

from __future__ import annotations

import json

from featherbond.cli import main


def test_fly_glide_writes_flight_json_with_trim_modes_and_gust(tmp_path):
    rc = main(["fly", "--out", str(tmp_path), "--feathers-per-wing", "1", "--strips", "2",
               "--gust", "2", "--t-end", "1.5", "--lag", "none"])
    assert rc == 0
    d = json.loads((tmp_path / "flight.json").read_text())
    tr = d["trim"]
    assert tr["status"] == "converged" and tr["residual"] < 1e-8
    for k in ("speed_m_s", "gamma_rad", "theta_rad", "elevator_rad", "residual"):
        assert k in tr
    names = {m["name"] for m in d["modes"]}
    assert {"phugoid", "short period", "Dutch roll", "roll subsidence", "spiral"} <= names
    for m in d["modes"]:
        assert {"name", "eigenvalues", "period_s", "damping_ratio", "time_constant_s"} <= set(m)
    assert d["phugoid_lanchester_ratio"] > 1.0
    g = d["gust"]
    for tag in ("with_gms", "without_gms"):
        assert g[tag]["status"] == "ok"
        assert g[tag]["deviation_z_m"] > 0 and g[tag]["load_factor_peak"] > 1.0
        assert g[tag]["root_moment_peak_Nm"] > 0
    assert "mitigation" in g
    html = (tmp_path / "index.html").read_text()
    assert "Gliding trim" in html and "Modes at the trim" in html and "Gust response" in html
    assert (tmp_path / "gust_dz.png").exists() and (tmp_path / "gust_dz.csv").exists()


def test_fly_flap_writes_the_orbit_and_its_multipliers(tmp_path):
    rc = main(["fly", "--out", str(tmp_path), "--mode", "flap", "--feathers-per-wing", "0",
               "--strips", "2", "--gust", "0", "--lag", "none"])
    assert rc == 0
    d = json.loads((tmp_path / "flight.json").read_text())
    assert d["orbit"]["status"] == "converged" and d["orbit"]["residual"] < 1e-8
    assert len(d["floquet_multipliers"]) > 0 and d["floquet_max_abs"] > 0
    assert d["gust"] is None
    assert (tmp_path / "orbit_u.png").exists()
    assert "Floquet multipliers" in (tmp_path / "index.html").read_text()


def test_fly_below_the_stall_speed_reports_the_failed_trim(tmp_path, capsys):
    rc = main(["fly", "--out", str(tmp_path), "--feathers-per-wing", "0", "--strips", "2",
               "--speed", "3", "--gust", "2", "--lag", "none"])
    assert rc == 1
    d = json.loads((tmp_path / "flight.json").read_text())
    assert d["trim"]["status"] != "converged" and d["trim"]["residual"] > 1e-8
    assert d["gust"]["status"].startswith("not run")
    assert "trim:" in capsys.readouterr().out


def test_fly_rejects_a_bad_strip_count_by_name(tmp_path, capsys):
    rc = main(["fly", "--out", str(tmp_path), "--strips", "0"])
    assert rc == 2
    assert "strips" in capsys.readouterr().err
