"""Model files: bond graphs as TOML text, with nested component definitions.

A model file describes one :class:`~featherbond.bondgraph.graph.BondGraph` (the *root*)
and the component definitions it instantiates. The format is documented in
``docs/model-files.md``; in short::

    format = "featherbond-model/1"

    [model]
    name = "rc"

    [parameters]
    R = { value = 1000.0, unit = "ohm" }
    Cap = 1e-3

    [elements.C]
    type = "C"
    capacitance = "Cap"
    initial = 1e-3

    [[bonds]]
    from = "J"
    to = "C"

    [instances.left]
    component = "wheel"          # a definition in [components.*] (or file = "wheel.toml")
    parameters = { m = 2.0 }

    [components.wheel]           # the same tables as the top level, recursively
    ...

User text is data: expressions stay strings, are checked by
:func:`featherbond.bondgraph.expr.parse` at load time and are never evaluated here.

Every problem in a file raises :class:`~featherbond.bondgraph.errors.ModelFileError`
with the file's ``path`` and the ``line`` of the offending table or key. The graph is built
into fresh objects and only returned once the whole file has been checked, so a failed
load leaves nothing half-built behind.

Saving writes each component definition once under ``[components]``, however many times
it is instantiated; two different definitions with the same name get distinct keys
(``wheel``, ``wheel_2``) and keep their name in their ``[model]`` table.
``dump_model(load_model(dump_model(g))) == dump_model(g)`` for every graph ``g``.
"""

from __future__ import annotations

import math
import numbers
import os
import re
import tempfile
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .elements import ALL_KINDS, FIELDS, MAIN_PARAM, TWO_PORTS, Element, make_element
from .errors import BondGraphError, ExpressionError, ModelFileError
from .expr import Expr, is_finite, parse
from .graph import BondGraph

#: The ``format`` string written to, and accepted in, model files.
FORMAT = "featherbond-model/1"

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")

#: Tables of a definition (the root model or a component).
_DEF_KEYS = ("model", "parameters", "elements", "bonds", "ports", "signals", "outputs",
             "integrators", "instances", "components")
_ROOT_KEYS = ("format",) + _DEF_KEYS
_PARAM_KEYS = ("value", "unit", "doc", "positive", "source")
_INSTANCE_KEYS = ("component", "file", "parameters")
_BOND_KEYS = ("from", "to", "name")
_INTEGRATOR_KEYS = ("expr", "initial")

Key = tuple[str | int, ...]


def element_keys(kind: str, ports: int = 0) -> tuple[str, ...]:
    """The keys an element table of ``kind`` may have, in the order they are written
    (for a multiport field, ``ports`` gives its number of ports)."""
    if kind in FIELDS:
        return ("type", "ports") + tuple(f"m{i}_{j}" for i in range(1, ports + 1)
                                         for j in range(1, ports + 1)) + ("doc",)
    keys = ["type"]
    main = MAIN_PARAM[kind]
    if main is not None:
        keys.append(main)
    if kind in ("MSe", "MSf"):
        keys.append("input")
    if kind in ("I", "C"):
        keys.append("initial")
    if kind in ("I", "C", "R"):
        keys.append("law")
    if kind == "R":
        keys.append("law_f")
    keys.append("doc")
    return tuple(keys)


def _dotted(key: Key) -> str:
    out = ""
    for part in key:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            text = part if _BARE_KEY.match(part) else _basic_string(part)
            out += f".{text}" if out else text
    return out


