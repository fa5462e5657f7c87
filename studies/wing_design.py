"""Wing design of the UTP glider over a whole mission (issue 10).

Planform (span, root chord, taper, wing x) that maximises the mission-mean horizontal speed per
unit buoyancy-engine energy (the registry's ``range_per_energy``: glide ratio / (|m0| g), equal
to horizontal speed per unit mean pumping power) over dives and climbs at +-25 and +-35 deg at
0.3 m/s, subject to stable modes (max Re(eig) <= -0.01 1/s at every point), a turn radius of at
most 25 m in a -25 deg spiral at a 30 deg roll-mass angle, and a wing tip-chord Reynolds number
of at least 2e4. Then the Pareto front of that objective against the turn radius, with the
rectangular and tapered presets placed on the same axes.

``main(out_dir, quick)`` writes ``report.md``, ``results.json`` and ``wing_design_front.png``;
every number in the report is read from ``results.json``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi import io, plotting
from glider_casadi.design import optimize_design, pareto
from glider_casadi.design.metrics import evaluate_metrics, resolve_metrics
from glider_casadi.design.optimum import PointMetrics
from glider_casadi.dynamics import GliderModel, build_model
from glider_casadi.errors import GliderError
from glider_casadi.io import dumps as strict_json
from glider_casadi.io import provenance
from glider_casadi.trim import solve_steady_glide, solve_steady_spiral
from glider_casadi.vehicles import load_vehicle

SPEED = 0.3  # [m/s] the paper's operating speed
ANGLES_DEG = (-25.0, 25.0, -35.0, 35.0)
ROLL_DEG = 30.0
DESIGN = {"wing.span": (0.6, 1.4), "wing.root_chord": (0.06, 0.2), "wing.taper": (0.3, 1.0), "wing.x": (-0.1, 0.1)}
SIGMA = 0.01  # [1/s] required decay rate of every mode
TURN_RADIUS_MAX = 25.0  # [m]
TIP_REYNOLDS_MIN = 2e4
OBJECTIVE = ("max", "range_per_energy")
SPIRAL_INDEX = len(ANGLES_DEG)  # the spiral is the mission's last point


def spiral_turn_radius(points: Sequence[PointMetrics]) -> Any:
    """Turn radius [m] of the mission's spiral (the front's second objective)."""
    return points[SPIRAL_INDEX]["turn_radius_magnitude"]


FRONT = ("min", spiral_turn_radius)


def mission() -> list[dict]:
    """Glides at the four angles (net buoyancy and sliding mass free), the spiral (weight 0)."""
    points = [
        {"kind": "glide", "name": f"glide {a:+.0f} deg", "flight_path_angle": math.radians(a), "speed": SPEED}
        for a in ANGLES_DEG
    ]
    points.append(
        {
            "kind": "spiral",
            "name": f"spiral -25 deg, roll {ROLL_DEG:.0f} deg",
            "weight": 0.0,
            "flight_path_angle": math.radians(-25.0),
            "speed": SPEED,
            "roll_mass_angle": math.radians(ROLL_DEG),
        }
    )
    return points


def constraints(spiral_index: int, quick: bool = False) -> list[tuple]:
    """Stable modes at every point (quick: at the glides only, the smoke run's cheap problem: the
    spiral's stability constraint is most of the full study's time), the spiral's turn radius and
    the tip-chord Reynolds number."""
    stability = (
        [("max_real_eigenvalue", None, -SIGMA, i) for i in range(spiral_index)]
        if quick
        else [("max_real_eigenvalue", None, -SIGMA)]
    )
    return [
        *stability,
        ("turn_radius_magnitude", None, TURN_RADIUS_MAX, spiral_index),
        ("wing.tip_chord_reynolds", TIP_REYNOLDS_MIN, None),
    ]


def preset_point(name: str, model: GliderModel) -> dict[str, Any]:
    """Objective and turn radius of a preset's planform on the same mission, by ordinary trims
    and the registry's metric."""
    p = model.p.copy()
    preset = model.parameters_of(load_vehicle(name))
    for key in DESIGN:
        p[model.param_index(key)] = preset[model.param_index(key)]
    trims = [solve_steady_glide(model, flight_path_angle=math.radians(a), speed=SPEED, p=p) for a in ANGLES_DEG]
    values, _ = evaluate_metrics(model, trims, resolve_metrics(model, "glide", ("range_per_energy",)))
    try:
        spiral = solve_steady_spiral(
            model, flight_path_angle=math.radians(-25.0), speed=SPEED, roll_mass_angle=math.radians(ROLL_DEG), p=p
        )
        radius = abs(spiral.turn_radius)
    except GliderError as exc:
        radius = None
        print(f"{name}: spiral failed: {exc}", file=sys.stderr)
    return {
        "planform": {k: float(p[model.param_index(k)]) for k in DESIGN},
        "range_per_energy": float(np.mean(values)),
        "turn_radius_m": radius,
    }


