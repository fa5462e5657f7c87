"""Tests of glider_casadi.trim: steady glides and steady spirals (physics.md §6, §7).

References used here are independent of the solver: the Leonard & Graver closed form of the
wings-level glide (implemented below from physics.md §6) and its rounded test-vector table,
the (L/D)_max glide-angle bound, kinematic identities of a helix about the vertical (§7),
mirror symmetry, and round trips between the forward and inverse problems.
"""

from __future__ import annotations

import dataclasses
import math
import re

import casadi as ca
import numpy as np
import pytest

import glider_casadi.trim.verify as trim_mod
from glider_casadi.dynamics import build_model
from glider_casadi.errors import (
    GliderError,
    ModelError,
    TrimFailedError,
    TrimInfeasibleError,
)
from glider_casadi.frames import body_from_flow
from glider_casadi.parameters import with_changes
from glider_casadi.trim import (
    RESIDUAL_TOL,
    STEADY_NAMES,
    TrimPoint,
    glide_envelope,
    solve_steady_glide,
    solve_steady_spiral,
)
from glider_casadi.vehicles import load_vehicle

SUCCESS_STATUSES = {"Solve_Succeeded", "Solved_To_Acceptable_Level", "Newton_Converged"}
DEG = math.radians

# Leonard & Graver (2001) test-vector inputs (physics.md §6) that are not K coefficients.
LG01 = {"m_bar": 9.0, "r_p3": 0.05, "m_f1": 5.0, "m_f3": 70.0, "g": 9.816}
# physics.md §6 table (rounded): xi [deg] -> (alpha [deg], theta [deg], m0 [kg], r_p1 [m])
LG01_TABLE = {-25.0: (2.0227, -22.977, 0.04732, 0.01983), -45.0: (0.9326, -44.067, 0.02796, 0.04759)}


# ----------------------------------------------------------------------------- fixtures / helpers
@pytest.fixture(scope="module")
def slocum(model_of):
    return model_of("slocum-like")


@pytest.fixture(scope="module")
def no_movable_model():
    """slocum-like without its movable mass (no sliding or roll mass, no flaps)."""
    v = load_vehicle("slocum-like")
    v = dataclasses.replace(v, name="slocum-no-movable", mass=dataclasses.replace(v.mass, movable=None))
    return build_model(v)


def lg01_closed_form(xi: float, speed: float, k) -> dict[str, float]:
    """Leonard-Graver steady glide (physics.md §6) for flight-path angle xi [rad].

    k: the preset's K coefficients; m_bar, r_p3, m_f1, m_f3, g from ``LG01``.
    """
    kl, kd, kd0, kl0, km, km0 = k.K_L, k.K_D, k.K_D0, k.K_L0, k.K_M, k.K_M0
    cot = 1.0 / math.tan(xi)
    alpha = 0.5 * (kl / kd) * math.tan(xi) * (-1.0 + math.sqrt(1.0 - 4.0 * (kd / kl**2) * cot * (kd0 * cot + kl0)))
    theta = xi + alpha
    g = LG01["g"]
    m0 = (-math.sin(xi) * (kd0 + kd * alpha**2) + math.cos(xi) * (kl0 + kl * alpha)) * speed**2 / g
    v1, v3 = speed * math.cos(alpha), speed * math.sin(alpha)
    r_p1 = -LG01["r_p3"] * math.tan(theta) + (
        (LG01["m_f3"] - LG01["m_f1"]) * v1 * v3 + (km0 + km * alpha) * speed**2
    ) / (LG01["m_bar"] * g * math.cos(theta))
    return {"alpha": alpha, "theta": theta, "net_buoyancy": m0, "movable_mass_x": r_p1}


def independent_yaw_rate(x: np.ndarray) -> float:
    """Omega from r = Omega c(phi) c(theta) (physics.md §7)."""
    phi, theta, r = x[3], x[4], x[11]
    return r / (math.cos(phi) * math.cos(theta))


def independent_radius(x: np.ndarray) -> float:
    """R = V_h/|Omega| from the state alone (physics.md §7)."""
    phi, theta, u, v, w = x[3], x[4], x[6], x[7], x[8]
    ddot = -u * math.sin(theta) + v * math.cos(theta) * math.sin(phi) + w * math.cos(theta) * math.cos(phi)
    speed = float(np.linalg.norm(x[6:9]))
    return math.sqrt(speed**2 - ddot**2) / abs(independent_yaw_rate(x))


