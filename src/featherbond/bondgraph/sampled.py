"""Sampled-data feedback: a digital controller closing the loop around a model.

A :class:`SampledFeedback` reads the model's states and outputs at the sample instants
``t0, t0 + T, t0 + 2T, ...`` and sets the values of some of its inputs, which are then
held constant until the next sample (a zero-order hold). Between samples the model is
integrated by CVODES (BDF, exact sparse Jacobian) on one integrator in normalized time
(``t = a + h tau``, ``tau`` in ``[0, 1]``, the interval's start and length as parameters),
built once and reused for every interval, so a run of thousands of samples costs
thousands of solver restarts, not thousands of integrator constructions.

Rules of the law ``law(t, x, y) -> values``:

- it is called once per sample, in time order, with the states ``x`` and the outputs
  ``y`` (the inputs as held just before the sample);
- it returns one finite value per held input (in :attr:`SampledFeedback.inputs` order);
- it may keep its own state (a discrete controller does), since it is called exactly
  once per sample instant of the run.

The other inputs are given as for :func:`~featherbond.bondgraph.simulate` (numbers,
expression strings, :class:`~featherbond.bondgraph.SignalInput`, callables); their
breakpoints split the sample intervals they fall in, so no input is stepped over.

Like :func:`~featherbond.bondgraph.simulate`, a run never raises on numerical failure:
a solver failure, a law that raises or returns a non-finite value, and a state that
leaves ``|x| <= max_abs`` end the run with ``status`` -1 or 1, a ``message`` naming the
sample interval, and every sample computed up to then.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .compile import CompiledModel
from .errors import ParameterError, UnknownElementError
from .inputs import plan_inputs
from .results import SimulationResult
from .simulate import InputSpec, _initial_state, _prepare

__all__ = ["SampledFeedback", "simulate_sampled"]


@dataclass(frozen=True)
class SampledFeedback:
    """A digital feedback law with a sample period and a zero-order hold.

    Parameters
    ----------
    period : float
        Sample period ``T`` (s), finite and positive.
    inputs : sequence of str
        The model's inputs the law sets (held between samples).
    law : callable
        ``law(t, x, y) -> values``: the sample time, the states and the outputs (numpy
        arrays in the model's order), returning one value per name of ``inputs``.
    description : str
        Said in messages.
    initial : sequence of float, optional
        The values held before the first sample (what the outputs the law reads at
        ``t0`` are computed with); default: the inputs' nominal values.
    """

    period: float
    inputs: tuple[str, ...]
    law: Callable[[float, np.ndarray, np.ndarray], Any]
    description: str = "sampled feedback"
    initial: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if isinstance(self.period, bool) or not (
                isinstance(self.period, (int, float)) and math.isfinite(self.period)
                and self.period > 0):
            raise ParameterError(f"{self.description}: period = {self.period!r} must be a "
                                 f"positive time (s)", parameter="period")
        object.__setattr__(self, "inputs", tuple(self.inputs))
        if not self.inputs:
            raise ParameterError(f"{self.description}: no inputs to set", parameter="inputs")
        if len(set(self.inputs)) != len(self.inputs):
            raise ParameterError(f"{self.description}: an input is named twice in "
                                 f"{list(self.inputs)}", parameter="inputs")
        if not callable(self.law):
            raise ParameterError(f"{self.description}: law must be callable law(t, x, y)",
                                 parameter="law")
        if self.initial is not None:
            init = tuple(float(v) for v in self.initial)
            if len(init) != len(self.inputs) or not all(math.isfinite(v) for v in init):
                raise ParameterError(f"{self.description}: initial = {self.initial!r} must be "
                                     f"{len(self.inputs)} finite values", parameter="initial")
            object.__setattr__(self, "initial", init)


def simulate_sampled(model: CompiledModel, t_span: Sequence[float], feedback: SampledFeedback,
                     *, x0: Any = None, inputs: Mapping[str, InputSpec] | None = None,
                     rtol: float = 1e-6, atol: float | Sequence[float] | Any = 1e-9,
                     max_abs: float = 1e12, max_step: float | None = None,
                     params: Mapping[str, float] | None = None,
                     max_steps: int = 100000) -> SimulationResult:
    """Integrate ``model`` over ``t_span`` with ``feedback`` closing the loop.

    Parameters
    ----------
    model : CompiledModel
    t_span : (t0, t1)
    feedback : SampledFeedback
    x0 : array or mapping, optional
        Initial states, as for :func:`~featherbond.bondgraph.simulate`.
    inputs : mapping, optional
        The other inputs (not those of ``feedback``).
    rtol, atol : float
        Tolerances; ``atol`` may be one value per state.
    max_abs : float
        A state larger than this ends the run (status 1).
    max_step : float, optional
        A bound on the solver's step, on top of the inputs' own.
    params : mapping, optional
        Parameter overrides for this run.
    max_steps : int
        CVODES steps allowed per sample interval.

    Returns
    -------
    SimulationResult
        Output times are the sample instants (and the other inputs' breakpoints);
        ``u`` holds the applied inputs (held values right-continuous);
        ``stats["samples"]`` counts the law's calls, ``stats["period"]`` is ``T``.

    Raises
    ------
    ParameterError, UnknownElementError
        For bad arguments (nothing is integrated): an unknown held input, one also given
        in ``inputs``, a bad time span, a model on the DAE path.
    """
    start = time.perf_counter()
    if params:
        model = model.with_params(params)
    s = model.system
    if getattr(s, "kind", "ode") != "ode":
        raise ParameterError(f"{s.name}: simulate_sampled integrates explicit ODEs; this model "
                             f"is a {s.kind} ({getattr(s, 'kind_reason', '')})",
                             parameter="model")
    t0, t1 = (float(v) for v in t_span)
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise ParameterError(f"t_span = {tuple(t_span)!r} must be finite with t1 > t0",
                             parameter="t_span")
    given = dict(inputs or {})
    for name in feedback.inputs:
        if name not in s.inputs:
            raise UnknownElementError(f"{feedback.description}: the model has no input "
                                      f"{name!r}", elements=[name])
        if name in given:
            raise ParameterError(f"{feedback.description}: input {name} is set by the "
                                 f"feedback and also given in inputs", parameter=name)
    xv = _initial_state(model, x0)
    held0 = {n: float(s.input_nominal.get(n, 0.0)) if feedback.initial is None
             else feedback.initial[i] for i, n in enumerate(feedback.inputs)}
    plan = plan_inputs(model, {**given, **held0}, t0, t1, None, as_params=True)
    slot = {n: i for i, n in enumerate(plan.num_names)}
    where = np.array([slot[n] for n in feedback.inputs], dtype=int)
    atol_in = np.asarray(atol, dtype=float)
    prep = _prepare(s, plan, atol_in, None)
    scale = prep.scale if prep.scale is not None else np.ones(s.n_states)
    # one integrator for every interval: normalized time tau in [0, 1], t = a + h tau,
    # dx/dtau = h f(x, a + h tau)
    a_sym, h_sym, tau = ca.SX.sym("shift"), ca.SX.sym("length"), ca.SX.sym("tau")
    ode = h_sym * ca.substitute(prep.ode, s.t, a_sym + h_sym * tau)
    p_all = ca.vertcat(prep.p, a_sym, h_sym)
    step = min(plan.max_step, float(max_step) if max_step is not None else math.inf)
    opts: dict[str, Any] = {"abstol": prep.atol, "reltol": float(rtol),
                            "max_num_steps": int(max_steps), "linear_solver": "csparse",
                            "newton_scheme": "direct"}
    if math.isfinite(step):
        # in tau the bound is step / h; for the sample period h = T (a shorter interval
        # split by a breakpoint then gets a tighter bound than needed, never a looser one)
        opts["max_step_size"] = step / feedback.period
    solver = ca.integrator("sampled", "cvodes", {"x": prep.x, "p": p_all, "ode": ode,
                                                 "t": tau}, 0.0, [1.0], opts)

    yfun = ca.Function("y", [s.x, s.t, prep.p], [ca.substitute(s.y, s.u, plan.expr)])
    ufun = ca.Function("u", [s.x, s.t, prep.p], [plan.expr])
    # the sample instants and the other inputs' breakpoints
    n_samp = int(math.floor((t1 - t0) / feedback.period + 1e-9))
    samples = t0 + feedback.period * np.arange(n_samp + 1)
    samples = samples[samples < t1 - 1e-12 * max(1.0, abs(t1))]
    nodes = np.unique(np.concatenate([samples, plan.breakpoints, [t1]]))
    is_sample = np.isin(nodes, samples)
    p_num = plan.num_values.copy()
    ts, xs, us = [t0], [xv.copy()], []
    held = np.array([held0[n] for n in feedback.inputs])
    status, message, n_calls = 0, "finished", 0
    x = xv.copy()
    for k in range(len(nodes) - 1):
        a, b = float(nodes[k]), float(nodes[k + 1])
        if is_sample[k]:
            pv_now = np.concatenate([model.param_values, p_num, [a, b][:prep.n_seg]])
            y = np.asarray(yfun(x, a, pv_now)).ravel()
            try:
                vals = np.asarray(feedback.law(a, x.copy(), y), dtype=float).ravel()
            except Exception as exc:  # the law is the user's code: say where, keep the data
                status, message = -1, (f"{feedback.description}: the law raised "
                                       f"{type(exc).__name__}: {exc} at t = {a:.6g}")
                break
            n_calls += 1
            if vals.size != where.size or not np.all(np.isfinite(vals)):
                status, message = -1, (f"{feedback.description}: the law returned "
                                       f"{vals.tolist()!r} at t = {a:.6g}: expected "
                                       f"{where.size} finite values for "
                                       f"{', '.join(feedback.inputs)}")
                break
            held = vals
            p_num[where] = held
        pv = np.concatenate([model.param_values, p_num, [a, b][:prep.n_seg], [a, b - a]])
        us.append(np.asarray(ufun(x, a, pv[:-2])).ravel())
        try:
            xn = np.asarray(solver(x0=x / scale, p=pv)["xf"]).ravel() * scale
        except RuntimeError as exc:
            status, message = -1, (f"CVODES failed in the sample interval [{a:.6g}, "
                                   f"{b:.6g}] s: {str(exc).splitlines()[0][:200]}")
            break
        if not np.all(np.isfinite(xn)) or np.max(np.abs(xn)) > max_abs:
            bad = int(np.argmax(~np.isfinite(xn) | (np.abs(xn) > max_abs)))
            status, message = 1, (f"diverged: state {s.states[bad]} left |x| <= {max_abs:g} "
                                  f"in [{a:.6g}, {b:.6g}] s; data kept up to t = {a:.6g}")
            break
        x = xn
        ts.append(b)
        xs.append(x.copy())
    t_arr = np.asarray(ts)
    x_arr = np.array(xs).T
    # the applied inputs: each interval's held values, right-continuous (the last point
    # keeps the last interval's)
    if us:
        u_arr = np.array(us + [us[-1]]).T[:, :t_arr.size]
    else:
        u_arr = np.zeros((len(s.inputs), t_arr.size))
    return SimulationResult(t=t_arr, y=x_arr, _outputs=None, u=u_arr,
                            state_names=list(s.states), output_names=list(s.outputs),
                            input_names=list(s.inputs), status=status, message=message,
                            method="bdf (sampled)", model=model,
                            wall_time=time.perf_counter() - start,
                            stats={"samples": n_calls, "period": feedback.period,
                                   "intervals": len(ts) - 1, "max_step": step})
