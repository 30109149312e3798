"""The gust-mitigating flapping-wing UAV of Abbasi, Mahmood & Khaliq (2021), built as bond
graphs with featherbond's engine: body, DC motors, slider-crank mechanisms, rigid wings,
EM covert feathers and the assembled vehicle.
"""

from .body import body
from .feather import feather, feather_coefficients
from .mechanism import mechanism
from .motor import motor
from .params import VehicleParameter, VehicleParameters
from .vehicle import Vehicle, build_vehicle
from .wing import wing

__all__ = ["body", "feather", "feather_coefficients", "mechanism", "motor", "wing",
           "VehicleParameter", "VehicleParameters", "Vehicle", "build_vehicle"]
