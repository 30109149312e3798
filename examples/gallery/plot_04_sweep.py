"""
A parameter sweep
=================

A study (TOML, read by :func:`featherbond.studies.parse_study`) varies the damping of a damped
oscillator under a step force (the case function
``featherbond.studies.toy:damped_oscillator``, which needs no vehicle) and
:func:`featherbond.studies.run_study` runs every case, here one after the other
(``scheduler="serial"``; leave it out for a local Dask cluster). The results are a
table; the peak displacements are drawn beside the analytic law
``x_s (1 + exp(-zeta pi / sqrt(1 - zeta^2)))``. The same file format runs the vehicle
studies of ``examples/studies`` with ``featherbond sweep``.
"""

import tempfile
import tomllib

import matplotlib.pyplot as plt
import numpy as np

from featherbond.studies import collect, parse_study, run_study
from featherbond.studies.toy import peak_displacement

spec = """
[study]
name = "damping"
case = "featherbond.studies.toy:damped_oscillator"
metrics = ["peak"]

[fixed]
mass = 1.0
stiffness = 4.0
amplitude = 1.0

[vary]
damping = [0.1, 0.4, 0.8, 1.6, 2.4, 3.2]
"""
study = parse_study(tomllib.loads(spec), source="damping study")
with tempfile.TemporaryDirectory() as out:
    summary = run_study(study, out, scheduler="serial", progress=False)
    print(summary)
    table = collect(out, study, write=False).sort_values("damping")
print(table[["damping", "peak"]].to_string(index=False))

zeta = np.linspace(0.02, 1.0, 100)
c = zeta * 2.0 * np.sqrt(4.0 * 1.0)
fig, ax = plt.subplots(figsize=(5, 3.2), layout="constrained")
ax.plot(c, [peak_displacement(1.0, 4.0, ci, 1.0) for ci in c], "k:", label="analytic")
ax.plot(table["damping"], table["peak"], "o", label="sweep")
ax.set(xlabel="damping c (N s/m)", ylabel="peak displacement (m)")
ax.legend()
plt.show()
