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

from ..bondgraph import BondGraph, CompiledModel, One, compile_model, derive, linearize, simulate
from ..bondgraph.equations import EquationSystem
from ..bondgraph.errors import ParameterError, SimulationError
from ..bondgraph.inputs import SignalInput
from ..bondgraph.linearize import LinearModel
from ..bondgraph.simulate import SimulationResult
from .body import body
from .mechanism import mechanism
from .motor import motor
from .params import VehicleParameters
from .wing import wing

SIDES = (("l", 1), ("r", -1))
GRAVITY = ("world", "balanced")
BODY_PORTS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def build_vehicle(params: VehicleParameters | None = None, feathers_per_wing: int = 8,
                  *, damping_at: str = "gear_output",
                  feather_variant: str = "graph", synchronized: bool = True) -> BondGraph:
    """The whole vehicle as one bond graph (``feathers_per_wing = 0``: without feathers).

    Every part is a body attached to the torso (see :mod:`featherbond.uav.multibody`):
    the wings' centre-of-mass and rotational kinematics, the rods, cranks and rotors all
    enter the translational and rotational equations, so a free vehicle keeps its
    momentum. Outputs at the vehicle level: the whole vehicle's centre of mass
    (``cm_x cm_y cm_z`` in the world, ``cm_vx cm_vy cm_vz`` its world velocity), the
    total angular momentum about it in world axes (``H_x H_y H_z``), the potential energy
    ``E_pot`` and the world positions of the aerodynamic centres (``wing_*.ac_xn``, ...)
    and of the feather stations (``wing_*.f*_xn``, ``..._yn``), where gust fields are
    sampled.
    """
    if feathers_per_wing < 0 or int(feathers_per_wing) != feathers_per_wing:
        raise ParameterError(f"feathers_per_wing = {feathers_per_wing!r} must be a whole "
                             f"number >= 0", parameter="feathers_per_wing")
    p = params or VehicleParameters.load()
    g = BondGraph("fuav", doc=__doc__ or "")
    g.add(body(p), name="body")
    mdef, kdef = motor(p, damping_at), mechanism(p)
    wdefs = {sign: wing(p, sign, feathers_per_wing, feather_variant) for _, sign in SIDES}
    env = {"g_n": "body.g_n", "zb_x": "body.zb_x", "zb_y": "body.zb_y", "zb_z": "body.zb_z"}
    pose = {"xn0": "body.xn", "yn0": "body.yn",
            **{f"R{i}{j}": f"body.R{i}{j}" for i in (1, 2) for j in (1, 2, 3)}}
    for s, sign in SIDES:
        g.add(mdef, name=f"motor_{s}", params={"side": float(sign)})
        g.add(kdef, name=f"mech_{s}", params={"side": float(sign), **env})
        g.add(wdefs[sign], name=f"wing_{s}", params={"theta": f"mech_{s}.theta", **env, **pose})
    if synchronized:
        # one crankshaft: both motors drive it, both mechanisms take their crank from it
        g.add(One("crankshaft"))
    for s, _ in SIDES:
        if synchronized:
            g.connect(f"motor_{s}.out", "crankshaft", name=f"drive_{s}")
            g.connect("crankshaft", f"mech_{s}.in", name=f"crank_{s}")
        else:
            g.connect(f"motor_{s}.out", f"mech_{s}.in", name=f"drive_{s}")
        g.connect(f"mech_{s}.wing", f"wing_{s}.hinge", name=f"hinge_{s}")
        for port in BODY_PORTS:
            g.connect(f"wing_{s}.{port}", f"body.{port}", name=f"{port}_w{s}")
            g.connect(f"mech_{s}.{port}", f"body.{port}", name=f"{port}_k{s}")
        for port in ("roll", "pitch", "yaw"):
            g.connect(f"motor_{s}.{port}", f"body.{port}", name=f"{port}_m{s}")
    world_outputs(g)
    return g


def _world(vec: Sequence[str], row: int) -> str:
    """World component ``row`` (1..3) of a body-axes vector (expressions)."""
    return " + ".join(f"body.R{row}{k + 1}*({c})" for k, c in enumerate(vec))


