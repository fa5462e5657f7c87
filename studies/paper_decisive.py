"""The paper's claims made decisive: two comparisons side by side and three-way verdicts.

* Comparisons: the paper's (same span and root chord, so the tapered wing has less area) and a
  fair one (same span and area: the tapered wing's root chord grows until its area equals the
  rectangular wing's). In both, the tapered glider flies with the rectangular glider's controls
  at the operating point, as in the paper.
* The spiral claim is evaluated as the paper states it, "for a constant glide angle": both
  gliders at the operating flight-path angle, the same roll-mass angle, elevator and ballast,
  with the sliding mass free to hold the flight-path angle.
* Verdicts: "holds" or "does not hold" when every member of the model-uncertainty band agrees
  (section model thin-airfoil vs NeuralFoil polar, section lift slope x0.7/x1.3, fin size
  x0.7/x1.3, hull friction laminar vs turbulent, downwash DATCOM vs far wake, hull viscous lift
  off vs Prestero's c = 1.2, downwash lag on vs off); "unresolved"
  when any member flips it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from glider_casadi.dynamics import GliderModel, build_model
from glider_casadi.errors import GliderError
from glider_casadi.geometry import planform_area
from glider_casadi.trim import solve_steady_spiral
from glider_casadi.vehicle import Vehicle
from studies.paper_claims import (
    GLIDERS,
    MATERIAL,
    OPERATING_GAMMA,
    SPIRAL_ROLL,
    claim_verdicts,
    pair_metrics,
    percent_difference,
    wing_of,
)

COMPARISONS = {"paper": "same span and root chord (the paper's)", "fair": "same span and area"}
SURFACES = ("wing", "horizontal_tail", "vertical_tail")
CLAIMS = (
    "surge_velocity_tapered_pct",
    "heave_velocity_tapered_pct",
    "pitch_angle_tapered_pct",
    "pitch_moment_rectangular_higher",
    "spiral_radius_rectangular_smaller",
    "range_tapered_pct",
    "sink_rate_tapered_pct",
)


def _surfaces(vehicle: Vehicle, **changes) -> Vehicle:
    """``vehicle`` with the same field changes on every lifting surface it has."""
    return dataclasses.replace(
        vehicle,
        **{s: dataclasses.replace(getattr(vehicle, s), **changes) for s in SURFACES if getattr(vehicle, s) is not None},
    )


def _scaled(vehicle: Vehicle, surface: str, field: str, factor: float) -> Vehicle:
    surf = getattr(vehicle, surface)
    return dataclasses.replace(
        vehicle, **{surface: dataclasses.replace(surf, **{field: getattr(surf, field) * factor})}
    )


def uncertainty_band(quick: bool) -> dict[str, Any]:
    """Members of the model-uncertainty band: label -> function of a vehicle giving the variant."""
    band = {
        "NeuralFoil polar sections": lambda v: _surfaces(v, section_model="polar"),
        "fin size x0.7": lambda v: _scaled(v, "vertical_tail", "span", 0.7),
        "far-wake downwash": lambda v: dataclasses.replace(
            v, downwash="far-wake" if v.downwash != "far-wake" else "datcom"
        ),
    }
    if not quick:
        band.update(
            {
                "section lift slope x0.7": lambda v: _surfaces(
                    v, section_lift_slope_factor=0.7 * v.wing.section_lift_slope_factor
                ),
                "section lift slope x1.3": lambda v: _surfaces(
                    v, section_lift_slope_factor=min(1.2, 1.3 * v.wing.section_lift_slope_factor)
                ),
                "fin size x1.3": lambda v: _scaled(v, "vertical_tail", "span", 1.3),
                "hull friction laminar": lambda v: dataclasses.replace(
                    v,
                    hull=dataclasses.replace(
                        v.hull, skin_friction="laminar" if v.hull.skin_friction != "laminar" else "turbulent"
                    ),
                ),
                "hull viscous lift (Prestero c = 1.2)": lambda v: dataclasses.replace(
                    v, hull=dataclasses.replace(v.hull, viscous_lift_coefficient=1.2)
                ),
                "no downwash lag": lambda v: dataclasses.replace(v, downwash_lag=not v.downwash_lag),
            }
        )
    return band


def comparison_vehicles(vehicles: dict[str, Vehicle], comparison: str) -> dict[str, Vehicle]:
    """The pair of a comparison: the paper's presets, or the tapered wing at the rectangular area."""
    if comparison == "paper":
        return dict(vehicles)
    rect, tapered = wing_of(vehicles["rectangular"]), wing_of(vehicles["tapered"])
    area = float(planform_area(rect.span, rect.root_chord, rect.taper))
    chord = 2 * area / (tapered.span * (1 + tapered.taper))
    return {
        "rectangular": vehicles["rectangular"],
        "tapered": dataclasses.replace(vehicles["tapered"], wing=dataclasses.replace(tapered, root_chord=chord)),
    }


