"""Dynamics of the seed-paper study: linear models, modes, margins and LQR at each glider's own
trim, the open- and closed-loop nonlinear simulations of the paper's Figs. 9-16 and the check
of the steady spirals by simulation (Fig. 19)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi import plotting
from glider_casadi.dynamics import GliderModel
from glider_casadi.linearize import linearize
from glider_casadi.simulate import lqr_law, simulate
from glider_casadi.stability import LqrDesign, bryson_weights, design_lqr, modes, paper_weights
from studies.paper_claims import GLIDERS, PERTURBATION, PairMetrics, circle_radius_from_track


def lqr_designs(base: PairMetrics) -> tuple[dict[str, LqrDesign], dict[str, LqrDesign]]:
    """Elevator LQR of each glider at its own trim: the paper's weights (Q = I, R = 1) and Bryson's."""
    lin = base.longitudinal
    paper = {k: design_lqr(lin[k], *paper_weights(lin[k])) for k in GLIDERS}
    bryson = {k: design_lqr(lin[k], *bryson_weights(lin[k])) for k in GLIDERS}
    return paper, bryson


def linear_results(
    models: dict[str, GliderModel],
    base: PairMetrics,
    lqr_paper: dict[str, LqrDesign],
    lqr_bryson: dict[str, LqrDesign],
) -> dict[str, Any]:
    """results.json's ``linear``: A, B, eigenvalues, modes, LQR gains and margins per glider."""
    out = {}
    for k in GLIDERS:
        lin, margins = base.longitudinal[k], base.margins[k]
        out[k] = {
            "state_names": list(lin.state_names),
            "input_names": list(lin.input_names),
            "A": lin.A.tolist(),
            "B": lin.B.tolist(),
            "eigenvalues": [[e.real, e.imag] for e in lin.eigenvalues()],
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
                "G_H": margins.G_H,
                "G_V": margins.G_V,
                "G_V_paper_form": margins.G_V_paper,
                "G_H_paper_form": margins.G_H_paper,
                "sway_yaw_routh": margins.sway_yaw_routh,
                "longitudinal_routh_stable": margins.longitudinal_routh,
                "lateral_routh_stable": margins.lateral_routh,
                "eigen_stable": margins.eigen_stable,
            },
        }
    return out


def simulations(
    out_dir: Path,
    models: dict[str, GliderModel],
    base: PairMetrics,
    lqr_paper: dict[str, LqrDesign],
    lqr_bryson: dict[str, LqrDesign],
    quick: bool,
) -> tuple[dict[str, Any], list[str]]:
    """Open loop from the rectangular trim with its controls (both gliders) and closed loop (both
    LQR designs) from each own trim plus ``PERTURBATION``; results.json's ``simulation`` and the
    figures of the paper's Figs. 9-16."""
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
    figures = []
    fig_no = {"u": (9, 10), "w": (11, 12), "q": (13, 14), "theta": (15, 16)}
    for state, (n_open, n_closed) in fig_no.items():
        figures.append(
            plotting.plot_state_history(
                out_dir / f"fig{n_open:02d}_open_loop_{state}.png",
                {f"{k} wing": open_runs[k] for k in GLIDERS},
                state,
                f"open loop from the rectangular trim, same controls (paper Fig. {n_open})",
            ).name
        )
        figures.append(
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
    results = {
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
    return results, figures


def spiral_check(
    out_dir: Path, models: dict[str, GliderModel], base: PairMetrics, quick: bool
) -> tuple[dict[str, Any], str]:
    """The equal-controls spirals simulated over half a turn (quick) or a turn: the radius of
    the simulated track against the trim's V_h/|Omega| and the paper's m V^2/L, and the state
    drift; with the spiral figure (paper Fig. 19)."""
    figure = plotting.plot_spirals(out_dir / "fig19_spiral.png", {f"{k} wing": base.spiral[k] for k in GLIDERS}).name
    check = {}
    for k in GLIDERS:
        sp = base.spiral[k]
        period = 2 * math.pi / abs(sp.yaw_rate)
        run = simulate(models[k], sp.x, period * (0.5 if quick else 1.0), u=sp.u, dt=period / (100 if quick else 400))
        check[k] = {
            "radius_from_simulated_track_m": circle_radius_from_track(run.state("N"), run.state("E")),
            "turn_radius_m": sp.turn_radius,
            "paper_formula_radius_m": sp.extra["paper_turn_radius_m"],
            "max_state_drift": float(np.max(np.abs(run.x[:, 6:12] - sp.x[6:12]))),
        }
    return check, figure
