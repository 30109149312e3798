"""
A linearization handed to python-control
========================================

A DC motor whose supply voltage is an input (an ``MSe``) is linearized exactly
(:func:`featherbond.bondgraph.linearize`) and converted to a python-control
``StateSpace`` (:meth:`~featherbond.bondgraph.LinearModel.to_control`). Its DC gain
must be ``K / (Ra B + K^2)`` rad/s per volt; python-control draws the step response and
the Bode plot.
"""

import control
import matplotlib.pyplot as plt
import numpy as np

import featherbond.bondgraph as fb

Ra, La, K, J, B = 5.1, 1e-3, 8.13e-3, 1e-5, 6.8e-4
g = fb.BondGraph("dc_motor")
for element in (fb.MSe("V", input="V"), fb.One("i"), fb.R("Ra", Ra), fb.I("La", La),
                fb.GY("K", K), fb.One("w"), fb.I("J", J), fb.R("B", B)):
    g.add(element)
for a, b in [("V", "i"), ("i", "Ra"), ("i", "La"), ("i", "K.1"), ("K.2", "w"),
             ("w", "J"), ("w", "B")]:
    g.connect(a, b)
g.output("speed", "J.f")

lin = fb.linearize(fb.compile_model(fb.derive(g)), inputs=["V"], outputs=["speed"])
print(f"A = {lin.A.tolist()}; poles {np.round(lin.poles(), 2)}")
sys = lin.to_control()
print(sys)
gain = float(np.real(control.dcgain(sys)))
print(f"DC gain {gain:.4f} rad/s/V; K / (Ra B + K^2) = {K / (Ra * B + K**2):.4f}")

t, y = control.step_response(sys, T=np.linspace(0.0, 0.1, 400))
fig, ax = plt.subplots(figsize=(5, 3.2), layout="constrained")
ax.plot(t, np.squeeze(y))
ax.set(xlabel="t (s)", ylabel="speed (rad/s) per volt", title="step response")
plt.figure()
control.bode_plot(sys, omega=np.logspace(0, 5, 200))
plt.show()