def check_trim(model, trim) -> None:
    """Trim quality and internal consistency, checked against the model itself."""
    assert trim.residual_norm <= RESIDUAL_TOL
    assert trim.status in SUCCESS_STATUSES
    x, u = trim.x, trim.u
    np.testing.assert_allclose(x[[0, 1, 2, 5]], 0.0, rtol=0, atol=0)
    # unscaled force residual [N, N m]
    np.testing.assert_allclose(model.residual(x, u), 0.0, rtol=0, atol=1e-8)
    xdot = model.xdot(x, u)
    np.testing.assert_allclose(xdot[6:], 0.0, rtol=0, atol=1e-9)
    # attitude steady, heading turning at Omega
    np.testing.assert_allclose(xdot[3:5], 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(xdot[5], trim.yaw_rate, rtol=1e-9, atol=1e-14)
    # rotation about the inertial vertical: nu2 = Omega R^T e3
    om = trim.yaw_rate
    phi, theta = trim.phi, trim.theta
    np.testing.assert_allclose(
        x[9:12],
        om * np.array([-math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)]),
        rtol=1e-12,
        atol=1e-15,
    )
    # derived quantities against the model's kinematics (xdot[0:3] = R_zyx nu1)
    speed = float(np.linalg.norm(x[6:9]))
    np.testing.assert_allclose(trim.speed, speed, rtol=1e-12)
    np.testing.assert_allclose(trim.alpha, math.atan2(x[8], x[6]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(trim.beta, math.asin(x[7] / speed), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(trim.sink_rate, xdot[2], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(trim.horizontal_speed, math.hypot(xdot[0], xdot[1]), rtol=1e-10)
    np.testing.assert_allclose(trim.flight_path_angle, math.asin(-xdot[2] / speed), rtol=1e-10, atol=1e-14)
    assert trim.controls == {n: float(u[i]) for i, n in enumerate(trim.input_names)}
    assert tuple(trim.input_names) == tuple(model.input_names)
    if trim.kind == "glide":
        assert trim.turn_radius is None
        np.testing.assert_allclose(x[[3, 7, 9, 10, 11]], 0.0, rtol=0, atol=0)
    else:
        assert trim.kind == "spiral"
        np.testing.assert_allclose(trim.yaw_rate, independent_yaw_rate(x), rtol=1e-10)
        np.testing.assert_allclose(trim.turn_radius, independent_radius(x), rtol=1e-10)
        np.testing.assert_allclose(trim.depth_per_turn, 2 * math.pi * xdot[2] / abs(trim.yaw_rate), rtol=1e-10)


def glide_at(model, gamma_deg, speed=0.3, **kw):
    trim = solve_steady_glide(model, flight_path_angle=DEG(gamma_deg), speed=speed, **kw)
    check_trim(model, trim)
    return trim


# ----------------------------------------------------------------------------- Leonard-Graver glide
def test_slocum_preset_holds_the_lg01_test_vector_inputs():
    """The closed-form comparisons below refer to LG01; the preset must carry its values."""
    v = load_vehicle("slocum-like")
    k = v.coefficients
    assert (k.K_L, k.K_L0, k.K_D, k.K_D0, k.K_M, k.K_M0) == (132.5, 0.0, 25.0, 2.15, -100.0, 0.0)
    assert v.mass.movable.mass == LG01["m_bar"]
    assert v.mass.movable.axis_z + v.mass.movable.eccentric_radius == LG01["r_p3"]
    assert (k.added_mass[0][0], k.added_mass[2][2]) == (LG01["m_f1"], LG01["m_f3"])
    assert v.gravity == LG01["g"]
    # closed-form assumptions: hull CG, CB and ballast at the CO
    assert tuple(v.mass.static_cg) == (0.0, 0.0, 0.0) and tuple(v.mass.buoyancy_center) == (0.0, 0.0, 0.0)
    assert tuple(v.mass.ballast.position) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("gamma_deg", [-25.0, 25.0, -45.0])
def test_slocum_inverse_glide_equals_leonard_graver_closed_form(slocum, gamma_deg):
    trim = glide_at(slocum, gamma_deg)
    ref = lg01_closed_form(DEG(gamma_deg), 0.3, slocum.vehicle.coefficients)
    np.testing.assert_allclose(trim.alpha, ref["alpha"], rtol=1e-6)
    np.testing.assert_allclose(trim.theta, ref["theta"], rtol=1e-6)
    np.testing.assert_allclose(trim.control("net_buoyancy"), ref["net_buoyancy"], rtol=1e-6)
    np.testing.assert_allclose(trim.control("movable_mass_x"), ref["movable_mass_x"], rtol=1e-6)
    np.testing.assert_allclose(trim.speed, 0.3, rtol=1e-12)
    np.testing.assert_allclose(trim.flight_path_angle, DEG(gamma_deg), rtol=1e-10)
    np.testing.assert_allclose(trim.control("roll_mass_angle"), 0.0, atol=0)


@pytest.mark.parametrize("gamma_deg", sorted(LG01_TABLE))
def test_slocum_glide_matches_physics_md_table(slocum, gamma_deg):
    alpha_deg, theta_deg, m0, rp1 = LG01_TABLE[gamma_deg]
    trim = glide_at(slocum, gamma_deg)
    np.testing.assert_allclose(math.degrees(trim.alpha), alpha_deg, rtol=1e-3)
    np.testing.assert_allclose(math.degrees(trim.theta), theta_deg, rtol=1e-3)
    np.testing.assert_allclose(trim.control("net_buoyancy"), m0, rtol=1e-3)
    np.testing.assert_allclose(trim.control("movable_mass_x"), rp1, rtol=1e-3)


def test_slocum_climb_is_the_mirror_of_the_dive(slocum):
    dive, climb = glide_at(slocum, -25.0), glide_at(slocum, 25.0)
    for attr in ("alpha", "theta", "flight_path_angle"):
        np.testing.assert_allclose(getattr(climb, attr), -getattr(dive, attr), rtol=1e-8)
    for name in ("net_buoyancy", "movable_mass_x"):
        np.testing.assert_allclose(climb.control(name), -dive.control(name), rtol=1e-8)
    assert dive.alpha > 0 and dive.theta < 0 and dive.control("net_buoyancy") > 0
    np.testing.assert_allclose(climb.speed, dive.speed, rtol=1e-12)
    np.testing.assert_allclose(climb.sink_rate, -dive.sink_rate, rtol=1e-8)


def test_glide_envelope_min_angle_is_the_best_lift_to_drag_angle(slocum):
    k = slocum.vehicle.coefficients
    ld_max = k.K_L / (2.0 * math.sqrt(k.K_D0 * k.K_D))
    env = glide_envelope(slocum)
    np.testing.assert_allclose(env.max_lift_to_drag, ld_max, rtol=1e-6)
    np.testing.assert_allclose(env.min_glide_angle, math.atan(1.0 / ld_max), rtol=1e-6)
    np.testing.assert_allclose(env.alpha_at_max_lift_to_drag, math.sqrt(k.K_D0 / k.K_D), rtol=1e-3)
    # physics.md §6: (L/D)_max = 9.036, xi_min = 6.31 deg
    np.testing.assert_allclose(env.max_lift_to_drag, 9.036, rtol=1e-3)
    np.testing.assert_allclose(math.degrees(env.min_glide_angle), 6.31, rtol=1e-3)


@pytest.mark.parametrize("gamma_deg", [-6.0, -3.0, -0.5, 6.0, 3.0])
def test_shallower_than_min_glide_angle_is_infeasible(slocum, gamma_deg):
    with pytest.raises(TrimInfeasibleError, match="minimum glide angle"):
        solve_steady_glide(slocum, flight_path_angle=DEG(gamma_deg), speed=0.3)


def test_min_glide_angle_message_gives_the_admissible_bound(slocum):
    k = slocum.vehicle.coefficients
    xi_min = math.degrees(math.atan(2.0 * math.sqrt(k.K_D0 * k.K_D) / k.K_L))
    with pytest.raises(TrimInfeasibleError, match=r"-3\.000 deg is shallower") as exc:
        solve_steady_glide(slocum, flight_path_angle=DEG(-3.0), speed=0.3)
    stated = float(re.search(r"minimum glide angle ([0-9.]+) deg", str(exc.value)).group(1))
    np.testing.assert_allclose(stated, xi_min, rtol=1e-3)


# ----------------------------------------------------------------------------- quality of every trim
def _trim_cases():
    return [
        ("slocum-like", "glide", -25.0),
        ("slocum-like", "glide", 35.0),
        ("utp-rectangular", "glide", -25.0),
        ("utp-rectangular", "glide", 30.0),
        ("utp-tapered", "glide", -25.0),
        ("utp-tapered", "glide", -35.0),
        ("slocum-like", "spiral", 10.0),
        ("utp-rectangular", "spiral", -20.0),
        ("utp-tapered", "spiral", 30.0),
        ("slocum-like", "inverse-spiral", 40.0),
        ("utp-tapered", "inverse-spiral", 15.0),
    ]


@pytest.mark.parametrize("name,kind,value", _trim_cases())
def test_every_trim_is_a_verified_equilibrium(model_of, name, kind, value):
    model = model_of(name)
    if kind == "glide":
        trim = solve_steady_glide(model, flight_path_angle=DEG(value), speed=0.3)
    elif kind == "spiral":
        g = solve_steady_glide(model, flight_path_angle=DEG(-25.0), speed=0.3)
        trim = solve_steady_spiral(
            model,
            net_buoyancy=g.control("net_buoyancy"),
            movable_mass_x=g.control("movable_mass_x"),
            roll_mass_angle=DEG(value),
        )
    else:
        trim = solve_steady_spiral(model, turn_radius=value, flight_path_angle=DEG(-25.0))
        np.testing.assert_allclose(trim.turn_radius, value, rtol=1e-8)
    check_trim(model, trim)


def test_forward_glide_is_a_verified_equilibrium(model_of):
    model = model_of("utp-tapered")
    trim = solve_steady_glide(model, net_buoyancy=0.1, movable_mass_x=0.02)
    check_trim(model, trim)
    assert trim.flight_path_angle < 0 and trim.alpha > 0


def test_parameter_vector_override_matches_closed_form(slocum):
    """Solvers are parametric: a glide with p of a changed vehicle equals the closed form for it."""
    changed = with_changes(slocum.vehicle, **{"coefficients.K_M": -80.0, "coefficients.K_D": 30.0})
    p = slocum.parameters_of(changed)
    trim = solve_steady_glide(slocum, flight_path_angle=DEG(-25.0), speed=0.3, p=p)
    ref = lg01_closed_form(DEG(-25.0), 0.3, changed.coefficients)
    np.testing.assert_allclose(trim.alpha, ref["alpha"], rtol=1e-6)
    np.testing.assert_allclose(trim.control("net_buoyancy"), ref["net_buoyancy"], rtol=1e-6)
    np.testing.assert_allclose(trim.control("movable_mass_x"), ref["movable_mass_x"], rtol=1e-6)
    np.testing.assert_allclose(slocum.residual(trim.x, trim.u, p), 0.0, rtol=0, atol=1e-8)
    # and the nominal parameters are untouched
    nominal = lg01_closed_form(DEG(-25.0), 0.3, slocum.vehicle.coefficients)
    np.testing.assert_allclose(glide_at(slocum, -25.0).alpha, nominal["alpha"], rtol=1e-6)


def test_held_and_freed_controls(model_of):
    model = model_of("utp-rectangular")
    held = glide_at(model, -25.0, elevator=DEG(5.0))
    assert held.control("elevator") == DEG(5.0)
    other = glide_at(model, -25.0, movable_mass_x=0.028, free=("net_buoyancy", "elevator"))
    assert other.control("movable_mass_x") == 0.028
    base = glide_at(model, -25.0)
    # sliding the mass aft of its elevator-neutral trim needs nose-down (positive) elevator
    assert base.control("movable_mass_x") > 0.028 and other.control("elevator") > 0
    three = glide_at(model, -25.0, free=("net_buoyancy", "movable_mass_x", "elevator"))
    lo, hi = model.input_limits()["elevator"]
    assert lo <= three.control("elevator") <= hi


def test_elevator_beyond_range_is_reported_as_infeasible(model_of):
    model = model_of("utp-rectangular")
    with pytest.raises(TrimInfeasibleError, match="elevator"):
        solve_steady_glide(
            model, flight_path_angle=DEG(-25.0), speed=0.3, movable_mass_x=0.0, free=("net_buoyancy", "elevator")
        )


# ----------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("name", ["slocum-like", "utp-rectangular"])
@pytest.mark.parametrize("gamma_deg", [-25.0, 30.0])
def test_inverse_then_forward_glide_round_trip(model_of, name, gamma_deg):
    model = model_of(name)
    inv = glide_at(model, gamma_deg, speed=0.32)
    held = {n: inv.control(n) for n in ("net_buoyancy", "movable_mass_x", "elevator") if n in model.input_names}
    fwd = solve_steady_glide(model, **held)
    check_trim(model, fwd)
    np.testing.assert_allclose(fwd.speed, 0.32, rtol=1e-8)
    np.testing.assert_allclose(fwd.flight_path_angle, DEG(gamma_deg), rtol=1e-8)
    np.testing.assert_allclose(fwd.alpha, inv.alpha, rtol=1e-8)
    np.testing.assert_allclose(fwd.theta, inv.theta, rtol=1e-8)


@pytest.mark.parametrize("name", ["slocum-like", "utp-rectangular"])
@pytest.mark.parametrize("roll_deg", [10.0, -25.0])
def test_forward_then_inverse_spiral_round_trip(model_of, name, roll_deg):
    model = model_of(name)
    g = glide_at(model, -25.0)
    fwd = solve_steady_spiral(
        model,
        net_buoyancy=g.control("net_buoyancy"),
        movable_mass_x=g.control("movable_mass_x"),
        roll_mass_angle=DEG(roll_deg),
    )
    check_trim(model, fwd)
    held = {n: fwd.control(n) for n in ("elevator", "rudder") if n in model.input_names}
    inv = solve_steady_spiral(
        model,
        net_buoyancy=fwd.control("net_buoyancy"),
        turn_radius=fwd.turn_radius,
        flight_path_angle=fwd.flight_path_angle,
        direction=int(np.sign(fwd.yaw_rate)),
        **held,
    )
    check_trim(model, inv)
    np.testing.assert_allclose(inv.u, fwd.u, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(inv.turn_radius, fwd.turn_radius, rtol=1e-8)
    np.testing.assert_allclose(inv.flight_path_angle, fwd.flight_path_angle, rtol=1e-8)
    np.testing.assert_allclose(inv.yaw_rate, fwd.yaw_rate, rtol=1e-6)


# ----------------------------------------------------------------------------- spirals
@pytest.mark.parametrize("name", ["slocum-like", "utp-tapered"])
def test_inverse_spiral_direction(model_of, name):
    model = model_of(name)
    right = solve_steady_spiral(model, turn_radius=40.0, flight_path_angle=DEG(-25.0), direction=1)
    left = solve_steady_spiral(model, turn_radius=40.0, flight_path_angle=DEG(-25.0), direction=-1)
    for t in (right, left):
        check_trim(model, t)
        np.testing.assert_allclose(t.turn_radius, 40.0, rtol=1e-8)
        np.testing.assert_allclose(t.flight_path_angle, DEG(-25.0), rtol=1e-8)
    assert right.yaw_rate > 0 > left.yaw_rate
    # the two hands are mirror images
    np.testing.assert_allclose(left.yaw_rate, -right.yaw_rate, rtol=1e-6)
    np.testing.assert_allclose(left.control("roll_mass_angle"), -right.control("roll_mass_angle"), rtol=1e-6)
    np.testing.assert_allclose(left.control("movable_mass_x"), right.control("movable_mass_x"), rtol=1e-6)


@pytest.mark.parametrize("name", ["slocum-like", "utp-rectangular", "utp-tapered"])
def test_spiral_mirror_symmetry(model_of, name):
    model = model_of(name)
    g = glide_at(model, -25.0)
    common = {"net_buoyancy": g.control("net_buoyancy"), "movable_mass_x": g.control("movable_mass_x")}
    a = solve_steady_spiral(model, roll_mass_angle=DEG(15.0), **common)
    b = solve_steady_spiral(model, roll_mass_angle=DEG(-15.0), **common)
    check_trim(model, a)
    check_trim(model, b)
    assert a.yaw_rate != 0.0
    for attr in ("yaw_rate", "phi", "beta"):
        np.testing.assert_allclose(getattr(b, attr), -getattr(a, attr), rtol=1e-8)
    for attr in ("speed", "turn_radius", "theta", "alpha", "sink_rate"):
        np.testing.assert_allclose(getattr(b, attr), getattr(a, attr), rtol=1e-8)


@pytest.mark.parametrize("name", ["slocum-like", "utp-rectangular"])
def test_spiral_tends_to_the_glide_as_roll_mass_angle_vanishes(model_of, name):
    model = model_of(name)
    g = glide_at(model, -25.0)
    common = {"net_buoyancy": g.control("net_buoyancy"), "movable_mass_x": g.control("movable_mass_x")}
    glide = solve_steady_glide(model, **common)
    devs, radii = [], []
    angles = (1e-1, 1e-2, 1e-3)
    for ang in angles:
        s = solve_steady_spiral(model, roll_mass_angle=ang, **common)
        check_trim(model, s)
        devs.append(max(abs(s.speed / glide.speed - 1), abs(s.alpha / glide.alpha - 1), abs(s.theta / glide.theta - 1)))
        radii.append(s.turn_radius)
    # deviation is even in the roll-mass angle: at least 10x smaller per decade
    assert devs[1] < 0.1 * devs[0] and devs[2] < 0.1 * devs[1]
    assert devs[2] < 1e-5
    # radius grows without bound like 1/angle
    assert radii[0] < radii[1] < radii[2]
    assert radii[2] > 1e3
    np.testing.assert_allclose(radii[2] * angles[2], radii[1] * angles[1], rtol=1e-2)


@pytest.mark.parametrize("radius", [1e3, 1e5])
def test_inverse_spiral_never_returns_the_straight_glide(slocum, radius):
    s = solve_steady_spiral(slocum, turn_radius=radius, flight_path_angle=DEG(-25.0))
    check_trim(slocum, s)
    assert s.yaw_rate > 0
    np.testing.assert_allclose(s.turn_radius, radius, rtol=1e-6)
    np.testing.assert_allclose(abs(s.yaw_rate), s.horizontal_speed / radius, rtol=1e-6)


def test_inverse_spiral_by_yaw_rate(slocum):
    s = solve_steady_spiral(slocum, yaw_rate=-0.004, flight_path_angle=DEG(-25.0))  # (signed: port)
    check_trim(slocum, s)
    np.testing.assert_allclose(s.yaw_rate, -0.004, rtol=1e-9)
    np.testing.assert_allclose(s.flight_path_angle, DEG(-25.0), rtol=1e-8)


@pytest.mark.parametrize("name", ["utp-rectangular", "utp-tapered"])
def test_utp_spiral_reports_paper_radius_beside_the_true_one(model_of, name):
    model = model_of(name)
    g = glide_at(model, -25.0)
    s = solve_steady_spiral(
        model,
        net_buoyancy=g.control("net_buoyancy"),
        movable_mass_x=g.control("movable_mass_x"),
        roll_mass_angle=DEG(20.0),
    )
    check_trim(model, s)
    data = s.to_json()
    assert "paper_turn_radius_m" in data
    # lift: body hydrodynamic force rotated to flow axes, F_F = R_BF^T F_b = [-D, SF, -L]
    tau = np.array(model.terms(s.x, s.u, model.p)[0]).ravel()
    r_bf = np.array(body_from_flow(s.alpha, s.beta))
    lift = -(r_bf.T @ tau[0:3])[2]
    assert lift > 0
    v = model.vehicle
    rigid_mass = v.mass.static_mass + v.mass.movable.mass + s.control("net_buoyancy")  # pump ballast
    np.testing.assert_allclose(v.mass.static_mass + v.mass.movable.mass, 40.0, rtol=1e-12)
    np.testing.assert_allclose(data["paper_turn_radius_m"], rigid_mass * s.speed**2 / lift, rtol=1e-9)
    # the paper's m V^2 / L is not the radius of the helix
    assert abs(data["paper_turn_radius_m"] - s.turn_radius) > 0.2 * s.turn_radius


def test_glide_to_json_has_no_radius(slocum):
    data = glide_at(slocum, -25.0).to_json()
    assert data["turn_radius_m"] is None and data["depth_per_turn_m"] is None
    np.testing.assert_allclose(data["alpha_deg"], 2.0227, rtol=1e-3)


# ----------------------------------------------------------------------------- infeasible and malformed
def test_speed_beyond_ballast_range(slocum):
    with pytest.raises(TrimInfeasibleError, match="ballast range.*at most [0-9.]+ m/s"):
        solve_steady_glide(slocum, flight_path_angle=DEG(-25.0), speed=2.0)
    with pytest.raises(TrimInfeasibleError, match="ballast range"):
        solve_steady_glide(slocum, flight_path_angle=DEG(25.0), speed=1.0)


def _lg01_max_speed(slocum, gamma):
    """m0 grows like V^2 along a glide: V_max = sqrt(m0_max / (m0(V)/V^2))."""
    per_v2 = lg01_closed_form(gamma, 1.0, slocum.vehicle.coefficients)["net_buoyancy"]
    return math.sqrt(slocum.input_limits()["net_buoyancy"][1] / per_v2)


def test_forward_glide_near_the_ballast_limit_matches_closed_form(slocum):
    """A glide at 99.3 % of the closed-form ballast-limited speed exists (m0 inside the range)."""
    speed = 0.993 * _lg01_max_speed(slocum, DEG(-25.0))
    ref = lg01_closed_form(DEG(-25.0), speed, slocum.vehicle.coefficients)
    assert ref["net_buoyancy"] < slocum.input_limits()["net_buoyancy"][1]
    fwd = solve_steady_glide(slocum, net_buoyancy=ref["net_buoyancy"], movable_mass_x=ref["movable_mass_x"])
    check_trim(slocum, fwd)
    np.testing.assert_allclose(fwd.speed, speed, rtol=1e-6)
    np.testing.assert_allclose(fwd.flight_path_angle, DEG(-25.0), rtol=1e-6)


def test_inverse_glide_near_the_ballast_limit_is_accepted(slocum):
    v_max = _lg01_max_speed(slocum, DEG(-25.0))
    with pytest.raises(TrimInfeasibleError, match="ballast range") as exc:
        solve_steady_glide(slocum, flight_path_angle=DEG(-25.0), speed=2.0)
    stated = float(re.search(r"at most ([0-9.]+) m/s", str(exc.value)).group(1))
    np.testing.assert_allclose(stated, v_max, rtol=1e-3)
    trim = solve_steady_glide(slocum, flight_path_angle=DEG(-25.0), speed=0.993 * v_max)
    check_trim(slocum, trim)


def test_turn_radius_too_tight(slocum):
    with pytest.raises(TrimInfeasibleError, match="tighter"):
        solve_steady_spiral(slocum, turn_radius=1.0, flight_path_angle=DEG(-25.0))


def test_tight_radius_message_states_the_true_minimum(slocum):
    model = slocum
    with pytest.raises(TrimInfeasibleError, match="tighter") as exc:
        solve_steady_spiral(model, turn_radius=1.0, flight_path_angle=DEG(-25.0))
    stated = float(re.search(r"admissible radius >= ([0-9.]+) m", str(exc.value)).group(1))
    # a request 10 % inside the stated admissible range must then be infeasible
    with pytest.raises(TrimInfeasibleError):
        solve_steady_spiral(model, turn_radius=0.9 * stated, flight_path_angle=DEG(-25.0))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"flight_path_angle": 0.0, "speed": 0.3}, "nonzero"),
        ({"flight_path_angle": DEG(86.0), "speed": 0.3}, "85 deg"),
        ({"flight_path_angle": DEG(-25.0)}, "needs both"),
        ({"speed": 0.3}, "needs both"),
        ({}, "got neither"),
        ({"flight_path_angle": DEG(-25.0), "speed": 0.0}, "speed must be in"),
        ({"flight_path_angle": DEG(-25.0), "speed": -0.3}, "speed must be in"),
        ({"flight_path_angle": DEG(-25.0), "speed": math.inf}, "speed must be in"),
        ({"flight_path_angle": DEG(-25.0), "speed": math.nan}, "speed must be in"),
        ({"flight_path_angle": math.nan, "speed": 0.3}, "flight-path angle must be"),
        ({"net_buoyancy": math.nan}, "net_buoyancy must be finite"),
        ({"net_buoyancy": 0.05, "movable_mass_x": math.inf}, "movable_mass_x must be finite"),
        ({"net_buoyancy": 0.5}, r"outside the actuator range \[-0.3, 0.3\] kg"),
        ({"net_buoyancy": 0.05, "movable_mass_x": 0.2}, "outside the actuator range"),
        ({"net_buoyancy": 0.0}, "net buoyancy 0 kg gives no steady glide"),
        ({"flight_path_angle": DEG(-25.0), "speed": 0.3, "net_buoyancy": 0.05}, "two free controls"),
        ({"flight_path_angle": DEG(-25.0), "speed": 0.3, "free": ("net_buoyancy",)}, "two free controls"),
    ],
)
def test_glide_bad_requests(slocum, kwargs, match):
    with pytest.raises(TrimInfeasibleError, match=match):
        solve_steady_glide(slocum, **kwargs)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"turn_radius": 50.0}, "needs flight_path_angle"),
        ({"yaw_rate": 0.01}, "needs flight_path_angle"),
        ({"roll_mass_angle": 0.2}, "forward spiral needs net_buoyancy"),
        ({}, "forward spiral needs net_buoyancy"),
        ({"turn_radius": 50.0, "flight_path_angle": DEG(-25.0), "direction": 0}, "direction must be"),
        ({"turn_radius": 50.0, "flight_path_angle": DEG(-25.0), "direction": 2}, "direction must be"),
        ({"turn_radius": -5.0, "flight_path_angle": DEG(-25.0)}, "turn_radius must be positive"),
        ({"turn_radius": 0.0, "flight_path_angle": DEG(-25.0)}, "turn_radius must be positive"),
        ({"turn_radius": math.inf, "flight_path_angle": DEG(-25.0)}, "finite"),
        ({"turn_radius": math.nan, "flight_path_angle": DEG(-25.0)}, "turn_radius must be positive"),
        ({"yaw_rate": 0.0, "flight_path_angle": DEG(-25.0)}, "yaw_rate magnitude"),
        ({"yaw_rate": math.nan, "flight_path_angle": DEG(-25.0)}, "yaw_rate magnitude"),
        ({"net_buoyancy": 0.05, "roll_mass_angle": math.nan}, "roll_mass_angle must be finite"),
        ({"net_buoyancy": 0.05, "roll_mass_angle": DEG(80.0)}, "outside the actuator range"),
    ],
)
def test_spiral_bad_requests(slocum, kwargs, match):
    with pytest.raises(TrimInfeasibleError, match=match):
        solve_steady_spiral(slocum, **kwargs)


