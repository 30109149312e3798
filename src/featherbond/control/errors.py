"""The control layer's errors: each names what is missing or wrong."""

from __future__ import annotations

from collections.abc import Sequence

from ..bondgraph.errors import ParameterError


class ControlDesignError(ParameterError):
    """A design that cannot be made: an unstabilisable or undetectable plant (the message
    names the unstable modes, the states they live on, and the inputs or outputs that
    would reach them), or a Riccati equation without a stabilising solution.

    Parameters
    ----------
    message : str
    modes : sequence of complex
        The offending eigenvalues.
    states : sequence of str
        The states those modes live on most.
    parameter : str
        The controller-file entry to change (``signals.inputs``, ...).
    """

    def __init__(self, message: str, *, modes: Sequence[complex] = (),
                 states: Sequence[str] = (), parameter: str = "") -> None:
        super().__init__(message, parameter=parameter)
        self.modes = tuple(modes)
        self.states = tuple(states)


class WeightError(ParameterError):
    """A weight (or a noise level) that would make a cost or covariance not positive
    definite; the message names the entry of the controller file.

    Parameters
    ----------
    message : str
    parameter : str
        ``section.key`` of the controller file.
    elements : sequence of str, optional
        Model elements involved (none for a file entry).
    """


class ControllerFileError(ParameterError):
    """A controller file that cannot be read: the message names the file, the section
    and the key (and the line, for a TOML syntax error).

    Parameters
    ----------
    message : str
    parameter : str
        ``section.key`` (or the file) at fault.
    elements : sequence of str, optional
        Model elements involved (none for a file entry).
    """