# ---------------------------------------------------------------------------------------
# Locating tables and keys in the text (tomllib gives no positions)
# ---------------------------------------------------------------------------------------
class _Locator:
    """Maps a key path (``("elements", "C", "type")``, ``("bonds", 2, "to")``) to the
    1-based line where that table header or key is first written.

    It is a light scanner, run only on text that ``tomllib`` has already accepted: it
    follows table and array-of-tables headers, key/value lines (dotted keys included)
    and skips the inside of multi-line strings and arrays. Keys inside inline tables
    are located at the line of the inline table's key.
    """

    def __init__(self, text: str) -> None:
        self.lines: dict[Key, int] = {}
        self._arrays: dict[Key, int] = {}  # array-of-tables path -> number of entries
        self._ml: str | None = None  # open multi-line string delimiter
        self._depth = 0  # open brackets of a value continued on the next lines
        current: Key = ()
        for number, line in enumerate(text.splitlines(), start=1):
            if self._ml is not None or self._depth > 0:
                self._scan_value(line, 0)
                continue
            stripped = line.strip()
            if not stripped or stripped.startswith("#"):
                continue
            start = len(line) - len(line.lstrip())
            if stripped.startswith("[["):
                segs, _ = self._parse_key(line, start + 2)
                parent = self._resolve(segs[:-1])
                arr = parent + (segs[-1],)
                self._arrays[arr] = self._arrays.get(arr, 0) + 1
                current = arr + (self._arrays[arr] - 1,)
                self._record(current, number)
            elif stripped.startswith("["):
                segs, _ = self._parse_key(line, start + 1)
                current = self._resolve(segs)
                self._record(current, number)
            else:
                segs, pos = self._parse_key(line, start)
                self._record(current + tuple(segs), number)
                eq = line.find("=", pos)
                if eq >= 0:
                    self._scan_value(line, eq + 1)

    def line(self, key: Key) -> int | None:
        """Line of ``key``, or of its nearest enclosing table or key that is written."""
        k = tuple(key)
        while k:
            if k in self.lines:
                return self.lines[k]
            k = k[:-1]
        return None

    def _record(self, key: Key, number: int) -> None:
        for i in range(1, len(key) + 1):
            self.lines.setdefault(key[:i], number)

    def _resolve(self, segs: list[str]) -> Key:
        out: list[str | int] = []
        for s in segs:
            out.append(s)
            t = tuple(out)
            if t in self._arrays:
                out.append(self._arrays[t] - 1)
        return tuple(out)

    @staticmethod
    def _parse_key(s: str, i: int) -> tuple[list[str], int]:
        segs: list[str] = []
        n = len(s)
        while i < n:
            while i < n and s[i] in " \t":
                i += 1
            if i >= n:
                break
            c = s[i]
            if c == '"':
                j = i + 1
                buf = []
                while j < n and s[j] != '"':
                    if s[j] == "\\" and j + 1 < n:
                        buf.append(_UNESCAPE.get(s[j + 1], s[j + 1]))
                        j += 2
                        continue
                    buf.append(s[j])
                    j += 1
                segs.append("".join(buf))
                i = j + 1
            elif c == "'":
                j = s.find("'", i + 1)
                j = n if j < 0 else j
                segs.append(s[i + 1:j])
                i = j + 1
            else:
                j = i
                while j < n and (s[j].isalnum() or s[j] in "_-"):
                    j += 1
                segs.append(s[i:j])
                i = j
            while i < n and s[i] in " \t":
                i += 1
            if i < n and s[i] == ".":
                i += 1
                continue
            break
        return segs, i

    def _scan_value(self, s: str, i: int) -> None:
        n = len(s)
        while i < n:
            if self._ml is not None:
                end = s.find(self._ml, i)
                if end < 0:
                    return
                i = end + 3
                while i < n and s[i] == self._ml[0]:  # up to two quotes may close it
                    i += 1
                self._ml = None
                continue
            c = s[i]
            if c == "#":
                return
            if c in "\"'":
                if s.startswith(c * 3, i):
                    self._ml = c * 3
                    i += 3
                    continue
                j = i + 1
                while j < n and s[j] != c:
                    j += 2 if (c == '"' and s[j] == "\\") else 1
                i = j + 1
                continue
            if c in "[{":
                self._depth += 1
            elif c in "]}":
                self._depth -= 1
            i += 1


_UNESCAPE = {"n": "\n", "t": "\t", "r": "\r", "b": "\b", "f": "\f", '"': '"', "\\": "\\"}


# ---------------------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------------------
@dataclass
class _Source:
    """One file's text, for error messages."""

    path: str
    text: str
    directory: Path
    _locator: _Locator | None = None

    @property
    def locator(self) -> _Locator:
        if self._locator is None:
            self._locator = _Locator(self.text)
        return self._locator

    def error(self, key: Key, message: str, named: bool = True) -> ModelFileError:
        where = _dotted(key)
        msg = f"{where}: {message}" if (named and where) else message
        return ModelFileError(msg, path=self.path, line=self.locator.line(key) or 1)


