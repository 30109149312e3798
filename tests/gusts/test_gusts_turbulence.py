"""Dryden and von Karman turbulence: parameters, spectra, generated series, reproducibility.

Spectral checks
---------------
A long seeded series (N = 160 001 samples at dt = 0.05 s, 8000 s, i.e. 4000 correlation
times L/V = 2 s) is analysed with :func:`scipy.signal.welch` (Hann, nperseg = 4096, 50 %
overlap, K ~ 77 segments). Welch returns a one-sided PSD per Hz, compared with
``2 pi Phi(2 pi f)`` from the one-sided per-rad/s analytic spectrum.

The band is 0.02 - 2 Hz: above 4 frequency cells (df = 4.9 mHz) to stay clear of the
window's leakage around DC, and below fs/10 so that aliasing of the Dryden spectrum (which
the exact sampled process contains) stays under about 1 %.

Tolerances: each Welch bin is about chi-square with nu ~ 2K * 0.9 ~ 140 degrees of freedom,
so ln(P_est / P) has a standard deviation of about sqrt(2 / nu) ~ 0.12 and a bias of about
-1/nu ~ -0.01. Over the ~400 bins of the band the mean log-ratio has a standard deviation of
about 0.01, so ``|mean| < 0.15`` is a very safe bound; in each of 5 log-spaced sub-bands (the
smallest holds 6 bins, sd <= 0.07) we require ``|mean| < 0.25``. The sample variance of a
process with correlation time T_c = L/V over a record T has a relative standard deviation of
about sqrt(2 T_c / T) ~ 0.022 here, so ``|var / sigma**2 - 1| < 0.10`` is about 4.5 sd. The
checks are shown to reject a spectrum with the scale length doubled or sigma 25 % too large.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from scipy import integrate, signal

from featherbond.gusts import (
    W20_MPS,
    DrydenTurbulence,
    GustError,
    VonKarmanTurbulence,
    dryden_psd,
    low_altitude_parameters,
    von_karman_psd,
)
from featherbond.gusts.turbulence import _simulate_lower_triangular, dryden_discrete_model

V, L, SIGMA = 5.0, 10.0, 1.3  # airspeed m/s, scale length m, rms m/s
DT, T_LONG = 0.05, 8000.0
F_LO, F_HI, N_BANDS = 0.02, 2.0, 5
MEAN_TOL, BAND_TOL, VAR_TOL = 0.15, 0.25, 0.10


def spectral_log_ratios(x, dt, psd_rad):
    """Mean ln(welch / analytic) over the band and in each log-spaced sub-band."""
    f, p_est = signal.welch(x, fs=1.0 / dt, nperseg=4096)
    band = (f >= F_LO) & (f <= F_HI)
    f_b = f[band]
    ratio = np.log(p_est[band] / (2.0 * np.pi * psd_rad(2.0 * np.pi * f_b)))
    edges = np.geomspace(F_LO, F_HI, N_BANDS + 1)
    edges[-1] *= 1.0 + 1e-12
    pairs = zip(edges[:-1], edges[1:], strict=True)
    sub = np.array([ratio[(f_b >= a) & (f_b < b)].mean() for a, b in pairs])
    return float(ratio.mean()), sub


def spectrum_matches(x, dt, psd_rad):
    mean, sub = spectral_log_ratios(x, dt, psd_rad)
    return abs(mean) < MEAN_TOL and bool(np.all(np.abs(sub) < BAND_TOL))


MODELS = [
    (DrydenTurbulence, dryden_psd),
    (VonKarmanTurbulence, von_karman_psd),
]


@pytest.fixture(scope="module")
def long_series():
    """One long series per (model, component), generated once for the module."""
    out = {}
    for cls, _ in MODELS:
        for comp in ("u", "w"):
            out[cls.__name__, comp] = cls(comp, SIGMA, L, V, T_LONG, DT, seed=11)
    return out


# -- low-altitude parameters --------------------------------------------------------------


def test_low_altitude_parameters_at_100_ft_hand_computed():
    # h = 30.48 m = 100 ft: 0.177 + 0.000823 * 100 = 0.2593
    # L_u = L_v = 100 / 0.2593**1.2 = 505.169 ft = 153.976 m; L_w = 100 ft = 30.48 m
    # light: W20 = 15 kt = 7.71667 m/s, sigma_w = 0.771667 m/s,
    # sigma_u = sigma_v = 0.771667 / 0.2593**0.4 = 1.32406 m/s
    p = low_altitude_parameters(30.48, "light")
    assert p.length_w_m == pytest.approx(30.48, rel=1e-9)
    assert p.length_u_m == pytest.approx(153.976, rel=1e-5)
    assert p.length_v_m == p.length_u_m
    assert p.w20 == pytest.approx(7.71667, rel=1e-5)
    assert p.sigma_w == pytest.approx(0.771667, rel=1e-5)
    assert p.sigma_u == pytest.approx(1.32406, rel=1e-5)
    assert p.sigma_v == p.sigma_u
    assert p.sigma("u") == p.sigma_u and p.length_m("w") == p.length_w_m


def test_low_altitude_parameters_at_1000_ft_lengths_and_sigmas_coincide():
    # at h = 1000 ft the denominator 0.177 + 0.823 = 1: L_u = L_w = h, sigma_u = sigma_w
    p = low_altitude_parameters(304.8, "severe")
    assert p.length_u_m == pytest.approx(304.8, rel=1e-9)
    assert p.length_w_m == pytest.approx(304.8, rel=1e-9)
    assert p.sigma_w == pytest.approx(2.315, rel=1e-9)  # 0.1 * 45 kt
    assert p.sigma_u == pytest.approx(p.sigma_w, rel=1e-9)


@pytest.mark.parametrize(
    ("intensity", "w20"),
    [("light", 7.7), ("moderate", 15.4), ("severe", 23.2), ("MODERATE", 15.4), (10.0, 10.0)],
)
def test_low_altitude_intensity_w20_in_metres_per_second(intensity, w20):
    p = low_altitude_parameters(50.0, intensity)
    assert p.w20 == pytest.approx(w20, abs=0.05)
    assert p.sigma_w == pytest.approx(0.1 * p.w20, rel=1e-12)
    assert W20_MPS["moderate"] == pytest.approx(30 * 0.514444, rel=1e-5)


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"altitude_m": 0.0}, "altitude_m"),
        ({"altitude_m": -10.0}, "altitude_m"),
        ({"altitude_m": 400.0}, "altitude_m"),
        ({"altitude_m": math.nan}, "altitude_m"),
        ({"altitude_m": 10.0, "intensity": "extreme"}, "intensity"),
        ({"altitude_m": 10.0, "intensity": -1.0}, "intensity"),
    ],
)
def test_low_altitude_bad_parameters_raise_naming_parameter(kwargs, parameter):
    with pytest.raises(GustError) as info:
        low_altitude_parameters(**kwargs)
    assert parameter in str(info.value)
    assert info.value.parameter == parameter


# -- analytic spectra ---------------------------------------------------------------------


@pytest.mark.parametrize("comp", ["u", "v", "w"])
@pytest.mark.parametrize(("psd", "rtol"), [(dryden_psd, 1e-9), (von_karman_psd, 1e-4)])
def test_one_sided_psd_integrates_to_sigma_squared(psd, rtol, comp):
    # von Karman: a = 1.339 is a rounded constant, so the integral is 1 - 1.1e-5
    val, _ = integrate.quad(lambda w: psd(comp, w, SIGMA, L, V), 0.0, np.inf, limit=400)
    assert val == pytest.approx(SIGMA**2, rel=rtol)


def test_psd_values_at_hand_checked_frequencies():
    k = SIGMA**2 * L / (math.pi * V)
    assert dryden_psd("u", 0.0, SIGMA, L, V) == pytest.approx(2 * k)
    assert dryden_psd("u", V / L, SIGMA, L, V) == pytest.approx(k)  # 2k / (1 + 1)
    assert dryden_psd("w", V / L, SIGMA, L, V) == pytest.approx(k)  # k (1 + 3) / 4
    assert dryden_psd("w", -V / L, SIGMA, L, V) == pytest.approx(k)  # even function
    w1 = V / (1.339 * L)  # 1.339 L Omega = 1
    assert von_karman_psd("u", w1, SIGMA, L, V) == pytest.approx(2 * k / 2 ** (5 / 6))
    assert von_karman_psd("w", w1, SIGMA, L, V) == pytest.approx(k * (11 / 3) / 2 ** (11 / 6))
    out = dryden_psd("v", np.zeros((2, 3)), SIGMA, L, V)
    assert out.shape == (2, 3)


# -- exact discretisation -----------------------------------------------------------------


@pytest.mark.parametrize("comp", ["u", "w"])
@pytest.mark.parametrize("dt", [1e-4, 0.05, 3.0])
def test_dryden_discrete_model_has_exact_autocovariance(comp, dt):
    m = dryden_discrete_model(comp, SIGMA, L, V, dt)
    # stationarity: P = Ad P Ad^T + Qd
    np.testing.assert_allclose(m.Ad @ m.P @ m.Ad.T + m.Qd, m.P, rtol=1e-10, atol=1e-14)
    # output autocovariance at lags k dt against the continuous Dryden correlation functions
    lags = np.arange(6)
    cov = []
    ak = np.eye(m.Ad.shape[0])
    for _ in lags:
        cov.append(m.C @ ak @ m.P @ m.C)
        ak = m.Ad @ ak
    xi = V * lags * dt
    if comp == "u":
        expected = SIGMA**2 * np.exp(-xi / L)
    else:
        expected = SIGMA**2 * (1 - xi / (2 * L)) * np.exp(-xi / L)
    np.testing.assert_allclose(cov, expected, rtol=1e-9, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(m.Qd) > 0)


def test_lfilter_simulation_equals_direct_state_recursion():
    m = dryden_discrete_model("w", SIGMA, L, V, 0.1)
    g = np.linalg.cholesky(m.Qd)
    rng = np.random.default_rng(5)
    noise = rng.standard_normal((2, 300))
    x0 = np.array([0.3, -0.7])
    fast = _simulate_lower_triangular(m.Ad, g, x0, noise)
    slow = np.empty((2, 301))
    slow[:, 0] = x0
    for k in range(300):
        slow[:, k + 1] = m.Ad @ slow[:, k] + g @ noise[:, k]
    np.testing.assert_allclose(fast, slow, rtol=1e-10, atol=1e-12)


# -- generated series against the spectra -------------------------------------------------


@pytest.mark.parametrize("comp", ["u", "w"])
def test_dryden_psd_of_generated_series_matches_analytic(long_series, comp):
    g = long_series["DrydenTurbulence", comp]
    mean, sub = spectral_log_ratios(g.values, DT, lambda w: dryden_psd(comp, w, SIGMA, L, V))
    assert abs(mean) < MEAN_TOL, mean
    assert np.all(np.abs(sub) < BAND_TOL), sub


@pytest.mark.parametrize("comp", ["u", "w"])
def test_von_karman_psd_of_generated_series_matches_analytic(long_series, comp):
    g = long_series["VonKarmanTurbulence", comp]
    mean, sub = spectral_log_ratios(g.values, DT, lambda w: von_karman_psd(comp, w, SIGMA, L, V))
    assert abs(mean) < MEAN_TOL, mean
    assert np.all(np.abs(sub) < BAND_TOL), sub


@pytest.mark.parametrize(("cls", "psd"), MODELS)
@pytest.mark.parametrize("comp", ["u", "w"])
def test_spectral_check_rejects_wrong_scale_length_or_sigma(long_series, cls, psd, comp):
    x = long_series[cls.__name__, comp].values
    assert spectrum_matches(x, DT, lambda w: psd(comp, w, SIGMA, L, V))
    assert not spectrum_matches(x, DT, lambda w: psd(comp, w, SIGMA, 2 * L, V))
    assert not spectrum_matches(x, DT, lambda w: psd(comp, w, SIGMA, L / 2, V))
    assert not spectrum_matches(x, DT, lambda w: psd(comp, w, 1.25 * SIGMA, L, V))


def test_dryden_and_von_karman_spectra_are_told_apart(long_series):
    x = long_series["DrydenTurbulence", "u"].values
    assert not spectrum_matches(x, DT, lambda w: dryden_psd("w", w, SIGMA, L, V))
    y = long_series["VonKarmanTurbulence", "w"].values
    assert not spectrum_matches(y, DT, lambda w: von_karman_psd("u", w, SIGMA, L, V))


@pytest.mark.parametrize(("cls", "psd"), MODELS)
@pytest.mark.parametrize("comp", ["u", "w"])
def test_generated_variance_is_sigma_squared(long_series, cls, psd, comp):
    x = long_series[cls.__name__, comp].values
    assert x.var() / SIGMA**2 == pytest.approx(1.0, abs=VAR_TOL)


@pytest.mark.parametrize("comp", ["u", "w"])
def test_generated_series_is_zero_mean(long_series, comp):
    # sd of the sample mean ~ sigma sqrt(2 L / (V T)) = 0.022 sigma; allow 5 sd
    d = long_series["DrydenTurbulence", comp].values
    assert abs(d.mean()) < 5 * SIGMA * math.sqrt(2 * L / (V * T_LONG))
    vk = long_series["VonKarmanTurbulence", comp].values
    assert abs(vk.mean()) < 1e-12  # the synthesis sets the mean coefficient to zero


# -- Gust behaviour, seeds, parameters ----------------------------------------------------


@pytest.mark.parametrize("cls", [DrydenTurbulence, VonKarmanTurbulence])
def test_same_seed_gives_identical_signal(cls):
    a = cls("w", SIGMA, L, V, 50.0, 0.01, seed=42)
    b = cls("w", SIGMA, L, V, 50.0, 0.01, seed=42)
    t = np.linspace(-1.0, 51.0, 777)
    np.testing.assert_array_equal(a(t), b(t))
    np.testing.assert_array_equal(a.values, b.values)
    c = pickle.loads(pickle.dumps(a))
    np.testing.assert_array_equal(c(t), a(t))


@pytest.mark.parametrize("cls", [DrydenTurbulence, VonKarmanTurbulence])
def test_different_seed_gives_different_signal(cls):
    a = cls("w", SIGMA, L, V, 400.0, 0.05, seed=1).values
    b = cls("w", SIGMA, L, V, 400.0, 0.05, seed=2).values
    assert not np.allclose(a, b)
    # independent streams: correlation ~ N(0, sqrt(2 T_c / T) ~ 0.1)
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.4


@pytest.mark.parametrize("cls", [DrydenTurbulence, VonKarmanTurbulence])
def test_components_with_same_seed_are_independent_streams(cls):
    u = cls("u", SIGMA, L, V, 400.0, 0.05, seed=3).values
    v = cls("v", SIGMA, L, V, 400.0, 0.05, seed=3).values
    w = cls("w", SIGMA, L, V, 400.0, 0.05, seed=3).values
    assert not np.allclose(v, w)  # same forming filter, so only the stream can differ
    assert abs(np.corrcoef(v, w)[0, 1]) < 0.4
    assert abs(np.corrcoef(u, w)[0, 1]) < 0.4


@pytest.mark.parametrize("cls", [DrydenTurbulence, VonKarmanTurbulence])
def test_turbulence_interpolates_linearly_and_is_zero_outside_window(cls):
    g = cls("u", SIGMA, L, V, duration=2.0, dt=0.1, seed=0, t_start=1.0)
    t, x = g.times, g.values
    assert g.n_samples == 21 and t[0] == 1.0 and g.t_end == pytest.approx(3.0)
    np.testing.assert_allclose(g(t), x, rtol=0, atol=1e-15)
    mid = 0.5 * (t[:-1] + t[1:])
    np.testing.assert_allclose(g(mid), 0.5 * (x[:-1] + x[1:]), rtol=1e-12, atol=1e-15)
    assert g(0.999) == 0.0 and g(3.0001) == 0.0
    assert g(t[0]) == x[0] != 0.0
    with pytest.raises(ValueError):
        g.values[0] = 1.0  # stored samples are read-only


def test_window_covers_duration_when_not_a_multiple_of_dt():
    g = DrydenTurbulence("w", SIGMA, L, V, duration=1.05, dt=0.1, seed=0)
    assert g.t_end >= 1.05 and g.n_samples == 12


def test_from_altitude_uses_low_altitude_parameters():
    p = low_altitude_parameters(20.0, "moderate")
    g = DrydenTurbulence.from_altitude("v", 20.0, "moderate", V, 10.0, 0.05, seed=4)
    assert g.sigma == p.sigma_v and g.length_m == p.length_v_m
    k = VonKarmanTurbulence.from_altitude("w", 20.0, "moderate", V, 10.0, 0.05, seed=4)
    assert isinstance(k, VonKarmanTurbulence) and k.length_m == pytest.approx(20.0)


def test_zero_sigma_gives_zero_turbulence():
    for cls in (DrydenTurbulence, VonKarmanTurbulence):
        assert np.all(cls("w", 0.0, L, V, 5.0, 0.1, seed=0).values == 0.0)


@pytest.mark.parametrize("cls", [DrydenTurbulence, VonKarmanTurbulence])
@pytest.mark.parametrize(
    ("override", "parameter"),
    [
        ({"component": "x"}, "component"),
        ({"sigma": -1.0}, "sigma"),
        ({"length_m": 0.0}, "length_m"),
        ({"length_m": -5.0}, "length_m"),
        ({"airspeed": 0.0}, "airspeed"),
        ({"airspeed": math.inf}, "airspeed"),
        ({"duration": 0.0}, "duration"),
        ({"dt": -0.01}, "dt"),
        ({"dt": 20.0}, "dt"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"t_start": math.nan}, "t_start"),
    ],
)
def test_bad_turbulence_parameters_raise_naming_parameter(cls, override, parameter):
    kwargs = {
        "component": "w",
        "sigma": 1.0,
        "length_m": 10.0,
        "airspeed": 5.0,
        "duration": 10.0,
        "dt": 0.1,
        "seed": 0,
    }
    kwargs.update(override)
    with pytest.raises(GustError) as info:
        cls(**kwargs)
    assert str(info.value).startswith(parameter)
    assert info.value.parameter == parameter
