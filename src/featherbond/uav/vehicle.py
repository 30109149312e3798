"""The assembled flapping-wing UAV: body, two motors, two mechanisms, two wings and the
GMS (N feathers per wing), its equations derived by the engine from the graph.

Names: instances ``body``, ``motor_l``/``motor_r``, ``mech_l``/``mech_r``, ``wing_l``/
``wing_r`` and feathers ``wing_r.f1`` ... Inputs (B's columns): controllable ``motor_*.V``
(the paper's two Se), ``wing_*.f*.i_cmd`` (MSf) and ``wing_*.f*.F_link`` (MSe);
disturbances ``wing_*.gust`` and ``wing_*.f*.gust`` (the paper's Sf).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bondgraph import BondGraph, CompiledModel, compile_model, derive, linearize, simulate
from ..bondgraph.equations import EquationSystem
from ..bondgraph.errors import ParameterError
from ..bondgraph.linearize import LinearModel
from ..bondgraph.simulate import SimulationResult
from .body import body
from .mechanism import mechanism
from .motor import motor
from .params import VehicleParameters
from .wing import wing

SIDES = (("l", 1), ("r", -1))


def build_vehicle(params: VehicleParameters | None = None, feathers_per_wing: int = 8) -> BondGraph:
    """The whole vehicle as one bond graph (``feathers_per_wing = 0``: without GMS)."""
    if feathers_per_wing < 0 or int(feathers_per_wing) != feathers_per_wing:
        raise ParameterError(f"feathers_per_wing = {feathers_per_wing!r} must be a whole "
                             f"number >= 0", parameter="feathers_per_wing")
    p = params or VehicleParameters.load()
    g = BondGraph("fuav", doc=__doc__ or "")
    g.add(body(p), name="body")
    mdef, kdef = motor(p), mechanism(p)
    for s, _ in SIDES:
        g.add(mdef, name=f"motor_{s}")
    for s, _ in SIDES:
        g.add(kdef, name=f"mech_{s}")
    for s, sign in SIDES:
        g.add(wing(p, sign, feathers_per_wing), name=f"wing_{s}",
              params={"theta": f"mech_{s}.theta"})
    for s, _ in SIDES:
        g.connect(f"motor_{s}.out", f"mech_{s}.in", name=f"drive_{s}")
        g.connect(f"mech_{s}.wing", f"wing_{s}.hinge", name=f"hinge_{s}")
        g.connect(f"wing_{s}.heave", "body.heave", name=f"heave_{s}")
        g.connect(f"wing_{s}.roll", "body.roll", name=f"roll_{s}")
    return g


@dataclass
class Vehicle:
    """A derived and compiled vehicle, with its input groups and timing of each stage."""

    params: VehicleParameters
    feathers_per_wing: int
    graph: BondGraph
    system: EquationSystem
    model: CompiledModel
    timings: dict[str, float] = field(default_factory=dict)

    @classmethod
    def build(cls, params: VehicleParameters | None = None, feathers_per_wing: int = 8,
              overrides: Mapping[str, float] | None = None) -> Vehicle:
        p = params or VehicleParameters.load()
        if overrides:
            p = p.override(overrides)
        t0 = time.perf_counter()
        g = build_vehicle(p, feathers_per_wing)
        t1 = time.perf_counter()
        s = derive(g)
        t2 = time.perf_counter()
        m = compile_model(s)
        t3 = time.perf_counter()
        return cls(p, feathers_per_wing, g, s, m,
                   {"build": t1 - t0, "derive": t2 - t1, "compile": t3 - t2})

    # -- names --------------------------------------------------------------------------
    def feather_names(self, side: str = "r") -> list[str]:
        return [f"wing_{side}.f{i}" for i in range(1, self.feathers_per_wing + 1)]

    @property
    def controllable_inputs(self) -> list[str]:
        """The paper's 34 (at 8 per wing): 2 motor voltages, N MSf and N MSe per wing."""
        names = [f"motor_{s}.V" for s, _ in SIDES]
        for s, _ in SIDES:
            names += [f"{f}.i_cmd" for f in self.feather_names(s)]
        for s, _ in SIDES:
            names += [f"{f}.F_link" for f in self.feather_names(s)]
        return names

    @property
    def disturbance_inputs(self) -> list[str]:
        names = [f"wing_{s}.gust" for s, _ in SIDES]
        for s, _ in SIDES:
            names += [f"{f}.gust" for f in self.feather_names(s)]
        return names

    @property
    def conjugate_outputs(self) -> list[str]:
        """The power-conjugate outputs of the controllable inputs (motor currents, coil
        drive voltages, linkage velocities): C of the paper's size, 34 x n at 8 per wing."""
        names = [f"motor_{s}.current" for s, _ in SIDES]
        for s, _ in SIDES:
            names += [f"{f}.drive_voltage" for f in self.feather_names(s)]
        for s, _ in SIDES:
            names += [f"{f}.linkage_velocity" for f in self.feather_names(s)]
        return names

    def atol(self, base: float = 1e-9) -> np.ndarray:
        """Per-state absolute tolerances: PZT charges (~1e-11 C) get ``base * 1e-6``."""
        tol = np.full(self.system.n_states, base)
        for i, s in enumerate(self.system.states):
            if s.endswith("pzt_cap"):
                tol[i] = base * 1e-6
        return tol

    # -- scenarios ----------------------------------------------------------------------
    def gust_inputs(self, gust: Any, side: str = "r", feathers: Sequence[int] | str = "all",
                    wing_load: bool = True) -> dict[str, Any]:
        """Inputs applying ``gust`` (a number, expression of t or callable) to one wing's
        0-junction and to its feathers (``"all"`` or 1-based indices)."""
        out: dict[str, Any] = {}
        if wing_load:
            out[f"wing_{side}.gust"] = gust
        idx = range(1, self.feathers_per_wing + 1) if feathers == "all" else feathers
        for i in idx:
            if not 1 <= int(i) <= self.feathers_per_wing:
                raise ParameterError(f"feather {i} does not exist: the wing has "
                                     f"{self.feathers_per_wing}", parameter="feathers")
            out[f"wing_{side}.f{int(i)}.gust"] = gust
        return out

    def simulate(self, t_end: float, inputs: Mapping[str, Any] | None = None,
                 n_out: int = 401, rtol: float = 1e-6, atol: float = 1e-9,
                 **kw: Any) -> SimulationResult:
        """Simulate 0..t_end with per-state tolerances (see :meth:`atol`)."""
        return simulate(self.model, (0.0, t_end), inputs=inputs, n_out=n_out, rtol=rtol,
                        atol=self.atol(atol), **kw)

    def linearize(self, inputs: Sequence[str] | None = None,
                  outputs: Sequence[str] | None = None, x0: Any = None) -> LinearModel:
        return linearize(self.model, x0=x0, inputs=inputs, outputs=outputs)
