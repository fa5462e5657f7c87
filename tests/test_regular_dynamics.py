"""Dynamics regular at any speed and the energy balance (issue 25 item 4).

Independent truths: det and the symmetric part's eigenvalues of M_acc = M - A over 10^4 random
states (V in [0, 1] m/s, rotation up to 2 rad/s); the energy rate dE/dt = dE/dx f (CasADi AD of
the model's energy along its own f) against the power balance assembled term by term,
nu^T tau_hyd + omega . munk_correction + nu^T A nu_dot (the Kirchhoff terms do no work, the
restoring force is the gradient of the potential); simulations from rest and from a slow,
rotating start.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.hydro import hydrodynamics_for
from glider_casadi.parameters import with_parameters

N_STATES = 10_000


def _random_states(model, rng, n=N_STATES, max_rate=2.0, rotation=True):
    speed = rng.uniform(0.0, 1.0, n)
    direction = rng.normal(size=(3, n))
    direction /= np.linalg.norm(direction, axis=0)
    x = np.zeros((12, n))
    x[2] = rng.uniform(0, 200, n)
    x[3], x[4], x[5] = rng.uniform(-0.6, 0.6, n), rng.uniform(-0.8, 0.8, n), rng.uniform(-3, 3, n)
    x[6:9] = direction * speed
    if rotation:
        x[9:12] = rng.uniform(-max_rate, max_rate, (3, n))
    return x, speed


def _random_inputs(model, rng, n=N_STATES):
    lo, hi = model.input_bounds()
    return lo[:, None] + (hi - lo)[:, None] * rng.uniform(0, 1, (len(lo), n))


@pytest.mark.parametrize("name", ["utp-tapered", "utp-rectangular"])
def test_acceleration_matrix_is_positive_definite_at_every_state(model_of, name):
    model = model_of(name)
    assert model.vehicle.downwash_lag  # the default: the lag is on
    rng = np.random.default_rng(25)
    for max_rate in (0.05, 0.5, 2.0):
        x, speed = _random_states(model, rng, max_rate=max_rate)
        u = _random_inputs(model, rng)
        m_acc = np.array(model.M_acc.map(N_STATES)(x, u, model.p)).reshape(6, N_STATES, 6).transpose(1, 0, 2)
        m = np.array(model.M.map(N_STATES)(u, model.p)).reshape(6, N_STATES, 6).transpose(1, 0, 2)
        ratio = np.linalg.det(m_acc) / np.linalg.det(m)
        symmetric = 0.5 * (m_acc + m_acc.transpose(0, 2, 1))
        lowest = np.linalg.eigvalsh(symmetric)[:, 0]
        assert np.all(ratio > 0.3), (max_rate, speed[np.argmin(ratio)], ratio.min())
        assert np.all(lowest > 0), (max_rate, lowest.min())
        assert np.min(speed) < 1e-3  # the sample reaches rest


@pytest.mark.parametrize(
    "x0",
    [
        {"D": 10.0},  # from rest
        {"D": 10.0, "u": 0.01, "q": 0.3},  # slow and rotating (failed at t = 0.31 s before the floor)
        {"D": 10.0, "u": 0.003, "w": -0.002, "p": 0.2, "q": -0.4, "r": 0.3},
    ],
)
def test_low_speed_simulations_run(model_of, x0):
    model = model_of("utp-tapered")
    u = model.input_vector(net_buoyancy=0.1)
    sim = gc.simulate(model, model.state_vector(**x0), 60.0, u=u, dt=0.5)
    assert np.all(np.isfinite(sim.x))
    assert sim.depth[-1] > x0["D"] + 1.0  # heavy: it sinks and starts to glide
    assert 0.05 < sim.speed[-1] < 1.0


def _power_functions(model):
    """(x, u, p) -> (dE/dt, nu^T tau, omega . munk, nu^T A nu_dot) of the model."""
    x, u, p = ca.SX.sym("x", 12), ca.SX.sym("u", len(model.input_names)), ca.SX.sym("p", len(model.param_names))
    energy = model.terms(x, u, p)[3]
    xdot = model.f(x, u, p)
    rate = ca.jacobian(energy, x) @ xdot
    nu, nu_dot = x[6:12], xdot[6:12]
    tau = model.terms(x, u, p)[0]
    hydro = hydrodynamics_for(with_parameters(model.vehicle, p), model.vehicle)
    munk = ca.dot(nu[3:6], hydro.munk_correction(nu))
    lag = ca.dot(nu, (model.M(u, p) - model.M_acc(x, u, p)) @ nu_dot)
    return ca.Function("power", [x, u, p], [rate, ca.dot(nu, tau), munk, lag])


@pytest.mark.parametrize("lag", [True, False])
def test_energy_rate_is_the_power_of_the_non_conservative_terms(presets, model_of, lag):
    vehicle = dataclasses.replace(presets["utp-tapered"], downwash_lag=lag)
    model = model_of("utp-tapered") if lag else gc.build_model(vehicle)
    rng = np.random.default_rng(7)
    n = 4000
    x, speed = _random_states(model, rng, n=n, max_rate=0.5)
    x[6:9] *= 0.3 / 1.0  # flight speeds 0-0.3 m/s
    u = _random_inputs(model, rng, n=n)
    rate, hydro, munk, lag_power = (np.array(v).ravel() for v in _power_functions(model).map(n)(x, u, model.p))
    scale = np.abs(hydro) + np.abs(munk) + np.abs(lag_power) + 1e-9
    np.testing.assert_allclose(rate, hydro + munk + lag_power, rtol=0, atol=1e-8 * scale.max())
    # the hydrodynamic forces are passive: each strip force opposes or is normal to its local
    # velocity, the hull's crossflow drag opposes the crossflow, its viscous lift is normal
    assert np.all(hydro <= 1e-10), hydro.max()
    if not lag:
        assert np.all(lag_power == 0)
    # without rotation no Munk couple is removed: the passive configuration loses energy
    x0 = x.copy()
    x0[9:12] = 0.0
    rate0, _, munk0, lag0 = (np.array(v).ravel() for v in _power_functions(model).map(n)(x0, u, model.p))
    assert np.all(munk0 == 0)
    if not lag:
        assert np.all(rate0 <= 1e-10), rate0.max()
    # with rotation the removed Munk couples (and the lag, when on) do work of either sign
    assert munk.max() > 0 and munk.min() < 0
