"""Indicial (R.T. Jones two-state) unsteady lift (issue 25 item 3).

Independent truths: Theodorsen's function from Hankel functions against its published values
(Bisplinghoff, Ashley & Halfman, Aeroelasticity, table 5-1: F + iG at k = 0.1, 0.5); the
linearised indicial model's captive-plunge frequency response against Theodorsen's C(k)
(|C| within 2 %, phase within 1 deg at k = 0.05, 0.1, 0.2, 0.5); with zero indicial gains the
model's eigenvalues are the quasi-steady model's plus the states' own poles -b_i 2V/c.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi import unsteady_lift as ul
from glider_casadi.dynamics import STATE_NAMES
from glider_casadi.errors import ModelError, VehicleValidationError

K = np.array([0.05, 0.1, 0.2, 0.5])


@pytest.fixture(scope="module")
def indicial(presets):
    v = presets["utp-tapered"]
    v = dataclasses.replace(
        v,
        wing=dataclasses.replace(v.wing, unsteady_lift="indicial"),
        horizontal_tail=dataclasses.replace(v.horizontal_tail, unsteady_lift="indicial"),
    )
    model = gc.build_model(v)
    trim = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    return model, ul.build_unsteady_model(model), trim


@pytest.fixture(scope="module")
def quasi(presets):
    """The same vehicle with quasi-steady lift and its trim (the 12-state model)."""
    model = gc.build_model(presets["utp-tapered"])
    return model, gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)


def test_theodorsen_function_equals_published_values():
    c = ul.theodorsen([0.1, 0.5])
    assert c.real == pytest.approx([0.832, 0.598], abs=1.5e-3)
    assert c.imag == pytest.approx([-0.172, -0.151], abs=1.5e-3)
    # R.T. Jones' 1940 constants miss the phase at k = 0.5 by more than 1 deg: hence the fitted ones
    miss = np.degrees(np.angle(ul.jones_approximation(0.5, ul.JONES_1940) / ul.theodorsen(0.5)))
    assert abs(miss) > 1.0


@pytest.mark.parametrize("surface", ["wing", "horizontal_tail"])
def test_linearised_indicial_lift_matches_theodorsen(indicial, surface):
    _, unsteady, trim = indicial
    c = ul.lift_deficiency(unsteady, trim, surface, K)
    exact = ul.theodorsen(K)
    np.testing.assert_array_less(np.abs(np.abs(c) / np.abs(exact) - 1), 0.02)
    np.testing.assert_array_less(np.abs(np.degrees(np.angle(c / exact))), 1.0)
    assert ul.lift_deficiency(unsteady, trim, surface, [1e-6]) == pytest.approx(1.0, abs=1e-4)  # quasi-steady


def test_trims_are_equilibria_and_the_heave_pitch_mode_changes(indicial, quasi):
    model, unsteady, trim = indicial
    x0 = unsteady.steady_states(trim)
    xdot = np.array(unsteady.f(x0, trim.u, trim.p)).ravel()
    assert np.abs(xdot[6:]).max() < 1e-10
    np.testing.assert_allclose(xdot[:6], np.array(model.f(trim.x, trim.u, trim.p)).ravel()[:6], rtol=0, atol=1e-14)
    t, x = unsteady.simulate(trim, 30.0, trim.u, dt=1.0)
    np.testing.assert_allclose(x[:, 3:], np.tile(x[0, 3:], (len(t), 1)), rtol=0, atol=1e-8)  # holds the glide
    lin = unsteady.linearize(trim)
    assert lin.A.shape == (16, 16) and lin.state_names[12:] == (
        "wing.z1",
        "wing.z2",
        "horizontal_tail.z1",
        "horizontal_tail.z2",
    )
    quasi_eig = np.linalg.eigvals(gc.linearize(quasi[0], quasi[1]).A)
    unsteady_eig = np.linalg.eigvals(lin.A)
    pitch_qs = quasi_eig[np.argmax(np.abs(quasi_eig.imag))]
    pitch_u = unsteady_eig[np.argmax(np.abs(unsteady_eig.imag))]
    assert abs(pitch_u.real) < abs(pitch_qs.real)  # the lift lag takes damping from the heave-pitch mode


def test_zero_indicial_gains_give_the_quasi_steady_model(indicial, quasi):
    model, _, trim = indicial
    a1, b1, a2, b2 = ul.JONES_FITTED
    zero = ul.build_unsteady_model(model, (0.0, b1, 0.0, b2))
    lin = zero.linearize(trim)
    quasi = np.linalg.eigvals(gc.linearize(*quasi).A)
    mac = {
        s: ul.geometry.mean_aerodynamic_chord(getattr(model.vehicle, s).root_chord, getattr(model.vehicle, s).taper)
        for s in zero.surfaces
    }
    own = [-b * 2 * trim.speed / float(mac[s]) for s in zero.surfaces for b in (b1, b2)]
    expected = np.sort_complex(np.concatenate([quasi, own]))
    # (2V/c carries a 1 mm/s speed floor: 6e-6 relative at 0.3 m/s)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(lin.A)), expected, rtol=2e-5, atol=1e-9)


def test_bad_options_are_refused(presets, model_of):
    v = presets["utp-tapered"]
    with pytest.raises(VehicleValidationError, match="unsteady_lift must be 'quasi-steady' or 'indicial'"):
        dataclasses.replace(v, wing=dataclasses.replace(v.wing, unsteady_lift="wagner"))
    with pytest.raises(ModelError, match="no lifting surface with unsteady_lift"):
        ul.build_unsteady_model(model_of("utp-tapered"))


@pytest.mark.parametrize("surface", ["wing", "horizontal_tail"])
def test_gc_linearize_carries_the_lift_states_and_matches_theodorsen(indicial, surface):
    model, unsteady, trim = indicial
    lin = gc.linearize(model, trim)
    assert lin.state_names == STATE_NAMES + unsteady.state_names[12:] and lin.A.shape == (16, 16)
    np.testing.assert_array_equal(lin.A, unsteady.linearize(trim).A)
    names, x_op = lin.operating_state
    np.testing.assert_array_equal(x_op, unsteady.steady_states(trim))
    # the lift states' dynamics from gc.linearize's A, the force's gradients from the model
    c = ul.lift_deficiency(unsteady, trim, surface, K, linear_model=lin)
    exact = ul.theodorsen(K)
    np.testing.assert_array_less(np.abs(np.abs(c) / np.abs(exact) - 1), 0.02)
    np.testing.assert_array_less(np.abs(np.degrees(np.angle(c / exact))), 1.0)
    # the longitudinal block keeps the wing's and tail's lift states; its modes are the full model's
    lon = gc.linearize(model, trim, reduce="longitudinal")
    assert lon.state_names == ("u", "w", "q", "theta") + unsteady.state_names[12:]
    full_eig = np.linalg.eigvals(lin.A)
    for e in np.linalg.eigvals(lon.A):
        assert np.min(np.abs(full_eig - e)) < 1e-8 * max(1.0, abs(e))
    names_of_modes = [m.name for m in gc.modes(lon)]
    assert "unsteady lift lag" in names_of_modes and "heave-pitch oscillation" in names_of_modes
    sys = lon.to_statespace(outputs=["theta", f"{surface}.z1", "angle_of_attack"])
    assert sys.nstates == 8 and sys.operating_point.outputs[1] == pytest.approx(x_op[names.index(f"{surface}.z1")])


def test_gc_simulate_from_a_trim_holds_it_with_the_lift_states(indicial):
    model, unsteady, trim = indicial
    sim = gc.simulate(model, trim, 30.0, u=trim.u, dt=1.0)
    assert sim.x.shape == (31, 16) and sim.state_names == unsteady.state_names
    np.testing.assert_allclose(sim.x[0], unsteady.steady_states(trim), rtol=0, atol=0)
    np.testing.assert_allclose(sim.x[:, 3:], np.tile(sim.x[0, 3:], (31, 1)), rtol=0, atol=1e-8)
    assert sim.state("wing.z1")[-1] == pytest.approx(sim.x[0, 12], abs=1e-8)
    # an elevator step: the 12 states and lift states follow the augmented model's own integration
    u = trim.u.copy()
    u[model.input_index("elevator")] += math.radians(2)
    step = gc.simulate(model, trim, 10.0, u=u, dt=0.5)
    _, x = unsteady.simulate(trim, 10.0, u, dt=0.5)
    np.testing.assert_allclose(step.x, x, rtol=0, atol=1e-6)
    assert np.abs(step.x[-1, 12:] - step.x[0, 12:]).max() > 1e-3  # the lift states moved


def test_quasi_steady_vehicles_are_unchanged(quasi):
    from glider_casadi.linearize import REDUCTIONS, full_jacobians

    model, trim = quasi
    a, b = full_jacobians(model, trim.x, trim.u, trim.p)
    for reduce in ("full", "reduced", "longitudinal"):
        lin = gc.linearize(model, trim, reduce=reduce)
        idx = [STATE_NAMES.index(s) for s in REDUCTIONS[reduce]]
        cols = [model.input_index(n) for n in lin.input_names]
        assert lin.state_names == REDUCTIONS[reduce] and lin.extra_states == ()
        np.testing.assert_array_equal(lin.A, a[np.ix_(idx, idx)])
        np.testing.assert_array_equal(lin.B, b[np.ix_(idx, cols)])
    sim = gc.simulate(model, trim, 2.0, u=trim.u, dt=1.0)
    assert sim.x.shape == (3, 12) and sim.state_names == STATE_NAMES


def test_simulation_and_linearisation_agree_with_the_lift_states_and_lqr_runs(indicial):
    from scipy.linalg import expm

    model, unsteady, trim = indicial
    lin = gc.linearize(model, trim)
    x_ref = unsteady.steady_states(trim)
    dx0 = np.zeros(16)
    dx0[STATE_NAMES.index("q")] = 1e-4
    dx0[13] = 1e-4  # a lift state off its steady value too
    sim = gc.simulate(model, x_ref + dx0, 6.0, u=trim.u, dt=1.0)
    for t, x in zip(sim.t, sim.x, strict=True):
        predicted = expm(lin.A * t) @ dx0
        np.testing.assert_allclose(x[3:] - x_ref[3:], predicted[3:], rtol=0, atol=2e-3 * 1e-4)
    # an LQR law on the longitudinal block with its lift states, closing the loop in gc.simulate
    lon = gc.linearize(model, trim, reduce="longitudinal")
    law = gc.lqr_law(gc.design_lqr(lon, np.eye(8), 100 * np.eye(3)), model)
    x0 = trim.x.copy()
    x0[STATE_NAMES.index("q")] += 0.02  # (12 states: the lift states start steady for this flow)
    closed = gc.simulate(model, x0, 20.0, control=law, dt=0.5)
    assert closed.x.shape[1] == 16 and abs(closed.state("q")[-1]) < 1e-3


def test_currents_move_the_indicial_model_like_the_quasi_steady_one(indicial):
    model, unsteady, trim = indicial
    still = gc.simulate(model, trim, 20.0, u=trim.u, dt=2.0)
    current = gc.ocean.Current.uniform(north=0.1, east=-0.05)
    moved = gc.simulate(model, trim, 20.0, u=trim.u, dt=2.0, current=current)
    assert moved.x.shape == still.x.shape == (11, 16)
    np.testing.assert_allclose(moved.state("N") - still.state("N"), 0.1 * still.t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(moved.state("E") - still.state("E"), -0.05 * still.t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(moved.x[:, 2:], still.x[:, 2:], rtol=0, atol=1e-9)  # water frame: unchanged
    # a shear: the water's acceleration along the path disturbs the glide and so the lift states
    shear = gc.ocean.Current.from_table([0.0, 100.0], [0.0, 0.5])
    sheared = gc.simulate(model, trim, 20.0, u=trim.u, dt=2.0, current=shear)
    assert np.all(np.isfinite(sheared.x)) and np.abs(sheared.x[-1, 12:] - still.x[-1, 12:]).max() > 1e-6
