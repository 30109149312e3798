"""The flying vehicle: the uav's torso, motors and mechanisms with strip wings and a tail.

The graph follows :func:`featherbond.uav.build_vehicle` (one crankshaft for both motors),
with :func:`~featherbond.flight.surfaces.strip_wing` for each wing and
:func:`~featherbond.flight.surfaces.tail` on the torso. ``mode="glide"`` holds the
crankshaft (a zero flow source on it: the motors' torque is taken by the clamp), so the
wings are held at the crank angle that gives ``hold_angle``; ``mode="flap"`` lets the
motors drive it.

Inputs: ``motor_*.V``, ``tail.elevator`` (rad), the world vertical wind at every strip
``wing_*.gust{j}`` and ``tail.gust_{h1,h2,v}``, the feathers' ``wing_*.f*.gust`` (and
their ``i_cmd``, ``F_link``). Outputs at the top: the torso's body velocities
``u_b v_b w_b p_b q_b r_b``, ``speed``, ``alpha``, ``beta``, the centre of mass and its
world velocity ``cm_*``, ``cm_v*``, the angular momentum about it ``H_*``, ``E_pot``,
``aero_power`` (all strips), ``load_factor`` (aerodynamic force along body z over the
weight) and ``root_moment_l/r`` (the strips' aerodynamic moment about each hinge).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bondgraph import BondGraph, CompiledModel, One, Sf, compile_model, derive, simulate
from ..bondgraph.equations import EquationSystem
from ..bondgraph.errors import ParameterError
from ..bondgraph.inputs import SignalInput
from ..bondgraph.simulate import SimulationResult
from ..uav import VehicleParameters, body, mechanism, motor
from ..uav.vehicle import world_outputs
from .geometry import FlightGeometry
from .strips import LAGS
from .surfaces import check_strips, strip_wing, tail

SIDES = (("l", 1), ("r", -1))
MODES = ("glide", "flap")
BODY_PORTS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def crank_angle_for(p: VehicleParameters, theta: float) -> float:
    """The crank angle (rad, in ``[0, pi]``) at which the slider-crank holds the wing at
    the flap angle ``theta``.

    Raises
    ------
    ParameterError
        When ``theta`` lies outside the mechanism's stroke ``+-asin(r/a)``.
    """
    r, L, a = p["mechanism.crank_radius"], p["mechanism.rod_length"], p["mechanism.wing_arm"]
    nl = p["mechanism.linkage_ratio"]

    def th(phi: float) -> float:
        s = r * math.cos(phi) + L * math.sqrt(1 - (r * math.sin(phi) / L) ** 2)
        return math.asin(nl * (s - L) / a)

    lo, hi = th(math.pi), th(0.0)
    if not lo <= theta <= hi:
        raise ParameterError(f"hold_angle = {theta:g} rad is outside the mechanism's stroke "
                             f"[{lo:.4g}, {hi:.4g}]", parameter="hold_angle")
    a_, b_ = 0.0, math.pi  # th decreases on [0, pi]: bisection
    for _ in range(200):
        mid = 0.5 * (a_ + b_)
        if th(mid) > theta:
            a_ = mid
        else:
            b_ = mid
    return 0.5 * (a_ + b_)


def build_flying_vehicle(params: VehicleParameters | None = None, feathers_per_wing: int = 0,
                         strips: int = 8, *, mode: str = "glide", lag: str | None = None,
                         with_tail: bool = True, geom: FlightGeometry | None = None,
                         damping_at: str = "gear_output") -> BondGraph:
    """The flying vehicle as one bond graph (see the module docstring)."""
    if mode not in MODES:
        raise ParameterError(f"mode = {mode!r}: choose one of {', '.join(MODES)}",
                             parameter="mode")
    if lag is not None and lag not in LAGS:
        raise ParameterError(f"lag = {lag!r}: choose None or one of {', '.join(LAGS)}",
                             parameter="lag")
    if (isinstance(feathers_per_wing, bool) or int(feathers_per_wing) != feathers_per_wing
            or feathers_per_wing < 0):
        raise ParameterError(f"feathers_per_wing = {feathers_per_wing!r} must be a whole "
                             f"number >= 0", parameter="feathers_per_wing")
    strips = check_strips(strips)
    p = params or VehicleParameters.load()
    geom = geom or FlightGeometry()
    g = BondGraph("flying_fuav", doc=__doc__ or "")
    g.add(body(p), name="body")
    mdef, kdef = motor(p, damping_at), mechanism(p)
    wdefs = {sign: strip_wing(p, sign, strips, feathers_per_wing, geom, lag)
             for _, sign in SIDES}
    env = {"g_n": "body.g_n", "zb_x": "body.zb_x", "zb_y": "body.zb_y", "zb_z": "body.zb_z"}
    pose = {"xn0": "body.xn", "yn0": "body.yn",
            **{f"R{i}{j}": f"body.R{i}{j}" for i in (1, 2) for j in (1, 2, 3)}}
    for s, sign in SIDES:
        g.add(mdef, name=f"motor_{s}", params={"side": float(sign)})
        g.add(kdef, name=f"mech_{s}", params={"side": float(sign), **env})
        g.add(wdefs[sign], name=f"wing_{s}", params={"theta": f"mech_{s}.theta", **env, **pose})
    g.add(One("crankshaft"))
    if mode == "glide":
        g.add(Sf("crank_hold", 0.0))
        g.connect("crank_hold", "crankshaft")
    for s, _ in SIDES:
        g.connect(f"motor_{s}.out", "crankshaft", name=f"drive_{s}")
        g.connect("crankshaft", f"mech_{s}.in", name=f"crank_{s}")
        g.connect(f"mech_{s}.wing", f"wing_{s}.hinge", name=f"hinge_{s}")
        for port in BODY_PORTS:
            g.connect(f"wing_{s}.{port}", f"body.{port}", name=f"{port}_w{s}")
            g.connect(f"mech_{s}.{port}", f"body.{port}", name=f"{port}_k{s}")
        for port in ("roll", "pitch", "yaw"):
            g.connect(f"motor_{s}.{port}", f"body.{port}", name=f"{port}_m{s}")
    if with_tail:
        g.add(tail(p, geom, lag), name="tail", params={**env, **pose})
        for port in BODY_PORTS:
            g.connect(f"tail.{port}", f"body.{port}", name=f"{port}_t")
    _outputs(g, strips, with_tail)
    return g


def _outputs(g: BondGraph, strips: int, with_tail: bool) -> None:
    """Body velocities, centre of mass, momentum, energy, loads (the uav vehicle's
    pattern, :func:`featherbond.uav.build_vehicle`)."""
    for nm, junction in (("u_b", "vx"), ("v_b", "vy"), ("w_b", "vz"), ("p_b", "wx"),
                         ("q_b", "wy"), ("r_b", "wz")):
        g.output(nm, f"body.{junction}.f")
    g.output("speed", "sqrt(body.vx.f**2 + body.vy.f**2 + body.vz.f**2)")
    g.output("alpha", "atan2(-body.vz.f, body.vx.f)")
    g.output("beta", "asin(body.vy.f/sqrt(body.vx.f**2 + body.vy.f**2 + body.vz.f**2 + 1e-12))")
    world_outputs(g)  # mass, centre of mass, its velocity, angular momentum, E_pot
    power = ["wing_l.aero_power", "wing_r.aero_power"] + (["tail.aero_power"] if with_tail else [])
    g.output("aero_power", " + ".join(power))
    # aerodynamic force along body z: each wing strip's normal force times n_z = cos(theta)
    fz = [f"wing_{s}.s{j}_Rn.e*cos(wing_{s}.theta)" for s, _ in SIDES
          for j in range(1, strips + 1)]
    if with_tail:
        fz.append("tail.h1_Rn.e + tail.h2_Rn.e")
    g.output("aero_fz", " + ".join(fz))
    g.output("load_factor", "aero_fz/(M_total*9.81)")
    for c in "xyz":
        mom = [f"wing_{s}.aero_M{c}" for s, _ in SIDES] + ([f"tail.aero_M{c}"] if with_tail else [])
        g.output(f"aero_M{c}", " + ".join(mom))
    for s, _ in SIDES:
        g.output(f"root_moment_{s}", f"wing_{s}.root_moment")


@dataclass
class FlyingVehicle:
    """A derived and compiled flying vehicle (see :func:`build_flying_vehicle`)."""

    params: VehicleParameters
    feathers_per_wing: int
    strips: int
    mode: str
    lag: str | None
    with_tail: bool
    geom: FlightGeometry
    graph: BondGraph
    system: EquationSystem
    model: CompiledModel
    hold_angle: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)

    @classmethod
    def build(cls, params: VehicleParameters | None = None, feathers_per_wing: int = 0,
              strips: int = 8, *, mode: str = "glide", lag: str | None = None,
              with_tail: bool = True, geom: FlightGeometry | None = None,
              hold_angle: float = 0.0, overrides: Mapping[str, float] | None = None,
              gravity: bool = True) -> FlyingVehicle:
        """Derive and compile the flying vehicle.

        Parameters
        ----------
        params : VehicleParameters, optional
        feathers_per_wing, strips : int
        mode : {"glide", "flap"}
            ``"glide"``: the crankshaft held, the wings at ``hold_angle``.
        lag : {None, "wagner", "kuessner"}
        with_tail : bool
        geom : FlightGeometry, optional
        hold_angle : float
            Flap angle (rad) the wings are held at in a glide (within the stroke).
        overrides : mapping, optional
            ``section.name -> value`` replacing vehicle-file values.
        gravity : bool
            ``False``: ``flight.gravity = 0``.
        """
        p = params or VehicleParameters.load()
        if overrides:
            p = p.override(overrides)
        if not gravity:
            p = p.override({"flight.gravity": 0.0})
        if mode == "glide":
            p = p.override({"mechanism.initial_crank_angle": crank_angle_for(p, hold_angle)})
        geom = geom or FlightGeometry()
        t0 = time.perf_counter()
        g = build_flying_vehicle(p, feathers_per_wing, strips, mode=mode, lag=lag,
                                 with_tail=with_tail, geom=geom)
        t1 = time.perf_counter()
        s = derive(g)
        t2 = time.perf_counter()
        m = compile_model(s)
        t3 = time.perf_counter()
        return cls(p, int(feathers_per_wing), int(strips), mode, lag, with_tail, geom, g, s, m,
                   hold_angle, {"build": t1 - t0, "derive": t2 - t1, "compile": t3 - t2})

    # -- names --------------------------------------------------------------------------
    def strip_gust_inputs(self) -> list[tuple[str, str]]:
        """``(input, position prefix)`` of every strip's world vertical wind input; the
        position outputs are ``prefix + "_xn"`` and ``prefix + "_yn"``."""
        out = []
        for s, _ in SIDES:
            out += [(f"wing_{s}.gust{j}", f"wing_{s}.s{j}") for j in range(1, self.strips + 1)]
        if self.with_tail:
            out += [(f"tail.gust_{t}", f"tail.{t}") for t in ("h1", "h2", "v")]
        return out

    def feather_gust_inputs(self) -> list[tuple[str, str]]:
        """``(input, position prefix)`` of every feather's world vertical wind input."""
        return [(f"wing_{s}.f{i}.gust", f"wing_{s}.f{i}") for s, _ in SIDES
                for i in range(1, self.feathers_per_wing + 1)]

    def atol(self, base: float = 1e-9) -> np.ndarray:
        """Per-state absolute tolerances (PZT charges get ``base * 1e-6``)."""
        tol = np.full(self.system.n_states, base)
        for i, s in enumerate(self.system.states):
            if s.endswith("pzt_cap"):
                tol[i] = base * 1e-6
        return tol

    def field_inputs(self, field: Any, *, feathers: bool = True) -> dict[str, SignalInput]:
        """Inputs sampling a world-frame gust field (:class:`~featherbond.gusts.GustField`)
        at every strip's (and feather station's) world position at every instant."""
        if not callable(getattr(field, "casadi", None)):
            raise ParameterError(f"field must be a gust field (with casadi(x, y, t)), got "
                                 f"{type(field).__name__}", parameter="field")
        y0 = self.model.output(self.system.x0)
        outs = self.system.outputs
        out: dict[str, SignalInput] = {}
        points = self.strip_gust_inputs() + (self.feather_gust_inputs() if feathers else [])
        for inp, pre in points:
            xs, ys = f"{pre}_xn", f"{pre}_yn"
            y_nom = float(y0[outs.index(ys)])
            def sample(sym: Any, xs: str = xs, ys: str = ys) -> Any:
                return field.casadi(sym[xs], sym[ys], sym["t"])

            out[inp] = SignalInput(
                sample,
                reads=(xs, ys), breakpoints=field.time_breakpoints(0.0, y_nom),
                max_step=field.max_step(), description=f"{field!r} at {pre}")
        return out

    def simulate(self, t_end: float, inputs: Mapping[str, Any] | None = None,
                 x0: Any = None, n_out: int = 401, rtol: float = 1e-6, atol: float = 1e-9,
                 model: CompiledModel | None = None, **kw: Any) -> SimulationResult:
        """Simulate ``0..t_end`` (per-state tolerances, see :meth:`atol`)."""
        return simulate(model or self.model, (0.0, t_end), x0=x0, inputs=inputs, n_out=n_out,
                        rtol=rtol, atol=self.atol(atol), **kw)