@pytest.mark.parametrize(
    "call,kwargs,match",
    [
        ("glide", {"flight_path_angle": DEG(-25.0), "speed": 0.3, "elevator": 0.1}, "has no actuator 'elevator'"),
        ("glide", {"flight_path_angle": DEG(-25.0), "speed": 0.3, "free": ("net_buoyancy", "rudder")}, "free controls"),
        (
            "glide",
            {"flight_path_angle": DEG(-25.0), "speed": 0.3, "free": ("net_buoyancy", "warp_drive")},
            "warp_drive",
        ),
        ("spiral", {"net_buoyancy": 0.05, "rudder": 0.1}, "has no actuator 'rudder'"),
    ],
)
def test_unknown_actuator(slocum, call, kwargs, match):
    solve = solve_steady_glide if call == "glide" else solve_steady_spiral
    with pytest.raises(ModelError, match=match):
        solve(slocum, **kwargs)


def test_vehicle_without_movable_mass(no_movable_model):
    model = no_movable_model
    assert model.input_names == ("net_buoyancy",)
    with pytest.raises(TrimInfeasibleError, match="two free controls"):
        solve_steady_glide(model, flight_path_angle=DEG(-25.0), speed=0.3)
    with pytest.raises(ModelError, match="no actuator 'movable_mass_x'"):
        solve_steady_glide(model, net_buoyancy=0.05, movable_mass_x=0.01)
    with pytest.raises(TrimInfeasibleError, match="no roll mass or rudder"):
        solve_steady_spiral(model, turn_radius=30.0, flight_path_angle=DEG(-25.0))
    with pytest.raises(ModelError, match="no actuator 'roll_mass_angle'"):
        solve_steady_spiral(model, net_buoyancy=0.05, roll_mass_angle=0.1)
    # no pitch trim (CG at the CB, no flaps): no glide exists for a heavy vehicle
    with pytest.raises(GliderError):
        solve_steady_glide(model, net_buoyancy=0.05)


