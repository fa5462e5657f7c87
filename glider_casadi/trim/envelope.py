"""Straight-flight polar and the envelope of admissible wings-level glides."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import GliderError, TrimInfeasibleError
from glider_casadi.trim.solvers import _as_model, _parameters, _solvers
from glider_casadi.vehicle import Vehicle


# ----------------------------------------------------------------------------- polar and envelope
@dataclass(frozen=True)
class GlidePolar:
    """Straight-flight hydrodynamics over an angle-of-attack grid, per V^2 at one speed.

    alpha [rad]; lift, drag [N s^2/m^2]; moment [N s^2/m] about the CO including the Munk term;
    flight_path_angle [rad] of the steady glide at each alpha (negative for alpha > 0).
    """

    alpha: np.ndarray
    lift: np.ndarray
    drag: np.ndarray
    moment: np.ndarray
    flight_path_angle: np.ndarray


@synchronized
def glide_polar(
    model: GliderModel,
    controls: dict[str, float] | None = None,
    alphas: np.ndarray | None = None,
    p: np.ndarray | None = None,
    speed=None,
) -> GlidePolar:
    """Lift, drag and pitch moment per V^2 of straight flight (elevator as in ``controls``) at
    ``speed`` [m/s] (scalar or one per alpha; default the reference speed), which sets the
    Reynolds numbers."""
    solvers = _solvers(model)
    p = _parameters(model, p)
    a_max = model.value("max_angle_of_attack", p)
    alphas = np.linspace(-a_max, a_max, 241) if alphas is None else np.asarray(alphas, float)
    speed = model.value("reference_speed", p) if speed is None else speed
    speeds = np.broadcast_to(np.asarray(speed, float), alphas.shape)
    u = model.input_vector(**(controls or {}))
    forces, gamma = solvers.mapped("polar", len(alphas))(alphas[None, :], u, p, speeds[None, :])
    drag, lift, moment = np.array(forces)
    return GlidePolar(alphas, lift, drag, moment, np.array(gamma).ravel())


@dataclass(frozen=True)
class GlideEnvelope:
    """Admissible wings-level glides under the actuator limits.

    min_glide_angle [rad] (shallowest |gamma|, from (L/D)_max), max_lift_to_drag [-], and per
    angle of attack on the small-alpha branches (dives alpha > 0, climbs alpha < 0):
    alpha, flight_path_angle [rad], max_speed [m/s] of the fastest trim within the ballast range
    and the pitch actuator's range, and limited_by ('ballast', the pitch actuator, or 'none').
    """

    min_glide_angle: float
    max_lift_to_drag: float
    alpha_at_max_lift_to_drag: float
    alpha: np.ndarray
    flight_path_angle: np.ndarray
    max_speed: np.ndarray
    limited_by: tuple[str, ...]

    def speed_range(self, flight_path_angle: float) -> tuple[float, float]:
        """Admissible speed interval [m/s] at a flight-path angle (small-alpha branch), from the
        two trimmed samples around it: the smaller of their maximum speeds, and (0, 0) when
        either has no glide (never across an infeasible gap). :func:`max_glide_speed` gives the
        exact value at any angle."""
        branch = self._branch(flight_path_angle)
        if branch is None:
            return (0.0, 0.0)
        g, v = branch
        k = int(np.clip(np.searchsorted(g, flight_path_angle), 1, len(g) - 1))
        return (0.0, float(min(v[k - 1], v[k])))

    def _branch(self, gamma: float):
        sel = self.alpha > 0 if gamma < 0 else self.alpha < 0
        g, vmax = self.flight_path_angle[sel], self.max_speed[sel]
        if g.size == 0 or not (g.min() <= gamma <= g.max()):
            return None
        order = np.argsort(g)
        return g[order], vmax[order]


def _small_alpha_branch(polar: GlidePolar, dive: bool):
    """Indices of the small-|alpha| branch (from alpha = 0 to the best L/D) of dives or climbs."""
    ratio = np.abs(polar.lift) / np.maximum(polar.drag, 1e-300)
    idx = np.where(polar.alpha > 1e-6)[0] if dive else np.where(polar.alpha < -1e-6)[0][::-1]
    best = idx[np.argmax(ratio[idx])]
    stop = int(np.where(idx == best)[0][0])
    return idx[: stop + 1]


def _pitch_trim_x(model: GliderModel, state_x: np.ndarray, controls: dict[str, float], p) -> float | None:
    """Movable-mass x that zeroes the pitch moment at a given state (moment is affine in x)."""
    if "movable_mass_x" not in model.input_names:
        return None
    lo, hi = model.input_limits(p)["movable_mass_x"]
    m_lo = model.residual(state_x, model.input_vector(**{**controls, "movable_mass_x": lo}), p)[4]
    m_hi = model.residual(state_x, model.input_vector(**{**controls, "movable_mass_x": hi}), p)[4]
    if m_hi == m_lo:
        return None
    return lo + (hi - lo) * m_lo / (m_lo - m_hi)


def _check_elevator_can_trim(
    model: GliderModel, state_x: np.ndarray, controls: dict[str, float], p, gamma: float, speed: float
) -> None:
    """Raise TrimInfeasibleError when no elevator angle in range zeroes the pitch moment."""
    lo, hi = model.input_limits(p)["elevator"]
    m_lo = model.residual(state_x, model.input_vector(**{**controls, "elevator": lo}), p)[4]
    m_hi = model.residual(state_x, model.input_vector(**{**controls, "elevator": hi}), p)[4]
    if np.sign(m_lo) == np.sign(m_hi):
        raise TrimInfeasibleError(
            f"pitch trim at {math.degrees(gamma):.3f} deg and {speed:.4g} m/s needs an elevator beyond its "
            f"range [{math.degrees(lo):.3g}, {math.degrees(hi):.3g}] deg (the pitch moment keeps one sign "
            "over the whole range); move the sliding mass or free it"
        )


GOLDEN = (math.sqrt(5) - 1) / 2


def best_glide(
    model: GliderModel,
    controls: dict[str, float],
    p: np.ndarray,
    speed: float,
    dive: bool = True,
    polar: GlidePolar | None = None,
) -> tuple[float, float, float]:
    """The best glide of the straight-flight polar at ``speed`` [m/s] within max_angle_of_attack:
    (alpha [rad] of the largest L/D on the dive (alpha > 0) or climb side, the minimum glide
    angle |gamma| [rad],
    L/D max [-]); golden-section refined to 1e-12 rad from the polar's coarse maximum. The trim
    solvers and :func:`glide_envelope` both use it, so their minimum glide angles agree."""
    polar = glide_polar(model, controls, p=p, speed=speed) if polar is None else polar
    ratio = np.abs(polar.lift) / np.maximum(polar.drag, 1e-300)
    side = polar.alpha > 1e-9 if dive else polar.alpha < -1e-9
    i = int(np.argmax(np.where(side, ratio, -np.inf)))
    step = polar.alpha[1] - polar.alpha[0]
    lo, hi = polar.alpha[i] - step, polar.alpha[i] + step
    a_max = model.value("max_angle_of_attack", p)  # trims are bounded there: so is the best glide
    lo, hi = (max(lo, 1e-9), min(hi, a_max)) if dive else (max(lo, -a_max), min(hi, -1e-9))

    def lift_to_drag(a: float) -> float:
        local = glide_polar(model, controls, np.array([a]), p=p, speed=speed)
        return float(abs(local.lift[0]) / max(local.drag[0], 1e-300))

    a, b = lo + (1 - GOLDEN) * (hi - lo), lo + GOLDEN * (hi - lo)
    fa, fb = lift_to_drag(a), lift_to_drag(b)
    while hi - lo > 1e-12:
        if fa < fb:
            lo, a, fa = a, b, fb
            b = lo + GOLDEN * (hi - lo)
            fb = lift_to_drag(b)
        else:
            hi, b, fb = b, a, fa
            a = lo + (1 - GOLDEN) * (hi - lo)
            fa = lift_to_drag(a)
    alpha = 0.5 * (lo + hi)
    ld = lift_to_drag(alpha)
    return alpha, math.atan(1.0 / ld), ld


def max_glide_speed(
    model: GliderModel, flight_path_angle: float, p: np.ndarray | None = None, elevator: float = 0.0
) -> tuple[float, str]:
    """Fastest wings-level glide [m/s] at a flight-path angle within the ballast range and the
    pitch actuator's range (sliding mass, else elevator), and what limits it ('ballast', the
    pitch actuator's name, or 'none' when no glide exists there): found by trims at the limits,
    each verified, so no speed is claimed that the solver cannot trim."""
    from glider_casadi.trim.glide import solve_steady_glide  # the envelope sits below the glide solver

    model = _as_model(model)
    p = _parameters(model, p)
    held = {"elevator": elevator} if "elevator" in model.input_names and "movable_mass_x" in model.input_names else {}
    pitch = "movable_mass_x" if "movable_mass_x" in model.input_names else "elevator"
    limits = model.input_limits(p)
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
    angles of attack per side of the small-alpha branches the fastest glide from trims at the
    limits (:func:`max_glide_speed`); ``p``: parameter vector of another vehicle."""
    model = _as_model(vehicle_or_model)
    p = _parameters(model, p)
    controls = {"elevator": elevator} if "elevator" in model.input_names else {}
    speed = model.value("reference_speed", p)
    polar = glide_polar(model, controls, p=p, speed=speed)
    alpha_best, gamma_min, ld_max = best_glide(model, controls, p, speed, dive=True, polar=polar)
    alphas, gammas, vmax, limits = [], [], [], []
    for dive in (True, False):
        idx = _small_alpha_branch(polar, dive)
        idx = idx[np.linspace(0, len(idx) - 1, min(n_alpha, len(idx))).astype(int)]
        for i in idx:
            gamma = float(polar.flight_path_angle[i])
            if abs(gamma) < 1e-9:
                continue
            v, reason = max_glide_speed(model, gamma, p, elevator)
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
    )
