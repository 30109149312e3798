"""FMU export: any featherbond model as a Functional Mock-up Unit (FMI 3.0 or 2.0, model
exchange or co-simulation) that other tools (FMPy, Modelica tools, Simulink, 20-SIM)
simulate.

It is a layer of its own, directly above the engine: the engine
(:mod:`featherbond.bondgraph`) depends on no C compiler and no FMI header, and does not
import this package. See ``docs/fmi.md``.
"""

from .errors import FMUCompileError, FMUExportError, UnsupportedModelError
from .export import FMUInfo, export_fmu, find_compiler, fmi_name

__all__ = ["export_fmu", "find_compiler", "fmi_name", "FMUInfo", "FMUExportError",
           "FMUCompileError", "UnsupportedModelError"]
