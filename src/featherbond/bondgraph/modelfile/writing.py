"""Writing model files: a graph and the component definitions it uses, as TOML text
(written atomically by :func:`save_model`)."""

from __future__ import annotations

import math
import numbers
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..elements import ENERGY_STORAGE, Element
from ..errors import ModelFileError
from ..expr import Expr
from ..graph import BondGraph
from .schema import _BARE_KEY, FORMAT, Key, _basic_string, element_keys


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
    if el.kind in ENERGY_STORAGE:
        raise ModelFileError(f"cannot save element {where}: model files do not hold storage "
                             f"defined by its energy ({el.kind}) yet; build it in Python")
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
