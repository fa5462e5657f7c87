"""The straight-flight polar of a vehicle and its best glide: the cheap model of wings-level
flight that the starts of glide trims (and the envelope) read."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.functions import trim_functions
from glider_casadi.trim.request import checked_parameters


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
    p = checked_parameters(model, p)
    if alphas is None and np.ndim(speed) == 0:  # the standard polar: cached per (p, controls, speed)
        key = (p.tobytes(), tuple(sorted((controls or {}).items())), None if speed is None else float(speed))
        cache = model.cache.setdefault("glide_polars", {})
        if key not in cache:
            if len(cache) > 256:
                cache.clear()
            a_max = parameter_context(model, p).max_alpha
            cache[key] = _polar(model, controls, np.linspace(-a_max, a_max, 241), p, speed, frozen=True)
        return cache[key]
    return _polar(model, controls, np.asarray(alphas, float), p, speed)


def _polar(model, controls, alphas, p, speed, frozen=False) -> GlidePolar:
    solvers = trim_functions(model)
    speed = parameter_context(model, p).reference_speed if speed is None else speed
    speeds = np.broadcast_to(np.asarray(speed, float), alphas.shape)
    u = model.input_vector(**(controls or {}))
    forces, gamma = solvers.mapped("polar", len(alphas))(alphas[None, :], u, p, speeds[None, :])
    drag, lift, moment = np.array(forces)
    polar = GlidePolar(alphas, lift, drag, moment, np.array(gamma).ravel())
    if frozen:  # (shared through the cache)
        for array in (polar.alpha, polar.lift, polar.drag, polar.moment, polar.flight_path_angle):
            array.setflags(write=False)
    return polar


def small_alpha_branch(polar: GlidePolar, dive: bool):
    """Indices of the small-|alpha| branch (from alpha = 0 to the best L/D) of dives or climbs."""
    ratio = np.abs(polar.lift) / np.maximum(polar.drag, 1e-300)
    idx = np.where(polar.alpha > 1e-6)[0] if dive else np.where(polar.alpha < -1e-6)[0][::-1]
    best = idx[np.argmax(ratio[idx])]
    stop = int(np.where(idx == best)[0][0])
    return idx[: stop + 1]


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
    solvers and :func:`glide_envelope` both use it, so their minimum glide angles agree.
    Cached per model by (p, controls, speed, side): sweeps ask it once per vehicle and speed."""
    key = (np.asarray(p, float).tobytes(), tuple(sorted(controls.items())), float(speed), bool(dive))
    cache = model.cache.setdefault("best_glides", {})
    if key not in cache:
        if len(cache) > 1024:
            cache.clear()
        cache[key] = _best_glide(model, controls, p, speed, dive, polar)
    return cache[key]


def _best_glide(model, controls, p, speed, dive, polar):
    polar = glide_polar(model, controls, p=p, speed=speed) if polar is None else polar
    ratio = np.abs(polar.lift) / np.maximum(polar.drag, 1e-300)
    side = polar.alpha > 1e-9 if dive else polar.alpha < -1e-9
    i = int(np.argmax(np.where(side, ratio, -np.inf)))
    step = polar.alpha[1] - polar.alpha[0]
    lo, hi = polar.alpha[i] - step, polar.alpha[i] + step
    a_max = parameter_context(model, p).max_alpha  # trims are bounded there: so is the best glide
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
