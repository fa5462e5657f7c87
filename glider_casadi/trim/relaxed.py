"""Starting points that may lie outside the actuator limits (never results): the square Newton
solve whose roots are accepted when converged inside the speed and angle box whatever the
actuators, and the wings-level glide at given targets solved that way.

A spiral's continuation starts from the glide at its longitudinal targets; at steep angles that
glide can need the pitch actuator beyond its rail (or more ballast) although the banked spiral
itself does not (the bank takes part of the pitch trim). The continuation then walks through
out-of-range intermediate steps; only the end point must lie within the limits, and that is
decided by the verification of the result like any other trim."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import GliderError
from glider_casadi.trim.check import CHECK_INSIDE
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.functions import trim_functions
from glider_casadi.trim.point import ANGLE_MAX, BETA_MAX, SPEED_BOUNDS
from glider_casadi.trim.request import general_glide_request
from glider_casadi.trim.solve import newton_fixed
from glider_casadi.trim.start import general_glide_starts


def relaxed_newton(
    model: GliderModel,
    kind: str,
    w0: np.ndarray,
    free: Sequence[int],
    rows: Sequence[int],
    p: np.ndarray,
    sin_gamma: float = 0.0,
    radius: float = 0.0,
    direction: float = 1.0,
) -> tuple[np.ndarray, bool, bool, np.ndarray]:
    """:func:`~glider_casadi.trim.solve.square_newton` with the actuator limits relaxed: (w, ok,
    inside, checked), ok for a finite converged root with speed, angle of attack, sideslip and
    attitude inside the solvers' box (the actuators anywhere), inside when the actuators are
    within their limits too (square_newton's ok)."""
    w0, fixed = newton_fixed(model, kind, w0, free, rows, p, sin_gamma, radius, direction)
    w, converged, (checked,) = trim_functions(model).kernel(kind, len(free)).solve_one(w0, fixed)
    inside = bool(converged and checked[CHECK_INSIDE] == 1.0)
    max_alpha = parameter_context(model, p).max_alpha
    ok = bool(
        converged
        and np.all(np.isfinite(w))
        and SPEED_BOUNDS[0] <= w[0] <= SPEED_BOUNDS[1]
        and abs(w[1]) <= max_alpha
        and abs(w[2]) <= BETA_MAX
        and abs(w[3]) <= ANGLE_MAX
        and abs(w[4]) <= ANGLE_MAX
    )
    return w, ok, inside and ok, checked


def relaxed_glide_start(
    model: GliderModel,
    p: np.ndarray,
    *,
    flight_path_angle: float | None,
    speed: float | None,
    given: dict[str, float],
    free: tuple[str, ...] | None = None,
) -> np.ndarray | None:
    """Steady variables [V, alpha, 0, 0, theta, 0, u] of the wings-level glide at the targets and
    held controls ``given`` with ``free`` (default: chosen as by a general glide) solved for,
    the actuators allowed beyond their limits; the small-alpha root first; None when the targets
    are no square glide problem or no start converges."""
    try:
        req = general_glide_request(
            model,
            p,
            flight_path_angle=flight_path_angle,
            speed=speed,
            pitch=None,
            given=given,
            free=free,
            moment_balance=True,
        )
    except GliderError:
        return None
    other = None
    for start in general_glide_starts(req):
        w, ok, _, _ = relaxed_newton(model, "glide", start, req.free_vars, req.rows, p, sin_gamma=req.sin_gamma)
        if ok and w[1] * req.sign > 0:  # (the small-alpha side: alpha > 0 in dives, < 0 in climbs)
            return w
        if ok and other is None:
            other = w
    return other
