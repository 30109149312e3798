"""A gust as a field in the world frame, frozen in the air: ``W(x, y, t)``.

Physical picture
----------------
The air carries a vertical wind ``w`` (world z, up) whose pattern is frozen (Taylor's
hypothesis) and drifts with the mean wind ``U`` along world x (0: still air). A vehicle
flying through it meets the wind where its parts are: the field is sampled at each
aerodynamic centre's and each feather station's world position, so a rolled vehicle feels
the vertical gust along its own axes as the attitude dictates, and a station that moves
with the flapping meets the gust at its own place and time.

The pattern comes from a :class:`~featherbond.gusts.base.Gust` given as the signal that a
point flying at ``speed`` along +x from ``x = 0`` at ``t = 0`` meets (so every gust of this
package, discrete or turbulent, makes a field)::

    w(x, y, t) = gust(tau) * mask(y),   tau = (x - U t - tan(sweep) (y - y_ref)) / (speed - U)

``sweep`` tilts the front (the line of constant phase) in the x-y plane; ``mask`` bounds
the field spanwise between ``y_min`` and ``y_max`` with edges smoothed over ``edge`` metres
(``tanh``), which is how the paper's one-wing gust becomes a field: the gust covers the
right side (``y < 0``) only.
"""

from __future__ import annotations

import hashlib
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import check_finite, check_nonnegative, check_positive
from .base import Gust
from .errors import GustError

__all__ = ["GustField"]


