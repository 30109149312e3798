"""DC motor with battery and gear (Section 3.2 of the paper).

Law::

    V = Ra i + La di/dt + k omega_m          (armature loop, 1-junction "i")
    Jr domega_m/dt = k i - b omega_m - n tau_c   (rotor, 1-junction "wm")
    omega_c = n omega_m                       (gear TF, n = 0.112)

Bond graph: ``Se/MSe battery -> 1_i [Ra, La] -> GY k -> 1_wm [Jr, b] -> TF n -> port out``.
The battery voltage is the input ``V`` (nominal 7.2 V), so the linearization has it in B
as the paper's two Se inputs. Units: V, ohm, H, N m/A, N m s/rad, kg m^2.
"""

from __future__ import annotations

from ..bondgraph import GY, TF, BondGraph, I, MSe, One, R
from .params import VehicleParameters, declare_parameters


def motor(p: VehicleParameters) -> BondGraph:
    """Build one motor + gear component with port ``out`` (the gear's crank side)."""
    g = BondGraph("motor", doc=__doc__ or "")
    rows = [("Ra", "motor.resistance", "ohm"), ("La", "motor.inductance", "H"),
            ("k", "motor.torque_constant", "N m/A"), ("b", "motor.damping", "N m s/rad"),
            ("Jr", "motor.rotor_inertia", "kg m^2"), ("n", "motor.gear_ratio", "1")]
    declare_parameters(g, p, rows)
    g.input("V", p["motor.voltage"], unit="V")
    g.add(MSe("battery", input="V"))
    g.add(One("i"))
    g.add(R("armature_R", "Ra"))
    g.add(I("armature_L", "La"))
    g.add(GY("emf", "k"))
    g.add(One("wm"))
    g.add(I("rotor", "Jr"))
    g.add(R("friction", "b"))
    g.add(TF("gear", "n"))
    g.connect("battery", "i")
    g.connect("i", "armature_R")
    g.connect("i", "armature_L")
    g.connect("i", "emf.1")
    g.connect("emf.2", "wm")
    g.connect("wm", "rotor")
    g.connect("wm", "friction")
    g.connect("wm", "gear.1")
    g.expose("out", "gear.2")
    g.output("current", "armature_L.f")
    g.output("speed", "wm.f")
    return g