def test_errors_subclass_builtins():
    assert issubclass(TrimInfeasibleError, ValueError) and issubclass(TrimInfeasibleError, GliderError)
    assert issubclass(TrimFailedError, RuntimeError) and issubclass(TrimFailedError, GliderError)
    assert issubclass(ModelError, ValueError)


def test_trim_failed_error_carries_status_and_last_iterate(slocum, monkeypatch):
    # force the acceptance test to reject a converged solve
    monkeypatch.setattr(trim_mod, "RESIDUAL_TOL", 0.0)
    with pytest.raises(TrimFailedError, match="exceeds") as exc:
        solve_steady_glide(slocum, flight_path_angle=DEG(-25.0), speed=0.3)
    assert exc.value.status == "Newton_Converged"  # the square inverse glide is solved by Newton
    assert set(exc.value.last_iterate) == set(STEADY_NAMES) | set(slocum.input_names)
    ref = lg01_closed_form(DEG(-25.0), 0.3, slocum.vehicle.coefficients)
    np.testing.assert_allclose(exc.value.last_iterate["alpha"], ref["alpha"], rtol=1e-6)


def test_forward_glide_without_pitch_balance_fails_with_status(slocum):
    # heavy vehicle with the sliding mass far aft: no dive can balance the pitch moment
    with pytest.raises(GliderError) as exc:
        solve_steady_glide(slocum, net_buoyancy=0.05, movable_mass_x=-0.05)
    if isinstance(exc.value, TrimFailedError):
        assert exc.value.status not in SUCCESS_STATUSES and exc.value.status
        assert exc.value.status in str(exc.value)


