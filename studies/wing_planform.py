"""Rectangular vs tapered and everything between: a taper-ratio sweep of the seed glider's wing.

Two fair comparisons (theory §4(c)): at the paper's fixed span and root chord (the area
shrinks with taper, as in the seed paper) and at fixed span and fixed area (the root chord
grows as the taper falls). For each taper: best L/D and minimum glide angle, the speed reached
at a -25 deg glide with the operating point's net buoyancy, the net buoyancy needed for
0.3 m/s at -25 deg, and the straight-line margin G_H. Finally the optimiser picks the best
taper at fixed area for the fastest -25 deg glide.

Run ``main(out_dir, quick)``; writes ``wing_planform.png``, ``wing_planform.json`` and
``wing_planform.md``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi import plotting
from glider_casadi.design.optimize import optimize_glide_design
from glider_casadi.design.sweep import failure_messages, sweep
from glider_casadi.dynamics import build_model
from glider_casadi.errors import ModelError
from glider_casadi.geometry import planform_area
from glider_casadi.io import provenance
from glider_casadi.trim import best_glide, solve_steady_glide
from glider_casadi.vehicles import load_vehicle

GAMMA = math.radians(-25.0)  # as the paper study's operating point
SPEED = 0.3  # paper's speed [m/s]
OPT_BOUNDS = (("wing.taper", (0.3, 1.0)), ("wing.root_chord", (0.05, 0.25)))  # optimiser's design box


GLIDE = {"kind": "glide", "flight_path_angle": GAMMA, "speed": SPEED}
METRICS = ("net_buoyancy", "G_H", "G_V", "wing.area", "max_real_eigenvalue")


def _fixed_area_glide(area: float):
    """A sweep solver that sets the root chord from the taper so the wing keeps ``area`` [m^2]."""

    def solve(model, *, p, **kwargs):
        p = p.copy()
        span = p[model.param_index("wing.span")]
        p[model.param_index("wing.root_chord")] = 2 * area / (span * (1 + p[model.param_index("wing.taper")]))
        return solve_steady_glide(model, p=p, **kwargs)

    return solve


def taper_sweep(quick: bool = False) -> dict[str, Any]:
    """Sweep the taper ratio of utp-tapered's wing at fixed root chord and at fixed area."""
    vehicle = load_vehicle("utp-tapered")
    model = build_model(vehicle)
    tapers = np.linspace(0.3, 1.0, 4 if quick else 15)
    wing = vehicle.wing
    if wing is None:
        raise ModelError(f"vehicle '{vehicle.name}' has no wing")
    span = wing.span
    area_fixed = float(planform_area(span, wing.root_chord, 1.0))  # the rectangular wing's area
    out: dict[str, Any] = {"tapers": tapers.tolist(), "fixed_area_m2": area_fixed, "cases": {}}
    for label, solve in (("fixed span and root chord", None), ("fixed span and area", _fixed_area_glide(area_fixed))):
        ds = sweep(model, {"wing.taper": tapers}, operating_point=GLIDE, metrics=METRICS, solve=solve, progress=False)
        ok = ds["failure"].values == 0
        rows = {
            "taper": tapers[ok].tolist(),
            "area_m2": ds["wing.area"].values[ok].tolist(),
            "root_chord_m": (2 * ds["wing.area"].values[ok] / (span * (1 + tapers[ok]))).tolist(),
            "net_buoyancy_for_0.3_m_s_kg": ds["net_buoyancy"].values[ok].tolist(),
            "G_H": ds["G_H"].values[ok].tolist(),
            "G_V": ds["G_V"].values[ok].tolist(),
            "max_real_eigenvalue_1_s": ds["max_real_eigenvalue"].values[ok].tolist(),
            "max_lift_to_drag": [],
            "min_glide_angle_deg": [],
            "failures": [f"taper {t:.3f}: {f}" for t, f in zip(tapers[~ok], failure_messages(ds)[~ok], strict=True)],
        }
        for taper, chord in zip(rows["taper"], rows["root_chord_m"], strict=True):
            p = model.p.copy()
            p[model.param_index("wing.taper")], p[model.param_index("wing.root_chord")] = taper, chord
            _, gamma_min, ld_max = best_glide(model, {"elevator": 0.0}, p, SPEED)
            rows["max_lift_to_drag"].append(ld_max)
            rows["min_glide_angle_deg"].append(math.degrees(gamma_min))
        out["cases"][label] = rows
    best = optimize_glide_design(
        model,
        design=dict(OPT_BOUNDS),
        flight_path_angle=GAMMA,
        objective="net_buoyancy",
        speed=SPEED,
        wing_area=area_fixed,
    )
    out["optimum_fixed_area"] = {
        "parameters": best.parameters,
        "net_buoyancy_kg": best.objective_value,
        "baseline_net_buoyancy_kg": best.baseline.control("net_buoyancy"),
        "status": best.status,
    }
    return out


