"""
Wing sweep and wing optimisation
================================

Which root chord and taper of ``utp-tapered``'s wing need the least net buoyancy for a 0.3 m/s
glide at -25 deg, among wings whose slowest mode decays at least as fast as 0.049 1/s? A grid
sweep answers it on a grid (a small 8 x 8 one here: the README's 20 x 20 takes about 2 s), and the
optimiser answers the related continuous question with exact derivatives (IPOPT).
"""

import math

import matplotlib.pyplot as plt
import numpy as np

import glider_casadi as gc

model = gc.build_model(gc.load_vehicle("utp-tapered"))
ds = gc.sweep(
    model,
    {"wing.root_chord": np.linspace(0.08, 0.16, 8), "wing.taper": np.linspace(0.3, 1.0, 8)},
    operating_point={"kind": "glide", "flight_path_angle": math.radians(-25), "speed": 0.3},
    metrics=["net_buoyancy", "max_real_eigenvalue", "wing.area"],
    progress=False,
)
admissible = ds.where(ds.max_real_eigenvalue <= -0.049)
best = ds.isel(admissible.net_buoyancy.argmin(...))
print(
    f"grid optimum: root chord {float(best['wing.root_chord']):.3f} m, taper {float(best['wing.taper']):.2f}: "
    f"{1000 * float(best.net_buoyancy):.1f} g"
)

# %%
# The net buoyancy over the grid, the stability limit as a line.
fig, ax = plt.subplots(figsize=(6, 4.5), dpi=150)
chord, taper = ds["wing.root_chord"].values, ds["wing.taper"].values
filled = ax.contourf(chord, taper, 1000 * ds.net_buoyancy.values.T, levels=12)
fig.colorbar(filled, ax=ax, label="net buoyancy [g]")
ax.contour(chord, taper, ds.max_real_eigenvalue.values.T, levels=[-0.049], colors="k", linestyles="--")
ax.plot([], [], "k--", label="slowest mode decays at 0.049 1/s")
ax.plot(float(best["wing.root_chord"]), float(best["wing.taper"]), "r*", ms=12, label="best admissible")
ax.set_xlabel("wing root chord [m]")
ax.set_ylabel("wing taper ratio [-]")
ax.set_title("utp-tapered, -25 deg glide at 0.3 m/s")
ax.legend(loc="upper right")
fig.tight_layout()

# %%
# The optimiser: the fastest -25 deg glide at 0.1 kg net buoyancy over root chord and taper at
# the tapered preset's wing area (a fair comparison of planforms), the glide as constraints.
design = gc.optimize_glide_design(
    model,
    design={"wing.root_chord": (0.08, 0.2), "wing.taper": (0.3, 1.0)},
    flight_path_angle=math.radians(-25),
    net_buoyancy=0.1,
    wing_area=0.0882,
)
print(design)
print(design.trim)
