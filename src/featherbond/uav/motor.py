"""DC motor with battery and gear (Section 3.2 of the paper), its rotor a body turning
inside the main body.

Law (relative to the body, whose roll rate adds to the rotor's spin)::

    V = Ra i + La di/dt + k omega_m                  (armature loop, 1-junction "i")
    Jr d(omega_x + sigma omega_m)/dt = k i - b omega_m - n tau_c     (rotor)
    omega_c = n omega_m                               (gear TF, n = 0.112)

Bond graph: ``MSe battery -> 1_i [Ra, La] -> GY k -> 1_wm -> TF sqrt(n) -> 1_mid -> TF
sqrt(n) -> 1_shaft -> port out`` (SmartBird's two-stage gear, taken as two equal
stages), the damping R on one of the three shafts; the rotor is an axial rotor on
``sigma e_x`` (:func:`~featherbond.uav.multibody.axial_rotor`): its inertia sits on the
absolute spin ``omega_x + sigma omega_m``, so the motor's torque reacts on the body and
the rotor's spin couples gyroscopically to pitch and yaw. The battery voltage is the
input ``V`` (nominal 7.2 V), so the linearization has it in B as the paper's two Se
inputs. Units: V, ohm, H, N m/A, N m s/rad, kg m^2.

Where Table 2's damping acts is a choice (``damping_at``): on the rotor (``"rotor"``, b
times the motor speed), on the gear's intermediate shaft (``"intermediate"``) or on its
output shaft, the crank (``"gear_output"``); see the vehicle docs for what each gives.
"""

from __future__ import annotations

from ..bondgraph import GY, TF, BondGraph, I, MSe, One, R
from ..bondgraph.errors import ParameterError
from .multibody import axial_rotor, body_ports
from .params import VehicleParameters, declare_parameters

DAMPING_AT = ("rotor", "intermediate", "gear_output")


def motor(p: VehicleParameters, damping_at: str = "gear_output") -> BondGraph:
    """Build one motor + gear component with port ``out`` (the gear's crank side) and
    ports ``roll pitch yaw`` (to the body)."""
    if damping_at not in DAMPING_AT:
        raise ParameterError(f"damping_at = {damping_at!r}: choose one of {', '.join(DAMPING_AT)}",
                             parameter="damping_at")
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
    g.parameter("side", 1.0, unit="1", source="set by the vehicle: +1 left, -1 right")
    body_ports(g, ("wx", "wy", "wz"))
    g.add(One("wm"))
    g.add(R("friction", "b"))
    # SmartBird's two-stage gear: two equal stages sqrt(n) each, an intermediate shaft
    g.add(TF("gear1", "sqrt(n)"))
    g.add(One("mid"))
    g.add(TF("gear2", "sqrt(n)"))
    g.add(One("shaft"))
    g.connect("battery", "i")
    g.connect("i", "armature_R")
    g.connect("i", "armature_L")
    g.connect("i", "emf.1")
    g.connect("emf.2", "wm")
    axial_rotor(g, "rotor", "Jr", "side", rate="wm")
    g.chain("wm", "gear1.1")
    g.chain("gear1.2", "mid", "gear2.1")
    g.connect("gear2.2", "shaft")
    g.connect({"rotor": "wm", "intermediate": "mid", "gear_output": "shaft"}[damping_at],
              "friction")
    g.expose("out", "shaft")
    g.output("current", "armature_L.f")
    g.output("speed", "wm.f")
    return g
