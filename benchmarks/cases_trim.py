"""Trim cases: steady glides and spirals against scipy root-finders, python-control's
operating-point search and simulation to steady state.

Every result, project and baseline, is checked after every run against the scaled residual
bound RESIDUAL_TOL (``problems.TRIM_ACCURACY``). The project runs twice per case: the default
path (compiled trim kernels) and, labelled "interpreted", with ``compiled=False``. Cold
baselines start from the naive guess (``Preset.naive_w``), warm ones from the neighbouring trim
the project is warm-started with.
"""

from __future__ import annotations

import math

import numpy as np
from control import find_operating_point

import glider_casadi as gc
from benchmarks.harness import Candidate, Settings, case, compare
from benchmarks.problems import (
    FLIGHT_PATH_ANGLE,
    PRESETS,
    ROOT_XTOL,
    TRIM_ACCURACY,
    Preset,
    SteadyProblem,
    perturbed,
    preset,
    solve_ivp_model,
    w_of,
    x_of,
)
from glider_casadi.trim import RESIDUAL_TOL

GLIDE_ROWS = (0, 2, 4)  # surge, heave, pitch rows of F
ALL_ROWS = tuple(range(6))
ROLL_MASS_ANGLE = math.radians(20.0)  # forward spiral
NEIGHBOUR_ROLL_MASS_ANGLE = math.radians(19.0)  # its warm start
TURN_RADIUS = 25.0  # [m], inverse spiral (at FLIGHT_PATH_ANGLE, turning to starboard)
# states held (and derivatives not constrained) by python-control in a wings-level glide
GLIDE_HELD_STATES = ("N", "E", "D", "phi", "psi", "v", "p", "r")
GLIDE_FREE_STATES = ("theta", "u", "w", "q")
SETTLE_T_MAX = 3000.0  # [s] cap of the simulation to steady state
# the simulation stops at this fraction of RESIDUAL_TOL (the event is located approximately)
SETTLE_FRACTION = 0.9


def _fsolve_candidate(label: str, problem: SteadyProblem, w0: np.ndarray) -> Candidate:
    """fsolve on ``problem`` from the unknowns of w0."""
    z0 = w0[list(problem.free)]
    return Candidate(label, lambda: problem.fsolve(z0), lambda w, _: problem.accuracy(w))


@case
def glide_inverse(settings: Settings) -> list[dict]:
    """Inverse glide (flight-path angle and speed given): cold vs fsolve from the naive guess,
    warm (from the -26 deg glide) vs fsolve from that glide."""
    rows = []
    for name in PRESETS:
        p = preset(name)
        # unknowns alpha, theta and the pitch controls; speed held at the reference speed
        problem = SteadyProblem(
            p,
            p.naive_w(FLIGHT_PATH_ANGLE),
            p.indices(("alpha", "theta", *p.pitch_controls)),
            GLIDE_ROWS,
            flight_path_angle=FLIGHT_PATH_ANGLE,
        )
        for label, warm, baseline, w0 in (
            ("cold", None, "scipy-fsolve", problem.held),
            ("warm", p.neighbour_glide, "scipy-fsolve-warm", w_of(p.neighbour_glide)),
        ):
            for variant, model in p.variants():
                project = Candidate(
                    "project",
                    lambda: gc.solve_steady_glide(
                        model, flight_path_angle=FLIGHT_PATH_ANGLE, speed=p.speed, warm_start=warm
                    ),
                    lambda t, _: p.trim_accuracy(t, FLIGHT_PATH_ANGLE),
                )
                rows += compare(
                    f"glide-inverse-{label} [{variant}{name}]",
                    settings,
                    project,
                    [_fsolve_candidate(baseline, problem, w0)],
                    TRIM_ACCURACY,
                )
    return rows


@case
def glide_forward_warm(settings: Settings) -> list[dict]:
    """Forward glide (net buoyancy and movable mass of the -25 deg glide given; unknowns V,
    alpha, theta) warm-started from the -26 deg glide, vs fsolve from that glide."""
    rows = []
    for name in PRESETS:
        p = preset(name)
        u = p.model.input_vector(**p.pitch_controls)
        problem = SteadyProblem(p, np.concatenate([np.zeros(6), u]), p.indices(("speed", "alpha", "theta")), GLIDE_ROWS)
        for variant, model in p.variants():
            project = Candidate(
                "project",
                lambda: gc.solve_steady_glide(model, **p.pitch_controls, warm_start=p.neighbour_glide),
                lambda t, _: p.trim_accuracy(t),
            )
            rows += compare(
                f"glide-forward-warm [{variant}{name}]",
                settings,
                project,
                [_fsolve_candidate("scipy-fsolve-warm", problem, w_of(p.neighbour_glide))],
                TRIM_ACCURACY,
            )
    return rows


def _settle(p: Preset, x0: np.ndarray, u: np.ndarray) -> np.ndarray:
    """State reached by LSODA from x0 at inputs u when the scaled residual first falls below
    SETTLE_FRACTION * RESIDUAL_TOL, or at SETTLE_T_MAX [s]."""

    return solve_ivp_model(p.model, x0, u, SETTLE_T_MAX, "LSODA", events=_SettleEvent(p, u)).y[:, -1]


