"""The envelope of admissible wings-level glides, from trims at the actuator limits (each verified)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import GliderError, ModelError
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.glide import solve_steady_glide
from glider_casadi.trim.point import SPEED_BOUNDS
from glider_casadi.trim.polar import best_glide, glide_polar, small_alpha_branch
from glider_casadi.trim.request import as_model, check_arguments, checked_parameters
from glider_casadi.vehicle import Vehicle


@dataclass(frozen=True)
class GlideEnvelope:
    """Admissible wings-level glides under the actuator limits.

    min_glide_angle [rad] (shallowest |gamma|, from (L/D)_max), max_lift_to_drag [-], and per
    angle of attack on the small-alpha branches (dives alpha > 0, climbs alpha < 0):
    alpha, flight_path_angle [rad], max_speed [m/s] of the fastest trim within the ballast range
    and the pitch actuator's range, limited_by ('ballast', the pitch actuator, or 'none'), and
    min_speed [m/s] of the slowest trim (0 where the glide exists down to the solvers' lowest speed;
    above it where the lower Reynolds numbers of slower flight make the angle unreachable).
    """

    min_glide_angle: float
    max_lift_to_drag: float
    alpha_at_max_lift_to_drag: float
    alpha: np.ndarray
    flight_path_angle: np.ndarray
    max_speed: np.ndarray
    limited_by: tuple[str, ...]
    min_speed: np.ndarray | None = None

    def speed_range(self, flight_path_angle: float) -> tuple[float, float]:
        """Admissible speed interval [m/s] at a flight-path angle (small-alpha branch), from the
        two trimmed samples around it: the larger of their minimum speeds and the smaller of
        their maximum speeds, and (0, 0) when either has no glide (never across an infeasible
        gap). Both ends come from trims at the actual speed (its Reynolds numbers), as the
        solver's; :func:`max_glide_speed` and :func:`min_glide_speed` give the exact values at
        any angle."""
        branch = self._branch(flight_path_angle)
        if branch is None:
            return (0.0, 0.0)
        g, v, v_min = branch
        k = int(np.clip(np.searchsorted(g, flight_path_angle), 1, len(g) - 1))
        lo, hi = float(max(v_min[k - 1], v_min[k])), float(min(v[k - 1], v[k]))
        return (lo, hi) if hi > 0.0 and lo <= hi else (0.0, 0.0)

    def _branch(self, gamma: float):
        sel = self.alpha > 0 if gamma < 0 else self.alpha < 0
        g, vmax = self.flight_path_angle[sel], self.max_speed[sel]
        vmin = np.zeros_like(vmax) if self.min_speed is None else self.min_speed[sel]
        if g.size == 0 or not (g.min() <= gamma <= g.max()):
            return None
        order = np.argsort(g)
        return g[order], vmax[order], vmin[order]


MIN_SPEED_BISECTIONS = 10  # halvings of the bracket of the slowest glide (to ~1e-3 of the maximum speed)


def min_glide_speed(
    model: GliderModel,
    flight_path_angle: float,
    p: np.ndarray | None = None,
    elevator: float = 0.0,
    max_speed: float | None = None,
) -> float:
    """Slowest wings-level glide [m/s] at a flight-path angle (the held ``elevator`` and the
    actuator limits as :func:`max_glide_speed`; ``max_speed``: its value when known): 0 when the
    glide exists at the solvers' lowest speed SPEED_BOUNDS[0], else the feasible end of a
    bisection between there and the maximum speed, each end a verified trim at its own speed
    (Reynolds numbers); 0 also when no glide exists at this angle (then max_speed is 0)."""
    model = as_model(model)
    p = checked_parameters(model, p)
    if max_speed is None:
        max_speed = max_glide_speed(model, flight_path_angle, p, elevator)[0]
    held = {"elevator": elevator} if "elevator" in model.input_names and "movable_mass_x" in model.input_names else {}

    def glides(speed: float) -> bool:
        try:
            solve_steady_glide(model, flight_path_angle=flight_path_angle, speed=speed, p=p, **held)
        except GliderError:
            return False
        return True

    if max_speed <= 0.0 or glides(SPEED_BOUNDS[0]):
        return 0.0
    slow, fast = SPEED_BOUNDS[0], max_speed * (1 - 1e-9)
    if not glides(fast):
        return max_speed
    for _ in range(MIN_SPEED_BISECTIONS):
        mid = 0.5 * (slow + fast)
        slow, fast = (slow, mid) if glides(mid) else (mid, fast)
    return fast


def max_glide_speed(
    model: GliderModel, flight_path_angle: float, p: np.ndarray | None = None, elevator: float = 0.0
) -> tuple[float, str]:
    """Fastest wings-level glide [m/s] at a flight-path angle within the ballast range and the
    pitch actuator's range (sliding mass, else elevator), and what limits it ('ballast', the
    pitch actuator's name, or 'none' when no glide exists there): found by trims at the limits,
    each verified, so no speed is claimed that the solver cannot trim."""

    model = as_model(model)
    p = checked_parameters(model, p)
    held = {"elevator": elevator} if "elevator" in model.input_names and "movable_mass_x" in model.input_names else {}
    pitch = "movable_mass_x" if "movable_mass_x" in model.input_names else "elevator"
    limits = parameter_context(model, p).limits
    cap = limits["net_buoyancy"][1] if flight_path_angle < 0 else limits["net_buoyancy"][0]
    try:
        trim = solve_steady_glide(model, flight_path_angle=flight_path_angle, net_buoyancy=cap, p=p, **held)
        return trim.speed, "ballast"
    except GliderError:
        pass
    best = 0.0
    for end in limits[pitch]:
        try:
            trim = solve_steady_glide(model, flight_path_angle=flight_path_angle, p=p, **{**held, pitch: end})
            best = max(best, trim.speed)
        except GliderError:
            continue
    return (best, pitch) if best > 0 else (0.0, "none")


@synchronized
def glide_envelope(
    vehicle_or_model: Vehicle | GliderModel, elevator: float = 0.0, n_alpha: int = 60, p: np.ndarray | None = None
) -> GlideEnvelope:
    """Admissible flight-path angles and speeds of wings-level glides (elevator held) at the
    reference speed's Reynolds numbers: the best glide by :func:`best_glide`, and at ``n_alpha``
    flight-path angles per side of the small-alpha branches of that polar the fastest and the
    slowest glide from trims at their own speeds (:func:`max_glide_speed`,
    :func:`min_glide_speed`); ``p``: parameter vector of another vehicle.

    vehicle_or_model: a Vehicle or a built GliderModel; elevator [rad]: the held elevator."""
    model = as_model(vehicle_or_model)
    p = checked_parameters(model, p)
    if isinstance(n_alpha, bool) or not isinstance(n_alpha, (int, np.integer)) or not 2 <= n_alpha <= 10_000:
        raise ModelError(f"n_alpha must be an integer in [2, 10000], got {n_alpha!r:.40}")
    check_arguments({"elevator": elevator})
    controls = {"elevator": elevator} if "elevator" in model.input_names else {}
    speed = parameter_context(model, p).reference_speed
    polar = glide_polar(model, controls, p=p, speed=speed)
    alpha_best, gamma_min, ld_max = best_glide(model, controls, p, speed, dive=True, polar=polar)
    alphas, gammas, vmax, vmin, limits = [], [], [], [], []
    for dive in (True, False):
        idx = small_alpha_branch(polar, dive)
        idx = idx[np.linspace(0, len(idx) - 1, min(n_alpha, len(idx))).astype(int)]
        for i in idx:
            gamma = float(polar.flight_path_angle[i])
            if abs(gamma) < 1e-9:
                continue
            v, reason = max_glide_speed(model, gamma, p, elevator)
            vmin.append(min_glide_speed(model, gamma, p, elevator, max_speed=v))
            alphas.append(polar.alpha[i])
            gammas.append(gamma)
            vmax.append(v)
            limits.append(reason)
    return GlideEnvelope(
        min_glide_angle=gamma_min,
        max_lift_to_drag=ld_max,
        alpha_at_max_lift_to_drag=alpha_best,
        alpha=np.array(alphas),
        flight_path_angle=np.array(gammas),
        max_speed=np.array(vmax),
        limited_by=tuple(limits),
        min_speed=np.array(vmin),
    )