@dataclass
class _Def:
    """A component definition of the file, built on first use."""

    name: str
    table: Any
    key: Key
    scope: _Scope  # where it is defined (its own components are looked up from here)
    graph: BondGraph | None = None
    building: bool = False


@dataclass
class _Scope:
    defs: dict[str, _Def] = field(default_factory=dict)
    parent: _Scope | None = None

    def find(self, name: str) -> _Def | None:
        sc: _Scope | None = self
        while sc is not None:
            if name in sc.defs:
                return sc.defs[name]
            sc = sc.parent
        return None

    def visible(self) -> list[str]:
        names: list[str] = []
        sc: _Scope | None = self
        while sc is not None:
            names.extend(n for n in sc.defs if n not in names)
            sc = sc.parent
        return names


class _Loader:
    def __init__(self, src: _Source, files: dict[Path, BondGraph], stack: list[Path]) -> None:
        self.src = src
        self.files = files  # included files already loaded (shared definitions)
        self.stack = stack  # included files being loaded (cycle detection)
        self.defs: list[_Def] = []
        self.building: list[str] = []

    def fail(self, key: Key, message: str, named: bool = True) -> ModelFileError:
        return self.src.error(key, message, named)

    # -- typed values ------------------------------------------------------------------
    def table(self, value: Any, key: Key, what: str = "a table") -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected {what}, got {_describe(value)}")
        return value

    def string(self, value: Any, key: Key) -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"expected a string, got {_describe(value)}")
        return value

    def name(self, value: Any, key: Key, what: str) -> str:
        text = self.string(value, key)
        if not _IDENT.match(text) or text == "t":
            raise self.fail(key, f"{what} {text!r} must be an identifier (not 't')")
        return text

    def number(self, value: Any, key: Key) -> float | int:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"expected a number, got {_describe(value)}")
        if not is_finite(value):
            raise self.fail(key, f"{str(value)[:40]} is not a finite number")
        return value

    def boolean(self, value: Any, key: Key) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, f"expected true or false, got {_describe(value)}")
        return value

    def expression(self, value: Any, key: Key, numbers_ok: bool = True) -> Any:
        """A number (kept as is) or an expression string (checked, kept as text)."""
        if isinstance(value, (int, float)) and not isinstance(value, bool) and numbers_ok:
            return self.number(value, key)
        if not isinstance(value, str):
            want = "a number or an expression string" if numbers_ok else "an expression string"
            raise self.fail(key, f"expected {want}, got {_describe(value)}")
        try:
            parse(value, where=_dotted(key))
        except ExpressionError as exc:
            raise self.fail(key, exc.message, named=False) from None
        return value

    def keys(self, table: Mapping[str, Any], key: Key, allowed: tuple[str, ...],
             what: str) -> None:
        for k in table:
            if k not in allowed:
                raise self.fail(key + (k,), f"unknown key {k!r} in {what}; allowed: "
                                f"{', '.join(allowed)}")

    # -- documents and definitions -------------------------------------------------------
    def load_document(self, doc: dict[str, Any], default_name: str) -> BondGraph:
        self.keys(doc, (), _ROOT_KEYS, "a model file")
        if "format" in doc:
            fmt = self.string(doc["format"], ("format",))
            if fmt != FORMAT:
                raise self.fail(("format",), f"unsupported format {fmt!r}; this version of "
                                f"featherbond reads {FORMAT!r}")
        graph = self.definition(doc, (), _Scope(), default_name)
        # definitions that nothing instantiates are still checked
        i = 0
        while i < len(self.defs):
            d = self.defs[i]
            if d.graph is None:
                self.build(d, d.key)
            i += 1
        return graph

    def build(self, d: _Def, ref: Key) -> BondGraph:
        if d.graph is not None:
            return d.graph
        if d.building:
            chain = " -> ".join(self.building[self.building.index(d.name):] + [d.name])
            raise self.fail(ref, f"component {d.name!r} contains itself ({chain})")
        d.building = True
        self.building.append(d.name)
        table = self.table(d.table, d.key, "a component definition table")
        self.keys(table, d.key, _DEF_KEYS, "a component definition")
        d.graph = self.definition(table, d.key, d.scope, d.name)
        self.building.pop()
        d.building = False
        return d.graph

    def definition(self, t: dict[str, Any], key: Key, outer: _Scope,
                   default_name: str) -> BondGraph:
        scope = _Scope(parent=outer)
        if "components" in t:
            ckey = key + ("components",)
            for cname, ctable in self.table(t["components"], ckey).items():
                self.name(cname, ckey + (cname,), "component name")
                d = _Def(cname, ctable, ckey + (cname,), scope)
                scope.defs[cname] = d
                self.defs.append(d)
        name, doc = default_name, ""
        if "model" in t:
            mkey = key + ("model",)
            model = self.table(t["model"], mkey)
            self.keys(model, mkey, ("name", "doc"), "[model]")
            if "name" in model:
                name = self.name(model["name"], mkey + ("name",), "model name")
            if "doc" in model:
                doc = self.string(model["doc"], mkey + ("doc",))
        g = BondGraph(name, doc)
        self.parameters(g, t, key)
        self.elements(g, t, key)
        self.instances(g, t, key, scope)
        self.bonds(g, t, key)
        self.ports(g, t, key)
        self.expressions(g, t, key)
        return g

    def section(self, t: dict[str, Any], key: Key, name: str) -> dict[str, Any]:
        if name not in t:
            return {}
        return self.table(t[name], key + (name,))

    def parameters(self, g: BondGraph, t: dict[str, Any], key: Key) -> None:
        for pname, spec in self.section(t, key, "parameters").items():
            pkey = key + ("parameters", pname)
            self.name(pname, pkey, "parameter name")
            meta: dict[str, Any] = {}
            if isinstance(spec, dict):
                self.keys(spec, pkey, _PARAM_KEYS, f"parameter {pname!r}")
                if "value" not in spec:
                    raise self.fail(pkey, "a parameter table needs a 'value'")
                value = self.expression(spec["value"], pkey + ("value",))
                for k in ("unit", "doc", "source"):
                    if k in spec:
                        meta[k] = self.string(spec[k], pkey + (k,))
                if "positive" in spec:
                    meta["positive"] = self.boolean(spec["positive"], pkey + ("positive",))
            else:
                value = self.expression(spec, pkey)
            try:
                g.parameter(pname, value, **meta)
            except BondGraphError as exc:
                raise self.fail(pkey, exc.message) from None

    def elements(self, g: BondGraph, t: dict[str, Any], key: Key) -> None:
        for ename, spec in self.section(t, key, "elements").items():
            ekey = key + ("elements", ename)
            self.name(ename, ekey, "element name")
            spec = self.table(spec, ekey, "an element table")
            if "type" not in spec:
                raise self.fail(ekey, f"element {ename!r} has no 'type'; one of: "
                                f"{', '.join(ALL_KINDS)}")
            kind = self.string(spec["type"], ekey + ("type",))
            if kind not in ALL_KINDS:
                raise self.fail(ekey + ("type",), f"unknown element type {kind!r}; known: "
                                f"{', '.join(ALL_KINDS)}")
            if kind in FIELDS:
                ports = spec.get("ports")
                if isinstance(ports, bool) or not isinstance(ports, int) or ports < 1:
                    raise self.fail(ekey + ("ports",) if "ports" in spec else ekey,
                                    f"a {kind} field needs 'ports', a whole number >= 1")
                allowed = element_keys(kind, ports)
            else:
                allowed = element_keys(kind)
            self.keys(spec, ekey, allowed, f"an element of type {kind}")
            kw: dict[str, Any] = {}
            if kind in FIELDS:
                kw["ports"] = spec["ports"]
                for k in allowed:
                    if k.startswith("m") and k[1:2].isdigit():
                        if k not in spec:
                            raise self.fail(ekey, f"{kind} field {ename!r} needs entry {k!r}")
                        kw[k] = self.expression(spec[k], ekey + (k,))
            main = MAIN_PARAM[kind]
            if main is not None and main in spec:
                kw[main] = self.expression(spec[main], ekey + (main,))
            elif main is not None and kind not in ("MSe", "MSf") and "law" not in spec:
                raise self.fail(ekey, f"an element of type {kind} needs {main!r}")
            if "initial" in spec:
                kw["initial"] = self.number(spec["initial"], ekey + ("initial",))
            for k in ("law", "law_f"):
                if k in spec:
                    kw[k] = self.expression(spec[k], ekey + (k,), numbers_ok=False)
            if "input" in spec:
                kw["input"] = self.name(spec["input"], ekey + ("input",), "input name")
            if "doc" in spec:
                kw["doc"] = self.string(spec["doc"], ekey + ("doc",))
            try:
                g.add(make_element(kind, ename, **kw))
            except BondGraphError as exc:
                raise self.fail(ekey, exc.message) from None

    def instances(self, g: BondGraph, t: dict[str, Any], key: Key, scope: _Scope) -> None:
        for iname, spec in self.section(t, key, "instances").items():
            ikey = key + ("instances", iname)
            self.name(iname, ikey, "instance name")
            spec = self.table(spec, ikey, "an instance table")
            self.keys(spec, ikey, _INSTANCE_KEYS, f"instance {iname!r}")
            if iname in g.elements:
                raise self.fail(ikey, f"name {iname!r} is already used by an element")
            if ("component" in spec) == ("file" in spec):
                raise self.fail(ikey, "an instance needs exactly one of 'component' (a "
                                "definition in [components]) or 'file' (a model file)")
            if "component" in spec:
                ref = ikey + ("component",)
                cname = self.string(spec["component"], ref)
                d = scope.find(cname)
                if d is None:
                    known = ", ".join(scope.visible()) or "none"
                    raise self.fail(ref, f"unknown component {cname!r}; defined here: {known}")
                definition = self.build(d, ref)
            else:
                definition = self.include(self.string(spec["file"], ikey + ("file",)),
                                          ikey + ("file",))
            over: dict[str, Any] = {}
            okey = ikey + ("parameters",)
            for pname, value in self.section(spec, ikey, "parameters").items():
                if pname not in definition.parameters:
                    raise self.fail(okey + (pname,), f"component {definition.name!r} has no "
                                    f"parameter {pname!r}; it has: "
                                    f"{', '.join(definition.parameters) or 'none'}")
                over[pname] = self.expression(value, okey + (pname,))
            try:
                g.add(definition, iname, over)
            except BondGraphError as exc:
                raise self.fail(ikey, exc.message) from None

    def include(self, rel: str, key: Key) -> BondGraph:
        target = self.src.directory / rel
        resolved = target.resolve()
        if resolved in self.stack:
            chain = " -> ".join(p.name for p in self.stack[self.stack.index(resolved):])
            raise self.fail(key, f"model file {rel!r} includes itself ({chain} -> "
                            f"{resolved.name})")
        if resolved in self.files:
            return self.files[resolved]
        try:
            text = resolved.read_text(encoding="utf-8-sig")
        except (OSError, UnicodeDecodeError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) else str(exc)
            raise self.fail(key, f"cannot read model file {str(target)!r}: {reason}") from None
        src = _Source(str(target), text, resolved.parent)
        graph = _load_text(src, _default_name(target), self.files, self.stack + [resolved])
        self.files[resolved] = graph
        return graph

    def endpoint(self, g: BondGraph, ep: str, key: Key) -> None:
        head, _, rest = ep.partition(".")
        if head in g.elements:
            el = g.elements[head]
            if el.kind in TWO_PORTS:
                if rest not in ("1", "2"):
                    raise self.fail(key, f"{el.kind} {head!r} is a two-port: write "
                                    f"'{head}.1' or '{head}.2'")
            elif el.kind in FIELDS:
                n = el.n_ports or 1
                if not rest.isdigit() or not 1 <= int(rest) <= n:
                    raise self.fail(key, f"{el.kind} field {head!r} has ports 1..{n}: write "
                                    f"'{head}.1' ... '{head}.{n}'")
            elif rest:
                raise self.fail(key, f"element {head!r} ({el.kind}) has no port {rest!r}: "
                                f"write '{head}'")
        elif head in g.instances:
            d = g.instances[head].definition
            if rest not in d.ports:
                raise self.fail(key, f"instance {head!r} (component {d.name!r}) has no port "
                                f"{rest!r}; its ports: {', '.join(d.ports) or 'none'}")
        else:
            names = ", ".join(list(g.elements) + list(g.instances)) or "none"
            raise self.fail(key, f"{ep!r}: no element or instance {head!r} here; "
                            f"there are: {names}")

    def bonds(self, g: BondGraph, t: dict[str, Any], key: Key) -> None:
        if "bonds" not in t:
            return
        bkey = key + ("bonds",)
        bonds = t["bonds"]
        if not isinstance(bonds, list):
            raise self.fail(bkey, "'bonds' must be an array of tables: write each bond as "
                            "[[bonds]] with 'from' and 'to'")
        for i, spec in enumerate(bonds):
            k = bkey + (i,)
            spec = self.table(spec, k, "a bond table with 'from' and 'to'")
            self.keys(spec, k, _BOND_KEYS, "a bond")
            ends = []
            for end in ("from", "to"):
                if end not in spec:
                    raise self.fail(k, f"a bond needs {end!r}")
                ep = self.string(spec[end], k + (end,))
                self.endpoint(g, ep, k + (end,))
                ends.append(ep)
            name = None
            if "name" in spec:
                name = self.string(spec["name"], k + ("name",))
                if not name.strip():
                    raise self.fail(k + ("name",), "a bond name cannot be empty")
            try:
                g.connect(ends[0], ends[1], name)
            except BondGraphError as exc:
                raise self.fail(k, exc.message) from None

    def ports(self, g: BondGraph, t: dict[str, Any], key: Key) -> None:
        for pname, ep in self.section(t, key, "ports").items():
            pkey = key + ("ports", pname)
            self.name(pname, pkey, "port name")
            self.endpoint(g, self.string(ep, pkey), pkey)
            g.expose(pname, ep)

    def expressions(self, g: BondGraph, t: dict[str, Any], key: Key) -> None:
        for section, add in (("signals", g.signal), ("outputs", g.output)):
            for name, text in self.section(t, key, section).items():
                k = key + (section, name)
                self.name(name, k, section[:-1] + " name")
                add(name, self.expression(text, k, numbers_ok=False))
        for name, spec in self.section(t, key, "integrators").items():
            k = key + ("integrators", name)
            self.name(name, k, "integrator name")
            initial: float | int = 0.0
            if isinstance(spec, dict):
                self.keys(spec, k, _INTEGRATOR_KEYS, f"integrator {name!r}")
                if "expr" not in spec:
                    raise self.fail(k, "an integrator table needs 'expr'")
                text = self.expression(spec["expr"], k + ("expr",), numbers_ok=False)
                if "initial" in spec:
                    initial = self.number(spec["initial"], k + ("initial",))
            else:
                text = self.expression(spec, k, numbers_ok=False)
            g.integrator(name, text, initial)


