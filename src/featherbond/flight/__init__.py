"""The flying vehicle (issue 10): strip aerodynamics as bond-graph elements, a tail with
an elevator, gliding trim with the classic flight modes, and flapping flight as a
periodic orbit with its Floquet multipliers. Built by composing the uav components.
"""

from .geometry import FlightGeometry
from .strips import LAGS, StripCoefficients, add_strip, lifting_line_slope
from .surfaces import strip_wing, tail
from .vehicle import FlyingVehicle, build_flying_vehicle, crank_angle_for

__all__ = ["FlightGeometry", "LAGS", "StripCoefficients", "add_strip", "lifting_line_slope",
           "strip_wing", "tail", "FlyingVehicle", "build_flying_vehicle", "crank_angle_for"]
