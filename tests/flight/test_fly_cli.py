"""`featherbond fly`: flight.json with the issue's keys, honest statuses."""

from __future__ import annotations

import json

import pytest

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


def test_fly_flap_writes_the_orbit_its_multipliers_and_a_front_in_flapping_flight(tmp_path):
    """Flapping (the orbit without feathers) into a front swept at 45 deg: the orbit
    converges, the front rolls the flapping vehicle, and without feathers the GMS changes
    nothing (with and without are equal, every mitigation 0)."""
    rc = main(["fly", "--out", str(tmp_path), "--mode", "flap", "--feathers-per-wing", "0",
               "--strips", "2", "--gust", "1", "--gust-kind", "front", "--t-end", "1.0",
               "--lag", "none"])
    assert rc == 0
    d = json.loads((tmp_path / "flight.json").read_text())
    assert d["orbit"]["status"] == "converged" and d["orbit"]["residual"] < 1e-8
    assert len(d["floquet_multipliers"]) > 0 and d["floquet_max_abs"] > 0
    g = d["gust"]
    assert g["kind"] == "front" and g["sweep_deg"] == 45.0
    assert g["with_gms"] == g["without_gms"] and g["with_gms"]["status"] == "ok"
    assert g["with_gms"]["roll_rad"] > 1e-3 and g["with_gms"]["deviation_z_m"] > 0.05
    assert all(v == 0.0 for v in g["mitigation"].values())
    assert (tmp_path / "orbit_u.png").exists() and (tmp_path / "gust_roll.png").exists()
    assert "Floquet multipliers" in (tmp_path / "index.html").read_text()


def test_fly_glide_without_a_gust_writes_no_gust(tmp_path):
    rc = main(["fly", "--out", str(tmp_path), "--feathers-per-wing", "0", "--strips", "2",
               "--gust", "0", "--lag", "none"])
    assert rc == 0
    d = json.loads((tmp_path / "flight.json").read_text())
    assert d["gust"] is None and not (tmp_path / "gust_dz.png").exists()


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


@pytest.mark.parametrize("flags, name", [
    (["--gust-kind", "dryden", "--intensity", "strong"], "intensity"),
    (["--sweep-deg", "95"], "sweep_deg"),
    (["--seeds", "0"], "seeds"),
    (["--gust-side", "both", "--t-end", "0"], "duration_s"),
])
def test_fly_rejects_bad_gust_input_by_name(tmp_path, capsys, flags, name):
    rc = main(["fly", "--out", str(tmp_path), "--strips", "2", *flags])
    assert rc == 2
    assert name in capsys.readouterr().err
    assert not (tmp_path / "flight.json").exists()  # refused before any trim


def test_fly_prints_the_turbulence_statistic_of_its_seeds(tmp_path, capsys):
    rc = main(["fly", "--out", str(tmp_path), "--feathers-per-wing", "0", "--strips", "2",
               "--gust-kind", "von_karman", "--intensity", "light", "--seeds", "2",
               "--t-end", "0.8", "--lag", "none"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "von_karman turbulence, light at 50 m" in out and "mean over 2 seeds" in out
    d = json.loads((tmp_path / "flight.json").read_text())
    assert d["gust"]["seeds"] == [0, 1] and len(d["gust"]["samples"]) == 2


def test_fly_flap_with_feathers_from_the_featherless_orbit_meets_the_front_on_time(tmp_path):
    """With a feather per wing, flapping flight starts from the featherless orbit carried
    over and flown one period; its position is put back at the origin, so nothing moves
    off the undisturbed flight before the swept front reaches the right wing tip (at
    0.5 s - 1.1 m / 9 m/s), and the front then rolls the vehicle with and without GMS."""
    rc = main(["fly", "--out", str(tmp_path), "--mode", "flap", "--feathers-per-wing", "1",
               "--strips", "2", "--gust", "1", "--gust-kind", "front", "--t-end", "1.0",
               "--lag", "none", "--flap-start", "featherless_orbit",
               "--warm-up-periods", "1"])
    assert rc == 0
    d = json.loads((tmp_path / "flight.json").read_text())
    assert d["orbit"]["status"] == "converged" and d["orbit"]["feathers_per_wing"] == 0
    assert d["flap_start"]["status"] == "ok" and d["flap_start"]["periods"] == 1
    g = d["gust"]
    for tag in ("with_gms", "without_gms"):
        assert g[tag]["status"] == "ok" and g[tag]["roll_rad"] > 1e-3
    assert g["with_gms"] != g["without_gms"]  # the vents act
    rows = [line.split(",") for line in
            (tmp_path / "gust_dz.csv").read_text().splitlines()[1:]]
    early = [abs(float(v)) for r in rows if float(r[0]) < 0.3 for v in r[1:] if v]
    late = [abs(float(v)) for r in rows if float(r[0]) > 0.6 for v in r[1:] if v]
    assert early and max(early) < 1e-9
    assert max(late) > 1e-3
    html = (tmp_path / "index.html").read_text()
    assert "Flapping start" in html and "the vehicle without feathers" in html
