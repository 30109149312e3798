"""
RC discharge and a DC motor from model files
============================================

Two model files of ``examples/models`` (TOML, never executed) through the engine:
:func:`~featherbond.bondgraph.load_model`, :func:`~featherbond.bondgraph.derive`,
:func:`~featherbond.bondgraph.compile_model`, :func:`~featherbond.bondgraph.simulate`.
The RC circuit's capacitor voltage must follow ``v0 exp(-t / (R C))``; the motor's
current and speed settle where the armature and the viscous friction balance.
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import featherbond.bondgraph as fb

# as a script, next to this file; in sphinx-gallery (no __file__), in the folder it runs
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
MODELS = HERE.parent / "models"

# %%
# The RC circuit: one state, the charge ``q_C``; its output ``v`` is the capacitor's
# effort.
rc = fb.compile_model(fb.derive(fb.load_model(MODELS / "rc.toml")))
t = np.linspace(0.0, 5.0, 101)
res = fb.simulate(rc, (0.0, 5.0), t_eval=t)
exact = np.exp(-t / (1000.0 * 1e-3))
print(f"RC: {res.message}; largest error against exp(-t/RC): "
      f"{np.max(np.abs(res['v'] - exact)):.2e} V")

# %%
# The DC motor: its outputs ``current`` and ``speed``, from 7.2 V at rest.
dc_system = fb.derive(fb.load_model(MODELS / "dc_motor.toml"))
print(dc_system)
dc = fb.compile_model(dc_system)
t_dc = np.linspace(0.0, 0.3, 301)
run = fb.simulate(dc, (0.0, 0.3), t_eval=t_dc)
speed = run["speed"]
print(f"DC motor: {run.message}; final current {run['current'][-1]:.3f} A, "
      f"speed {speed[-1]:.1f} rad/s")

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.2), layout="constrained")
ax1.plot(t, res["v"], label="featherbond")
ax1.plot(t, exact, "k:", label="v0 exp(-t/RC)")
ax1.set(xlabel="t (s)", ylabel="v (V)", title="RC discharge")
ax1.legend()
ax2.plot(t_dc, run["current"], label="current (A)")
ax2b = ax2.twinx()
ax2b.plot(t_dc, speed, "C1", label="speed (rad/s)")
ax2.set(xlabel="t (s)", ylabel="current (A)", title="DC motor start-up")
ax2b.set_ylabel("speed (rad/s)")
plt.show()
