"""A toy case function that needs no vehicle model: a damped oscillator under a step force.

``m x'' + c x' + k x = F`` for ``t >= 0`` with ``x(0) = x'(0) = 0``. With the static
deflection ``x_s = F / k``, natural frequency ``w_n = sqrt(k / m)`` and damping ratio
``zeta = c / (2 sqrt(k m))``, the peak displacement is

* ``x_s (1 + exp(-zeta pi / sqrt(1 - zeta**2)))`` at ``t = pi / w_d`` if ``zeta < 1``
  (``w_d = w_n sqrt(1 - zeta**2)``),
* ``x_s`` (approached, never exceeded) if ``zeta >= 1``.

It is used by the tests and the benchmark of :mod:`featherbond.studies`; the
``sleep_s``, ``work`` and ``run_log`` parameters let them simulate slow or costly
cases and detect repeated runs.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Mapping
from typing import Any

from featherbond.studies.spec import case_id

__all__ = ["PARAMETERS", "damped_oscillator", "peak_displacement"]

#: Parameters understood by :func:`damped_oscillator`, with their defaults.
PARAMETERS: dict[str, Any] = {
    "mass": 1.0,
    "stiffness": 1.0,
    "damping": 0.1,
    "amplitude": 1.0,
    "sleep_s": 0.0,
    "work": 0.0,
    "run_log": None,
    "seed": None,
}


def peak_displacement(mass: float, stiffness: float, damping: float, amplitude: float) -> float:
    """Analytic peak displacement of the oscillator under a step force.

    Parameters
    ----------
    mass, stiffness, damping, amplitude : float
        ``m > 0``, ``k > 0``, ``c >= 0`` and the step force ``F``.

    Returns
    -------
    float
        The largest displacement reached (its supremum if the system is critically
        damped or overdamped). Signed like ``F``.
    """
    static = amplitude / stiffness
    zeta = damping / (2.0 * math.sqrt(stiffness * mass))
    if zeta >= 1.0:
        return static
    return static * (1.0 + math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta)))


def _log_invocation(path: str, params: Mapping[str, Any]) -> None:
    line = (case_id(params) + "\n").encode("ascii")
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        os.write(fd, line)  # one small O_APPEND write: never interleaved with others
        os.fsync(fd)
    finally:
        os.close(fd)


def _ode_peak(mass: float, stiffness: float, damping: float, amplitude: float,
              periods: float) -> float:
    """Integrate the ODE over ``periods`` natural periods and return the peak found."""
    import numpy as np
    from scipy.integrate import solve_ivp

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], (amplitude - damping * y[1] - stiffness * y[0]) / mass]

    def turning(_t: float, y: np.ndarray) -> float:
        return float(y[1])

    turning.direction = -1  # type: ignore[attr-defined]  # velocity + -> -: a maximum
    horizon = periods * 2.0 * math.pi * math.sqrt(mass / stiffness)
    sol = solve_ivp(rhs, (0.0, horizon), [0.0, 0.0], rtol=1e-9, atol=1e-12, events=turning)
    best = float(np.max(sol.y[0]))
    if sol.y_events and len(sol.y_events[0]):
        best = max(best, float(np.max(sol.y_events[0][:, 0])))
    return best


def damped_oscillator(params: Mapping[str, Any]) -> dict[str, float]:
    """Case function: peak displacement and energy of a damped oscillator under a step.

    Parameters
    ----------
    params : mapping
        ``mass`` (kg, > 0), ``stiffness`` (N/m, > 0), ``damping`` (N s/m, >= 0) and
        ``amplitude`` (the step force, N); defaults in :data:`PARAMETERS`. Optional:

        ``sleep_s``
            Seconds to sleep before computing, to simulate a slow case.
        ``work``
            If > 0, also integrate the ODE numerically with SciPy over that many
            natural periods (a real compute load, about 6 ms per period) and
            return the peak found as ``peak_ode``.
        ``run_log``
            Path of a file to which the case id (:func:`~featherbond.studies.spec.case_id`
            of ``params``) is appended on every invocation, before anything else,
            so that tests can detect a case that was run twice.
        ``seed``
            Ignored; lets a study replicate cases.

    Returns
    -------
    dict of str to float
        ``peak`` (m), ``energy`` (J, spring energy ``k peak**2 / 2`` at the peak),
        ``overshoot`` (``peak / x_s - 1``), ``zeta`` (damping ratio), ``omega_n``
        (rad/s) and, if ``work > 0``, ``peak_ode``.

    Raises
    ------
    ValueError
        If a parameter is unknown or out of range; the message names it.
    """
    unknown = sorted(set(params) - set(PARAMETERS))
    if unknown:
        raise ValueError(f"unknown parameter(s) for damped_oscillator: {', '.join(unknown)}")
    p = {**PARAMETERS, **params}
    if p["run_log"]:
        _log_invocation(str(p["run_log"]), params)
    mass = float(p["mass"])
    stiffness = float(p["stiffness"])
    damping = float(p["damping"])
    amplitude = float(p["amplitude"])
    if not mass > 0.0:
        raise ValueError(f"mass must be positive, got {mass!r}")
    if not stiffness > 0.0:
        raise ValueError(f"stiffness must be positive, got {stiffness!r}")
    if not damping >= 0.0:
        raise ValueError(f"damping must be non-negative, got {damping!r}")
    sleep_s = float(p["sleep_s"])
    if sleep_s < 0.0:
        raise ValueError(f"sleep_s must be non-negative, got {sleep_s!r}")
    if sleep_s:
        time.sleep(sleep_s)

    peak = peak_displacement(mass, stiffness, damping, amplitude)
    static = amplitude / stiffness
    result = {
        "peak": peak,
        "energy": 0.5 * stiffness * peak * peak,
        "overshoot": peak / static - 1.0 if static else 0.0,
        "zeta": damping / (2.0 * math.sqrt(stiffness * mass)),
        "omega_n": math.sqrt(stiffness / mass),
    }
    work = float(p["work"])
    if work > 0.0:
        # linear in F: integrate for |F| so that the maximum found is the peak
        sign = -1.0 if amplitude < 0.0 else 1.0
        result["peak_ode"] = sign * _ode_peak(mass, stiffness, damping, abs(amplitude), work)
    return result
