"""Gust-load alleviation controllers (issue 11): LQR, H2 and a hybrid designed on the
flying vehicle's linearized gliding trim, run as digital controllers on the nonlinear
vehicle, and compared with the passive GMS.

Layers: this package builds on :mod:`featherbond.flight` and is used by the studies, the
report and the CLI (``featherbond control``).
"""

from .closedloop import CONFIGURATIONS, DigitalController
from .design import DESIGNS, Design, design_h2, design_hybrid, design_lqr, make_design
from .errors import ControlDesignError, ControllerFileError, WeightError
from .plant import DesignPlant, design_plant
from .spec import ControllerSpec, load_spec

__all__ = ["CONFIGURATIONS", "DigitalController", "DESIGNS", "Design", "make_design", "design_h2",
           "design_hybrid", "design_lqr", "ControlDesignError", "ControllerFileError",
           "WeightError", "DesignPlant", "design_plant", "ControllerSpec", "load_spec"]
