"""A verified steady motion (TrimPoint) and the kinematics of steady motions (theory §6, §7)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.arguments import float_array, name_argument
from glider_casadi.errors import ModelError
from glider_casadi.frames import gravity_direction, rot_zyx
from glider_casadi.vehicle import INPUT_ORDER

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
    residual_norm: scaled ||F||; status, iterations, solve_time_s of the solver that produced it
    (iterations: IPOPT's, or continuation steps; 0 for a Newton kernel solve, whose iterations
    run inside one CasADi call uncounted).

    kind: ``'glide'`` or ``'spiral'``; speed [m/s], alpha (angle of attack), beta (sideslip), phi
    (roll), theta (pitch), flight_path_angle [rad, negative descending]; horizontal_speed [m/s],
    sink_rate [m/s, positive down]; extra: solver- and kind-specific details (e.g. ``branch``,
    ``paper_turn_radius_m``).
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

    def __repr__(self) -> str:
        """One line: the motion, its flight condition and controls (no parameter vector)."""
        turn = f", turn_radius={self.turn_radius:.4g} m" if self.turn_radius is not None else ""
        controls = ", ".join(f"{name}={value:.4g}" for name, value in self.controls.items())
        return (
            f"TrimPoint({self.kind} of {self.vehicle_name!r}: flight_path_angle="
            f"{math.degrees(self.flight_path_angle):.3f} deg, speed={self.speed:.4g} m/s, "
            f"alpha={math.degrees(self.alpha):.3f} deg, theta={math.degrees(self.theta):.3f} deg{turn}; "
            f"controls [SI] {controls}; residual {self.residual_norm:.1e}, {self.solver or 'solver'} {self.status})"
        )

    @classmethod
    def of_fields(cls, **values) -> TrimPoint:
        """A TrimPoint of every field by name, set without the frozen dataclass's per-field
        ``object.__setattr__`` (1.3 instead of 2.3 us: the trim solvers build one per solve; valid
        while the class has no ``__post_init__`` and no slots)."""
        return cls.of_dict(values)

    @classmethod
    def of_dict(cls, values: dict[str, Any]) -> TrimPoint:
        """:meth:`of_fields` of a dict, which becomes the TrimPoint's own (not copied: pass a fresh
        one) without the keyword-argument unpacking (the trim solvers build one per solve)."""
        if values.keys() != _TRIM_FIELDS:
            raise TypeError(
                f"TrimPoint.of_fields needs exactly the fields {sorted(_TRIM_FIELDS)}, got {sorted(values)}"
            )
        trim = object.__new__(cls)
        object.__setattr__(trim, "__dict__", values)
        return trim

    @property
    def depth_per_turn(self) -> float | None:
        """Depth descended per full turn [m] (None for a glide)."""
        if self.turn_radius is None or abs(self.yaw_rate) < MIN_YAW_RATE:
            return None
        return 2 * math.pi * self.sink_rate / abs(self.yaw_rate)

    def track(self, t) -> np.ndarray:
        """Position [N, E, D] [m] of the CO at times t [s] along the steady motion, starting
        at the origin with heading 0 (a helix for a spiral, a straight line for a glide)."""
        t = np.atleast_1d(float_array(t, "t"))
        if not np.all(np.isfinite(t) & (np.abs(t) <= 1e9)):
            raise ModelError(f"t must be finite times within 1e9 s [s], got {t.ravel()[:3].tolist()}")
        v_ned = np.array(rot_zyx(self.phi, self.theta, 0.0) @ ca.DM(self.x[6:9])).ravel()
        z0 = v_ned[0] + 1j * v_ned[1]
        r = self.yaw_rate
        z = z0 * t if abs(r) < 1e-12 else z0 * (np.exp(1j * r * t) - 1) / (1j * r)
        return np.column_stack([z.real, z.imag, v_ned[2] * t])

    def control(self, name: str) -> float:
        """Control value by name; 0 for actuators the vehicle does not have (flaps, roll mass)."""
        name_argument(name, "control name")
        if name not in self.controls and name not in INPUT_ORDER:
            raise ModelError(f"control must be one of {INPUT_ORDER}, got {name!r}")
        return self.controls.get(name, 0.0)

    @property
    def local_net_buoyancy(self) -> float:
        """Net buoyancy [kg, heavy positive] in the water the trim was solved in: the
        ``net_buoyancy`` input is the ballast setting at the vehicle's reference state, and the two
        differ in other water (``extra["local_net_buoyancy_kg"]``, see
        :func:`glider_casadi.ocean.local_net_buoyancy`)."""
        return float(self.extra.get("local_net_buoyancy_kg", self.control("net_buoyancy")))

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
            "local_net_buoyancy_kg": self.local_net_buoyancy,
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


_TRIM_FIELDS = {f.name for f in fields(TrimPoint)}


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


def horizontal_speed_of(speed, sink) -> Any:
    """Horizontal speed sqrt(V^2 - D_dot^2) [m/s] of a steady motion at speed V and sink rate
    D_dot [m/s] (floored at 1e-6 m/s, so it stays differentiable in a vertical dive)."""
    return ca.sqrt(ca.fmax(speed**2 - sink**2, 1e-12))


def steady_variables(trim: TrimPoint) -> np.ndarray:
    """Steady-motion variables [V, alpha, beta, phi, theta, Omega, u] of a trim (a fresh array)."""
    u = trim.u
    w = np.empty(6 + len(u))
    w[:6] = (trim.speed, trim.alpha, trim.beta, trim.phi, trim.theta, trim.yaw_rate)
    w[6:] = u
    return w


def pinned(w: np.ndarray, fixed: dict[int, float]) -> np.ndarray:
    """Copy of w with the entries ``fixed`` set."""
    out = np.array(w, float)
    for i, value in fixed.items():
        out[i] = value
    return out
