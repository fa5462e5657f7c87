"""Step 2 of a trim, the start: initial guesses of the steady variables w from the polar
(inverse glides, at a given angle of attack, or small-angle), from the forward-glide scan,
and the pitch-trim estimates that refuse requests beyond the pitch actuator early."""

from __future__ import annotations

import math
from collections.abc import Set as AbstractSet

import numpy as np

from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import TrimInfeasibleError
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.functions import FORWARD_SCAN_FRACTIONS, trim_functions
from glider_casadi.trim.point import steady_state
from glider_casadi.trim.polar import best_glide, glide_polar, small_alpha_branch
from glider_casadi.trim.request import (
    NAIVE_ALPHA,
    GeneralGlideRequest,
    GlideRequest,
    check_limit,
    controls_dict,
    describe_controls,
)


def pitch_trim_x(model: GliderModel, state_x: np.ndarray, controls: dict[str, float], p) -> float | None:
    """Movable-mass x that zeroes the pitch moment at a given state (moment is affine in x)."""
    if "movable_mass_x" not in model.input_names:
        return None
    lo, hi = parameter_context(model, p).limits["movable_mass_x"]
    m_lo = model.residual(state_x, model.input_vector(**{**controls, "movable_mass_x": lo}), p)[4]
    m_hi = model.residual(state_x, model.input_vector(**{**controls, "movable_mass_x": hi}), p)[4]
    if m_hi == m_lo:
        return None
    return lo + (hi - lo) * m_lo / (m_lo - m_hi)


def check_elevator_can_trim(
    model: GliderModel, state_x: np.ndarray, controls: dict[str, float], p, gamma: float, speed: float
) -> None:
    """Raise TrimInfeasibleError when no elevator angle in range zeroes the pitch moment."""
    lo, hi = parameter_context(model, p).limits["elevator"]
    m_lo = model.residual(state_x, model.input_vector(**{**controls, "elevator": lo}), p)[4]
    m_hi = model.residual(state_x, model.input_vector(**{**controls, "elevator": hi}), p)[4]
    if np.sign(m_lo) == np.sign(m_hi):
        raise TrimInfeasibleError(
            f"pitch trim at {math.degrees(gamma):.3f} deg and {speed:.4g} m/s needs an elevator beyond its "
            f"range [{math.degrees(lo):.3g}, {math.degrees(hi):.3g}] deg (the pitch moment keeps one sign "
            "over the whole range); move the sliding mass or free it"
        )


COARSE_POLAR_POINTS = 25  # angle-of-attack points of the cheap first guess


def inverse_glide_guess(
    model: GliderModel,
    gamma: float,
    speed: float,
    controls: dict[str, float],
    free: AbstractSet[str],
    p: np.ndarray,
    coarse: bool = False,
) -> np.ndarray:
    """Polar-based initial guess for an inverse glide; raises TrimInfeasibleError outside the envelope.

    ``coarse``: a cheap guess from a 25-point polar without refinement (its infeasibility verdicts
    are provisional: the caller re-decides them on the exact polar)."""
    a_max = parameter_context(model, p).max_alpha
    alphas = np.linspace(-a_max, a_max, COARSE_POLAR_POINTS) if coarse else None
    polar = glide_polar(model, controls, alphas, p=p, speed=speed)
    dive = gamma < 0
    idx = small_alpha_branch(polar, dive)
    g_branch = polar.flight_path_angle[idx]
    gmin = float(np.min(np.abs(polar.flight_path_angle[idx])))
    if abs(gamma) < gmin and not coarse:  # decided on the exact best glide (as glide_envelope does)
        gmin = best_glide(model, controls, p, speed, dive=dive, polar=polar)[1]
    if abs(gamma) < gmin:
        raise TrimInfeasibleError(
            f"flight-path angle {math.degrees(gamma):.3f} deg is shallower than the minimum glide angle "
            f"{math.degrees(gmin):.3f} deg for this vehicle (hydrodynamically admissible: "
            f"|gamma| in [{math.degrees(gmin):.3f}, 85) deg; the ballast range and the "
            f"sliding-mass rail may restrict this further, see glide_envelope)"
        )
    order = np.argsort(g_branch)
    alpha = float(np.interp(gamma, g_branch[order], polar.alpha[idx][order]))
    if not coarse:  # bisection on the exact polar: |gamma| falls monotonically along the branch
        alpha = _branch_alpha(model, controls, p, speed, gamma, polar.alpha[idx], g_branch)
    return inverse_guess_at_alpha(model, gamma, speed, alpha, controls, free, p)


