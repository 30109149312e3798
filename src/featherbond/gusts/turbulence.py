"""Continuous turbulence: MIL-F-8785C / MIL-HDBK-1797 Dryden and von Karman, low altitude.

Units and conventions (used everywhere in this module)
------------------------------------------------------
* The public API takes **metres, m/s and seconds**. The military formulas are written with
  the altitude in feet and the wind speed at 20 ft, ``W20``, in knots; they are converted here
  (``1 ft = 0.3048 m``, ``1 kt = 1852/3600 m/s``) and the results returned in SI.
* Taylor's frozen-turbulence hypothesis: a spatial frequency ``Omega`` (rad/m) is met at the
  temporal frequency ``omega = V * Omega`` (rad/s), ``V`` the airspeed. A spatial PSD
  ``Phi(Omega)`` becomes the temporal PSD ``Phi(omega / V) / V``.
* **All PSDs are one-sided in angular frequency**: ``integral_0^inf Phi(omega) d omega =
  sigma**2``, units (m/s)**2 per (rad/s). A one-sided PSD per hertz, such as the one returned
  by :func:`scipy.signal.welch` with ``fs`` in Hz, is ``P(f) = 2 pi Phi(2 pi f)``.
* The Dryden forming filters ``H(s)`` satisfy ``|H(j omega)|**2 = Phi(omega)``; they are driven
  by white noise of one-sided PSD 1 (two-sided spectral density ``q = pi``:
  ``E[n(t) n(t')] = pi delta(t - t')``).

References
----------
* MIL-F-8785C, *Flying Qualities of Piloted Airplanes*, sec. 3.7 (1980).
* MIL-HDBK-1797, *Flying Qualities of Piloted Aircraft* (1997).
* J. C. Yeager, *Implementation and Testing of Turbulence Models for the F18-HARV
  Simulation*, NASA CR-1998-206937 (1998).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import fft as sp_fft
from scipy import linalg, signal, special

from ._validation import check_finite, check_nonnegative, check_positive, check_seed
from .base import FloatArray, Gust
from .errors import GustError

__all__ = [
    "FT_TO_M",
    "KNOT_TO_MPS",
    "W20_KNOTS",
    "W20_MPS",
    "VON_KARMAN_A",
    "LowAltitudeParameters",
    "low_altitude_parameters",
    "dryden_psd",
    "von_karman_psd",
    "DrydenDiscreteModel",
    "dryden_discrete_model",
    "DrydenTurbulence",
    "VonKarmanTurbulence",
]

FT_TO_M = 0.3048
"""Metres per international foot."""

KNOT_TO_MPS = 1852.0 / 3600.0
"""Metres per second per knot."""

W20_KNOTS: dict[str, float] = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
"""Wind speed at 20 ft for each MIL-F-8785C low-altitude intensity, knots."""

W20_MPS: dict[str, float] = {k: v * KNOT_TO_MPS for k, v in W20_KNOTS.items()}
"""The same in m/s: about 7.72, 15.43 and 23.15 m/s."""

VON_KARMAN_A = 1.339
"""The constant ``a`` of the von Karman spectra, ``(1 + (a L Omega)**2)``."""

LOW_ALTITUDE_MAX_M = 1000.0 * FT_TO_M
"""Upper limit of the MIL-F-8785C low-altitude model, 1000 ft = 304.8 m."""

_COMPONENTS = ("u", "v", "w")
_MAX_SAMPLES = 50_000_000
_PI = math.pi


def _check_component(component: Any) -> str:
    if not isinstance(component, str) or component.lower() not in _COMPONENTS:
        raise GustError(
            f"component must be one of 'u', 'v', 'w', got {component!r}", parameter="component"
        )
    return component.lower()


# -- low-altitude parameters ------------------------------------------------------------------


@dataclass(frozen=True)
class LowAltitudeParameters:
    """Turbulence scale lengths and intensities at one altitude (SI units).

    Attributes
    ----------
    altitude_m : float
        Altitude above ground, m.
    w20 : float
        Wind speed at 20 ft (6.1 m) above ground, m/s.
    sigma_u, sigma_v, sigma_w : float
        RMS turbulence velocities, m/s.
    length_u_m, length_v_m, length_w_m : float
        Turbulence scale lengths, m.
    """

    altitude_m: float
    w20: float
    sigma_u: float
    sigma_v: float
    sigma_w: float
    length_u_m: float
    length_v_m: float
    length_w_m: float

    def sigma(self, component: str) -> float:
        """RMS velocity (m/s) of ``component`` (``"u"``, ``"v"`` or ``"w"``)."""
        return float(getattr(self, f"sigma_{_check_component(component)}"))

    def length_m(self, component: str) -> float:
        """Scale length (m) of ``component`` (``"u"``, ``"v"`` or ``"w"``)."""
        return float(getattr(self, f"length_{_check_component(component)}_m"))


def _w20_mps(intensity: Any) -> float:
    if isinstance(intensity, str):
        key = intensity.lower()
        if key not in W20_MPS:
            valid = ", ".join(repr(k) for k in W20_MPS)
            raise GustError(
                f"intensity must be one of {valid} or a W20 wind speed in m/s, got {intensity!r}",
                parameter="intensity",
            )
        return W20_MPS[key]
    if isinstance(intensity, bool) or not isinstance(intensity, numbers.Real):
        raise GustError(
            "intensity must be 'light', 'moderate', 'severe' or a W20 wind speed in m/s, "
            f"got {intensity!r}",
            parameter="intensity",
        )
    return check_nonnegative("intensity", intensity)


def low_altitude_parameters(
    altitude_m: float, intensity: str | float = "light"
) -> LowAltitudeParameters:
    """MIL-F-8785C low-altitude (h < 1000 ft) turbulence scale lengths and intensities.

    With ``h`` the altitude **in feet** (the formulas are dimensional)::

        L_w = h                                    [ft]
        L_u = L_v = h / (0.177 + 0.000823 h)**1.2  [ft]
        sigma_w = 0.1 W20
        sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)**0.4

    ``sigma / W20`` is a pure ratio, so ``sigma`` comes out in the unit of ``W20`` (m/s
    here). Lengths are converted back to metres.

    Parameters
    ----------
    altitude_m : float
        Altitude above ground, m, with ``0 < altitude_m <= 304.8`` (1000 ft). The model is
        calibrated from about 10 ft (3 m); lower altitudes are accepted and evaluated with
        the same formulas (the scale lengths then shrink towards zero).
    intensity : {"light", "moderate", "severe"} or float, default "light"
        Either a MIL-F-8785C intensity, ``W20`` = 15, 30, 45 kt (7.72, 15.43, 23.15 m/s), or
        the wind speed at 20 ft itself, **in m/s** (>= 0).

    Returns
    -------
    LowAltitudeParameters
        Lengths in m, sigmas in m/s.

    Raises
    ------
    GustError
        If the altitude is outside ``(0, 304.8]`` m or the intensity is invalid.
    """
    h_m = check_positive("altitude_m", altitude_m)
    if h_m > LOW_ALTITUDE_MAX_M * (1.0 + 1e-12):
        raise GustError(
            f"altitude_m must be <= {LOW_ALTITUDE_MAX_M} m (1000 ft, the low-altitude model), "
            f"got {h_m!r}",
            parameter="altitude_m",
        )
    w20 = _w20_mps(intensity)
    h_ft = h_m / FT_TO_M
    denom = 0.177 + 0.000823 * h_ft
    length_w_ft = h_ft
    length_u_ft = h_ft / denom**1.2
    sigma_w = 0.1 * w20
    sigma_u = sigma_w / denom**0.4
    return LowAltitudeParameters(
        altitude_m=h_m,
        w20=w20,
        sigma_u=sigma_u,
        sigma_v=sigma_u,
        sigma_w=sigma_w,
        length_u_m=length_u_ft * FT_TO_M,
        length_v_m=length_u_ft * FT_TO_M,
        length_w_m=length_w_ft * FT_TO_M,
    )


# -- analytic spectra -------------------------------------------------------------------------


def _psd_args(
    component: Any, omega: ArrayLike, sigma: Any, L: Any, V: Any
) -> tuple[str, FloatArray, float, float, float]:
    comp = _check_component(component)
    w = np.abs(np.asarray(omega, dtype=np.float64))
    return (
        comp,
        w,
        check_nonnegative("sigma", sigma),
        check_positive("L", L),
        check_positive("V", V),
    )


def dryden_psd(component: str, omega: ArrayLike, sigma: float, L: float, V: float) -> Any:
    """One-sided temporal Dryden PSD, (m/s)**2 per (rad/s).

    ::

        Phi_u(omega) = sigma**2 (2 L / (pi V)) / (1 + (L omega / V)**2)
        Phi_v,w(omega) = sigma**2 (L / (pi V)) (1 + 3 (L omega / V)**2)
                                               / (1 + (L omega / V)**2)**2

    equal to ``|H(j omega)|**2`` of the forming filters and normalised so that
    ``integral_0^inf Phi d omega = sigma**2``.

    Parameters
    ----------
    component : {"u", "v", "w"}
        Longitudinal, lateral or vertical.
    omega : float or array_like
        Angular frequency, rad/s (the function is even; ``|omega|`` is used).
    sigma : float
        RMS velocity, m/s.
    L : float
        Scale length, m.
    V : float
        Airspeed, m/s.

    Returns
    -------
    numpy.float64 or numpy.ndarray
        PSD with the shape of ``omega``.
    """
    comp, w, s, length, v = _psd_args(component, omega, sigma, L, V)
    x2 = (length * w / v) ** 2
    if comp == "u":
        out = s**2 * (2.0 * length / (_PI * v)) / (1.0 + x2)
    else:
        out = s**2 * (length / (_PI * v)) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2
    return out[()] if out.ndim == 0 else out


def von_karman_psd(component: str, omega: ArrayLike, sigma: float, L: float, V: float) -> Any:
    """One-sided temporal von Karman PSD, (m/s)**2 per (rad/s).

    With ``Omega = omega / V`` (rad/m) and ``a = 1.339`` the spatial spectra are::

        Phi_u(Omega) = sigma**2 (2 L / pi) / (1 + (a L Omega)**2)**(5/6)
        Phi_v,w(Omega) = sigma**2 (L / pi) (1 + (8/3) (a L Omega)**2)
                                           / (1 + (a L Omega)**2)**(11/6)

    and the temporal PSD returned is ``Phi(omega / V) / V``, so that
    ``integral_0^inf Phi d omega = sigma**2``.

    Parameters
    ----------
    component : {"u", "v", "w"}
        Longitudinal, lateral or vertical.
    omega : float or array_like
        Angular frequency, rad/s (the function is even; ``|omega|`` is used).
    sigma : float
        RMS velocity, m/s.
    L : float
        Scale length, m.
    V : float
        Airspeed, m/s.

    Returns
    -------
    numpy.float64 or numpy.ndarray
        PSD with the shape of ``omega``.
    """
    comp, w, s, length, v = _psd_args(component, omega, sigma, L, V)
    x2 = (VON_KARMAN_A * length * w / v) ** 2
    if comp == "u":
        out = s**2 * (2.0 * length / _PI) / (1.0 + x2) ** (5.0 / 6.0) / v
    else:
        out = s**2 * (length / _PI) * (1.0 + (8.0 / 3.0) * x2) / (1.0 + x2) ** (11.0 / 6.0) / v
    return out[()] if out.ndim == 0 else out


# -- exact discretisation of the Dryden forming filters ---------------------------------------


@dataclass(frozen=True)
class DrydenDiscreteModel:
    """Exact sampled model of a Dryden forming filter driven by white noise.

    ``x[k+1] = Ad x[k] + e[k]`` with ``e[k] ~ N(0, Qd)`` independent, ``y[k] = C x[k]``, and
    the stationary state covariance ``P`` (``P = Ad P Ad^T + Qd``). The samples ``y[k]`` have
    exactly the autocovariance of the continuous Dryden process at the lags ``k dt``.

    Continuous realisation (``a = L / V``, white noise of intensity ``q = pi``)::

        u:   a x' = -x + n,                     y = K_u x,  K_u = sigma sqrt(2 L / (pi V))
        v,w: a z1' = -z1 + n,  a z2' = -z2 + z1, y = K (sqrt(3) z1 + (1 - sqrt(3)) z2),
             K = sigma sqrt(L / (pi V))

    which realise ``H_u = K_u / (1 + a s)`` and
    ``H_v,w = K (1 + sqrt(3) a s) / (1 + a s)**2``.

    Attributes
    ----------
    Ad, Qd, C, P : numpy.ndarray
        Transition matrix, noise covariance, output row and stationary covariance.
    """

    Ad: FloatArray
    Qd: FloatArray
    C: FloatArray
    P: FloatArray


def _int_rn_exp(n: int, h: float) -> float:
    """``integral_0^h r**n exp(-2 r) dr``, accurate also for small ``h``."""
    return math.factorial(n) * float(special.gammainc(n + 1, 2.0 * h)) / 2.0 ** (n + 1)


def dryden_discrete_model(
    component: str, sigma: float, L: float, V: float, dt: float
) -> DrydenDiscreteModel:
    """Exact discretisation of a Dryden forming filter driven by white noise, step ``dt``.

    The transition matrix is ``expm(A dt)`` and the noise covariance
    ``Qd = integral_0^dt expm(A s) B q B^T expm(A^T s) ds``, both in closed form (no
    approximation of the white noise by a held input). See :class:`DrydenDiscreteModel`.

    Parameters
    ----------
    component : {"u", "v", "w"}
        Velocity component.
    sigma : float
        RMS velocity, m/s (>= 0).
    L : float
        Scale length, m (> 0).
    V : float
        Airspeed, m/s (> 0).
    dt : float
        Sample interval, s (> 0).

    Returns
    -------
    DrydenDiscreteModel
    """
    comp = _check_component(component)
    s = check_nonnegative("sigma", sigma)
    length = check_positive("L", L)
    v = check_positive("V", V)
    step = check_positive("dt", dt)
    a = length / v
    h = step / a
    q = _PI
    e = math.exp(-h)
    if comp == "u":
        gain = s * math.sqrt(2.0 * length / (_PI * v))
        ad = np.array([[e]])
        qd = np.array([[(q / a) * _int_rn_exp(0, h)]])
        c = np.array([gain])
        p = np.array([[q / (2.0 * a)]])
    else:
        gain = s * math.sqrt(length / (_PI * v))
        sq3 = math.sqrt(3.0)
        ad = e * np.array([[1.0, 0.0], [h, 1.0]])
        i0, i1, i2 = (_int_rn_exp(n, h) for n in range(3))
        qd = (q / a) * np.array([[i0, i1], [i1, i2]])
        c = gain * np.array([sq3, 1.0 - sq3])
        p = (q / a) * np.array([[0.5, 0.25], [0.25, 0.25]])
    return DrydenDiscreteModel(Ad=ad, Qd=qd, C=c, P=p)


def _sqrt_psd(m: FloatArray) -> FloatArray:
    """A factor ``G`` with ``G G^T = m`` for a symmetric positive semi-definite ``m``."""
    try:
        return np.asarray(linalg.cholesky(m, lower=True), dtype=np.float64)
    except linalg.LinAlgError:
        vals, vecs = np.linalg.eigh(m)
        return np.asarray(vecs * np.sqrt(np.clip(vals, 0.0, None)), dtype=np.float64)


def _simulate_lower_triangular(
    ad: FloatArray, g: FloatArray, x0: FloatArray, noise: FloatArray
) -> FloatArray:
    """States of ``x[k+1] = Ad x[k] + G n[k]`` for a lower-triangular ``Ad``.

    Each state is a first-order recursion driven by the states above it, run with
    :func:`scipy.signal.lfilter` (pole ``Ad[i, i]``), which stays accurate for poles close to
    one. ``noise`` has shape ``(n_states, N - 1)``; the result ``(n_states, N)``.
    """
    n_states, n_steps = noise.shape
    states = np.empty((n_states, n_steps + 1))
    drive_noise = g @ noise
    for i in range(n_states):
        drive = np.empty(n_steps + 1)
        drive[0] = x0[i]
        inp = drive_noise[i].copy()
        for j in range(i):
            if ad[i, j] != 0.0:
                inp += ad[i, j] * states[j, :-1]
        drive[1:] = inp
        states[i] = signal.lfilter([1.0], [1.0, -ad[i, i]], drive)
    return states


# -- sampled turbulence gusts -----------------------------------------------------------------


class _SampledTurbulence(Gust):
    """Common machinery: parameters, sample grid and linear interpolation."""

    _model_code = 0

    def __init__(
        self,
        component: str,
        sigma: float,
        length_m: float,
        airspeed: float,
        duration: float,
        dt: float = 0.01,
        seed: int = 0,
        t_start: float = 0.0,
    ) -> None:
        self.component = _check_component(component)
        self.sigma = check_nonnegative("sigma", sigma)
        self.length_m = check_positive("length_m", length_m)
        self.airspeed = check_positive("airspeed", airspeed)
        self.duration = check_positive("duration", duration)
        self.dt = check_positive("dt", dt)
        self.seed = check_seed("seed", seed)
        self.t_start = check_finite("t_start", t_start)
        if self.dt > self.duration:
            raise GustError(
                f"dt must be <= duration ({self.duration!r} s), got {self.dt!r}", parameter="dt"
            )
        n = int(math.ceil(self.duration / self.dt - 1e-9)) + 1
        if n > _MAX_SAMPLES:
            raise GustError(
                f"duration / dt gives {n} samples, more than the limit {_MAX_SAMPLES}; "
                f"increase dt (got {self.dt!r}) or reduce duration (got {self.duration!r})",
                parameter="dt",
            )
        self.n_samples = n
        rng = np.random.default_rng(
            np.random.SeedSequence(
                self.seed, spawn_key=(self._model_code, _COMPONENTS.index(self.component))
            )
        )
        values = np.asarray(self._generate(rng, n), dtype=np.float64)
        values.setflags(write=False)
        self._values = values
        times = self.t_start + self.dt * np.arange(n, dtype=np.float64)
        times.setflags(write=False)
        self._times = times

    def _generate(self, rng: np.random.Generator, n: int) -> FloatArray:
        raise NotImplementedError

    @property
    def times(self) -> FloatArray:
        """Sample times, s (read-only), ``t_start + k dt`` for ``0 <= k < n_samples``."""
        return self._times

    @property
    def values(self) -> FloatArray:
        """Generated velocity samples, m/s (read-only)."""
        return self._values

    @property
    def t_end(self) -> float:
        """Last sample time, s (``>= t_start + duration``); the gust is zero after it."""
        return float(self._times[-1])

    def breakpoints(self) -> tuple[float, ...]:
        """First and last sample times: the signal is zero outside its record, so it may
        jump there."""
        return (float(self._times[0]), float(self._times[-1]))

    def shortest_feature(self) -> float | None:
        """The sample spacing ``dt``: the signal is linear between samples, so a solver
        step must not cross more than one of them."""
        return self.dt

    def psd(self, omega: ArrayLike) -> Any:
        """Analytic one-sided PSD of this process at ``omega`` (rad/s), (m/s)**2/(rad/s)."""
        raise NotImplementedError

    def _evaluate(self, t: FloatArray) -> FloatArray:
        out = np.interp(t, self._times, self._values)
        outside = (t < self._times[0]) | (t > self._times[-1])
        return np.where(outside, 0.0, out)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(component={self.component!r}, sigma={self.sigma!r}, "
            f"length_m={self.length_m!r}, airspeed={self.airspeed!r}, "
            f"duration={self.duration!r}, dt={self.dt!r}, seed={self.seed!r}, "
            f"t_start={self.t_start!r})"
        )

    @classmethod
    def from_altitude(
        cls,
        component: str,
        altitude_m: float,
        intensity: str | float,
        airspeed: float,
        duration: float,
        dt: float = 0.01,
        seed: int = 0,
        t_start: float = 0.0,
    ) -> Any:
        """Build the turbulence with :func:`low_altitude_parameters` at ``altitude_m``.

        Parameters
        ----------
        component : {"u", "v", "w"}
            Velocity component.
        altitude_m : float
            Altitude, m (``0 < h <= 304.8``).
        intensity : {"light", "moderate", "severe"} or float
            MIL-F-8785C intensity or ``W20`` in m/s.
        airspeed, duration, dt, seed, t_start
            As for the constructor.

        Returns
        -------
        DrydenTurbulence or VonKarmanTurbulence
        """
        params = low_altitude_parameters(altitude_m, intensity)
        return cls(
            component,
            sigma=params.sigma(component),
            length_m=params.length_m(component),
            airspeed=airspeed,
            duration=duration,
            dt=dt,
            seed=seed,
            t_start=t_start,
        )


class DrydenTurbulence(_SampledTurbulence):
    """Dryden turbulence: seeded white noise through the exactly discretised forming filter.

    Forming filters (MIL-F-8785C), ``V`` the airspeed::

        H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
        H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)**2
        H_w(s) = sigma_w sqrt(L_w / (pi V)) (1 + sqrt(3) (L_w / V) s) / (1 + (L_w / V) s)**2

    The series is generated by the exact sampled state-space model
    (:func:`dryden_discrete_model`): the samples have exactly the Dryden autocovariance
    whatever ``dt``, and the state starts from its stationary distribution, so there is no
    start-up transient. Between samples the gust is interpolated linearly; it is zero before
    ``t_start`` and after :attr:`t_end`.

    Parameters
    ----------
    component : {"u", "v", "w"}
        Longitudinal, lateral or vertical gust component.
    sigma : float
        RMS velocity, m/s (>= 0).
    length_m : float
        Scale length ``L``, m (> 0).
    airspeed : float
        Airspeed ``V``, m/s (> 0).
    duration : float
        Length of the generated series, s (> 0).
    dt : float, default 0.01
        Sample interval, s (``0 < dt <= duration``). Choose ``dt`` well below ``L / V``
        and the time scales of the model that uses the gust.
    seed : int, default 0
        Non-negative integer seed. The random stream is derived from ``(seed, model,
        component)``, so the u, v and w components built with one seed are independent.
    t_start : float, default 0.0
        Time of the first sample, s.

    See Also
    --------
    VonKarmanTurbulence, dryden_psd, low_altitude_parameters
    """

    _model_code = 1

    def _generate(self, rng: np.random.Generator, n: int) -> FloatArray:
        model = dryden_discrete_model(
            self.component, self.sigma, self.length_m, self.airspeed, self.dt
        )
        n_states = model.Ad.shape[0]
        z0 = rng.standard_normal(n_states)
        noise = rng.standard_normal((n_states, n - 1))
        x0 = _sqrt_psd(model.P) @ z0
        states = _simulate_lower_triangular(model.Ad, _sqrt_psd(model.Qd), x0, noise)
        return np.asarray(model.C @ states, dtype=np.float64)

    def psd(self, omega: ArrayLike) -> Any:
        """Analytic one-sided Dryden PSD (see :func:`dryden_psd`) at ``omega`` in rad/s."""
        return dryden_psd(self.component, omega, self.sigma, self.length_m, self.airspeed)


class VonKarmanTurbulence(_SampledTurbulence):
    """Von Karman turbulence by spectral synthesis (seeded Gaussian Fourier coefficients).

    With ``N`` samples at ``dt`` the frequencies are ``omega_k = 2 pi k / (N dt)``. Each
    Fourier coefficient ``0 < k < N/2`` is complex Gaussian with
    ``E|X_k|**2 = N**2 Phi(omega_k) d omega / 2`` (``d omega = 2 pi / (N dt)``, ``Phi`` the
    one-sided :func:`von_karman_psd`); the Nyquist coefficient is real with
    ``E X**2 = N**2 Phi d omega``; the mean (k = 0) is zero. ``irfft`` then gives a
    stationary Gaussian series with ``E[x**2] = sum_k Phi(omega_k) d omega``, i.e. the
    spectrum resolved between ``1 / (N dt)`` and the Nyquist frequency ``1 / (2 dt)``: the
    variance misses the (small) parts of ``sigma**2`` outside that band. The synthesised
    series is periodic with period ``N dt`` and its sample mean is exactly zero.

    Between samples the gust is interpolated linearly; it is zero before ``t_start`` and
    after :attr:`t_end`.

    Parameters
    ----------
    component : {"u", "v", "w"}
        Longitudinal, lateral or vertical gust component.
    sigma : float
        RMS velocity, m/s (>= 0).
    length_m : float
        Scale length ``L``, m (> 0).
    airspeed : float
        Airspeed ``V``, m/s (> 0).
    duration : float
        Length of the generated series, s (> 0). Use several ``L / V`` so that the low
        frequencies are represented.
    dt : float, default 0.01
        Sample interval, s (``0 < dt <= duration``).
    seed : int, default 0
        Non-negative integer seed; stream derived from ``(seed, model, component)``.
    t_start : float, default 0.0
        Time of the first sample, s.

    See Also
    --------
    DrydenTurbulence, von_karman_psd, low_altitude_parameters
    """

    _model_code = 2

    def _generate(self, rng: np.random.Generator, n: int) -> FloatArray:
        n_freq = n // 2 + 1
        d_omega = 2.0 * _PI / (n * self.dt)
        omega = d_omega * np.arange(n_freq)
        phi = np.asarray(self.psd(omega), dtype=np.float64)
        re = rng.standard_normal(n_freq)
        im = rng.standard_normal(n_freq)
        coeff = 0.5 * n * np.sqrt(phi * d_omega) * (re + 1j * im)
        coeff[0] = 0.0
        if n % 2 == 0:
            coeff[-1] = n * math.sqrt(float(phi[-1]) * d_omega) * re[-1]
        return np.asarray(sp_fft.irfft(coeff, n=n), dtype=np.float64)

    def psd(self, omega: ArrayLike) -> Any:
        """Analytic one-sided von Karman PSD (see :func:`von_karman_psd`) at ``omega``."""
        return von_karman_psd(self.component, omega, self.sigma, self.length_m, self.airspeed)
