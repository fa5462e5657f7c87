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
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi import plotting
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import GliderError
from glider_casadi.geometry import mean_aerodynamic_chord, planform_area
from glider_casadi.hydro import profile_drag, section_lift_slope
from glider_casadi.parameters import structure_key
from glider_casadi.sections import section_polar
from glider_casadi.trim import solve_steady_spiral
from glider_casadi.vehicle import Vehicle, section_thickness
from studies.paper_claims import (
    GLIDERS,
    MATERIAL,
    OPERATING_GAMMA,
    OPERATING_SPEED,
    SPIRAL_ROLL,
    GliderMetrics,
    PairMetrics,
    claim_verdicts,
    glider_metrics,
    percent_difference,
    study_model,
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


def constant_gamma_radius(model: GliderModel, p: np.ndarray, net_buoyancy: float) -> float:
    """Turn radius [m] of a glider at the operating flight-path angle, the assumed roll-mass
    angle, the ballast ``net_buoyancy`` and a neutral elevator (sliding mass free)."""
    return solve_steady_spiral(
        model,
        flight_path_angle=OPERATING_GAMMA,
        roll_mass_angle=SPIRAL_ROLL,
        net_buoyancy=net_buoyancy,
        elevator=0.0,
        p=p,
    ).turn_radius


class PairEvaluator:
    """Claim values and verdicts of pairs of vehicles, each glider's trims solved once: the
    rectangular glider of a band member is one vehicle in both comparisons (only the tapered
    wing differs), so its metrics and radius are reused, found by model structure, parameter
    vector and reference controls; ``known`` seeds them (the study's metrics of the presets).
    Models come from :func:`study_model` (one build per structure; variants in p share it)."""

    def __init__(self, known: dict[str, tuple[Vehicle, GliderMetrics]] | None = None):
        self._metrics: dict[tuple, GliderMetrics | GliderError] = {}
        self._radii: dict[tuple, float | GliderError] = {}
        known = known or {}
        for k, (vehicle, metrics) in known.items():
            reference = None if k == "rectangular" else known["rectangular"][1].own.controls
            self._metrics[self._key(vehicle, study_model(vehicle).p, reference)] = metrics

    @staticmethod
    def _key(vehicle: Vehicle, p: np.ndarray, reference: dict[str, float] | None) -> tuple:
        controls = None if reference is None else (reference["net_buoyancy"], reference["movable_mass_x"])
        return (structure_key(vehicle), p.tobytes(), controls)

    def _cached(self, store: dict, key: tuple, compute):
        if key not in store:
            try:
                store[key] = compute()
            except GliderError as exc:
                store[key] = exc
        value = store[key]
        if isinstance(value, GliderError):
            raise value
        return value

    def glider(self, vehicle: Vehicle, reference: dict[str, float] | None = None) -> GliderMetrics:
        """:func:`glider_metrics` of ``vehicle`` (at the ``reference`` controls, default its own)."""
        model = study_model(vehicle)
        return self._cached(
            self._metrics, self._key(vehicle, model.p, reference), lambda: glider_metrics(model, model.p, reference)
        )

    def radius(self, vehicle: Vehicle, net_buoyancy: float) -> float:
        """:func:`constant_gamma_radius` of ``vehicle`` at the ballast ``net_buoyancy`` [kg]."""
        model = study_model(vehicle)
        key = (structure_key(vehicle), model.p.tobytes(), net_buoyancy)
        return self._cached(self._radii, key, lambda: constant_gamma_radius(model, model.p, net_buoyancy))

    def pair(self, vehicles: dict[str, Vehicle]) -> dict[str, Any]:
        """Claim values and verdicts of one pair of vehicles."""
        rect = self.glider(vehicles["rectangular"])
        tapered = self.glider(vehicles["tapered"], rect.own.controls)
        metrics = PairMetrics({"rectangular": rect, "tapered": tapered})
        values = metrics.claim_values()
        verdicts = claim_verdicts(values)
        m0 = rect.own.control("net_buoyancy")
        radii = {k: self.radius(vehicles[k], m0) for k in GLIDERS}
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


def evaluate_pair(vehicles: dict[str, Vehicle]) -> dict[str, Any]:
    """Claim values and verdicts of one pair of vehicles."""
    return PairEvaluator().pair(vehicles)


def decisive_claims(
    vehicles: dict[str, Vehicle], quick: bool = False, base: PairMetrics | None = None
) -> dict[str, Any]:
    """Both comparisons under the baseline model and every member of the uncertainty band, and
    the three-way verdict of every claim in each comparison; ``base``: the study's metrics of
    the presets ``vehicles`` (reused for the paper comparison's baseline)."""
    band = uncertainty_band(quick)
    evaluator = PairEvaluator(None if base is None else {k: (vehicles[k], base.gliders[k]) for k in GLIDERS})
    out: dict[str, Any] = {"comparisons": COMPARISONS, "band": list(band), "results": {}, "verdicts": {}}
    for comparison in COMPARISONS:
        pair = comparison_vehicles(vehicles, comparison)
        runs = {"baseline (thin-airfoil)": evaluator.pair(pair)}
        for label, variant in band.items():
            try:
                runs[label] = evaluator.pair({k: variant(v) for k, v in pair.items()})
            except GliderError as exc:
                runs[label] = {"error": f"{type(exc).__name__}: {exc}"}
        out["results"][comparison] = runs
        base_verdicts = runs["baseline (thin-airfoil)"]["verdicts"]
        three_way = {}
        for claim in CLAIMS:
            flips = [
                label
                for label, run in runs.items()
                if "error" in run or run["verdicts"][claim][0] != base_verdicts[claim][0]
            ]
            three_way[claim] = {
                "verdict": "unresolved" if flips else base_verdicts[claim][0],
                "baseline": base_verdicts[claim][0],
                "reason": base_verdicts[claim][1],
                "flips_with": flips,
            }
        out["verdicts"][comparison] = three_way
    return out


def section_polar_figure(out_dir: Path, vehicles: dict[str, Vehicle]) -> Path:
    """C_l and C_d of the wing section at each glider's MAC Reynolds number at the operating
    speed: the thin-airfoil model (lift slope with the viscous factor, Hoerner drag) and the
    NeuralFoil polar (at n_crit 9, 5 and 2 for the rectangular wing: the band's transition
    assumptions)."""
    alphas = np.radians(np.linspace(-12, 12, 97))
    lift: dict[str, tuple[np.ndarray, np.ndarray | list[float]]] = {}
    drag: dict[str, tuple[np.ndarray, np.ndarray | list[float]]] = {}
    for k, vehicle in vehicles.items():
        wing = wing_of(vehicle)
        mac = float(mean_aerodynamic_chord(wing.root_chord, wing.taper))
        re = OPERATING_SPEED * mac / vehicle.kinematic_viscosity
        t = section_thickness(wing.section)
        polar = section_polar(wing.section)
        a0 = section_lift_slope(t, wing.section_lift_slope_factor)
        cd_thin = float(profile_drag(mac, t, OPERATING_SPEED, vehicle.kinematic_viscosity, wing.skin_friction))
        deg = np.degrees(alphas)
        for n_crit in (9.0, 5.0, 2.0) if k == "rectangular" else (wing.n_crit,):
            label = f"{k}: polar n_crit {n_crit:g}, Re {re:.2g}"
            lift[label] = (deg, [float(polar.cl(a, re, n_crit)) for a in alphas])
            drag[label] = (deg, [float(polar.cd(a, re, n_crit)) for a in alphas])
        lift[f"{k}: thin airfoil"] = (deg, a0 * alphas)
        drag[f"{k}: thin airfoil"] = (deg, np.full_like(alphas, cd_thin))
    return plotting.plot_panels(
        out_dir / "section_polar_naca0016.png",
        [
            (
                lift,
                "section lift coefficient C_l [-]",
                f"{wing_of(vehicles['rectangular']).section} lift at the operating Re",
            ),
            (drag, "section drag coefficient C_d [-]", "profile drag"),
        ],
        "angle of attack [deg]",
        marker="-",
    )