def world_outputs(g: BondGraph) -> None:
    """The whole vehicle's outputs in the world frame, added to ``g``: its mass ``mass``,
    centre of mass ``cm_x cm_y cm_z`` and its velocity ``cm_vx ...``, the angular momentum
    about it ``H_x H_y H_z`` and the potential energy ``E_pot``.

    ``g`` is a vehicle graph with the instances of :func:`build_vehicle` (``body``,
    ``wing_l``/``wing_r`` with their ``cg`` point mass and ``rot`` turning body,
    ``mech_*`` with ``rod``, ``crank_body`` and ``rod_rot``, ``motor_*`` with ``rotor``);
    the flying vehicle (:mod:`featherbond.flight`) has the same parts.
    """
    # (mass, position r in body axes, velocity of the part's centre of mass in body axes)
    parts: list[tuple[str, tuple[str, ...], tuple[str, ...]]] = [
        ("body.m", ("0", "0", "0"), ("body.vx.f", "body.vy.f", "body.vz.f"))]
    for s, _ in SIDES:
        for who, m, rr in ((f"wing_{s}", f"wing_{s}.m_w",
                            ("0", f"wing_{s}.side*(wing_{s}.y_r + wing_{s}.d*cos(wing_{s}.theta))",
                             f"wing_{s}.d*sin(wing_{s}.theta)")),
                           (f"mech_{s}", f"mech_{s}.mr",
                            ("0", f"mech_{s}.side*(mech_{s}.y_m + mech_{s}.yg)",
                             f"mech_{s}.z_m + mech_{s}.xg"))):
            pre = f"{who}.cg" if who.startswith("wing") else f"{who}.rod"
            parts.append((m, rr, tuple(f"{pre}_v{c}.f" for c in "xyz")))
    mass = " + ".join(m for m, _, _ in parts)
    g.signal("M_total", mass)
    g.output("mass", "M_total")
    rc = tuple("(" + " + ".join(f"({m})*({r[k]})" for m, r, _ in parts) + ")/M_total"
               for k in range(3))
    vc = tuple("(" + " + ".join(f"({m})*({v[k]})" for m, _, v in parts) + ")/M_total"
               for k in range(3))
    pos = ("body.xn", "body.yn", "body.zn")
    for k, c in enumerate("xyz"):
        g.output(f"cm_{c}", f"{pos[k]} + {_world(rc, k + 1)}")
        g.output(f"cm_v{c}", _world(vc, k + 1))
    # angular momentum about the vehicle's centre of mass, body axes, then world
    h = []
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        terms = [f"(body.J{'xyz'[k]})*body.w{'xyz'[k]}.f"]
        for m, r, v in parts:  # m (r - r_c) x (v - v_c)
            terms.append(f"({m})*((({r[i]}) - ({rc[i]}))*(({v[j]}) - ({vc[j]}))"
                         f" - (({r[j]}) - ({rc[j]}))*(({v[i]}) - ({vc[i]})))")
        h.append(terms)
    for s, _ in SIDES:
        w = f"wing_{s}"
        # the wing's own spin: H_own = R_x(side theta) diag(J) w_own
        cth, sth = f"cos({w}.theta)", f"{w}.side*sin({w}.theta)"
        hx, hy, hz = (f"{w}.rot_J{c}.f*({j})" for c, j in
                      (("x", f"{w}.J_w"), ("y", f"{w}.J_span"), ("z", f"{w}.J_w + {w}.J_span")))
        h[0].append(hx)
        h[1].append(f"{cth}*{hy} - {sth}*{hz}")
        h[2].append(f"{sth}*{hy} + {cth}*{hz}")
        for spin, inertia in ((f"motor_{s}.rotor_J", f"motor_{s}.Jr"),
                              (f"mech_{s}.crank_body_J", f"mech_{s}.Jc"),
                              (f"mech_{s}.rod_rot_J", f"mech_{s}.Jrod")):
            h[0].append(f"({inertia})*{spin}.f")
    hb = tuple(" + ".join(t) for t in h)
    for k, c in enumerate("xyz"):
        g.output(f"H_{c}", _world(hb, k + 1))
    g.output("E_pot", "body.g_n*M_total*cm_z")


