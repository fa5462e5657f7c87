"""The seed paper's claims: its values with their sources, the metrics our model gives for a
pair of gliders (rectangular, tapered) under given parameter vectors, the verdict rules and the
claims table. Shared by the paper study, its sensitivity and its decisive comparisons."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from glider_casadi.coefficient_report import model_damping_derivatives
from glider_casadi.dynamics import GliderModel, build_model
from glider_casadi.errors import ModelError
from glider_casadi.linearize import LinearModel, linearize
from glider_casadi.stability import LqrDesign, StabilityMargins, modes, stability_margins
from glider_casadi.trim import TrimPoint, solve_steady_glide, solve_steady_spiral
from glider_casadi.vehicle import LiftingSurface, Vehicle

GLIDERS = {"rectangular": "utp-rectangular", "tapered": "utp-tapered"}
OPERATING_SPEED = 0.3  # paper, "Motion Simulation": steady forward speed 0.3 m/s
OPERATING_GAMMA = math.radians(-25.0)  # assumed: the paper gives no glide angle
SPIRAL_ROLL = math.radians(45.0)  # assumed roll-mass angle of the Fig. 19 comparison
PERTURBATION = {"w": 0.02, "theta": math.radians(5.0)}  # closed-loop initial offset from trim
RANGE_ENERGY_J = 1.0e6  # assumed buoyancy-engine energy budget for the range comparison
PUMP_EFFICIENCY = 0.5  # assumed
DIVE_DEPTH_M = 100.0  # assumed yo depth
# The study's trim kernels stay interpreted: with a cold compile cache, compiling them
# (compiled="auto" compiles hot kernels in the background) costs more CPU than the whole study
# takes interpreted (measured on the 2-core machine: about 20 CPU-s of gcc for the thin-airfoil
# kernels of the quick run, 100 CPU-s for the NeuralFoil-polar ones; the quick run: 8-17 CPU-s)
COMPILED = False

# The paper's own numbers, quoted with where they stand.
PAPER: dict[str, tuple[Any, str]] = {
    "surge_velocity_tapered_pct": (
        17.0,
        "Figs. 9-10 text; Conclusion: 'surge velocity of a tapered wing glider is 17% more'",
    ),
    "heave_velocity_tapered_pct": (15.0, "Figs. 11-12 text: 'heave velocity ... tapered wings is 15% higher'"),
    "pitch_angle_tapered_pct": (14.0, "Fig. 15 text: 'tapered wing glider has a 14% steeper pitch angle'"),
    "pitch_moment_rectangular_higher": (
        True,
        "Figs. 13-14 text and Conclusion: rectangular 'more dynamic stability because of a higher pitch moment'",
    ),
    "spiral_radius_rectangular_smaller": (
        True,
        "Fig. 19 text and Conclusion: rectangular has 'a smaller spiral turning radius'",
    ),
    "range_tapered_pct": (15.0, "Fig. 18 text: 'horizontal range and sink rate of a tapered wing glider is 15% more'"),
    "sink_rate_tapered_pct": (15.0, "Fig. 18 text (same sentence)"),
    "k_RW": ([0.1166, -0.0042, 0.0080, 0.0276], "section 'Motion Simulation', LQR gains, Q = I, R = 1"),
    "k_TW": ([0.1496, -0.0034, 0.0075, 0.0275], "section 'Motion Simulation', LQR gains, Q = I, R = 1"),
    "mass_kg": (40.0, "section 'Motion Simulation': 'The weight of the glider is 40 kg'"),
}
# assumed parameter groups -> (dotted parameter names, gliders they are changed on)
SENSITIVITY = {
    "wing chord (root_chord)": (("wing.root_chord",), ("rectangular", "tapered")),
    "CG height (static CG z)": (("mass.static_cg[2]",), ("rectangular", "tapered")),
    "drag coefficients (profile and hull drag factors)": (
        (
            "wing.profile_drag_factor",
            "hull.drag_factor",
            "horizontal_tail.profile_drag_factor",
            "vertical_tail.profile_drag_factor",
        ),
        ("rectangular", "tapered"),
    ),
    "taper ratio of the tapered wing": (("wing.taper",), ("tapered",)),
    "wing position (quarter-chord x)": (("wing.x",), ("rectangular", "tapered")),
    "hull cross-flow drag coefficient": (("hull.crossflow_drag_coefficient",), ("rectangular", "tapered")),
    "fin size (vertical_tail span)": (("vertical_tail.span",), ("rectangular", "tapered")),
}
SENSITIVITY_BAND = 0.3
HULL_LIFT_SLOPE_CLOSED_BODY = 0.0  # potential lift of a closed body (theory §4(c))
MATERIAL = 0.05  # a "higher"/"smaller" claim needs a difference of at least 5 %
NO_DIFFERENCE_PCT = 100 * MATERIAL  # percentage claims: a smaller |difference| is "no material difference"


# ----------------------------------------------------------------------------- small computations
def wing_of(vehicle: Vehicle) -> LiftingSurface:
    """The vehicle's wing (the paper compares winged gliders)."""
    if vehicle.wing is None:
        raise ModelError(f"vehicle '{vehicle.name}' has no wing; the paper's comparison needs one")
    return vehicle.wing


