"""Gust and turbulence signals for featherbond models.

Every signal is a :class:`Gust`: call it with a time (s, scalar or array) to get a velocity
(m/s). Gusts combine with ``g.delayed(tau)``, ``g.scaled(k)`` and ``g1 + g2``.

* Discrete gusts (:mod:`featherbond.gusts.discrete`): :class:`StepGust`, :class:`RampGust`,
  :class:`PulseGust`, :class:`OneMinusCosineGust` (MIL-F-8785C).
* Turbulence (:mod:`featherbond.gusts.turbulence`): :class:`DrydenTurbulence`,
  :class:`VonKarmanTurbulence`, the analytic spectra :func:`dryden_psd` and
  :func:`von_karman_psd`, and the MIL-F-8785C low-altitude scale lengths and intensities
  :func:`low_altitude_parameters`.
* :class:`SpanwiseFront` (:mod:`featherbond.gusts.front`): one gust hitting spanwise
  stations in turn.
* :class:`GustField` (:mod:`featherbond.gusts.field`): a gust as a frozen world-frame
  field ``w(x, y, t)``, sampled by a vehicle where its parts are.
* :func:`make_gust`: build any of these from a plain dict (model files, sweep specs).

This layer depends only on NumPy and SciPy. See ``docs/gusts.md`` for formulas, units and
conventions.
"""

from __future__ import annotations

from .base import DelayedGust, Gust, ScaledGust, SumGust, ZeroGust
from .discrete import OneMinusCosineGust, PulseGust, RampGust, StepGust
from .errors import GustError
from .field import GustField
from .front import SpanwiseFront
from .registry import gust_kinds, make_gust, register_gust_kind
from .turbulence import (
    W20_MPS,
    DrydenTurbulence,
    LowAltitudeParameters,
    VonKarmanTurbulence,
    dryden_psd,
    low_altitude_parameters,
    von_karman_psd,
)

__all__ = [
    "Gust",
    "ZeroGust",
    "DelayedGust",
    "ScaledGust",
    "SumGust",
    "GustError",
    "StepGust",
    "RampGust",
    "PulseGust",
    "OneMinusCosineGust",
    "DrydenTurbulence",
    "VonKarmanTurbulence",
    "LowAltitudeParameters",
    "low_altitude_parameters",
    "dryden_psd",
    "von_karman_psd",
    "W20_MPS",
    "SpanwiseFront",
    "GustField",
    "make_gust",
    "gust_kinds",
    "register_gust_kind",
]