def _describe(value: Any) -> str:
    kinds = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
             list: "an array", dict: "a table"}
    what = kinds.get(type(value), type(value).__name__)
    shown = repr(value)
    return f"{what} ({shown if len(shown) <= 40 else shown[:37] + '...'})"


def _default_name(path: Path) -> str:
    return path.stem if _IDENT.match(path.stem) and path.stem != "t" else "model"


def _load_text(src: _Source, default_name: str, files: dict[Path, BondGraph],
               stack: list[Path]) -> BondGraph:
    try:
        doc = tomllib.loads(src.text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column \d+\)", msg)
        if m:
            line = int(m.group(1))
        else:  # "(at end of document)"
            line = max(1, len(src.text.splitlines()))
        raise ModelFileError(f"invalid TOML: {msg}", path=src.path, line=line) from None
    return _Loader(src, files, stack).load_document(doc, default_name)


def loads(text: str, path: str = "<string>") -> BondGraph:
    """Load a model from TOML ``text``.

    Parameters
    ----------
    text : str
        The model file's text.
    path : str
        Name used in error messages; also the base of relative ``file =`` includes
        (its directory; the current directory for ``"<string>"``).

    Raises
    ------
    ModelFileError
        With ``path`` and ``line`` of the offending table or key.
    """
    if not isinstance(text, str):
        raise TypeError(f"loads() needs the text as a str, got {type(text).__name__}")
    p = Path(path)
    directory = p.parent if path != "<string>" else Path.cwd()
    name = _default_name(p) if path != "<string>" else "model"
    src = _Source(path, text, directory)
    resolved = [p.resolve()] if path != "<string>" else []
    return _load_text(src, name, {}, resolved)


