"""
Exporter: python-control
========================

The nonlinear model as a ``control.NonlinearIOSystem`` (named signals, the parameter vector as
``params['p']``) and the linearisation at a glide as a named ``control.StateSpace`` in
deviation variables, with its step response.
"""

from math import radians

import control
import matplotlib.pyplot as plt
import numpy as np

import glider_casadi as gc

model = gc.build_model(gc.load_vehicle("utp-rectangular"))
glide = gc.solve_steady_glide(model, flight_path_angle=radians(-25), speed=0.3)

nlsys = gc.to_nlsys(model)
op = gc.nlsys_operating_point(model, glide)
# at the trim the velocities and attitude are steady (the position moves along the glide path)
xdot = nlsys.updfcn(0.0, op.states, op.inputs, {"p": model.p})
assert np.allclose(xdot[3:], 0.0, atol=1e-9)
print(nlsys.name, nlsys.ninputs, "inputs,", nlsys.nstates, "states")

lin = gc.linearize(model, glide, "longitudinal", inputs=("elevator",))
sys = lin.to_statespace(outputs=["speed", "flight_path_angle"])
print(sys.name, sys.input_labels, sys.output_labels)

# %%
# Response to a 1 deg elevator step (deviation variables).
response = control.step_response(sys * radians(1.0), T=np.linspace(0, 60, 601))
fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6, 4.5), dpi=150)
axes[0].plot(response.time, response.outputs[0, 0], label="speed")
axes[0].set_ylabel("speed change [m/s]")
axes[1].plot(response.time, np.degrees(response.outputs[1, 0]))
axes[1].set_ylabel("flight-path angle change [deg]")
axes[1].set_xlabel("time [s]")
axes[0].set_title("utp-rectangular: 1 deg elevator step at the -25 deg glide")
for ax in axes:
    ax.grid(True)
fig.tight_layout()
