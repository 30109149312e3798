"""The design plant: the flying vehicle linearized at its gliding trim, with named
actuators, sensors, performance outputs and a gust input.

Steps (each a decision written down):

1. **Vehicle.** :class:`~featherbond.flight.vehicle.FlyingVehicle` in a glide (wings held,
   crankshaft clamped, motors off), ``feathers_per_wing`` feathers per wing, ``strips``
   strips.
2. **Biased trim.** The vent's share ``s(x)`` is even in the feather's deflection and flat
   at ``x = 0``: about closed feathers a linear design has no authority over the load. The
   feathers are therefore held part-open at the trim by a bias current (like a spoiler
   pre-deployed for direct-lift control), ``i_b = b x_open k_c (1 - assist) / Bl`` for a
   deflection ``b x_open`` (``bias_deflection = b``); the glide is trimmed with the vents
   acting (:func:`~featherbond.flight.trim.glide_trim` with those currents held). Its
   price, the coil power at the trim, is reported (``bias_power_W``).
3. **Signals.** Inputs: the groups of the controller file (every feather's ``i_cmd``,
   ``F_link``, the elevator, the motor voltages). Measured outputs: every feather's PZT
   voltage, the IMU's body rates ``p q r`` and normal accelerometer (the load factor),
   airspeed. Performance outputs: each wing's aerodynamic root moment, the load factor,
   roll and pitch rate. The gust input ``w``: a uniform world-vertical wind, i.e. the sum
   of the columns of every strip's, the tail's and every feather's wind input.
4. **Reduction.** The position and heading (pure integrators, no forces depend on them)
   and the held crank are dropped; the states are scaled by the vehicle's per-state
   tolerances (PZT charges ~1e-11 C); the uncontrollable or unobservable part is removed
   (python-control's ``minreal``, SLICOT TB01PD): this removes each feather's two
   conserved quantities (zero eigenvalues neither input nor output reaches, see
   :func:`~featherbond.flight.trim.feather_invariants`) and the idle motors.

Before reducing, every unstable mode is checked: a mode that no chosen input reaches
(stabilisability) or no chosen output sees (detectability) is a
:class:`~featherbond.control.errors.ControlDesignError` naming the mode, its states and
the input or output groups that would reach it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sl

from ..bondgraph import LinearModel, linearize
from ..flight.trim import FREE, TrimResult, glide_trim, trim_model
from ..flight.vehicle import FlyingVehicle
from .errors import ControlDesignError
from .spec import INPUT_GROUPS, OUTPUT_GROUPS, ControllerSpec

#: performance outputs and the weight (Bryson maximum) each uses
PERFORMANCE = (("root_moment_l", "root_moment"), ("root_moment_r", "root_moment"),
               ("load_factor", "load_factor"), ("p_b", "roll_rate"), ("q_b", "pitch_rate"))


def input_names(fv: FlyingVehicle, group: str) -> list[str]:
    """The vehicle's inputs in one actuator group (see :data:`INPUT_GROUPS`)."""
    ins = fv.system.inputs
    if group == "i_cmd":
        return [n for n in ins if n.endswith(".i_cmd")]
    if group == "F_link":
        return [n for n in ins if n.endswith(".F_link")]
    if group == "elevator":
        return ["tail.elevator"]
    if group == "motors":
        return ["motor_l.V", "motor_r.V"]
    raise ControlDesignError(f"unknown input group {group!r}; groups: {INPUT_GROUPS}",
                             parameter="signals.inputs")


def output_names(fv: FlyingVehicle, group: str) -> list[str]:
    """The vehicle's outputs in one sensor group (see :data:`OUTPUT_GROUPS`)."""
    outs = fv.system.outputs
    if group == "pzt_voltage":
        return [n for n in outs if n.endswith(".pzt_voltage")]
    if group == "body_rates":
        return ["p_b", "q_b", "r_b"]
    if group == "load_factor":
        return ["load_factor"]
    if group == "airspeed":
        return ["speed"]
    raise ControlDesignError(f"unknown output group {group!r}; groups: {OUTPUT_GROUPS}",
                             parameter="signals.outputs")


def gust_inputs(fv: FlyingVehicle) -> list[str]:
    """Every world-vertical wind input (strips, tail, feathers)."""
    return [n for n in fv.system.inputs if n.split(".")[-1].startswith("gust")]


def bias_current(fv: FlyingVehicle, fraction: float) -> float:
    """The current command (A) that holds a feather at ``fraction`` of its full-open
    deflection in still air: ``k_c x = Bl (i_b + K x)`` with ``K = assist k_c / Bl``."""
    p = fv.params
    return (fraction * p["feather.full_open_deflection"] * p["feather.coil_stiffness"]
            * (1.0 - p["feather.controller_assist"]) / p["feather.coil_force_constant"])