def load_model(source: str | os.PathLike[str]) -> BondGraph:
    """Load a model file.

    Parameters
    ----------
    source : path or str
        A path (``str`` or :class:`os.PathLike`) to a ``.toml`` model file, or the TOML
        text itself (a string with a newline or ``=`` that is not an existing file).
        Use :func:`loads` to pass text unambiguously.

    Returns
    -------
    BondGraph
        The root model; its component instances share one definition object per
        component of the file.
    """
    if isinstance(source, str) and not os.path.isfile(source) and (
            "\n" in source or "=" in source):
        return loads(source)
    path = Path(source)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else str(exc)
        raise ModelFileError(f"cannot read model file: {reason}", path=str(path)) from None
    return loads(text, path=str(path))


# ---------------------------------------------------------------------------------------
# Saving
# ---------------------------------------------------------------------------------------
def _basic_string(text: str) -> str:
    out = ['"']
    for ch in text:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch in "\n\t\r\b\f":
            out.append({"\n": "\\n", "\t": "\\t", "\r": "\\r", "\b": "\\b", "\f": "\\f"}[ch])
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _key(text: str) -> str:
    return text if _BARE_KEY.match(text) else _basic_string(text)


def _header(key: Key) -> str:
    return ".".join(_key(str(k)) for k in key)


