"""Steady glides and steady spirals of the full 6-DOF model (physics.md §6, §7).

A steady motion is parametrised by w = [V, alpha, beta, phi, theta, Omega, u], with
nu1 = V [ca cb, sb, sa cb] and nu2 = Omega R^T e3 (rotation about the inertial vertical),
and imposes the force residual F = 0 (M drops out). Wings-level glides are the special case
beta = phi = Omega = 0 with the longitudinal rows of F.

* Forward problems (controls given) are square and solved by Newton (CasADi ``rootfinder``)
  from an exact polar-based initial guess, with IPOPT as the fallback.
* Inverse problems (targets given, chosen controls free) are solved by IPOPT; held variables
  are fixed through their bounds, so one NLP per model serves every combination.

All solvers are built once per model and cached on ``model.cache``. A trim is returned only
after its scaled residual ||F|| (forces / (1/2 rho V^2 vol^(2/3)), moments / that times the
hull length) is below ``RESIDUAL_TOL``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.dynamics import INPUT_UNITS, GliderModel, build_model, mass_properties
from glider_casadi.errors import ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.frames import gravity_direction, rot_zyx
from glider_casadi.vehicle import Vehicle, with_parameters

RESIDUAL_TOL = 1e-9
SPEC_TOL = 1e-9
MIN_YAW_RATE = 1e-9  # [rad/s]: a "spiral" slower than this is a straight glide
STEADY_NAMES = ("speed", "alpha", "beta", "phi", "theta", "yaw_rate")
BETA_MAX = math.radians(20.0)
ANGLE_MAX = math.radians(80.0)
YAW_RATE_MAX = 2.0
SPEED_BOUNDS = (0.01, 5.0)
LONGITUDINAL_ROWS = (0, 2, 4)


@dataclass(frozen=True)
class TrimPoint:
    """A verified steady motion.

    x: 12-state vector (N = E = D = psi = 0); u: input vector (``input_names``); p: the model
    parameter vector the trim was solved with (``linearize``, ``stability_margins``, ``simulate``
    and ``lqr_law`` use it); vehicle_name names the parameters p changes; angles [rad],
    speeds [m/s], yaw_rate [rad/s], turn_radius [m] (None for a glide), controls by name (SI);
    residual_norm: scaled ||F||; status, iterations, solve_time_s of the solver that produced it.
    """

    kind: str
    vehicle_name: str
    x: np.ndarray
    u: np.ndarray
    input_names: tuple[str, ...]
    p: np.ndarray
    speed: float
    alpha: float
    beta: float
    phi: float
    theta: float
    flight_path_angle: float
    yaw_rate: float
    turn_radius: float | None
    horizontal_speed: float
    sink_rate: float
    controls: dict[str, float]
    residual_norm: float
    status: str
    iterations: int
    solve_time_s: float
    solver: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def depth_per_turn(self) -> float | None:
        """Depth descended per full turn [m] (None for a glide)."""
        if self.turn_radius is None or abs(self.yaw_rate) < MIN_YAW_RATE:
            return None
        return 2 * math.pi * self.sink_rate / abs(self.yaw_rate)

    def track(self, t) -> np.ndarray:
        """Position [N, E, D] [m] of the CO at times t [s] along the steady motion, starting
        at the origin with heading 0 (a helix for a spiral, a straight line for a glide)."""
        t = np.atleast_1d(np.asarray(t, float))
        v_ned = np.array(rot_zyx(self.phi, self.theta, 0.0) @ ca.DM(self.x[6:9])).ravel()
        z0 = v_ned[0] + 1j * v_ned[1]
        if abs(self.yaw_rate) < 1e-12:
            z = z0 * t
        else:
            z = z0 * (np.exp(1j * self.yaw_rate * t) - 1) / (1j * self.yaw_rate)
        return np.column_stack([z.real, z.imag, v_ned[2] * t])

    def control(self, name: str) -> float:
        """Control value by name; 0 for actuators the vehicle does not have (flaps, roll mass)."""
        return self.controls.get(name, 0.0)

    def to_json(self) -> dict[str, Any]:
        """The trim as JSON-ready data with the documented keys (angles in degrees)."""
        deg = math.degrees
        return {
            "status": self.status,
            "kind": self.kind,
            "vehicle": self.vehicle_name,
            "speed_m_s": self.speed,
            "alpha_deg": deg(self.alpha),
            "beta_deg": deg(self.beta),
            "phi_deg": deg(self.phi),
            "theta_deg": deg(self.theta),
            "flight_path_angle_deg": deg(self.flight_path_angle),
            "yaw_rate_rad_s": self.yaw_rate,
            "turn_radius_m": self.turn_radius,
            "horizontal_speed_m_s": self.horizontal_speed,
            "sink_rate_m_s": self.sink_rate,
            "net_buoyancy_kg": self.control("net_buoyancy"),
            "movable_mass_x_m": self.controls.get("movable_mass_x", None),
            "roll_mass_angle_deg": deg(self.control("roll_mass_angle")),
            "elevator_deg": deg(self.control("elevator")),
            "rudder_deg": deg(self.control("rudder")),
            "residual_norm": self.residual_norm,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "depth_per_turn_m": self.depth_per_turn,
            **self.extra,
        }


# ----------------------------------------------------------------------------- kinematics
def steady_state(speed, alpha, beta, phi, theta, yaw_rate):
    """12-state vector of a steady motion (position and heading zero) as a CasADi column."""
    nu1 = speed * ca.vertcat(ca.cos(alpha) * ca.cos(beta), ca.sin(beta), ca.sin(alpha) * ca.cos(beta))
    nu2 = yaw_rate * gravity_direction(phi, theta)
    return ca.vertcat(0, 0, 0, phi, theta, 0, nu1, nu2)


def sink_rate_of(x) -> Any:
    """Depth rate D_dot = -u s(theta) + v c(theta) s(phi) + w c(theta) c(phi) [m/s], positive down."""
    phi, theta, u, v, w = x[3], x[4], x[6], x[7], x[8]
    return -u * ca.sin(theta) + v * ca.cos(theta) * ca.sin(phi) + w * ca.cos(theta) * ca.cos(phi)


def _scales(model: GliderModel, speed: float, p: np.ndarray) -> np.ndarray:
    """Residual scale factors: forces by 1/2 rho V^2 vol^(2/3), moments by that times L."""
    rho = model.value("water_density", p)
    mass = model.value("mass.static_mass", p)
    if "mass.movable.mass" in model.param_names:
        mass += model.value("mass.movable.mass", p)
    force = 0.5 * rho * max(speed, 0.05) ** 2 * (mass / rho) ** (2 / 3)
    return np.array([force] * 3 + [force * model.value("hull.length", p)] * 3)


# ----------------------------------------------------------------------------- solvers (built once)
class _TrimSolvers:
    """CasADi functions and solvers of one model, built on first use."""

    def __init__(self, model: GliderModel):
        self.model = model
        nu = len(model.input_names)
        self.n_u = nu
        w = ca.SX.sym("w", 6 + nu)
        p = ca.SX.sym("p", len(model.param_names))
        scale = ca.SX.sym("scale", 6)
        target = ca.SX.sym("target", 2)  # [turn radius, direction]
        u_ref = ca.SX.sym("u_ref", nu)
        weight = ca.SX.sym("weight", nu)
        x = steady_state(*[w[i] for i in range(6)])
        u = w[6:]
        residual = model.F(x, u, p) / scale
        sink = sink_rate_of(x)
        speed = w[0]
        h_speed = ca.sqrt(ca.fmax(speed**2 - sink**2, 1e-12))
        self.x_of = ca.Function("steady_x", [w], [x])
        self.residual = ca.Function("steady_residual", [w, p, scale], [residual])
        self.derived = ca.Function("steady_derived", [w], [sink, h_speed, -sink / speed])
        objective = ca.sumsqr(weight * (u - u_ref))
        params = ca.vertcat(p, scale, target, u_ref, weight)
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-12,
                "ipopt.constr_viol_tol": 1e-12, "ipopt.max_iter": 300,
                "ipopt.fixed_variable_treatment": "make_parameter", "ipopt.sb": "yes"}
        glide_g = ca.vertcat(residual[list(LONGITUDINAL_ROWS)], -sink / speed)
        self.glide_nlp = ca.nlpsol("glide_trim", "ipopt",
                                   {"x": w, "p": params, "f": objective, "g": glide_g}, opts)
        radius_row = h_speed - target[0] * target[1] * w[5]
        spiral_g = ca.vertcat(residual, -sink / speed, radius_row)
        self.spiral_nlp = ca.nlpsol("spiral_trim", "ipopt",
                                    {"x": w, "p": params, "f": objective, "g": spiral_g}, opts)
        # Newton root-finders of the forward (square) problems: unknowns are the steady states
        ctrl = ca.SX.sym("ctrl", nu)
        fixed = ca.vertcat(p, scale, ctrl)
        s_glide = ca.SX.sym("s_glide", 3)  # V, alpha, theta
        w_glide = ca.vertcat(s_glide[0], s_glide[1], 0, 0, s_glide[2], 0, ctrl)
        r_glide = ca.Function("glide_forward_residual", [s_glide, fixed],
                              [self.residual(w_glide, p, scale)[list(LONGITUDINAL_ROWS)]])
        s_spiral = ca.SX.sym("s_spiral", 6)
        w_spiral = ca.vertcat(s_spiral, ctrl)
        r_spiral = ca.Function("spiral_forward_residual", [s_spiral, fixed],
                               [self.residual(w_spiral, p, scale)])
        newton = {"abstol": 1e-14, "max_iter": 60, "error_on_fail": False}
        self.glide_newton = ca.rootfinder("glide_newton", "newton", r_glide, newton)
        self.spiral_newton = ca.rootfinder("spiral_newton", "newton", r_spiral, newton)
        # Newton on the square inverse glide: unknowns alpha, theta and two free controls that
        # the selection matrix places in u (held controls in u_held); speed and sin(gamma) given
        z = ca.SX.sym("z_inverse", 4)
        v_given, sin_gamma = ca.SX.sym("v_given"), ca.SX.sym("sin_gamma")
        u_held, select = ca.SX.sym("u_held", nu), ca.SX.sym("select", nu, 2)
        w_inverse = ca.vertcat(v_given, z[0], 0, 0, z[1], 0, u_held + select @ z[2:4])
        x_inverse = steady_state(v_given, z[0], 0, 0, z[1], 0)
        r_inverse = ca.vertcat(self.residual(w_inverse, p, scale)[list(LONGITUDINAL_ROWS)],
                               -sink_rate_of(x_inverse) / v_given - sin_gamma)
        inverse_fixed = ca.vertcat(p, scale, v_given, sin_gamma, u_held, ca.vec(select))
        self.glide_inverse_newton = ca.rootfinder(
            "glide_inverse_newton", "newton", ca.Function("glide_inverse_residual", [z, inverse_fixed], [r_inverse]),
            newton)
        # hydrodynamic polar per V^2 of straight flight at speed V: body force and moment incl. Munk
        alpha = ca.SX.sym("alpha")
        v_polar = ca.SX.sym("v_polar")
        u_sym = ca.SX.sym("u_polar", nu)
        tau, cor, _, _ = model.terms(steady_state(v_polar, alpha, 0, 0, 0, 0), u_sym, p)
        self.polar = ca.Function("polar", [alpha, u_sym, p, v_polar], [(tau + cor) / v_polar**2])
        self.residual_raw = ca.Function("steady_residual_raw", [w, p], [model.F(x, u, p)])
        self._maps: dict[tuple[str, int], ca.Function] = {}

    def mapped(self, name: str, n: int) -> ca.Function:
        """``getattr(self, name).map(n)``, built once per size."""
        key = (name, n)
        if key not in self._maps:
            self._maps[key] = getattr(self, name).map(n)
        return self._maps[key]


def _solvers(model: GliderModel) -> _TrimSolvers:
    if "trim" not in model.cache:
        model.cache["trim"] = _TrimSolvers(model)
    return model.cache["trim"]


def _parameters(model: GliderModel, p) -> np.ndarray:
    """The parameter vector to solve with (default the model's), checked as a valid vehicle."""
    p = model.check_p(p)
    model.vehicle_at(p)  # validates the vehicle (cached per p)
    return p


def trim_residual_norm(model: GliderModel, trim: TrimPoint, p=None) -> float:
    """Scaled force residual of ``trim`` under parameter vector ``p`` (default ``trim.p``) [-]."""
    p = trim.p if p is None else model.check_p(p)
    scale = _scales(model, trim.speed, p)
    return float(np.linalg.norm(model.residual(trim.x, trim.u, p) / scale))


def parameters_of_trim(model: GliderModel, trim: TrimPoint, p=None, error=ModelError) -> np.ndarray:
    """The parameter vector to use at ``trim``: ``trim.p``, or ``p`` if it makes the trim's residual
    vanish too (scaled residual <= 10 RESIDUAL_TOL); otherwise raise ``error``."""
    if not isinstance(trim, TrimPoint):
        raise error(f"expected a TrimPoint, got {type(trim).__name__}")
    if tuple(trim.input_names) != tuple(model.input_names) or trim.p.shape != model.p.shape:
        raise error(f"the trim's inputs and parameters do not match this model: trim of '{trim.vehicle_name}' has "
                    f"inputs {trim.input_names} and {trim.p.size} parameters, the model of '{model.vehicle.name}' "
                    f"{model.input_names} and {model.p.size}")
    if p is None:
        return trim.p
    p = model.check_p(p)
    norm = trim_residual_norm(model, trim, p)
    if not norm <= 10 * RESIDUAL_TOL:
        raise error(f"p does not describe the vehicle this trim was solved for: its scaled residual under p is "
                    f"{norm:.3g} (expected <= {10 * RESIDUAL_TOL:g}); omit p to use trim.p "
                    f"({model.describe_vehicle(trim.p)})")
    return p


def _as_model(vehicle_or_model: Vehicle | GliderModel) -> GliderModel:
    if isinstance(vehicle_or_model, GliderModel):
        return vehicle_or_model
    if isinstance(vehicle_or_model, Vehicle):
        return build_model(vehicle_or_model)
    raise ModelError(f"expected a Vehicle or GliderModel, got {type(vehicle_or_model).__name__}")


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


# ----------------------------------------------------------------------------- helpers
def _check_limit(model: GliderModel, name: str, value: float, what: str, p: np.ndarray) -> None:
    lo, hi = model.input_limits(p)[name]
    if not lo - 1e-9 <= value <= hi + 1e-9:
        unit = "kg" if name == "net_buoyancy" else ("m" if name == "movable_mass_x" else "deg")
        conv = (lambda z: z) if unit != "deg" else math.degrees
        raise TrimInfeasibleError(
            f"{what} needs {name} = {conv(value):.4g} {unit}, outside the actuator range "
            f"[{conv(lo):.4g}, {conv(hi):.4g}] {unit}")


def _describe(model: GliderModel, controls: dict[str, float]) -> str:
    """Human-readable controls (angles in degrees)."""
    parts = []
    for name, value in controls.items():
        if name in ("roll_mass_angle", "elevator", "rudder"):
            parts.append(f"{name} = {math.degrees(value):.3g} deg")
        else:
            parts.append(f"{name} = {value:.4g} {'kg' if name == 'net_buoyancy' else 'm'}")
    return ", ".join(parts)


def _controls_dict(model: GliderModel, u: np.ndarray) -> dict[str, float]:
    return {name: float(u[i]) for i, name in enumerate(model.input_names)}


def _check_controls(model: GliderModel, controls: dict[str, float | None], p: np.ndarray) -> dict[str, float]:
    """Drop None entries; reject inputs the vehicle does not have and values out of range."""
    out = {}
    for name, value in controls.items():
        if value is None:
            continue
        if name not in model.input_names:
            if value == 0.0:
                continue
            raise ModelError(f"vehicle '{model.vehicle.name}' has no actuator '{name}' "
                             f"(inputs: {list(model.input_names)}), got {_describe(model, {name: value})}")
        if not math.isfinite(value):
            raise TrimInfeasibleError(f"{name} must be finite, got {value}")
        lo, hi = model.input_limits(p)[name]
        if not lo - 1e-9 <= value <= hi + 1e-9:
            angle = name in ("roll_mass_angle", "elevator", "rudder")
            conv, unit = (math.degrees, "deg") if angle else ((lambda z: z), INPUT_UNITS[name])
            raise TrimInfeasibleError(f"{name} = {conv(value):.4g} {unit} is outside the actuator range "
                                      f"[{conv(lo):.4g}, {conv(hi):.4g}] {unit}")
        out[name] = float(value)
    return out


def _finish(model: GliderModel, kind: str, w: np.ndarray, p: np.ndarray, status: str,
            iterations: int, t0: float, solver: str, extra: dict | None = None,
            targets: dict[str, float] | None = None) -> TrimPoint:
    """Verify a steady motion and wrap it as a TrimPoint.

    Raises TrimFailedError if the scaled force residual exceeds RESIDUAL_TOL or a requested
    target (``flight_path_angle`` [rad], ``turn_radius`` [m], ``yaw_rate`` [rad/s], ``speed``
    [m/s]) is missed by more than SPEC_TOL (relative)."""
    s = _solvers(model)
    scale = _scales(model, w[0], p)
    res = np.array(s.residual(w, p, scale)).ravel()
    norm = float(np.linalg.norm(res))
    if not np.all(np.isfinite(res)) or norm > RESIDUAL_TOL:
        raise TrimFailedError(
            f"{kind} trim rejected: scaled residual {norm:.3g} exceeds {RESIDUAL_TOL:g} "
            f"(solver {solver}, status {status})", status=status,
            last_iterate=dict(zip(STEADY_NAMES + model.input_names, map(float, w))))
    x = np.array(s.x_of(w)).ravel()
    sink, h_speed, sin_gamma = (float(v) for v in s.derived(w))
    yaw = float(w[5])
    if kind == "spiral" and abs(yaw) < MIN_YAW_RATE:
        raise TrimInfeasibleError(
            f"these controls give no turn (yaw rate {yaw:.3g} rad/s): with the roll mass centred and the rudder "
            "neutral the steady motion is a straight glide; use a glide trim, or give a roll-mass angle or rudder")
    radius = None if kind == "glide" else h_speed / abs(yaw)
    lo, hi = model.input_bounds(p)
    outside = [n for n, v, a, b in zip(model.input_names, w[6:], lo, hi) if not a - 1e-9 <= v <= b + 1e-9]
    a_max = model.value("max_angle_of_attack", p)
    if outside or abs(w[1]) > a_max + 1e-9:
        raise TrimInfeasibleError(
            f"{kind} trim rejected: it needs {_describe(model, _controls_dict(model, w[6:]))} at angle of attack "
            f"{math.degrees(w[1]):.3g} deg, beyond the limits of this vehicle "
            f"({', '.join(outside) or 'max_angle_of_attack'} out of range)")
    for name, target in (targets or {}).items():
        value = {"flight_path_angle": sin_gamma, "turn_radius": radius, "yaw_rate": yaw, "speed": float(w[0])}[name]
        goal = math.sin(target) if name == "flight_path_angle" else target
        if value is None or not abs(value - goal) <= SPEC_TOL * max(1.0, abs(goal)):
            raise TrimFailedError(
                f"{kind} trim rejected: {name} target {target:.6g} missed (got {value}) with solver {solver}, "
                f"status {status}", status=status,
                last_iterate=dict(zip(STEADY_NAMES + model.input_names, map(float, w))))
    u = np.array(w[6:], dtype=float)
    return TrimPoint(
        kind=kind, vehicle_name=model.describe_vehicle(p), x=x, u=u, input_names=model.input_names, p=p,
        speed=float(w[0]), alpha=float(w[1]), beta=float(w[2]), phi=float(w[3]), theta=float(w[4]),
        flight_path_angle=math.asin(max(-1.0, min(1.0, sin_gamma))), yaw_rate=yaw, turn_radius=radius,
        horizontal_speed=h_speed, sink_rate=sink, controls=_controls_dict(model, u),
        residual_norm=norm, status=status, iterations=iterations, solve_time_s=time.perf_counter() - t0,
        solver=solver, extra=extra or {},
    )


def _bounds(model: GliderModel, fixed: dict[int, float], kind: str, p: np.ndarray):
    """Variable bounds: fixed entries pinned, controls within actuator limits."""
    a_max = model.value("max_angle_of_attack", p)
    lbw = [SPEED_BOUNDS[0], -a_max, -BETA_MAX, -ANGLE_MAX, -ANGLE_MAX, -YAW_RATE_MAX]
    ubw = [SPEED_BOUNDS[1], a_max, BETA_MAX, ANGLE_MAX, ANGLE_MAX, YAW_RATE_MAX]
    limits = model.input_limits(p)
    for name in model.input_names:
        lo, hi = limits[name]
        lbw.append(lo)
        ubw.append(hi)
    if kind == "glide":
        for i in (2, 3, 5):
            fixed.setdefault(i, 0.0)
    for i, value in fixed.items():
        lbw[i] = ubw[i] = value
    return np.array(lbw), np.array(ubw)


def _ipopt(model: GliderModel, kind: str, w0: np.ndarray, fixed: dict[int, float], p: np.ndarray,
           gamma: float | None, radius: float | None, direction: float, u_ref: np.ndarray,
           weights: np.ndarray):
    s = _solvers(model)
    lbw, ubw = _bounds(model, dict(fixed), kind, p)
    w0 = np.clip(w0, lbw, ubw)
    scale = _scales(model, w0[0], p)
    params = np.concatenate([p, scale, [radius or 0.0, direction], u_ref, weights])
    n_f = 3 if kind == "glide" else 6
    lbg = np.zeros(n_f + 1 + (kind == "spiral"))
    ubg = lbg.copy()
    if gamma is None:
        lbg[n_f], ubg[n_f] = -np.inf, np.inf
    else:
        lbg[n_f] = ubg[n_f] = math.sin(gamma)
    if kind == "spiral" and radius is None:
        lbg[-1], ubg[-1] = -np.inf, np.inf
    nlp = s.glide_nlp if kind == "glide" else s.spiral_nlp
    sol = nlp(x0=w0, p=params, lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg)
    stats = nlp.stats()
    return np.array(sol["x"]).ravel(), stats.get("return_status", "unknown"), int(stats.get("iter_count", 0))


def _ipopt_or_fail(model, kind, *args, **kwargs):
    w, status, iters = _ipopt(model, kind, *args, **kwargs)
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        raise TrimFailedError(
            f"IPOPT did not find the {kind} trim: status {status} after {iters} iterations",
            status=status, last_iterate=dict(zip(STEADY_NAMES + model.input_names, map(float, w))))
    return w, status, iters


def _newton(model: GliderModel, kind: str, guess: np.ndarray, u: np.ndarray, p: np.ndarray):
    """Forward problem by Newton; returns (w, ok)."""
    s = _solvers(model)
    scale = _scales(model, guess[0], p)
    fixed = np.concatenate([p, scale, u])
    solver = s.glide_newton if kind == "glide" else s.spiral_newton
    sol = np.array(solver(guess, fixed)).ravel()
    ok = solver.stats().get("success", False) and np.all(np.isfinite(sol))
    if kind == "glide":
        w = np.concatenate([[sol[0], sol[1], 0, 0, sol[2], 0], u])
    else:
        w = np.concatenate([sol, u])
    return w, bool(ok and _inside(model, w, p))


def _newton_inverse_glide(model: GliderModel, w0: np.ndarray, free_index: list[int], gamma: float,
                          p: np.ndarray) -> tuple[np.ndarray, bool]:
    """Square inverse glide by Newton from w0 (speed and the held controls fixed at w0's);
    returns (w, ok) with ok only for a converged root inside the speed, angle and actuator box."""
    s = _solvers(model)
    n_u = len(model.input_names)
    select = np.zeros((n_u, 2))
    select[free_index, [0, 1]] = 1.0
    u_held = w0[6:].copy()
    u_held[free_index] = 0.0
    fixed = np.concatenate([p, _scales(model, w0[0], p), [w0[0], math.sin(gamma)], u_held, select.ravel(order="F")])
    z = np.array(s.glide_inverse_newton(np.concatenate([[w0[1], w0[4]], w0[6:][free_index]]), fixed)).ravel()
    w = w0.copy()
    w[1], w[4] = z[0], z[1]
    w[6:][free_index] = z[2:]
    ok = bool(s.glide_inverse_newton.stats().get("success", False) and np.all(np.isfinite(z)))
    return w, ok and _inside(model, w, p)


def _inside(model: GliderModel, w: np.ndarray, p: np.ndarray) -> bool:
    """Whether steady variables w lie in the solvers' box: speed, angles and actuator limits."""
    lo, hi = model.input_bounds(p)
    return bool(SPEED_BOUNDS[0] <= w[0] <= SPEED_BOUNDS[1] and abs(w[1]) <= model.value("max_angle_of_attack", p)
                and abs(w[2]) <= BETA_MAX and abs(w[3]) <= ANGLE_MAX and abs(w[4]) <= ANGLE_MAX
                and np.all(w[6:] >= lo - 1e-12) and np.all(w[6:] <= hi + 1e-12))


# ----------------------------------------------------------------------------- glide
def _w_of(trim: TrimPoint) -> np.ndarray:
    """Steady-motion variables [V, alpha, beta, phi, theta, Omega, u] of a trim."""
    return np.concatenate([[trim.speed, trim.alpha, trim.beta, trim.phi, trim.theta, trim.yaw_rate], trim.u])


def _glide_guess_inverse(model: GliderModel, gamma: float, speed: float, controls: dict[str, float],
                         free: set[str], p: np.ndarray) -> np.ndarray:
    """Exact-polar initial guess for an inverse glide; raises TrimInfeasibleError outside the envelope."""
    polar = glide_polar(model, controls, p=p, speed=speed)
    dive = gamma < 0
    idx = _small_alpha_branch(polar, dive)
    g_branch = polar.flight_path_angle[idx]
    gmin = float(np.min(np.abs(polar.flight_path_angle[idx])))
    if abs(gamma) < gmin:
        raise TrimInfeasibleError(
            f"flight-path angle {math.degrees(gamma):.3f} deg is shallower than the minimum glide angle "
            f"{math.degrees(gmin):.3f} deg for this vehicle (hydrodynamically admissible: |gamma| in [{math.degrees(gmin):.3f}, 85) deg; the ballast range and the "
            f"sliding-mass rail may restrict this further, see glide_envelope)")
    order = np.argsort(g_branch)
    alpha = float(np.interp(gamma, g_branch[order], polar.alpha[idx][order]))
    # refine alpha on the exact polar (Newton on gamma(alpha) from the interpolated value)
    for _ in range(4):
        local = glide_polar(model, controls, np.array([alpha - 1e-6, alpha, alpha + 1e-6]), p=p, speed=speed)
        slope = (local.flight_path_angle[2] - local.flight_path_angle[0]) / 2e-6
        if slope == 0:
            break
        alpha -= (local.flight_path_angle[1] - gamma) / slope
    exact = glide_polar(model, controls, np.array([alpha]), p=p, speed=speed)
    force = math.hypot(exact.lift[0], exact.drag[0])
    g = model.value("gravity", p)
    m0 = math.copysign(speed**2 * force / g, -gamma)
    theta = gamma + alpha
    guess_u = model.input_vector(**controls)
    if "net_buoyancy" in free:
        lo, hi = model.input_limits(p)["net_buoyancy"]
        if not lo <= m0 <= hi:
            cap = hi if m0 > 0 else -lo
            vmax = math.sqrt(max(cap, 0) * g / force)
            raise TrimInfeasibleError(
                f"speed {speed:.4g} m/s at flight-path angle {math.degrees(gamma):.3f} deg needs net buoyancy "
                f"{m0:.4g} kg, outside the ballast range [{lo:.4g}, {hi:.4g}] kg; admissible speed at "
                f"this angle is at most {vmax:.4g} m/s")
        guess_u[model.input_index("net_buoyancy")] = m0
    x = np.array(steady_state(speed, alpha, 0, 0, theta, 0)).ravel()
    if "movable_mass_x" in free and "elevator" not in free:
        xp = _pitch_trim_x(model, x, _controls_dict(model, guess_u), p)
        if xp is not None:
            _check_limit(model, "movable_mass_x", xp,
                         f"pitch trim at {math.degrees(gamma):.3f} deg and {speed:.4g} m/s", p)
            guess_u[model.input_index("movable_mass_x")] = xp
    if "elevator" in free and "movable_mass_x" not in free:
        _check_elevator_can_trim(model, x, _controls_dict(model, guess_u), p, gamma, speed)
    return np.concatenate([[speed, alpha, 0, 0, theta, 0], guess_u])


def _glide_guess_forward(model: GliderModel, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Initial guess of a forward glide: the polar point whose pitch moment balances."""
    controls = _controls_dict(model, u)
    m0 = controls["net_buoyancy"]
    if m0 == 0:
        raise TrimInfeasibleError("net buoyancy 0 kg gives no steady glide (a buoyancy glider needs "
                                  "m0 != 0; positive dives, negative climbs)")
    polar = glide_polar(model, controls, p=p)
    idx = _small_alpha_branch(polar, dive=m0 > 0)
    speed = np.sqrt(abs(m0) * model.value("gravity", p) / np.hypot(polar.lift[idx], polar.drag[idx]))
    for _ in range(2):  # the force per V^2 depends weakly on V through the Reynolds numbers
        at_speed = glide_polar(model, controls, polar.alpha[idx], p=p, speed=speed)
        speed = np.sqrt(abs(m0) * model.value("gravity", p) / np.hypot(at_speed.lift, at_speed.drag))
    theta = polar.alpha[idx] + at_speed.flight_path_angle
    zeros = np.zeros_like(speed)
    w = np.vstack([speed, polar.alpha[idx], zeros, zeros, theta, zeros, np.tile(u[:, None], (1, len(idx)))])
    pitch = np.array(_solvers(model).mapped("residual_raw", len(idx))(w, p))[4]
    crossing = np.where(np.sign(pitch[1:]) != np.sign(pitch[:-1]))[0]
    if not crossing.size:
        a_max = math.degrees(model.value("max_angle_of_attack", p))
        raise TrimInfeasibleError(
            f"no wings-level glide with {_describe(model, controls)}: the pitch moment does not balance at "
            f"any angle of attack up to the best L/D ({math.degrees(polar.alpha[idx[-1]]):.3g} deg, limit "
            f"max_angle_of_attack = {a_max:.3g} deg); move the sliding mass towards the glide direction "
            f"(it ranges {model.input_limits(p).get('movable_mass_x', 'fixed')})")
    return w[:, int(crossing[0])]


def solve_steady_glide(
    vehicle_or_model: Vehicle | GliderModel,
    *,
    flight_path_angle: float | None = None,
    speed: float | None = None,
    net_buoyancy: float | None = None,
    movable_mass_x: float | None = None,
    elevator: float | None = None,
    free: tuple[str, ...] | None = None,
    p: np.ndarray | None = None,
    warm_start: TrimPoint | None = None,
) -> TrimPoint:
    """Wings-level steady glide of the full 6-DOF model (physics.md §6).

    Inverse: give ``flight_path_angle`` [rad, negative descending] and ``speed`` [m/s]; the
    controls in ``free`` are solved for (default: net buoyancy and movable-mass position, or
    net buoyancy and elevator for a vehicle without a sliding mass); the other controls are held
    at the given or nominal values. With more free controls than needed, the solution closest to
    the nominal controls (scaled by their ranges) is returned.
    Forward: give ``net_buoyancy`` [kg] (and optionally ``movable_mass_x`` [m], ``elevator`` [rad])
    and no targets; returns the glide they produce.
    ``p``: parameter vector of another vehicle with the model's structure (sweeps);
    ``warm_start``: a nearby glide used as the initial guess instead of the polar.

    Raises
    ------
    TrimInfeasibleError
        Outside the envelope (angle shallower than the minimum glide angle, speed beyond the
        ballast range, pitch trim beyond the movable-mass rail), with the admissible range.
    TrimFailedError
        Solver failure (status and last iterate attached) or residual above tolerance.
    """
    t0 = time.perf_counter()
    model = _as_model(vehicle_or_model)
    p = _parameters(model, p)
    given = _check_controls(model, {"net_buoyancy": net_buoyancy, "movable_mass_x": movable_mass_x,
                                     "elevator": elevator}, p)
    inverse = flight_path_angle is not None or speed is not None
    if inverse:
        if flight_path_angle is None or speed is None:
            shown = None if flight_path_angle is None else f"{math.degrees(flight_path_angle):.4g} deg"
            raise TrimInfeasibleError("an inverse glide needs both flight_path_angle and speed, got "
                                      f"flight_path_angle={shown}, speed={speed}")
        if not SPEED_BOUNDS[0] <= speed <= SPEED_BOUNDS[1]:
            raise TrimInfeasibleError(f"speed must be in [{SPEED_BOUNDS[0]}, {SPEED_BOUNDS[1]}] m/s, got {speed}")
        if not 0 < abs(flight_path_angle) < math.radians(85):
            raise TrimInfeasibleError(
                f"flight-path angle must be nonzero and steeper than 0 but below 85 deg in magnitude "
                f"(a buoyancy glider has no level steady flight), got {math.degrees(flight_path_angle):.3g} deg")
        if free is None:
            second = "movable_mass_x" if "movable_mass_x" in model.input_names else "elevator"
            free = tuple(n for n in ("net_buoyancy", second) if n in model.input_names and n not in given)
        free_set = set(free)
        for name in free_set:
            if name not in ("net_buoyancy", "movable_mass_x", "elevator") or name not in model.input_names:
                raise ModelError(f"free controls of a glide must be among the vehicle's "
                                 f"{[n for n in ('net_buoyancy', 'movable_mass_x', 'elevator') if n in model.input_names]}, got {name!r}")
        if len(free_set) < 2:
            raise TrimInfeasibleError(
                f"an inverse glide with flight path and speed given needs two free controls, got {sorted(free_set)}: "
                "do not hold both the sliding mass and the elevator (free=('net_buoyancy', 'elevator') or "
                "CLI --free net_buoyancy,elevator)")
        held = {k: v for k, v in given.items() if k not in free_set}
        w0 = (_w_of(warm_start) if warm_start is not None
              else _glide_guess_inverse(model, flight_path_angle, speed, held, free_set, p))
        fixed = {0: speed}
        for i, name in enumerate(model.input_names):
            if name not in free_set:
                fixed[6 + i] = model.input_vector(**held)[i]
        limits = model.input_limits(p)
        u_ref = model.input_vector(**held)
        weights = np.array([1.0 / max(limits[n][1] - limits[n][0], 1e-9) for n in model.input_names])
        targets = {"flight_path_angle": flight_path_angle, "speed": speed}
        if len(free_set) == 2:  # square: Newton, IPOPT only if it leaves the admissible box
            free_index = [model.input_index(n) for n in sorted(free_set)]
            start = np.concatenate([[speed], w0[1:6], u_ref])  # the target speed, the held controls
            start[6:][free_index] = w0[6:][free_index]
            w, ok = _newton_inverse_glide(model, start, free_index, flight_path_angle, p)
            if ok:
                return _finish(model, "glide", w, p, "Newton_Converged", 0, t0, "newton", targets=targets)
        w, status, iters = _ipopt_or_fail(model, "glide", w0, fixed, p, flight_path_angle, None, 1.0, u_ref, weights)
        return _finish(model, "glide", w, p, status, iters, t0, "ipopt", targets=targets)
    if "net_buoyancy" not in given:
        raise TrimInfeasibleError("a glide needs either (flight_path_angle, speed) or net_buoyancy, got neither")
    u = model.input_vector(**given)
    w0 = _glide_guess_forward(model, u, p) if warm_start is None else np.concatenate([_w_of(warm_start)[:6], u])
    w, ok = _newton(model, "glide", w0[[0, 1, 4]], u, p)
    if not ok and warm_start is not None:
        w0 = _glide_guess_forward(model, u, p)
        w, ok = _newton(model, "glide", w0[[0, 1, 4]], u, p)
    status, iters, solver = "Newton_Converged", 0, "newton"
    if not ok:
        fixed = {6 + i: u[i] for i in range(len(u))}
        w, status, iters = _ipopt_or_fail(model, "glide", w0, fixed, p, None, None, 1.0, u, np.zeros(len(u)))
        solver = "ipopt"
    return _finish(model, "glide", w, p, status, iters, t0, solver)


# ----------------------------------------------------------------------------- spiral
def _continue_spiral(model: GliderModel, w_start: np.ndarray, u_target: np.ndarray, p: np.ndarray,
                     steps: int = 12) -> tuple[np.ndarray, int]:
    """Newton continuation from a steady motion at w_start's controls to u_target."""
    w = w_start.copy()
    u0 = w_start[6:].copy()
    total = 0
    for k in range(1, steps + 1):
        u = u0 + (u_target - u0) * k / steps
        w_new, ok = _newton(model, "spiral", w[:6], u, p)
        total += 1
        if not ok:
            fixed = {6 + i: u[i] for i in range(len(u))}
            w_new, status, _ = _ipopt(model, "spiral", np.concatenate([w[:6], u]), fixed, p, None, None,
                                      1.0, u, np.zeros(len(u)))
            if status == "Infeasible_Problem_Detected":
                last = _controls_dict(model, u0 + (u_target - u0) * (k - 1) / steps)
                raise TrimInfeasibleError(
                    f"no steady spiral exists for {_describe(model, _controls_dict(model, u))}: the spiral "
                    f"branch ends (speed falls, alpha rises towards stall) between "
                    f"{_describe(model, last)} and that; admissible inputs stop near the former")
            if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
                raise TrimFailedError(
                    f"spiral continuation failed at step {k}/{steps} towards "
                    f"{_controls_dict(model, u_target)}: IPOPT status {status}", status=status,
                    last_iterate=dict(zip(STEADY_NAMES + model.input_names, map(float, w_new))))
        w = w_new
    return w, total


def solve_steady_spiral(
    vehicle_or_model: Vehicle | GliderModel,
    *,
    net_buoyancy: float | None = None,
    movable_mass_x: float | None = None,
    roll_mass_angle: float | None = None,
    rudder: float | None = None,
    elevator: float | None = None,
    turn_radius: float | None = None,
    yaw_rate: float | None = None,
    flight_path_angle: float | None = None,
    speed: float | None = None,
    direction: int = 1,
    p: np.ndarray | None = None,
    warm_start: TrimPoint | None = None,
) -> TrimPoint:
    """Steady spiral (helix about the vertical) of the full 6-DOF model (physics.md §7).

    Forward: give ``net_buoyancy`` and the turn inputs (``roll_mass_angle`` [rad] and/or
    ``rudder`` [rad]; optionally ``movable_mass_x`` [m], ``elevator``); solved by Newton
    continuation from the glide with the same buoyancy.
    Inverse: give ``turn_radius`` [m] (or ``yaw_rate`` [rad/s]) and ``flight_path_angle`` [rad];
    ``direction`` +1 turns to starboard (yaw rate > 0), -1 to port. The turn actuator (roll
    mass, else rudder) and the pitch actuator (movable mass, else elevator) are solved for;
    net buoyancy is held (given, or that of the glide at the same angle and the reference
    speed), or freed too when ``speed`` is given. The trivial Omega = 0 glide is excluded by
    the radius constraint. ``warm_start``: a nearby forward spiral to continue from.
    """
    t0 = time.perf_counter()
    model = _as_model(vehicle_or_model)
    p = _parameters(model, p)
    given = _check_controls(model, {"net_buoyancy": net_buoyancy, "movable_mass_x": movable_mass_x,
                                     "roll_mass_angle": roll_mass_angle, "rudder": rudder,
                                     "elevator": elevator}, p)
    if turn_radius is None and yaw_rate is None:
        if "net_buoyancy" not in given:
            raise TrimInfeasibleError("a forward spiral needs net_buoyancy (and a roll-mass angle or rudder); "
                                      "an inverse spiral needs turn_radius or yaw_rate and flight_path_angle")
        u = model.input_vector(**given)
        if warm_start is not None and warm_start.kind == "spiral":
            try:
                w, steps = _continue_spiral(model, _w_of(warm_start), u, p, steps=2)
                return _finish(model, "spiral", w, p, "Newton_Converged", steps, t0, "newton-continuation",
                               extra=_paper_radius(model, w, p))
            except (TrimFailedError, TrimInfeasibleError):
                pass  # fall back to continuation from the glide
        lateral = {k: v for k, v in given.items() if k in ("roll_mass_angle", "rudder")}
        glide = solve_steady_glide(model, **{k: v for k, v in given.items() if k not in lateral}, p=p)
        w, steps = _continue_spiral(model, _w_of(glide), u, p)
        return _finish(model, "spiral", w, p, "Newton_Converged", steps, t0, "newton-continuation",
                       extra=_paper_radius(model, w, p))
    # inverse
    if flight_path_angle is None:
        raise TrimInfeasibleError("an inverse spiral needs flight_path_angle with turn_radius/yaw_rate")
    if direction not in (1, -1):
        raise TrimInfeasibleError(f"direction must be +1 (starboard) or -1 (port), got {direction}")
    if turn_radius is not None and not (turn_radius > 0 and math.isfinite(turn_radius)):
        raise TrimInfeasibleError(f"turn_radius must be positive and finite [m], got {turn_radius}")
    if yaw_rate is not None and not 0 < abs(yaw_rate) <= YAW_RATE_MAX:
        raise TrimInfeasibleError(f"yaw_rate magnitude must be in (0, {YAW_RATE_MAX}] rad/s, got {yaw_rate}")
    turn_input = next((n for n in ("roll_mass_angle", "rudder") if n in model.input_names), None)
    if turn_input is None:
        raise TrimInfeasibleError(f"vehicle '{model.vehicle.name}' has no roll mass or rudder to turn with")
    pitch_input = next(n for n in ("movable_mass_x", "elevator", "net_buoyancy") if n in model.input_names)
    free = {turn_input, pitch_input} | ({"net_buoyancy"} if speed is not None else set())
    clash = sorted(set(given) & free)
    if clash:
        raise TrimInfeasibleError(
            f"an inverse spiral solves for {sorted(free)}; do not also give {clash} (hold other controls, "
            "or give speed to free the net buoyancy)")
    held = {k: v for k, v in given.items() if k not in free}
    glide = solve_steady_glide(model, flight_path_angle=flight_path_angle,
                               speed=speed if speed is not None else model.value("reference_speed", p),
                               elevator=held.get("elevator"), p=p)
    w_start = _w_of(glide)
    u_base = model.input_vector(**{**glide.controls, **held})
    lo, hi = model.input_limits(p)[turn_input]
    k_turn = model.input_index(turn_input)
    # probe which sign of the turn input turns in the requested direction
    u_probe = u_base.copy()
    u_probe[k_turn] = 0.05 * (hi if hi > 0 else lo)
    w_probe, _ = _continue_spiral(model, w_start, u_probe, p, steps=2)
    limit = hi if np.sign(w_probe[5]) * np.sign(u_probe[k_turn]) * direction > 0 else lo
    # continuation in the turn input at the requested flight-path angle (pitch input free)
    # until the turn is at least as tight as requested
    fixed_base = {0: speed} if speed is not None else {}
    for i, name in enumerate(model.input_names):
        if name not in free:
            fixed_base[6 + i] = u_base[i]
    w_prev, reached = w_start, False
    best_radius, best_rate, best_input, ended = math.inf, 0.0, 0.0, ""
    for frac in np.linspace(1.0 / 24, 1.0, 24):
        fixed_step = {**fixed_base, 6 + k_turn: frac * limit}
        w_step, status, _ = _ipopt(model, "spiral", np.concatenate([w_prev[:6], w_prev[6:]]), fixed_step, p,
                                   flight_path_angle, None, float(direction), u_base, np.zeros(len(u_base)))
        if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            ended = (f" (no steady spiral at this flight-path angle beyond {turn_input} = "
                     f"{math.degrees(best_input):.3g} deg: IPOPT {status})")
            break
        w_prev = w_step
        _, h_speed, _ = (float(v) for v in _solvers(model).derived(w_prev))
        radius_now = h_speed / abs(w_prev[5]) if abs(w_prev[5]) > 1e-12 else math.inf
        if radius_now < best_radius:
            best_radius, best_input = radius_now, frac * limit
        best_rate = max(best_rate, abs(w_prev[5]))
        if (turn_radius is not None and radius_now <= turn_radius) or (
                yaw_rate is not None and abs(w_prev[5]) >= abs(yaw_rate)):
            reached = True
            break
    if not reached:
        if turn_radius is not None:
            raise TrimInfeasibleError(
                f"turn radius {turn_radius:.4g} m is tighter than the {turn_input} range allows: the tightest "
                f"turn at this flight-path angle is {best_radius:.4g} m, at {turn_input} = "
                f"{math.degrees(best_input):.3g} deg{ended} (admissible radius >= {best_radius:.4g} m)")
        raise TrimInfeasibleError(
            f"yaw rate {abs(yaw_rate):.4g} rad/s is beyond the {turn_input} range: the fastest turn at this "
            f"flight-path angle is {best_rate:.4g} rad/s{ended}")
    fixed = {**fixed_base, **({5: direction * abs(yaw_rate)} if yaw_rate is not None else {})}
    w, status, iters = _ipopt_or_fail(model, "spiral", w_prev, fixed, p, flight_path_angle, turn_radius,
                                      float(direction), u_base, np.zeros(len(u_base)))
    if np.sign(w[5]) != direction:
        raise TrimFailedError(f"spiral solve converged to a turn in the wrong direction (yaw rate {w[5]:.4g} rad/s)",
                              status=status)
    targets = {"flight_path_angle": flight_path_angle}
    targets.update({k: v for k, v in (("turn_radius", turn_radius), ("speed", speed),
                                      ("yaw_rate", None if yaw_rate is None else direction * abs(yaw_rate)))
                    if v is not None})
    return _finish(model, "spiral", w, p, status, iters, t0, "ipopt", extra=_paper_radius(model, w, p),
                   targets=targets)


def _paper_radius(model: GliderModel, w: np.ndarray, p: np.ndarray) -> dict[str, float]:
    """The seed paper's R = m V^2 / L beside the true radius (physics.md §7; not a valid estimate)."""
    s = _solvers(model)
    x = np.array(s.x_of(w)).ravel()
    tau = np.array(model.terms(x, w[6:], p)[0]).ravel()
    alpha = w[1]
    lift = tau[0] * math.sin(alpha) - tau[2] * math.cos(alpha)
    controls = _controls_dict(model, w[6:])
    props = mass_properties(with_parameters(model.vehicle, p), controls["net_buoyancy"],
                            controls.get("movable_mass_x"), controls.get("roll_mass_angle", 0.0))
    mass = float(props.mass)
    return {"paper_turn_radius_m": float(mass * w[0] ** 2 / lift) if lift != 0 else None, "lift_n": float(lift)}
