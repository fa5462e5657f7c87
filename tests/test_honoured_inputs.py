"""Inputs are honoured or refused, never rewritten: a negative yaw rate turns to port, a yaw
rate and a direction that disagree are refused, a control both given and freed is refused, and
an under-determined glide says which controls are held."""

from __future__ import annotations

import math

import pytest

import glider_casadi as gc
from glider_casadi.errors import LinearizationError, ModelError, SimulationError, TrimInfeasibleError

GAMMA = math.radians(-25.0)


@pytest.mark.parametrize("yaw_rate", [-0.015, 0.015])
def test_the_sign_of_a_yaw_rate_is_the_turn_direction(model_of, yaw_rate):
    spiral = gc.solve_steady_spiral(model_of("utp-tapered"), flight_path_angle=GAMMA, yaw_rate=yaw_rate)
    assert spiral.yaw_rate == pytest.approx(yaw_rate, rel=1e-9)
    same = gc.solve_steady_spiral(
        model_of("utp-tapered"), flight_path_angle=GAMMA, yaw_rate=yaw_rate, direction=1 if yaw_rate > 0 else -1
    )
    assert same.yaw_rate == pytest.approx(spiral.yaw_rate, rel=1e-12)


@pytest.mark.parametrize(("yaw_rate", "direction"), [(-0.015, 1), (0.015, -1)])
def test_a_yaw_rate_against_the_direction_is_refused(model_of, yaw_rate, direction):
    with pytest.raises(TrimInfeasibleError, match="give one of them, or both with the same sign"):
        gc.solve_steady_spiral(model_of("utp-tapered"), flight_path_angle=GAMMA, yaw_rate=yaw_rate, direction=direction)


def test_a_control_both_given_and_free_is_refused(model_of):
    with pytest.raises(ModelError, match=r"\['net_buoyancy'\] both given and listed in free"):
        gc.solve_steady_glide(
            model_of("utp-tapered"),
            flight_path_angle=GAMMA,
            speed=0.3,
            net_buoyancy=0.1,
            free=("net_buoyancy", "elevator"),
        )


def test_an_underdetermined_glide_names_the_held_controls(model_of):
    model = model_of("utp-tapered")
    with pytest.raises(TrimInfeasibleError, match=r"with \['net_buoyancy'\] held") as info:
        gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3, net_buoyancy=0.1)
    assert "free=('movable_mass_x', 'elevator')" in str(info.value)
    # ... and that suggestion solves
    trim = gc.solve_steady_glide(
        model, flight_path_angle=GAMMA, speed=0.3, net_buoyancy=0.1, free=("movable_mass_x", "elevator")
    )
    assert trim.control("net_buoyancy") == 0.1


@pytest.mark.parametrize("offset", ["mass.static_cg[1]", "mass.buoyancy_center[1]", "mass.ballast.position[1]"])
def test_a_laterally_asymmetric_vehicle_has_no_wings_level_glide_and_says_so(presets, offset):
    """A few mm of lateral offset: not a solver failure but a clear infeasibility naming the
    offset (the longitudinal rows hold, the lateral ones cannot at a wings-level glide)."""
    vehicle = gc.parameters.with_changes(presets["utp-tapered"], **{offset: 0.003})
    model = gc.build_model(vehicle)
    for kwargs in ({"flight_path_angle": GAMMA, "speed": 0.3}, {"net_buoyancy": 0.1}):
        with pytest.raises(TrimInfeasibleError, match="no wings-level glide") as info:
            gc.solve_steady_glide(model, **kwargs)
        assert f"{offset} = 0.003 m" in str(info.value)
    symmetric = gc.solve_steady_glide(
        model, flight_path_angle=GAMMA, speed=0.3, p=model.parameters_of(presets["utp-tapered"])
    )
    assert symmetric.residual_norm <= gc.trim.RESIDUAL_TOL


def test_simulate_refuses_the_p_of_an_invalid_vehicle(model_of):
    """A p with a negative hull length is no vehicle: refused, not integrated."""
    model = model_of("slocum-like")
    trim = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3)
    p = trim.p.copy()
    p[model.param_index("hull.length")] = -1.0
    with pytest.raises(SimulationError, match="hull.length must be positive"):
        gc.simulate(model, trim.x, 10.0, u=trim.u, dt=1.0, p=p)


@pytest.mark.parametrize("max_steps", [math.nan, math.inf, 0, -5, True, "100"])
def test_simulate_refuses_a_max_steps_that_is_no_step_count(model_of, max_steps):
    """max_steps = NaN used to switch the step guard off (NaN comparisons are false)."""
    model = model_of("slocum-like")
    trim = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3)
    with pytest.raises(SimulationError, match="max_steps must be"):
        gc.simulate(model, trim.x, 10.0, u=trim.u, dt=1.0, max_steps=max_steps)


def test_linearize_refuses_a_surge_heave_glide_that_is_no_equilibrium(model_of):
    """A moment_balance=False glide whose pitch moment does not balance is no equilibrium:
    refused; the same form at the forward glide's own pitch (moment balanced) is linearised."""
    model = model_of("slocum-like")
    forward = gc.solve_steady_glide(model, net_buoyancy=0.1)
    same = gc.solve_steady_glide(model, pitch=forward.theta, net_buoyancy=0.1, moment_balance=False)
    lin = gc.linearize(model, same, "longitudinal")
    reference = gc.linearize(model, forward, "longitudinal")
    assert abs(lin.A - reference.A).max() <= 1e-6 * abs(reference.A).max()
    other = gc.solve_steady_glide(model, pitch=forward.theta + 0.05, net_buoyancy=0.1, moment_balance=False)
    with pytest.raises(LinearizationError, match="no equilibrium"):
        gc.linearize(model, other)