def _value(value: Any, where: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Expr):
        return _basic_string(value.text)
    if isinstance(value, str):
        return _basic_string(value)
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        v = float(value)
        if not math.isfinite(v):
            raise ModelFileError(f"{where} = {v!r} is not finite and cannot be saved")
        return repr(v)
    if isinstance(value, Mapping):
        items = ", ".join(f"{_key(str(k))} = {_value(v, f'{where}.{k}')}"
                          for k, v in value.items())
        return "{ " + items + " }" if items else "{}"
    raise ModelFileError(f"{where}: a value of type {type(value).__name__} ({value!r}) "
                         "cannot be saved: use a number or an expression string")


class _Writer:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def blank(self) -> None:
        if self.lines and self.lines[-1] != "":
            self.lines.append("")

    def header(self, key: Key, array: bool = False) -> None:
        self.blank()
        h = _header(key)
        self.lines.append(f"[[{h}]]" if array else f"[{h}]")

    def kv(self, name: str, value: Any, where: str) -> None:
        self.lines.append(f"{_key(name)} = {_value(value, where)}")

    def text(self) -> str:
        while self.lines and self.lines[-1] == "":
            self.lines.pop()
        return "\n".join(self.lines) + "\n"


def _components(root: BondGraph) -> tuple[list[tuple[str, BondGraph]], dict[int, str]]:
    """Every definition instantiated under ``root``, once each: ``(key, definition)`` in
    dependency order (a definition after the ones it uses), and ``id -> key``."""
    keys: dict[int, str] = {}
    used: set[str] = set()
    order: list[tuple[str, BondGraph]] = []

    def visit(g: BondGraph, stack: list[BondGraph]) -> None:
        for inst in g.instances.values():
            d = inst.definition
            if d is root or any(d is s for s in stack):
                chain = " -> ".join([s.name for s in stack] + [d.name])
                raise ModelFileError(f"cannot save {root.name!r}: component {d.name!r} "
                                     f"contains itself ({chain})")
            if id(d) in keys:
                continue
            key, n = d.name, 1
            while key in used:
                n += 1
                key = f"{d.name}_{n}"
            used.add(key)
            keys[id(d)] = key
            visit(d, stack + [d])
            order.append((key, d))

    visit(root, [root])
    return order, keys