def spiral_at_constant_gamma(models: dict[str, GliderModel], net_buoyancy: float) -> dict[str, float]:
    """Turn radius [m] of each glider at the operating flight-path angle, the assumed roll-mass
    angle, the same ballast and a neutral elevator (sliding mass free)."""
    return {
        k: solve_steady_spiral(
            models[k],
            flight_path_angle=OPERATING_GAMMA,
            roll_mass_angle=SPIRAL_ROLL,
            net_buoyancy=net_buoyancy,
            elevator=0.0,
        ).turn_radius
        for k in GLIDERS
    }


def evaluate_pair(vehicles: dict[str, Vehicle]) -> dict[str, Any]:
    """Claim values and verdicts of one pair of vehicles (models built here)."""
    models = {k: build_model(v) for k, v in vehicles.items()}
    metrics = pair_metrics(models, {k: m.p for k, m in models.items()})
    values = metrics.claim_values()
    verdicts = claim_verdicts(values)
    radii = spiral_at_constant_gamma(models, metrics.own["rectangular"].control("net_buoyancy"))
    smaller = radii["rectangular"] < radii["tapered"] * (1 - MATERIAL)
    verdicts["spiral_radius_rectangular_smaller"] = (
        "holds" if smaller else "does not hold",
        f"at a constant flight-path angle and equal roll-mass angle: R = {radii['rectangular']:.2f} m (rect) vs "
        f"{radii['tapered']:.2f} m (tapered), rectangular "
        f"{percent_difference(radii['rectangular'], radii['tapered']):+.1f} %",
    )
    values["spiral_radius_constant_gamma_rectangular_m"] = radii["rectangular"]
    values["spiral_radius_constant_gamma_tapered_m"] = radii["tapered"]
    wings = {k: wing_of(v) for k, v in vehicles.items()}
    areas = {k: float(planform_area(w.span, w.root_chord, w.taper)) for k, w in wings.items()}
    return {
        "values": {k: float(v) for k, v in values.items()},
        "verdicts": {k: verdicts[k] for k in CLAIMS},
        "wing": {
            k: {
                "area_m2": areas[k],
                "aspect_ratio": wings[k].span ** 2 / areas[k],
                "root_chord_m": wings[k].root_chord,
                "taper": wings[k].taper,
            }
            for k in GLIDERS
        },
    }


def decisive_claims(vehicles: dict[str, Vehicle], quick: bool = False) -> dict[str, Any]:
    """Both comparisons under the baseline model and every member of the uncertainty band, and
    the three-way verdict of every claim in each comparison."""
    band = uncertainty_band(quick)
    out: dict[str, Any] = {"comparisons": COMPARISONS, "band": list(band), "results": {}, "verdicts": {}}
    for comparison in COMPARISONS:
        pair = comparison_vehicles(vehicles, comparison)
        runs = {"baseline (thin-airfoil)": evaluate_pair(pair)}
        for label, variant in band.items():
            try:
                runs[label] = evaluate_pair({k: variant(v) for k, v in pair.items()})
            except GliderError as exc:
                runs[label] = {"error": f"{type(exc).__name__}: {exc}"}
        out["results"][comparison] = runs
        base = runs["baseline (thin-airfoil)"]["verdicts"]
        three_way = {}
        for claim in CLAIMS:
            flips = [
                label for label, run in runs.items() if "error" in run or run["verdicts"][claim][0] != base[claim][0]
            ]
            three_way[claim] = {
                "verdict": "unresolved" if flips else base[claim][0],
                "baseline": base[claim][0],
                "reason": base[claim][1],
                "flips_with": flips,
            }
        out["verdicts"][comparison] = three_way
    return out
