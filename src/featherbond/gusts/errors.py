"""Errors raised by :mod:`featherbond.gusts`.

:class:`GustError` joins the engine's single exception hierarchy: it is a
:class:`featherbond.bondgraph.errors.ParameterError`, hence also a
:class:`~featherbond.bondgraph.errors.BondGraphError` and a :class:`ValueError`. Code that
catches any of these (a model file loader, a sweep runner, plain ``except ValueError``) also
catches bad gust definitions.
"""

from __future__ import annotations

from featherbond.bondgraph.errors import ParameterError

__all__ = ["GustError"]


class GustError(ParameterError):
    """A gust or turbulence definition is invalid.

    Raised for bad constructor parameters, for unknown kinds or keys in
    :func:`featherbond.gusts.make_gust`, and for inconsistent turbulence specifications. The
    message names the parameter (or key) and repeats the offending value; the name is also
    stored in the ``parameter`` attribute (empty when no single parameter is to blame).

    Parameters
    ----------
    message : str
        Human-readable description naming the culprit.
    parameter : str, optional
        Name of the offending parameter or spec key.
    """
