"""Vehicle parameter files: every value with its unit and its source.

A vehicle file is TOML with one table per subsystem and, per parameter, an inline table
``{ value = ..., unit = "...", source = "..." }``. The source is a row of the paper's
Table 2, a statement of its text, or ``"assumption: <reason>"``.
"""

from __future__ import annotations

import copy
import math
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ..bondgraph.errors import ModelFileError, ParameterError

#: parameters that may be zero or negative (everything else must be positive)
MAY_BE_ZERO = {"mechanism.initial_crank_angle", "feather.controller_assist",
               "body.root_offset", "flight.gravity"}
#: positions: any sign
ANY_SIGN = {"mechanism.initial_crank_angle", "mechanism.lateral_position",
            "mechanism.vertical_position"}


@dataclass
class VehicleParameter:
    """One value of a vehicle file."""

    section: str
    name: str
    value: float
    unit: str
    source: str

    @property
    def key(self) -> str:
        return f"{self.section}.{self.name}"

    @property
    def is_assumption(self) -> bool:
        return self.source.lower().startswith("assumption")


class VehicleParameters:
    """The parameters of a vehicle, by ``section.name``.

    Examples
    --------
    >>> p = VehicleParameters.load()            # the packaged SmartBird-like vehicle
    >>> p["motor.voltage"]
    7.2
    >>> q = p.override({"motor.inductance": 2e-3})
    """

    def __init__(self, items: dict[str, VehicleParameter], name: str = "vehicle",
                 path: str = "") -> None:
        self._items = items
        self.name = name
        self.path = path

    # -- loading ------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path | None = None) -> VehicleParameters:
        """Load a vehicle file (default: the packaged ``smartbird.toml``)."""
        if path is None:
            text = resources.files("featherbond.uav").joinpath("data/smartbird.toml").read_text(
                encoding="utf-8")
            where = "smartbird.toml"
        else:
            where = str(path)
            try:
                text = Path(path).read_text(encoding="utf-8")
            except OSError as exc:
                raise ModelFileError(f"cannot read vehicle file: {exc}", path=where) from None
        return cls.loads(text, where)

    @classmethod
    def loads(cls, text: str, where: str = "<string>") -> VehicleParameters:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            line = getattr(exc, "lineno", None)
            raise ModelFileError(str(exc), path=where, line=line) from None
        lines = text.splitlines()

        def line_of(section: str, name: str) -> int | None:
            in_sec = False
            for i, ln in enumerate(lines, 1):
                s = ln.strip()
                if s.startswith("["):
                    in_sec = s.strip("[] ") == section
                elif in_sec and s.split("=")[0].strip() == name:
                    return i
            return None

        items: dict[str, VehicleParameter] = {}
        for section, table in data.items():
            if section in ("format", "name"):
                continue
            if not isinstance(table, dict):
                raise ModelFileError(f"{section!r} must be a table", path=where)
            for name, entry in table.items():
                ln = line_of(section, name)
                if not isinstance(entry, dict) or "value" not in entry:
                    raise ModelFileError(f"{section}.{name} must be {{ value = ..., unit = ..., "
                                         f"source = ... }}", path=where, line=ln)
                unknown = set(entry) - {"value", "unit", "source"}
                if unknown:
                    raise ModelFileError(f"{section}.{name}: unknown key(s) {sorted(unknown)}",
                                         path=where, line=ln)
                val = entry["value"]
                if isinstance(val, bool) or not isinstance(val, (int, float)):
                    raise ModelFileError(f"{section}.{name}: value must be a number",
                                         path=where, line=ln)
                if not entry.get("source"):
                    raise ModelFileError(f"{section}.{name}: every value needs a source",
                                         path=where, line=ln)
                p = VehicleParameter(section, name, float(val), str(entry.get("unit", "")),
                                     str(entry["source"]))
                try:
                    _check(p.key, p.value)
                except ParameterError as exc:
                    raise ModelFileError(str(exc), path=where, line=ln) from None
                items[p.key] = p
        return cls(items, str(data.get("name", "vehicle")), where)

    # -- access -------------------------------------------------------------------------
    def __getitem__(self, key: str) -> float:
        try:
            return self._items[key].value
        except KeyError:
            raise ParameterError(f"no vehicle parameter {key!r}; known sections: "
                                 f"{', '.join(sorted(self.sections()))}", parameter=key) from None

    def __contains__(self, key: str) -> bool:
        return key in self._items

    def __iter__(self) -> Iterator[VehicleParameter]:
        return iter(self._items.values())

    def item(self, key: str) -> VehicleParameter:
        self[key]
        return self._items[key]

    def sections(self) -> set[str]:
        return {p.section for p in self._items.values()}

    def section(self, name: str) -> dict[str, float]:
        return {p.name: p.value for p in self._items.values() if p.section == name}

    def override(self, values: Mapping[str, Any]) -> VehicleParameters:
        """A copy with some values replaced; each checked, nothing changed on error.

        Raises
        ------
        ParameterError
            Naming the parameter: unknown, not a number, or non-physical.
        """
        new = copy.deepcopy(self._items)
        for key, v in values.items():
            if key not in new:
                raise ParameterError(f"no vehicle parameter {key!r}", parameter=key)
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise ParameterError(f"vehicle parameter {key} = {v!r} is not a number",
                                     parameter=key) from None
            _check(key, fv)
            new[key].value = fv
            new[key].source = f"override (was: {new[key].source})"
        return VehicleParameters(new, self.name, self.path)

    def as_rows(self) -> list[tuple[str, float, str, str]]:
        return [(p.key, p.value, p.unit, p.source) for p in self._items.values()]


def _check(key: str, value: float) -> None:
    if not math.isfinite(value):
        raise ParameterError(f"vehicle parameter {key} = {value!r} is not finite", parameter=key)
    if key in ANY_SIGN:
        return
    if key in MAY_BE_ZERO and value < 0 or key not in MAY_BE_ZERO and value <= 0:
        raise ParameterError(f"vehicle parameter {key} = {value:g} is non-physical: it must be "
                             f"positive", parameter=key)
    if key == "feather.controller_assist" and not 0 <= value < 1:
        raise ParameterError(f"vehicle parameter {key} = {value:g} must be in [0, 1): at 1 or "
                             f"more the feather loses its static stiffness", parameter=key)


def declare_parameters(graph: Any, p: VehicleParameters,
                       rows: list[tuple[str, str, str]]) -> None:
    """Declare ``(name, vehicle key, unit)`` rows as positive parameters of ``graph``,
    with the vehicle file's values and sources."""
    for name, key, unit in rows:
        graph.parameter(name, p[key], unit=unit, positive=True, source=p.item(key).source)


def parse_assignments(items: list[str]) -> dict[str, float]:
    """Parse CLI ``--set section.name=value`` items."""
    out: dict[str, float] = {}
    for it in items:
        key, sep, val = it.partition("=")
        if not sep:
            raise ParameterError(f"--set expects section.name=value, got {it!r}", parameter=it)
        try:
            out[key.strip()] = float(val)
        except ValueError:
            raise ParameterError(f"--set {key.strip()}: {val!r} is not a number",
                                 parameter=key.strip()) from None
    return out
