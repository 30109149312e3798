"""Shared, standard-library-only helpers for the benchmark workers.

Every worker (one per stack) is started by ``benchmarks/run.py`` in a fresh subprocess for
one (stack, N, repeat) measurement.  It reports on stdout with lines that start with
:data:`TAG` followed by one JSON object, so that whatever else a library prints (warnings,
banners) never confuses the parent:

``{"event": "phase", "phase": "build", "seconds": 0.01}``
    one line as soon as each phase is done (the parent applies its timeout per phase);
``{"event": "result", ...}``
    the last line, with all phase times, the peak RSS and a fingerprint of the final state.

This module must stay importable by the BondGraphTools venv too (no numpy, no featherbond).
"""

from __future__ import annotations

import json
import os
import resource
import sys
import time
from collections.abc import Iterable

TAG = "BENCH "

# The chain every stack builds (see benchmarks/README.md, "The chain").
MASS = 1.0
STIFFNESS = 1.0
DAMPING = 0.1
FORCE = 1.0
T_END = 10.0
N_OUT = 201  # output grid 0, 0.05, ..., 10
RTOL = 1e-6
ATOL = 1e-9

PHASES = ("build", "derive", "compile", "simulate", "repeat")
#: how many further runs the "repeat" phase takes the median of
REPEAT_CALLS = 5


def single_thread() -> None:
    """Pin BLAS/OpenMP to one thread (the parent also sets these in the environment)."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def emit(obj: dict) -> None:
    """Write one tagged JSON line on stdout and flush it."""
    sys.stdout.write(TAG + json.dumps(obj) + "\n")
    sys.stdout.flush()


def peak_rss_mib() -> float:
    """Peak resident set size of this process so far, in MiB (Linux reports KiB)."""
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    if sys.platform == "darwin":  # bytes there
        return kib / 2**20
    return kib / 1024.0


class Timer:
    """Time named phases, emitting a ``phase`` line after each one."""

    def __init__(self) -> None:
        self.seconds: dict[str, float | None] = {p: None for p in PHASES}
        self.cpu_seconds: dict[str, float | None] = {p: None for p in PHASES}
        self.notes: list[str] = []
        self._t0 = 0.0
        self._c0 = 0.0
        self._phase = ""

    def start(self, phase: str) -> None:
        self._phase = phase
        emit({"event": "start", "phase": phase})
        self._c0 = time.process_time()
        self._t0 = time.perf_counter()

    def stop(self) -> float:
        dt = time.perf_counter() - self._t0
        self.cpu_seconds[self._phase] = time.process_time() - self._c0
        self.seconds[self._phase] = dt
        emit({"event": "phase", "phase": self._phase, "seconds": dt})
        return dt

    def repeat(self, phase: str, fn, calls: int = REPEAT_CALLS) -> float:
        """Time ``fn()`` ``calls`` times and record the median (wall and CPU) as ``phase``."""
        emit({"event": "start", "phase": phase})
        wall, cpu = [], []
        for _ in range(calls):
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        med = sorted(wall)[len(wall) // 2]
        self.seconds[phase] = med
        self.cpu_seconds[phase] = sorted(cpu)[len(cpu) // 2]
        emit({"event": "phase", "phase": phase, "seconds": med})
        return med


def fingerprint(values: Iterable[float]) -> list[float]:
    """Order- and sign-independent summary of a final state vector.

    Stacks number and orient their states differently (momenta first or interleaved, a
    spring's displacement measured one way or the other), so the parent compares the sorted
    absolute values of the state at t = T_END.
    """
    return sorted(abs(float(v)) for v in values)


def result(stack: str, n: int, states: int, timer: Timer, *, status: str = "ok",
           final_state: Iterable[float] | None = None, **extra) -> None:
    """Emit the final ``result`` line."""
    out = {
        "event": "result",
        "stack": stack,
        "n": n,
        "states": states,
        "seconds": timer.seconds,
        "cpu_seconds": timer.cpu_seconds,
        "peak_mib": peak_rss_mib(),
        "status": status,
        "notes": timer.notes,
    }
    if final_state is not None:
        out["fingerprint"] = fingerprint(final_state)
    out.update(extra)
    emit(out)
