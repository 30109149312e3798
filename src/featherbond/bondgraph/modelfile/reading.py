"""Reading model files: checking every value against the schema, building the graphs
of the root and its component definitions, resolving includes."""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..elements import ALL_KINDS, FIELDS, MAIN_PARAM, TWO_PORTS, make_element
from ..errors import BondGraphError, ExpressionError, ModelFileError
from ..expr import is_finite, parse
from ..graph import BondGraph
from .locate import _Source
from .schema import (
    _BOND_KEYS,
    _DEF_KEYS,
    _IDENT,
    _INSTANCE_KEYS,
    _INTEGRATOR_KEYS,
    _PARAM_KEYS,
    _ROOT_KEYS,
    FORMAT,
    Key,
    _default_name,
    _describe,
    _dotted,
    element_keys,
)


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


class _Values:
    """Checks of single values, each failing with the file and line of its key."""

    def __init__(self, src: _Source, files: dict[Path, BondGraph], stack: list[Path]) -> None:
        self.src = src
        self.files = files  # included files already loaded (shared definitions)
        self.stack = stack  # included files being loaded (cycle detection)
        self.defs: list[_Def] = []
        self.building: list[str] = []

    def fail(self, key: Key, message: str, named: bool = True) -> ModelFileError:
        return self.src.error(key, message, named)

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


class _Loader(_Values):
    """Builds the graphs of one file (and the files it includes)."""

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
