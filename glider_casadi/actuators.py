"""The sliding mass as a moving body: position and velocity states driven by a force or a
rate-limited position command, with its reaction on the hull (Leonard & Graver 2001, IEEE JOE
26(4), the moving point mass of their glider model; theory §13).

The 6-DOF model freezes the internal masses at their commanded positions (exact at trims). Here
the sliding mass m_p at r_p = (x_p, -e sin gamma, z_p + e cos gamma) moves along the body x axis
with rate v_p. The body-frame momenta of hull, fluid and mass are P = M(x_p) nu + m_p [e_x;
r_p x e_x] v_p, and Kirchhoff's equations dP/dt = [P1 x omega; P1 x nu1 + P2 x omega] + tau
(tau: the hydrodynamic and restoring forces of the frozen model at x_p) give, with the mass's
own equation along its rail (actuator force f_p, gravity m_p g k),

    [M_acc     m_p b] [nu_dot]   [K(P) - K(M nu) + F - (dM/dx_p) v_p nu                        ]
    [m_p b^T   m_p  ] [a_p   ] = [f_p + m_p g k.e_x - m_p e_x.(omega x r_p_dot + omega x v_m)   ]

b = [e_x; r_p x e_x], v_m = nu1 + omega x r_p + r_p_dot, K the Kirchhoff terms. With f_p = 0 and
an ideal fluid the total energy 1/2 nu^T M nu + m_p v_p b^T nu + 1/2 m_p v_p^2 + potential is
conserved (tested). Drives: ``"force"`` (input ``movable_mass_force`` [N]) or ``"position"``
(input ``movable_mass_x`` is a command: a servo that prescribes the mass's acceleration
a_p = w_v (v_c - v_p), v_c = r tanh(w_p (x_c - x_p)/r), rate limit r [m/s], position bandwidth
w_p and velocity bandwidth w_v [rad/s], and supplies whatever force that takes; the hull then
feels -m_p b a_p besides the frozen model's forces).
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.dynamics import STATE_NAMES, GliderModel, dynamics_terms, synchronized
from glider_casadi.errors import ModelError, SimulationError
from glider_casadi.frames import gravity_direction
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import TrimPoint

DRIVES = ("force", "position")


def _kirchhoff(momentum, nu):
    p1, p2, nu1, nu2 = momentum[0:3], momentum[3:6], nu[0:3], nu[3:6]
    return ca.vertcat(ca.cross(p1, nu2), ca.cross(p1, nu1) + ca.cross(p2, nu2))


class MovingMassModel:
    """The 6-DOF model with the sliding mass's position and rate as states 13 and 14
    (``movable_mass_x``, ``movable_mass_rate``). ``f(x, u, p) -> xdot``; inputs: the model's with
    ``movable_mass_x`` replaced by ``movable_mass_force`` [N] (drive "force") or kept as the
    position command (drive "position")."""

    def __init__(
        self,
        model: GliderModel,
        drive: str = "force",
        rate_limit: float | None = None,
        position_bandwidth: float = 1.0,
        velocity_bandwidth: float = 10.0,
    ):
        movable = model.vehicle.mass.movable
        if movable is None or "movable_mass_x" not in model.input_names:
            raise ModelError(f"vehicle '{model.vehicle.name}' has no sliding mass (movable_mass_x input)")
        if drive not in DRIVES:
            raise ModelError(f"drive must be one of {DRIVES}, got {drive!r}")
        rate = model.rate_limits.get("movable_mass_x") if rate_limit is None else rate_limit
        if drive == "position" and not (rate is not None and math.isfinite(rate) and rate > 0):
            raise ModelError(
                "the position drive needs a positive rate limit [m/s] (rate_limit= or the vehicle's "
                f"rate_limits.movable_mass_x), got {rate!r}"
            )
        self.model, self.drive, self.rate_limit = model, drive, rate
        self.state_names = STATE_NAMES + ("movable_mass_x", "movable_mass_rate")
        i_x = model.input_index("movable_mass_x")
        self.input_names = tuple(
            ("movable_mass_force" if drive == "force" else n) if i == i_x else n
            for i, n in enumerate(model.input_names)
        )
        x, u = ca.SX.sym("x", 14), ca.SX.sym("u", len(self.input_names))
        p = ca.SX.sym("p", len(model.param_names))
        xp, vp = x[12], x[13]
        u_model = ca.vertcat(*[xp if i == i_x else u[i] for i in range(len(self.input_names))])
        vsym = with_parameters(model.vehicle, p)
        t = dynamics_terms(vsym, x[0:12], u_model, structure=model.vehicle, viscous=model.viscous)
        names = model.input_names
        gamma = u_model[names.index("roll_mass_angle")] if "roll_mass_angle" in names else 0.0
        sliding = vsym.mass.movable
        assert sliding is not None  # (checked above on the numeric vehicle)
        mp, ecc = sliding.mass, sliding.eccentric_radius
        r_p = ca.vertcat(xp, -ecc * ca.sin(gamma), sliding.axis_z + ecc * ca.cos(gamma))
        e_x = ca.DM([1.0, 0.0, 0.0])
        b = ca.vertcat(e_x, ca.cross(r_p, e_x))
        nu = x[6:12]
        omega = nu[3:6]
        r_dot = e_x * vp
        m_nu = t.mass_matrix @ nu
        momentum = m_nu + mp * b * vp
        d_mass = ca.jacobian(m_nu, xp) * vp  # (dM/dx_p) v_p nu
        rhs_body = _kirchhoff(momentum, nu) - _kirchhoff(m_nu, nu) + t.residual - d_mass
        v_m = nu[0:3] + ca.cross(omega, r_p) + r_dot
        k = gravity_direction(x[3], x[4])
        # along the rail: f_p + m_p g k.e_x = m_p (b^T nu_dot + a_p + e_x.(omega x r_p_dot + omega x v_m))
        coriolis = ca.cross(omega, r_dot) + ca.cross(omega, v_m)
        passive = mp * vsym.gravity * ca.dot(k, e_x) - mp * ca.dot(e_x, coriolis)
        if drive == "force":
            force = u[i_x]
            lhs = ca.vertcat(ca.horzcat(t.acceleration_matrix, mp * b), ca.horzcat(mp * b.T, mp))
            acc = ca.solve(lhs, ca.vertcat(rhs_body, force + passive))
            nu_dot, a_p = acc[0:6], acc[6]
        else:  # the servo prescribes the mass's motion and supplies the force it takes
            assert rate is not None
            v_cmd = rate * ca.tanh(position_bandwidth * (u[i_x] - xp) / rate)
            a_p = velocity_bandwidth * (v_cmd - vp)
            nu_dot = ca.solve(t.acceleration_matrix, rhs_body - mp * b * a_p)
            force = mp * (ca.dot(b, nu_dot) + a_p) - passive
        xdot = ca.vertcat(t.kinematics, nu_dot, vp, a_p)
        self.f = ca.Function("f_moving_mass", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
        energy = t.energy + mp * vp * ca.dot(b, nu) + 0.5 * mp * vp**2
        self.energy = ca.Function("energy_moving_mass", [x, u, p], [energy], ["x", "u", "p"], ["E"])
        self.actuator_force = ca.Function("actuator_force", [x, u, p], [force], ["x", "u", "p"], ["f_p"])
        # the force that holds the mass still at a steady motion (nu_dot = 0, a_p = 0, v_p = 0)
        hold = mp * ca.dot(e_x, ca.cross(omega, nu[0:3] + ca.cross(omega, r_p))) - mp * vsym.gravity * ca.dot(k, e_x)
        self._hold = ca.Function("hold_force", [x, u, p], [hold])

    @property
    def lock(self):
        return self.model.lock

    def steady_state(self, trim: TrimPoint) -> tuple[np.ndarray, np.ndarray]:
        """The full state and the inputs of a trim: the mass at rest at the trim's position,
        held by the actuator force (drive "force") or commanded there (drive "position")."""
        x = np.concatenate([trim.x, [trim.control("movable_mass_x"), 0.0]])
        u = np.array(trim.u, float)
        if self.drive == "force":
            u[self.model.input_index("movable_mass_x")] = float(self._hold(x, u, trim.p))
        return x, u

    @synchronized
    def simulate(
        self, x0: Any, t_final: float, u: Any, dt: float = 0.1, p: Any = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate from ``x0`` (14 states) with a constant input ``u``; returns (t [s], x (N x 14))."""
        x0 = np.asarray(x0, float)
        if x0.shape != (14,) or not np.all(np.isfinite(x0)):
            raise SimulationError(f"x0 must be 14 finite states {self.state_names}, got shape {x0.shape}")
        if not (math.isfinite(t_final) and t_final >= dt > 0):
            raise SimulationError(f"t_final must be at least dt > 0, got t_final={t_final!r}, dt={dt!r}")
        p = self.model.check_p(p)
        times = np.arange(int(math.floor(t_final / dt + 1e-9)) + 1) * dt
        xs, us = ca.SX.sym("x", 14), ca.SX.sym("u", len(self.input_names))
        dae = {"x": xs, "p": us, "ode": self.f(xs, us, p)}
        sim = ca.integrator("moving_mass", "cvodes", dae, 0.0, list(times[1:]), {"reltol": 1e-10, "abstol": 1e-12})
        out = np.array(sim(x0=x0, p=np.asarray(u, float))["xf"]).T
        result = np.vstack([x0, out])
        if not np.all(np.isfinite(result)):
            raise SimulationError("non-finite state in the moving-mass simulation")
        return times, result


__all__ = ["DRIVES", "MovingMassModel"]
