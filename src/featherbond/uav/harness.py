"""Harnesses: a component plus what it needs to be derived, simulated or drawn alone.

Each wraps one subsystem of the vehicle with simple sources on its external ports (the
docs, the tests and ``featherbond draw`` use them); the element and input names they add
say what they stand for.
"""

from __future__ import annotations

from ..bondgraph import BondGraph, I, MSe, Sf
from .body import body
from .feather import feather
from .mechanism import mechanism
from .motor import motor
from .params import VehicleParameters
from .wing import wing

BODY_PORTS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def clamp_body(h: BondGraph) -> None:
    """Hold the main body still: a zero flow source on every body port ``h`` exposes."""
    for port in BODY_PORTS:
        if port in h.ports:
            h.add(Sf(f"clamp_{port}", 0.0))
            h.connect(f"clamp_{port}", h.ports[port])


def motor_harness(p: VehicleParameters) -> BondGraph:
    """The motor on a clamped body with its gear output loaded by the crank's inertia."""
    h = motor(p)
    h.name = "motor_with_load"
    clamp_body(h)
    h.parameter("J_load", p["mechanism.crank_inertia"], unit="kg m^2", positive=True,
                source="harness: the crank inertia (Table 2) on the gear's crank side")
    h.add(I("load", "J_load"))
    h.connect(h.ports["out"], "load")
    return h


def feather_harness(p: VehicleParameters, per_wing: int = 8) -> BondGraph:
    """The feather alone on a still wing, its flap seeing the flight speed as chordwise
    air (``v_t``), so that its air damping is the wing's law linearised at that speed."""
    h = feather(p, per_wing)
    h.name = "feather_alone"
    h.parameters["v_t"].value = p["flight.speed"]
    return h


def mechanism_harness(p: VehicleParameters) -> BondGraph:
    """The slider-crank on a clamped body, its crank driven at 1 rad/s, its wing port free."""
    h = mechanism(p)
    h.name = "mechanism_driven"
    clamp_body(h)
    h.add(Sf("drive", 1.0))
    h.connect("drive", h.ports["in"])
    return h


def wing_harness(p: VehicleParameters, feathers: int = 0, clamp_hinge: bool = False,
                 side: int = -1) -> BondGraph:
    """A wing on a clamped body (all six body velocities zero); the hinge is driven by a
    torque ``tau`` (or clamped too: then the wing is held still in the gust)."""
    h = wing(p, side, feathers)
    h.name = "wing_clamped" if clamp_hinge else "wing_on_clamped_body"
    clamp_body(h)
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
