"""The vortex-lattice reference numbers used by tests/flight/test_strips.py.

Not a test and not run by the suite: AeroSandbox (PyPI ``aerosandbox`` 4.2.10) is not a
dependency of the project (it pins its own CasADi, which the engine's tests are tied to).
Run it in a separate environment::

    python -m venv /tmp/asb && /tmp/asb/bin/pip install aerosandbox
    /tmp/asb/bin/python tests/flight/vlm_reference.py

Printed on 2026-12-15 (full span, no root gap): CL_alpha 4.5996 per rad (S = b c),
L_p -2.3804 N m s/rad at 5 m/s.
"""

import aerosandbox as asb  # type: ignore[import-not-found]
import numpy as np

b, c, V = 2.2, 0.28, 5.0


def wing(y0: float) -> asb.Wing:
    foil = asb.Airfoil("naca0001")
    return asb.Wing(name="w", symmetric=True, xsecs=[
        asb.WingXSec(xyz_le=[0, y0, 0], chord=c, airfoil=foil),
        asb.WingXSec(xyz_le=[0, b / 2, 0], chord=c, airfoil=foil)])


def run(ap: asb.Airplane, alpha: float = 0.0, p: float = 0.0) -> tuple[dict, asb.OperatingPoint]:
    op = asb.OperatingPoint(atmosphere=asb.Atmosphere(altitude=0), velocity=V, alpha=alpha, p=p)
    vlm = asb.VortexLatticeMethod(ap, op, spanwise_resolution=40, chordwise_resolution=8)
    return vlm.run(), op


if __name__ == "__main__":
    for y0 in (0.0, 0.05):
        ap = asb.Airplane(wings=[wing(y0)], xyz_ref=[0.07, 0, 0], s_ref=b * c, c_ref=c,
                          b_ref=b)
        a1, op = run(ap, 1.0)
        a0, _ = run(ap, -1.0)
        cla = (a1["CL"] - a0["CL"]) / np.radians(2.0)
        r1, op = run(ap, 0.0, 0.2)
        r0, _ = run(ap, 0.0, -0.2)
        q = 0.5 * op.atmosphere.density() * V**2
        lp = (r1["Cl"] - r0["Cl"]) / 0.4 * q * b * c * b
        print(f"root gap {y0}: CL_alpha {cla:.4f} per rad (S = b c), L_p {lp:.4f} N m s/rad")
