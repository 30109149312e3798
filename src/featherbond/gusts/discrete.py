"""Discrete (deterministic) gusts: step, ramp, rectangular pulse and MIL-F-8785C 1-cosine.

All profiles are zero before ``t_start``, take time in seconds and return m/s. Interval
conventions at the edges are left-closed: a step has its full value at ``t_start`` itself.
"""

from __future__ import annotations

import numpy as np

from ._validation import check_finite, check_positive
from .base import FloatArray, Gust
from .errors import GustError

__all__ = ["StepGust", "RampGust", "PulseGust", "OneMinusCosineGust"]


class StepGust(Gust):
    """A sharp-edged gust: ``V = 0`` for ``t < t_start`` and ``V = amplitude`` from then on.

    Parameters
    ----------
    amplitude : float
        Gust velocity after the step, m/s (finite, any sign).
    t_start : float, default 0.0
        Time of the step, s. ``V(t_start) = amplitude``.
    """

    def __init__(self, amplitude: float, t_start: float = 0.0) -> None:
        self.amplitude = check_finite("amplitude", amplitude)
        self.t_start = check_finite("t_start", t_start)

    def expression(self, t: str = "t") -> str | None:
        return f"if_else({t} < {self.t_start!r}, 0.0, {self.amplitude!r})"

    def breakpoints(self) -> tuple[float, ...]:
        """The step time."""
        return (self.t_start,)

    def _evaluate(self, t: FloatArray) -> FloatArray:
        return np.where(t >= self.t_start, self.amplitude, 0.0)

    def __repr__(self) -> str:
        return f"StepGust(amplitude={self.amplitude!r}, t_start={self.t_start!r})"


class RampGust(Gust):
    """A linear ramp from 0 to ``amplitude`` over ``rise_time``, then held.

    ``V = 0`` for ``t < t_start``, ``V = amplitude (t - t_start) / rise_time`` for
    ``t_start <= t <= t_start + rise_time`` and ``V = amplitude`` afterwards.

    Parameters
    ----------
    amplitude : float
        Final gust velocity, m/s (finite, any sign).
    t_start : float
        Start of the ramp, s.
    rise_time : float
        Duration of the ramp, s (finite, > 0; use :class:`StepGust` for a sharp edge).
    """

    def __init__(self, amplitude: float, t_start: float, rise_time: float) -> None:
        self.amplitude = check_finite("amplitude", amplitude)
        self.t_start = check_finite("t_start", t_start)
        self.rise_time = check_positive("rise_time", rise_time)

    def expression(self, t: str = "t") -> str | None:
        return (f"{self.amplitude!r}*min(max(({t} - {self.t_start!r})/{self.rise_time!r}, 0.0),"
                f" 1.0)")

    def breakpoints(self) -> tuple[float, ...]:
        """Start and end of the ramp (its slope jumps there)."""
        return (self.t_start, self.t_start + self.rise_time)

    def shortest_feature(self) -> float | None:
        """The rise time."""
        return self.rise_time

    def _evaluate(self, t: FloatArray) -> FloatArray:
        frac = np.clip((t - self.t_start) / self.rise_time, 0.0, 1.0)
        return self.amplitude * frac

    def __repr__(self) -> str:
        return (
            f"RampGust(amplitude={self.amplitude!r}, t_start={self.t_start!r}, "
            f"rise_time={self.rise_time!r})"
        )


class PulseGust(Gust):
    """A rectangular pulse: ``V = amplitude`` for ``t_start <= t < t_start + duration``.

    Zero before ``t_start`` and from ``t_start + duration`` on (left-closed, right-open).

    Parameters
    ----------
    amplitude : float
        Pulse height, m/s (finite, any sign).
    t_start : float
        Leading edge, s.
    duration : float
        Pulse width, s (finite, > 0).
    """

    def __init__(self, amplitude: float, t_start: float, duration: float) -> None:
        self.amplitude = check_finite("amplitude", amplitude)
        self.t_start = check_finite("t_start", t_start)
        self.duration = check_positive("duration", duration)

    def expression(self, t: str = "t") -> str | None:
        end = self.t_start + self.duration
        return (f"if_else({t} < {self.t_start!r}, 0.0, "
                f"if_else({t} < {end!r}, {self.amplitude!r}, 0.0))")

    def breakpoints(self) -> tuple[float, ...]:
        """Leading and trailing edges."""
        return (self.t_start, self.t_start + self.duration)

    def shortest_feature(self) -> float | None:
        """The pulse width."""
        return self.duration

    def _evaluate(self, t: FloatArray) -> FloatArray:
        inside = (t >= self.t_start) & (t < self.t_start + self.duration)
        return np.where(inside, self.amplitude, 0.0)

    def __repr__(self) -> str:
        return (
            f"PulseGust(amplitude={self.amplitude!r}, t_start={self.t_start!r}, "
            f"duration={self.duration!r})"
        )


