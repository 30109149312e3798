"""
The vehicle under a gust, with and without the GMS
==================================================

The whole vehicle (:meth:`featherbond.uav.Vehicle.build`: body, motors, mechanisms,
wings and 8 covert feathers per wing) for 1 s under a 25 m/s 1-cosine gust on the
right wing, beside the same vehicle without feathers (``feathers_per_wing=0``). The
gust inputs come from :meth:`~featherbond.uav.Vehicle.gust_inputs`. Both start from
rest, so the start-up of the flapping is in the curves too.
"""

import matplotlib.pyplot as plt
import numpy as np

import featherbond.gusts as gusts
from featherbond.uav import Vehicle, VehicleParameters

params = VehicleParameters.load()
gust = gusts.OneMinusCosineGust(amplitude=25.0, length_m=1.0,
                                airspeed=params["flight.speed"], t_start=0.3)
t_end = 1.0
runs = {}
for n in (0, 8):
    v = Vehicle.build(params, feathers_per_wing=n)
    runs[n] = v.simulate(t_end, inputs=v.gust_inputs(gust, side="r"))
    peak = {k: float(np.max(np.abs(runs[n][k]))) for k in ("body.z", "wing_r.load")}
    print(f"{n} feathers per wing, {v.system.n_states} states, {runs[n].message}: "
          f"peak |z| {peak['body.z']:.3g} m, peak |wing load| {peak['wing_r.load']:.3g} N")

fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), layout="constrained")
t = np.linspace(0.0, t_end, 201)
axes[0].plot(t, gust(t))
axes[0].set(title="gust (m/s)", xlabel="t (s)")
for n, label in ((0, "without GMS"), (8, "GMS, 8 per wing")):
    axes[1].plot(runs[n].t, runs[n]["wing_r.load"], label=label)
    axes[2].plot(runs[n].t, runs[n]["body.z"], label=label)
axes[1].set(title="right wing load (N)", xlabel="t (s)")
axes[2].set(title="heave z (m)", xlabel="t (s)")
axes[2].legend()
plt.show()
