"""The model-file schema: the format tag, the keys each table admits, names."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from ..elements import FIELDS, MAIN_PARAM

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


def _describe(value: Any) -> str:
    kinds = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
             list: "an array", dict: "a table"}
    what = kinds.get(type(value), type(value).__name__)
    shown = repr(value)
    return f"{what} ({shown if len(shown) <= 40 else shown[:37] + '...'})"


def _default_name(path: Path) -> str:
    return path.stem if _IDENT.match(path.stem) and path.stem != "t" else "model"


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
