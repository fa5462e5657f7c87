"""Straight-flight polar and the envelope of admissible wings-level glides."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import TrimInfeasibleError
from glider_casadi.vehicle import Vehicle
from glider_casadi.trim.point import steady_state
from glider_casadi.trim.solvers import _as_model, _parameters, _solvers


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
def glide_polar(model: GliderModel, controls: dict[str, float] | None = None,
                alphas: np.ndarray | None = None, p: np.ndarray | None = None, speed=None) -> GlidePolar:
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
    fm = solvers.mapped("polar", len(alphas))
    out = np.array(fm(alphas[None, :], u, p, speeds[None, :]))
    force_x, force_z, moment = out[0], out[2], out[4]
    drag = -(force_x * np.cos(alphas) + force_z * np.sin(alphas))
    lift = force_x * np.sin(alphas) - force_z * np.cos(alphas)
    gamma = np.arctan2(-drag, np.abs(lift)) * np.sign(np.where(lift == 0, 1.0, lift))
    return GlidePolar(alphas, lift, drag, moment, gamma)


@dataclass(frozen=True)
class GlideEnvelope:
    """Admissible wings-level glides under the actuator limits.

    min_glide_angle [rad] (shallowest |gamma|, from (L/D)_max), max_lift_to_drag [-], and per
    angle of attack on the small-alpha branches (dives alpha > 0, climbs alpha < 0):
    alpha, flight_path_angle [rad], max_speed [m/s] reachable with the ballast range and the
    movable-mass (or elevator-neutral) pitch trim, and limited_by ('ballast'/'movable mass').
    """

    min_glide_angle: float
    max_lift_to_drag: float
    alpha_at_max_lift_to_drag: float
    alpha: np.ndarray
    flight_path_angle: np.ndarray
    max_speed: np.ndarray
    limited_by: tuple[str, ...]

    def speed_range(self, flight_path_angle: float) -> tuple[float, float]:
        """Admissible speed interval [m/s] at a flight-path angle (small-alpha branch)."""
        branch = self._branch(flight_path_angle)
        if branch is None:
            return (0.0, 0.0)
        return (0.0, float(np.interp(flight_path_angle, *branch)))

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
    if dive:
        idx = np.where(polar.alpha > 1e-6)[0]
    else:
        idx = np.where(polar.alpha < -1e-6)[0][::-1]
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


def _check_elevator_can_trim(model: GliderModel, state_x: np.ndarray, controls: dict[str, float], p,
                             gamma: float, speed: float) -> None:
    """Raise TrimInfeasibleError when no elevator angle in range zeroes the pitch moment."""
    lo, hi = model.input_limits(p)["elevator"]
    m_lo = model.residual(state_x, model.input_vector(**{**controls, "elevator": lo}), p)[4]
    m_hi = model.residual(state_x, model.input_vector(**{**controls, "elevator": hi}), p)[4]
    if np.sign(m_lo) == np.sign(m_hi):
        raise TrimInfeasibleError(
            f"pitch trim at {math.degrees(gamma):.3f} deg and {speed:.4g} m/s needs an elevator beyond its "
            f"range [{math.degrees(lo):.3g}, {math.degrees(hi):.3g}] deg (the pitch moment keeps one sign "
            "over the whole range); move the sliding mass or free it")


@synchronized
def glide_envelope(vehicle_or_model: Vehicle | GliderModel, elevator: float = 0.0,
                   n_alpha: int = 120, p: np.ndarray | None = None) -> GlideEnvelope:
    """Admissible flight-path angles and speeds of wings-level glides (elevator held);
    ``p``: parameter vector of another vehicle with the model's structure."""
    model = _as_model(vehicle_or_model)
    p = _parameters(model, p)
    controls = {"elevator": elevator} if "elevator" in model.input_names else {}
    polar = glide_polar(model, controls, p=p)
    g = model.value("gravity", p)
    ratio = np.abs(polar.lift) / np.maximum(polar.drag, 1e-300)
    i_best = int(np.argmax(np.where(polar.alpha > 0, ratio, 0)))
    # refine the best L/D on a fine grid around the coarse maximum
    step = polar.alpha[1] - polar.alpha[0]
    fine = glide_polar(model, controls, np.linspace(polar.alpha[i_best] - step, polar.alpha[i_best] + step, 401), p=p)
    fine_ratio = np.abs(fine.lift) / np.maximum(fine.drag, 1e-300)
    j_best = int(np.argmax(fine_ratio))
    lo_b, hi_b = model.input_limits(p)["net_buoyancy"]
    alphas, gammas, vmax, limits = [], [], [], []
    for dive in (True, False):
        idx = _small_alpha_branch(polar, dive)
        idx = idx[np.linspace(0, len(idx) - 1, min(n_alpha, len(idx))).astype(int)]
        for i in idx:
            force = math.hypot(polar.lift[i], polar.drag[i])
            m0_cap = hi_b if dive else -lo_b
            v_ballast = math.sqrt(max(m0_cap, 0.0) * g / force)
            v_ok, reason = v_ballast, "ballast"
            if "movable_mass_x" in model.input_names:
                xlo, xhi = model.input_limits(p)["movable_mass_x"]
                speeds = np.linspace(v_ballast, 0.0, 25)[:-1]
                v_ok, reason = 0.0, "movable mass"
                for k, v in enumerate(speeds):
                    m0 = math.copysign(v**2 * force / g, 1.0 if dive else -1.0)
                    x = np.array(steady_state(v, polar.alpha[i], 0, 0, polar.alpha[i] + polar.flight_path_angle[i], 0)).ravel()
                    xp = _pitch_trim_x(model, x, {**controls, "net_buoyancy": m0}, p)
                    if xp is not None and xlo - 1e-12 <= xp <= xhi + 1e-12:
                        v_ok, reason = v, ("ballast" if k == 0 else "movable mass")
                        break
            alphas.append(polar.alpha[i])
            gammas.append(polar.flight_path_angle[i])
            vmax.append(v_ok)
            limits.append(reason)
    return GlideEnvelope(
        min_glide_angle=float(abs(fine.flight_path_angle[j_best])),
        max_lift_to_drag=float(fine_ratio[j_best]),
        alpha_at_max_lift_to_drag=float(fine.alpha[j_best]),
        alpha=np.array(alphas), flight_path_angle=np.array(gammas), max_speed=np.array(vmax),
        limited_by=tuple(limits),
    )
