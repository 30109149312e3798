"""The flying vehicle's aerodynamic geometry: what the vehicle file does not give.

Every value is an assumption of this module (the paper leaves out the aerodynamics, its
Section 3.7); each field says why it has its value. The wing's span, chord, root offset
and the air density come from the vehicle file (:class:`~featherbond.uav.VehicleParameters`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..bondgraph.errors import ParameterError

#: the spanwise loading models (kept here, not imported from .strips: geometry is a leaf)
SPANWISE_LOADINGS = ("weissinger", "prandtl", "strip")

#: field -> (unit, source)
SOURCES: dict[str, tuple[str, str]] = {
    "wing_ac_x": ("m", "assumption: the wing's quarter-chord line 2 cm ahead of the centre "
                  "of mass (the masses sit at x = 0): without a tail the glider is then "
                  "statically unstable in pitch, with it stable"),
    "cd0": ("1", "assumption: profile drag of a thin cambered membrane wing at Re ~ 1e5"),
    "oswald": ("1", "assumption: span efficiency of the induced drag"),
    "span_efficiency": ("1", "lifting-line slope with e = 1 (flight-reference.md)"),
    "stall_deg": ("deg", "assumption: a thin wing stalls at about 12-15 deg; above, the "
                  "flat plate's C_N = 2 sin(alpha) (Hoerner)"),
    "tail_arm": ("m", "assumption: SmartBird-like tail 0.6 m behind the centre of mass"),
    "htail_span": ("m", "assumption: horizontal tail span"),
    "htail_chord": ("m", "assumption: horizontal tail chord"),
    "htail_incidence": ("rad", "assumption: all-moving tail rigged at zero; the elevator "
                        "turns the whole surface"),
    "vtail_height": ("m", "assumption: vertical tail height"),
    "vtail_chord": ("m", "assumption: vertical tail chord"),
    "wing_incidence": ("rad", "assumption: wing rigged at zero incidence to the body x axis"),
    "lift_slope_scale": ("1", "1: the theory; a robustness study's factor on every wing strip's "
                         "attached-flow lift slope (featherbond.control.analysis)"),
    "spanwise_loading": ("", "theory: the wing strips' lift slopes from Weissinger's extended "
                         "lifting line of the planform, per strip and per load case (symmetric, "
                         "rolling); 'prandtl' for Prandtl's lifting line, 'strip' for one "
                         "lifting-line slope on every strip"),
}


@dataclass(frozen=True)
class FlightGeometry:
    """Aerodynamic geometry and coefficients (SI units, angles in rad unless ``_deg``).

    The tail is massless (its mass is not known; its inertia is left in the body's).
    Downwash at the tail is not modelled (it would lower the tail's effective slope).
    ``spanwise_loading`` names the wing's spanwise lift model
    (``featherbond.flight.strips.spanwise_lift_slopes``): ``"weissinger"`` (default),
    ``"prandtl"`` or ``"strip"``. ``twist_ratio`` (0: off) turns the flapping wing's
    strips by a share of their plunge angle (SmartBird's active torsion).
    """

    wing_ac_x: float = 0.02
    cd0: float = 0.02
    oswald: float = 0.9
    span_efficiency: float = 1.0
    stall_deg: float = 14.0
    tail_arm: float = 0.6
    htail_span: float = 0.5
    htail_chord: float = 0.16
    htail_incidence: float = 0.0
    vtail_height: float = 0.2
    vtail_chord: float = 0.16
    wing_incidence: float = 0.0
    spanwise_loading: str = "weissinger"
    twist_ratio: float = 0.0
    twist_speed: float = 9.0
    lift_slope_scale: float = 1.0

    def __post_init__(self) -> None:
        if self.spanwise_loading not in SPANWISE_LOADINGS:
            raise ParameterError(f"spanwise_loading = {self.spanwise_loading!r}: choose one of "
                                 f"{', '.join(SPANWISE_LOADINGS)}", parameter="spanwise_loading")
        for f in fields(self):
            if f.name == "spanwise_loading":
                continue
            v = getattr(self, f.name)
            if not math.isfinite(v):
                raise ParameterError(f"flight geometry {f.name} = {v!r} is not finite",
                                     parameter=f.name)
            if f.name in ("wing_ac_x", "htail_incidence", "wing_incidence"):
                continue
            if f.name == "twist_ratio":
                if not 0 <= v <= 1:
                    raise ParameterError(f"twist_ratio = {v!r} must lie in [0, 1] (1 cancels "
                                         f"the strip's whole plunge angle)",
                                         parameter="twist_ratio")
                continue
            if v <= 0:
                raise ParameterError(f"flight geometry {f.name} = {v!r} is non-physical: it "
                                     f"must be positive", parameter=f.name)
        if self.stall_deg >= 90:
            raise ParameterError(f"stall_deg = {self.stall_deg} must be below 90",
                                 parameter="stall_deg")

    @property
    def htail_area(self) -> float:
        return self.htail_span * self.htail_chord

    @property
    def htail_aspect_ratio(self) -> float:
        return self.htail_span / self.htail_chord

    @property
    def vtail_area(self) -> float:
        return self.vtail_height * self.vtail_chord

    @property
    def vtail_aspect_ratio(self) -> float:
        return self.vtail_height / self.vtail_chord

    def rows(self) -> list[tuple[str, float | str, str, str]]:
        """``(name, value, unit, source)`` of every field, for reports."""
        return [(f.name, getattr(self, f.name), *SOURCES[f.name]) for f in fields(self)]
