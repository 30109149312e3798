"""Bond-graph elements: their laws, units, sign conventions and causal constraints.

Sign convention (for every element)
-----------------------------------
Each port has a *standard orientation* of its bond's half-arrow: **into** the element for
I, C, R, junctions, sensors and port 1 of TF/MTF/GY/MGY; **out of** the element for
sources and port 2 of the two-ports. A bond drawn the other way has its *flow* negated in
the element's law (``f_port = sigma * f_bond``, ``sigma = -1``); efforts are never negated.
With standard orientation, ``e * f`` is the power flowing into I, C, R and out of sources.

Causality is recorded per bond by which end *imposes the effort*. The constraints are:

======  ==========================================================
Se      imposes effort                       (fixed)
Sf      imposes flow                         (fixed)
De      effort sensor: imposes flow 0        (fixed)
Df      flow sensor: imposes effort 0        (fixed)
I       integral: imposes flow (preferred); derivative: imposes effort
C       integral: imposes effort (preferred); derivative: imposes flow
R       either (resistance: imposes effort; conductance: imposes flow)
TF/MTF  imposes effort on exactly one of its two ports
GY/MGY  imposes effort on both ports or on neither
0       receives effort on exactly one bond, imposes it on the others
1       imposes effort on exactly one bond (the one whose flow it receives)
======  ==========================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ParameterError, UnknownElementError
from .expr import Expr, is_finite, parse

# Kinds of element
SOURCES = ("Se", "Sf", "MSe", "MSf")
SENSORS = ("De", "Df")
STORAGE = ("I", "C")
TWO_PORTS = ("TF", "MTF", "GY", "MGY")
FIELDS = ("IF", "CF", "RF")
#: storage defined by its energy (a Hamiltonian): CH (H of q), IH (H of p), n ports
ENERGY_STORAGE = ("CH", "IH")
JUNCTIONS = ("0", "1")
ALL_KINDS = SOURCES + SENSORS + STORAGE + ("R",) + TWO_PORTS + JUNCTIONS + FIELDS


@dataclass
class Element:
    """Base of every element.

    Parameters
    ----------
    name : str
        Local name, unique in its component; no dots.
    params : dict
        Parameter name -> number or expression text (names of component parameters,
        signals, states ``X.p``/``X.q``, port variables ``X.e``/``X.f`` and ``t``).
    """

    name: str
    kind: str = field(init=False, default="?")
    params: dict[str, Any] = field(default_factory=dict)
    #: For modulated sources: the name of an external input (``None`` when ``value`` given).
    input: str | None = None
    #: Initial value of the element's state (I: momentum p, C: displacement q).
    initial: float = 0.0
    #: Nonlinear law (expression) overriding the linear default; see each element.
    law: str | None = None
    #: Second law for R: ``law`` is e(f), ``law_f`` is f(e).
    law_f: str | None = None
    #: Free-form description, shown in drawings and docs.
    doc: str = ""

    #: parameters that must be positive (checked at compile time)
    positive: tuple[str, ...] = field(init=False, default=())
    nonnegative: tuple[str, ...] = field(init=False, default=())
    units: dict[str, str] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or "." in self.name:
            raise ParameterError(
                f"element name {self.name!r} must be a non-empty name without dots")
        for key, val in list(self.params.items()):
            if isinstance(val, (int, float)) and not isinstance(val, bool):
                if not is_finite(val):
                    raise ParameterError(
                        f"{self.name}.{key} = {val!r} is not finite",
                        parameter=f"{self.name}.{key}", elements=[self.name])

    # -- ports -------------------------------------------------------------------------
    @property
    def n_ports(self) -> int | None:
        """Number of ports: 1, 2, or ``None`` for junctions (any number)."""
        if self.kind in JUNCTIONS:
            return None
        if self.kind in TWO_PORTS:
            return 2
        if self.kind in FIELDS or self.kind in ENERGY_STORAGE:
            return self._field_ports()
        return 1

    def _field_ports(self) -> int:
        return int(getattr(self, "ports", 1))

    def param_exprs(self) -> dict[str, Expr]:
        """Parsed parameter expressions."""
        return {k: parse(v, where=f"{self.name}.{k}") for k, v in self.params.items()}

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"type": self.kind}
        d.update(self.params)
        if self.input is not None:
            d["input"] = self.input
        if self.initial:
            d["initial"] = self.initial
        if self.law is not None:
            d["law"] = self.law
        if self.law_f is not None:
            d["law_f"] = self.law_f
        if self.doc:
            d["doc"] = self.doc
        return d


class _Simple(Element):
    """An element with (at most) one main parameter. Subclasses set the class attributes."""

    KIND = "?"
    PNAME: str | None = None
    UNIT = ""
    POSITIVE = False
    NONNEG = False

    def __init__(self, name: str, value: Any = None, *, input: str | None = None,
                 initial: float = 0.0, law: str | None = None, law_f: str | None = None,
                 doc: str = "", **kw: Any) -> None:
        kind, pname = self.KIND, self.PNAME
        params: dict[str, Any] = {}
        if pname is not None:
            if value is None:
                value = kw.pop(pname, None)
            if value is None and law is None and law_f is None and kind not in ("MSe", "MSf"):
                raise ParameterError(f"{kind} element {name!r} needs {pname!r}",
                                     parameter=f"{name}.{pname}", elements=[name])
            if value is not None:
                params[pname] = value
        elif value is not None:
            raise ParameterError(f"{kind} element {name!r} takes no parameter",
                                 parameter=name, elements=[name])
        if kw:
            extra = ", ".join(sorted(kw))
            raise ParameterError(f"{kind} element {name!r}: unknown parameter(s) {extra}",
                                 parameter=f"{name}.{sorted(kw)[0]}", elements=[name])
        super().__init__(name=name, params=params, input=input, initial=initial,
                         law=law, law_f=law_f, doc=doc)
        self.kind = kind
        if kind in ("MSe", "MSf") and value is None and input is None:
            self.input = name
        self.positive = (pname,) if (self.POSITIVE and pname) else ()
        self.nonnegative = (pname,) if (self.NONNEG and pname) else ()
        self.units = {pname: self.UNIT} if pname else {}


class Se(_Simple):
    """Effort source: ``e = effort`` (a number or an expression of ``t`` and signals).
    Standard bond orientation: out of the source."""

    KIND, PNAME = "Se", "effort"


class Sf(_Simple):
    """Flow source: ``f = flow``. Standard orientation: out of the source."""

    KIND, PNAME = "Sf", "flow"


class MSe(_Simple):
    """Modulated effort source. Either ``effort=expr`` (of ``t``, inputs and any signal)
    or ``input=name``: a named external input of the model.

    When neither is given (``MSe("V")``), the source reads an input named after the
    element (``V``), created silently with nominal value 0: a simulation that does not
    set it in ``inputs=`` and a linearization without ``u0`` use 0.
    :meth:`BondGraph.validate` warns (:class:`UndeclaredInputWarning`) about such inputs;
    declare them with :meth:`BondGraph.input` to give a nominal value and silence it.
    """

    KIND, PNAME = "MSe", "effort"


class MSf(_Simple):
    """Modulated flow source; see :class:`MSe`."""

    KIND, PNAME = "MSf", "flow"


class I(_Simple):  # noqa: E742 - the bond-graph name
    """Inertia. State p (momentum); ``dp/dt = e``, ``f = p / inertance`` (or ``f = law``
    in ``p``). Units of inertance: kg, kg m^2 or H."""

    KIND, PNAME, UNIT, POSITIVE = "I", "inertance", "kg | kg m^2 | H", True


class C(_Simple):
    """Compliance. State q (displacement); ``dq/dt = f``, ``e = q / capacitance`` (or
    ``e = law`` in ``q``). Units of capacitance: m/N, rad/(N m) or F."""

    KIND, PNAME, UNIT, POSITIVE = "C", "capacitance", "m/N | rad/(N m) | F", True


class R(_Simple):
    """Resistor. ``e = resistance * f``; nonlinear: ``law`` gives e in terms of ``f`` and
    ``law_f`` gives f in terms of ``e``; a nonlinear R supports only the causalities whose
    law is given. Units: N s/m, N m s or ohm."""

    KIND, PNAME, UNIT, NONNEG = "R", "resistance", "N s/m | N m s | ohm", True


class TF(_Simple):
    """Transformer: ``e1 = ratio * e2``, ``f2 = ratio * f1``."""

    KIND, PNAME = "TF", "ratio"


class MTF(_Simple):
    """Modulated transformer: ``e1 = m * e2``, ``f2 = m * f1`` with ``m`` any expression
    of states, signals and ``t`` (e.g. ``l*cos(theta)``)."""

    KIND, PNAME = "MTF", "modulus"


class GY(_Simple):
    """Gyrator: ``e1 = ratio * f2``, ``e2 = ratio * f1``."""

    KIND, PNAME = "GY", "ratio"


class MGY(_Simple):
    """Modulated gyrator: ``e1 = m * f2``, ``e2 = m * f1``."""

    KIND, PNAME = "MGY", "modulus"


class Zero(_Simple):
    """0-junction: common effort, ``sum(sigma_i f_i) = 0``."""

    KIND = "0"


class One(_Simple):
    """1-junction: common flow, ``sum(sigma_i e_i) = 0``."""

    KIND = "1"


class De(_Simple):
    """Effort sensor: draws no flow; its effort is the signal ``X.e``."""

    KIND = "De"


class Df(_Simple):
    """Flow sensor: imposes no effort; its flow is the signal ``X.f``."""

    KIND = "Df"


class _Field(Element):
    """A multiport field of ``n`` ports with a constant matrix (entries are numbers or
    expressions of parameters), every port in the standard orientation *into* the field.

    The matrix is given as ``matrix=[[...], ...]`` or, as in model files, by entries
    ``m1_1, m1_2, ...`` (1-based) with ``ports=n``. Ports are ``X.1 ... X.n``.
    """

    KIND = "?"
    LAW = ""

    def __init__(self, name: str, matrix: Any = None, *, ports: int | None = None,
                 doc: str = "", **entries: Any) -> None:
        params: dict[str, Any] = {}
        if matrix is not None:
            rows = [list(r) for r in matrix]
            n = len(rows)
            if n == 0 or any(len(r) != n for r in rows):
                raise ParameterError(f"{self.KIND} field {name!r}: the matrix must be square "
                                     f"and non-empty", parameter=f"{name}.matrix",
                                     elements=[name])
            for i, r in enumerate(rows, 1):
                for j, v in enumerate(r, 1):
                    params[f"m{i}_{j}"] = v
        else:
            if ports is None or int(ports) < 1:
                raise ParameterError(f"{self.KIND} field {name!r} needs matrix=[[...]] or "
                                     f"ports=n with entries m1_1 ...", parameter=f"{name}.ports",
                                     elements=[name])
            n = int(ports)
            for i in range(1, n + 1):
                for j in range(1, n + 1):
                    key = f"m{i}_{j}"
                    if key not in entries:
                        raise ParameterError(f"{self.KIND} field {name!r}: entry {key} is "
                                             f"missing", parameter=f"{name}.{key}",
                                             elements=[name])
                    params[key] = entries.pop(key)
        if entries:
            raise ParameterError(f"{self.KIND} field {name!r}: unknown parameter(s) "
                                 f"{', '.join(sorted(entries))}",
                                 parameter=f"{name}.{sorted(entries)[0]}", elements=[name])
        super().__init__(name=name, params=params, doc=doc)
        self.kind = self.KIND
        self.ports = n

    def matrix_entry(self, i: int, j: int) -> Any:
        return self.params[f"m{i}_{j}"]

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"type": self.kind, "ports": self.ports}
        d.update(self.params)
        if self.doc:
            d["doc"] = self.doc
        return d


class IF(_Field):
    """Multiport inertia field: states ``p_1..p_n``, ``dp_k/dt = e_k``, flows
    ``f = M^-1 p`` with the (symmetric, positive definite) inertance matrix ``M``; energy
    ``p' M^-1 p / 2``. Integral causality on every port (a mass matrix)."""

    KIND = "IF"