@dataclass
class DesignPlant:
    """The linear design model and where it came from.

    Parameters
    ----------
    spec : ControllerSpec
    vehicle : FlyingVehicle
    trim : TrimResult
    linear : LinearModel
        The full linearization at the trim (every state, input and output).
    inputs, measured, performance : list of str
        Names of the control inputs ``u``, the measured outputs ``y`` and the performance
        outputs ``z``; the gust ``w`` is one scalar (m/s, world vertical).
    A, Bu, Bw, Cy, Dyu, Dyw, Cz, Dzu, Dzw : numpy.ndarray
        The minimal realization: ``x' = A x + Bu u + Bw w``, ``y = Cy x + Dyu u + Dyw w``,
        ``z = Cz x + Dzu u + Dzw w`` (deviations from the trim).
    u0, y0 : numpy.ndarray
        Inputs ``u`` and measured outputs ``y`` at the trim.
    n_kept, n_minimal : int
        States after dropping position, heading and crank, and after the reduction.
    bias_current_A, bias_power_W : float
        The feathers' bias command and the coil power it costs at the trim (all feathers).
    model : CompiledModel
        The vehicle's compiled model with the vents acting.
    held : dict
        The inputs held at their trim values (the bias currents).
    """

    spec: ControllerSpec
    vehicle: FlyingVehicle
    trim: TrimResult
    linear: LinearModel
    inputs: list[str]
    measured: list[str]
    performance: list[str]
    A: np.ndarray
    Bu: np.ndarray
    Bw: np.ndarray
    Cy: np.ndarray
    Dyu: np.ndarray
    Dyw: np.ndarray
    Cz: np.ndarray
    Dzu: np.ndarray
    Dzw: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    n_kept: int
    n_minimal: int
    bias_current_A: float
    bias_power_W: float
    model: Any = field(default=None, repr=False)
    held: dict[str, float] = field(default_factory=dict)

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    def open_loop_poles(self) -> np.ndarray:
        """Eigenvalues of the minimal ``A`` (the passive vehicle: local feather loops)."""
        return np.linalg.eigvals(self.A)

    def input_weight(self) -> np.ndarray:
        """Bryson weights ``1/max^2`` of the control inputs (diagonal)."""
        w = self.spec.weights
        return np.array([1.0 / w[_group_of_input(n)] ** 2 for n in self.inputs])

    def performance_weight(self) -> np.ndarray:
        """Bryson weights ``1/max^2`` of the performance outputs (diagonal)."""
        table = dict(PERFORMANCE)
        return np.array([1.0 / self.spec.weights[table[n]] ** 2 for n in self.performance])

    def actuator_noise(self) -> float:
        """Intensity of the white noise on every command (the controller file's
        ``[noise] actuators``)."""
        return float(self.spec.noise["actuators"])

    def noise_rms(self) -> np.ndarray:
        """RMS sensor noise of each measured output."""
        out = []
        for n in self.measured:
            out.append(self.spec.noise[_group_of_output(n)])
        return np.array(out)


def _group_of_input(name: str) -> str:
    if name.endswith(".i_cmd"):
        return "i_cmd"
    if name.endswith(".F_link"):
        return "F_link"
    return "elevator" if name == "tail.elevator" else "motors"


def _group_of_output(name: str) -> str:
    if name.endswith(".pzt_voltage"):
        return "pzt_voltage"
    if name in ("p_b", "q_b", "r_b"):
        return "body_rates"
    return "load_factor" if name == "load_factor" else "airspeed"


def _lag(spec: ControllerSpec) -> str | None:
    lag = spec.design_point["lag"]
    return None if lag == "none" else str(lag)