def test_inverse_spiral_does_not_silently_discard_given_turn_input(slocum):
    try:
        s = solve_steady_spiral(slocum, turn_radius=50.0, flight_path_angle=DEG(-25.0), roll_mass_angle=0.1)
    except GliderError:
        return
    np.testing.assert_allclose(s.control("roll_mass_angle"), 0.1, rtol=1e-9)


# ----------------------------------------------------------------------------- solver cache
def test_solvers_are_built_once_per_model():
    model = build_model(load_vehicle("slocum-like"), reuse=False)
    assert "trim" not in model.shared
    first = solve_steady_glide(model, flight_path_angle=DEG(-25.0), speed=0.3)
    cached = model.shared["trim"]
    nlp, newton = cached.nlp("glide"), cached.kernel("glide", 4)
    second = solve_steady_glide(model, flight_path_angle=DEG(-30.0), speed=0.25)
    solve_steady_spiral(model, net_buoyancy=first.control("net_buoyancy"), roll_mass_angle=0.1)
    assert model.shared["trim"] is cached
    assert model.shared["trim"].nlp("glide") is nlp and model.shared["trim"].kernel("glide", 4) is newton
    check_trim(model, second)


def test_independent_models_do_not_share_solvers(slocum):
    other = build_model(load_vehicle("slocum-like"), reuse=False)
    solve_steady_glide(other, flight_path_angle=DEG(-25.0), speed=0.3)
    solve_steady_glide(slocum, flight_path_angle=DEG(-25.0), speed=0.3)
    assert other.shared["trim"] is not slocum.shared["trim"] and other.lock is not slocum.lock


