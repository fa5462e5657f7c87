"""Open-loop simulation case: SIM_TIME seconds from the perturbed reference glide at its constant
inputs, glider_casadi.simulate (CVODES, 0.1 s output grid) vs scipy ``solve_ivp`` LSODA and RK45
on model.f at the same rtol/atol, evaluated on the same grid (no Jacobian supplied).

Accuracy (reported only): largest deviation of the body velocities [m/s, rad/s] on the output
grid from a reference solution (DOP853 at REFERENCE_RTOL/REFERENCE_ATOL, computed once).
"""

from __future__ import annotations

from functools import partial

import numpy as np

import glider_casadi as gc
from benchmarks.harness import Accuracy, Candidate, Settings, case, compare
from benchmarks.problems import PRESETS, SIM_ATOL, SIM_RTOL, perturbed, preset, solve_ivp_model

SIM_TIME = 600.0  # [s]
SIM_DT = 0.1  # [s] output grid (and input hold) of glider_casadi.simulate
GRID = np.arange(round(SIM_TIME / SIM_DT) + 1) * SIM_DT  # [s] the same grid for solve_ivp's t_eval
REFERENCE_RTOL, REFERENCE_ATOL = 1e-13, 1e-15
DEVIATION = Accuracy(f"max abs(nu - nu_ref) [m/s, rad/s], ref DOP853 rtol {REFERENCE_RTOL:g}", None)


@case
def simulate(settings: Settings) -> list[dict]:
    """Open-loop simulation from the perturbed glide."""
    rows = []
    for name in PRESETS:
        p = preset(name)
        x0, u = perturbed(p.model, p.glide), p.glide.u
        nu_ref = solve_ivp_model(p.model, x0, u, SIM_TIME, "DOP853", REFERENCE_RTOL, REFERENCE_ATOL, t_eval=GRID).y.T[
            :, 6:
        ]

        def deviation(states: np.ndarray) -> float:
            """Largest deviation of the body velocities (rows: output times, columns: 12 states)."""
            return float(np.abs(states[:, 6:] - nu_ref).max())

        project = Candidate(
            "project",
            lambda: gc.simulate(p.model, x0, SIM_TIME, u=u, dt=SIM_DT, rtol=SIM_RTOL, atol=SIM_ATOL),
            lambda run, _: deviation(run.x),
        )
        baselines = [
            Candidate(
                f"solve_ivp-{method}",
                partial(solve_ivp_model, p.model, x0, u, SIM_TIME, method, t_eval=GRID),
                lambda sol, _: deviation(sol.y.T),
            )
            for method in ("LSODA", "RK45")
        ]
        rows += compare(f"simulate-{SIM_TIME:g}s [{name}]", settings, project, baselines, DEVIATION)
    return rows
