"""Build gusts from plain dictionaries, so model files and sweep specs can name them.

A spec is a mapping with a ``"kind"`` and the constructor arguments of that kind, e.g.::

    {"kind": "one_minus_cosine", "amplitude": 25, "length_m": 10, "airspeed": 5}
    {"kind": "dryden", "component": "w", "altitude_m": 20, "intensity": "moderate",
     "airspeed": 5, "duration": 30, "dt": 0.01, "seed": 3}
    {"kind": "sum", "terms": [{"kind": "step", "amplitude": 1}, {...}]}

Kinds (keys in brackets are optional and take the constructor default):

=================== ==========================================================================
``zero``            (none)
``step``            amplitude, [t_start]
``ramp``            amplitude, t_start, rise_time
``pulse``           amplitude, t_start, duration
``one_minus_cosine`` amplitude, length_m, airspeed, [t_start], [hold]
``dryden``          component, sigma, length_m, airspeed, duration, [dt], [seed], [t_start];
                    or altitude_m and [intensity] (default "light") instead of sigma and
                    length_m, which then come from :func:`low_altitude_parameters`
``von_karman``      as ``dryden``
``sum``             terms (a list of specs)
=================== ==========================================================================

An unknown kind, an unknown key or a missing key raises
:class:`~featherbond.gusts.errors.GustError` naming it and listing the valid ones.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import Any

from .base import Gust, SumGust, ZeroGust
from .discrete import OneMinusCosineGust, PulseGust, RampGust, StepGust
from .errors import GustError
from .turbulence import DrydenTurbulence, VonKarmanTurbulence, low_altitude_parameters

__all__ = ["make_gust", "gust_kinds", "register_gust_kind"]


class _Kind:
    """A registered kind: its builder and the keys it accepts."""

    def __init__(
        self,
        builder: Callable[[dict[str, Any]], Gust],
        required: tuple[str, ...],
        optional: tuple[str, ...],
    ) -> None:
        self.builder = builder
        self.required = required
        self.optional = optional

    @property
    def keys(self) -> tuple[str, ...]:
        return self.required + self.optional


def _signature_keys(cls: type[Gust]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    required: list[str] = []
    optional: list[str] = []
    for name, par in inspect.signature(cls.__init__).parameters.items():
        if name == "self" or par.kind in (par.VAR_POSITIONAL, par.VAR_KEYWORD):
            continue
        (required if par.default is inspect.Parameter.empty else optional).append(name)
    return tuple(required), tuple(optional)


def _class_kind(cls: type[Gust]) -> _Kind:
    required, optional = _signature_keys(cls)

    def build(args: dict[str, Any]) -> Gust:
        return cls(**args)

    return _Kind(build, required, optional)


def _turbulence_kind(cls: type[DrydenTurbulence] | type[VonKarmanTurbulence]) -> _Kind:
    required, optional = _signature_keys(cls)
    # sigma and length_m may be replaced by altitude_m (+ intensity); checked in build().
    req = tuple(k for k in required if k not in ("sigma", "length_m"))
    opt = ("sigma", "length_m", "altitude_m", "intensity") + optional

    def build(args: dict[str, Any]) -> Gust:
        kwargs = dict(args)
        if "altitude_m" in kwargs:
            clash = [k for k in ("sigma", "length_m") if k in kwargs]
            if clash:
                raise GustError(
                    f"give either altitude_m (with intensity) or sigma and length_m, not both; "
                    f"got altitude_m and {', '.join(clash)}",
                    parameter=clash[0],
                )
            params = low_altitude_parameters(
                kwargs.pop("altitude_m"), kwargs.pop("intensity", "light")
            )
            kwargs["sigma"] = params.sigma(kwargs["component"])
            kwargs["length_m"] = params.length_m(kwargs["component"])
        else:
            if "intensity" in kwargs:
                raise GustError(
                    "key 'intensity' needs 'altitude_m'; got intensity without it",
                    parameter="intensity",
                )
            missing = [k for k in ("sigma", "length_m") if k not in kwargs]
            if missing:
                raise GustError(
                    f"missing key {missing[0]!r}: give sigma and length_m, "
                    "or altitude_m (with optional intensity)",
                    parameter=missing[0],
                )
        return cls(**kwargs)

    return _Kind(build, req, opt)


def _build_sum(args: dict[str, Any]) -> Gust:
    terms = args["terms"]
    if isinstance(terms, (str, bytes, Mapping)) or not hasattr(terms, "__iter__"):
        raise GustError(f"terms must be a list of gust specs, got {terms!r}", parameter="terms")
    gusts = [make_gust(term) for term in terms]
    if not gusts:
        raise GustError(
            "terms must contain at least one gust spec, got an empty list", parameter="terms"
        )
    return SumGust(gusts)


_REGISTRY: dict[str, _Kind] = {
    "zero": _Kind(lambda args: ZeroGust(), (), ()),
    "step": _class_kind(StepGust),
    "ramp": _class_kind(RampGust),
    "pulse": _class_kind(PulseGust),
    "one_minus_cosine": _class_kind(OneMinusCosineGust),
    "dryden": _turbulence_kind(DrydenTurbulence),
    "von_karman": _turbulence_kind(VonKarmanTurbulence),
    "sum": _Kind(_build_sum, ("terms",), ()),
}


def gust_kinds() -> list[str]:
    """The kinds :func:`make_gust` accepts, sorted.

    Returns
    -------
    list of str
    """
    return sorted(_REGISTRY)


def register_gust_kind(name: str, cls: type[Gust], *, overwrite: bool = False) -> None:
    """Make a :class:`Gust` subclass available to :func:`make_gust` under ``name``.

    The accepted keys are the parameters of ``cls.__init__`` (those with defaults are
    optional).

    Parameters
    ----------
    name : str
        Kind name used in specs.
    cls : type
        A subclass of :class:`Gust`.
    overwrite : bool, default False
        Allow replacing an existing kind.

    Raises
    ------
    GustError
        If ``cls`` is not a Gust subclass or ``name`` is taken and ``overwrite`` is false.
    """
    if not isinstance(name, str) or not name:
        raise GustError(f"name must be a non-empty string, got {name!r}", parameter="name")
    if not (isinstance(cls, type) and issubclass(cls, Gust)):
        raise GustError(f"cls must be a subclass of Gust, got {cls!r}", parameter="cls")
    if name in _REGISTRY and not overwrite:
        raise GustError(
            f"gust kind {name!r} is already registered (pass overwrite=True)", parameter="name"
        )
    _REGISTRY[name] = _class_kind(cls)


def make_gust(spec: Mapping[str, Any]) -> Gust:
    """Build a gust from a plain dictionary naming its ``kind`` and parameters.

    Parameters
    ----------
    spec : mapping
        ``{"kind": <name>, <parameter>: <value>, ...}``; see the module docstring for the
        kinds and their keys. Values are in the units of the constructors (m, m/s, s).

    Returns
    -------
    Gust

    Raises
    ------
    GustError
        For a non-mapping spec, a missing or unknown ``kind``, an unknown or missing key
        (the message names it and lists the valid ones) or invalid parameter values.

    Examples
    --------
    >>> g = make_gust({"kind": "one_minus_cosine", "amplitude": 25, "length_m": 10,
    ...                "airspeed": 5})
    >>> float(g(2.0))
    25.0
    """
    if not isinstance(spec, Mapping):
        raise GustError(f"a gust spec must be a dict, got {spec!r}", parameter="spec")
    valid_kinds = ", ".join(gust_kinds())
    if "kind" not in spec:
        raise GustError(
            f"gust spec has no 'kind' key; valid kinds: {valid_kinds}", parameter="kind"
        )
    kind_name = spec["kind"]
    if not isinstance(kind_name, str) or kind_name not in _REGISTRY:
        raise GustError(
            f"unknown gust kind {kind_name!r}; valid kinds: {valid_kinds}", parameter="kind"
        )
    kind = _REGISTRY[kind_name]
    args = {k: v for k, v in spec.items() if k != "kind"}
    valid_keys = ", ".join(("kind",) + kind.keys)
    for key in args:
        if key not in kind.keys:
            raise GustError(
                f"unknown key {key!r} for gust kind {kind_name!r}; valid keys: {valid_keys}",
                parameter=key,
            )
    for key in kind.required:
        if key not in args:
            raise GustError(
                f"missing key {key!r} for gust kind {kind_name!r}; valid keys: {valid_keys}",
                parameter=key,
            )
    return kind.builder(args)
