"""
Linearisation, modes and LQR
============================

The exact linearisation (CasADi Jacobians) at a verified glide, its modes, an LQR design with
Bryson's weights and a closed-loop simulation of the nonlinear model after a disturbance.
"""

from math import radians

import matplotlib.pyplot as plt
import numpy as np

import glider_casadi as gc

model = gc.build_model(gc.load_vehicle("utp-rectangular"))
glide = gc.solve_steady_glide(model, flight_path_angle=radians(-25), speed=0.3)

lin = gc.linearize(model, glide, "longitudinal", inputs=("elevator",))
print(lin)
for mode in gc.modes(lin):
    print(mode)

design = gc.design_lqr(lin, *gc.bryson_weights(lin))
print(design)
assert np.all(np.linalg.eigvals(lin.A - lin.B @ design.K).real < 0)

# %%
# Closed loop on the nonlinear 6-DOF model, from a 0.05 rad pitch disturbance.
x0 = np.array(glide.x, dtype=float)
x0[model.state_names.index("theta")] += 0.05
run = gc.simulate(model, x0, 60.0, control=gc.lqr_law(design, model, glide))
free = gc.simulate(model, x0, 60.0, u=glide.u)
theta = model.state_names.index("theta")
fig, ax = plt.subplots(figsize=(6, 4), dpi=150)
ax.plot(free.t, np.degrees(free.x[:, theta] - glide.theta), label="controls held")
ax.plot(run.t, np.degrees(run.x[:, theta] - glide.theta), "--", label="LQR (elevator)")
ax.set_xlabel("time [s]")
ax.set_ylabel("pitch deviation [deg]")
ax.set_title("utp-rectangular, -25 deg glide at 0.3 m/s")
ax.legend()
ax.grid(True)
fig.tight_layout()
