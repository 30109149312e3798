"""featherbond's generic bond-graph engine. It knows nothing of UAVs.

Build a :class:`BondGraph` from elements, assign causality and derive the explicit
equations with :func:`derive`, compile them with :func:`compile_model`, then
:func:`simulate` or :func:`linearize`.
"""

from .causality import Causality, assign_causality
from .compile import CompiledModel, compile_model
from .draw import DrawingError, dot_available, draw_svg, to_graphviz
from .elements import (
    CF,
    CH,
    GY,
    IF,
    IH,
    MGY,
    MTF,
    RF,
    TF,
    C,
    De,
    Df,
    Element,
    I,
    MSe,
    MSf,
    One,
    R,
    Se,
    Sf,
    Zero,
    make_element,
)
from .equations import EquationSystem, derive
from .errors import (
    AlgebraicLoopError,
    BondGraphError,
    CausalityConflictError,
    ConnectionError_,
    DAEIndexError,
    DerivativeCausalityError,
    DuplicateNameError,
    ExpressionError,
    InconsistentInitialError,
    ModelEditError,
    ModelFileError,
    ModelValidationError,
    ParameterError,
    SimulationError,
    UnconnectedPortError,
    UndeclaredInputWarning,
    UnknownElementError,
)
from .graph import BondGraph, flatten
from .inputs import SignalInput
from .io import dump_model, load_model, loads, save_model
from .linearize import LinearModel, finite_difference_jacobians, linearize
from .sampled import SampledFeedback, simulate_sampled
from .simulate import (
    SOLVERS,
    EnergyAudit,
    SimulationResult,
    Solver,
    energy_audit,
    register_solver,
    simulate,
)

__all__ = [
    "CF", "CH", "IF", "IH", "RF", "GY", "MGY", "MSe", "MSf", "MTF", "TF", "C", "De", "Df",
    "Element", "I",
    "One", "R",
    "Se", "Sf", "Zero", "make_element", "BondGraph", "flatten", "Causality",
    "assign_causality", "EquationSystem", "derive", "AlgebraicLoopError", "BondGraphError",
    "CausalityConflictError", "ConnectionError_", "DerivativeCausalityError",
    "DuplicateNameError", "ExpressionError", "ModelEditError", "ModelFileError",
    "ModelValidationError",
    "ParameterError", "SimulationError", "UnconnectedPortError", "UnknownElementError",
    "CompiledModel", "compile_model", "LinearModel", "linearize", "finite_difference_jacobians",
    "SOLVERS", "EnergyAudit", "SimulationResult", "Solver", "energy_audit", "register_solver",
    "simulate", "SampledFeedback", "simulate_sampled", "DrawingError", "dot_available",
    "draw_svg", "to_graphviz", "dump_model",
    "load_model", "save_model", "SignalInput", "UndeclaredInputWarning", "loads",
    "DAEIndexError", "InconsistentInitialError",
]
