"""Harnesses: a component plus what it needs to be derived, simulated or drawn alone.

Each wraps one subsystem of the vehicle with simple sources on its external ports (the
docs, the tests and ``featherbond draw`` use them); the element and input names they add
say what they stand for.
"""

from __future__ import annotations

from ..bondgraph import BondGraph, I, MSe, Sf
from .body import body
from .feather import feather
from .motor import motor
from .params import VehicleParameters
from .wing import wing


def motor_harness(p: VehicleParameters) -> BondGraph:
    """The motor with its gear output loaded by the crank's inertia."""
    h = motor(p)
    h.name = "motor_with_load"
    h.parameter("J_load", p["mechanism.crank_inertia"], unit="kg m^2", positive=True,
                source="harness: the crank inertia (Table 2) on the gear's crank side")
    h.add(I("load", "J_load"))
    h.connect("gear.2", "load")
    return h


def feather_harness(p: VehicleParameters, per_wing: int = 8) -> BondGraph:
    """The feather with its vent loaded by an effort source: the wing's load ``F_wing``
    (zero unless set). The vent draws no power from the feather, so its states do not
    depend on ``F_wing``."""
    h = feather(p, per_wing)
    h.name = "feather_with_load"
    h.input("F_wing", 0.0, unit="N")
    h.add(MSe("wing_load", input="F_wing"))
    h.connect("wing_load", "vent")
    return h


def wing_harness(p: VehicleParameters, feathers: int = 0, clamp_hinge: bool = False,
                 side: int = -1) -> BondGraph:
    """A wing on a clamped body (heave and roll rates zero); the hinge is driven by a
    torque ``tau`` (or clamped too: then the wing is held still in the gust)."""
    h = wing(p, side, feathers)
    h.name = "wing_clamped" if clamp_hinge else "wing_on_clamped_body"
    h.add(Sf("clamp_heave", 0.0))
    h.add(Sf("clamp_roll", 0.0))
    h.connect("clamp_heave", h.ports["heave"])
    h.connect("clamp_roll", h.ports["roll"])
    if clamp_hinge:
        h.add(Sf("clamp_hinge", 0.0))
        h.connect("clamp_hinge", h.ports["hinge"])
    else:
        h.input("tau", 0.0, unit="N m")
        h.add(MSe("hinge_torque", input="tau"))
        h.connect("hinge_torque", h.ports["hinge"])
    return h


def body_harness(p: VehicleParameters) -> BondGraph:
    """The body with an effort source on each of its six ports (Fx, Fy, Fz, tau_x ...)."""
    h = body(p)
    h.name = "body_with_loads"
    for port, nm in (("surge", "Fx"), ("sway", "Fy"), ("heave", "Fz"), ("roll", "tau_x"),
                     ("pitch", "tau_y"), ("yaw", "tau_z")):
        h.input(nm, 0.0, unit="N" if nm.startswith("F") else "N m")
        h.add(MSe(f"{nm}_src", input=nm))
        h.connect(f"{nm}_src", h.ports[port])
    return h
