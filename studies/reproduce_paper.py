"""Reproduce the seed paper: one glider with a rectangular vs a tapered NACA 0016 wing.

Run ``glider-casadi reproduce-paper --out DIR [--quick]`` or ``main(out_dir, quick)``. Writes
figures (PNG), ``report.md`` and ``results.json`` to ``out_dir``. Every number in the report is
computed here, except the paper's own values, which are quoted with their figure or section
(``PAPER``). Physics and the paper's errors: ../shared/physics.md §6-§11.

Operating point. The paper's "steady forward speed 0.3 m/s" is not an equilibrium of a
buoyancy glider (physics.md §6 flag); we use the wings-level glide at 0.3 m/s and a -25 deg
flight path for the rectangular glider. The paper compares the wings "under the same initial
conditions", so the tapered glider is flown with the *same controls* (net buoyancy, sliding
mass, elevator): its glide differs, and that difference is what the claims are about. The LQR
designs are made at each glider's own trim at the operating point.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi import plotting
from glider_casadi.coefficient_report import damping_derivatives
from glider_casadi.design.sweep import failure_messages
from glider_casadi.design.sweep import sweep as design_sweep
from glider_casadi.dynamics import GliderModel, build_model, mass_properties, restoring_forces
from glider_casadi.errors import GliderError
from glider_casadi.frames import rot_zyx
from glider_casadi.geometry import hull_volume, mean_aerodynamic_chord
from glider_casadi.hydro import GeometryHydrodynamics, profile_drag, section_lift_slope
from glider_casadi.io import dumps as strict_json
from glider_casadi.linearize import LinearModel, linearize
from glider_casadi.parameters import with_changes
from glider_casadi.sections import section_polar
from glider_casadi.simulate import lqr_law, simulate
from glider_casadi.stability import (
    LqrDesign,
    StabilityMargins,
    bryson_weights,
    design_lqr,
    modes,
    paper_weights,
    stability_margins,
)
from glider_casadi.trim import TrimPoint
from glider_casadi.vehicle import Vehicle, section_thickness
from glider_casadi.vehicles import load_vehicle
from studies.paper_claims import (
    DIVE_DEPTH_M,
    GLIDERS,
    HULL_LIFT_SLOPE_CLOSED_BODY,
    OPERATING_GAMMA,
    OPERATING_SPEED,
    PAPER,
    PERTURBATION,
    PUMP_EFFICIENCY,
    RANGE_ENERGY_J,
    SENSITIVITY,
    SENSITIVITY_BAND,
    SPIRAL_ROLL,
    PairMetrics,
    circle_radius_from_track,
    claim_verdicts,
    pair_metrics,
    wing_of,
)
from studies.paper_decisive import decisive_claims
from studies.paper_report import write_report


def _progress(step: int, total: int, text: str, t0: float) -> None:
    print(f"[{step}/{total}] {text} ({time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)


def paper_longitudinal_model(model: GliderModel, trim: TrimPoint) -> tuple[np.ndarray, np.ndarray]:
    """The paper's eq. 16 as printed: M x_dot = C_d x + D u with X_w, X_q in the heave row, the
    strip formulas X_u = -rho v S_H C_DH, X_w, Z_q = M_w = -rho v S_w C_LW x_w, M_q = ... x_w^2,
    no added mass, no Coriolis terms; evaluated with our geometry (physics.md §4(a), §8, §11).

    Choices the paper leaves open, made here: C_LW is the wing lift slope (so the strip terms
    carry the factor-2 error of physics.md §11 item 5); the hull's lift slope C_La,H in X_w is
    0 (a closed body has no potential lift, physics.md §4(c)); the heave row's "X_q" is the
    paper's Z_q formula (no separate X_q is given); x_w is the wing lever, positive aft; the
    input column uses our elevator derivatives Z_ds, M_ds (the paper's delta_s sign is unknown).
    The paper's scalar eq. 14 has Z_w, Z_q; the matrix form, rendered here, has X_w, X_q.
    """
    v = model.vehicle
    hydro = GeometryHydrodynamics(v)
    wing = hydro.coefficients()["wing"]
    rho, vel = v.water_density, OPERATING_SPEED
    hull_area = math.pi * v.hull.diameter**2 / 4
    cd_hull = float(hydro.hull_drag_coefficient())
    x_w = -wing_of(v).x  # lever, positive aft as the paper's x_w
    a_w = float(wing.lift_slope)
    s_w = float(wing.area)
    X_u = -rho * vel * hull_area * cd_hull
    X_w = -0.5 * rho * vel * (hull_area * (HULL_LIFT_SLOPE_CLOSED_BODY + cd_hull) + s_w * 2 * a_w)
    Z_q = -rho * vel * s_w * a_w * x_w
    M_w = -rho * vel * s_w * a_w * x_w
    M_q = -rho * vel * s_w * a_w * x_w**2
    X_q = Z_q  # the paper's heave row carries "X_w, X_q"; its X_q is the Z_q formula
    props = mass_properties(v, trim.control("net_buoyancy"), trim.controls.get("movable_mass_x"), 0.0)
    x_g, z_g = float(props.cg[0]), float(props.cg[2])
    i_yy = float(np.array(props.inertia)[1, 1])
    w_net = trim.control("net_buoyancy") * v.gravity
    weight = float(props.mass) * v.gravity
    th = trim.theta
    m = float(props.mass)
    mass = np.array([[m, 0, m * z_g, 0], [0, m, -m * x_g, 0], [m * z_g, -m * x_g, i_yy, 0], [0, 0, 0, 1]])
    cd = np.array(
        [
            [X_u, 0, 0, -w_net * math.cos(th)],
            [0, X_w, X_q, -w_net * math.sin(th)],
            [0, M_w, M_q, -weight * z_g * math.cos(th)],
            [0, 0, 1, 0],
        ]
    )
    d = damping_derivatives(v)
    dvec = np.array([0.0, d["Z_ds"], d["M_ds"], 0.0])
    a = np.linalg.solve(mass, cd)
    b = np.linalg.solve(mass, dvec)[:, None]
    return a, b


def _paper_form_gain(model: GliderModel, trim: TrimPoint):
    """LQR gain (Q = I, R = 1) of the paper's printed eq. 16 model, rounded, or the failure."""
    a_paper, b_paper = paper_longitudinal_model(model, trim)
    try:
        paper_lin = LinearModel(a_paper, b_paper, ("u", "w", "q", "theta"), ("elevator",), "longitudinal", trim)
        return [round(float(v), 4) for v in design_lqr(paper_lin, np.eye(4), np.eye(1)).K.ravel()]
    except GliderError as exc:
        return f"not stabilisable: {exc}"


def paper_rotation_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    """The seed paper's printed rotation matrix (garbled, physics.md §1 / §11 item 2)."""
    s, c = math.sin, math.cos
    return np.array(
        [
            [
                c(theta) * c(phi),
                s(phi) * s(theta) * c(psi) - c(phi) * s(psi),
                c(phi) * s(theta) * c(psi) + s(phi) * s(psi),
            ],
            [
                c(theta) * c(psi),
                c(phi) * c(psi) + s(phi) * s(theta) * s(psi),
                -s(phi) * c(psi) + c(phi) * s(theta) * s(psi),
            ],
            [-s(theta), s(phi) * c(theta), c(phi) * c(theta)],
        ]
    )


# ----------------------------------------------------------------------------- the study
def run_study(out_dir: Path, quick: bool = False) -> dict[str, Any]:
    """Compute everything, write figures; returns the results dictionary."""
    t0 = time.perf_counter()
    total = 8
    out_dir.mkdir(parents=True, exist_ok=True)
    vehicles = {k: load_vehicle(n) for k, n in GLIDERS.items()}
    models = {k: build_model(v) for k, v in vehicles.items()}
    params = {k: m.p for k, m in models.items()}
    figures: list[str] = []
    results: dict[str, Any] = {
        "quick": quick,
        "operating_point": {
            "speed_m_s": OPERATING_SPEED,
            "flight_path_angle_deg": math.degrees(OPERATING_GAMMA),
            "spiral_roll_mass_angle_deg": math.degrees(SPIRAL_ROLL),
        },
    }

    _progress(1, total, "trims at the operating point and at equal controls", t0)
    base = pair_metrics(models, params)
    values = base.claim_values()
    verdicts = claim_verdicts(values)
    results["trims"] = {
        "own_operating_point": {k: base.own[k].to_json() for k in GLIDERS},
        "same_controls": {k: base.glide[k].to_json() for k in GLIDERS},
        "spiral_same_controls": {k: base.spiral[k].to_json() for k in GLIDERS},
    }
    results["pitch_derivatives"] = base.pitch_derivs

    _progress(2, total, "linear models, modes, margins and LQR", t0)
    lin, lqr_paper, lqr_bryson, margins = {}, {}, {}, {}
    for k in GLIDERS:
        lin[k] = linearize(models[k], base.own[k], "longitudinal", ("elevator",))
        lqr_paper[k] = design_lqr(lin[k], *paper_weights(lin[k]))
        lqr_bryson[k] = design_lqr(lin[k], *bryson_weights(lin[k]))
        margins[k] = stability_margins(models[k], base.own[k])
    results["linear"] = {
        k: {
            "state_names": list(lin[k].state_names),
            "input_names": list(lin[k].input_names),
            "A": lin[k].A.tolist(),
            "B": lin[k].B.tolist(),
            "eigenvalues": [[e.real, e.imag] for e in lin[k].eigenvalues()],
            "modes": [
                {
                    "eigenvalue": [md.eigenvalue.real, md.eigenvalue.imag],
                    "name": md.name,
                    "damping_ratio": md.damping_ratio,
                    "natural_frequency_rad_s": md.natural_frequency,
                }
                for md in modes(linearize(models[k], base.own[k], "reduced"))
            ],
            "lqr_paper_K": lqr_paper[k].K.ravel().tolist(),
            "lqr_paper_closed_loop_eigenvalues": [[e.real, e.imag] for e in lqr_paper[k].closed_loop_eigenvalues],
            "lqr_bryson_K": lqr_bryson[k].K.ravel().tolist(),
            "lqr_bryson_closed_loop_eigenvalues": [[e.real, e.imag] for e in lqr_bryson[k].closed_loop_eigenvalues],
            "margins": {
                "G_H": margins[k].G_H,
                "G_V": margins[k].G_V,
                "G_V_paper_form": margins[k].G_V_paper,
                "G_H_paper_form": margins[k].G_H_paper,
                "sway_yaw_routh": margins[k].sway_yaw_routh,
                "longitudinal_routh_stable": margins[k].longitudinal_routh,
                "lateral_routh_stable": margins[k].lateral_routh,
                "eigen_stable": margins[k].eigen_stable,
            },
        }
        for k in GLIDERS
    }

    _progress(3, total, "open- and closed-loop nonlinear simulations", t0)
    t_open = 60.0 if quick else 200.0
    t_closed = 30.0 if quick else 90.0
    dt = 0.5 if quick else 0.25
    ref = base.own["rectangular"]
    open_runs = {k: simulate(models[k], ref.x, t_open, u=ref.u, dt=dt) for k in GLIDERS}
    closed_runs, closed_bryson = {}, {}
    for k in GLIDERS:
        x0 = base.own[k].x.copy()
        for name, delta in PERTURBATION.items():
            x0[models[k].state_index(name)] += delta
        closed_runs[k] = simulate(models[k], x0, t_closed, control=lqr_law(lqr_paper[k], models[k], base.own[k]), dt=dt)
        closed_bryson[k] = simulate(
            models[k], x0, t_closed, control=lqr_law(lqr_bryson[k], models[k], base.own[k]), dt=dt
        )
    fig_no = {"u": (9, 10), "w": (11, 12), "q": (13, 14), "theta": (15, 16)}
    for state, (n_open, n_closed) in fig_no.items():
        figures.append(
            str(
                plotting.plot_state_history(
                    out_dir / f"fig{n_open:02d}_open_loop_{state}.png",
                    {f"{k} wing": open_runs[k] for k in GLIDERS},
                    state,
                    f"open loop from the rectangular trim, same controls (paper Fig. {n_open})",
                ).name
            )
        )
        figures.append(
            str(
                plotting.plot_state_history(
                    out_dir / f"fig{n_closed:02d}_closed_loop_{state}.png",
                    {
                        **{f"{k} wing, LQR Q=I R=1": closed_runs[k] for k in GLIDERS},
                        **{f"{k} wing, LQR Bryson": closed_bryson[k] for k in GLIDERS},
                    },
                    state,
                    f"closed loop (elevator LQR) from trim + offset (paper Fig. {n_closed})",
                ).name
            )
        )
    results["simulation"] = {
        "open_loop_final_state": {
            k: dict(zip(open_runs[k].state_names, open_runs[k].x[-1].tolist(), strict=True)) for k in GLIDERS
        },
        "open_loop_settles_to_same_controls_glide": {
            k: float(np.max(np.abs(open_runs[k].x[-1, 6:9] - base.glide[k].x[6:9]))) for k in GLIDERS
        },
        "closed_loop_final_error": {
            k: float(np.max(np.abs(closed_runs[k].x[-1, 6:12] - base.own[k].x[6:12]))) for k in GLIDERS
        },
        "closed_loop_max_elevator_deg": {
            k: float(np.degrees(np.max(np.abs(closed_runs[k].input("elevator"))))) for k in GLIDERS
        },
    }

    _progress(4, total, "glide sweeps (sink rate, range, polar)", t0)
    n_x = 6 if quick else 16
    m0_ref = ref.control("net_buoyancy")
    sweep: dict[str, dict[str, list]] = {}
    failures: list[str] = []
    forward = ("flight_path_angle", "speed", "sink_rate", "horizontal_speed")
    for k in GLIDERS:
        lo, hi = models[k].input_limits()["movable_mass_x"]
        ds = design_sweep(
            models[k],
            {"movable_mass_x": np.linspace(lo, hi, n_x)},
            metrics=forward,
            progress=False,
            operating_point={"kind": "glide", "net_buoyancy": m0_ref, "elevator": 0.0},
        )
        ok = ds["failure"].values == 0
        failures += [
            f"{k} x_p={x:.4f}: {f}"
            for x, f in zip(ds["movable_mass_x"].values[~ok], failure_messages(ds)[~ok], strict=True)
        ]
        sweep[k] = {
            "movable_mass_x_m": ds["movable_mass_x"].values[ok].tolist(),
            "flight_path_angle_deg": np.degrees(ds["flight_path_angle"].values[ok]).tolist(),
            **{f"{name}_m_s": ds[name].values[ok].tolist() for name in forward[1:]},
        }
    figures.append(
        plotting.plot_curves(
            out_dir / "fig17_sink_rate_vs_glide_angle.png",
            {f"{k} wing": (-np.array(sweep[k]["flight_path_angle_deg"]), sweep[k]["sink_rate_m_s"]) for k in GLIDERS},
            "glide angle below horizontal [deg]",
            "sink rate [m/s]",
            f"sink rate vs glide angle at m0 = {1000 * m0_ref:.0f} g (paper Fig. 17)",
        ).name
    )
    figures.append(
        plotting.plot_panels(
            out_dir / "fig18_sink_rate_vs_horizontal_range.png",
            [
                (
                    {
                        f"{k} wing": (
                            DIVE_DEPTH_M
                            * np.array(sweep[k]["horizontal_speed_m_s"])
                            / np.array(sweep[k]["sink_rate_m_s"]),
                            sweep[k]["sink_rate_m_s"],
                        )
                        for k in GLIDERS
                    },
                    "sink rate [m/s]",
                    f"horizontal range per {DIVE_DEPTH_M:.0f} m dive (paper Fig. 18)",
                ),
                (
                    {f"{k} wing": (sweep[k]["horizontal_speed_m_s"], sweep[k]["sink_rate_m_s"]) for k in GLIDERS},
                    "sink rate [m/s]",
                    "glide polar: sink rate vs horizontal speed",
                    "horizontal speed [m/s]",
                ),
            ],
            f"horizontal range per {DIVE_DEPTH_M:.0f} m dive [m]",
        ).name
    )
    polar: dict[str, dict[str, dict[str, list]]] = {k: {} for k in GLIDERS}
    m0_grid = np.linspace(0.05, 0.25, 3 if quick else 5)
    curves = {}
    for k in GLIDERS:
        lo, hi = models[k].input_limits()["movable_mass_x"]
        ds = design_sweep(
            models[k],
            {"net_buoyancy": m0_grid, "movable_mass_x": np.linspace(lo, hi, n_x)},
            operating_point={"kind": "glide", "elevator": 0.0},
            metrics=("flight_path_angle", "speed"),
            progress=False,
        )
        for m0 in m0_grid:
            row = ds.sel(net_buoyancy=m0)
            ok = row["failure"].values == 0
            failures += [
                f"{k} m0={m0:.3f} x_p={x:.4f}: {f}"
                for x, f in zip(row["movable_mass_x"].values[~ok], failure_messages(row)[~ok], strict=True)
            ]
            gam = (-np.degrees(row["flight_path_angle"].values[ok])).tolist()
            spd = row["speed"].values[ok].tolist()
            polar[k][f"{m0:.3f}"] = {"glide_angle_deg": gam, "speed_m_s": spd}
            curves[f"{k}, m0 = {1000 * m0:.0f} g"] = (gam, spd)
    figures.append(
        plotting.plot_curves(
            out_dir / "glide_polar_speed_vs_glide_angle.png",
            curves,
            "glide angle below horizontal [deg]",
            "speed [m/s]",
            "glide polar over the ballast range (sliding-mass sweeps)",
        ).name
    )
    results["sweeps"] = {"sink_vs_angle_same_buoyancy": sweep, "glide_polar": polar, "failures": failures}

    _progress(5, total, "steady spirals", t0)
    figures.append(
        plotting.plot_spirals(out_dir / "fig19_spiral.png", {f"{k} wing": base.spiral[k] for k in GLIDERS}).name
    )
    spiral_check = {}
    for k in GLIDERS:
        sp = base.spiral[k]
        period = 2 * math.pi / abs(sp.yaw_rate)
        run = simulate(models[k], sp.x, period * (0.5 if quick else 1.0), u=sp.u, dt=period / (100 if quick else 400))
        spiral_check[k] = {
            "radius_from_simulated_track_m": circle_radius_from_track(run.state("N"), run.state("E")),
            "turn_radius_m": sp.turn_radius,
            "paper_formula_radius_m": sp.extra["paper_turn_radius_m"],
            "max_state_drift": float(np.max(np.abs(run.x[:, 6:12] - sp.x[6:12]))),
        }
    results["spiral_check"] = spiral_check

    _progress(6, total, "the paper's errors, as printed vs corrected", t0)
    results["paper_errors"] = paper_error_rows(models, base, lqr_paper, lqr_bryson, margins)

    _progress(7, total, "sensitivity of each verdict to the assumed parameters", t0)
    results["sensitivity"] = sensitivity(models, vehicles, verdicts, quick)

    paper_form = {k: _paper_form_gain(models[k], base.own[k]) for k in GLIDERS}
    results["claims"] = claim_rows(values, verdicts, lqr_paper, paper_form, results["sensitivity"])
    print("[7/8] decisive comparisons: paper vs fair pair, uncertainty band", file=sys.stderr, flush=True)
    results["decisive"] = decisive_claims(vehicles, quick)
    figures.append(_section_polar_figure(out_dir, vehicles).name)
    results["claim_values"] = values
    results["figures"] = figures
    results["assumptions"] = {k: dict(v.sources) for k, v in vehicles.items()}
    _progress(8, total, "report", t0)
    results["runtime_s"] = time.perf_counter() - t0
    return results


def _section_polar_figure(out_dir: Path, vehicles: dict[str, Vehicle]) -> Path:
    """C_l and C_d of the wing section at each glider's MAC Reynolds number at the operating
    speed: the thin-airfoil model (lift slope with the viscous factor, Hoerner drag) and the
    NeuralFoil polar."""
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
        lift[f"{k}: polar, Re {re:.2g}"] = (deg, [float(polar.cl(a, re)) for a in alphas])
        drag[f"{k}: polar, Re {re:.2g}"] = (deg, [float(polar.cd(a, re)) for a in alphas])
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


def paper_error_rows(
    models: dict[str, GliderModel],
    base: PairMetrics,
    lqr_paper: dict[str, LqrDesign],
    lqr_bryson: dict[str, LqrDesign],
    margins: dict[str, StabilityMargins],
) -> list[dict[str, Any]]:
    """The paper's errors (physics.md §11) with as-printed and corrected numbers side by side."""
    rows = []
    k = "rectangular"
    model, trim = models[k], base.own[k]
    v = model.vehicle
    # 1 and 5: strip-theory derivatives and the heave row of C_d
    hydro = GeometryHydrodynamics(v)
    wing = hydro.coefficients()["wing"]
    rho, vel, lever = v.water_density, OPERATING_SPEED, -wing_of(v).x
    a_w, s_w = float(wing.lift_slope), float(wing.area)
    d_trim = margins[k].derivatives
    rows.append(
        {
            "item": "strip-theory Z_q, M_w (wing): -rho v S C_LW x_w vs -1/2 rho v S C_La l_w [N s]",
            "as_printed": -rho * vel * s_w * a_w * lever,
            "corrected": -0.5 * rho * vel * s_w * a_w * lever,
            "full_model": {
                "Z_q hydrodynamic": d_trim["Z_q_hydro"],
                "Z_q total": d_trim["Z_q_total"],
                "M_w hydrodynamic": d_trim["M_w_hydro"],
                "M_w total": d_trim["M_w_total"],
            },
            "note": "full model at the trim: 'hydrodynamic' = wing, tail and hull lift/cross-flow; 'total' adds "
            "the added-mass Coriolis terms: (m - X_udot) u0 in Z_q and the hull Munk moment in M_w, "
            "which makes M_w > 0 (statically unstable in pitch; BG restores it)",
        }
    )
    rows.append(
        {
            "item": "strip-theory M_q (wing): -rho v S C_LW x_w^2 vs -1/2 rho v S C_La l_w^2 [N m s]",
            "as_printed": -rho * vel * s_w * a_w * lever**2,
            "corrected": -0.5 * rho * vel * s_w * a_w * lever**2,
            "full_model": {"M_q hydrodynamic": d_trim["M_q_hydro"], "M_q total": d_trim["M_q_total"]},
            "note": "the tail dominates M_q in the full model",
        }
    )
    eig_paper = np.linalg.eigvals(paper_longitudinal_model(model, trim)[0])
    k_paper = _paper_form_gain(model, trim)
    rows.append(
        {
            "item": "eq. 16 matrix form as printed (X_w, X_q in the heave row, no added mass/Coriolis; choices "
            "in paper_longitudinal_model) vs exact Jacobian",
            "as_printed": {"eigenvalues": [[e.real, e.imag] for e in eig_paper], "lqr_K": k_paper},
            "corrected": {
                "eigenvalues": [[e.real, e.imag] for e in lqr_paper[k].linear_model.eigenvalues()],
                "lqr_K": lqr_paper[k].K.ravel().tolist(),
            },
            "note": "heave row must hold Z_w, Z_q + (m - X_udot) u0; theta column (W-B) terms; Munk term in M_w",
        }
    )
    # 3, 4: G_V sign
    d = margins[k].derivatives
    m_u = d["mass_kg"] * d["u0_m_s"]
    sign_only = 1 - d["M_w_hydro"] * (d["Z_q_hydro"] + m_u) / (d["M_q_hydro"] * d["Z_w_hydro"])
    rows.append(
        {
            "item": "vertical margin G_V: (Z_q - m u) as printed vs (Z_q + m u), z-down",
            "as_printed": margins[k].G_V_paper,
            "corrected": {
                "sign corrected, hydrodynamic derivatives": sign_only,
                "total derivatives incl. added mass and Munk": margins[k].G_V,
            },
            "note": "positive margin = stable, negative = unstable (the paper says 'non-zero = unstable'); "
            f"eigenvalue verdict: {'stable' if margins[k].eigen_stable else 'unstable'}",
        }
    )
    # 6: spiral radius
    sp = base.spiral[k]
    rows.append(
        {
            "item": "spiral radius R = m V^2/L vs R = V_h/|Omega| of the 6-DOF trim",
            "as_printed": sp.extra["paper_turn_radius_m"],
            "corrected": sp.turn_radius,
            "note": "m V^2/L ignores bank, V_h and added mass (physics.md §7)",
        }
    )
    # 7: range formula
    glide = base.glide[k]
    lift_to_drag = 1 / math.tan(abs(glide.flight_path_angle))
    paper_range = lift_to_drag * glide.speed**2 / (2 * v.gravity)
    m0 = abs(glide.control("net_buoyancy"))
    energy_range = PUMP_EFFICIENCY * RANGE_ENERGY_J * lift_to_drag / (m0 * v.gravity)
    rows.append(
        {
            "item": f"range R = (L/D) v^2/(2g) vs eta_p E (L/D)/(|m0| g) [m] (E = {RANGE_ENERGY_J / 1e6:g} MJ, "
            f"eta_p = {PUMP_EFFICIENCY:g} assumed)",
            "as_printed": paper_range,
            "corrected": energy_range,
            "note": "the paper's expression is a kinetic-energy glide of centimetres, not a mission range",
        }
    )
    # 2: rotation matrix
    angles_deg = (10.0, 20.0, 30.0)
    angles = tuple(math.radians(a) for a in angles_deg)
    r_paper = paper_rotation_matrix(*angles)
    r_true = np.array(rot_zyx(*angles))
    rows.append(
        {
            "item": f"rotation matrix at (phi, theta, psi) = {angles_deg} deg: ||R^T R - I||",
            "as_printed": float(np.linalg.norm(r_paper.T @ r_paper - np.eye(3))),
            "corrected": float(np.linalg.norm(r_true.T @ r_true - np.eye(3))),
            "note": "the printed matrix is not a rotation",
        }
    )
    # 10: restoring moment sixth row, evaluated with the model's mass properties at a rolled
    # attitude with the roll mass off-centre (y_g != 0)
    phi_deg, theta_deg, roll_deg = 20.0, -25.0, 30.0
    phi, theta, roll = math.radians(phi_deg), math.radians(theta_deg), math.radians(roll_deg)
    props = mass_properties(v, trim.control("net_buoyancy"), trim.controls.get("movable_mass_x"), roll)
    weight, buoy = float(props.mass) * v.gravity, v.water_density * v.gravity * float(props.displaced_volume)
    xgw = float(props.cg[0]) * weight - float(props.buoyancy_center[0]) * buoy
    ygw = float(props.cg[1]) * weight - float(props.buoyancy_center[1]) * buoy
    model_row = float(np.array(restoring_forces(v, props, phi, theta))[5, 0])
    rows.append(
        {
            "item": f"eq. 9 sixth row (yaw restoring) at phi = {phi_deg:g}, theta = {theta_deg:g} deg, "
            f"roll mass at {roll_deg:g} deg [N m]",
            "as_printed": xgw * math.cos(theta) * math.sin(phi) + ygw * math.sin(theta),
            "corrected": model_row,
            "note": "the model's g(eta) (physics.md §3); the printed row has the opposite sign (MSS 2013 fix)",
        }
    )
    # 8: level-flight linearisation point
    level = trim.x.copy()
    level[model.state_index("theta")] = 0.0
    level[model.state_index("u")] = OPERATING_SPEED
    level[model.state_index("w")] = 0.0
    f_level = model.residual(level, trim.u)
    rows.append(
        {
            "item": "linearising 'about steady forward speed 0.3 m/s' (u0 = 0.3, w0 = theta0 = 0): |F| [N, N m]",
            "as_printed": float(np.linalg.norm(f_level)),
            "corrected": float(np.linalg.norm(model.residual(trim.x, trim.u))),
            "note": "level flight is not an equilibrium of a buoyancy glider; we linearise at the glide",
        }
    )
    # 11: mass budget
    rows.append(
        {
            "item": f"mass budget: the paper's mass vs the displacement of its {v.hull.length:g} x "
            f"{v.hull.diameter:g} m spheroid [kg]",
            "as_printed": PAPER["mass_kg"][0],
            "corrected": float(hull_volume(v.hull)) * v.water_density,
            "note": "not a correction: the presets keep 40 kg and take the displaced volume from the mass budget "
            "(see assumptions)",
        }
    )
    # 9: Q = I
    rows.append(
        {
            "item": "LQR weights Q = I (mixed units) vs Bryson scaling: gain K [u, w, q, theta]",
            "as_printed": lqr_paper[k].K.ravel().tolist(),
            "corrected": lqr_bryson[k].K.ravel().tolist(),
            "note": "Bryson: Q_ii = 1/x_max^2, R = 1/delta_max^2 with the excursions of glider_casadi.stability",
        }
    )
    return rows


def sensitivity(
    models: dict[str, GliderModel],
    vehicles: dict[str, Vehicle],
    base_verdicts: dict[str, tuple[str, str]],
    quick: bool,
) -> list[dict[str, Any]]:
    """Re-evaluate each verdict with one assumed parameter (group) scaled by 1 -+ 30 %."""
    rows = []
    groups = list(SENSITIVITY.items())[:2] if quick else list(SENSITIVITY.items())
    for label, (names, gliders) in groups:
        for factor in (1 - SENSITIVITY_BAND, 1 + SENSITIVITY_BAND):
            params = {}
            for k, vehicle in vehicles.items():
                base_p = models[k].p
                changes = {n: base_p[models[k].param_index(n)] * factor for n in names if k in gliders}
                params[k] = models[k].parameters_of(with_changes(vehicle, **changes))
            try:
                metrics = pair_metrics(models, params)
                values = metrics.claim_values()
                verdicts = claim_verdicts(values)
                flips = [key for key in verdicts if verdicts[key][0] != base_verdicts[key][0]]
                rows.append(
                    {
                        "parameter": label,
                        "factor": factor,
                        "flipped": flips,
                        "values": values,
                        "verdicts": {k: v[0] for k, v in verdicts.items()},
                    }
                )
            except GliderError as exc:
                rows.append({"parameter": label, "factor": factor, "flipped": ["(trim failed)"], "error": str(exc)})
    return rows


def main(out_dir: str | Path = "results/paper", quick: bool = False) -> dict[str, Any]:
    """Run the study and write figures, report.md and results.json to ``out_dir``."""
    out_dir = Path(out_dir)
    results = run_study(out_dir, quick=quick)
    write_report(results, out_dir)
    (out_dir / "results.json").write_text(strict_json(results))
    print(
        f"wrote {out_dir / 'report.md'}, {out_dir / 'results.json'} and {len(results['figures'])} figures",
        file=sys.stderr,
    )
    return results


if __name__ == "__main__":  # pragma: no cover
    from studies import study_arguments

    out, quick = study_arguments("results/paper")
    main(out, quick=quick)