def test_casadi_is_not_leaked_into_trim_points(slocum):
    t = glide_at(slocum, -25.0)
    assert isinstance(t.x, np.ndarray) and isinstance(t.u, np.ndarray)
    assert not isinstance(t.speed, (ca.DM, ca.SX, ca.MX)) and isinstance(t.speed, float)


def test_inverse_spiral_probes_both_turn_input_signs(slocum):
    """Climbing spirals reverse their turn direction near 30 deg of roll mass: the 171.2 m starboard
    spiral at +43.08 deg needs the sign the small-input probe does not pick (fuzz regression)."""
    for direction in (1, -1):
        trim = solve_steady_spiral(slocum, turn_radius=171.2, flight_path_angle=DEG(43.08), direction=direction)
        assert trim.turn_radius == pytest.approx(171.2, rel=1e-9)
        assert np.sign(trim.yaw_rate) == direction
        assert abs(trim.control("roll_mass_angle")) > DEG(30.0)
        check_trim(slocum, trim)


def test_tiny_net_buoyancy_is_infeasible_not_failed(slocum):
    """1e-12 kg would glide at about 1e-6 m/s: outside the envelope, said so (fuzz regression)."""
    with pytest.raises(TrimInfeasibleError, match=r"inside the solvers' limits \(speed 0.01"):
        solve_steady_glide(slocum, net_buoyancy=1e-12)


