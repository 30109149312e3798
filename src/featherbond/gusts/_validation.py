"""Parameter checks shared by the gust classes (internal).

Every check raises :class:`~featherbond.gusts.errors.GustError` with a message that names the
parameter and repeats the offending value, e.g. ``"length_m must be > 0, got -3.0"``.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

from .errors import GustError

__all__ = [
    "as_real",
    "check_finite",
    "check_positive",
    "check_nonnegative",
    "check_seed",
]


def as_real(name: str, value: Any) -> float:
    """Convert ``value`` to ``float`` or raise a :class:`GustError` naming ``name``.

    Booleans and non-real objects (strings, complex numbers, ``None``) are rejected.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise GustError(f"{name} must be a real number, got {value!r}", parameter=name)
    return float(value)


def check_finite(name: str, value: Any) -> float:
    """Return ``value`` as a finite float; reject NaN and infinities."""
    x = as_real(name, value)
    if not math.isfinite(x):
        raise GustError(f"{name} must be finite, got {x!r}", parameter=name)
    return x


def check_positive(name: str, value: Any, *, allow_inf: bool = False) -> float:
    """Return ``value`` as a float that is ``> 0`` (and finite unless ``allow_inf``)."""
    x = as_real(name, value)
    if math.isnan(x) or x <= 0.0 or (math.isinf(x) and not allow_inf):
        bound = "> 0" if allow_inf else "finite and > 0"
        raise GustError(f"{name} must be {bound}, got {x!r}", parameter=name)
    return x


def check_nonnegative(name: str, value: Any) -> float:
    """Return ``value`` as a finite float that is ``>= 0``."""
    x = as_real(name, value)
    if not math.isfinite(x) or x < 0.0:
        raise GustError(f"{name} must be finite and >= 0, got {x!r}", parameter=name)
    return x


def check_seed(name: str, value: Any) -> int:
    """Return ``value`` as a non-negative Python ``int`` (a reproducible random seed)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise GustError(f"{name} must be a non-negative integer, got {value!r}", parameter=name)
    seed = int(value)
    if seed < 0:
        raise GustError(f"{name} must be a non-negative integer, got {seed!r}", parameter=name)
    return seed
