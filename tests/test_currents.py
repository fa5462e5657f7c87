"""Currents (issue 25 item 2): Fossen's relative velocity, ground tracks, ground metrics.

Independent truths: Galilean invariance (a uniform current leaves the water-frame trim and
motion unchanged and shifts the ground track by v_c t exactly); the hand sum R nu_1 + v_c for
ground velocity, course and range; the inertial force of a sheared current assembled by hand
with NumPy from the model's M_RB, M_acc and the rotation matrix.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import ManoeuvreError, OceanProfileError
from glider_casadi.frames import rot_zyx
from glider_casadi.ocean import Current, ground_motion, water_ode, with_current


@pytest.fixture(scope="module")
def glide(model_of):
    return gc.solve_steady_glide(model_of("utp-tapered"), flight_path_angle=math.radians(-25), speed=0.3)


def test_uniform_current_leaves_the_water_frame_trim_and_shifts_the_ground_track(model_of, glide):
    model = model_of("utp-tapered")
    p = with_current(model, glide.p, north=-0.12, east=0.07)
    again = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3, p=p)
    np.testing.assert_allclose(again.u, glide.u, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(again.x, glide.x, rtol=1e-12, atol=1e-14)
    still = gc.simulate(model, glide, 120.0, u=glide.u, dt=1.0)
    drifting = gc.simulate(model, glide, 120.0, u=glide.u, dt=1.0, current=Current.uniform(-0.12, 0.07))
    np.testing.assert_allclose(drifting.x[:, 2:], still.x[:, 2:], rtol=0, atol=1e-10)
    np.testing.assert_allclose(drifting.state("N"), still.state("N") - 0.12 * still.t, rtol=0, atol=1e-10)
    np.testing.assert_allclose(drifting.state("E"), still.state("E") + 0.07 * still.t, rtol=0, atol=1e-10)
    # the same through p (the current is a parameter of the kinematics)
    via_p = gc.simulate(model, glide.x, 120.0, u=glide.u, dt=1.0, p=p)
    np.testing.assert_allclose(via_p.x, drifting.x, rtol=0, atol=1e-10)


def test_ground_motion_of_a_trim(model_of, glide):
    model = model_of("utp-tapered")
    trim = gc.solve_steady_glide(
        model, flight_path_angle=math.radians(-25), speed=0.3, p=with_current(model, north=-0.1, east=0.05)
    )
    motion = ground_motion(model, trim)
    water = glide.horizontal_speed  # heading north, wings level
    assert motion.velocity == pytest.approx([water - 0.1, 0.05, glide.sink_rate], rel=1e-12)
    assert motion.ground_speed == pytest.approx(math.hypot(water - 0.1, 0.05), rel=1e-12)
    assert motion.course == pytest.approx(math.atan2(0.05, water - 0.1), rel=1e-12)
    assert motion.range_over_ground(200.0) == pytest.approx(motion.ground_speed * 200.0 / glide.sink_rate, rel=1e-12)
    east = ground_motion(model, trim, heading=math.pi / 2)  # heading east: the current is now across
    assert east.velocity[:2] == pytest.approx([-0.1, water + 0.05], rel=1e-12)
    # a head current of 0.1 m/s against 0.27 m/s horizontal: -37 % range per dive (issue 25)
    head = ground_motion(
        model,
        gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3, p=with_current(model, north=-0.1)),
    )
    assert head.range_over_ground(1.0) * glide.sink_rate / water == pytest.approx(1 - 0.1 / water, rel=1e-12)
    assert 1 - 0.1 / water == pytest.approx(0.63, abs=0.01)


def test_sheared_current_adds_the_inertial_force_of_the_water_met_along_the_path(model_of, glide):
    model = model_of("utp-tapered")
    shear = Current.from_table([0.0, 100.0], [0.0, 0.3], [0.0, -0.1])  # dv_c/dD = (3e-3, -1e-3) 1/s
    x_sym, u_sym, p_sym = ca.SX.sym("x", 12), ca.SX.sym("u", 5), ca.SX.sym("p", len(model.param_names))
    f = ca.Function("f", [x_sym, u_sym, p_sym], [water_ode(model, x_sym, u_sym, p_sym, current=shear)])
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = glide.x.copy()
        x[2], x[3], x[4], x[5] = rng.uniform(10, 90), rng.uniform(-0.3, 0.3), rng.uniform(-0.6, 0.2), rng.uniform(-3, 3)
        x[6:12] += rng.normal(scale=[0.05, 0.02, 0.02, 0.05, 0.05, 0.05])
        u = glide.u
        north, east = shear.at(x[2])
        p_local = with_current(model, glide.p, north=float(north), east=float(east))
        plain = np.array(model.f(x, u, p_local)).ravel()
        rotation = np.array(rot_zyx(x[3], x[4], x[5]))
        a_ned = np.array([3e-3, -1e-3, 0.0]) * plain[2]
        m_rb = np.array(model.M(u, p_local)) - np.array(gc.dynamics.hydrodynamics_for(model.vehicle).added_mass())
        force = m_rb @ np.concatenate([rotation.T @ a_ned, np.zeros(3)])
        expected = plain.copy()
        expected[6:12] -= np.linalg.solve(np.array(model.M_acc(x, u, p_local)), force)
        np.testing.assert_allclose(np.array(f(x, u, glide.p)).ravel(), expected, rtol=1e-10, atol=1e-13)
    sim = gc.simulate(model, glide, 200.0, u=glide.u, dt=2.0, current=shear)
    assert np.all(np.isfinite(sim.x)) and sim.state("N")[-1] > 0
    with pytest.raises(OceanProfileError, match="within"):
        Current.uniform(north=9.0)


def test_ground_metrics_in_sweep_and_optimize_design(model_of):
    model = model_of("utp-rectangular")
    grid = {"sea.current_north": [-0.1, 0.0, 0.1]}
    ds = gc.sweep(
        model,
        grid,
        operating_point={"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1},
        metrics=["ground_speed", "range_over_ground", "horizontal_speed", "sink_rate"],
        progress=False,
    )
    horizontal = ds["horizontal_speed"].values
    np.testing.assert_allclose(horizontal, horizontal[1], rtol=1e-10)  # the water-frame glide is unchanged
    np.testing.assert_allclose(ds["ground_speed"].values, horizontal + np.array(grid["sea.current_north"]), rtol=1e-10)
    np.testing.assert_allclose(
        ds["range_over_ground"].values, ds["ground_speed"].values / ds["sink_rate"].values, rtol=1e-10
    )
    mission = [{"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1}]
    design = {"wing.root_chord": (0.06, 0.2)}
    p = with_current(model, north=-0.1)
    result = gc.optimize_design(model, design=design, mission=mission, objective=("max", "range_over_ground"), p=p)
    trim = result.trims[0]
    assert result.objective_value == pytest.approx((trim.horizontal_speed - 0.1) / trim.sink_rate, rel=1e-6)


def test_optimal_manoeuvre_refuses_a_sheared_current(model_of, glide):
    model = model_of("utp-tapered")
    climb = gc.solve_steady_glide(model, flight_path_angle=math.radians(25), speed=0.3)
    with pytest.raises(ManoeuvreError, match="uniform current"):
        gc.optimal_manoeuvre(model, glide, climb, current=Current.from_table([0, 50], [0, 0.1]))