def inverse_guess_at_alpha(
    model: GliderModel,
    gamma: float,
    speed: float,
    alpha: float,
    controls: dict[str, float],
    free: AbstractSet[str],
    p: np.ndarray,
) -> np.ndarray:
    """Guess w of an inverse glide at a given angle of attack [rad] on the polar: net buoyancy from
    the force balance, sliding mass from the pitch moment; TrimInfeasibleError beyond the limits."""
    exact = glide_polar(model, controls, np.array([alpha]), p=p, speed=speed)
    force = math.hypot(exact.lift[0], exact.drag[0])
    g = parameter_context(model, p).gravity
    m0 = math.copysign(speed**2 * force / g, -gamma)
    theta = gamma + alpha
    guess_u = model.input_vector(**controls)
    if "net_buoyancy" in free:
        lo, hi = parameter_context(model, p).limits["net_buoyancy"]
        if not lo <= m0 <= hi:
            cap = hi if m0 > 0 else -lo
            vmax = math.sqrt(max(cap, 0) * g / force)
            raise TrimInfeasibleError(
                f"speed {speed:.4g} m/s at flight-path angle {math.degrees(gamma):.3f} deg needs net buoyancy "
                f"{m0:.4g} kg, outside the ballast range [{lo:.4g}, {hi:.4g}] kg; admissible speed at "
                f"this angle is at most {vmax:.4g} m/s"
            )
        guess_u[model.input_index("net_buoyancy")] = m0
    x = np.array(steady_state(speed, alpha, 0, 0, theta, 0)).ravel()
    if "movable_mass_x" in free and "elevator" not in free:
        xp = pitch_trim_x(model, x, controls_dict(model, guess_u), p)
        if xp is not None:
            check_limit(
                model, "movable_mass_x", xp, f"pitch trim at {math.degrees(gamma):.3f} deg and {speed:.4g} m/s", p
            )
            guess_u[model.input_index("movable_mass_x")] = xp
    if "elevator" in free and "movable_mass_x" not in free:
        check_elevator_can_trim(model, x, controls_dict(model, guess_u), p, gamma, speed)
    return np.concatenate([[speed, alpha, 0, 0, theta, 0], guess_u])


def _branch_alpha(
    model: GliderModel,
    controls: dict[str, float],
    p: np.ndarray,
    speed: float,
    gamma: float,
    alphas: np.ndarray,
    gammas: np.ndarray,
) -> float:
    """Angle of attack [rad] of the small-alpha branch where the straight-flight polar at ``speed``
    glides at ``gamma``: regula falsi (Illinois) between the branch samples (from alpha = 0 to
    the best L/D) that bracket it, or between the last sample and the exact best glide, to
    1e-13 rad (about five polar evaluations instead of the bisection's 35-45)."""

    def excess(a: float) -> float:  # |gamma(a)| - |gamma|: >= 0 towards alpha = 0, < 0 towards the best L/D
        return abs(float(glide_polar(model, controls, np.array([a]), p=p, speed=speed).flight_path_angle[0])) - abs(
            gamma
        )

    above = np.where(np.abs(gammas) >= abs(gamma))[0]  # samples steeper than the target
    below = np.where(np.abs(gammas) < abs(gamma))[0]
    if above.size == 0:
        return float(alphas[0])
    lo, f_lo = float(alphas[above[-1]]), float(abs(gammas[above[-1]]) - abs(gamma))
    if below.size:
        hi, f_hi = float(alphas[below[0]]), float(abs(gammas[below[0]]) - abs(gamma))
    else:
        hi = best_glide(model, controls, p, speed, dive=gamma < 0)[0]
        f_hi = excess(hi)
    # regula falsi with the Illinois modification (superlinear, the bracket always kept)
    side = 0
    for _ in range(80):
        if abs(hi - lo) <= 1e-13 or f_hi >= 0:
            break
        mid = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not min(lo, hi) < mid < max(lo, hi):
            mid = 0.5 * (lo + hi)
        f_mid = excess(mid)
        if abs(f_mid) <= 1e-15:
            return mid
        if f_mid > 0:
            lo, f_lo = mid, f_mid
            if side == 1:
                f_hi *= 0.5
            side = 1
        else:
            hi, f_hi = mid, f_mid
            if side == -1:
                f_lo *= 0.5
            side = -1
    return 0.5 * (lo + hi)