def percent_difference(value: float, reference: float) -> float:
    """100 (value/reference - 1) [%]: how much larger ``value`` is than ``reference``."""
    if reference == 0:
        raise ValueError("reference must be nonzero")
    return 100.0 * (value / reference - 1.0)


def circle_radius_from_track(north: np.ndarray, east: np.ndarray) -> float:
    """Radius [m] of the least-squares circle through a horizontal track (Kasa fit)."""
    a = np.column_stack([2 * north, 2 * east, np.ones_like(north)])
    b = north**2 + east**2
    cn, ce, c = np.linalg.lstsq(a, b, rcond=None)[0]
    return float(math.sqrt(c + cn**2 + ce**2))


def percentage_verdict(paper_pct: float, ours_pct: float) -> tuple[str, str]:
    """'holds' if same sign and within +-50 % of the paper's magnitude; else 'does not hold'."""
    if abs(ours_pct) < NO_DIFFERENCE_PCT:
        return "does not hold", f"no material difference ({ours_pct:+.1f} %, below {NO_DIFFERENCE_PCT:g} %)"
    if np.sign(ours_pct) != np.sign(paper_pct):
        return "does not hold", f"opposite direction ({ours_pct:+.1f} % vs {paper_pct:+.1f} %)"
    if abs(ours_pct - paper_pct) <= 0.5 * abs(paper_pct):
        return "holds", f"same direction, similar size ({ours_pct:+.1f} % vs {paper_pct:+.1f} %)"
    return "does not hold", f"same direction but {ours_pct:+.1f} % vs the paper's {paper_pct:+.1f} %"


# ----------------------------------------------------------------------------- metrics of one pair
def study_model(vehicle: Vehicle) -> GliderModel:
    """The model of a vehicle for this study: built once per structure (variants that differ only
    in p share it), with interpreted trim kernels (``COMPILED``)."""
    return build_model(vehicle, compiled=COMPILED)


@dataclass(frozen=True)
class GliderMetrics:
    """One glider's claim metrics under one parameter vector: its own trim at the operating point
    with the longitudinal linear model, margins and derivatives there, and its glide and spiral
    at the reference controls (the rectangular glider's)."""

    own: TrimPoint
    glide: TrimPoint  # at the reference controls (the own trim when they are its own)
    spiral: TrimPoint
    longitudinal: LinearModel  # [u, w, q, theta], elevator input, at the own trim
    margins: StabilityMargins  # at the own trim
    pitch_mode_decay: float  # Re of the least-damped heave-pitch (non-surge) mode [1/s]
    pitch_derivs: dict[str, float]  # hydrodynamic derivatives at the own trim [SI]


@dataclass(frozen=True)
class PairMetrics:
    """The claim metrics for one (rectangular, tapered) pair of parameter vectors: each glider's
    (the tapered one's at the rectangular's controls), by glider."""

    gliders: dict[str, GliderMetrics]

    @property
    def glide(self) -> dict[str, TrimPoint]:
        """Glides at the same controls (the tapered glider with the rectangular's)."""
        return {k: g.glide for k, g in self.gliders.items()}

    @property
    def own(self) -> dict[str, TrimPoint]:
        """Each glider's trim at the operating point."""
        return {k: g.own for k, g in self.gliders.items()}

    @property
    def spiral(self) -> dict[str, TrimPoint]:
        """Spirals at the same controls and the assumed roll-mass angle."""
        return {k: g.spiral for k, g in self.gliders.items()}

    @property
    def pitch_mode_decay(self) -> dict[str, float]:
        return {k: g.pitch_mode_decay for k, g in self.gliders.items()}

    @property
    def pitch_derivs(self) -> dict[str, dict[str, float]]:
        return {k: g.pitch_derivs for k, g in self.gliders.items()}

    @property
    def longitudinal(self) -> dict[str, LinearModel]:
        return {k: g.longitudinal for k, g in self.gliders.items()}

    @property
    def margins(self) -> dict[str, StabilityMargins]:
        return {k: g.margins for k, g in self.gliders.items()}

    def claim_values(self) -> dict[str, float]:
        r, t = self.glide["rectangular"], self.glide["tapered"]
        range_r = DIVE_DEPTH_M / math.tan(abs(r.flight_path_angle))
        range_t = DIVE_DEPTH_M / math.tan(abs(t.flight_path_angle))
        return {
            "surge_velocity_tapered_pct": percent_difference(t.x[6], r.x[6]),
            "heave_velocity_tapered_pct": percent_difference(t.x[8], r.x[8]),
            "pitch_angle_tapered_pct": percent_difference(abs(t.theta), abs(r.theta)),
            "pitch_damping_rect_over_tapered": self.pitch_derivs["rectangular"]["M_q"]
            / self.pitch_derivs["tapered"]["M_q"],
            "pitch_mode_decay_rectangular": self.pitch_mode_decay["rectangular"],
            "pitch_mode_decay_tapered": self.pitch_mode_decay["tapered"],
            "heave_velocity_rectangular_m_s": r.x[8],
            "heave_velocity_tapered_m_s": t.x[8],
            "spiral_radius_rectangular_m": self.spiral["rectangular"].turn_radius,
            "spiral_radius_tapered_m": self.spiral["tapered"].turn_radius,
            "range_tapered_pct": percent_difference(range_t, range_r),
            "sink_rate_tapered_pct": percent_difference(t.sink_rate, r.sink_rate),
        }


