"""Inputs are honoured or refused, never rewritten: a negative yaw rate turns to port, a yaw
rate and a direction that disagree are refused, a control both given and freed is refused, and
an under-determined glide says which controls are held."""

from __future__ import annotations

import math

import pytest

import glider_casadi as gc
from glider_casadi.errors import ModelError, TrimInfeasibleError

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