def _element_table(el: Element, where: str) -> dict[str, Any]:
    d = el.to_dict()
    allowed = element_keys(el.kind, int(d.get("ports", 0)))
    for k in d:
        if k not in allowed:
            raise ModelFileError(f"cannot save element {where}: an element of type {el.kind} "
                                 f"does not use {k!r} (set to {d[k]!r}); allowed: "
                                 f"{', '.join(allowed)}")
    return {k: d[k] for k in allowed if k in d}


def _write_definition(w: _Writer, g: BondGraph, prefix: Key, keys: dict[int, str],
                      key: str | None) -> None:
    where = ".".join(str(p) for p in prefix)
    at = f"{where}." if where else ""
    if key is None:
        w.header(prefix + ("model",))
        w.kv("name", g.name, "model.name")
        if g.doc:
            w.kv("doc", g.doc, "model.doc")
    elif g.name != key or g.doc:
        w.header(prefix + ("model",))
        w.kv("name", g.name, f"{at}model.name")
        if g.doc:
            w.kv("doc", g.doc, f"{at}model.doc")
    if g.parameters:
        w.header(prefix + ("parameters",))
        for p in g.parameters.values():
            meta: dict[str, Any] = {}
            if p.unit:
                meta["unit"] = p.unit
            if p.doc:
                meta["doc"] = p.doc
            if p.positive:
                meta["positive"] = True
            if p.source:
                meta["source"] = p.source
            value = p.value if not meta else {"value": p.value, **meta}
            w.kv(p.name, value, f"{at}parameters.{p.name}")
    for name, el in g.elements.items():
        w.header(prefix + ("elements", name))
        for k, v in _element_table(el, f"{at}{name}").items():
            w.kv(k, v, f"{at}elements.{name}.{k}")
    for name, inst in g.instances.items():
        w.header(prefix + ("instances", name))
        w.kv("component", keys[id(inst.definition)], f"{at}instances.{name}.component")
        if inst.overrides:
            w.kv("parameters", inst.overrides, f"{at}instances.{name}.parameters")
    for i, b in enumerate(g.bonds):
        w.header(prefix + ("bonds",), array=True)
        w.kv("from", b.tail, f"{at}bonds[{i}].from")
        w.kv("to", b.head, f"{at}bonds[{i}].to")
        if b.name != f"b{i + 1}":
            w.kv("name", b.name, f"{at}bonds[{i}].name")
    for section in ("ports", "signals", "outputs"):
        table: dict[str, str] = getattr(g, section)
        if table:
            w.header(prefix + (section,))
            for name, text in table.items():
                w.kv(name, text, f"{at}{section}.{name}")
    if g.integrators:
        w.header(prefix + ("integrators",))
        for name, (text, initial) in g.integrators.items():
            w.kv(name, {"expr": text, "initial": float(initial)}, f"{at}integrators.{name}")