class GustField:
    """A frozen world-frame vertical gust field built from a gust profile.

    Parameters
    ----------
    gust : Gust
        The signal met by a point flying at ``speed`` along +x from x = 0 at t = 0, m/s.
    speed : float
        That point's ground speed, m/s (> U): it maps the profile's time onto distance.
    convection : float, default 0
        Mean wind along world x that carries the frozen pattern, m/s.
    sweep_deg : float, default 0
        Angle of the front to the world y axis, degrees (``|sweep| < 90``).
    y_min, y_max : float, default -inf, inf
        Spanwise extent of the field (world y, m).
    edge : float, default 0.01
        Width of the smoothed spanwise edges, m (> 0 where an extent is finite).
    y_ref : float, default 0
        World y where a swept front meets the profile's own phase, m.

    Examples
    --------
    >>> from featherbond.gusts import GustField, OneMinusCosineGust
    >>> f = GustField(OneMinusCosineGust(25.0, 1.0, 5.0, t_start=0.5), speed=5.0, y_max=0.0)
    >>> round(float(f(2.5 + 0.5, -0.5, 0.1)), 6)   # tau = 0.6: halfway up the gust, right side
    12.5
    """

    def __init__(self, gust: Gust, speed: float, *, convection: float = 0.0,
                 sweep_deg: float = 0.0, y_min: float = -math.inf, y_max: float = math.inf,
                 edge: float = 0.01, y_ref: float = 0.0) -> None:
        if not isinstance(gust, Gust):
            raise GustError(f"gust must be a Gust, got {gust!r}", parameter="gust")
        self.gust = gust
        self.speed = check_positive("speed", speed)
        self.convection = check_finite("convection", convection)
        if not self.speed > self.convection:
            raise GustError(f"speed = {speed!r} must exceed the convection {convection!r}: "
                            "otherwise the vehicle never meets the pattern", parameter="speed")
        self.sweep_deg = check_finite("sweep_deg", sweep_deg)
        if not abs(self.sweep_deg) < 90.0:
            raise GustError(f"sweep_deg = {sweep_deg!r} must be within (-90, 90)",
                            parameter="sweep_deg")
        for nm, val in (("y_min", y_min), ("y_max", y_max)):
            if math.isnan(float(val)):
                raise GustError(f"{nm} = {val!r} is not a number", parameter=nm)
        self.y_min, self.y_max = float(y_min), float(y_max)
        if not self.y_min < self.y_max:
            raise GustError(f"y_min = {y_min!r} must be below y_max = {y_max!r}",
                            parameter="y_min")
        self.edge = check_nonnegative("edge", edge)
        if self.edge == 0 and (math.isfinite(self.y_min) or math.isfinite(self.y_max)):
            raise GustError("edge must be > 0 where the field has a spanwise edge",
                            parameter="edge")
        self.y_ref = check_finite("y_ref", y_ref)

    # -- the field ----------------------------------------------------------------------
    def _tau(self, x: Any, y: Any, t: Any) -> Any:
        tan = math.tan(math.radians(self.sweep_deg))
        return (x - self.convection * t - tan * (y - self.y_ref)) / (self.speed - self.convection)

    def _mask(self, y: Any, tanh: Any) -> Any:
        m = 1.0
        if math.isfinite(self.y_min):
            m = m * 0.5 * (1.0 + tanh((y - self.y_min) / self.edge))
        if math.isfinite(self.y_max):
            m = m * 0.5 * (1.0 + tanh((self.y_max - y) / self.edge))
        return m

    def __call__(self, x: ArrayLike, y: ArrayLike, t: ArrayLike) -> Any:
        """The vertical wind (m/s) at world ``(x, y)`` and time ``t`` (broadcast)."""
        xa, ya, ta = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float),
                                         np.asarray(t, float))
        return self.gust(self._tau(xa, ya, ta)) * self._mask(ya, np.tanh)

    def casadi(self, x: Any, y: Any, t: Any) -> Any:
        """The same as a CasADi expression of symbolic ``x``, ``y``, ``t``: the gust's exact
        expression where it has one, else a linear interpolant of its samples."""
        import casadi as ca

        from ..bondgraph.expr import casadi_backend, parse

        tau = self._tau(x, y, t)
        text = self.gust.expression("tau")
        if text is not None:
            w = parse(text, where=f"gust field {self.gust!r}").evaluate(
                lambda _n: tau, casadi_backend())
        else:
            times, values = self._samples()
            # the name carries a digest of the samples: a simulator that keys its prepared
            # equations on the expression's text (the engine does) must not take one seed's
            # interpolant for another's
            digest = hashlib.sha1(np.ascontiguousarray(times).tobytes()
                                  + np.ascontiguousarray(values).tobytes()).hexdigest()[:16]
            w = ca.interpolant(f"gust_field_{digest}", "linear", [times], values)(tau)
        return w * self._mask(y, ca.tanh)

    def _samples(self) -> tuple[np.ndarray, np.ndarray]:
        times = getattr(self.gust, "times", None)
        if times is not None:
            tt = np.concatenate([[times[0] - 1.0], np.asarray(times), [times[-1] + 1.0]])
        else:
            bps = self.gust.breakpoints()
            feat = self.gust.shortest_feature() or 0.01
            lo = min(bps, default=0.0) - 1.0
            hi = max(bps, default=10.0) + 1.0
            tt = np.arange(lo, hi + feat / 20, feat / 20)
        return tt, np.asarray(self.gust(tt), dtype=float)

    # -- what a simulator needs -----------------------------------------------------------
    def time_breakpoints(self, x0: float = 0.0, y: float = 0.0,
                         jumps_only: bool = False) -> tuple[float, ...]:
        """The profile's breakpoints as met by a point at ``(x0 + speed t, y)``: the times a
        simulator restarts at (approximate for a point that does not fly at ``speed``).

        ``jumps_only`` keeps those where the wind itself jumps (a step, a pulse's edges):
        where only its slope or curvature changes (the 1-cosine's ends), a bounded solver
        step is enough and a restart only costs time.
        """
        shift = self._tau(x0, y, 0.0)
        out = []
        for b in self.gust.breakpoints():
            if jumps_only:
                eps = 1e-9 * max(1.0, abs(b))
                before, after = (float(self.gust(b - eps)), float(self.gust(b + eps)))
                scale = max(1.0, abs(before), abs(after))
                if abs(after - before) <= 1e-6 * scale:
                    continue
            out.append(float(b - shift))
        return tuple(out)

    def max_step(self) -> float | None:
        """A solver step bound: half the profile's shortest feature (s), or ``None``."""
        f = self.gust.shortest_feature()
        return None if f is None else 0.5 * f

    def __repr__(self) -> str:
        return (f"GustField({self.gust!r}, speed={self.speed!r}, convection="
                f"{self.convection!r}, sweep_deg={self.sweep_deg!r}, y_min={self.y_min!r}, "
                f"y_max={self.y_max!r}, edge={self.edge!r})")
