"""Linear facts of each design: stability (continuous and at the sample rate), margins,
costs, H2 norms, and robustness to the aerodynamic lift slope and the feather parameters.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import scipy.linalg as sl

from .closedloop import DigitalController
from .design import Design, closed_loop, closed_loop_max_real, lqr_cost, margins
from .errors import ControlDesignError
from .plant import DesignPlant, design_plant

#: the feather parameters of the robustness study (vehicle-file names)
FEATHER_PARAMETERS = ("feather.coil_stiffness", "feather.coil_force_constant",
                      "feather.area_fraction", "feather.flap_mass")
PERTURBATION = 0.3


def sampled_max_abs(plant: DesignPlant, d: Design, s: float = 1.0) -> float:
    """Spectral radius of the sampled-data closed loop: the plant discretized exactly
    (zero-order hold at the controller's period) with the digital controller as it runs
    (:class:`~featherbond.control.closedloop.DigitalController`: the command from the
    estimate before the sample, the outputs read with the command held before it, so the
    states are ``[x, x^, u_prev]``); below 1 is stable."""
    T = plant.spec.period
    n, m = plant.Bu.shape
    big = sl.expm(np.block([[plant.A, plant.Bu], [np.zeros((m, n + m))]]) * T)
    phi_p, gam_p = big[:n, :n], big[:n, n:]
    c = DigitalController(plant, d)
    K = d.gain(s)
    rows = [np.hstack([phi_p, -gam_p @ K, np.zeros((n, m))]),
            np.hstack([c.gy @ plant.Cy, c.phi - c.gu @ K, c.gy @ plant.Dyu]),
            np.hstack([np.zeros((m, n)), -K, np.zeros((m, m))])]
    return float(np.max(np.abs(np.linalg.eigvals(np.vstack(rows)))))


def linear_facts(plant: DesignPlant, designs: Mapping[str, Design]) -> dict[str, Any]:
    """Per design (and ``passive``): ``closed_loop_max_real``, ``sampled_max_abs``,
    ``margins``, ``lqr_cost`` (from a unit gust impulse ``x0 = Bw``, 20 s horizon,
    full-state regulator; the passive vehicle's over the same horizon), and the designs'
    own information (H2 norms)."""
    x0 = plant.Bw.ravel()
    out: dict[str, Any] = {"passive": {
        "closed_loop_max_real": closed_loop_max_real(plant, None),
        "sampled_max_abs": float(np.max(np.abs(np.linalg.eigvals(
            sl.expm(plant.A * plant.spec.period))))),
        "margins": None, "lqr_cost": lqr_cost(plant, x0, None)}}
    for name, d in designs.items():
        sched = (0.0, 1.0) if d.K_low is not None else (1.0,)
        facts: dict[str, Any] = {
            "closed_loop_max_real": closed_loop_max_real(plant, d),
            "sampled_max_abs": max(sampled_max_abs(plant, d, s) for s in sched),
            "margins": margins(plant, d, 1.0),
            "lqr_cost": lqr_cost(plant, x0, d),
        }
        if d.K_low is not None:
            facts["margins_low_gust"] = margins(plant, d, 0.0)
        for k in ("h2_norm_observer", "h2_norm_h2syn"):
            if k in d.info:
                facts[k] = d.info[k]
        if name == "lqr" and "P" in d.info:
            facts["lqr_cost_riccati"] = float(x0 @ d.info["P"] @ x0)
        out[name] = facts
    return out


def robustness(plant: DesignPlant, designs: Mapping[str, Design],
               cases: Sequence[tuple[str, Mapping[str, float], Any]] | None = None
               ) -> list[dict[str, Any]]:
    """The nominal designs on perturbed plants: each feather parameter of
    :data:`FEATHER_PARAMETERS` and the wing's lift slope at ``1 +- 30 %``; per case the
    closed-loop largest real part of every design (and the passive vehicle), and ``at``:
    the perturbed vehicle's own trim, or, when it has none at the design speed, the
    nominal trim's state (the perturbed dynamics about the nominal flight condition).

    ``cases``: ``(label, vehicle-file overrides, flight geometry or None)``; default the
    study above (the wing's lift slope through ``FlightGeometry.lift_slope_scale``).
    """
    if cases is None:
        cases = default_cases(plant)
    rows = []
    for label, over, geom in cases:
        row: dict[str, Any] = {"case": label, "at": "own trim"}
        try:
            pert = design_plant(plant.spec, overrides=dict(over), geom=geom)
        except ControlDesignError as exc:
            # no glide at this speed (e.g. a lower lift slope stalls): the perturbed
            # vehicle's dynamics about the nominal trim's state instead, said so
            try:
                pert = design_plant(plant.spec, overrides=dict(over), geom=geom,
                                    at=plant.trim)
            except ControlDesignError as exc2:
                row["error"] = f"{exc}; at the nominal trim: {exc2}"
                rows.append(row)
                continue
            row["at"] = f"the nominal trim's state (own trim: {exc})"
        row["passive"] = float(np.max(np.real(np.linalg.eigvals(pert.A))))
        for name, d in designs.items():
            row[name] = max(float(np.max(np.real(np.linalg.eigvals(closed_loop(pert, d, s))))
                                   ) for s in ((0.0, 1.0) if d.K_low is not None else (1.0,)))
        rows.append(row)
    return rows


def default_cases(plant: DesignPlant) -> list[tuple[str, dict[str, float], Any]]:
    """The robustness study's perturbations (see :func:`robustness`)."""
    p = plant.vehicle.params
    cases: list[tuple[str, dict[str, float], Any]] = []
    for name in FEATHER_PARAMETERS:
        for f in (1 - PERTURBATION, 1 + PERTURBATION):
            cases.append((f"{name} x{f:.1f}", {name: p[name] * f}, None))
    geom = plant.vehicle.geom
    for f in (1 - PERTURBATION, 1 + PERTURBATION):
        cases.append((f"wing lift slope x{f:.1f}", {},
                      dataclasses.replace(geom, lift_slope_scale=f)))
    return cases


def finite(x: Any) -> Any:
    """JSON-safe: non-finite floats as strings ``"inf"``/``"nan"``."""
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite(v) for v in x]
    if isinstance(x, np.floating):
        return finite(float(x))
    return x