class CF(_Field):
    """Multiport compliance field: states ``q_1..q_n``, ``dq_k/dt = f_k``, efforts
    ``e = K q`` with the (symmetric) stiffness matrix ``K`` given as the matrix; energy
    ``q' K q / 2``. Integral causality on every port."""

    KIND = "CF"


class RF(_Field):
    """Multiport resistor field: ``e = R f`` with the resistance matrix ``R``
    (resistance causality on every port); dissipates ``f' R f``."""

    KIND = "RF"


class _EnergyStorage(Element):
    """Storage defined by its energy ``H`` (a Hamiltonian) of ``n`` ports.

    ``energy`` is an expression of the element's states (``q1 ... qn`` for CH, ``p1 ...
    pn`` for IH; ``q``/``p`` as well when ``n = 1``), of its own parameters (keywords)
    and of the component's names. The engine derives the port variables by
    differentiating ``H`` (CasADi AD): efforts ``e_k = dH/dq_k`` (CH) or flows
    ``f_k = dH/dp_k`` (IH); the energy audit uses ``H`` itself. Every port takes integral
    causality, in the standard orientation into the element; ports ``X.1 ... X.n`` (a
    one-port also ``X``), states ``q_X.1 ...`` / ``p_X.1 ...``.
    """

    KIND = "?"
    STATE = "q"

    def __init__(self, name: str, energy: str, *, ports: int = 1,
                 initial: Any = 0.0, doc: str = "", **params: Any) -> None:
        if isinstance(ports, bool) or not isinstance(ports, int) or ports < 1:
            raise ParameterError(f"{self.KIND} element {name!r}: ports must be a whole "
                                 f"number >= 1, got {ports!r}", parameter=f"{name}.ports",
                                 elements=[name])
        if not isinstance(energy, str) or not energy.strip():
            raise ParameterError(f"{self.KIND} element {name!r} needs energy='H(...)', an "
                                 f"expression of its states", parameter=f"{name}.energy",
                                 elements=[name])
        init = [float(v) for v in np.atleast_1d(np.asarray(initial, dtype=float)).ravel()]
        if len(init) == 1 and ports > 1:
            init = init * ports
        if len(init) != ports or not all(is_finite(v) for v in init):
            raise ParameterError(f"{self.KIND} element {name!r}: initial must be {ports} "
                                 f"finite number(s), got {initial!r}",
                                 parameter=f"{name}.initial", elements=[name])
        reserved = self.local_names(ports)
        clash = sorted(set(params) & set(reserved))
        if clash:
            raise ParameterError(f"{self.KIND} element {name!r}: parameter name(s) "
                                 f"{', '.join(clash)} are its states", parameter=clash[0],
                                 elements=[name])
        super().__init__(name=name, params=dict(params), law=energy, doc=doc)
        self.kind = self.KIND
        self.ports = ports
        self.initials = init
        self.initial = init[0]
        parse(energy, where=f"{name}.energy")

    @classmethod
    def local_names(cls, n: int) -> list[str]:
        """The state names the energy may use."""
        names = [f"{cls.STATE}{k}" for k in range(1, n + 1)]
        return names + [cls.STATE] if n == 1 else names

    @property
    def energy(self) -> str:
        return str(self.law)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"type": self.kind, "ports": self.ports, "energy": self.energy}
        d.update(self.params)
        if any(self.initials):
            d["initial"] = list(self.initials)
        if self.doc:
            d["doc"] = self.doc
        return d


