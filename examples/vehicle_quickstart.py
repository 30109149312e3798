"""The flapping-wing UAV in a few lines: build, simulate a gust, linearize.

Run: python examples/vehicle_quickstart.py
"""

from __future__ import annotations

import numpy as np

from featherbond.gusts import OneMinusCosineGust
from featherbond.uav import Vehicle, VehicleParameters


def main() -> None:
    p = VehicleParameters.load()  # the packaged SmartBird-like vehicle, values with sources
    for n in (0, 8):
        v = Vehicle.build(p, feathers_per_wing=n)  # graph -> causality -> equations -> CasADi
        gust = OneMinusCosineGust(25.0, length_m=1.0, airspeed=p["flight.speed"],
                                  t_start=0.5, hold=False)
        r = v.simulate(3.0, inputs=v.gust_inputs(gust, side="r"))
        print(f"{n} feathers per wing: {v.system.n_states} states "
              f"(derived in {v.timings['derive']:.2f} s); run {r.message}; "
              f"peak wing load {np.max(np.abs(r['wing_r.load'])):.1f} N, "
              f"peak |z| {np.max(np.abs(r['body.z'])):.2f} m, "
              f"peak |roll| {np.max(np.abs(r['body.roll'])):.2f} rad")
    lin = v.linearize(inputs=["wing_r.gust"], outputs=["wing_r.load"])
    print("gust -> wing load:", lin.pole_counts())


if __name__ == "__main__":
    main()
