"""Optimal manoeuvres with the sliding mass as a moving body (``optimal_manoeuvre(...,
moving_mass=True)``, issue 25 item 5).

Independent checks: the optimal held inputs are integrated here with the 14-state
:class:`MovingMassModel` (its own ``simulate``, interval by interval) and must reproduce the
collocation states and end on the end trim (speed, flight-path angle, the mass at rest at the end
trim's position); the command's rate limit holds step by step and the servo keeps the mass within
its rate limit; with ``moving_mass`` off the result is the 12-state one, unchanged.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.actuators import MovingMassModel
from glider_casadi.errors import ManoeuvreError
from glider_casadi.interfaces.manoeuvre_result import STATE_SCALE
from glider_casadi.interfaces.moving_mass_manoeuvre import MASS_SCALE


@pytest.fixture(scope="module")
def setup(model_of):
    model = model_of("utp-tapered")
    a = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    b = gc.solve_steady_glide(model, flight_path_angle=math.radians(-30), speed=0.3)
    lim = model.input_limits()
    rates = {
        "net_buoyancy": (lim["net_buoyancy"][1] - lim["net_buoyancy"][0]) / 60,
        "movable_mass_x": (lim["movable_mass_x"][1] - lim["movable_mass_x"][0]) / 30,
    }
    return model, a, b, rates


@pytest.fixture(scope="module")
def moving(setup):
    model, a, b, rates = setup
    return gc.optimal_manoeuvre(model, a, b, N=6, substeps=2, rate_limits=rates, moving_mass=True)


@pytest.mark.slow  # (about 7 CPU-s on a loaded machine: the 14-state NLP is built and solved)
def test_moving_mass_manoeuvre_satisfies_the_augmented_dynamics(setup, moving):
    model, a, b, rates = setup
    r = moving
    assert r.status == "Solve_Succeeded" and r.x.shape == (7, 14) and r.u.shape == (6, len(model.input_names))
    assert r.simulation.state_names[12:] == ("movable_mass_x", "movable_mass_rate")
    # integrate the 14-state servo model independently with the held inputs
    mm = MovingMassModel(model, "position", rate_limit=rates["movable_mass_x"])
    x, _ = mm.steady_state(a)
    np.testing.assert_array_equal(r.x[0], x)
    h = r.duration / 6
    states = [x]
    for u in r.u:
        _, xs = mm.simulate(states[-1], h, u, dt=h, p=r.p)
        states.append(xs[-1])
    states = np.array(states)
    scale = np.concatenate([STATE_SCALE, MASS_SCALE])
    assert np.max(np.abs(states - r.x) / scale) < 5e-3
    # it ends on the end trim: speed, flight-path angle, the mass at rest at its position
    y = np.array(model.outputs(states[-1, :12], r.u[-1], r.p)).ravel()
    assert y[model.output_names.index("speed")] == pytest.approx(0.3, rel=1e-3)
    assert math.degrees(y[model.output_names.index("flight_path_angle")]) == pytest.approx(-30.0, abs=0.05)
    assert states[-1, 12] == pytest.approx(b.control("movable_mass_x"), abs=1e-4)
    assert abs(states[-1, 13]) < 1e-5
    # the command's rate limit step by step, the servo's rate limit along the path
    k = model.input_index("movable_mass_x")
    steps = np.diff(np.concatenate([[a.u[k]], r.u[:, k]]))
    assert np.abs(steps).max() <= rates["movable_mass_x"] * h * (1 + 1e-6)
    assert np.abs(r.simulation.state("movable_mass_rate")).max() <= rates["movable_mass_x"] * (1 + 1e-9)
    assert r.duration >= abs(b.u[k] - a.u[k]) / rates["movable_mass_x"]  # the mass needs that long at least


@pytest.mark.slow
def test_moving_mass_off_changes_nothing(setup, moving):
    model, a, b, rates = setup
    off = gc.optimal_manoeuvre(model, a, b, N=6, substeps=2, rate_limits=rates, moving_mass=False)
    default = gc.optimal_manoeuvre(model, a, b, N=6, substeps=2, rate_limits=rates)
    np.testing.assert_array_equal(off.u, default.u)
    np.testing.assert_array_equal(off.x, default.x)
    assert off.x.shape == (7, 12) and off.input_names == tuple(model.input_names)
    # the frozen mass reaches the end sooner: it has no servo lag
    assert off.duration < moving.duration
    np.testing.assert_allclose(moving.x[0, :12], off.x[0], rtol=0, atol=0)


def test_bad_moving_mass_options_are_refused(setup):
    model, a, b, rates = setup
    with pytest.raises(ManoeuvreError, match="moving_mass must be True or False"):
        gc.optimal_manoeuvre(model, a, b, N=4, moving_mass="servo")
    with pytest.raises(ManoeuvreError, match="needs the sliding mass's rate limit"):
        gc.optimal_manoeuvre(model, a, b, N=4, moving_mass=True, rate_limits={"net_buoyancy": 0.01})