def design_plant(spec: ControllerSpec, vehicle: FlyingVehicle | None = None,
                 overrides: dict[str, float] | None = None, geom: Any = None,
                 at: TrimResult | None = None) -> DesignPlant:
    """Build, trim, linearize and reduce the vehicle of ``spec`` (module docstring).

    Parameters
    ----------
    spec : ControllerSpec
    vehicle : FlyingVehicle, optional
        A vehicle already built for this design point (it must match the spec).
    overrides : dict, optional
        Vehicle-file values replaced (``section.name -> value``), e.g. the robustness
        study's feather parameters.
    geom : FlightGeometry, optional
        The aerodynamic geometry (default :class:`~featherbond.flight.FlightGeometry`).
    at : TrimResult, optional
        Linearize at this point instead of solving the trim (the robustness study's
        fallback for a perturbed vehicle that cannot glide at the design speed: the
        nominal trim's state, not an equilibrium of the perturbed vehicle).

    Returns
    -------
    DesignPlant

    Raises
    ------
    ControlDesignError
        The trim did not converge, or an unstable mode is out of reach of the chosen
        inputs or outputs.
    """
    dp = spec.design_point
    fv = vehicle or FlyingVehicle.build(feathers_per_wing=dp["feathers_per_wing"],
                                        strips=dp["strips"], lag=_lag(spec),
                                        overrides=overrides, geom=geom)
    ib = bias_current(fv, dp["bias_deflection"])
    held = {n: ib for n in input_names(fv, "i_cmd")}
    tr = at if at is not None else glide_trim(fv, dp["speed"], vents="active", inputs=held)
    if not tr.converged:
        raise ControlDesignError(
            f"the gliding trim at {dp['speed']} m/s with the feathers biased to "
            f"{dp['bias_deflection']} of full open did not converge ({tr.status}, residual "
            f"{tr.residual:.3g}): no design point", parameter="design_point")
    model = trim_model(fv, "active")
    lin = linearize(model, tr.x, tr.u)
    sysm = fv.system
    keep = [i for i, s in enumerate(lin.states) if s not in FREE and not s.startswith("x_mech_")]
    scale = fv.atol(1.0)[keep]
    u_names = [n for g in spec.inputs for n in input_names(fv, g)]
    y_names = [n for g in spec.outputs for n in output_names(fv, g)]
    z_names = [n for n, _ in PERFORMANCE]
    iu = [lin.inputs.index(n) for n in u_names]
    iw = [lin.inputs.index(n) for n in gust_inputs(fv)]
    iy = [lin.outputs.index(n) for n in y_names]
    iz = [lin.outputs.index(n) for n in z_names]
    A = lin.A[np.ix_(keep, keep)] / scale[:, None] * scale[None, :]
    Bu = lin.B[np.ix_(keep, iu)] / scale[:, None]
    Bw = lin.B[np.ix_(keep, iw)].sum(axis=1, keepdims=True) / scale[:, None]
    Cy = lin.C[np.ix_(iy, keep)] * scale[None, :]
    Cz = lin.C[np.ix_(iz, keep)] * scale[None, :]
    Dyu, Dzu = lin.D[np.ix_(iy, iu)], lin.D[np.ix_(iz, iu)]
    Dyw = lin.D[np.ix_(iy, iw)].sum(axis=1, keepdims=True)
    Dzw = lin.D[np.ix_(iz, iw)].sum(axis=1, keepdims=True)
    names = [lin.states[i] for i in keep]
    _check_reach(A, Bu, Cy, names, fv, spec)
    full = ct.ss(A, np.hstack([Bu, Bw]), np.vstack([Cy, Cz]),
                 np.block([[Dyu, Dyw], [Dzu, Dzw]]))
    red = ct.minreal(full, tol=1e-9, verbose=False)
    nu, ny = len(u_names), len(y_names)
    Ar, Br, Cr, Dr = (np.asarray(m) for m in (red.A, red.B, red.C, red.D))
    y_all = model.output(tr.x, tr.u)
    y0 = np.array([y_all[sysm.outputs.index(n)] for n in y_names])
    u0 = np.array([tr.u[sysm.inputs.index(n)] for n in u_names])
    power = sum(float(y_all[sysm.outputs.index(n)]) for n in sysm.outputs
                if n.endswith(".coil_power"))
    return DesignPlant(spec, fv, tr, lin, u_names, y_names, z_names,
                       Ar, Br[:, :nu], Br[:, nu:], Cr[:ny], Dr[:ny, :nu], Dr[:ny, nu:],
                       Cr[ny:], Dr[ny:, :nu], Dr[ny:, nu:], u0, y0, len(keep),
                       int(Ar.shape[0]), ib, power, model, held)


def _check_reach(A: np.ndarray, Bu: np.ndarray, Cy: np.ndarray, names: list[str],
                 fv: FlyingVehicle, spec: ControllerSpec) -> None:
    """PBH tests on the unstable modes: name what cannot reach or see them."""
    lam, vl, vr = sl.eig(A, left=True, right=True)
    bad_u, bad_y = [], []
    for k in np.flatnonzero(lam.real > 1e-6):
        w, v = vl[:, k], vr[:, k]
        w = w / np.linalg.norm(w)
        v = v / np.linalg.norm(v)
        top = [names[j] for j in np.argsort(-np.abs(v))[:4]]
        tol = 1e-9 * max(1.0, np.abs(Bu).max() if Bu.size else 1.0)
        if Bu.size == 0 or np.abs(w.conj() @ Bu).max() < tol:
            bad_u.append((lam[k], top))
        tol_y = 1e-9 * max(1.0, np.abs(Cy).max() if Cy.size else 1.0)
        if Cy.size == 0 or np.abs(Cy @ v).max() < tol_y:
            bad_y.append((lam[k], top))
    if bad_u:
        lam0, top = bad_u[0]
        unused = [g for g in INPUT_GROUPS if g not in spec.inputs]
        raise ControlDesignError(
            f"not stabilisable: the unstable mode {lam0.real:+.4g}{lam0.imag:+.4g}j (on "
            f"{', '.join(top)}) is reached by none of the inputs "
            f"{', '.join(spec.inputs)}; add an input that moves it "
            f"(not used: {', '.join(unused) or 'none'}; the feathers' i_cmd are the only "
            f"lateral actuators of this vehicle)", modes=[lam0], states=top,
            parameter="signals.inputs")
    if bad_y:
        lam0, top = bad_y[0]
        unused = [g for g in OUTPUT_GROUPS if g not in spec.outputs]
        raise ControlDesignError(
            f"not detectable: the unstable mode {lam0.real:+.4g}{lam0.imag:+.4g}j (on "
            f"{', '.join(top)}) is seen by none of the outputs {', '.join(spec.outputs)}; "
            f"add an output that sees it (not used: {', '.join(unused) or 'none'})",
            modes=[lam0], states=top, parameter="signals.outputs")
