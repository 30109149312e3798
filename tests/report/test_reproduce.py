"""`featherbond reproduce` on the quick configuration: files, numbers and robustness.

One quick reproduce run is shared by the module (``report``); the forced-failure run is a
second, smaller one (``failed``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from pagefacts import fingerprint, page_facts, table_rows

from featherbond.bondgraph.errors import ParameterError
from featherbond.report import SECTIONS, ReproduceOutput, reproduce
from featherbond.report.html import build_page, write_index
from featherbond.report.kit import HeadlineRow, ReportError, num, render
from featherbond.studies.paper import (
    METRICS,
    PAPER,
    QUICK_SENSITIVITY_KEYS,
    SETUP_REASONS,
    PaperSetup,
    VehicleCache,
)
from featherbond.uav import Vehicle, VehicleParameters

BEFORE = json.loads((Path(__file__).parent / "data" / "before_kit.json").read_text("utf-8"))

REQUIRED_KEYS = {
    "z_no_gms_m": float, "z_gms_m": float, "mitigation_pct": float,
    "roll_largest_no_gms_rad": float, "roll_largest_gms_rad": float, "current_peaks_A": list,
    "order": int, "A_shape": list, "B_shape": list, "C_shape": list, "poles_rhp": int,
    "poles_origin": int, "poles_rhp_printed": int, "coil_power_peak_W": float,
    "momentum_drift_rel": float, "calibrated": dict, "assumptions": dict, "status": dict,
    "paper": dict,
}


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> ReproduceOutput:
    out = tmp_path_factory.mktemp("paper")
    return reproduce(PaperSetup.quick(), out, progress=False)


@pytest.fixture(scope="module")
def headline(report: ReproduceOutput) -> dict:
    return json.loads(report.headline_path.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def failed(tmp_path_factory: pytest.TempPathFactory) -> ReproduceOutput:
    """gust_gms: max_steps tiny (solver failure); gust_no_gms: max_abs tiny (diverges)."""
    setup = PaperSetup.quick(sensitivity_keys=(),
                             scenario_options={"gust_gms": {"max_steps": 5},
                                               "gust_no_gms": {"max_abs": 5.0}})
    out = tmp_path_factory.mktemp("failed")
    return reproduce(setup, out, only=["fig14", "fig15"], progress=False)


# -- files --------------------------------------------------------------------------------
def test_quick_reproduce_writes_index_and_headline(report: ReproduceOutput) -> None:
    assert report.index == report.out / "index.html"
    assert report.index.stat().st_size > 10_000
    assert report.headline_path.is_file()


def test_every_figure_has_png_and_svg(report: ReproduceOutput) -> None:
    ids = [f.id for f in report.figures]
    assert ids == list(SECTIONS)
    for f in report.figures:
        png = (report.out / f.png).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n", f.png
        svg = (report.out / f.svg).read_text(encoding="utf-8")
        assert "<svg" in svg[:2000], f.svg


def test_csvs_hold_the_plotted_columns(report: ReproduceOutput) -> None:
    expected = {
        "fig12": ["feather1_gust_m_s", "feather2_gust_m_s", "feather3_gust_m_s",
                  "feather1_coil_current_A", "feather2_coil_current_A",
                  "feather3_coil_current_A"],
        "fig13": ["theta_free_rad", "theta_gust_gms_rad"],
        "fig14": ["z_m_no_gms", "z_m_gms"],
        "fig15": ["roll_rad_no_gms", "roll_rad_gms"],
        "fig16": ["forward_velocity_m_s_no_gms", "forward_velocity_m_s_gms"],
        "gust": ["gust_m_s", "wing_load_N_no_gms", "wing_load_N_gms"],
        "fig17_step": ["wing_r.load_step_N"],
    }
    n_out = report.results.setup.n_out
    for stem, cols in expected.items():
        df = pd.read_csv(report.out / f"{stem}.csv", index_col=0)
        assert df.index.name == "t_s"
        assert list(df.columns) == cols, stem
        assert len(df) == n_out and df.notna().all().all(), stem
    pz = pd.read_csv(report.out / "fig17_poles_zeros.csv")
    assert list(pz.columns) == ["kind", "real", "imag"]
    assert (pz["kind"] == "pole").sum() == report.headline["siso_order"]
    sens = pd.read_csv(report.out / "sensitivity.csv")
    assert set(METRICS) <= set(sens.columns)
    listed = {c for f in report.figures for c in f.csv}
    assert listed == {p.name for p in report.out.glob("*.csv")}


def test_csv_peaks_match_headline_numbers(report: ReproduceOutput, headline: dict) -> None:
    z = pd.read_csv(report.out / "fig14.csv", index_col=0)
    assert z["z_m_no_gms"].abs().max() == pytest.approx(headline["z_no_gms_m"], rel=1e-9)
    assert z["z_m_gms"].abs().max() == pytest.approx(headline["z_gms_m"], rel=1e-9)
    roll = pd.read_csv(report.out / "fig15.csv", index_col=0)
    assert roll["roll_rad_gms"].abs().max() == pytest.approx(headline["roll_largest_gms_rad"],
                                                             rel=1e-9)
    cur = pd.read_csv(report.out / "fig12.csv", index_col=0)
    peaks = [cur[f"feather{i}_coil_current_A"].abs().max() for i in (1, 2, 3)]
    assert peaks == pytest.approx(headline["current_peaks_A"], rel=1e-9)


# -- headline.json ------------------------------------------------------------------------
def test_headline_json_has_required_keys_and_types(headline: dict) -> None:
    for key, typ in REQUIRED_KEYS.items():
        assert key in headline, key
        assert isinstance(headline[key], typ), (key, type(headline[key]))
    assert len(headline["current_peaks_A"]) == 3
    assert all(isinstance(x, float) for x in headline["current_peaks_A"])
    for shape in ("A_shape", "B_shape", "C_shape"):
        assert len(headline[shape]) == 2 and all(isinstance(x, int) for x in headline[shape])
    cal = headline["calibrated"]
    assert set(cal) >= {"name", "value", "unit", "target_key", "target"}
    assert cal["name"] == "paper.gust_length_m" and cal["target_key"] == "z_no_gms_m"
    assert cal["value"] == headline["setup"]["gust_length_m"]  # the quick run fixes it
    assert cal["status"] == "fixed"


def test_mitigation_equals_formula_from_the_same_json(headline: dict) -> None:
    expected = 100.0 * (1.0 - headline["z_gms_m"] / headline["z_no_gms_m"])
    assert headline["mitigation_pct"] == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_gms_lowers_the_wing_load_and_the_heave_displacement(headline: dict) -> None:
    l0, l1 = headline["wing_load_peak_no_gms_N"], headline["wing_load_peak_gms_N"]
    assert l1 < l0
    assert headline["load_mitigation_pct"] == pytest.approx(100 * (1 - l1 / l0), rel=1e-12)
    assert headline["z_gms_m"] < headline["z_no_gms_m"]
    assert headline["z_peak_kind_no_gms"] in ("turned", "settled")
    assert headline["status"]["heave_gms"]["status"] == 0


def test_the_physics_checks_of_the_run_hold(headline: dict) -> None:
    """Newton's first law on the run's own vehicle, and a real actuator's power."""
    assert headline["momentum_drift_rel"] < 1e-6
    assert headline["angular_momentum_drift_rel"] < 1e-6
    assert 0 < headline["coil_power_peak_W"] <= 10.0
    # the printed feather equations add two unstable poles per feather (16 feathers)
    assert headline["poles_rhp_printed"] - headline["poles_rhp"] == 32


