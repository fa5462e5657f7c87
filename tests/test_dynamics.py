"""The symbolic 6-DOF model: equilibria, conservation, symmetry, evaluation paths, AD, kinematics,
rigid-body and restoring terms written out by hand (physics.md §1-§3, §5)."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from glider_casadi import dynamics
from glider_casadi.dynamics import STATE_NAMES, build_model
from glider_casadi.errors import ModelError
from glider_casadi.hydro import hydrodynamics_for
from glider_casadi.parameters import parameter_values

LON = [STATE_NAMES.index(n) for n in ("u", "w", "q", "theta")]
LAT = [STATE_NAMES.index(n) for n in ("v", "p", "r", "phi")]
LATERAL_OUT = [STATE_NAMES.index(n) for n in ("v", "p", "r", "phi", "psi", "E")]
MIRROR = np.diag([1.0 if n in ("N", "D", "theta", "u", "w", "q") else -1.0 for n in STATE_NAMES])


def _moving_state(model, **overrides):
    values = dict(
        N=3.0, E=-2.0, D=40.0, phi=0.25, theta=-0.35, psi=0.7, u=0.31, v=0.03, w=0.025, p=0.04, q=-0.03, r=0.05
    )
    values.update(overrides)
    return model.state_vector(**values)


def _active_inputs(model, **overrides):
    values = {"net_buoyancy": 0.12, "movable_mass_x": 0.012, "roll_mass_angle": 0.3, "elevator": 0.05, "rudder": -0.04}
    values.update(overrides)
    return model.input_vector(**{k: v for k, v in values.items() if k in model.input_names})


def _hand_mass_budget(vehicle, m0, movable_x, gamma):
    """(m, r_g, volume, r_b, I_o) of the frozen vehicle, computed here from the TOML quantities."""
    mass = vehicle.mass
    rho = vehicle.water_density
    mv = mass.movable
    r_s = np.array(mass.static_cg)
    radius = mv.eccentric_radius
    r_p = np.array([movable_x, -radius * math.sin(gamma), mv.axis_z + radius * math.cos(gamma)])
    r_bal = np.array(mass.ballast.position)
    neutral = mass.static_mass + mv.mass
    c, s = math.cos(gamma), math.sin(gamma)
    rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def point(m, r):  # inertia of a point mass about the origin: m (|r|^2 I - r r^T)
        return m * (r @ r * np.eye(3) - np.outer(r, r))

    inertia = (
        np.array(mass.static_inertia)
        + point(mass.static_mass, r_s)
        + rx @ np.array(mv.inertia) @ rx.T
        + point(mv.mass, r_p)
    )
    if mass.ballast.kind == "pump":
        m = neutral + m0
        r_g = (mass.static_mass * r_s + mv.mass * r_p + m0 * r_bal) / m
        inertia = inertia + point(m0, r_bal)
        volume = neutral / rho
        r_b = np.array(mass.buoyancy_center)
    else:
        m = neutral
        r_g = (mass.static_mass * r_s + mv.mass * r_p) / m
        v0, dv = neutral / rho, -m0 / rho
        volume = v0 + dv
        r_b = (v0 * np.array(mass.buoyancy_center) + dv * r_bal) / volume
    return m, r_g, volume, r_b, inertia


# ----------------------------------------------------------------------------- (1) equilibrium at rest
def test_neutral_vehicle_at_rest_is_an_equilibrium(models, presets, preset_name):
    model, vehicle = models[preset_name], presets[preset_name]
    u = model.input_vector(net_buoyancy=0.0)
    if "roll_mass_angle" in model.input_names:
        assert u[model.input_index("roll_mass_angle")] == 0.0
    # CG below CB, on the vertical through it
    props = dynamics.mass_properties(vehicle, 0.0)
    cg, cb = np.array(props.cg).ravel(), np.array(props.buoyancy_center).ravel()
    assert cg[2] > cb[2]
    np.testing.assert_allclose(cg[:2], cb[:2], rtol=0, atol=1e-15)
    for x in (np.zeros(12), model.state_vector(N=10.0, E=-4.0, D=200.0, psi=2.0)):  # N, E, D, psi are cyclic
        np.testing.assert_allclose(model.xdot(x, u), 0.0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.residual(x, u), 0.0, rtol=0, atol=1e-12)


def test_actuator_signs_at_rest(models, preset_name):
    """Heavy sinks, forward mass pitches nose-down, positive roll-mass angle (to port) rolls to port."""
    model = models[preset_name]
    x = np.zeros(12)
    w, q, p = (model.state_index(n) for n in ("w", "q", "p"))
    assert model.xdot(x, model.input_vector(net_buoyancy=0.1))[w] > 0
    assert model.xdot(x, model.input_vector(net_buoyancy=-0.1))[w] < 0
    assert model.xdot(x, model.input_vector(movable_mass_x=0.03))[q] < 0
    assert model.xdot(x, model.input_vector(movable_mass_x=-0.03))[q] > 0
    if "roll_mass_angle" in model.input_names:
        assert model.xdot(x, model.input_vector(roll_mass_angle=0.3))[p] < 0


def test_pendulum_restoring_at_rest(models, preset_name):
    """CG below CB: a pitched or rolled vehicle at rest accelerates back towards level."""
    model = models[preset_name]
    u = model.input_vector(net_buoyancy=0.0)
    q, p = model.state_index("q"), model.state_index("p")
    assert model.xdot(model.state_vector(theta=0.3), u)[q] < 0
    assert model.xdot(model.state_vector(theta=-0.3), u)[q] > 0
    assert model.xdot(model.state_vector(phi=0.3), u)[p] < 0


# ----------------------------------------------------------------------------- (2) energy
def _integrate(model, x0, u, t_end=20.0, n=21):
    x = ca.MX.sym("x", 12)
    ode = {"x": x, "ode": model.f(x, u, model.p)}
    grid = np.linspace(0.0, t_end, n)
    integrator = ca.integrator("sim", "cvodes", ode, 0.0, grid[1:], {"reltol": 1e-10, "abstol": 1e-12})
    xs = np.array(integrator(x0=x0)["xf"])
    return np.column_stack([x0, xs])


def _energy(model, x, u):
    return float(model.terms(x, u, model.p)[3])


def test_ideal_fluid_conserves_energy(ideal_models, preset_name):
    model = ideal_models[preset_name]
    assert not model.viscous
    u = _active_inputs(model, net_buoyancy=0.0, elevator=0.0, rudder=0.0)
    x0 = _moving_state(model, phi=0.3, theta=-0.4, u=0.3, v=0.05, w=0.04, p=0.1, q=-0.08, r=0.06)
    traj = _integrate(model, x0, u)
    energies = np.array([_energy(model, traj[:, k], u) for k in range(traj.shape[1])])
    kinetic0 = 0.5 * x0[6:] @ model.mass_matrix(u) @ x0[6:]
    # the motion is not trivial: kinetic and potential energy exchange visibly
    kinetic = np.array([0.5 * traj[6:, k] @ model.mass_matrix(u) @ traj[6:, k] for k in range(traj.shape[1])])
    assert np.ptp(kinetic) > 1e-2 * kinetic0
    np.testing.assert_allclose(energies, energies[0], rtol=0, atol=1e-7 * kinetic0)


def test_energy_is_kinetic_plus_potential_by_hand(ideal_models, presets):
    """E = 1/2 nu^T M nu - (W - B) D - (W r_g - B r_b) . R^T e3 for a heavy, trimmed-off vehicle."""
    vehicle = presets["utp-tapered"]
    model = ideal_models["utp-tapered"]
    m0, xp, gamma = 0.1, 0.02, 0.2
    u = model.input_vector(net_buoyancy=m0, movable_mass_x=xp, roll_mass_angle=gamma)
    x = _moving_state(model)
    m, r_g, volume, r_b, _ = _hand_mass_budget(vehicle, m0, xp, gamma)
    g = vehicle.gravity
    weight, buoyancy = m * g, vehicle.water_density * g * volume
    phi, theta = x[3], x[4]
    k = np.array([-math.sin(theta), math.cos(theta) * math.sin(phi), math.cos(theta) * math.cos(phi)])
    nu = x[6:]
    expected = 0.5 * nu @ model.mass_matrix(u) @ nu - (weight - buoyancy) * x[2] - (weight * r_g - buoyancy * r_b) @ k
    assert _energy(model, x, u) == pytest.approx(expected, rel=1e-12)


def test_viscous_build_up_dissipates_energy(models, geometry_preset_name):
    """Energy decreases along this motion. The hydrodynamic forces are passive (every strip force
    opposes or is normal to its local velocity); the two non-passive terms, the removed Munk
    couples of the surfaces and the downwash lag, do work of either sign when the vehicle rotates
    (tests/test_regular_dynamics.py) and are small beside the drag here."""
    model = models[geometry_preset_name]
    u = _active_inputs(model, net_buoyancy=0.0, elevator=0.0, rudder=0.0)
    x0 = _moving_state(model)
    traj = _integrate(model, x0, u, t_end=10.0, n=41)
    energies = np.array([_energy(model, traj[:, k], u) for k in range(traj.shape[1])])
    assert np.all(np.diff(energies) <= 1e-9)
    assert energies[-1] < energies[0] - 1e-3


# ----------------------------------------------------------------------------- (3) mirror symmetry
def _longitudinal_states(model, rng, n=5):
    for _ in range(n):
        yield model.state_vector(
            N=rng.uniform(-5, 5),
            D=rng.uniform(0, 100),
            theta=rng.uniform(-0.8, 0.8),
            u=rng.uniform(0.1, 0.5),
            w=rng.uniform(-0.05, 0.05),
            q=rng.uniform(-0.1, 0.1),
        )


def _longitudinal_inputs(model, rng):
    return _active_inputs(
        model,
        net_buoyancy=rng.uniform(-0.2, 0.2),
        movable_mass_x=rng.uniform(-0.04, 0.04),
        roll_mass_angle=0.0,
        elevator=rng.uniform(-0.2, 0.2),
        rudder=0.0,
    )


def test_longitudinal_motion_stays_longitudinal(models, preset_name, rng):
    model = models[preset_name]
    for x in _longitudinal_states(model, rng):
        xdot = model.xdot(x, _longitudinal_inputs(model, rng))
        # exactly zero up to the rounding of summing starboard and port strips (1e-17 here)
        np.testing.assert_allclose(xdot[LATERAL_OUT], 0.0, rtol=0, atol=1e-15)
        assert np.abs(xdot[LON]).max() > 1e-4  # the longitudinal motion is not trivial


def test_jacobian_decouples_longitudinal_and_lateral(models, preset_name, rng):
    model = models[preset_name]
    x_sym = ca.SX.sym("x", 12)
    u_sym = ca.SX.sym("u", len(model.input_names))
    jac = ca.Function("jacobian_x", [x_sym, u_sym], [ca.jacobian(model.f(x_sym, u_sym, model.p), x_sym)])
    for x in _longitudinal_states(model, rng, n=3):
        a = np.array(jac(x, _longitudinal_inputs(model, rng)))
        np.testing.assert_allclose(a[np.ix_(LON, LAT)], 0.0, rtol=0, atol=1e-14)
        np.testing.assert_allclose(a[np.ix_(LAT, LON)], 0.0, rtol=0, atol=1e-14)
        assert np.abs(a[np.ix_(LAT, LAT)]).max() > 1e-2 and np.abs(a[np.ix_(LON, LON)]).max() > 1e-2


def test_mirrored_state_gives_mirrored_xdot(models, preset_name, rng):
    model = models[preset_name]
    lateral_inputs = [model.input_names.index(n) for n in ("roll_mass_angle", "rudder") if n in model.input_names]
    for _ in range(5):
        x = _moving_state(
            model,
            phi=rng.uniform(-0.6, 0.6),
            theta=rng.uniform(-0.6, 0.6),
            psi=rng.uniform(-3, 3),
            v=rng.uniform(-0.05, 0.05),
            p=rng.uniform(-0.1, 0.1),
            r=rng.uniform(-0.1, 0.1),
            E=rng.uniform(-5, 5),
        )
        u = _active_inputs(model, roll_mass_angle=rng.uniform(-0.5, 0.5), rudder=rng.uniform(-0.2, 0.2))
        u_mirror = u.copy()
        u_mirror[lateral_inputs] *= -1
        xdot = model.xdot(x, u)
        assert np.abs(xdot[LATERAL_OUT]).max() > 1e-3  # a genuinely asymmetric state
        np.testing.assert_allclose(model.xdot(MIRROR @ x, u_mirror), MIRROR @ xdot, rtol=0, atol=1e-14)


# ----------------------------------------------------------------------------- (4) evaluation paths
def _float_xdot(vehicle, x, u):
    terms = dynamics.dynamics_terms(vehicle, ca.DM(x), ca.DM(u))
    nu_dot = np.linalg.solve(np.array(terms.acceleration_matrix), np.array(terms.residual).ravel())
    return np.concatenate([np.array(terms.kinematics).ravel(), nu_dot]), terms


def test_sx_mx_and_float_evaluation_agree(models, mx_models, presets, preset_name):
    model, mx, vehicle = models[preset_name], mx_models[preset_name], presets[preset_name]
    assert mx.symbolic == "MX"
    x, u = _moving_state(model), _active_inputs(model)
    sx_xdot = model.xdot(x, u)
    float_xdot, terms = _float_xdot(vehicle, x, u)
    assert isinstance(terms.residual, ca.DM)
    scale = np.abs(sx_xdot).max()
    np.testing.assert_allclose(mx.xdot(x, u), sx_xdot, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(float_xdot, sx_xdot, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(mx.residual(x, u), model.residual(x, u), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.array(terms.residual).ravel(), model.residual(x, u), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(mx.mass_matrix(u), model.mass_matrix(u), rtol=1e-13, atol=1e-13)


def test_model_serves_a_changed_vehicle_through_p(models, presets):
    """One compiled model, another parameter vector: same result as a model built for that vehicle."""
    model = models["utp-tapered"]
    vehicle = presets["utp-tapered"]
    other = dataclasses.replace(vehicle, wing=dataclasses.replace(vehicle.wing, root_chord=0.15, taper=0.7))
    x, u = _moving_state(model), _active_inputs(model)
    via_p = model.xdot(x, u, model.parameters_of(other))
    direct, _ = _float_xdot(other, x, u)
    np.testing.assert_allclose(via_p, direct, rtol=1e-12, atol=1e-14)
    assert np.abs(via_p - model.xdot(x, u)).max() > 1e-4


# ----------------------------------------------------------------------------- (5) AD vs FD
def test_jacobians_match_central_differences(models, preset_name):
    model = models[preset_name]
    x0, u0 = _moving_state(model), _active_inputs(model)
    x_sym = ca.SX.sym("x", 12)
    u_sym = ca.SX.sym("u", len(model.input_names))
    f = model.f(x_sym, u_sym, model.p)
    jac = ca.Function("jacobian_x", [x_sym, u_sym], [ca.jacobian(f, x_sym), ca.jacobian(f, u_sym)])
    a, b = (np.array(m) for m in jac(x0, u0))
    h = 1e-6
    a_fd = np.column_stack([(model.xdot(x0 + h * e, u0) - model.xdot(x0 - h * e, u0)) / (2 * h) for e in np.eye(12)])
    b_fd = np.column_stack(
        [(model.xdot(x0, u0 + h * e) - model.xdot(x0, u0 - h * e)) / (2 * h) for e in np.eye(len(u0))]
    )
    np.testing.assert_allclose(a, a_fd, rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(b, b_fd, rtol=1e-5, atol=1e-8)


# ----------------------------------------------------------------------------- (6) M nu_dot = F
def test_mass_matrix_times_acceleration_is_the_residual(models, preset_name):
    model = models[preset_name]
    x, u = _moving_state(model), _active_inputs(model)
    m = model.mass_matrix(u)
    np.testing.assert_allclose(m, np.array(model.M(u, model.p)), rtol=0, atol=0)
    nu_dot = model.xdot(x, u)[6:]
    np.testing.assert_allclose(model.acceleration_matrix(x, u) @ nu_dot, model.residual(x, u), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-13)
    assert np.all(np.linalg.eigvalsh(m) > 0)


def test_residual_is_the_sum_of_its_terms(models, preset_name):
    model = models[preset_name]
    x, u = _moving_state(model), _active_inputs(model)
    tau, coriolis, restoring, _ = (np.array(t).ravel() for t in model.terms(x, u, model.p))
    np.testing.assert_allclose(tau + coriolis - restoring, model.residual(x, u), rtol=1e-14, atol=1e-15)


def test_rigid_body_mass_matrix_by_hand(models, presets, preset_name):
    """M - M_A = [[m I, -m S(r_g)], [m S(r_g), I_o]] with the component rows of physics.md §2.1."""
    model, vehicle = models[preset_name], presets[preset_name]
    m0, xp, gamma = 0.08, -0.015, 0.25
    u = _active_inputs(model, net_buoyancy=m0, movable_mass_x=xp, roll_mass_angle=gamma)
    m, (xg, yg, zg), _, _, inertia = _hand_mass_budget(vehicle, m0, xp, gamma)
    expected = np.zeros((6, 6))
    expected[:3, :3] = m * np.eye(3)
    expected[:3, 3:] = [[0, m * zg, -m * yg], [-m * zg, 0, m * xg], [m * yg, -m * xg, 0]]
    expected[3:, :3] = expected[:3, 3:].T
    expected[3:, 3:] = inertia
    added = np.array(hydrodynamics_for(vehicle).added_mass())
    np.testing.assert_allclose(model.mass_matrix(u) - added, expected, rtol=1e-12, atol=1e-14)


def test_coriolis_terms_by_hand(models, preset_name):
    """Kirchhoff form: -C(nu) nu = [p1 x nu2 ; p1 x nu1 + p2 x nu2] with p = M nu (physics.md §2.3),
    plus the model's documented Munk correction (surfaces' couple or measured-K option); the
    ideal-fluid Coriolis force (viscous=False, no correction) does no work."""
    from glider_casadi.hydro import hydrodynamics_for

    model = models[preset_name]
    x, u = _moving_state(model), _active_inputs(model)
    nu = x[6:]
    mom = model.mass_matrix(u) @ nu
    expected = np.concatenate([np.cross(mom[:3], nu[3:]), np.cross(mom[:3], nu[:3]) + np.cross(mom[3:], nu[3:])])
    correction = np.array(hydrodynamics_for(model.vehicle).munk_correction(nu)).ravel()
    coriolis = np.array(model.terms(x, u, model.p)[1]).ravel()
    np.testing.assert_allclose(coriolis, expected + np.concatenate([np.zeros(3), correction]), rtol=1e-12, atol=1e-15)
    ideal = build_model(model.vehicle, viscous=False)
    coriolis_ideal = np.array(ideal.terms(x, u, ideal.p)[1]).ravel()
    np.testing.assert_allclose(coriolis_ideal, expected, rtol=1e-12, atol=1e-15)
    assert nu @ coriolis_ideal == pytest.approx(0.0, abs=1e-14)


# ----------------------------------------------------------------------------- (7) kinematics
def test_kinematics_by_hand(models, preset_name, rng):
    model = models[preset_name]
    u = _active_inputs(model)
    for _ in range(5):
        phi, theta, psi = rng.uniform(-1, 1), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)
        uu, v, w, p, q, r = rng.normal(scale=[0.3, 0.05, 0.05, 0.1, 0.1, 0.1])
        x = model.state_vector(phi=phi, theta=theta, psi=psi, u=uu, v=v, w=w, p=p, q=q, r=r, D=10.0)
        xdot = model.xdot(x, u)
        sf, cf, st, ct, tt = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.tan(theta)
        d_dot = -uu * st + v * ct * sf + w * ct * cf
        assert xdot[model.state_index("D")] == pytest.approx(d_dot, rel=1e-13, abs=1e-16)
        # N_dot, E_dot from the first two rows of R_zyx (physics.md §1)
        sp, cp = math.sin(psi), math.cos(psi)
        n_dot = cp * ct * uu + (-sp * cf + cp * st * sf) * v + (sp * sf + cp * cf * st) * w
        e_dot = sp * ct * uu + (cp * cf + sf * st * sp) * v + (-cp * sf + st * sp * cf) * w
        assert xdot[model.state_index("N")] == pytest.approx(n_dot, rel=1e-13, abs=1e-16)
        assert xdot[model.state_index("E")] == pytest.approx(e_dot, rel=1e-13, abs=1e-16)
        euler = [p + (q * sf + r * cf) * tt, q * cf - r * sf, (q * sf + r * cf) / ct]
        np.testing.assert_allclose(xdot[3:6], euler, rtol=1e-13, atol=1e-16)


def test_depth_rate_does_not_depend_on_heading(models):
    model = models["utp-rectangular"]
    u = _active_inputs(model)
    d = model.state_index("D")
    rates = [model.xdot(_moving_state(model, psi=psi), u)[d] for psi in (-2.0, 0.0, 1.0, 3.0)]
    np.testing.assert_allclose(rates, rates[0], rtol=1e-14, atol=0)


# ----------------------------------------------------------------------------- (8) restoring forces
def _bladder_variant(vehicle):
    mass = dataclasses.replace(
        vehicle.mass,
        buoyancy_center=(0.004, 0.0, -0.003),
        ballast=dataclasses.replace(vehicle.mass.ballast, kind="bladder", position=(-0.3, 0.01, -0.02)),
    )
    return dataclasses.replace(vehicle, mass=mass)


@pytest.mark.parametrize("variant", ["pump", "bladder"])
def test_restoring_forces_by_hand(presets, preset_name, variant, rng):
    vehicle = presets[preset_name]
    if variant == "bladder":
        vehicle = _bladder_variant(vehicle)
    model = build_model(vehicle, viscous=False) if variant == "bladder" else None
    g = vehicle.gravity
    for _ in range(4):
        m0, xp, gamma = rng.uniform(-0.2, 0.2), rng.uniform(-0.04, 0.04), rng.uniform(-0.8, 0.8)
        phi, theta = rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2)
        m, (xg, yg, zg), volume, (xb, yb, zb), _ = _hand_mass_budget(vehicle, m0, xp, gamma)
        weight, buoyancy = m * g, vehicle.water_density * g * volume
        sf, cf, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
        expected = np.array(
            [
                (weight - buoyancy) * st,
                -(weight - buoyancy) * ct * sf,
                -(weight - buoyancy) * ct * cf,
                -(yg * weight - yb * buoyancy) * ct * cf + (zg * weight - zb * buoyancy) * ct * sf,
                (zg * weight - zb * buoyancy) * st + (xg * weight - xb * buoyancy) * ct * cf,
                -(xg * weight - xb * buoyancy) * ct * sf - (yg * weight - yb * buoyancy) * st,
            ]
        )
        props = dynamics.mass_properties(vehicle, m0, xp, gamma)
        got = np.array(dynamics.restoring_forces(vehicle, props, phi, theta)).ravel()
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
        assert m - vehicle.water_density * volume == pytest.approx(m0, abs=1e-12)  # m0 is the net buoyancy
        if model is not None:
            x = model.state_vector(phi=phi, theta=theta, u=0.2)
            u = _active_inputs(model, net_buoyancy=m0, movable_mass_x=xp, roll_mass_angle=gamma)
            np.testing.assert_allclose(
                np.array(model.terms(x, u, model.p)[2]).ravel(), expected, rtol=1e-12, atol=1e-12
            )


# ----------------------------------------------------------------------------- model interface
def test_model_names_and_errors(models):
    model = models["utp-tapered"]
    assert model.state_names == STATE_NAMES
    assert model.input_names == ("net_buoyancy", "movable_mass_x", "roll_mass_angle", "elevator", "rudder")
    assert models["slocum-like"].input_names == ("net_buoyancy", "movable_mass_x", "roll_mass_angle")
    assert model.f.name_in() == ["x", "u", "p"] and model.f.name_out() == ["xdot"]
    with pytest.raises(ModelError, match="state must be one of"):
        model.state_index("alpha")
    with pytest.raises(ModelError, match="input must be one of"):
        models["slocum-like"].input_vector(elevator=0.1)
    with pytest.raises(ModelError, match="symbolic must be 'SX' or 'MX'"):
        build_model(model.vehicle, "DM")
    with pytest.raises(ModelError, match="does not have the structure"):
        model.parameters_of(models["slocum-like"].vehicle)
    np.testing.assert_array_equal(model.p, parameter_values(model.vehicle))


def test_residual_is_differentiable_in_geometry_parameters():
    """Geometry is a CasADi parameter: dF/dp by AD matches central differences for the wing chord,
    taper and position and the CG height (so an optimiser can move them with exact gradients)."""
    import casadi as ca

    from glider_casadi import build_model, load_vehicle

    model = build_model(load_vehicle("utp-tapered"))
    x = model.state_vector(theta=-0.4, u=0.29, w=0.012, q=0.01, v=0.005, r=0.003)
    u = model.input_vector(net_buoyancy=0.09, movable_mass_x=0.02, elevator=0.01)
    p_sym = ca.SX.sym("p", len(model.param_names))
    jac = ca.Function("dFdp", [p_sym], [ca.jacobian(model.F(x, u, p_sym), p_sym)])
    ad = np.array(jac(model.p))
    for name in ("wing.root_chord", "wing.taper", "wing.x", "mass.static_cg[2]", "hull.diameter"):
        i = model.param_index(name)
        h = 1e-6 * max(1.0, abs(model.p[i]))
        plus, minus = model.p.copy(), model.p.copy()
        plus[i] += h
        minus[i] -= h
        fd = (model.residual(x, u, plus) - model.residual(x, u, minus)) / (2 * h)
        np.testing.assert_allclose(ad[:, i], fd, rtol=1e-5, atol=1e-8 * max(1.0, np.abs(fd).max()), err_msg=name)
        assert np.abs(ad[:, i]).max() > 0, name


@pytest.mark.slow  # builds two geometry models
def test_free_flooding_water_adds_mass_and_inertia_not_buoyancy(presets):
    """Water entrained inside the envelope (3.7 L of the utp hull's fairing) moves with the vehicle:
    the mass matrix grows by rho V in the translational diagonal and by its point inertia, net
    forces do not change (its weight and buoyancy act at the same point), so trims are the same;
    and the envelope then matches the mass budget."""
    import glider_casadi as gc
    from glider_casadi.geometry import hull_volume
    from glider_casadi.vehicle_checks import vehicle_warnings

    base = presets["utp-tapered"]
    volume = float(hull_volume(base.hull)) - base.mass.neutral_mass / base.water_density
    centre = (0.1, 0.0, 0.02)
    flooded = dataclasses.replace(
        base, mass=dataclasses.replace(base.mass, free_flooding_volume=volume, free_flooding_center=centre)
    )
    dry_model, wet_model = build_model(base), build_model(flooded)
    u = dry_model.input_vector(net_buoyancy=0.1)
    extra = np.array(wet_model.mass_matrix(u)) - np.array(dry_model.mass_matrix(u))
    m_ff = base.water_density * volume
    r = np.array(centre)
    skew_r = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    expected = np.block([[m_ff * np.eye(3), -m_ff * skew_r], [m_ff * skew_r, -m_ff * skew_r @ skew_r]])
    np.testing.assert_allclose(extra, expected, atol=1e-10)
    dry = gc.solve_steady_glide(dry_model, flight_path_angle=math.radians(-25), speed=0.3)
    wet = gc.solve_steady_glide(wet_model, flight_path_angle=math.radians(-25), speed=0.3)
    np.testing.assert_allclose(wet.u, dry.u, rtol=1e-9, atol=1e-12)
    assert not any("hull envelope displaces" in w for w in vehicle_warnings(flooded))
