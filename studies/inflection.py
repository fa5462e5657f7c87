"""Dive-to-climb inflection of the seed glider as an optimal control problem.

From the -25 deg glide to the +25 deg climb at 0.3 m/s (utp-tapered), by direct collocation
(:func:`glider_casadi.optimal_manoeuvre`): the fastest inflection, and the one with the least
pump work in twice that time. The buoyancy engine and the sliding mass are rate-limited (assumed
rates, below: the paper gives none); every result is re-simulated with ``simulate``.

Run ``main(out_dir, quick)``; writes ``results.json``, ``report.md`` and three figures.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi import io, plotting
from glider_casadi.dynamics import build_model
from glider_casadi.interfaces.manoeuvre import ManoeuvreResult, optimal_manoeuvre
from glider_casadi.trim import solve_steady_glide
from glider_casadi.vehicles import load_vehicle

VEHICLE = "utp-tapered"
ANGLES_DEG = (-25.0, 25.0)
SPEED = 0.3  # [m/s], the paper's
# assumed actuator rates: the whole ballast range in 60 s, the whole sliding-mass range in 30 s
FULL_RANGE_TIME_S = {"net_buoyancy": 60.0, "movable_mass_x": 30.0}
START_DEPTH = 50.0  # [m], for the pump work


def run_study(quick: bool = False) -> dict[str, Any]:
    model = build_model(load_vehicle(VEHICLE))
    dive, climb = (solve_steady_glide(model, flight_path_angle=math.radians(a), speed=SPEED) for a in ANGLES_DEG)
    limits = model.input_limits()
    rates = {name: (limits[name][1] - limits[name][0]) / t for name, t in FULL_RANGE_TIME_S.items()}
    N = 20 if quick else 60
    fastest = optimal_manoeuvre(model, dive, climb, objective="time", N=N, rate_limits=rates, start_depth=START_DEPTH)
    thrifty = optimal_manoeuvre(
        model,
        dive,
        climb,
        objective="energy",
        N=N,
        rate_limits=rates,
        duration=2 * fastest.duration,
        start_depth=START_DEPTH,
    )
    return {
        "setup": {
            "vehicle": VEHICLE,
            "angles_deg": ANGLES_DEG,
            "speed_m_s": SPEED,
            "N": N,
            "rate_limits": rates,
            "full_range_time_s": FULL_RANGE_TIME_S,
            "start_depth_m": START_DEPTH,
            "start": dive.to_json(),
            "end": climb.to_json(),
        },
        "time": _summary(model, fastest),
        "energy": _summary(model, thrifty),
        "_results": {"time": fastest, "energy": thrifty},
        "_model": model,
    }


def _summary(model, r: ManoeuvreResult) -> dict[str, Any]:
    y = np.array(model.outputs.map(len(r.simulation.t))(r.simulation.x.T, r.simulation.u.T, r.p)).T
    alpha = y[:, model.output_names.index("angle_of_attack")]
    depth = r.simulation.depth
    return {
        "duration_s": r.duration,
        "pump_energy_J": r.pump_energy_J,
        "objective_value": r.objective_value,
        "status": r.status,
        "iterations": r.iterations,
        "solve_time_s": r.solve_time_s,
        "max_deviation_scaled": r.max_deviation,
        "end_deviation_scaled": r.end_deviation,
        "depth_range_m": [float(depth.min()), float(depth.max())],
        "max_abs_alpha_deg": float(np.degrees(np.abs(alpha).max())),
        "inputs": {name: r.input(name).tolist() for name in FULL_RANGE_TIME_S},
        "t_s": r.t.tolist(),
    }


def plot(results: dict[str, Any], model, out: Path) -> None:
    plt = plotting.plt
    runs = results["_results"]
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
    for label, r in runs.items():
        for ax, name, unit, factor in ((axes[0], "net_buoyancy", "g", 1e3), (axes[1], "movable_mass_x", "mm", 1e3)):
            ax.step(r.t[:-1], r.input(name) * factor, where="post", label=f"{label}-optimal")
            ax.set_ylabel(f"{name} [{unit}]")
    axes[1].set_xlabel("time [s]")
    axes[0].legend()
    for ax in axes:
        ax.grid(True, alpha=0.3)
    plotting.save_figure(fig, out / "inflection_inputs.png")
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True)
    for label, r in runs.items():
        y = np.array(model.outputs.map(len(r.simulation.t))(r.simulation.x.T, r.simulation.u.T, r.p)).T
        yc = np.array(model.outputs.map(len(r.t))(r.x.T, np.zeros((len(model.input_names), len(r.t))), r.p)).T
        for ax, name, unit, factor in (
            (axes[0], "flight_path_angle", "deg", 180 / math.pi),
            (axes[1], "angle_of_attack", "deg", 180 / math.pi),
            (axes[2], "speed", "m/s", 1.0),
        ):
            k = model.output_names.index(name)
            (line,) = ax.plot(r.simulation.t, y[:, k] * factor, label=f"{label}-optimal, simulated")
            ax.plot(r.t, yc[:, k] * factor, "o", ms=3, color=line.get_color(), label=f"{label}-optimal, collocation")
            ax.set_ylabel(f"{name} [{unit}]")
    axes[2].set_xlabel("time [s]")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    plotting.save_figure(fig, out / "inflection_states.png")
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for label, r in runs.items():
        ax.plot(r.simulation.state("N"), -r.simulation.depth, label=f"{label}-optimal")
    ax.set_xlabel("north [m]")
    ax.set_ylabel("height above start [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend()
    plotting.save_figure(fig, out / "inflection_path.png")


def write_report(results: dict[str, Any], out: Path) -> None:
    s, fast, thrift = results["setup"], results["time"], results["energy"]
    rates = ", ".join(
        f"{k} {v:.4g} SI/s (full range in {s['full_range_time_s'][k]:.0f} s)" for k, v in s["rate_limits"].items()
    )
    lines = [
        f"# Dive-to-climb inflection of {s['vehicle']}",
        "",
        f"From the {s['angles_deg'][0]:+.0f} deg glide to the {s['angles_deg'][1]:+.0f} deg climb at "
        f"{s['speed_m_s']} m/s: Radau collocation (degree 3, N = {s['N']} intervals of held inputs) of the "
        "implicit 6-DOF model, IPOPT; actuator ranges, |alpha| <= max_angle_of_attack and assumed rate "
        f"limits: {rates}. Pump work g (D0 + D) dm with the start at {s['start_depth_m']:.0f} m.",
        "",
        "| objective | duration [s] | pump work [J] | max abs(alpha) [deg] | depth range [m] | re-simulation "
        "deviation (scaled) | IPOPT |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, r in (("minimum time", fast), ("minimum pump work, twice the time", thrift)):
        lines.append(
            f"| {label} | {r['duration_s']:.2f} | {r['pump_energy_J']:.2f} | {r['max_abs_alpha_deg']:.2f} | "
            f"{r['depth_range_m'][0]:.2f} .. {r['depth_range_m'][1]:.2f} | {r['max_deviation_scaled']:.2g} | "
            f"{r['status']}, {r['iterations']} it, {r['solve_time_s']:.1f} s |"
        )
    lines += [
        "",
        "![inputs](inflection_inputs.png)",
        "",
        "![states](inflection_states.png)",
        "",
        "![path](inflection_path.png)",
        "",
        "Both optima are local (IPOPT on a non-convex problem). The pump work only counts pumping to the "
        "lighter side (against the sea pressure); the sliding mass's work is not modelled.",
    ]
    io.write_report(out / "report.md", lines)


def main(out_dir: str | Path = "results/inflection", quick: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = run_study(quick)
    plot(results, results["_model"], out)
    public = {k: v for k, v in results.items() if not k.startswith("_")}
    (out / "results.json").write_text(io.dumps({**public, "provenance": io.provenance()}) + "\n")
    write_report(public, out)
    print(f"wrote {out / 'report.md'}, {out / 'results.json'} and 3 figures", file=sys.stderr)
    return public


if __name__ == "__main__":  # pragma: no cover
    from studies import study_arguments

    out, quick = study_arguments("results/inflection")
    main(out, quick=quick)
