"""The sliding mass as a moving body (issue 25 item 5, Leonard & Graver's moving point mass).

Independent truths: the total energy 1/2 nu^T M nu + m_p v_p b^T nu + 1/2 m_p v_p^2 + potential
of a free (unforced) sliding mass in an ideal fluid is conserved (the equations come from the
momentum balance, the energy from the Lagrangian); trims are equilibria; a fast servo
approaches the frozen-mass model given the same position step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.actuators import MovingMassModel
from glider_casadi.errors import ModelError


def test_free_sliding_mass_conserves_energy_in_an_ideal_fluid(presets):
    ideal = gc.build_model(presets["utp-tapered"], viscous=False)
    moving = MovingMassModel(ideal, "force")
    x0 = np.zeros(14)
    x0[2:12] = [10.0, 0.2, -0.3, 0.0, 0.3, 0.02, 0.03, 0.05, -0.04, 0.03]
    x0[12:] = [0.01, 0.02]
    u = ideal.input_vector(net_buoyancy=0.05, roll_mass_angle=0.2)
    u[ideal.input_index("movable_mass_x")] = 0.0  # no actuator force: the mass slides freely
    t, x = moving.simulate(x0, 2.0, u, dt=0.25, p=ideal.p)
    energy = np.array([float(moving.energy(xi, u, ideal.p)) for xi in x])
    assert abs(x[-1, 12] - x0[12]) > 0.5  # the mass moved a long way (no rail end modelled)
    kinetic = 0.5 * 0.3**2 * 40
    np.testing.assert_allclose(energy, energy[0], rtol=0, atol=1e-6 * kinetic)


@pytest.mark.parametrize("drive", ["force", "position"])
def test_trims_are_equilibria_with_the_mass_held(model_of, drive):
    model = model_of("utp-tapered")
    trim = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    moving = MovingMassModel(model, drive, rate_limit=0.005)
    x, u = moving.steady_state(trim)
    xdot = np.array(moving.f(x, u, trim.p)).ravel()
    assert np.abs(xdot[3:]).max() < 1e-12
    if drive == "force":  # the holding force balances gravity along the rail: m_p g sin(theta)
        mp = model.vehicle.mass.movable.mass
        assert u[model.input_index("movable_mass_x")] == pytest.approx(mp * 9.81 * math.sin(trim.theta), rel=1e-3)


def test_rate_limited_servo_and_the_frozen_limit(model_of):
    model = model_of("utp-tapered")
    trim = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    slow = MovingMassModel(model, "position", rate_limit=0.004)
    x, u = slow.steady_state(trim)
    u[model.input_index("movable_mass_x")] += 0.02
    t, xs = slow.simulate(x, 20.0, u, dt=0.25, p=trim.p)
    rate = np.diff(xs[:, 12]) / 0.25
    assert rate.max() <= 0.004 * (1 + 1e-6) and rate.max() > 0.0039
    assert xs[-1, 12] == pytest.approx(x[12] + 0.02, abs=1e-4)
    fast = MovingMassModel(model, "position", rate_limit=1.0, position_bandwidth=50.0, velocity_bandwidth=200.0)
    t, xf = fast.simulate(x, 30.0, u, dt=0.5, p=trim.p)
    frozen = gc.simulate(model, trim.x, 30.0, u=u, dt=0.5)
    # close, not equal: the frozen model moves the mass's weight instantly, the moving mass
    # pushes the hull back while it moves (recoil m_p dx / m = 3 mm here) and its reaction couples
    # into pitch through the hull's mass matrix
    difference = np.abs(xf[:, 3:12] - frozen.x[:, 3:12]).max()
    assert 1e-4 < difference < 1e-2
    assert np.abs(xf[:, 4] - xf[0, 4]).max() > 0.05  # the step pitches the glider (not a trivial comparison)


def test_bad_requests_are_refused(model_of):
    model = model_of("utp-tapered")
    with pytest.raises(ModelError, match="drive must be one of"):
        MovingMassModel(model, "spring")
    with pytest.raises(ModelError, match="positive rate limit"):
        MovingMassModel(model, "position", rate_limit=-1.0)
