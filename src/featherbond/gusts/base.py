"""The :class:`Gust` base class and its combinators (delay, scale, sum).

A gust is a scalar velocity signal ``t -> V(t)`` in m/s. All gusts in this package, discrete
profiles and stochastic turbulence alike, derive from :class:`Gust`, so a model only needs to
call ``gust(t)``.
"""

from __future__ import annotations

import numbers
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_finite
from .errors import GustError

__all__ = ["Gust", "ZeroGust", "DelayedGust", "ScaledGust", "SumGust"]

FloatArray = NDArray[np.float64]


class Gust(ABC):
    """Abstract base class of every gust: a velocity signal in m/s as a function of time.

    Subclasses implement :meth:`_evaluate`; users call the gust like a function.

    Notes
    -----
    **Rules a gust follows.** A new gust class must respect these rules, which the rest of
    featherbond relies on:

    1. **Vectorised.** ``gust(t)`` accepts a scalar or a NumPy array of times in seconds and
       returns float64 values of the same shape (a NumPy float64 scalar for scalar input).
       :meth:`_evaluate` always receives a float64 array and must not loop in Python over
       its elements.
    2. **Pure function of t once constructed.** The value depends only on ``t`` and on the
       constructor arguments; evaluating never mutates the gust, never consumes randomness
       and gives the same answer whatever the order or number of calls (ODE solvers call
       back and forth in time). Stored arrays are read-only.
    3. **Reproducible.** Any randomness is drawn once, at construction, from an explicit
       integer ``seed``; the same arguments give a bit-identical signal on every run.
    4. **Units.** Time in seconds, velocity in m/s, lengths in metres, speeds in m/s.
    5. **Zero before its start.** ``V(t) = 0`` for ``t < t_start`` unless the class documents
       otherwise (the first non-zero value may occur at ``t_start`` exactly).
    6. **Bad parameters raise** :class:`~featherbond.gusts.errors.GustError` (a
       :class:`ValueError`) naming the parameter and its value, never ``assert``.
    7. **Picklable.** Plain attributes only (no lambdas), so gusts can be shipped to Dask
       workers.

    **Combinators.** ``g.delayed(tau)`` shifts in time, ``g.scaled(k)`` (or ``k * g``)
    scales the velocity, ``g1 + g2`` adds two gusts, ``g1 - g2`` subtracts, ``-g`` negates
    and ``sum([g1, g2, g3])`` works too.
    """

    def __call__(self, t: ArrayLike) -> Any:
        """Evaluate the gust velocity.

        Parameters
        ----------
        t : float or array_like
            Time(s) in seconds.

        Returns
        -------
        numpy.float64 or numpy.ndarray
            Gust velocity in m/s, float64, with the shape of ``t`` (a NumPy float64 scalar
            when ``t`` is a scalar). A NaN time gives NaN.
        """
        t_arr = np.asarray(t, dtype=np.float64)
        out = np.asarray(self._evaluate(t_arr), dtype=np.float64)
        if out.shape != t_arr.shape:
            out = np.broadcast_to(out, t_arr.shape).copy()
        nan_t = np.isnan(t_arr)
        if nan_t.any():
            out = np.where(nan_t, np.nan, out)
        if out.ndim == 0:
            return np.float64(out)
        return out

    def sample(self, t: ArrayLike) -> FloatArray:
        """Evaluate the gust and always return an array.

        Parameters
        ----------
        t : float or array_like
            Time(s) in seconds.

        Returns
        -------
        numpy.ndarray
            Float64 array of gust velocities in m/s with the shape of ``t`` (0-d for a
            scalar).
        """
        return np.asarray(self(t), dtype=np.float64)

    @abstractmethod
    def _evaluate(self, t: FloatArray) -> FloatArray:
        """Return the velocity (m/s) at the float64 times ``t`` (any shape), vectorised."""

    def expression(self, t: str = "t") -> str | None:
        """The gust as an exact expression of ``t`` in featherbond's expression language
        (``if_else``, ``cos``, ``min``, ...), or ``None`` when it has none (turbulence).

        A simulator uses it instead of sampling the gust, so the solver sees the exact
        signal. It must agree with ``__call__`` everywhere.
        """
        return None

    def breakpoints(self) -> tuple[float, ...]:
        """Times (s) where the velocity or its slope jumps, sorted.

        A simulator restarts its integration at each of them, so a short gust is never
        stepped over. The base class has none.
        """
        return ()

    def shortest_feature(self) -> float | None:
        """The shortest time (s) over which the gust changes, a bound on a solver's step;
        ``None`` when it has no such scale (calm air, a step)."""
        return None

    # -- combinators -------------------------------------------------------------------------

    def delayed(self, tau: float) -> Gust:
        """Return this gust shifted later in time by ``tau`` seconds.

        Parameters
        ----------
        tau : float
            Delay in seconds; the new gust is ``V(t - tau)``. Negative values advance it.

        Returns
        -------
        Gust
        """
        return DelayedGust(self, tau)

    def scaled(self, k: float) -> Gust:
        """Return this gust with its velocity multiplied by the finite factor ``k``.

        Parameters
        ----------
        k : float
            Dimensionless scale factor (may be negative or zero).

        Returns
        -------
        Gust
        """
        return ScaledGust(self, k)

    def __add__(self, other: object) -> Gust:
        if isinstance(other, Gust):
            return SumGust([self, other])
        return NotImplemented

    def __radd__(self, other: object) -> Gust:
        # Lets the builtin ``sum`` (which starts from 0) add gusts.
        if isinstance(other, numbers.Real) and not isinstance(other, bool) and other == 0:
            return self
        if isinstance(other, Gust):
            return SumGust([other, self])
        return NotImplemented

    def __mul__(self, k: object) -> Gust:
        if isinstance(k, numbers.Real) and not isinstance(k, bool):
            return ScaledGust(self, float(k))
        return NotImplemented

    __rmul__ = __mul__

    def __neg__(self) -> Gust:
        return ScaledGust(self, -1.0)

    def __sub__(self, other: object) -> Gust:
        if isinstance(other, Gust):
            return SumGust([self, ScaledGust(other, -1.0)])
        return NotImplemented