class OneMinusCosineGust(Gust):
    """The MIL-F-8785C discrete gust, ``(Vm/2)(1 - cos(pi x / dm))``, as seen in flight.

    The gust is a frozen spatial profile flown through at constant ``airspeed``; the
    distance flown into it is ``x = airspeed * (t - t_start)`` (m).

    ``hold=True`` (MIL-F-8785C sec. 3.7.5, the default)::

        V = 0                                  x < 0
        V = (Vm/2) (1 - cos(pi x / dm))        0 <= x <= dm
        V = Vm                                 x > dm

    ``hold=False`` (the "full" 1-cosine that returns to zero, total length ``2 dm``)::

        V = 0                                  x < 0
        V = (Vm/2) (1 - cos(2 pi x / (2 dm)))  0 <= x <= 2 dm
        V = 0                                  x > 2 dm

    In both variants ``dm = length_m`` is the distance from gust onset to the peak ``Vm``;
    the full variant peaks at ``x = dm`` and is back to zero at ``x = 2 dm``.

    Parameters
    ----------
    amplitude : float
        Peak gust velocity ``Vm``, m/s (finite, any sign).
    length_m : float
        Gust length ``dm``, m (finite, > 0).
    airspeed : float
        Flight speed through the gust, m/s (finite, > 0).
    t_start : float, default 0.0
        Time the vehicle enters the gust, s.
    hold : bool, default True
        Hold ``Vm`` after ``dm`` (MIL-F-8785C) or return to zero over ``2 dm``.

    References
    ----------
    MIL-F-8785C, *Flying Qualities of Piloted Airplanes*, sec. 3.7.5 (1980).
    """

    def __init__(
        self,
        amplitude: float,
        length_m: float,
        airspeed: float,
        t_start: float = 0.0,
        hold: bool = True,
    ) -> None:
        self.amplitude = check_finite("amplitude", amplitude)
        self.length_m = check_positive("length_m", length_m)
        self.airspeed = check_positive("airspeed", airspeed)
        self.t_start = check_finite("t_start", t_start)
        if not isinstance(hold, (bool, np.bool_)):
            raise GustError(f"hold must be True or False, got {hold!r}", parameter="hold")
        self.hold = bool(hold)

    @property
    def duration(self) -> float:
        """Time (s) from onset to the peak (``hold=True``) or back to zero (``hold=False``)."""
        factor = 1.0 if self.hold else 2.0
        return factor * self.length_m / self.airspeed

    def expression(self, t: str = "t") -> str | None:
        x = f"({self.airspeed!r}*({t} - {self.t_start!r}))"
        dm, vm = self.length_m, self.amplitude
        shape = f"0.5*{vm!r}*(1 - cos({np.pi!r}*{x}/{dm!r}))"
        after = repr(vm) if self.hold else "0.0"
        x_end = dm if self.hold else 2.0 * dm
        return f"if_else({x} < 0.0, 0.0, if_else({x} > {x_end!r}, {after}, {shape}))"

    def breakpoints(self) -> tuple[float, ...]:
        """Onset and the end of the profile (the peak with ``hold``, else back at zero),
        where the slope (with ``hold``) or the curvature jumps."""
        return (self.t_start, self.t_start + self.duration)

    def shortest_feature(self) -> float | None:
        """Time from onset to the peak, ``length_m / airspeed``."""
        return self.length_m / self.airspeed

    def _evaluate(self, t: FloatArray) -> FloatArray:
        x = self.airspeed * (t - self.t_start)
        dm = self.length_m
        vm = self.amplitude
        x_end = dm if self.hold else 2.0 * dm
        xc = np.clip(x, 0.0, x_end)
        v = 0.5 * vm * (1.0 - np.cos(np.pi * xc / dm))
        v = np.where(x < 0.0, 0.0, v)
        if self.hold:
            return np.where(x > dm, vm, v)
        return np.where(x > 2.0 * dm, 0.0, v)

    def __repr__(self) -> str:
        return (
            f"OneMinusCosineGust(amplitude={self.amplitude!r}, length_m={self.length_m!r}, "
            f"airspeed={self.airspeed!r}, t_start={self.t_start!r}, hold={self.hold!r})"
        )
