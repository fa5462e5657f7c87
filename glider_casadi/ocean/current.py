"""Horizontal currents, uniform or varying with depth, in Fossen's relative-velocity form.

The model's body velocities nu = (u, v, w, p, q, r) are relative to the water (nu_r = nu - nu_c
of Fossen 2011, sec. 10.3, for an irrotational current); forces come from them, and the
position moves over ground with eta_1_dot = R nu_r1 + v_c(D). A uniform current is a Galilean
change of frame: the motion through the water, and so every trim, is unchanged, and the ground
track shifts by v_c t exactly. A current that varies with depth accelerates the water the
vehicle meets along its path, a_c = (dv_c/dD) D_dot (north-east-down): the rigid body then
needs the extra inertial force M_RB [R^T a_c; 0], so that

    M_acc nu_r_dot = F(nu_r) - M_RB [R^T a_c; 0]

(the added mass follows the relative motion; a steady shear flow has no horizontal pressure
gradient, so no Froude-Krylov force). The current's entries of p are ``sea.current_north`` and
``sea.current_east`` [m/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.dynamics import GliderModel, mass_properties, rigid_body_mass_matrix
from glider_casadi.errors import ModelError, OceanProfileError
from glider_casadi.frames import rot_zyx
from glider_casadi.parameters import with_parameters

CURRENT_PARAMETERS = ("sea.current_north", "sea.current_east")
MAX_CURRENT = 5.0  # [m/s]


def _speeds(name: str, values: Any, n: int) -> np.ndarray:
    arr = np.asarray(values, float).ravel()
    if arr.size == 1 and n > 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n or not np.all(np.isfinite(arr)) or np.any(np.abs(arr) > MAX_CURRENT):
        raise OceanProfileError(
            f"{name} must hold {n} finite current speeds within +-{MAX_CURRENT:g} m/s, got {arr.tolist()[:6]}"
        )
    return arr


@dataclass(frozen=True)
class Current:
    """A horizontal current [m/s] toward north and east: uniform, or tabulated against depth
    [m] (linear between the depths, constant beyond the ends). Build with :meth:`uniform` or
    :meth:`from_table`."""

    depth: tuple[float, ...]
    north: tuple[float, ...]
    east: tuple[float, ...]

    @classmethod
    def uniform(cls, north: float = 0.0, east: float = 0.0) -> Current:
        """The same current at every depth."""
        n, e = _speeds("north", north, 1), _speeds("east", east, 1)
        return cls((0.0,), (float(n[0]),), (float(e[0]),))

    @classmethod
    def from_table(cls, depth: Any, north: Any, east: Any = 0.0) -> Current:
        """A current against depth (strictly increasing depths [m], positive down)."""
        d = np.asarray(depth, float).ravel()
        if d.size < 2 or not np.all(np.isfinite(d)) or np.any(np.diff(d) <= 0) or d[0] < 0:
            raise OceanProfileError(f"depth must hold at least 2 strictly increasing depths >= 0 [m], got {d.tolist()}")
        return cls(tuple(d), tuple(_speeds("north", north, d.size)), tuple(_speeds("east", east, d.size)))

    @property
    def is_uniform(self) -> bool:
        return len(set(self.north)) == 1 and len(set(self.east)) == 1

    def at(self, depth: Any) -> tuple[np.ndarray, np.ndarray]:
        """Current (north, east) [m/s] at ``depth`` [m]."""
        d = np.asarray(depth, float)
        if len(self.depth) == 1:
            return np.full(d.shape, self.north[0]), np.full(d.shape, self.east[0])
        return np.interp(d, self.depth, self.north), np.interp(d, self.depth, self.east)

    def expressions(self, depth):
        """CasADi (north, east) [m/s] at the depth expression (piecewise linear)."""
        if len(self.depth) == 1:
            return ca.DM(self.north[0]) + 0 * depth, ca.DM(self.east[0]) + 0 * depth
        clipped = ca.fmin(ca.fmax(depth, self.depth[0]), self.depth[-1])
        grid = ca.DM(list(self.depth))
        return tuple(ca.pw_lin(clipped, grid, ca.DM(list(v))) for v in (self.north, self.east))

    def parameters(self, model: GliderModel, p: Any = None, depth: float = 0.0) -> np.ndarray:
        """``p`` (default the model's) with the current at ``depth`` [m] as its uniform current."""
        p = np.array(model.check_p(p), float)
        north, east = self.at(float(depth))
        p[model.param_index("sea.current_north")] = float(north)
        p[model.param_index("sea.current_east")] = float(east)
        return p

    def key(self) -> tuple:
        return (self.depth, self.north, self.east)


def _rigid_body_function(model: GliderModel) -> ca.Function:
    """(u, p) -> M_RB, the rigid-body mass matrix (cached on the model's structure)."""
    if "rigid_body_mass" not in model.shared:
        u, p = ca.SX.sym("u", len(model.input_names)), ca.SX.sym("p", len(model.param_names))
        vsym = with_parameters(model.vehicle, p)
        get = {n: u[i] for i, n in enumerate(model.input_names)}
        props = mass_properties(vsym, get["net_buoyancy"], get.get("movable_mass_x"), get.get("roll_mass_angle", 0.0))
        model.shared["rigid_body_mass"] = ca.Function(
            "M_RB", [u, p], [rigid_body_mass_matrix(props)], ["u", "p"], ["M_RB"]
        )
    return model.shared["rigid_body_mass"]


def water_ode(model: GliderModel, x, u, p, ocean=None, current: Current | None = None, f=None):
    """xdot of the model in the water of an ``ocean`` profile and a ``current`` (symbols x, u, p):
    the water's entries of p follow the depth x[2]; a current that varies with depth adds the
    inertial force of the water's acceleration along the path (module docstring). ``f``: the
    model's right-hand side f(x, u, p) (default ``model.f``; an augmented model's, whose states
    begin with the 12 of the model, e.g. the indicial lift model)."""
    f = model.f if f is None else f
    depth = x[2]
    p_local = p if ocean is None else ocean.local_parameters(model, p, depth)
    if current is None:
        return f(x, u, p_local)
    north, east = current.expressions(ca.fmax(depth, 0.0))
    entries = ca.vertsplit(p_local)
    entries[model.param_index("sea.current_north")] = north
    entries[model.param_index("sea.current_east")] = east
    p_local = ca.vertcat(*entries)
    xdot = f(x, u, p_local)
    if current.is_uniform:
        return xdot
    depth_rate = xdot[2]
    a_ned = ca.vertcat(ca.jacobian(north, depth), ca.jacobian(east, depth), 0.0) * depth_rate
    a_body = rot_zyx(x[3], x[4], x[5]).T @ a_ned
    force = _rigid_body_function(model)(u, p_local) @ ca.vertcat(a_body, ca.DM.zeros(3, 1))
    correction = ca.solve(model.M_acc(x[0:12], u, p_local), force)
    return ca.vertcat(xdot[0:6], xdot[6:12] - correction, xdot[12:])


@dataclass(frozen=True)
class GroundMotion:
    """A steady motion over ground: ``velocity`` [m/s] north, east, down; ``ground_speed``
    [m/s] horizontal; ``course`` [rad] the heading over ground (from north, clockwise);
    ``sink_rate`` [m/s] positive down; for a spiral the means over a turn."""

    velocity: np.ndarray
    ground_speed: float
    course: float
    sink_rate: float

    def range_over_ground(self, depth_change: float) -> float:
        """Horizontal distance over ground [m] while the depth changes by ``depth_change`` [m]."""
        if self.sink_rate == 0:
            raise ModelError("a level motion changes no depth: no range per depth change")
        return self.ground_speed * abs(float(depth_change) / self.sink_rate)


def ground_motion(model: GliderModel, trim, heading: float | None = None) -> GroundMotion:
    """The ground-frame motion of a trim (solved in the water frame) in the current of its p:
    velocity R nu_1 + v_c with the trim's attitude and ``heading`` [rad] (default the trim's psi,
    0: heading north); a spiral's mean velocity over a turn is the current's plus its sink."""
    x = np.array(trim.x, float)
    if heading is not None:
        x[5] = float(heading)
    current = np.array([model.value(n, trim.p) for n in CURRENT_PARAMETERS] + [0.0])
    if trim.kind == "spiral" and abs(trim.yaw_rate) > 0:
        velocity = current + np.array([0.0, 0.0, trim.sink_rate])
    else:
        velocity = np.array(rot_zyx(x[3], x[4], x[5]) @ ca.DM(x[6:9])).ravel() + current
    ground = float(math.hypot(velocity[0], velocity[1]))
    return GroundMotion(velocity, ground, float(math.atan2(velocity[1], velocity[0])), float(velocity[2]))


def with_current(model: GliderModel, p: Any = None, north: float = 0.0, east: float = 0.0) -> np.ndarray:
    """``p`` (default the model's) in a uniform current [m/s] toward north and east."""
    return Current.uniform(north, east).parameters(model, p)


__all__ = ["CURRENT_PARAMETERS", "Current", "GroundMotion", "ground_motion", "water_ode", "with_current"]
