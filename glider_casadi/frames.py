"""Rotations between body, flow and NED frames; Euler-rate map (theory §0, §1).

Functions take floats, NumPy values or CasADi expressions and return CasADi matrices
(``casadi.DM`` for numeric input).
"""

from __future__ import annotations

import casadi as ca


def skew(a):
    """Skew matrix S(a) with S(a) b = a x b."""
    a = ca.vertcat(*[a[i] for i in range(3)]) if not isinstance(a, (ca.SX, ca.MX, ca.DM)) else a
    return ca.vertcat(
        ca.horzcat(0, -a[2], a[1]),
        ca.horzcat(a[2], 0, -a[0]),
        ca.horzcat(-a[1], a[0], 0),
    )


def rot_x(angle):
    """Elementary rotation R_x(angle) (active, right-handed)."""
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def rot_zyx(phi, theta, psi):
    """Body -> NED rotation R = Rz(psi) Ry(theta) Rx(phi) (theory §1)."""
    cphi, sphi = ca.cos(phi), ca.sin(phi)
    cth, sth = ca.cos(theta), ca.sin(theta)
    cpsi, spsi = ca.cos(psi), ca.sin(psi)
    return ca.vertcat(
        ca.horzcat(cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth),
        ca.horzcat(spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi),
        ca.horzcat(-sth, cth * sphi, cth * cphi),
    )


def euler_rate_matrix(phi, theta):
    """T(Theta) with Theta_dot = T nu2 (singular at theta = +-90 deg)."""
    cphi, sphi = ca.cos(phi), ca.sin(phi)
    cth, tth = ca.cos(theta), ca.tan(theta)
    return ca.vertcat(
        ca.horzcat(1, sphi * tth, cphi * tth),
        ca.horzcat(0, cphi, -sphi),
        ca.horzcat(0, sphi / cth, cphi / cth),
    )


def euler_rate_matrix_inverse(phi, theta):
    """T^{-1}(Theta) with nu2 = T^{-1} Theta_dot."""
    cphi, sphi = ca.cos(phi), ca.sin(phi)
    cth, sth = ca.cos(theta), ca.sin(theta)
    return ca.vertcat(
        ca.horzcat(1, 0, -sth),
        ca.horzcat(0, cphi, cth * sphi),
        ca.horzcat(0, -sphi, cth * cphi),
    )


def gravity_direction(phi, theta):
    """Unit vector of gravity (NED e3) in body axes, R^T e3 = [-s(th), c(th)s(phi), c(th)c(phi)]."""
    return ca.vertcat(-ca.sin(theta), ca.cos(theta) * ca.sin(phi), ca.cos(theta) * ca.cos(phi))


def flow_angles(nu1):
    """Speed V [m/s], angle of attack alpha = atan2(w, u) and sideslip beta [rad].

    beta = atan2(v, sqrt(u^2 + w^2)) equals asin(v/V) for V > 0 and stays finite (0) at rest.
    """
    u, v, w = nu1[0], nu1[1], nu1[2]
    speed_xz = ca.sqrt(u**2 + w**2)
    return ca.sqrt(u**2 + v**2 + w**2), ca.atan2(w, u), ca.atan2(v, speed_xz)


def body_from_flow(alpha, beta):
    """R_BF = R_y(alpha)^T R_z(beta): flow-frame vectors to body axes (theory §0)."""
    ca_, sa = ca.cos(alpha), ca.sin(alpha)
    cb, sb = ca.cos(beta), ca.sin(beta)
    return ca.vertcat(
        ca.horzcat(ca_ * cb, -ca_ * sb, -sa),
        ca.horzcat(sb, cb, 0),
        ca.horzcat(sa * cb, -sa * sb, ca_),
    )
