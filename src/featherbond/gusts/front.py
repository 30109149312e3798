"""A gust front sweeping along the span, so that stations (feathers) are hit in turn.

Physical picture
----------------
The gust field is frozen and bounded by a straight front. As the vehicle flies into an
oblique front, the line where the front meets the wing moves along the span at the
**spanwise trace speed** ``c`` (m/s): station ``y_i`` meets the gust
``(y_i - origin) / c`` seconds after the station at ``origin``.

For a vehicle flying at airspeed ``V`` into a front whose line makes the angle ``Lambda`` with
the span axis (``Lambda = 0``: front parallel to the span, every station hit at once), the
trace speed is ``c = V / tan(Lambda)``; at ``Lambda = 45 deg`` it equals the flight speed.
:meth:`SpanwiseFront.from_oblique_front` builds the front from ``V`` and ``Lambda``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_real, check_finite, check_positive
from .base import FloatArray, Gust
from .errors import GustError

__all__ = ["SpanwiseFront"]


class SpanwiseFront:
    """One gust seen by a row of spanwise stations, delayed by ``(y_i - origin) / speed``.

    Parameters
    ----------
    gust : Gust
        The gust met by the station at ``origin_m`` (undelayed).
    positions_m : sequence of float
        Spanwise station positions ``y_i``, m (finite; any order, repeats allowed).
    speed : float
        Spanwise trace speed of the front, m/s, non-zero. Positive: the front moves towards
        +y (stations with ``y_i > origin_m`` are hit later); negative: towards -y.
        ``math.inf`` hits every station at once. See the module docstring for the relation
        to the flight speed and front angle.
    origin_m : float, default 0.0
        Spanwise position hit at the gust's own time, m. Stations on the far side of the
        origin from the direction of travel get a negative delay (they are hit earlier).

    Attributes
    ----------
    delays : numpy.ndarray
        Delay of each station, s, ``(y_i - origin_m) / speed`` (read-only).

    Examples
    --------
    >>> from featherbond.gusts import OneMinusCosineGust, SpanwiseFront
    >>> front = SpanwiseFront(OneMinusCosineGust(2.0, 1.0, 5.0), [0.0, 0.1, 0.2], speed=5.0)
    >>> [float(d) for d in front.delays]
    [0.0, 0.02, 0.04]
    """

    def __init__(
        self,
        gust: Gust,
        positions_m: ArrayLike,
        speed: float,
        origin_m: float = 0.0,
    ) -> None:
        if not isinstance(gust, Gust):
            raise GustError(f"gust must be a Gust, got {gust!r}", parameter="gust")
        try:
            pos = np.array(positions_m, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise GustError(
                f"positions_m must be a sequence of numbers, got {positions_m!r}",
                parameter="positions_m",
            ) from exc
        if pos.size == 0:
            raise GustError(
                "positions_m must contain at least one station, got none", parameter="positions_m"
            )
        if not np.all(np.isfinite(pos)):
            raise GustError(
                f"positions_m must all be finite, got {pos.tolist()!r}", parameter="positions_m"
            )
        c = as_real("speed", speed)
        if math.isnan(c) or c == 0.0:
            raise GustError(
                f"speed must be non-zero (use math.inf for no delay), got {c!r}", parameter="speed"
            )
        self.gust = gust
        self.speed = c
        self.origin_m = check_finite("origin_m", origin_m)
        pos.setflags(write=False)
        self.positions_m: FloatArray = pos
        delays = (pos - self.origin_m) / c
        delays = delays + 0.0  # turn -0.0 into 0.0
        delays.setflags(write=False)
        self.delays: FloatArray = delays
        self._gusts = [gust.delayed(float(tau)) for tau in delays]

    @classmethod
    def from_oblique_front(
        cls,
        gust: Gust,
        positions_m: ArrayLike,
        airspeed: float,
        angle_deg: float,
        origin_m: float = 0.0,
    ) -> SpanwiseFront:
        """Front met at airspeed ``V``, its line at ``angle_deg`` to the span axis.

        The trace speed is ``V / tan(angle)``: ``angle_deg = 0`` (front parallel to the
        span) hits all stations at once, ``45`` gives ``speed = V``, and a negative angle
        sweeps towards -y.

        Parameters
        ----------
        gust : Gust
            Gust met at ``origin_m``.
        positions_m : sequence of float
            Station positions, m.
        airspeed : float
            Flight speed, m/s (> 0).
        angle_deg : float
            Angle between the front line and the span axis, degrees, ``-90 < angle < 90``.
        origin_m : float, default 0.0
            Spanwise position with zero delay, m.

        Returns
        -------
        SpanwiseFront
        """
        v = check_positive("airspeed", airspeed)
        ang = check_finite("angle_deg", angle_deg)
        if not -90.0 < ang < 90.0:
            raise GustError(
                f"angle_deg must be strictly between -90 and 90, got {ang!r}", parameter="angle_deg"
            )
        tan = math.tan(math.radians(ang))
        speed = math.inf if tan == 0.0 else v / tan
        return cls(gust, positions_m, speed, origin_m)

    def __len__(self) -> int:
        return len(self._gusts)

    def __iter__(self) -> Iterator[Gust]:
        return iter(list(self._gusts))

    def at(self, i: int) -> Gust:
        """The gust seen by station ``i`` (the base gust delayed by ``delays[i]``).

        Parameters
        ----------
        i : int
            Station index (negative indices count from the end).

        Returns
        -------
        Gust
        """
        n = len(self._gusts)
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not -n <= i < n:
            raise GustError(
                f"i must be an integer station index in [0, {n}), got {i!r}", parameter="i"
            )
        return self._gusts[int(i)]

    def all(self) -> list[Gust]:
        """The gusts seen by all stations, in the order of ``positions_m`` (a new list)."""
        return list(self._gusts)

    def sample(self, t: ArrayLike) -> FloatArray:
        """Velocities of all stations, shape ``(n_stations, *np.shape(t))``, m/s."""
        return np.stack([g.sample(t) for g in self._gusts])

    def __repr__(self) -> str:
        return (
            f"SpanwiseFront({self.gust!r}, positions_m={self.positions_m.tolist()!r}, "
            f"speed={self.speed!r}, origin_m={self.origin_m!r})"
        )

    def __getitem__(self, i: int) -> Gust:
        return self.at(i)