class _SettleEvent:
    """solve_ivp event: the scaled residual at inputs u crossing SETTLE_FRACTION * RESIDUAL_TOL
    downwards, terminal."""

    terminal = True
    direction = -1

    def __init__(self, p: Preset, u: np.ndarray):
        self.p, self.u = p, u

    def __call__(self, t: float, x: np.ndarray) -> float:
        return self.p.accuracy(x, self.u) - SETTLE_FRACTION * RESIDUAL_TOL


@case
def glide_forward_cold(settings: Settings) -> list[dict]:
    """Forward glide from scratch vs python-control ``find_operating_point`` (scipy root 'hybr'
    on model.f, free states theta, u, w, q, from the naive guess) and vs LSODA simulation from
    the perturbed -25 deg glide until the residual reaches the bound (cap SETTLE_T_MAX)."""
    rows = []
    for name in PRESETS:
        p = preset(name)
        u = p.model.input_vector(**p.pitch_controls)
        x_naive = x_of(p.naive_w(FLIGHT_PATH_ANGLE))
        held = [p.model.state_index(s) for s in GLIDE_HELD_STATES]
        free = [p.model.state_index(s) for s in GLIDE_FREE_STATES]
        inputs = list(range(len(u)))
        operating_point = Candidate(
            "python-control-find_operating_point",
            lambda: (
                find_operating_point(
                    p.iosys,
                    x_naive,
                    u,
                    ix=held,
                    iu=inputs,
                    idx=free,
                    root_kwargs={"tol": ROOT_XTOL},
                    return_result=True,
                ).states
            ),
            lambda x, _: p.accuracy(x, u),
        )
        x_perturbed = perturbed(p.model, p.glide)
        settle = Candidate(
            "solve_ivp-LSODA-steady-state", lambda: _settle(p, x_perturbed, u), lambda x, _: p.accuracy(x, u)
        )
        for variant, model in p.variants():
            project = Candidate(
                "project", lambda: gc.solve_steady_glide(model, **p.pitch_controls), lambda t, _: p.trim_accuracy(t)
            )
            rows += compare(
                f"glide-forward-cold [{variant}{name}]", settings, project, [operating_point, settle], TRIM_ACCURACY
            )
    return rows


@case
def spiral_forward_warm(settings: Settings) -> list[dict]:
    """Forward spiral (pitch controls of the -25 deg glide, roll mass 20 deg) warm-started from
    the 19 deg spiral vs fsolve from it on [V, alpha, beta, phi, theta, yaw_rate]."""
    rows = []
    for name in PRESETS:
        p = preset(name)
        controls = {**p.pitch_controls, "roll_mass_angle": ROLL_MASS_ANGLE}
        neighbour = gc.solve_steady_spiral(p.model, **p.pitch_controls, roll_mass_angle=NEIGHBOUR_ROLL_MASS_ANGLE)
        problem = SteadyProblem(
            p, np.concatenate([np.zeros(6), p.model.input_vector(**controls)]), tuple(range(6)), ALL_ROWS
        )
        for variant, model in p.variants():
            project = Candidate(
                "project",
                lambda: gc.solve_steady_spiral(model, **controls, warm_start=neighbour),
                lambda t, _: p.trim_accuracy(t),
            )
            rows += compare(
                f"spiral-forward-warm [{variant}{name}]",
                settings,
                project,
                [_fsolve_candidate("scipy-fsolve-warm", problem, w_of(neighbour))],
                TRIM_ACCURACY,
            )
    return rows


@case
def spiral_inverse(settings: Settings) -> list[dict]:
    """Inverse spiral (TURN_RADIUS to starboard at FLIGHT_PATH_ANGLE, net buoyancy of the -25 deg
    glide held; unknowns the six steady variables, movable mass and roll mass) vs fsolve on the
    spiral equations with the radius row, from the naive guess."""
    rows = []
    for name in PRESETS:
        p = preset(name)
        held = {"net_buoyancy": p.pitch_controls["net_buoyancy"]}
        problem = SteadyProblem(
            p,
            p.naive_w(FLIGHT_PATH_ANGLE, TURN_RADIUS, held),
            tuple(range(6)) + p.indices(("movable_mass_x", "roll_mass_angle")),
            ALL_ROWS,
            flight_path_angle=FLIGHT_PATH_ANGLE,
            turn_radius=TURN_RADIUS,
        )
        for variant, model in p.variants():
            project = Candidate(
                "project",
                lambda: gc.solve_steady_spiral(
                    model, turn_radius=TURN_RADIUS, flight_path_angle=FLIGHT_PATH_ANGLE, **held
                ),
                lambda t, _: p.trim_accuracy(t, FLIGHT_PATH_ANGLE, TURN_RADIUS),
            )
            rows += compare(
                f"spiral-inverse [{variant}{name}]",
                settings,
                project,
                [_fsolve_candidate("scipy-fsolve", problem, problem.held)],
                TRIM_ACCURACY,
            )
    return rows
