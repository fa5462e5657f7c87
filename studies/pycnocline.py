"""A dive through a pycnocline: net buoyancy, speed and glide angle against depth, simulated
and from trims (issue 25).

The seed glider (utp-tapered) with a compressible hull (a ``[buoyancy]`` table: hull volume at
its reference density, compressibility and thermal expansion, assumed values below) is trimmed
for a -30 deg, 0.3 m/s glide in the warm, light surface layer and then dives with its ballast and
sliding mass held through a tanh pycnocline into colder, denser water. The simulation's water
follows its depth (``simulate(..., ocean=profile)``); the trims are forward glides of the same
controls at each depth (``solve_steady_glide(..., ocean=profile, depth=D)``). Once settled
(outside the pycnocline and after its transient), simulated and trimmed speeds agree (< 1 %).

Run ``main(out_dir, quick)``; writes ``results.json``, ``report.md`` and ``pycnocline.png``.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi import io, plotting
from glider_casadi.dynamics import build_model
from glider_casadi.ocean import OceanProfile, local_net_buoyancy
from glider_casadi.simulate import simulate
from glider_casadi.trim import solve_steady_glide
from glider_casadi.vehicle import Buoyancy
from glider_casadi.vehicles import load_vehicle

VEHICLE = "utp-tapered"
GLIDE_DEG, SPEED = -30.0, 0.3  # trimmed in the surface water [deg, m/s]
# assumed hull: aluminium/composite pressure hull, less compressible than sea water (4.4e-10/Pa)
COMPRESSIBILITY, THERMAL_EXPANSION = 3.0e-10, 7.0e-5  # [1/Pa], [1/K]
# the water: (rho_top, rho_bottom [kg/m^3], T_top, T_bottom [deg C], centre, half-thickness [m], dive depth [m])
WATER = {"full": (1024.0, 1025.4, 18.0, 8.0, 60.0, 5.0, 200.0), "quick": (1024.0, 1025.4, 18.0, 8.0, 25.0, 3.0, 80.0)}
SETTLED_HALF_THICKNESSES = 4.0  # compare only beyond the centre +- 4 half-thicknesses
SETTLING_DISTANCE = 10.0  # [m] below the pycnocline before the comparison (the phugoid's transient)
TOLERANCE = 0.01  # settled simulated speed vs trims


def vehicle():
    """The study's vehicle: the preset with a compressible [buoyancy] hull at its reference state."""
    base = load_vehicle(VEHICLE)
    hull = base.mass.neutral_mass / base.reference_density  # the displaced volume the ballast is stated at
    table = Buoyancy(hull_volume=hull, compressibility=COMPRESSIBILITY, thermal_expansion=THERMAL_EXPANSION)
    return dataclasses.replace(base, buoyancy=table, sea=None)


def run_study(quick: bool = False) -> dict[str, Any]:
    rho_t, rho_b, t_t, t_b, center, half, bottom = WATER["quick" if quick else "full"]
    ocean = OceanProfile.pycnocline(rho_t, rho_b, center, half, temperature_top=t_t, temperature_bottom=t_b)
    model = build_model(vehicle())
    start = solve_steady_glide(model, flight_path_angle=math.radians(GLIDE_DEG), speed=SPEED, ocean=ocean, depth=0.0)
    controls = {n: start.control(n) for n in ("net_buoyancy", "movable_mass_x")}
    depths = np.linspace(0.0, bottom, 17 if quick else 41)
    trims, warm = [], start
    for d in depths:
        warm = solve_steady_glide(model, **controls, ocean=ocean, depth=float(d), warm_start=warm)
        trims.append(warm)
    trim_speed = np.array([t.speed for t in trims])
    trim_gamma = np.array([t.flight_path_angle for t in trims])
    trim_m0 = np.array([local_net_buoyancy(model, t) for t in trims])
    # simulate until the bottom of the profile is reached (sink rate of the slowest trim)
    duration = 1.1 * bottom / float(np.min(-trim_speed * np.sin(trim_gamma)))
    sim = simulate(model, start, duration, u=start.u, dt=2.0, ocean=ocean)
    y = np.array(model.outputs.map(len(sim.t))(sim.x.T, sim.u.T, sim.p)).T
    sim_depth, sim_speed = sim.depth, y[:, model.output_names.index("speed")]
    sim_gamma = y[:, model.output_names.index("flight_path_angle")]
    p_along = [ocean.parameters(model, max(float(d), 0.0), sim.p) for d in sim_depth]
    sim_m0 = np.array([local_net_buoyancy(model, sim.u[k], p_along[k]) for k in range(len(sim.t))])
    reached = depths <= sim_depth.max()
    at = np.interp(depths[reached], sim_depth, sim_speed)
    deviation = at / trim_speed[reached] - 1
    settled = (np.abs(depths[reached] - center) > SETTLED_HALF_THICKNESSES * half) & ~(
        (depths[reached] > center) & (depths[reached] < center + SETTLED_HALF_THICKNESSES * half + SETTLING_DISTANCE)
    )
    water = ocean.at(depths)
    return {
        "vehicle": VEHICLE,
        "profile": {
            "density_kg_m3": [rho_t, rho_b],
            "temperature_C": [t_t, t_b],
            "pycnocline_depth_m": center,
            "half_thickness_m": half,
        },
        "hull": {"compressibility_per_Pa": COMPRESSIBILITY, "thermal_expansion_per_K": THERMAL_EXPANSION},
        "ballast_setting_kg": controls["net_buoyancy"],
        "movable_mass_x_m": controls["movable_mass_x"],
        "depth_m": depths.tolist(),
        "density_kg_m3": water["density"].tolist(),
        "trim_speed_m_s": trim_speed.tolist(),
        "trim_glide_angle_deg": np.degrees(trim_gamma).tolist(),
        "trim_net_buoyancy_kg": trim_m0.tolist(),
        "simulated_speed_at_depths_m_s": at.tolist(),
        "speed_deviation": deviation.tolist(),
        "settled": settled.tolist(),
        "max_settled_speed_deviation": float(np.max(np.abs(deviation[settled]))),
        "max_speed_deviation_in_pycnocline": float(np.max(np.abs(deviation[~settled]))),
        "simulated_duration_s": float(sim.t[-1]),
        "_series": {"depth": sim_depth, "speed": sim_speed, "gamma": sim_gamma, "m0": sim_m0},
    }