def main(out_dir: str | Path = "results/wing_planform", quick: bool = False) -> dict[str, Any]:
    """Run the taper sweep and write the figure, JSON and a short markdown summary."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    print("wing planform sweep ...", file=sys.stderr, flush=True)
    results = taper_sweep(quick)
    cases = results["cases"].items()
    plotting.plot_panels(
        out_dir / "wing_planform.png",
        [
            (
                {label: (rows["taper"], rows["max_lift_to_drag"]) for label, rows in cases},
                "best lift-to-drag ratio [-]",
                "L/D max",
            ),
            (
                {label: (rows["taper"], 1000 * np.array(rows["net_buoyancy_for_0.3_m_s_kg"])) for label, rows in cases},
                "net buoyancy [g]",
                f"net buoyancy for {SPEED} m/s at {math.degrees(GAMMA):.0f} deg",
            ),
            ({label: (rows["taper"], rows["G_H"]) for label, rows in cases}, "G_H [-]", "straight-line margin G_H"),
        ],
        "taper ratio (tip/root chord; 1 = rectangular) [-]",
    )
    (out_dir / "wing_planform.json").write_text(json.dumps({**results, "provenance": provenance()}, indent=2))
    lines = [
        "# Wing planform: rectangular to tapered",
        "",
        f"Taper sweep of the utp glider's wing (span 0.98 m). Operating point: {math.degrees(GAMMA):.0f} deg "
        f"glide at {SPEED} m/s. Fixed-area case: {results['fixed_area_m2']:.4f} m^2 (the rectangular wing).",
        "",
    ]
    for label, rows in results["cases"].items():
        lines += [
            f"## {label}",
            "",
            "| taper | root chord [m] | area [m^2] | L/D max | min glide angle [deg] | "
            "net buoyancy for 0.3 m/s [kg] | G_H | G_V |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for k in range(len(rows["taper"])):
            lines.append(
                f"| {rows['taper'][k]:.3f} | {rows['root_chord_m'][k]:.4f} | {rows['area_m2'][k]:.4f} | "
                f"{rows['max_lift_to_drag'][k]:.3f} | {rows['min_glide_angle_deg'][k]:.2f} | "
                f"{rows['net_buoyancy_for_0.3_m_s_kg'][k]:.4f} | {rows['G_H'][k]:.3f} | {rows['G_V'][k]:.3f} |"
            )
        lines += [""] + [f"- failed: {f}" for f in rows["failures"]] + [""]
    opt = results["optimum_fixed_area"]
    rect = results["cases"]["fixed span and area"]
    rect_value = rect["net_buoyancy_for_0.3_m_s_kg"][-1] if rect["taper"] and rect["taper"][-1] == 1.0 else float("nan")
    at_bound = [n for n, v in opt["parameters"].items() if any(abs(v - b) < 1e-6 for b in dict(OPT_BOUNDS)[n])]
    lines += [
        "## Optimum at fixed area",
        "",
        f"Least net buoyancy for {SPEED} m/s at {math.degrees(GAMMA):.0f} deg with the area held at "
        f"{results['fixed_area_m2']:.4f} m^2 (IPOPT, trim as constraints): taper "
        f"{opt['parameters']['wing.taper']:.3f}, root chord {opt['parameters']['wing.root_chord']:.4f} m, "
        f"net buoyancy {opt['net_buoyancy_kg']:.5f} kg, against {rect_value:.5f} kg for the rectangular wing "
        f"of the same area."
        + (f" The optimum lies on the bound of {', '.join(at_bound)}." if at_bound else "")
        + " At fixed gross area a lower taper also puts more of the area inside the hull (0.28 m of the span), "
        "where it carries lift over the body without profile drag; part of its advantage is that effect.",
        "",
    ]
    (out_dir / "wing_planform.md").write_text("\n".join(lines) + "\n")
    return results


if __name__ == "__main__":  # pragma: no cover
    from studies import study_arguments

    out, quick = study_arguments("results/wing_planform")
    main(out, quick=quick)