@pytest.mark.parametrize("name", ["slocum-like", "utp-tapered"])
def test_envelope_and_solver_agree_on_the_minimum_glide_angle(models, name):
    """The solver refuses exactly what is shallower than the best glide (1e-6 rad either side),
    and the envelope reports the same angle (fuzz regression: they differed by 0.015 deg)."""
    from glider_casadi.trim import best_glide

    model, speed = models[name], 0.2
    controls = {"elevator": 0.0} if "elevator" in model.input_names else {}
    _, gamma_min, _ = best_glide(model, controls, model.p, speed)
    solve_steady_glide(model, flight_path_angle=-(gamma_min + 1e-6), speed=speed)
    with pytest.raises(TrimInfeasibleError, match="shallower than the minimum glide angle"):
        solve_steady_glide(model, flight_path_angle=-(gamma_min - 1e-6), speed=speed)
    if name == "slocum-like":  # K coefficients: no Reynolds effect, the envelope's angle is the same
        assert glide_envelope(model).min_glide_angle == pytest.approx(gamma_min, abs=1e-9)


def test_envelope_speeds_are_trims_at_the_limits(models):
    """Every maximum speed of the envelope is a verified trim, and 0.1 % faster is infeasible."""
    model = models["slocum-like"]
    env = glide_envelope(model, n_alpha=6)
    feasible = [i for i, reason in enumerate(env.limited_by) if reason != "none"]
    assert feasible
    for i in feasible:
        gamma, vmax = env.flight_path_angle[i], env.max_speed[i]
        check_trim(model, solve_steady_glide(model, flight_path_angle=gamma, speed=vmax * (1 - 1e-6)))
        with pytest.raises(TrimInfeasibleError):
            solve_steady_glide(model, flight_path_angle=gamma, speed=vmax * 1.001)
    lo, hi = env.speed_range(float(np.mean(env.flight_path_angle[feasible[:2]])))
    assert lo == 0.0 and hi <= max(env.max_speed[feasible[:2]]) + 1e-12


def _outcome(model, solve, **kwargs):
    try:
        return solve(model, **kwargs)
    except GliderError as exc:
        return type(exc)


def _same_outcome(a, b) -> bool:
    if isinstance(a, type) or isinstance(b, type):
        return a is b
    return bool(np.allclose(a.u, b.u, rtol=1e-8, atol=1e-10) and np.allclose(a.x, b.x, rtol=1e-8, atol=1e-10))