def run_study(quick: bool = False) -> dict[str, Any]:
    model = build_model(load_vehicle("utp-rectangular"))
    points = mission()
    cons = constraints(SPIRAL_INDEX, quick)
    t0 = time.perf_counter()
    optimum = optimize_design(model, design=DESIGN, mission=points, objective=OBJECTIVE, constraints=cons)
    print(f"optimum in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    front = pareto(
        model,
        design=DESIGN,
        mission=points,
        objectives=(OBJECTIVE, FRONT),
        n=4 if quick else 9,
        constraints=[c for c in cons if c[0] != "turn_radius_magnitude"],
    )
    result = json.loads(optimum.to_json())
    return {
        "setup": {
            "speed_m_s": SPEED,
            "angles_deg": ANGLES_DEG,
            "roll_mass_angle_deg": ROLL_DEG,
            "design": DESIGN,
            "sigma_1_s": SIGMA,
            "stability_at": "the glides (quick run)" if quick else "every point",
            "turn_radius_max_m": TURN_RADIUS_MAX,
            "tip_reynolds_min": TIP_REYNOLDS_MIN,
            "objective": optimum.objective,
            "energy_model": "pumping |m0|/rho against rho g z at the bottom of "
            "each dive of depth z, 100 % efficient, no hotel load (range_per_energy = glide ratio / (|m0| g))",
            "quick": quick,
        },
        "optimum": result,
        "front": {
            "range_per_energy": front.objective_a.values.tolist(),
            "turn_radius_m": front.objective_b.values.tolist(),
            **{k: front[k].values.tolist() for k in DESIGN},
            "status": front.status.values.tolist(),
        },
        "presets": {name: preset_point(name, model) for name in ("utp-rectangular", "utp-tapered")},
    }


def plot_front(results: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    front = results["front"]
    ax.plot(front["turn_radius_m"], front["range_per_energy"], "o-", label="Pareto front (optimised planforms)")
    for name, point in results["presets"].items():
        if point["turn_radius_m"] is not None:
            ax.plot(point["turn_radius_m"], point["range_per_energy"], "s", label=name)
    ax.set_xlabel("turn radius at 30 deg roll-mass angle [m]")
    ax.set_ylabel("range per energy [m/J]")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    plotting.save_figure(fig, path)


def write_report(results: dict[str, Any], out_dir: Path) -> None:
    opt, setup = results["optimum"], results["setup"]
    lines = [
        "# Wing design of the UTP glider over a mission",
        "",
        f"Objective: {opt['objective']} ({setup['energy_model']}), over glides at "
        f"{', '.join(f'{a:+.0f}' for a in setup['angles_deg'])} deg and {setup['speed_m_s']} m/s.",
        f"Constraints: every mode decays at least at {setup['sigma_1_s']} 1/s (at {setup['stability_at']}); "
        f"turn radius <= "
        f"{setup['turn_radius_max_m']} m in a -25 deg spiral at {setup['roll_mass_angle_deg']} deg roll-mass "
        f"angle; wing tip-chord Reynolds number >= {setup['tip_reynolds_min']:.0f}; actuator and angle-of-attack "
        "limits.",
        "",
        "## Optimum",
        "",
        f"Objective {opt['objective_value']:.6g} m/J (starting design {opt['baseline_value']:.6g} m/J); "
        f"IPOPT {opt['status']}, {opt['iterations']} iterations, {opt['solve_time_s']:.1f} s.",
        "",
        "| parameter | optimum | bounds | active |",
        "|---|---|---|---|",
    ]
    for name, value in opt["design"].items():
        lo, hi = setup["design"][name]
        lines.append(f"| {name} | {value:.4g} | [{lo}, {hi}] | {opt['active'].get(name, '')} |")
    lines += [
        "",
        "Active constraints: "
        + (", ".join(f"{k} ({v})" for k, v in opt["active"].items() if k not in opt["design"]) or "none"),
        "",
        "| mission point | metrics (re-verified) |",
        "|---|---|",
    ]
    for name, metrics in zip(opt["mission"], opt["metrics"], strict=True):
        lines.append(f"| {name} | " + ", ".join(f"{k} {v:.4g}" for k, v in metrics.items()) + " |")
    top = sorted(opt["sensitivities"].items(), key=lambda kv: -abs(kv[1]))[:6]
    lines += [
        "",
        "Largest sensitivities of the optimum (d objective / d parameter, SI): "
        + ", ".join(f"{k} {v:.3g}" for k, v in top),
        "",
        "## Pareto front: range per energy against turn radius",
        "",
        "![front](wing_design_front.png)",
        "",
        "| turn radius [m] | range per energy [m/J] | span | root chord | taper |",
        "|---|---|---|---|---|",
    ]
    f = results["front"]
    for k, radius in enumerate(f["turn_radius_m"]):
        lines.append(
            f"| {radius:.4g} | {f['range_per_energy'][k]:.4g} | {f['wing.span'][k]:.3g} | "
            f"{f['wing.root_chord'][k]:.3g} | {f['wing.taper'][k]:.3g} |"
        )
    lines += ["", "## The presets on the same axes", ""]
    for name, point in results["presets"].items():
        radius = "no spiral" if point["turn_radius_m"] is None else f"{point['turn_radius_m']:.4g} m"
        lines.append(
            f"- {name}: range per energy {point['range_per_energy']:.4g} m/J, turn radius {radius} "
            f"(planform {', '.join(f'{k} {v:.3g}' for k, v in point['planform'].items())})."
        )
    lines += [
        "",
        "With the thin-airfoil section model (laminar strip friction, no Reynolds-dependent lift slope) "
        "smaller chords always have less drag, so the chord runs to the Reynolds-number constraint; "
        'with `section_model = "polar"` the low-Reynolds penalty enters the optimum itself.',
    ]
    io.write_report(out_dir / "report.md", lines)


def main(out_dir: str | Path = "results/wing_design", quick: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = run_study(quick)
    (out / "results.json").write_text(strict_json({**results, "provenance": provenance()}))
    plot_front(results, out / "wing_design_front.png")
    write_report(results, out)
    print(f"wrote {out / 'report.md'}, {out / 'results.json'} and wing_design_front.png", file=sys.stderr)
    return results


if __name__ == "__main__":  # pragma: no cover
    from studies import study_arguments

    out, quick = study_arguments("results/wing_design")
    main(out, quick=quick)