def _pitch_derivatives(model: GliderModel, margins: StabilityMargins, p: np.ndarray) -> dict[str, float]:
    """Hydrodynamic derivatives at the trim (Z_w, Z_q, M_w, M_q, from its margins) and
    control/drag derivatives in straight flow at the reference speed (Z_ds, M_ds, X_u)."""
    level = model_damping_derivatives(model, p)
    out = {k: margins.derivatives[f"{k}_hydro"] for k in ("Z_w", "Z_q", "M_w", "M_q")}
    out.update({k: level[k] for k in ("M_ds", "Z_ds", "X_u")})
    return out


def _pitch_mode_decay(lin: LinearModel) -> float:
    """Real part [1/s] of the least-damped longitudinal mode that is not the surge mode."""
    pitch = [md.eigenvalue.real for md in modes(lin) if md.name.startswith("heave-pitch")]
    return float(max(pitch)) if pitch else float("nan")


def glider_metrics(model: GliderModel, p: np.ndarray, reference: dict[str, float] | None = None) -> GliderMetrics:
    """Trims and stability indicators of one glider under ``p``: at the operating point, and at
    the ``reference`` controls (net buoyancy, sliding mass; default its own at the operating
    point, as for the rectangular glider)."""
    own = solve_steady_glide(model, flight_path_angle=OPERATING_GAMMA, speed=OPERATING_SPEED, elevator=0.0, p=p)
    ref = own.controls if reference is None else reference
    glide = (
        own
        if reference is None
        else solve_steady_glide(
            model, net_buoyancy=ref["net_buoyancy"], movable_mass_x=ref["movable_mass_x"], elevator=0.0, p=p
        )
    )
    spiral = solve_steady_spiral(
        model, net_buoyancy=ref["net_buoyancy"], movable_mass_x=ref["movable_mass_x"], roll_mass_angle=SPIRAL_ROLL, p=p
    )
    lin = linearize(model, own, "longitudinal", ("elevator",), p=p)
    margins = stability_margins(model, own, p=p)
    return GliderMetrics(
        own, glide, spiral, lin, margins, _pitch_mode_decay(lin), _pitch_derivatives(model, margins, p)
    )


def pair_metrics(
    models: dict[str, GliderModel], params: dict[str, np.ndarray], rectangular: GliderMetrics | None = None
) -> PairMetrics:
    """Trims, spirals and stability indicators of both gliders for given parameter vectors;
    ``rectangular``: the rectangular glider's metrics under ``params["rectangular"]`` when they
    are known (the tapered glider flies with its controls)."""
    if rectangular is None:
        rectangular = glider_metrics(models["rectangular"], params["rectangular"])
    tapered = glider_metrics(models["tapered"], params["tapered"], rectangular.own.controls)
    return PairMetrics({"rectangular": rectangular, "tapered": tapered})


