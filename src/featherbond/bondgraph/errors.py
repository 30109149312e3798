"""One exception hierarchy for the whole engine.

Every error names its culprit: the element, bond, parameter or file line involved is
carried as attributes (``elements``, ``bonds``, ``parameter``, ``line``) and spelled out in
the message. :class:`ModelValidationError` gathers several problems and is raised once by
:meth:`featherbond.bondgraph.BondGraph.validate`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence


class BondGraphError(Exception):
    """Base class of every error raised by featherbond's engine.

    Parameters
    ----------
    message : str
        Human-readable description; it names the culprit.
    elements : sequence of str, optional
        Dotted names of the elements involved.
    bonds : sequence of str, optional
        Names of the bonds involved.
    """

    def __init__(
        self,
        message: str,
        *,
        elements: Sequence[str] = (),
        bonds: Sequence[str] = (),
    ) -> None:
        super().__init__(message)
        self.message = message
        self.elements = tuple(elements)
        self.bonds = tuple(bonds)


class UnknownElementError(BondGraphError, KeyError):
    """A name does not resolve to an element, port, parameter or signal."""

    def __str__(self) -> str:  # KeyError would quote the message
        return self.message


class DuplicateNameError(BondGraphError):
    """Two elements, components, inputs or outputs share one name."""


class UnconnectedPortError(BondGraphError):
    """An element port has no bond (or too many bonds)."""


class ConnectionError_(BondGraphError):
    """A bond is malformed: unknown end, a port used twice, a self-loop."""


class CausalityConflictError(BondGraphError):
    """Causal constraints cannot all be met (e.g. two flow sources on one 1-junction)."""


class DerivativeCausalityError(BondGraphError):
    """A storage element in derivative causality that the engine cannot reduce."""


class AlgebraicLoopError(BondGraphError):
    """An algebraic loop that is not linear in its loop variables, or is singular."""


class DAEIndexError(AlgebraicLoopError):
    """A semi-explicit DAE of index above 1: its algebraic Jacobian ``g_z`` is singular
    (structurally at derivation, or numerically where it is evaluated), so the algebraic
    unknowns are not determined by the states and inputs.

    Parameters
    ----------
    message : str
        What is singular and why.
    elements, bonds : sequence of str, optional
        The elements (and torn bonds) whose unknowns make the index exceed 1.
    """


class InconsistentInitialError(BondGraphError):
    """Initial conditions of a DAE that cannot be made consistent: ``0 = g(x0, z, u0)``
    has no solution for the algebraic unknowns ``z`` near their guess.

    Parameters
    ----------
    message : str
        Which equations stay unsatisfied, by how much.
    elements, bonds : sequence of str, optional
        The elements (and torn bonds) whose equations stay unsatisfied.
    """


class ModelEditError(BondGraphError):
    """An edit (``disconnect``, ``remove``, ``swap``, ``expose``) that would leave the graph
    broken: it is refused, the graph is left exactly as it was, and the message says why.

    Parameters
    ----------
    message : str
        What was refused and why.
    elements, bonds : sequence of str, optional
        The elements and bonds involved.
    """


class ParameterError(BondGraphError, ValueError):
    """A parameter is missing, non-finite or non-physical.

    Parameters
    ----------
    parameter : str
        Dotted name of the offending parameter.
    """

    def __init__(self, message: str, *, parameter: str = "", elements: Sequence[str] = ()):
        super().__init__(message, elements=elements)
        self.parameter = parameter


class ExpressionError(BondGraphError, ValueError):
    """An expression could not be parsed, or uses something that is not allowed."""


class ModelFileError(BondGraphError):
    """A model file is malformed. ``path`` and ``line`` locate the problem."""

    def __init__(self, message: str, *, path: str = "", line: int | None = None):
        where = path + (f":{line}" if line is not None else "")
        super().__init__(f"{where}: {message}" if where else message)
        self.path = path
        self.line = line


class UndeclaredInputWarning(UserWarning):
    """An input created implicitly (``MSe("V")``) and never declared with a nominal value:
    runs that do not set it use 0. Issued by ``BondGraph.validate()``."""


class SimulationError(BondGraphError):
    """Raised only on request (``SimulationResult.raise_for_status``); solvers report status."""


class ModelValidationError(BondGraphError):
    """Several problems found at once by ``validate()``.

    Attributes
    ----------
    problems : list of BondGraphError
        Every problem found, in the order found.
    """

    def __init__(self, problems: Iterable[BondGraphError]):
        self.problems = list(problems)
        lines = [f"{len(self.problems)} problem(s) in the model:"]
        lines += [f"  - {type(p).__name__}: {p}" for p in self.problems]
        elements: list[str] = []
        bonds: list[str] = []
        for p in self.problems:
            elements.extend(p.elements)
            bonds.extend(p.bonds)
        super().__init__("\n".join(lines), elements=elements, bonds=bonds)