@dataclass(frozen=True)
class _FieldAt:
    """``build`` of a :class:`SignalInput`: a gust field at the world x, y of two outputs."""

    field: Any
    x: str
    y: str

    def __call__(self, sym: Mapping[str, Any]) -> Any:
        return self.field.casadi(sym[self.x], sym[self.y], sym["t"])


@dataclass
class Vehicle:
    """A derived and compiled vehicle, with its input groups and timing of each stage."""

    params: VehicleParameters
    feathers_per_wing: int
    graph: BondGraph
    system: EquationSystem
    model: CompiledModel
    timings: dict[str, float] = field(default_factory=dict)

    gravity: str = "world"
    damping_at: str = "gear_output"
    feather_variant: str = "graph"
    synchronized: bool = True
    _steady: Any = field(default=None, repr=False)

    @classmethod
    def build(cls, params: VehicleParameters | None = None, feathers_per_wing: int = 8,
              overrides: Mapping[str, float] | None = None, *, gravity: str = "world",
              damping_at: str = "gear_output", feather_variant: str = "graph",
              synchronized: bool = True) -> Vehicle:
        """Derive and compile the vehicle.

        Parameters
        ----------
        params : VehicleParameters, optional
            The vehicle file (default: the packaged SmartBird-like one).
        feathers_per_wing : int
        overrides : mapping, optional
            ``section.name -> value`` replacing vehicle-file values.
        gravity : {"world", "balanced"}
            ``"world"``: gravity acts on every mass along world down. ``"balanced"``: the
            paper's assumption that the mean lift balances the weight (applied at the
            centre of mass, the two cancel: the model carries no gravity term).
        damping_at : {"gear_output", "intermediate", "rotor"}
            Where Table 2's motor damping acts (see :func:`~featherbond.uav.motor.motor`).
        feather_variant : {"graph", "printed"}
            ``"graph"``: the feather derived from its bond graph (default). ``"printed"``:
            the paper's equations (11)-(18) as printed, not power-consistent (see
            :func:`~featherbond.uav.feather.feather_printed`).
        synchronized : bool
            ``True`` (default): both motors drive one crankshaft, so the wings flap in
            phase (SmartBird's single crank). ``False``: the paper's two independent drive
            trains; their phase difference is then unstable on the free vehicle (a 1e-6 rad/s
            roll kick grows to a phase difference of 0.04 rad in 3 s, see
            docs/uav/vehicle.md).
        """
        if gravity not in GRAVITY:
            raise ParameterError(f"gravity = {gravity!r}: choose one of {', '.join(GRAVITY)}",
                                 parameter="gravity")
        p = params or VehicleParameters.load()
        if overrides:
            p = p.override(overrides)
        if gravity == "balanced":
            p = p.override({"flight.gravity": 0.0})
        t0 = time.perf_counter()
        g = build_vehicle(p, feathers_per_wing, damping_at=damping_at,
                          feather_variant=feather_variant, synchronized=synchronized)
        t1 = time.perf_counter()
        s = derive(g)
        t2 = time.perf_counter()
        m = compile_model(s)
        t3 = time.perf_counter()
        return cls(p, feathers_per_wing, g, s, m,
                   {"build": t1 - t0, "derive": t2 - t1, "compile": t3 - t2}, gravity=gravity,
                   damping_at=damping_at, feather_variant=feather_variant,
                   synchronized=synchronized)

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

    # -- steady flapping ----------------------------------------------------------------
    def mirror_state(self, x: np.ndarray) -> np.ndarray:
        """The mirror-symmetric state nearest ``x``: the right side copies the left (its
        rotor spins the other way), sway, roll, yaw and lateral position are zero."""
        names = self.system.states
        idx = {n: i for i, n in enumerate(names)}
        out = np.array(x, dtype=float, copy=True)
        for n, i in idx.items():
            if "_r." in n:
                mirror = n.replace("_r.", "_l.")
                out[i] = (-1.0 if ".rotor_J" in n else 1.0) * out[idx[mirror]]
        for n in ("p_body.My", "p_body.Ix", "p_body.Iz", "x_body.phi", "x_body.psi",
                  "x_body.yn"):
            out[idx[n]] = 0.0
        return out

    def steady_flapping(self, t_warm: float = 24.0, segment: float = 2.0,
                        rtol: float = 1e-7, model: CompiledModel | None = None,
                        start: np.ndarray | None = None) -> np.ndarray:
        """The state of steady, symmetric flapping in still air, from rest.

        From rest, any asymmetry of round-off would grow (with independent drive trains,
        ``synchronized=False``, the left-right phase drifts apart; see docs/uav/vehicle.md),
        so the warm-up restores the mirror symmetry after every ``segment`` seconds: what
        remains is the symmetric orbit the paper's scenarios start from. Cached per vehicle.
        ``start`` (a state of the same vehicle structure, e.g. another parameter set's steady
        flapping) replaces the rest state the warm-up starts from.
        """
        model = model or self.model
        key = (t_warm, segment, rtol, tuple(model.param_values),
               None if start is None else np.asarray(start, dtype=float).tobytes())
        cache = self._steady if self._steady is not None else {}
        if key in cache:
            return cache[key].copy()
        x = self.system.x0.copy() if start is None else np.array(start, dtype=float)
        if x.shape != (self.system.n_states,):
            raise ParameterError(f"start has {x.size} states; this vehicle has "
                                 f"{self.system.n_states}", parameter="start")
        t = 0.0
        while t < t_warm - 1e-9:
            r = simulate(model, (t, t + segment), x0=x, n_out=2, rtol=rtol,
                         atol=self.atol(1e-9))
            if not r.success:
                raise SimulationError(f"steady flapping warm-up failed: {r.message}")
            x, t = self.mirror_state(r.y[:, -1]), t + segment
        # start the scenarios at the same place (the world position back to zero) and the
        # crank angles within one turn (the mechanism is periodic in them)
        st = self.system.states
        for n in ("x_body.xn", "x_body.zn"):
            x[st.index(n)] = 0.0
        for n in ("x_mech_l.phi", "x_mech_r.phi"):
            x[st.index(n)] = float(np.angle(np.exp(1j * x[st.index(n)])))
        cache[key] = x
        self._steady = cache
        return x.copy()

    # -- scenarios ----------------------------------------------------------------------
    def field_inputs(self, field: Any, *, wings: Sequence[str] = ("l", "r"),
                     feathers: bool = True) -> dict[str, SignalInput]:
        """Inputs that sample a world-frame gust field (a
        :class:`~featherbond.gusts.GustField`) at each aerodynamic centre and each feather
        station, where they are in the world at every instant."""
        if not callable(getattr(field, "casadi", None)):
            raise ParameterError(f"field must be a gust field (with casadi(x, y, t)), got "
                                 f"{type(field).__name__}", parameter="field")
        out: dict[str, SignalInput] = {}
        y0 = self.model.output(self.system.x0)  # the stations' initial places, once
        for s in wings:
            if s not in ("l", "r"):
                raise ParameterError(f"wing {s!r}: choose 'l' or 'r'", parameter="wings")
            w = f"wing_{s}"
            tags = [("gust", "ac")]
            if feathers:
                tags += [(f"f{i}.gust", f"f{i}") for i in range(1, self.feathers_per_wing + 1)]
            for inp, tag in tags:
                xs, ys = f"{w}.{tag}_xn", f"{w}.{tag}_yn"
                # breakpoints in time for a station at its initial lateral place flying at
                # the field's speed: approximate (the solver's step bound covers the rest)
                y_nom = float(y0[self.system.outputs.index(ys)])
                out[f"{w}.{inp}"] = SignalInput(
                    _FieldAt(field, xs, ys), reads=(xs, ys),
                    breakpoints=field.time_breakpoints(0.0, y_nom, jumps_only=True),
                    max_step=field.max_step(), description=f"{field!r} at {w}.{tag}")
        return out

    def gust_inputs(self, gust: Any, side: str = "r", feathers: Sequence[int] | str = "all",
                    wing_load: bool = True) -> dict[str, Any]:
        """Inputs applying ``gust`` (a number, expression of t or callable) as the world
        vertical wind at one wing's aerodynamic centre and at its feathers (``"all"`` or
        1-based indices), the same signal at every station whatever they do: a time signal,
        not a field (for a gust met where the parts are, use :meth:`field_inputs`)."""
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