class CH(_EnergyStorage):
    """Compliance storage from its energy ``H(q1..qn)``: ``dq_k/dt = f_k``,
    ``e_k = dH/dq_k``. E.g. a hardening spring ``CH("s", "k*q**2/2 + a*q**4/4", k=1,
    a=0.1)``.

    Parameters
    ----------
    name : str
        The element's name.
    energy : str
        The stored energy as an expression of its states (``q1 ... qn``, or ``q``
        for a one-port), its own parameters and the component's names.
    ports : int, default 1
        Number of ports (and states).
    initial : float or sequence of float, default 0
        Initial states (one value for every port, or one per port).
    doc : str, optional
        A description.
    **params
        The energy's own parameters (numbers or expressions).

    Raises
    ------
    ParameterError
        For a bad port count, an empty energy, non-finite initial values or a parameter
        named like a state.
    ExpressionError
        For an energy that is not a safe expression.
    """

    KIND = "CH"
    STATE = "q"


class IH(_EnergyStorage):
    """Inertia storage from its energy ``H(p1..pn)``: ``dp_k/dt = e_k``,
    ``f_k = dH/dp_k``.

    Parameters
    ----------
    name : str
        The element's name.
    energy : str
        The stored energy as an expression of its states (``p1 ... pn``, or ``p``
        for a one-port), its own parameters and the component's names.
    ports : int, default 1
        Number of ports (and states).
    initial : float or sequence of float, default 0
        Initial states (one value for every port, or one per port).
    doc : str, optional
        A description.
    **params
        The energy's own parameters (numbers or expressions).

    Raises
    ------
    ParameterError
        For a bad port count, an empty energy, non-finite initial values or a parameter
        named like a state.
    ExpressionError
        For an energy that is not a safe expression.
    """

    KIND = "IH"
    STATE = "p"


