"""Downwash lag, linear viscous hull lift and section moments against hand formulas (issue 14)."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from glider_casadi import geometry, hydro
from glider_casadi.dynamics import build_model
from glider_casadi.sections import section_polar


def _num(value) -> float:
    return float(np.array(ca.DM(value)).item())


def _unswept_tail(vehicle):
    return dataclasses.replace(vehicle, horizontal_tail=dataclasses.replace(vehicle.horizontal_tail, sweep=0.0))


@pytest.mark.parametrize("name", ["utp-rectangular", "utp-tapered"])
def test_downwash_lag_is_the_tail_z_wdot_and_m_wdot(presets, name):
    """Straight flow at speed V: A[w] = -1/2 rho eta a_t S_t (de/da) l (Etkin & Reid 5.8),
    with l from the wing's to the tail's MAC quarter chord, and M_wdot = -x_t Z_wdot."""
    vehicle = _unswept_tail(presets[name])
    h = hydro.GeometryHydrodynamics(vehicle)
    speed = 0.4
    lag = np.array(ca.DM(h.downwash_lag_matrix(ca.DM([speed, 0, 0, 0, 0, 0]))))
    tail, wing = vehicle.horizontal_tail, vehicle.wing
    c = hydro.surface_coefficients(vehicle, tail, False)
    x_w = _num(geometry.quarter_chord_x(wing, geometry.mac_spanwise_position(wing.span, wing.taper)))
    arm = x_w - tail.x
    z_wdot = (
        -0.5 * vehicle.water_density * tail.efficiency * _num(c.lift_slope * c.area) * _num(h.downwash_gradient()) * arm
    )
    assert lag[2, 2] == pytest.approx(z_wdot, rel=1e-9)
    assert lag[4, 2] == pytest.approx(-tail.x * z_wdot, rel=1e-9)
    # in straight flow alpha_dot does not depend on u_dot; nothing but w_dot columns
    np.testing.assert_allclose(np.delete(lag, 2, axis=1), 0.0, atol=1e-15)
    np.testing.assert_allclose(lag[[0, 1, 3, 5], 2], 0.0, atol=1e-15)


def test_downwash_lag_enters_the_dynamics_and_can_be_switched_off(presets):
    vehicle = presets["utp-tapered"]
    with_lag, without = build_model(vehicle), build_model(dataclasses.replace(vehicle, downwash_lag=False))
    x = with_lag.state_vector(u=0.3, w=0.02, q=0.01, theta=-0.3)
    u = with_lag.input_vector(net_buoyancy=0.1)
    np.testing.assert_allclose(without.acceleration_matrix(x, u), without.mass_matrix(u), atol=0)
    m_acc = with_lag.acceleration_matrix(x, u)
    assert m_acc[2, 2] > with_lag.mass_matrix(u)[2, 2]  # the lag adds apparent heave inertia
    # M_acc nu_dot = F (the same force residual; only the matrix of nu_dot changes)
    np.testing.assert_allclose(m_acc @ with_lag.xdot(x, u)[6:], with_lag.residual(x, u), atol=1e-12)
    np.testing.assert_allclose(with_lag.residual(x, u), without.residual(x, u), atol=0)


@pytest.mark.slow  # builds two geometry models
def test_downwash_lag_adds_pitch_damping_in_the_short_period(presets):
    """The alpha-dot term is stabilising: the oscillatory pitch-heave mode decays faster with it."""
    from glider_casadi import linearize, solve_steady_glide

    vehicle = presets["utp-rectangular"]
    rates = []
    for lag in (False, True):
        model = build_model(dataclasses.replace(vehicle, downwash_lag=lag))
        trim = solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
        eig = np.linalg.eigvals(linearize(model, trim, "longitudinal").A)
        rates.append(eig[np.abs(eig.imag) > 1e-6].real.max())
    assert rates[1] < rates[0] < 0


@pytest.mark.parametrize("alpha_deg, beta_deg", [(3.0, 0.0), (-5.0, 0.0), (2.0, 4.0)])
def test_hull_viscous_lift_is_normal_to_the_flow_with_the_hand_magnitude(presets, alpha_deg, beta_deg):
    """L = 1/2 rho d^2 c V^2 sin(a_c) cos(a_c), a_c the total angle between the hull axis and the
    flow, normal to the flow in the plane of the axis, at 0.65 L aft of the nose."""
    base = presets["utp-rectangular"]
    hull = dataclasses.replace(base.hull, viscous_lift_coefficient=1.2)
    vehicle = dataclasses.replace(base, hull=hull)
    speed = 0.35
    a, b = math.radians(alpha_deg), math.radians(beta_deg)
    vel = speed * np.array([math.cos(a) * math.cos(b), math.sin(b), math.sin(a) * math.cos(b)])
    f, m = (np.array(ca.DM(t)).ravel() for t in hydro.GeometryHydrodynamics(vehicle).hull_lift(ca.DM([*vel, 0, 0, 0])))
    angle = math.acos(vel[0] / speed)
    magnitude = 0.5 * vehicle.water_density * hull.diameter**2 * 1.2 * speed**2 * math.sin(angle) * math.cos(angle)
    assert np.linalg.norm(f) == pytest.approx(magnitude, rel=1e-9)
    assert f @ vel == pytest.approx(0.0, abs=1e-12)  # normal to the flow
    assert np.cross(vel, [1, 0, 0]) @ f == pytest.approx(0.0, abs=1e-12)  # in the plane of the axis
    if beta_deg == 0:
        assert f[2] == pytest.approx(
            -0.5 * vehicle.water_density * hull.diameter**2 * 1.2 * vel[0] ** 2 * vel[2] / speed
        )
    x_cp = hull.x_center + hull.length / 2 - 0.65 * hull.length
    np.testing.assert_allclose(m, np.cross([x_cp, 0, 0], f), atol=1e-15)


def test_hull_viscous_lift_is_off_by_default_and_enters_the_forces(presets):
    base = presets["utp-rectangular"]
    assert base.hull.viscous_lift_coefficient == 0.0
    on = dataclasses.replace(base, hull=dataclasses.replace(base.hull, viscous_lift_coefficient=1.2))
    nu = ca.DM([0.3, 0.0, 0.02, 0, 0, 0])
    diff = np.array(
        ca.DM(hydro.GeometryHydrodynamics(on).forces(nu) - hydro.GeometryHydrodynamics(base).forces(nu))
    ).ravel()
    f, m = (np.array(ca.DM(t)).ravel() for t in hydro.GeometryHydrodynamics(on).hull_lift(nu))
    np.testing.assert_allclose(diff, np.concatenate([f, m]), rtol=1e-9, atol=1e-15)


def test_polar_section_moment_of_a_rectangular_wing(presets):
    """A rectangular unswept polar wing with its quarter chord through the origin: the pitch
    moment about it is 1/2 rho eta V^2 c^2 b C_m(alpha_eff, Re_c) plus nothing else."""
    base = presets["utp-rectangular"]
    wing = dataclasses.replace(
        base.wing, x=0.0, z=0.0, sweep=0.0, taper=1.0, exposed_root_offset=0.0, section_model="polar"
    )
    vehicle = dataclasses.replace(base, wing=wing, horizontal_tail=None, vertical_tail=None)
    h = hydro.GeometryHydrodynamics(vehicle)
    speed, alpha = 0.3, math.radians(6.0)
    tau = np.array(ca.DM(h.forces(ca.DM([speed * math.cos(alpha), 0, speed * math.sin(alpha), 0, 0, 0])))).ravel()
    hull_only = dataclasses.replace(vehicle, wing=dataclasses.replace(wing, span=1e-3))
    c = hydro.surface_coefficients(vehicle, wing, False)
    polar = section_polar(wing.section)
    reynolds = speed * wing.root_chord / vehicle.kinematic_viscosity
    cm = _num(polar.cm(_num(c.effective_angle_factor) * alpha, reynolds))
    hull_moment = np.array(
        ca.DM(
            hydro.GeometryHydrodynamics(hull_only).forces(
                ca.DM([speed * math.cos(alpha), 0, speed * math.sin(alpha), 0, 0, 0])
            )
        )
    ).ravel()[4]
    expected = 0.5 * vehicle.water_density * wing.efficiency * speed**2 * wing.root_chord**2 * wing.span * cm
    assert abs(cm) > 1e-4  # a real moment to check
    # the stand-in 1 mm wing of the hull-only vehicle carries a moment 1e-5 of the wing's
    assert tau[4] - hull_moment == pytest.approx(expected, rel=1e-4)