def plot(results: dict[str, Any], out: Path) -> None:
    plt = plotting.plt
    s = results["_series"]
    fig, axes = plt.subplots(1, 4, figsize=(11.0, 4.6), sharey=True)
    d = np.array(results["depth_m"])
    for ax, sim, trim, label in (
        (axes[0], None, np.array(results["density_kg_m3"]), "density [kg/m^3]"),
        (axes[1], s["m0"] * 1e3, np.array(results["trim_net_buoyancy_kg"]) * 1e3, "net buoyancy [g]"),
        (axes[2], s["speed"], np.array(results["trim_speed_m_s"]), "speed [m/s]"),
        (axes[3], np.degrees(s["gamma"]), np.array(results["trim_glide_angle_deg"]), "flight-path angle [deg]"),
    ):
        if sim is not None:
            ax.plot(sim, s["depth"], label="simulated")
        ax.plot(trim, d, "o", ms=3, label="trims at depth")
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("depth [m]")
    axes[0].invert_yaxis()
    axes[2].legend()
    plotting.save_figure(fig, out / "pycnocline.png")


def write_report(results: dict[str, Any], out: Path) -> None:
    r = results
    lines = [
        "# A dive through a pycnocline",
        "",
        f"{r['vehicle']} with a compressible hull (kappa = {COMPRESSIBILITY:g} 1/Pa, a_T = {THERMAL_EXPANSION:g} 1/K), "
        f"trimmed for {GLIDE_DEG:g} deg at {SPEED:g} m/s at the surface (ballast {r['ballast_setting_kg'] * 1e3:.1f} g "
        f"at the reference density), dives with its controls held through density "
        f"{r['profile']['density_kg_m3'][0]:g} -> {r['profile']['density_kg_m3'][1]:g} kg/m^3 at "
        f"{r['profile']['pycnocline_depth_m']:g} m.",
        "",
        "| depth [m] | density [kg/m^3] | net buoyancy [g] | trim speed [m/s] | simulated [m/s] | deviation "
        "| settled |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, dev in enumerate(r["speed_deviation"]):
        lines.append(
            f"| {r['depth_m'][i]:.1f} | {r['density_kg_m3'][i]:.3f} | {r['trim_net_buoyancy_kg'][i] * 1e3:.1f} | "
            f"{r['trim_speed_m_s'][i]:.4f} | {r['simulated_speed_at_depths_m_s'][i]:.4f} | {dev * 100:+.2f} % | "
            f"{'yes' if r['settled'][i] else 'no'} |"
        )
    lines += [
        "",
        f"Largest settled deviation {r['max_settled_speed_deviation'] * 100:.3f} % (tolerance {TOLERANCE * 100:g} %); "
        f"inside the pycnocline and its transient {r['max_speed_deviation_in_pycnocline'] * 100:.2f} %.",
    ]
    io.write_report(out / "report.md", lines)


def main(out_dir: str | Path = "results/pycnocline", quick: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = run_study(quick)
    plot(results, out)
    public = {k: v for k, v in results.items() if not k.startswith("_")}
    (out / "results.json").write_text(io.dumps({**public, "provenance": io.provenance()}) + "\n")
    write_report(public, out)
    print(f"wrote {out / 'report.md'}, {out / 'results.json'} and pycnocline.png", file=sys.stderr)
    return public


if __name__ == "__main__":  # pragma: no cover
    from studies import study_arguments

    out, quick = study_arguments("results/pycnocline")
    main(out, quick=quick)
