"""Study files: what to run, with which parameters.

A study file is TOML with three tables::

    [study]
    name = "feathers"
    case = "featherbond.studies.toy:damped_oscillator"   # module:function
    metrics = ["peak", "energy"]

    [fixed]                      # passed to every case
    mass = 1.0

    [vary]                       # cartesian product
    stiffness = [1.0, 2.0, 4.0]                          # list form
    amplitude = { start = 0.0, stop = 35.0, num = 8 }    # linspace form
    seed = { range = [0, 10] }                           # range form -> 0..9

:func:`load_study` reads and checks such a file and returns a :class:`Study`;
:meth:`Study.cases` expands it into a deterministic list of :class:`Case`, each
with an id that is a short hash of its sorted parameters (:func:`case_id`), so the
same case gets the same id on every run and every machine.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "RESERVED_COLUMNS",
    "Case",
    "Study",
    "StudyError",
    "case_id",
    "load_study",
    "parse_study",
]

#: Column names used by the results table; no parameter or metric may use them.
RESERVED_COLUMNS = frozenset({"case_id", "status", "message", "wall_s", "worker"})

_CASE_REF = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*$")
_TOP_TABLES = ("study", "fixed", "vary")
_STUDY_KEYS = ("name", "case", "metrics", "description")
_LINSPACE_KEYS = frozenset({"start", "stop", "num"})
_ID_LENGTH = 12


class StudyError(ValueError):
    """An error in a study file or study definition.

    Parameters
    ----------
    message : str
        What is wrong.
    source : str, optional
        The file (or other origin) of the study.
    key : str, optional
        Dotted key the error is about, e.g. ``"vary.stiffness"``.
    line : int, optional
        1-based line number in the file, when known.

    Attributes
    ----------
    source, key, line
        As given, for programs that want to point at the problem.
    """

    def __init__(
        self,
        message: str,
        source: str | None = None,
        key: str | None = None,
        line: int | None = None,
    ) -> None:
        self.source = source
        self.key = key
        self.line = line
        self.detail = message
        where = source or "<study>"
        if line is not None:
            where += f", line {line}"
        if key is not None:
            where += f", key '{key}'"
        super().__init__(f"{where}: {message}")


def _canonical(params: Mapping[str, Any]) -> str:
    return json.dumps(params, sort_keys=True, separators=(",", ":"), allow_nan=False)


def case_id(params: Mapping[str, Any]) -> str:
    """Return the stable id of a case.

    Parameters
    ----------
    params : mapping
        The case's full parameters (fixed and varied), JSON-able values only.

    Returns
    -------
    str
        The first 12 hex digits of the SHA-256 of the parameters as canonical
        JSON (sorted keys, no whitespace). It depends only on the parameter names
        and values, not on their order, the process or the machine. Note that
        ``1`` and ``1.0`` are different values (an int and a float).
    """
    digest = hashlib.sha256(_canonical(params).encode("utf-8")).hexdigest()
    return digest[:_ID_LENGTH]


@dataclass(frozen=True)
class Case:
    """One point of a study.

    Attributes
    ----------
    id : str
        Stable short hash of the parameters, see :func:`case_id`.
    params : dict
        All parameters passed to the case function (fixed and varied).
    """

    id: str
    params: dict[str, Any]


@dataclass(frozen=True)
class Study:
    """A parameter study: a case function and the parameter space to run it on.

    Attributes
    ----------
    name : str
        Short name of the study.
    case : str
        The case function as ``"package.module:function"``; it is imported where
        the case runs (on the Dask worker).
    metrics : tuple of str
        The metrics to keep from each case's result. A case that does not return
        one of them is recorded as failed.
    fixed : dict
        Parameters passed unchanged to every case.
    vary : dict of str to list
        Parameters whose values are combined as a cartesian product, in file order.
    description : str
        Free text.
    source : str
        Where the study came from (file path or ``"<dict>"``).
    """

    name: str
    case: str
    metrics: tuple[str, ...]
    fixed: dict[str, Any] = field(default_factory=dict)
    vary: dict[str, list[Any]] = field(default_factory=dict)
    description: str = ""
    source: str = "<dict>"

    @property
    def param_names(self) -> list[str]:
        """Names of all parameters: fixed ones first, then varied ones, in file order."""
        return list(self.fixed) + list(self.vary)

    @property
    def n_cases(self) -> int:
        """Number of cases (product of the lengths of the ``vary`` lists)."""
        return math.prod(len(v) for v in self.vary.values())

    def __len__(self) -> int:
        return self.n_cases

    def iter_cases(self) -> Iterator[Case]:
        """Yield the cases one by one, in the order of :meth:`cases`."""
        names = list(self.vary)
        for combo in itertools.product(*(self.vary[n] for n in names)):
            params = dict(self.fixed)
            params.update(zip(names, combo, strict=True))
            yield Case(case_id(params), params)

    def cases(self) -> list[Case]:
        """Return all cases.

        Returns
        -------
        list of Case
            The cartesian product of the ``vary`` lists (the last key varying
            fastest), each merged with ``fixed``. The order and ids are
            deterministic. A study without ``vary`` has exactly one case.
        """
        return list(self.iter_cases())


# --------------------------------------------------------------------------- parsing


def _normalize_key(raw: str) -> str:
    """Turn a TOML key as written (maybe dotted, quoted, spaced) into ``a.b.c``."""
    parts = re.findall(r'"([^"]*)"|\'([^\']*)\'|([^.\s]+)', raw)
    return ".".join(next(p for p in group if p) if any(group) else "" for group in parts)


_HEADER = re.compile(r"^\s*\[\s*([^\[\]]+?)\s*\]")
_ASSIGN = re.compile(r"^\s*((?:\"[^\"]*\"|'[^']*'|[A-Za-z0-9_.\s-])+?)\s*=")


def _find_line(text: str | None, table: str, key: str | None = None) -> int | None:
    """Best-effort 1-based line of ``table.key`` in a TOML text.

    tomllib reports positions only for syntax errors, so semantic errors look the
    key up here: in a ``[table]`` section, as a dotted key, or inside an inline
    table. Falls back to the line of the table header, or ``None``.
    """
    if not text:
        return None
    target = f"{table}.{key}" if key else table
    current = ""
    fallback: int | None = None
    for number, line in enumerate(text.splitlines(), start=1):
        header = _HEADER.match(line)
        if header and not line.lstrip().startswith("[["):
            current = _normalize_key(header.group(1))
            if current == target:
                return number
            if current == table and fallback is None:
                fallback = number
            continue
        assign = _ASSIGN.match(line)
        if assign:
            lhs = _normalize_key(assign.group(1))
            full = f"{current}.{lhs}" if current else lhs
            if full == target or target.startswith(full + "."):
                return number
            if full == table and fallback is None:
                fallback = number
    return fallback


class _Parser:
    def __init__(self, source: str, text: str | None) -> None:
        self.source = source
        self.text = text

    def error(self, message: str, table: str | None = None, key: str | None = None) -> StudyError:
        dotted = ".".join(p for p in (table, key) if p) or None
        line = _find_line(self.text, table, key) if table else None
        return StudyError(message, self.source, dotted, line)

    # -- values -------------------------------------------------------------
    def check_value(self, value: Any, table: str, key: str) -> Any:
        """Return ``value`` if it is plain JSON-able data (no dates, no NaN/inf)."""
        if isinstance(value, bool | int | str):
            return value
        if isinstance(value, float):
            if not math.isfinite(value):
                raise self.error(f"value {value!r} is not finite", table, key)
            return value
        if isinstance(value, list):
            return [self.check_value(v, table, key) for v in value]
        if isinstance(value, dict):
            return {str(k): self.check_value(v, table, key) for k, v in value.items()}
        raise self.error(
            f"value {value!r} of type {type(value).__name__} is not allowed "
            "(use strings, numbers, booleans, arrays or tables)",
            table,
            key,
        )

    @staticmethod
    def _kind(value: Any) -> str:
        if isinstance(value, bool):
            return "boolean"
        if isinstance(value, int | float):
            return "number"
        if isinstance(value, str):
            return "string"
        if isinstance(value, list):
            return "array"
        return "table"

    def number(self, value: Any, table: str, key: str, what: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"'{what}' must be a number, got {value!r}", table, key)
        if not math.isfinite(value):
            raise self.error(f"'{what}' must be finite, got {value!r}", table, key)
        return float(value)

    def integer(self, value: Any, table: str, key: str, what: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"'{what}' must be an integer, got {value!r}", table, key)
        return value

    # -- vary forms ---------------------------------------------------------
    def vary_values(self, key: str, spec: Any) -> list[Any]:
        table = "vary"
        if isinstance(spec, list):
            values = [self.check_value(v, table, key) for v in spec]
        elif isinstance(spec, dict):
            keys = set(spec)
            if keys == {"range"}:
                values = self.range_values(key, spec["range"])
            elif "range" in keys:
                extra = ", ".join(sorted(keys - {"range"}))
                raise self.error(f"unknown key(s) {extra} next to 'range'", f"vary.{key}", None)
            elif keys == {"values"}:
                values = self.vary_values(key, spec["values"])
            elif keys & _LINSPACE_KEYS:
                unknown = keys - _LINSPACE_KEYS
                if unknown:
                    names = ", ".join(sorted(unknown))
                    raise self.error(
                        f"unknown key(s) {names} in linspace form (start, stop, num)",
                        table,
                        key,
                    )
                missing = _LINSPACE_KEYS - keys
                if missing:
                    names = ", ".join(sorted(missing))
                    raise self.error(f"linspace form is missing {names}", table, key)
                values = self.linspace_values(key, spec)
            else:
                names = ", ".join(sorted(keys)) or "nothing"
                raise self.error(
                    f"unknown form with key(s) {names}: use a list, "
                    "{ start, stop, num }, { range = [start, stop(, step)] } or { values = [...] }",
                    table,
                    key,
                )
        else:
            raise self.error(
                f"expected a list of values or a table, got {spec!r}", table, key
            )
        if not values:
            raise self.error("empty list of values", table, key)
        kinds = {self._kind(v) for v in values}
        if len(kinds) > 1:
            raise self.error(
                "values must all be of one kind, got " + ", ".join(sorted(kinds)), table, key
            )
        seen: set[str] = set()
        for v in values:
            c = json.dumps(v, sort_keys=True)
            if c in seen:
                raise self.error(f"duplicate value {v!r}", table, key)
            seen.add(c)
        return values

    def linspace_values(self, key: str, spec: dict[str, Any]) -> list[float]:
        start = self.number(spec["start"], "vary", key, "start")
        stop = self.number(spec["stop"], "vary", key, "stop")
        num = self.integer(spec["num"], "vary", key, "num")
        if num < 1:
            raise self.error(f"'num' must be at least 1, got {num}", "vary", key)
        if num == 1:
            return [start]
        step = (stop - start) / (num - 1)
        values = [start + i * step for i in range(num - 1)]
        values.append(stop)
        return values

    def range_values(self, key: str, spec: Any) -> list[int]:
        table = f"vary.{key}"
        if not isinstance(spec, list) or len(spec) not in (2, 3):
            raise self.error(
                f"'range' must be [start, stop] or [start, stop, step], got {spec!r}",
                table,
                "range",
            )
        bounds = [self.integer(v, table, "range", "range") for v in spec]
        if len(bounds) == 3 and bounds[2] == 0:
            raise self.error("range step must not be 0", table, "range")
        values = list(range(*bounds))
        if not values:
            raise self.error(f"range {spec!r} is empty", table, "range")
        return values

    # -- tables -------------------------------------------------------------
    def parse(self, data: Mapping[str, Any]) -> Study:
        for name in data:
            if name not in _TOP_TABLES:
                raise self.error(
                    f"unknown table '{name}' (expected study, fixed, vary)", name, None
                )
            if not isinstance(data[name], dict):
                raise StudyError(f"'{name}' must be a table", self.source, name)
        if "study" not in data:
            raise StudyError("missing [study] table", self.source, "study")
        st = data["study"]
        for key in st:
            if key not in _STUDY_KEYS:
                raise self.error(
                    f"unknown key (expected one of {', '.join(_STUDY_KEYS)})", "study", key
                )
        for key in ("name", "case", "metrics"):
            if key not in st:
                raise StudyError(
                    f"missing required key '{key}'",
                    self.source,
                    f"study.{key}",
                    _find_line(self.text, "study"),
                )
        name = st["name"]
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][\w.-]*", name):
            raise self.error(
                f"name must be a non-empty string of letters, digits, '_', '-', '.', got {name!r}",
                "study",
                "name",
            )
        case = st["case"]
        if not isinstance(case, str) or not _CASE_REF.match(case):
            raise self.error(
                f"case must be 'package.module:function', got {case!r}", "study", "case"
            )
        metrics = st["metrics"]
        if not isinstance(metrics, list) or not metrics:
            raise self.error("metrics must be a non-empty list of names", "study", "metrics")
        for m in metrics:
            if not isinstance(m, str) or not m:
                raise self.error(f"metric names must be non-empty strings, got {m!r}",
                                 "study", "metrics")
        if len(set(metrics)) != len(metrics):
            raise self.error("duplicate metric name", "study", "metrics")
        description = st.get("description", "")
        if not isinstance(description, str):
            raise self.error("description must be a string", "study", "description")

        fixed = {k: self.check_value(v, "fixed", k) for k, v in data.get("fixed", {}).items()}
        vary = {k: self.vary_values(k, v) for k, v in data.get("vary", {}).items()}

        for k in vary:
            if k in fixed:
                raise self.error("parameter is both fixed and varied", "vary", k)
        for table, names in (("fixed", fixed), ("vary", vary)):
            for k in names:
                if k in RESERVED_COLUMNS:
                    raise self.error("parameter name is reserved for the results table",
                                     table, k)
                if k in metrics:
                    raise self.error("parameter has the same name as a metric", table, k)
        for m in metrics:
            if m in RESERVED_COLUMNS:
                raise self.error(f"metric name '{m}' is reserved for the results table",
                                 "study", "metrics")
        return Study(
            name=name,
            case=case,
            metrics=tuple(metrics),
            fixed=fixed,
            vary=vary,
            description=description,
            source=self.source,
        )


def parse_study(data: Mapping[str, Any], source: str = "<dict>", text: str | None = None) -> Study:
    """Build a :class:`Study` from already-parsed TOML data.

    Parameters
    ----------
    data : mapping
        The study as nested dicts, as :func:`tomllib.loads` returns it.
    source : str, optional
        Name used in error messages.
    text : str, optional
        The TOML text, used only to find line numbers for error messages.

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        If a table, key or value is not valid.
    """
    return _Parser(source, text).parse(data)


def load_study(path: str | Path) -> Study:
    """Read and check a study file.

    Parameters
    ----------
    path : str or Path
        The TOML study file.

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        If the file cannot be read, is not valid TOML (the message gives the
        line and column), or has an unknown table or key, a bad or empty value.
    """
    p = Path(path)
    source = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise StudyError(f"cannot read study file: {exc.strerror or exc}", source) from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        line = int(m.group(1)) if m else None
        raise StudyError(f"invalid TOML: {exc}", source, None, line) from exc
    return parse_study(data, source, text)