@pytest.mark.parametrize("name", ["slocum-like", "utp-tapered"])
def test_direct_inverse_spiral_agrees_with_the_continuation(model_of, name, monkeypatch):
    """The one-Newton inverse spiral gives the spiral (or the refusal) of the continuation from the
    glide, over tight and wide turns, both directions, dives and climbs, radius and yaw-rate targets;
    where they differ (near the tightest turn, the curvature is not monotonic in the turn input) the
    direct one is the root with the smaller turn input, and the continuation's (grid-limited)
    refusal of a radius the direct solve reaches is the only other difference allowed."""
    import glider_casadi.trim.spiral as spiral_mod

    model = model_of(name)
    turn = model.input_index("roll_mass_angle")
    real_direct = spiral_mod.direct_inverse_spiral
    accepted = []

    def direct_solver(*args, **kwargs):  # the real one, counting the solves it accepts
        found = real_direct(*args, **kwargs)
        accepted.append(found is not None)
        return found

    for gamma_deg in (-15.0, -32.5, 25.0):
        gamma = math.radians(gamma_deg)
        glide = solve_steady_glide(model, flight_path_angle=gamma, speed=0.3)
        for target in (
            {"turn_radius": 8.0},
            {"turn_radius": 21.17},
            {"turn_radius": 200.0, "direction": -1},
            {"yaw_rate": 0.02},
            {"yaw_rate": 0.01, "direction": -1},
        ):
            kwargs = {"flight_path_angle": gamma, "net_buoyancy": glide.control("net_buoyancy"), **target}
            monkeypatch.setattr(spiral_mod, "direct_inverse_spiral", lambda *a, **k: None)
            reference = _outcome(model, solve_steady_spiral, **kwargs)
            monkeypatch.setattr(spiral_mod, "direct_inverse_spiral", direct_solver)
            direct = _outcome(model, solve_steady_spiral, **kwargs)
            if isinstance(direct, TrimPoint):
                assert direct.residual_norm <= RESIDUAL_TOL
            if _same_outcome(direct, reference):
                continue
            assert isinstance(direct, TrimPoint), (gamma_deg, target, direct, reference)
            if isinstance(reference, TrimPoint):
                assert abs(direct.u[turn]) < abs(reference.u[turn]), (gamma_deg, target)
            else:
                assert reference is TrimInfeasibleError and "turn_radius" in target
    assert sum(accepted) >= 3  # the direct solve did the work in several cases


@pytest.mark.parametrize("name", ["slocum-like", "utp-tapered", "utp-rectangular"])
def test_forward_glide_from_the_scan_equals_the_exact_polar_start(model_of, name, monkeypatch):
    """The cheap scan start finds the forward glide the exact-polar start finds."""
    import glider_casadi.trim.glide as glide_mod

    model = model_of(name)
    real_scan = glide_mod.forward_glide_scan_guess
    for gamma_deg in (-12.0, -25.0, -50.0, 20.0, 40.0):
        inverse = solve_steady_glide(model, flight_path_angle=math.radians(gamma_deg), speed=0.3)
        controls = {n: inverse.control(n) for n in ("net_buoyancy", "movable_mass_x") if n in model.input_names}
        assert real_scan(model, model.input_vector(**controls), model.p) is not None  # the scan gives a start
        scanned = solve_steady_glide(model, **controls)
        monkeypatch.setattr(glide_mod, "forward_glide_guess", lambda *a, **k: pytest.fail("scan start not used"))
        assert solve_steady_glide(model, **controls).x.tolist() == scanned.x.tolist()  # Newton took the scan start
        monkeypatch.undo()
        monkeypatch.setattr(glide_mod, "forward_glide_scan_guess", lambda *a, **k: None)
        exact = solve_steady_glide(model, **controls)
        monkeypatch.undo()
        np.testing.assert_allclose(scanned.x, exact.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(scanned.x, inverse.x, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", ["slocum-like", "utp-tapered"])
def test_branch_test_agrees_with_the_polar(model_of, name):
    """on_small_alpha_branch (exact derivative in the check function) agrees with |gamma| of the
    straight-flight polar falling as alpha moves away from zero lift (central differences), over
    the alpha range."""
    from glider_casadi.trim.polar import glide_polar

    model = model_of(name)
    u = model.input_vector()
    a_max = model.value("max_angle_of_attack")
    for alpha in np.linspace(-a_max, a_max, 30):
        w = np.concatenate([[0.3, alpha, 0, 0, alpha - 0.4, 0], u])
        lift = glide_polar(model, dict(zip(model.input_names, u, strict=True)), np.array([alpha]), speed=0.3).lift[0]
        step = 1e-4 * math.copysign(1.0, lift)
        local = glide_polar(
            model, dict(zip(model.input_names, u, strict=True)), np.array([alpha - step, alpha + step]), speed=0.3
        )
        falls = abs(local.flight_path_angle[1]) < abs(local.flight_path_angle[0])
        assert trim_mod.on_small_alpha_branch(model, w, model.p) == falls, math.degrees(alpha)


def test_branch_test_measures_from_zero_lift(presets):
    """With lift at zero angle of attack (C_L0 = 0.1), a steep dive flies at a small negative
    angle of attack with positive lift: it is on the small-alpha branch (between zero lift and the
    best L/D), not beyond the best L/D."""
    v = presets["slocum-gliderflight"]
    model = build_model(dataclasses.replace(v, coefficients=dataclasses.replace(v.coefficients, C_L0=0.1)))
    alphas = []
    for pitch_deg in (-75.0, -60.0, -30.0):
        trim = solve_steady_glide(model, pitch=math.radians(pitch_deg), net_buoyancy=0.2, moment_balance=False)
        assert trim.extra["branch"] == "small-alpha", (pitch_deg, math.degrees(trim.alpha))
        alphas.append(trim.alpha)
    assert alphas[0] < 0 < alphas[2]  # the steepest dive at negative alpha, the shallow one positive
