"""Step 4 of a trim, the verification: a steady motion is returned as a :class:`TrimPoint` only
after its scaled residual ||F|| (forces / (1/2 rho V^2 vol^(2/3)), moments / that times the
hull length) is below ``RESIDUAL_TOL``, its targets are met to ``SPEC_TOL`` and it lies within
the limits of p; the glide branch test and the parameter checks of a given trim."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

import numpy as np

from glider_casadi.arguments import model_argument
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.lifting_line import NEWTON_STEPS
from glider_casadi.lifting_line import RESIDUAL_TOLERANCE as LIFTING_LINE_TOLERANCE
from glider_casadi.ocean.local import local_net_buoyancy
from glider_casadi.trim.check import (
    CHECK_BRANCH,
    CHECK_H_SPEED,
    CHECK_INSIDE,
    CHECK_LIFT,
    CHECK_MASS,
    CHECK_NORM,
    CHECK_RESIDUAL,
    CHECK_SIN_GAMMA,
    CHECK_SINK,
    CHECK_X,
)
from glider_casadi.trim.circulation import circulation_residual, iterated_surfaces
from glider_casadi.trim.context import parameter_context, residual_scales
from glider_casadi.trim.functions import trim_functions
from glider_casadi.trim.point import MIN_YAW_RATE, RESIDUAL_TOL, SPEC_TOL, STEADY_NAMES, TrimPoint
from glider_casadi.trim.request import describe_controls

LATERAL_ROWS = (1, 3, 5)  # sway force, roll and yaw moments: zero by symmetry at a wings-level glide

# lateral offsets (metres) that make a vehicle laterally asymmetric
LATERAL_OFFSETS = (
    "mass.static_cg[1]",
    "mass.buoyancy_center[1]",
    "mass.ballast.position[1]",
    "mass.free_flooding_center[1]",
)


def _refuse_asymmetric_glide(model: GliderModel, p: np.ndarray, residual, unbalanced_rows: tuple[int, ...]) -> None:
    """TrimInfeasibleError when a glide's longitudinal rows hold (the solve converged) but its
    lateral rows do not: a wings-level glide does not exist for a laterally asymmetric vehicle
    (the message names its lateral offsets and the steady motion to ask for instead)."""
    longitudinal = [r for i, r in enumerate(residual) if i not in LATERAL_ROWS and i not in unbalanced_rows]
    lateral = [residual[i] for i in LATERAL_ROWS]
    if not (all(math.isfinite(r) for r in residual) and math.sqrt(sum(r * r for r in longitudinal)) <= RESIDUAL_TOL):
        return
    offsets = {n: float(p[model.param_index(n)]) for n in LATERAL_OFFSETS if n in model.param_names}
    nonzero = {n: v for n, v in offsets.items() if v != 0.0}
    raise TrimInfeasibleError(
        "no wings-level glide: the longitudinal balance holds but the sway, roll and yaw rows do not "
        f"(scaled residual {math.sqrt(sum(r * r for r in lateral)):.3g}); the vehicle is laterally asymmetric"
        + (f" ({', '.join(f'{n} = {v:.4g} m' for n, v in nonzero.items())})" if nonzero else "")
        + ": its steady flight is a turn, which the trims here (glides, and spirals continued from the glide "
        "of the same controls) do not reach yet; centre the offsets, or give the asymmetry as a roll-mass angle"
    )


def verified_trim(
    model: GliderModel,
    kind: str,
    w: np.ndarray,
    p: np.ndarray,
    status: str,
    iterations: int,
    t0: float,
    solver: str,
    extra: dict | None = None,
    targets: Mapping[str, float] | None = None,
    checked: np.ndarray | None = None,
    unbalanced_rows: tuple[int, ...] = (),
) -> TrimPoint:
    """Verify a steady motion and wrap it as a TrimPoint.

    Raises TrimFailedError if the scaled force residual exceeds RESIDUAL_TOL or a requested
    target (``flight_path_angle`` [rad], ``turn_radius`` [m], ``yaw_rate`` [rad/s], ``speed``
    [m/s], ``pitch`` [rad]) is missed by more than SPEC_TOL (relative), TrimInfeasibleError outside the limits.
    ``checked``: the check vector (CHECK_* layout) at (w, p) when already evaluated (Newton
    kernels). ``unbalanced_rows``: rows of F not imposed (the pitch moment, row 4, of a glide
    without moment balance); they are left out of the residual norm and reported in ``extra``."""
    if checked is None:
        checked = trim_functions(model).fast_check(w, p)[0]
    check = checked.tolist()
    values = w.tolist()
    extra = dict(extra) if extra else {}
    if kind == "spiral":  # the seed paper's R = m V^2 / L beside the true radius (theory §7; not valid)
        lift, mass = check[CHECK_LIFT], check[CHECK_MASS]
        extra = {"paper_turn_radius_m": mass * values[0] ** 2 / lift if lift != 0 else None, "lift_n": lift, **extra}
    norm = check[CHECK_NORM]
    if unbalanced_rows:
        res = check[CHECK_RESIDUAL]
        extra["unbalanced_residual"] = {int(i): res[i] for i in unbalanced_rows}
        norm = math.sqrt(sum(r * r for i, r in enumerate(res) if i not in unbalanced_rows))
    if not norm <= RESIDUAL_TOL:  # also NaN
        if kind == "glide":
            _refuse_asymmetric_glide(model, p, check[CHECK_RESIDUAL], unbalanced_rows)
        raise TrimFailedError(
            f"{kind} trim rejected: scaled residual {norm:.3g} exceeds {RESIDUAL_TOL:g} "
            f"(solver {solver}, status {status})",
            status=status,
            last_iterate=dict(zip(STEADY_NAMES + model.input_names, values, strict=True)),
        )
    if iterated_surfaces(model):  # the lifting line's unrolled iteration converged here?
        circulation = circulation_residual(model, checked[CHECK_X], w[6:], p)
        extra["lifting_line_residual"] = circulation
        if not circulation <= LIFTING_LINE_TOLERANCE:
            raise TrimFailedError(
                f"{kind} trim rejected: the lifting line's circulation residual {circulation:.3g} exceeds "
                f"{LIFTING_LINE_TOLERANCE:g} (C_l units) after its {NEWTON_STEPS} fixed iterations",
                status=status,
                last_iterate=dict(zip(STEADY_NAMES + model.input_names, values, strict=True)),
            )
    sink, h_speed, sin_gamma = check[CHECK_SINK], check[CHECK_H_SPEED], check[CHECK_SIN_GAMMA]
    speed, alpha, beta, phi, theta, yaw = values[:6]
    if kind == "spiral" and abs(yaw) < MIN_YAW_RATE:
        raise TrimInfeasibleError(
            f"these controls give no turn (yaw rate {yaw:.3g} rad/s): with the roll mass centred and the rudder "
            "neutral the steady motion is a straight glide; use a glide trim, or give a roll-mass angle or rudder"
        )
    radius = None if kind == "glide" else h_speed / abs(yaw)
    c = parameter_context(model, p)
    if c.local_water:  # the ballast setting is stated at the reference water: say what it gives here
        extra["local_net_buoyancy_kg"] = local_net_buoyancy(model, values[6:], p)
        extra["water_density_kg_m3"] = c.density
    controls = dict(zip(model.input_names, values[6:], strict=True))
    if check[CHECK_INSIDE] != 1.0:  # outside the solvers' box: within the limits (1e-9) all the same?
        outside = [
            n
            for n, v, a, b in zip(model.input_names, values[6:], c.lower_list, c.upper_list, strict=True)
            if not a - 1e-9 <= v <= b + 1e-9
        ]
        if outside or abs(alpha) > c.max_alpha + 1e-9:
            raise TrimInfeasibleError(
                f"{kind} trim rejected: it needs {describe_controls(model, controls)} at angle of attack "
                f"{math.degrees(alpha):.3g} deg, beyond the limits of this vehicle "
                f"({', '.join(outside) or 'max_angle_of_attack'} out of range)"
            )
    achieved = (
        {"flight_path_angle": sin_gamma, "turn_radius": radius, "yaw_rate": yaw, "speed": speed, "pitch": theta}
        if targets
        else None
    )
    for name, target in targets.items() if targets else ():
        value = achieved[name] if achieved else None
        goal = math.sin(target) if name == "flight_path_angle" else target
        if value is None or not abs(value - goal) <= SPEC_TOL * max(1.0, abs(goal)):
            raise TrimFailedError(
                f"{kind} trim rejected: {name} target {target:.6g} missed (got {value}) with solver {solver}, "
                f"status {status}",
                status=status,
                last_iterate=dict(zip(STEADY_NAMES + model.input_names, values, strict=True)),
            )
    return TrimPoint.of_dict(
        {
            "kind": kind,
            "vehicle_name": c.vehicle_name,
            "x": checked[CHECK_X].copy(),
            "u": w[6:].copy(),
            "input_names": model.input_names,
            "p": p,
            "speed": speed,
            "alpha": alpha,
            "beta": beta,
            "phi": phi,
            "theta": theta,
            "flight_path_angle": math.asin(max(-1.0, min(1.0, sin_gamma))),
            "yaw_rate": yaw,
            "turn_radius": radius,
            "horizontal_speed": h_speed,
            "sink_rate": sink,
            "controls": controls,
            "residual_norm": norm,
            "status": status,
            "iterations": iterations,
            "solve_time_s": time.perf_counter() - t0,
            "solver": solver,
            "extra": extra,
        }
    )


def on_small_alpha_branch(model: GliderModel, w: np.ndarray, p: np.ndarray, checked: np.ndarray | None = None) -> bool:
    """Whether a glide lies on the branch from zero lift to the best L/D (|gamma| falls as alpha
    moves away from the zero-lift angle on the straight-flight polar at its speed and controls),
    the branch the polar-based solves select; the other root of the same gamma is beyond the
    best L/D. ``checked``: the check vector at (w, p) when already evaluated."""
    if checked is None:
        checked = trim_functions(model).fast_check(w, p)[0]
    return bool(checked[CHECK_BRANCH] < 0.0)


def trim_residual_norm(model: GliderModel, trim: TrimPoint, p=None) -> float:
    """Scaled force residual of ``trim`` under parameter vector ``p`` (default ``trim.p``) [-]."""
    p = trim.p if p is None else model.check_p(p)
    scale = residual_scales(model, trim.speed, p)
    return float(np.linalg.norm(model.residual(trim.x, trim.u, p) / scale))


def parameters_of_trim(model: GliderModel, trim: TrimPoint, p=None, error=ModelError) -> np.ndarray:
    """The parameter vector to use at ``trim``: ``trim.p``, or ``p`` if it makes the trim's residual
    vanish too (scaled residual <= 10 RESIDUAL_TOL); otherwise raise ``error``."""
    model_argument(model, error=error)
    if not isinstance(trim, TrimPoint):
        raise error(f"expected a TrimPoint, got {type(trim).__name__}")
    if tuple(trim.input_names) != tuple(model.input_names) or trim.p.shape != model.p.shape:
        raise error(
            f"the trim's inputs and parameters do not match this model: trim of '{trim.vehicle_name}' has "
            f"inputs {trim.input_names} and {trim.p.size} parameters, the model of '{model.vehicle.name}' "
            f"{model.input_names} and {model.p.size}"
        )
    if p is None:
        return trim.p
    p = model.check_p(p)
    norm = trim_residual_norm(model, trim, p)
    if not norm <= 10 * RESIDUAL_TOL:
        raise error(
            f"p does not describe the vehicle this trim was solved for: its scaled residual under p is "
            f"{norm:.3g} (expected <= {10 * RESIDUAL_TOL:g}); omit p to use trim.p "
            f"({model.describe_vehicle(trim.p)})"
        )
    return p
