"""Where a key or value sits in the TOML text: lines for error messages."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import ModelFileError
from .schema import Key, _dotted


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