def test_current_peaks_ordered_and_capped_by_the_amplifier(headline: dict) -> None:
    i1, i2, i3 = headline["current_peaks_A"]
    assert i1 >= i2 > i3 > 0
    limit = VehicleParameters.load()["feather.amplifier_current_limit"]
    assert i1 <= 1.01 * limit  # the largest gust saturates the amplifier
    per_gust = np.array([i1, i2, i3]) / np.array([35.0, 25.0, 15.0])
    assert per_gust[0] < per_gust[2]  # so the currents grow less than the gust
    assert headline["current_proportionality_error_pct"] > 3.0


def test_model_sizes_follow_the_vehicle_structure(headline: dict) -> None:
    n = 8
    order = 17 + 2 * 8 * n  # 17 core states + 8 per feather, 2 wings
    assert headline["order"] == order
    assert headline["A_shape"] == [order, order]
    assert headline["B_shape"] == [order, 2 + 4 * n]
    assert headline["C_shape"] == [2 + 4 * n, order]
    assert headline["poles_origin"] >= 1
    assert headline["unstable"] is (headline["poles_rhp"] > 0)


def test_paper_numbers_are_the_published_ones(headline: dict) -> None:
    assert headline["paper"] == json.loads(json.dumps(PAPER))
    assert headline["paper"]["z_no_gms_m"] == 16.5 and headline["paper"]["z_gms_m"] == 11.2


def test_assumptions_list_every_setup_value_and_vehicle_assumption(headline: dict) -> None:
    setup = headline["assumptions"]["setup"]
    fields = {f.name for f in dataclasses.fields(PaperSetup)}
    assert set(setup) == fields
    assert all(setup[f]["reason"] for f in fields)
    assert set(SETUP_REASONS) >= fields
    vehicle = headline["assumptions"]["vehicle"]
    wanted = {p.key for p in VehicleParameters.load() if p.is_assumption}
    assert wanted <= set(vehicle)
    assert all(v["source"].lower().startswith("assumption") for v in vehicle.values())