ELEMENT_TYPES: dict[str, type[Element]] = {
    "Se": Se, "Sf": Sf, "MSe": MSe, "MSf": MSf, "I": I, "C": C, "R": R, "TF": TF,
    "MTF": MTF, "GY": GY, "MGY": MGY, "0": Zero, "1": One, "De": De, "Df": Df,
    "IF": IF, "CF": CF, "RF": RF, "CH": CH, "IH": IH,
}

#: The main parameter of each kind (``None`` when it has none).
MAIN_PARAM: dict[str, str | None] = {
    "Se": "effort", "Sf": "flow", "MSe": "effort", "MSf": "flow", "I": "inertance",
    "C": "capacitance", "R": "resistance", "TF": "ratio", "MTF": "modulus", "GY": "ratio",
    "MGY": "modulus", "0": None, "1": None, "De": None, "Df": None,
    "IF": None, "CF": None, "RF": None, "CH": None, "IH": None,
}


def make_element(kind: str, name: str, **kw: Any) -> Element:
    """Build an element by its kind (``"I"``, ``"0"``, ``"MTF"`` ...).

    Raises
    ------
    UnknownElementError
        For a kind that is not an element type (the message lists the known ones).
    """
    try:
        cls = ELEMENT_TYPES[kind]
    except (KeyError, TypeError):
        raise UnknownElementError(
            f"element {name!r}: unknown element type {kind!r}; known: {', '.join(ALL_KINDS)}",
            elements=[name]) from None
    return cls(name, **kw)


def standard_into(kind: str, port: int) -> bool:
    """Whether the standard orientation of ``port`` of ``kind`` points into the element."""
    if kind in SOURCES:
        return False
    if kind in TWO_PORTS:
        return port == 0
    return True