def dump_model(graph: BondGraph) -> str:
    """The model file text of ``graph`` (see ``docs/model-files.md``).

    Each component definition is written once under ``[components]``, in dependency
    order; instances refer to it by key.

    Raises
    ------
    ModelFileError
        If something cannot be represented: a component that contains itself, a value
        that is neither a number nor an expression string, an element field its kind
        does not use.
    """
    if not isinstance(graph, BondGraph):
        raise TypeError(f"dump_model() needs a BondGraph, got {type(graph).__name__}")
    order, keys = _components(graph)
    w = _Writer()
    w.lines.append("# featherbond model file (format: docs/model-files.md)")
    w.kv("format", FORMAT, "format")
    _write_definition(w, graph, (), keys, None)
    for key, d in order:
        w.blank()
        w.lines.append(f"# component {key}")
        w.lines.append(f"[{_header(('components', key))}]")
        _write_definition(w, d, ("components", key), keys, key)
    return w.text()


def save_model(graph: BondGraph, path: str | os.PathLike[str]) -> Path:
    """Write ``graph`` to the model file ``path`` (atomically: the file is replaced only
    once the whole text has been written). Returns the path."""
    text = dump_model(graph)  # fails before the file is touched
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                               dir=target.parent if str(target.parent) else ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        # mkstemp makes the file private: give it the mode of the file it replaces
        os.chmod(tmp, target.stat().st_mode & 0o7777 if target.exists() else 0o644)
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return target


__all__ = ["FORMAT", "dump_model", "element_keys", "load_model", "loads", "save_model"]