class ZeroGust(Gust):
    """The calm-air gust, ``V(t) = 0`` for all t."""

    def _evaluate(self, t: FloatArray) -> FloatArray:
        return np.zeros_like(t)

    def expression(self, t: str = "t") -> str | None:
        return "0.0"

    def __repr__(self) -> str:
        return "ZeroGust()"


class DelayedGust(Gust):
    """``V(t) = gust(t - tau)``: a gust shifted later in time by ``tau`` seconds.

    Parameters
    ----------
    gust : Gust
        The gust to shift.
    tau : float
        Finite delay in seconds (negative advances the gust).
    """

    def __init__(self, gust: Gust, tau: float) -> None:
        if not isinstance(gust, Gust):
            raise GustError(f"gust must be a Gust, got {gust!r}", parameter="gust")
        self.gust = gust
        self.tau = check_finite("tau", tau)

    def _evaluate(self, t: FloatArray) -> FloatArray:
        return self.gust.sample(t - self.tau)

    def expression(self, t: str = "t") -> str | None:
        return self.gust.expression(f"({t} - {self.tau!r})")

    def breakpoints(self) -> tuple[float, ...]:
        return tuple(b + self.tau for b in self.gust.breakpoints())

    def shortest_feature(self) -> float | None:
        return self.gust.shortest_feature()

    def delayed(self, tau: float) -> Gust:
        return DelayedGust(self.gust, self.tau + check_finite("tau", tau))

    def __repr__(self) -> str:
        return f"DelayedGust({self.gust!r}, tau={self.tau!r})"


class ScaledGust(Gust):
    """``V(t) = k * gust(t)``.

    Parameters
    ----------
    gust : Gust
        The gust to scale.
    k : float
        Finite dimensionless factor.
    """

    def __init__(self, gust: Gust, k: float) -> None:
        if not isinstance(gust, Gust):
            raise GustError(f"gust must be a Gust, got {gust!r}", parameter="gust")
        self.gust = gust
        self.k = check_finite("k", k)

    def _evaluate(self, t: FloatArray) -> FloatArray:
        return self.k * self.gust.sample(t)

    def expression(self, t: str = "t") -> str | None:
        inner = self.gust.expression(t)
        return None if inner is None else f"{self.k!r}*({inner})"

    def breakpoints(self) -> tuple[float, ...]:
        return self.gust.breakpoints()

    def shortest_feature(self) -> float | None:
        return self.gust.shortest_feature()

    def __repr__(self) -> str:
        return f"ScaledGust({self.gust!r}, k={self.k!r})"


class SumGust(Gust):
    """``V(t) = sum_i gusts[i](t)``, the superposition of several gusts.

    Parameters
    ----------
    gusts : sequence of Gust
        At least one gust. Nested sums are flattened.
    """

    def __init__(self, gusts: Sequence[Gust]) -> None:
        flat: list[Gust] = []
        for i, g in enumerate(gusts):
            if not isinstance(g, Gust):
                raise GustError(f"gusts[{i}] must be a Gust, got {g!r}", parameter=f"gusts[{i}]")
            flat.extend(g.terms if isinstance(g, SumGust) else [g])
        if not flat:
            raise GustError(
                "gusts must contain at least one Gust, got an empty sequence", parameter="gusts"
            )
        self.terms: tuple[Gust, ...] = tuple(flat)

    def _evaluate(self, t: FloatArray) -> FloatArray:
        total = np.zeros_like(t)
        for g in self.terms:
            total = total + g.sample(t)
        return total

    def expression(self, t: str = "t") -> str | None:
        parts = [g.expression(t) for g in self.terms]
        if any(p is None for p in parts):
            return None
        return " + ".join(f"({p})" for p in parts)

    def breakpoints(self) -> tuple[float, ...]:
        return tuple(sorted({b for g in self.terms for b in g.breakpoints()}))

    def shortest_feature(self) -> float | None:
        feats = [f for f in (g.shortest_feature() for g in self.terms) if f is not None]
        return min(feats) if feats else None

    def __repr__(self) -> str:
        return "SumGust([" + ", ".join(repr(g) for g in self.terms) + "])"