def test_status_of_every_scenario_is_ok_in_the_quick_run(headline: dict) -> None:
    st = headline["status"]
    assert {"free_gms", "free_no_gms", "gust_gms", "gust_no_gms", "heave_gms",
            "heave_no_gms", "fig12", "linearization"} <= set(st)
    for name, s in st.items():
        assert s["status"] == 0, (name, s)
    assert headline["complete"] is True and headline["notes"] == []


def test_sensitivity_rows_cover_each_key_and_step(headline: dict) -> None:
    rows = headline["sensitivity"]
    assert [(r["key"], r["step"]) for r in rows] == [
        (k, s) for k in QUICK_SENSITIVITY_KEYS for s in (-0.5, 0.5)]
    for r in rows:
        assert r["value"] == pytest.approx(r["base_value"] * (1 + r["step"]))
        assert set(r["metrics"]) == set(METRICS)
        assert r["complete"], r


def test_flapping_comes_out_of_the_motor_and_mechanism(headline: dict) -> None:
    assert headline["flapping_frequency_hz"] > 0
    # the crank turns below the speed Table 2's motor allows alone (k V / (k^2 + R b n^2)):
    # the wings' inertia and air load take the rest
    ratio = headline["crank_speed_mean_rad_s"] / headline["crank_free_speed_rad_s"]
    assert 0.2 < ratio < 1.0
    # with the damping on the gear output, the top wing rate is the paper's "about 12 rad/s"
    assert headline["wing_omega_max_rad_s"] == pytest.approx(12.0, rel=0.15)
    readings = headline["checks"]["wing_rate_readings"]
    assert readings["rotor"]["wing_omega_max_rad_s"] < 0.2 * 12.0


# -- index.html ---------------------------------------------------------------------------
def test_index_html_has_headline_first_then_the_sections(report: ReproduceOutput) -> None:
    text = report.index.read_text(encoding="utf-8")
    order = [text.index(f'id="{s}"') for s in ("headline", "figures", "assumptions",
                                               "sensitivity", "sizes", "status", "timings")]
    assert order == sorted(order)
    for f in report.figures:
        assert f'src="{f.png}"' in text and f'href="{f.svg}"' in text
        assert text.count(f'id="figure-{f.id}"') == 1
    ids = re.findall(r' id="([^"]+)"', text)
    assert len(ids) == len(set(ids)), "duplicate element ids"
    assert "reference [41]" in text and "not identified" in text


def test_index_images_are_relative_paths_that_exist(report: ReproduceOutput) -> None:
    text = report.index.read_text(encoding="utf-8")
    srcs = re.findall(r'<img src="([^"]+)"', text)
    assert len(srcs) == len(report.figures)
    for s in srcs:
        assert not Path(s).is_absolute() and "://" not in s
        assert (report.out / s).is_file()


def _norm(x: str) -> str:
    return " ".join(x.split())


def test_page_keeps_every_number_figure_and_link_of_the_page_before_the_kit(
        report: ReproduceOutput, headline: dict) -> None:
    """Against the facts of the f-string page of the same quick run (tests/report/data)."""
    before = BEFORE["reproduce"]
    if fingerprint(headline) != before["headline"]:
        pytest.skip("the quick run's numbers are no longer those the f-string page was "
                    "captured with (tests/report/data/before_kit.json): the before/after "
                    "comparison of the report kit does not apply to them")
    now = page_facts(report.index.read_text(encoding="utf-8"))
    for key, values in before["facts"].items():
        missing = set(values) - set(now.get(key, []))
        assert not missing, (key, sorted(missing))


def test_headline_table_shows_the_numbers_of_headline_json(report: ReproduceOutput,
                                                           headline: dict) -> None:
    rows = {r[0]: r for r in table_rows(report.index.read_text(encoding="utf-8"), "headline")}
    for quantity, key in (("z displacement without GMS (m)", "z_no_gms_m"),
                          ("z displacement with GMS (m)", "z_gms_m"),
                          ("gust mitigation (%)", "mitigation_pct"),
                          ("roll angle without GMS (rad)", "roll_no_gms_rad"),
                          ("roll angle with GMS (rad)", "roll_gms_rad"),
                          ("model order", "order")):
        assert rows[quantity][1] == _norm(num(PAPER[key])), quantity
        assert rows[quantity][2] == _norm(num(headline[key])), quantity
    assert rows["A matrix"][2] == "×".join(map(str, headline["A_shape"]))


