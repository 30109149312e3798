"""
The EM covert feather under a gust
==================================

A vehicle with one covert feather per wing (:meth:`featherbond.uav.Vehicle.build`)
meets a 1-cosine gust (:class:`featherbond.gusts.OneMinusCosineGust`) on its right
wing. The gust pushes the feather's flap; the local controller drives the voice coil,
which opens the flap further and vents part of the gust through the wing; the
piezoelectric stack harvests a little of the flap's motion. Each output of the feather
is named ``wing_<side>.f<k>.<signal>``.
"""

import matplotlib.pyplot as plt
import numpy as np

import featherbond.gusts as gusts
from featherbond.uav import Vehicle, VehicleParameters

params = VehicleParameters.load()
gust = gusts.OneMinusCosineGust(amplitude=25.0, length_m=1.0,
                                airspeed=params["flight.speed"], t_start=0.2)
t_end = 1.0

vehicle = Vehicle.build(params, feathers_per_wing=1)
run = vehicle.simulate(t_end, inputs=vehicle.gust_inputs(gust, side="r"))
print(f"{vehicle.system.n_states} states: {run.message}")
f1 = "wing_r.f1"
for name in ("deflection", "opening", "coil_current", "pzt_voltage"):
    y = np.asarray(run[f"{f1}.{name}"])
    print(f"  peak |{f1}.{name}| = {np.max(np.abs(y)):.4g}")

fig, axes = plt.subplots(2, 2, figsize=(9, 5), sharex=True, layout="constrained")
for ax, (name, unit) in zip(axes.flat, [("deflection", "m"), ("opening", "-"),
                                        ("coil_current", "A"), ("pzt_voltage", "V")],
                            strict=True):
    ax.plot(run.t, run[f"{f1}.{name}"])
    ax.set(title=f"{f1}.{name}", ylabel=unit)
for ax in axes[1]:
    ax.set_xlabel("t (s)")
plt.show()