def claim_verdicts(values: dict[str, float]) -> dict[str, tuple[str, str]]:
    """Verdict and reason for each paper claim from the metric values."""
    out = {}
    for key in (
        "surge_velocity_tapered_pct",
        "heave_velocity_tapered_pct",
        "pitch_angle_tapered_pct",
        "range_tapered_pct",
        "sink_rate_tapered_pct",
    ):
        out[key] = percentage_verdict(PAPER[key][0], values[key])
    ratio = values["pitch_damping_rect_over_tapered"]
    d_r, d_t = values["pitch_mode_decay_rectangular"], values["pitch_mode_decay_tapered"]
    evidence = (
        f"pitch damping M_q at trim rect/tapered = {ratio:.3f} (material above {1 + MATERIAL:.2f}); "
        f"least-damped heave-pitch mode Re = {d_r:.4f} (rect) vs {d_t:.4f} (tapered) 1/s"
    )
    holds = ratio > 1 + MATERIAL and d_r < d_t * (1 + MATERIAL)
    out["pitch_moment_rectangular_higher"] = ("holds" if holds else "does not hold", evidence)
    r_r, r_t = values["spiral_radius_rectangular_m"], values["spiral_radius_tapered_m"]
    smaller = r_r < r_t * (1 - MATERIAL)
    out["spiral_radius_rectangular_smaller"] = (
        ("holds" if smaller else "does not hold"),
        f"true radius R = V_h/|Omega| at the same controls: {r_r:.2f} m (rect) vs {r_t:.2f} m (tapered), "
        f"rectangular {percent_difference(r_r, r_t):+.1f} %; 'smaller' needs at least {100 * MATERIAL:.0f} %",
    )
    heave = out["heave_velocity_tapered_pct"]
    out["heave_velocity_tapered_pct"] = (
        heave[0],
        heave[1] + f"; body w {1000 * values['heave_velocity_rectangular_m_s']:.1f}"
        f" vs {1000 * values['heave_velocity_tapered_m_s']:.1f} mm/s",
    )
    return out


# ----------------------------------------------------------------------------- the claims table
def claim_rows(
    values: dict[str, float],
    verdicts: dict[str, tuple[str, str]],
    lqr_paper: dict[str, LqrDesign],
    paper_form_gains: dict[str, Any],
    sensitivity_rows: list[dict[str, Any]],
) -> list[dict[str, Any]]:
    """One row per claim of the paper: claim, paper value and source, our value, verdict, reason."""
    rows = []
    texts = {
        "surge_velocity_tapered_pct": "surge velocity higher with the tapered wing [%]",
        "heave_velocity_tapered_pct": "heave velocity higher with the tapered wing [%]",
        "pitch_angle_tapered_pct": "pitch angle steeper with the tapered wing [%]",
        "pitch_moment_rectangular_higher": "rectangular wing: higher pitch moment, more dynamic stability",
        "spiral_radius_rectangular_smaller": "rectangular wing: smaller spiral turning radius",
        "range_tapered_pct": "horizontal range higher with the tapered wing [%]",
        "sink_rate_tapered_pct": "sink rate higher with the tapered wing [%]",
    }
    for key, text in texts.items():
        paper_value, source = PAPER[key]
        if key == "pitch_moment_rectangular_higher":
            ours = f"M_q rect/tapered = {values['pitch_damping_rect_over_tapered']:.3f}"
        elif key == "spiral_radius_rectangular_smaller":
            ours = f"{values['spiral_radius_rectangular_m']:.2f} m vs {values['spiral_radius_tapered_m']:.2f} m"
        else:
            ours = f"{values[key]:+.1f}"
        verdict, reason = verdicts[key]
        flips = [f"{r['parameter']} x{r['factor']:.2f}" for r in sensitivity_rows if key in r["flipped"]]
        tested = len({r["parameter"] for r in sensitivity_rows})
        robust = ("yes" if not flips else "no: flips with " + "; ".join(flips)) + (
            f" ({tested} of {len(SENSITIVITY)} parameter groups tested)" if tested < len(SENSITIVITY) else ""
        )
        rows.append(
            {
                "id": key,
                "claim": text,
                "paper_value": paper_value,
                "paper_source": source,
                "our_value": ours,
                "verdict": verdict,
                "reason": reason,
                "robust_to_assumptions": robust,
            }
        )
    for key, glider in (("k_RW", "rectangular"), ("k_TW", "tapered")):
        paper_value, source = PAPER[key]
        gains = lqr_paper[glider].K.ravel()
        same_signs = bool(np.all(np.sign(gains) == np.sign(paper_value)))
        rows.append(
            {
                "id": key,
                "claim": f"LQR gain {key} (Q = I, R = 1, elevator input)",
                "paper_value": paper_value,
                "robust_to_assumptions": "-",
                "paper_source": source,
                "our_value": [round(float(v), 4) for v in gains],
                "verdict": "not comparable",
                "reason": (
                    "the paper does not give its A, B, the elevator sign or the exact trim; our gains are "
                    f"for the corrected model at a {math.degrees(OPERATING_GAMMA):.0f} deg glide (sign pattern "
                    f"{'matches' if same_signs else 'differs'}); the paper's own eq. 16 with our geometry "
                    f"gives {paper_form_gains[glider]} (see the errors table), not the printed gains either"
                ),
            }
        )
    return rows
