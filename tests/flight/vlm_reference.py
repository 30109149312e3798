"""The vortex-lattice reference numbers used by tests/flight/test_validation.py.

Not a test and not run by the suite: AeroSandbox (PyPI ``aerosandbox`` 4.2.10) is not a
dependency of the project (it pins its own CasADi, which the engine's tests are tied to).
Run it in a separate environment::

    python -m venv /tmp/asb && /tmp/asb/bin/pip install aerosandbox==4.2.10
    /tmp/asb/bin/python tests/flight/vlm_reference.py

The planform is the flight model's: a flat 2.2 m x 0.28 m rectangular wing, full span
(the torso carries lift), the vehicle's centre of mass 2 cm behind the quarter-chord line
(moments about it), and with the horizontal tail the flight geometry's 0.5 m x 0.16 m tail
with its quarter chord 0.6 m behind the centre of mass. 40 spanwise x 8 chordwise panels,
5 m/s, sea-level air (1.225 kg/m^3). Printed on 2026-12-18 (CL_alpha and Cm_alpha per rad
with S = b c and c_ref = c, L_p in N m s/rad)::

    wing: CL_alpha 4.5996, Cm_alpha 0.3640, L_p -2.3804
    wing + htail: CL_alpha 4.9066, Cm_alpha -0.2016, L_p -2.3797
    root gap 0.05: CL_alpha 3.6593, Cm_alpha 0.3199, L_p -2.3765
"""

import aerosandbox as asb  # type: ignore[import-not-found]
import numpy as np

b, c, V = 2.2, 0.28, 5.0
X_CG = c / 4 + 0.02  # the wing's quarter chord lies 2 cm ahead of the centre of mass
FOIL = asb.Airfoil("naca0001")


def surface(name: str, x_le: float, y0: float, span: float, chord: float) -> asb.Wing:
    return asb.Wing(name=name, symmetric=True, xsecs=[
        asb.WingXSec(xyz_le=[x_le, y0, 0], chord=chord, airfoil=FOIL),
        asb.WingXSec(xyz_le=[x_le, span / 2, 0], chord=chord, airfoil=FOIL)])


def run(ap: asb.Airplane, alpha: float = 0.0, p: float = 0.0) -> tuple[dict, asb.OperatingPoint]:
    op = asb.OperatingPoint(atmosphere=asb.Atmosphere(altitude=0), velocity=V, alpha=alpha, p=p)
    vlm = asb.VortexLatticeMethod(ap, op, spanwise_resolution=40, chordwise_resolution=8)
    return vlm.run(), op


if __name__ == "__main__":
    htail = surface("h", X_CG + 0.6 - 0.16 / 4, 0.0, 0.5, 0.16)
    cases = {"wing": [surface("w", 0.0, 0.0, b, c)],
             "wing + htail": [surface("w", 0.0, 0.0, b, c), htail],
             "root gap 0.05": [surface("w", 0.0, 0.05, b, c)]}
    for name, wings in cases.items():
        ap = asb.Airplane(wings=wings, xyz_ref=[X_CG, 0, 0], s_ref=b * c, c_ref=c, b_ref=b)
        a1, op = run(ap, 1.0)
        a0, _ = run(ap, -1.0)
        cla = (a1["CL"] - a0["CL"]) / np.radians(2.0)
        cma = (a1["Cm"] - a0["Cm"]) / np.radians(2.0)
        r1, op = run(ap, 0.0, 0.2)
        r0, _ = run(ap, 0.0, -0.2)
        q = 0.5 * op.atmosphere.density() * V**2
        lp = (r1["Cl"] - r0["Cl"]) / 0.4 * q * b * c * b
        print(f"{name}: CL_alpha {cla:.4f} per rad (S = b c), Cm_alpha {cma:.4f} per rad "
              f"(c_ref = c), L_p {lp:.4f} N m s/rad")
