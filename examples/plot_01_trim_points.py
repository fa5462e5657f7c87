"""
Trim points: steady glides and a steady spiral
==============================================

A glide is asked for by what is held (here the flight-path angle and the speed: the inverse
problem, the controls are solved for) or by the controls (the forward problem). Every
``TrimPoint`` is returned only after its scaled residual is below 1e-9.
"""

from math import degrees, radians

import matplotlib.pyplot as plt
import numpy as np

import glider_casadi as gc

model = gc.build_model(gc.load_vehicle("utp-rectangular"))

# inverse glide: angle and speed held, net buoyancy and sliding mass solved for
glide = gc.solve_steady_glide(model, flight_path_angle=radians(-25), speed=0.3)
print(glide)
print(f"net buoyancy {1000 * glide.control('net_buoyancy'):.1f} g, pitch {degrees(glide.theta):.2f} deg")

# forward glide: the controls held, the glide found
forward = gc.solve_steady_glide(
    model, net_buoyancy=glide.control("net_buoyancy"), movable_mass_x=glide.control("movable_mass_x")
)
assert abs(forward.flight_path_angle - glide.flight_path_angle) < 1e-6

# inverse spiral: a 15 m turn at -25 deg
spiral = gc.solve_steady_spiral(model, turn_radius=15.0, flight_path_angle=radians(-25))
print(spiral)

# %%
# The glide polar: net buoyancy needed for each flight-path angle at 0.3 m/s.
angles = np.linspace(-45, -15, 9)
buoyancy = [
    1000 * gc.solve_steady_glide(model, flight_path_angle=radians(a), speed=0.3).control("net_buoyancy") for a in angles
]
fig, ax = plt.subplots(figsize=(6, 4), dpi=150)
ax.plot(angles, buoyancy, "o-")
ax.set_xlabel("flight-path angle [deg]")
ax.set_ylabel("net buoyancy [g]")
ax.set_title("utp-rectangular: steady glides at 0.3 m/s")
ax.grid(True)
fig.tight_layout()
