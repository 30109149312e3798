"""Errors of the FMU export (subclasses of the engine's :class:`BondGraphError`, so that
the command line prints them as one line like every other library error)."""

from __future__ import annotations

from collections.abc import Sequence

from ..bondgraph.errors import BondGraphError


class FMUExportError(BondGraphError):
    """Base class of the FMU export's errors."""


class UnsupportedModelError(FMUExportError):
    """The model (or a requested option) uses something the export cannot represent; raised
    before any file is written. ``culprit`` names the variable or option."""

    def __init__(self, message: str, *, culprit: str = "", elements: Sequence[str] = ()):
        super().__init__(message, elements=elements)
        self.culprit = culprit


class FMUCompileError(FMUExportError):
    """The C compiler failed or is missing. ``sources`` is the directory holding the
    generated sources (kept for inspection), ``compiler_output`` the compiler's message."""

    def __init__(self, message: str, *, sources: str = "", compiler_output: str = ""):
        super().__init__(message)
        self.sources = sources
        self.compiler_output = compiler_output
