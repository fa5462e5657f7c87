"""Rotations, Euler-rate map and flow angles (physics.md §0, §1)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from glider_casadi import frames

ATOL = 1e-14


def _np(value) -> np.ndarray:
    return np.array(ca.DM(value), dtype=float)


def _random_angles(rng, n=50, theta_max=1.4):
    """n triples (phi, theta, psi) [rad] away from gimbal lock."""
    return np.column_stack(
        [rng.uniform(-math.pi, math.pi, n), rng.uniform(-theta_max, theta_max, n), rng.uniform(-math.pi, math.pi, n)]
    )


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_rot_zyx_is_a_rotation(rng):
    for phi, theta, psi in _random_angles(rng):
        r = _np(frames.rot_zyx(phi, theta, psi))
        np.testing.assert_allclose(r.T @ r, np.eye(3), rtol=0, atol=ATOL)
        np.testing.assert_allclose(r @ r.T, np.eye(3), rtol=0, atol=ATOL)
        assert np.linalg.det(r) == pytest.approx(1.0, rel=0, abs=ATOL)


def test_rot_zyx_equals_product_of_elementary_rotations(rng):
    """R = Rz(psi) Ry(theta) Rx(phi), with the elementary matrices written out here."""
    for phi, theta, psi in _random_angles(rng):
        expected = _rz(psi) @ _ry(theta) @ _rx(phi)
        np.testing.assert_allclose(_np(frames.rot_zyx(phi, theta, psi)), expected, rtol=0, atol=ATOL)


def test_rot_x_is_the_elementary_active_rotation(rng):
    for angle in rng.uniform(-math.pi, math.pi, 10):
        np.testing.assert_allclose(_np(frames.rot_x(angle)), _rx(angle), rtol=0, atol=ATOL)


@pytest.mark.parametrize("theta", [-1.2, -0.3, 0.0, 0.4, 1.0])
def test_nose_up_pitch_lifts_the_body_x_axis(theta):
    """physics.md §1 quick test: R(0, theta, 0) e1 = [c(theta), 0, -s(theta)]."""
    e1 = _np(frames.rot_zyx(0.0, theta, 0.0)) @ np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(e1, [math.cos(theta), 0.0, -math.sin(theta)], rtol=0, atol=ATOL)
    if theta > 0:
        assert e1[2] < 0  # NED z is down, so nose up means the x axis points to negative z


def test_euler_rate_matrix_times_inverse_is_identity(rng):
    for phi, theta, _ in _random_angles(rng):
        t = _np(frames.euler_rate_matrix(phi, theta))
        t_inv = _np(frames.euler_rate_matrix_inverse(phi, theta))
        np.testing.assert_allclose(t @ t_inv, np.eye(3), rtol=0, atol=1e-12)
        np.testing.assert_allclose(t_inv @ t, np.eye(3), rtol=0, atol=1e-12)


def test_euler_rate_matrix_inverse_maps_yaw_rate_to_body_rates(rng):
    """A pure yaw rate Omega about the NED vertical is omega_b = Omega R^T e3 (physics.md §7)."""
    for phi, theta, psi in _random_angles(rng, n=10):
        omega = 0.37
        nu2 = _np(frames.euler_rate_matrix_inverse(phi, theta)) @ np.array([0.0, 0.0, omega])
        r = _rz(psi) @ _ry(theta) @ _rx(phi)
        np.testing.assert_allclose(nu2, omega * r.T @ np.array([0.0, 0.0, 1.0]), rtol=0, atol=1e-14)


def test_gravity_direction_is_third_row_of_rotation(rng):
    for phi, theta, psi in _random_angles(rng):
        k = _np(frames.gravity_direction(phi, theta)).ravel()
        r = _rz(psi) @ _ry(theta) @ _rx(phi)
        np.testing.assert_allclose(k, r[2, :], rtol=0, atol=ATOL)
        np.testing.assert_allclose(
            k, [-math.sin(theta), math.cos(theta) * math.sin(phi), math.cos(theta) * math.cos(phi)], rtol=0, atol=ATOL
        )


def test_body_from_flow_maps_airspeed_to_body_velocity(rng):
    """R_BF [V, 0, 0] = V [c(a) c(b), s(b), s(a) c(b)] (physics.md §0)."""
    for alpha, beta in zip(rng.uniform(-1.5, 1.5, 30), rng.uniform(-1.5, 1.5, 30), strict=True):
        speed = 0.31
        r_bf = _np(frames.body_from_flow(alpha, beta))
        expected = speed * np.array(
            [math.cos(alpha) * math.cos(beta), math.sin(beta), math.sin(alpha) * math.cos(beta)]
        )
        np.testing.assert_allclose(r_bf @ np.array([speed, 0.0, 0.0]), expected, rtol=0, atol=ATOL)
        np.testing.assert_allclose(r_bf.T @ r_bf, np.eye(3), rtol=0, atol=ATOL)
        # R_BF = R_y(alpha)^T R_z(beta)
        np.testing.assert_allclose(r_bf, _ry(alpha).T @ _rz(beta), rtol=0, atol=ATOL)


def test_flow_angles_round_trip(rng):
    for speed, alpha, beta in zip(
        rng.uniform(0.05, 2.0, 30), rng.uniform(-3.0, 3.0, 30), rng.uniform(-1.5, 1.5, 30), strict=True
    ):
        nu1 = speed * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta), math.sin(alpha) * math.cos(beta)])
        v, a, b = (float(ca.DM(q)) for q in frames.flow_angles(ca.DM(nu1)))
        assert v == pytest.approx(speed, rel=1e-14, abs=0)
        assert a == pytest.approx(alpha, rel=0, abs=1e-13)
        assert b == pytest.approx(beta, rel=0, abs=1e-13)
        # and the definitions alpha = atan2(w, u), beta = asin(v / V)
        assert a == pytest.approx(math.atan2(nu1[2], nu1[0]), rel=0, abs=1e-13)
        assert b == pytest.approx(math.asin(nu1[1] / np.linalg.norm(nu1)), rel=0, abs=1e-12)


def test_flow_angles_finite_at_rest():
    v, a, b = (float(ca.DM(q)) for q in frames.flow_angles(ca.DM.zeros(3)))
    assert (v, a, b) == (0.0, 0.0, 0.0)


def test_skew_is_cross_product(rng):
    for _ in range(20):
        a, b = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(_np(frames.skew(a)) @ b, np.cross(a, b), rtol=0, atol=1e-14)
        np.testing.assert_allclose(_np(frames.skew(ca.DM(a))) @ b, np.cross(a, b), rtol=0, atol=1e-14)
        s = _np(frames.skew(a))
        np.testing.assert_array_equal(s, -s.T)


def test_frames_accept_symbols():
    """Same values from a CasADi SX graph as from floats (symbolic boundary)."""
    ang = ca.SX.sym("ang", 3)
    fun = ca.Function(
        "r",
        [ang],
        [
            frames.rot_zyx(ang[0], ang[1], ang[2]),
            frames.euler_rate_matrix(ang[0], ang[1]),
            frames.body_from_flow(ang[0], ang[1]),
        ],
    )
    vals = (0.3, -0.7, 1.9)
    out = fun(ca.DM(vals))
    np.testing.assert_allclose(_np(out[0]), _np(frames.rot_zyx(*vals)), rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(_np(out[1]), _np(frames.euler_rate_matrix(*vals[:2])), rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(_np(out[2]), _np(frames.body_from_flow(*vals[:2])), rtol=1e-15, atol=1e-15)