def test_page_content_is_data_rows_paragraphs_and_figures(report: ReproduceOutput) -> None:
    page = build_page(report.results, report.headline, report.figures, report.timings)
    assert page.headline and all(isinstance(r, HeadlineRow) for r in page.headline)
    assert [f.id for f in page.figures] == list(SECTIONS)
    assert all(f.caption for f in page.figures)
    assert len(page.differences) == 8 and len(page.assumptions) == 2
    page.headline = page.headline[1:3]
    page.differences = ["one paragraph"]
    text = render("reproduce.html", page, report.out)
    assert [r[0] for r in table_rows(text, "headline")] == [
        "z displacement without GMS (m)", "z displacement with GMS (m)"]
    assert "<li>one paragraph</li>" in text


def test_a_missing_figure_fails_the_page_naming_it_and_keeps_the_old_page(
        report: ReproduceOutput, tmp_path: Path) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(report.out, copy)
    old = (copy / "index.html").read_bytes()
    (copy / "fig14.png").unlink()
    with pytest.raises(ReportError, match=r"figure 'fig14'.*fig14\.png"):
        write_index(report.results, copy, report.headline, report.figures, report.timings)
    assert (copy / "index.html").read_bytes() == old
    assert not list(copy.glob(".index.html.*"))


# -- robustness ---------------------------------------------------------------------------
def test_forced_failure_reports_status_and_time_in_headline(failed: ReproduceOutput) -> None:
    h = json.loads(failed.headline_path.read_text(encoding="utf-8"))
    gms, no = h["status"]["gust_gms"], h["status"]["gust_no_gms"]
    assert gms["status"] == -1 and gms["status_text"] == "solver failure"
    assert no["status"] == 1 and no["status_text"] == "diverged"
    assert 0 < no["t_stop"] < no["t_end"] and no["n_points"] > 1
    assert gms["t_stop"] < gms["t_end"] and gms["n_points"] >= 1
    assert h["status"]["free_gms"]["status"] == 0 and h["status"]["fig12"]["status"] == 0
    assert h["complete"] is False and len(h["notes"]) == 2
    assert h["roll_mitigation_pct"] is None
    assert h["mitigation_pct"] is not None  # the heave runs finished


def test_forced_failure_keeps_the_data_up_to_the_stop(failed: ReproduceOutput) -> None:
    df = pd.read_csv(failed.out / "fig15.csv", index_col=0)
    no = df["roll_rad_no_gms"]
    t_stop = failed.results.runs["gust_no_gms"].t_stop
    kept = no.dropna()
    assert kept.index.max() == pytest.approx(t_stop)
    assert len(kept) == failed.results.runs["gust_no_gms"].result.t.size
    assert no[no.index > t_stop].isna().all()  # nothing invented after the stop
    assert np.isfinite(kept.to_numpy()).all()


def test_forced_failure_is_a_visible_note_in_the_report(failed: ReproduceOutput) -> None:
    text = failed.index.read_text(encoding="utf-8")
    assert text.count('class="note"') >= 2
    assert "solver failure" in text and "diverged" in text
    assert "2 scenario(s) incomplete" in text
    assert "stopped at t = " in text


# -- setup --------------------------------------------------------------------------------
def test_unknown_only_name_is_a_parameter_error(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="unknown figure"):
        reproduce(PaperSetup.quick(), tmp_path, only=["fig99"])


def test_with_values_routes_paper_settings_and_vehicle_values() -> None:
    s = PaperSetup().with_values({"paper.duration": "2.5", "paper.feathers_per_wing": 4,
                                  "feather.area_fraction": 0.45})
    assert s.duration == 2.5 and s.feathers_per_wing == 4
    assert s.overrides == {"feather.area_fraction": 0.45}
    assert s.params()["feather.area_fraction"] == 0.45
    with pytest.raises(ParameterError, match="paper.nope"):
        PaperSetup().with_values({"paper.nope": 1})


def test_validate_rejects_a_wing_without_the_fig12_feathers() -> None:
    with pytest.raises(ParameterError, match="feathers_per_wing"):
        PaperSetup(feathers_per_wing=2).validate()
    with pytest.raises(ParameterError, match="gust_t_start"):
        PaperSetup(duration=0.4).validate()


def test_no_gms_vehicle_is_reused_across_feather_values_and_equals_a_fresh_build() -> None:
    cache = VehicleCache()
    base = VehicleParameters.load()
    moved = base.override({"feather.area_fraction": 0.45, "feather.coil_force_constant": 2.0})
    v0 = cache.get(base, 0)
    assert cache.get(moved, 0) is v0
    fresh = Vehicle.build(moved, feathers_per_wing=0, gravity="balanced")
    assert fresh.system.params == v0.system.params
    assert np.array_equal(fresh.model.param_values, v0.model.param_values)
    assert cache.get(moved, 8) is not cache.get(base, 8)


def test_headline_json_is_strict_json(report: ReproduceOutput) -> None:
    text = report.headline_path.read_text(encoding="utf-8")
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert all(v is None or math.isfinite(v) for v in data["current_peaks_A"])