def forward_glide_guess(model: GliderModel, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Initial guess of a forward glide: the polar point whose pitch moment balances; raises
    TrimInfeasibleError when none does."""
    controls = controls_dict(model, u)
    m0 = controls["net_buoyancy"]
    if m0 == 0:
        raise TrimInfeasibleError(
            "net buoyancy 0 kg gives no steady glide (a buoyancy glider needs m0 != 0; positive dives, negative climbs)"
        )
    polar = glide_polar(model, controls, p=p)
    idx = small_alpha_branch(polar, dive=m0 > 0)
    speed = np.sqrt(abs(m0) * parameter_context(model, p).gravity / np.hypot(polar.lift[idx], polar.drag[idx]))
    for _ in range(2):  # the force per V^2 depends weakly on V through the Reynolds numbers
        at_speed = glide_polar(model, controls, polar.alpha[idx], p=p, speed=speed)
        speed = np.sqrt(abs(m0) * parameter_context(model, p).gravity / np.hypot(at_speed.lift, at_speed.drag))
    theta = polar.alpha[idx] + at_speed.flight_path_angle
    zeros = np.zeros_like(speed)
    w = np.vstack([speed, polar.alpha[idx], zeros, zeros, theta, zeros, np.tile(u[:, None], (1, len(idx)))])
    pitch = np.array(trim_functions(model).mapped("residual_raw", len(idx))(w, p))[4]
    crossing = np.where(np.sign(pitch[1:]) != np.sign(pitch[:-1]))[0]
    if not crossing.size:
        a_max = math.degrees(parameter_context(model, p).max_alpha)
        raise TrimInfeasibleError(
            f"no wings-level glide with {describe_controls(model, controls)}: the pitch moment does not balance at "
            f"any angle of attack up to the best L/D ({math.degrees(polar.alpha[idx[-1]]):.3g} deg, limit "
            f"max_angle_of_attack = {a_max:.3g} deg); move the sliding mass towards the glide direction "
            f"(it ranges {parameter_context(model, p).limits.get('movable_mass_x', 'fixed')})"
        )
    return w[:, int(crossing[0])]


def forward_glide_scan_guess(model: GliderModel, u: np.ndarray, p: np.ndarray) -> np.ndarray | None:
    """Cheap first guess of a forward glide from one call of the solvers' ``forward_scan``
    (straight glides at FORWARD_SCAN_FRACTIONS of the maximum angle of attack): the first sign change of the
    pitch moment before the best L/D, interpolated; None when there is none (the caller decides
    on the full polar, :func:`forward_glide_guess`)."""
    m0 = float(u[model.input_index("net_buoyancy")])
    if m0 == 0:
        return None
    speed, theta, pitch, ratio = trim_functions(model).forward_scan(u, p)[0].reshape(-1, 4).T
    branch = int(np.argmax(ratio)) + 1  # from alpha = 0 to the best L/D
    crossing = np.where(np.sign(pitch[1:branch]) != np.sign(pitch[: branch - 1]))[0]
    if not crossing.size or not np.isfinite(pitch[:branch]).all():
        return None
    k = int(crossing[0])
    share = pitch[k] / (pitch[k] - pitch[k + 1])
    a_max = parameter_context(model, p).max_alpha
    fraction = FORWARD_SCAN_FRACTIONS[k] + share * (FORWARD_SCAN_FRACTIONS[k + 1] - FORWARD_SCAN_FRACTIONS[k])
    alpha = math.copysign(a_max * fraction, m0)
    return np.concatenate(
        [
            [
                speed[k] + share * (speed[k + 1] - speed[k]),
                alpha,
                0,
                0,
                theta[k] + share * (theta[k + 1] - theta[k]),
                0,
            ],
            u,
        ]
    )


def naive_inverse_start(req: GlideRequest, gamma: float) -> np.ndarray:
    """Small-angle start: alpha = 2 deg towards the glide, theta = gamma + alpha, held controls."""
    alpha = math.copysign(NAIVE_ALPHA, -gamma)
    return np.concatenate([[req.speed, alpha, 0, 0, gamma + alpha, 0], req.u_ref])


GENERAL_START_ALPHAS_DEG = (2.0, 5.0, 0.5, 9.0)  # [deg] angles of attack of a general glide's starts

GENERAL_START_SPEED_FACTORS = (2.5, 5.0)  # the faster starts of a general glide with the speed free


def general_glide_starts(req: GeneralGlideRequest) -> list[np.ndarray]:
    """Small-angle starts of a general glide (:class:`GeneralGlideRequest`), in the order tried:
    alpha of GENERAL_START_ALPHAS_DEG towards the glide, the pitch given, or gamma + alpha, or
    25 deg steeper than alpha; the request's start speed and held controls. Where neither the
    flight-path angle nor the net buoyancy says whether the glide dives or climbs (e.g. speed and
    the sliding mass given), the starts of the other side follow; with the speed free, starts at
    GENERAL_START_SPEED_FACTORS times the start speed last."""
    starts = []
    pitch, gamma = req.pitch, req.flight_path_angle
    signs = [req.sign]
    if gamma is None and not req.given.get("net_buoyancy"):
        signs.append(-req.sign)
    plan = [(sign, alpha_deg, 1.0) for sign in signs for alpha_deg in GENERAL_START_ALPHAS_DEG]
    if 0 in req.free_vars:  # the speed free: faster starts too (from a slow one Newton can fall to V = 0)
        plan += [(req.sign, alpha_deg, factor) for factor in GENERAL_START_SPEED_FACTORS for alpha_deg in (2.0, 0.5)]
    for sign, alpha_deg, factor in plan:
        alpha0 = sign * math.radians(alpha_deg)
        theta0 = (
            pitch if pitch is not None else (gamma + alpha0 if gamma is not None else alpha0 - sign * math.radians(25))
        )
        starts.append(np.concatenate([[factor * req.start_speed, alpha0, 0, 0, theta0, 0], req.u_held]))
    return starts
