"""Inputs given to :func:`~featherbond.bondgraph.simulate`: what each may read, and where
it changes abruptly.

An input spec is turned into one CasADi expression of the model's states ``x``, time
``t`` and parameters ``p``, and the simulator is told its *breakpoints* (times where the
input or its slope jumps) and its *shortest feature* (the shortest time over which it
changes, a bound on the solver's step). The simulator integrates piecewise between the
breakpoints where an input jumps and never lets a step exceed the shortest feature, so
no input is ever stepped over.

Forms of an input spec
----------------------
number
    A constant.
string
    An expression (:mod:`featherbond.bondgraph.expr`) of ``t``, of the states (by state
    name or element path), of the outputs that do not depend on an input, and of the
    parameters. Used exactly; every comparison with ``t`` (``if_else(t > 5, ...)``) is a
    breakpoint.
:class:`SignalInput`
    A CasADi expression built from named states and outputs: state feedback with an exact
    (AD) Jacobian. It states its breakpoints and the largest step it tolerates.
callable ``u(t)``
    Any function of time. With an ``expression()`` method returning an expression of
    ``t`` (the gusts do) it is used exactly; otherwise it is sampled every ``input_dt``
    and interpolated linearly, the step is bounded by the sampling interval, and the
    places where the samples jump are located by bisection and become breakpoints. A
    callable that accepts only a scalar (``lambda t: 100 if 5 <= t < 5.01 else 0``) is
    evaluated sample by sample.

Any spec object may also offer ``breakpoints()`` (times, s) and ``shortest_feature()``
(seconds, or ``None``); the simulator honours both.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .errors import AlgebraicLoopError, ParameterError, UnknownElementError
from .expr import casadi_backend, is_finite, parse
from .input_rates import derivative_input

__all__ = ["SignalInput", "InputPlan", "plan_inputs"]


@dataclass(frozen=True)
class SignalInput:
    """An input computed from the model's own states and outputs (state feedback).

    Parameters
    ----------
    build : callable
        ``build(sym) -> casadi.SX`` (a scalar). ``sym`` maps ``"t"`` and every name in
        ``reads`` to its CasADi expression in the model's ``x``, ``t`` and ``p``; the
        result may combine them with any CasADi operation. The simulator substitutes it
        for the input, so the Jacobian it hands to the solver includes the feedback
        exactly (automatic differentiation).
    reads : sequence of str
        Names read: states (``p_m``, or the element path ``m`` as
        :meth:`CompiledModel.state_index` accepts), outputs, or parameters. An output that
        depends on any input is refused (:class:`AlgebraicLoopError`): reading it from an
        input would be an algebraic loop.
    breakpoints : sequence of float
        Times (s) where the signal or its slope jumps; the integration restarts there.
    max_step : float, optional
        The largest solver step (s) this signal tolerates (its shortest feature).
    description : str
        What the signal is, for messages and records.

    Examples
    --------
    A PD controller on a mass ``m`` (state ``p_m``, output ``x``)::

        pd = SignalInput(lambda s: -kp * s["x"] - kd * s["p_m"] / m, reads=("x", "p_m"))
        simulate(model, (0, 5), inputs={"F": pd})
    """

    build: Callable[[Mapping[str, Any]], Any]
    reads: tuple[str, ...] = ()
    breakpoints: tuple[float, ...] = ()
    max_step: float | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if not callable(self.build):
            raise ParameterError(f"SignalInput: build must be callable, got "
                                 f"{type(self.build).__name__}", parameter="build")
        reads = (self.reads,) if isinstance(self.reads, str) else tuple(self.reads)
        for r in reads:
            if not isinstance(r, str) or not r:
                raise ParameterError(f"SignalInput: reads must be names, got {r!r}",
                                     parameter="reads")
        object.__setattr__(self, "reads", reads)
        bps = []
        for b in np.atleast_1d(np.asarray(self.breakpoints, dtype=float)).ravel():
            if not math.isfinite(float(b)):
                raise ParameterError(f"SignalInput: breakpoint {b!r} is not finite",
                                     parameter="breakpoints")
            bps.append(float(b))
        object.__setattr__(self, "breakpoints", tuple(sorted(bps)))
        if self.max_step is not None:
            ms = float(self.max_step)
            if not (math.isfinite(ms) and ms > 0):
                raise ParameterError(f"SignalInput: max_step must be a positive number of "
                                     f"seconds, got {self.max_step!r}", parameter="max_step")
            object.__setattr__(self, "max_step", ms)

    def shortest_feature(self) -> float | None:
        """The largest step the signal tolerates (``max_step``), s."""
        return self.max_step


@dataclass
class InputPlan:
    """The inputs of one run, ready for the solver.

    Attributes
    ----------
    expr : casadi.SX
        The input vector as an expression of the model's ``x``, ``t`` and ``p``.
    breakpoints : numpy.ndarray
        Sorted times strictly inside the run where some input jumps (restart points).
    max_step : float
        Bound on the solver's step (``inf`` when no input has a feature).
    reads_states : bool
        Whether any input depends on the states (feedback).
    why : dict
        Input name -> where its breakpoints and step bound come from (for messages).
    """

    expr: Any
    breakpoints: np.ndarray
    max_step: float
    reads_states: bool
    why: dict[str, str] = field(default_factory=dict)
    #: symbols standing for the inputs given as numbers (``as_params=True``), and their
    #: values: a run changes them without changing the equations
    num_syms: Any = None
    num_values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: the input each of ``num_values`` belongs to
    num_names: tuple[str, ...] = ()
    #: the structure of the inputs (what the equations look like), or ``None`` when it
    #: cannot be told cheaply: equal keys give equal equations
    key: tuple | None = None


# ---------------------------------------------------------------------------------------
def _symbols(model: Any, names: Sequence[str], where: str) -> dict[str, Any]:
    """``t`` and each name (state, element path, output, parameter) -> CasADi SX."""
    s = model.system
    table: dict[str, Any] = {"t": s.t}
    for n in names:
        if n == "t" or n in table:
            continue
        if n in s.states:
            table[n] = s.x[s.states.index(n)]
        elif n in s.outputs:
            yi = s.y[s.outputs.index(n)]
            feeds = [u for j, u in enumerate(s.inputs) if ca.depends_on(yi, s.u[j])]
            if feeds:
                raise AlgebraicLoopError(
                    f"{where}: output {n!r} depends on the input(s) {', '.join(feeds[:5])}; "
                    f"an input that reads it would be an algebraic loop (read states, or "
                    f"outputs that do not depend on inputs)", elements=[n, *feeds[:5]])
            table[n] = yi
        elif n in s.params:
            table[n] = s.p[s.params.index(n)]
        else:
            try:
                table[n] = s.x[model.state_index(n)]
            except UnknownElementError:
                def brief(xs: Sequence[str]) -> str:
                    return ", ".join(xs[:8]) + (" ..." if len(xs) > 8 else "") or "none"
                raise UnknownElementError(
                    f"{where}: no state or output named {n!r}; states: {brief(s.states)}; "
                    f"outputs: {brief(s.outputs)}", elements=[n]) from None
    return table


def _method(spec: Any, name: str) -> Any:
    """``spec.name()`` or ``spec.name`` (a field), else ``None``."""
    v = getattr(spec, name, None)
    if callable(v):
        v = v()
    return v


def _stated(spec: Any, who: str) -> tuple[list[float], float]:
    """Breakpoints and shortest feature a spec object states about itself."""
    bps: list[float] = []
    raw = _method(spec, "breakpoints")
    if raw is not None:
        arr = np.atleast_1d(np.asarray(raw, dtype=float)).ravel()
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f"{who}: breakpoints() returned a non-finite time",
                                 parameter=who)
        bps = [float(b) for b in arr]
    feat = _method(spec, "shortest_feature")
    step = math.inf
    if feat is not None:
        step = float(feat)
        if not step > 0 or math.isnan(step):
            raise ParameterError(f"{who}: shortest_feature() must be a positive time, got "
                                 f"{feat!r}", parameter=who)
    return bps, step


def _compare_roots(text: str, table: dict[str, Any], p_value: np.ndarray, p_sym: Any,
                   x_sym: Any, t_sym: Any, t0: float, t1: float) -> list[float]:
    """Times in [t0, t1] where a comparison of a time-only expression changes side."""
    tree = ast.parse(text.strip(), mode="eval")
    be = casadi_backend()
    from .expr import Expr

    out: list[float] = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Compare):
            continue
        sub = ast.BinOp(left=node.left, op=ast.Sub(), right=node.comparators[0])
        ex = Expr(text, sub, frozenset())
        g = ex.evaluate(lambda n: table[n], be)
        if isinstance(g, (int, float)):
            continue
        if x_sym.numel() and ca.depends_on(g, x_sym):
            continue  # a state event: not located in advance
        # a function of t alone (the parameters fixed), evaluated on all samples at once
        g_t = ca.substitute(g, p_sym, ca.DM(p_value)) if p_sym.numel() else g
        fn = ca.Function("g", [t_sym], [g_t])
        n = 2001
        ts = np.linspace(t0, t1, n)
        vals = np.asarray(fn(ca.DM(ts).T)).ravel()
        sg = np.sign(vals)
        for k in np.flatnonzero(sg == 0):
            out.append(float(ts[k]))
        for k in np.flatnonzero(sg[:-1] * sg[1:] < 0):
            a, b = float(ts[k]), float(ts[k + 1])
            fa = float(vals[k])
            for _ in range(200):  # bisection to machine precision
                m = 0.5 * (a + b)
                if m <= a or m >= b:
                    break
                fm = float(fn(m))
                if fm == 0:
                    a = b = m
                    break
                if (fm > 0) == (fa > 0):
                    a, fa = m, fm
                else:
                    b = m
            out.append(b)
    return out


class _Sampler:
    """Evaluates a callable of time on arrays, or sample by sample when it needs scalars."""

    def __init__(self, fn: Callable[..., Any], name: str):
        self.fn = fn
        self.name = name
        self.scalar = False

    def _fail(self, exc: BaseException) -> ParameterError:
        return ParameterError(
            f"input {self.name}: the callable failed ({type(exc).__name__}: {exc}); the "
            f"expected form is u(t) taking a time in s (a float, or an array of times) and "
            f"returning a finite number (or an array of the shape of t)",
            parameter=self.name)

    def many(self, ts: np.ndarray) -> np.ndarray:
        if not self.scalar:
            try:
                with np.errstate(all="ignore"):
                    vals = np.asarray(self.fn(ts), dtype=float).reshape(-1)
                if vals.size == 1:
                    vals = np.full(ts.size, float(vals[0]))
                if vals.size == ts.size:
                    return vals
            except Exception:  # noqa: BLE001 - a user callable that only takes scalars
                pass
            self.scalar = True
        try:
            return np.array([float(np.asarray(self.fn(float(t)), dtype=float).reshape(-1)[0])
                             for t in ts])
        except Exception as exc:  # noqa: BLE001 - reported as the expected form
            raise self._fail(exc) from None

    def one(self, t: float) -> float:
        return float(self.many(np.array([t]))[0])


def _sorted_unique(values: Any) -> np.ndarray:
    """``np.unique`` of floats without importing ``numpy.ma`` (20 ms on first use)."""
    v = np.sort(np.asarray(values, dtype=float))
    return v[np.concatenate([[True], np.diff(v) > 0])] if v.size else v


def _sampled(fn: Callable[..., Any], name: str, t0: float, t1: float, dt: float,
             extra: Sequence[float]) -> tuple[Any, list[float], str]:
    """A linear interpolant of ``fn`` with its jumps located; returns (u(t) SX fn, jumps,
    a digest of the samples)."""
    sampler = _Sampler(fn, name)
    # the samples are aligned on the first stated breakpoint (a sampled record's first
    # sample), so a signal that is linear between its own samples is reproduced exactly
    origin = float(min(extra)) if len(extra) else t0
    k0 = math.floor((t0 - origin) / dt)
    k1 = math.ceil((t1 - origin) / dt) + 1
    grid = origin + dt * np.arange(k0, k1 + 1)
    ts = _sorted_unique(np.concatenate([np.clip(grid, t0, None),
                                        [e for e in extra if t0 <= e <= t1 + dt]]))
    vals = sampler.many(ts)
    if not np.all(np.isfinite(vals)):
        k = int(np.argmax(~np.isfinite(vals)))
        raise ParameterError(f"input {name}: the callable gives {vals[k]!r} at t = {ts[k]:.6g}"
                             f" (inputs must be finite)", parameter=name)
    jumps: list[float] = []
    d = np.abs(np.diff(vals))
    if d.size:
        scale = max(float(np.max(np.abs(vals))), 1e-300)
        thresh = max(1e-9 * scale, 20.0 * float(np.median(d)))
        cand = np.flatnonzero(d > thresh)
        if cand.size > 256:  # the largest changes only
            cand = cand[np.argsort(d[cand])[-256:]]
        knots_t, knots_v = list(ts), list(vals)
        for k in sorted(int(c) for c in cand):
            a, b = float(ts[k]), float(ts[k + 1])
            fa, fb = float(vals[k]), float(vals[k + 1])
            jump = abs(fb - fa)
            for _ in range(60):
                m = 0.5 * (a + b)
                if m <= a or m >= b:
                    break
                fm = sampler.one(m)
                if abs(fm - fa) >= abs(fb - fm):
                    b, fb = m, fm
                else:
                    a, fa = m, fm
            if abs(fb - fa) > 0.5 * jump and b - a <= 1e-9 * max(1.0, abs(b)):
                jumps.append(b)
                knots_t += [a, b]
                knots_v += [fa, fb]
        order = np.argsort(knots_t, kind="stable")
        kt = np.asarray(knots_t)[order]
        kv = np.asarray(knots_v)[order]
        keep = np.concatenate([[True], np.diff(kt) > 0])
        ts, vals = kt[keep], kv[keep]
    interp = ca.interpolant(f"u_{abs(hash(name))}", "linear", [ts], vals)
    digest = hashlib.sha1(np.ascontiguousarray(ts).tobytes()
                          + np.ascontiguousarray(vals).tobytes()).hexdigest()
    return interp, jumps, digest


def _feedback_callable(spec: Any) -> bool:
    """A plain callable taking (t, x, y): refused (see the message)."""
    try:
        sig = inspect.signature(spec)
    except (TypeError, ValueError):
        return False
    pos = [p for p in sig.parameters.values()
           if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
           and p.default is p.empty]
    return len(pos) >= 2


def plan_inputs(model: Any, inputs: Mapping[str, Any] | None, t0: float, t1: float,
                input_dt: float | None = None, as_params: bool = False) -> InputPlan:
    """Resolve the input specs of a run into one expression, breakpoints and a step bound.

    Parameters
    ----------
    model : CompiledModel
    inputs : mapping
        Input name -> spec (see the module docstring). Inputs not given keep their
        nominal value.
    t0, t1 : float
        The run's interval.
    input_dt : float, optional
        Sampling interval of callables without an exact expression (default: the
        callable's own ``shortest_feature()`` if it states one, else ``(t1 - t0) / 4000``,
        at least 1e-4 s). The solver's step is bounded by it.
    as_params : bool
        Inputs given as numbers become symbols (``plan.num_syms``, values in
        ``plan.num_values``), so runs that differ only in those numbers share equations.

    Raises
    ------
    UnknownElementError
        An unknown input, or a name read by an input that is no state or output.
    AlgebraicLoopError
        An input reads an output that depends on an input.
    ParameterError
        A spec of the wrong form, or a non-finite value.
    """
    s = model.system
    given = dict(inputs or {})
    unknown = [k for k in given if k not in s.inputs]
    if unknown:
        raise UnknownElementError(
            f"{s.name}: no input named {unknown[0]!r}; inputs are: "
            f"{', '.join(s.inputs[:12]) or 'none'}{' ...' if len(s.inputs) > 12 else ''}",
            elements=[unknown[0]])
    dt_given = input_dt is not None
    if input_dt is None:
        input_dt = max((t1 - t0) / 4000.0, 1e-4)
    elif not (math.isfinite(float(input_dt)) and float(input_dt) > 0):
        raise ParameterError(f"input_dt must be a positive time, got {input_dt!r}",
                             parameter="input_dt")
    planner = _Planner(model, t0, t1, float(input_dt), dt_given, as_params)
    rates = getattr(s, "derivative_inputs", {})
    for name in s.inputs:
        if name in rates and name not in given:  # der(NAME): the derivative of NAME's spec
            planner.items.append(derivative_input(s, planner.items, name, rates[name]))
            planner.note("der", rates[name])
            planner.why[name] = f"the time derivative of input {rates[name]}"
        else:
            planner.add(name, given.get(name, s.input_nominal.get(name, 0.0)))
    return planner.plan()


class _Planner:
    """Turns the input specs of one run, one by one, into expressions, breakpoints, a step
    bound and a structure key (see :func:`plan_inputs`)."""

    def __init__(self, model: Any, t0: float, t1: float, input_dt: float, dt_given: bool,
                 as_params: bool):
        self.model, self.s = model, model.system
        self.t0, self.t1, self.input_dt, self.dt_given = t0, t1, input_dt, dt_given
        self.as_params = as_params
        self.items: list[Any] = []
        self.bps: list[float] = []
        self.signal_bps: list[float] = []
        self.step = math.inf
        self.why: dict[str, str] = {}
        self.shared: dict[int, tuple[Any, list[float], float, str]] = {}
        self.num_syms: list[Any] = []
        self.num_vals: list[float] = []
        self.num_names: list[str] = []
        self.key: list[Any] | None = []

    def note(self, *part: Any) -> None:
        if self.key is not None:
            self.key.append(part)

    def add(self, name: str, spec: Any) -> None:
        if isinstance(spec, bool):
            raise ParameterError(f"input {name}: a boolean is not an input value",
                                 parameter=name)
        if isinstance(spec, (int, float, np.floating, np.integer)):
            self.number(name, spec)
        elif isinstance(spec, str):
            self.string(name, spec)
        elif isinstance(spec, SignalInput):
            self.signal(name, spec)
        elif callable(spec):
            self.function(name, spec)
        else:
            raise ParameterError(f"input {name}: cannot use {type(spec).__name__} as an "
                                 f"input; give a number, an expression string, a SignalInput "
                                 f"or a callable u(t)", parameter=name)

    def number(self, name: str, spec: Any) -> None:
        if not is_finite(spec):
            raise ParameterError(f"input {name} = {spec!r} is not finite", parameter=name)
        if self.as_params:
            sym = ca.SX.sym(f"input_{name}")
            self.num_syms.append(sym)
            self.num_vals.append(float(spec))
            self.num_names.append(name)
            self.items.append(sym)
            self.note("num")
        else:
            self.items.append(ca.SX(float(spec)))
            self.note("const", float(spec))

    def expression(self, text: str, name: str, locate: bool = True
                   ) -> tuple[Any, list[float]]:
        """An expression string: its value and (``locate``) the times its comparisons with
        t switch."""
        s = self.s
        ex = parse(text, where=f"input {name}")
        table = _symbols(self.model, sorted(ex.names), f"input {name}")
        val = ex.evaluate(lambda n: table[n], casadi_backend())
        roots = _compare_roots(ex.text, table, self.model.param_values, s.p, s.x, s.t,
                               self.t0, self.t1) if locate else []
        self.items.append(ca.SX(val) if isinstance(val, (int, float)) else val)
        self.note("str", text)
        return val, roots

    def string(self, name: str, spec: str) -> None:
        _, roots = self.expression(spec, name)
        self.bps += roots
        gaps = np.diff(sorted(set(roots)))
        if gaps.size and gaps.min() > 0:
            self.step = min(self.step, float(gaps.min()))
        if roots:
            self.why[name] = f"{len(roots)} comparison(s) with t"

    def signal(self, name: str, spec: SignalInput) -> None:
        s = self.s
        table = _symbols(self.model, spec.reads, f"input {name}")
        try:
            val = spec.build(dict(table))
        except (KeyError, TypeError, RuntimeError, NotImplementedError) as exc:
            raise ParameterError(f"input {name}: SignalInput.build failed "
                                 f"({type(exc).__name__}: {exc}); it gets a mapping of "
                                 f"'t' and {', '.join(spec.reads) or 'no names'} to "
                                 f"CasADi SX and must return a scalar SX",
                                 parameter=name) from None
        if isinstance(val, (int, float)):
            val = ca.SX(float(val))
        if not isinstance(val, ca.SX) or val.numel() != 1:
            raise ParameterError(f"input {name}: SignalInput.build must return a scalar "
                                 f"casadi.SX, got {type(val).__name__}", parameter=name)
        extra = set(ca.symvar(val)) - set(ca.symvar(ca.vertcat(s.x, s.t, s.p)))
        if extra:
            raise ParameterError(f"input {name}: SignalInput.build used symbols that are "
                                 f"not the model's ({', '.join(map(str, extra))}); build "
                                 f"from the mapping it is given", parameter=name)
        self.items.append(val)
        if self.key is not None:
            self.key = None if ca.n_nodes(val) > 20000 else self.key + [("sig", str(val))]
        self.bps += list(spec.breakpoints)
        self.signal_bps += list(spec.breakpoints)
        if spec.max_step is not None:
            self.step = min(self.step, spec.max_step)
        self.why[name] = spec.description or "SignalInput"

    def function(self, name: str, spec: Callable[..., Any]) -> None:
        stated_bps, stated_step = _stated(spec, f"input {name}")
        expr_text = spec.expression() if hasattr(spec, "expression") else None
        if isinstance(expr_text, str):
            # an exact expression of t offered by the signal itself (e.g. a 1-cos gust);
            # a signal that states its breakpoints is trusted (no search for them)
            _, roots = self.expression(expr_text, name,
                                       locate=_method(spec, "breakpoints") is None)
            self.bps += roots + stated_bps
            self.step = min(self.step, stated_step)
            self.why[name] = f"exact expression of {type(spec).__name__}"
            return
        if _feedback_callable(spec):
            raise ParameterError(
                f"input {name}: a callable of (t, x, y) is not supported (its Jacobian "
                f"would be finite differences through a callback); give "
                f"SignalInput(build, reads=(...)) instead, which enters the Jacobian "
                f"exactly, or a callable u(t) of time only", parameter=name)
        if id(spec) in self.shared:
            val, jumps, dt, digest = self.shared[id(spec)]
        else:
            # a signal that states its shortest feature (a sampled record's spacing) is
            # sampled at it, unless input_dt asks for finer
            dt = stated_step if math.isfinite(stated_step) and not self.dt_given else \
                min(self.input_dt, stated_step)
            interp, jumps, digest = _sampled(spec, name, self.t0, self.t1, dt, stated_bps)
            val = interp(self.s.t)
            self.shared[id(spec)] = (val, jumps, dt, digest)
        self.items.append(val)
        self.note("sampled", digest)
        self.bps += jumps + stated_bps
        self.step = min(self.step, dt)
        self.why[name] = f"sampled every {dt:.3g} s, {len(jumps)} jump(s) located"

    def jumps(self, expr: Any, syms: Any, bps: list[float]) -> list[float]:
        """The breakpoints where some input's value jumps: the integration restarts there.
        At the others (a kink, a jump in curvature) the input is continuous, and the step
        bound alone keeps the solver from stepping over the feature. Breakpoints that a
        SignalInput states are always kept (its value depends on the state)."""
        if not bps:
            return bps
        s = self.s
        keep = set(self.signal_bps)
        ts = np.asarray(bps, dtype=float)
        eps = 1e-9 * np.maximum(1.0, np.abs(ts))
        fn = ca.Function("u", [s.x, s.t, s.p, syms], [expr])
        args = (s.x0, None, self.model.param_values, np.asarray(self.num_vals, dtype=float))
        left = np.asarray(fn(args[0], ca.DM(ts - eps).T, args[2], args[3])).reshape(-1, ts.size)
        right = np.asarray(fn(args[0], ca.DM(ts + eps).T, args[2], args[3])).reshape(-1,
                                                                                  ts.size)
        scale = 1e-6 * (1.0 + np.maximum(np.abs(left), np.abs(right)))
        jump = np.any(np.abs(right - left) > scale, axis=0) | ~np.all(
            np.isfinite(left) & np.isfinite(right), axis=0)
        return [b for b, j in zip(bps, jump, strict=True) if j or b in keep]

    def plan(self) -> InputPlan:
        s, t0, t1 = self.s, self.t0, self.t1
        expr = ca.vertcat(*self.items) if self.items else ca.SX(0, 1)
        tol = 1e-12 * max(1.0, abs(t0), abs(t1))
        merged: list[float] = []
        for b in sorted(b for b in self.bps if t0 + tol < b < t1 - tol):
            if not merged or b - merged[-1] > tol:
                merged.append(b)
        reads = bool(s.x.numel()) and bool(ca.depends_on(expr, s.x)) if self.items else False
        syms = ca.vertcat(*self.num_syms) if self.num_syms else ca.SX(0, 1)
        merged = self.jumps(expr, syms, merged)
        return InputPlan(expr, np.asarray(merged, dtype=float), self.step, reads, self.why,
                         syms, np.asarray(self.num_vals, dtype=float),
                         tuple(self.num_names), None if self.key is None else tuple(self.key))


def segment_inputs(system: Any, plan: InputPlan) -> tuple[Any, Any]:
    """The input vector as the solver reads it inside a segment, and the segment's
    symbols ``(segment_a, segment_b)`` (none when the plan has no breakpoints).

    Inside a segment ``[a, b]`` the inputs are read strictly inside it: at its ends they
    take their one-sided limits, so that an implicit step ending at a jump does not see
    the value after the jump.
    """
    uexpr = plan.expr
    if not (plan.breakpoints.size and system.u.numel()):
        return uexpr, ca.SX(0, 1)
    a_sym, b_sym = ca.SX.sym("segment_a"), ca.SX.sym("segment_b")
    d = 1e-7 * (b_sym - a_sym)
    t_in = ca.fmin(ca.fmax(system.t, a_sym + d), b_sym - d)
    return ca.substitute(uexpr, system.t, t_in), ca.vertcat(a_sym, b_sym)
