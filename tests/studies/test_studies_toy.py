"""The toy case function: analytic peak and energy of a damped oscillator under a step force."""

from __future__ import annotations

import math

import pytest

from featherbond.studies import case_id
from featherbond.studies.toy import damped_oscillator, peak_displacement


def test_undamped_oscillator_peaks_at_twice_the_static_deflection():
    r = damped_oscillator({"mass": 2.0, "stiffness": 8.0, "damping": 0.0, "amplitude": 4.0})
    assert r["peak"] == pytest.approx(2 * 4.0 / 8.0)
    assert r["energy"] == pytest.approx(0.5 * 8.0 * 1.0**2)
    assert r["overshoot"] == pytest.approx(1.0)
    assert r["omega_n"] == pytest.approx(2.0)


def test_underdamped_peak_follows_the_overshoot_formula():
    m, k, c, f = 1.5, 6.0, 0.9, 3.0
    zeta = c / (2 * math.sqrt(k * m))
    expected = f / k * (1 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)))
    r = damped_oscillator({"mass": m, "stiffness": k, "damping": c, "amplitude": f})
    assert r["zeta"] == pytest.approx(zeta)
    assert r["peak"] == pytest.approx(expected, rel=1e-12)
    assert r["energy"] == pytest.approx(0.5 * k * expected**2, rel=1e-12)


@pytest.mark.parametrize("damping", [0.0, 0.4, 1.5])
def test_ode_solution_reaches_the_analytic_peak(damping):
    params = {"mass": 1.0, "stiffness": 4.0, "damping": damping, "amplitude": -2.0, "work": 3}
    r = damped_oscillator(params)
    assert r["peak_ode"] == pytest.approx(r["peak"], rel=2e-3)


def test_overdamped_peak_is_the_static_deflection():
    assert peak_displacement(1.0, 1.0, 3.0, 5.0) == pytest.approx(5.0)
    assert damped_oscillator({"damping": 2.0})["overshoot"] == pytest.approx(0.0)


@pytest.mark.parametrize("mass", [0.0, -1.0])
def test_non_positive_mass_raises_value_error_naming_mass(mass):
    with pytest.raises(ValueError, match="mass"):
        damped_oscillator({"mass": mass})


def test_unknown_parameter_raises_naming_it():
    with pytest.raises(ValueError, match="stifness"):
        damped_oscillator({"stifness": 1.0})


def test_run_log_gets_the_case_id_on_every_invocation(tmp_path):
    log = tmp_path / "runs.log"
    a = {"stiffness": 2.0, "run_log": str(log)}
    b = {"stiffness": 3.0, "run_log": str(log)}
    damped_oscillator(a)
    damped_oscillator(b)
    damped_oscillator(a)
    assert log.read_text().split() == [case_id(a), case_id(b), case_id(a)]


def test_run_log_is_written_even_when_the_case_fails(tmp_path):
    log = tmp_path / "runs.log"
    p = {"mass": -1.0, "run_log": str(log)}
    with pytest.raises(ValueError):
        damped_oscillator(p)
    assert log.read_text().split() == [case_id(p)]
