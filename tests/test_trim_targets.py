"""General glide targets: any consistent set from flight-path angle, speed, pitch and the controls;
every target round-trips (solve forward, feed its outputs back as targets, get the same trim)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import TrimInfeasibleError

FORWARD = {
    "slocum-like": {"net_buoyancy": 0.1, "movable_mass_x": 0.0},
    "utp-tapered": {"net_buoyancy": 0.1, "movable_mass_x": 0.02},
}


def _requests(trim):
    m0, xm = trim.control("net_buoyancy"), trim.control("movable_mass_x")
    return [
        {"pitch": trim.theta, "net_buoyancy": m0},
        {"pitch": trim.theta, "speed": trim.speed},
        {"flight_path_angle": trim.flight_path_angle, "net_buoyancy": m0},
        {"speed": trim.speed, "movable_mass_x": xm},
        {"speed": trim.speed, "net_buoyancy": m0, "free": ("movable_mass_x",)},
    ]


@pytest.mark.parametrize("name", sorted(FORWARD))
def test_every_target_set_round_trips(model_of, name):
    model = model_of(name)
    forward = gc.solve_steady_glide(model, **FORWARD[name])
    for request in _requests(forward):
        trim = gc.solve_steady_glide(model, **request)
        np.testing.assert_allclose(trim.u, forward.u, rtol=1e-8, atol=1e-12, err_msg=str(request))
        np.testing.assert_allclose(trim.x, forward.x, rtol=1e-8, atol=1e-12, err_msg=str(request))
        assert trim.extra["branch"] == "small-alpha"
        for key in ("pitch", "speed", "flight_path_angle"):
            if key in request:
                value = {"pitch": trim.theta, "speed": trim.speed, "flight_path_angle": trim.flight_path_angle}[key]
                assert value == pytest.approx(request[key], abs=1e-9)


def test_operators_model_without_moment_balance(model_of):
    """Measured pitch and buoyancy, surge and heave only: the speed and alpha of the full trim when
    its pitch is given; another pitch gives a glide whose moment is simply not balanced."""
    model = model_of("slocum-like")
    forward = gc.solve_steady_glide(model, **FORWARD["slocum-like"])
    same = gc.solve_steady_glide(model, pitch=forward.theta, net_buoyancy=0.1, moment_balance=False)
    assert same.speed == pytest.approx(forward.speed, rel=1e-9) and same.alpha == pytest.approx(forward.alpha, rel=1e-8)
    other = gc.solve_steady_glide(model, pitch=forward.theta + 0.05, net_buoyancy=0.1, moment_balance=False)
    assert abs(other.extra["unbalanced_residual"][4]) > 1e-3 and other.residual_norm <= gc.trim.RESIDUAL_TOL
    # in this model the lift balances the weight's normal component: L = W' cos(gamma) by hand
    assert other.flight_path_angle == pytest.approx(other.theta - other.alpha, abs=1e-12)


def test_over_and_badly_freed_requests_say_what_to_change(model_of):
    slocum = model_of("slocum-like")  # no elevator: two pitch controls
    with pytest.raises(TrimInfeasibleError, match="over-specified.*drop one of"):
        gc.solve_steady_glide(slocum, speed=0.3, pitch=math.radians(-20), net_buoyancy=0.1, movable_mass_x=0.0)
    with pytest.raises(TrimInfeasibleError, match="inconsistent targets.*give speed or net_buoyancy"):
        gc.solve_steady_glide(slocum, flight_path_angle=math.radians(-25), pitch=math.radians(-20))
    with pytest.raises(TrimInfeasibleError, match="free exactly 1"):
        gc.solve_steady_glide(slocum, pitch=math.radians(-20), net_buoyancy=0.1, free=())
    with pytest.raises(gc.errors.ModelError, match="free controls must be among"):
        gc.solve_steady_glide(slocum, pitch=math.radians(-20), net_buoyancy=0.1, free=("net_buoyancy",))


def test_cli_pitch_target(capsys):
    from glider_casadi.cli import main

    assert main(["trim", "glide", "--vehicle", "slocum-like", "--pitch", "-20", "--net-buoyancy", "0.1", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["theta_deg"] == pytest.approx(-20.0, abs=1e-9) and out["branch"] == "small-alpha"


@pytest.mark.parametrize("name", sorted(FORWARD))
def test_every_spiral_target_set_round_trips(model_of, name):
    """A forward spiral fed back as (flight-path angle, roll-mass angle) with the ballast free, as
    (bank angle, ballast) with the roll mass free, as (speed, roll-mass angle) and as (yaw rate,
    ballast): the same spiral every time."""
    model = model_of(name)
    xm = FORWARD[name]["movable_mass_x"]
    roll = math.radians(20.0)
    forward = gc.solve_steady_spiral(model, net_buoyancy=0.1, movable_mass_x=xm, roll_mass_angle=roll)
    for request in (
        {"flight_path_angle": forward.flight_path_angle, "roll_mass_angle": roll, "movable_mass_x": xm},
        {"bank_angle": forward.phi, "net_buoyancy": 0.1, "movable_mass_x": xm},
        {"speed": forward.speed, "roll_mass_angle": roll, "movable_mass_x": xm},
        {
            "yaw_rate": abs(forward.yaw_rate),
            "direction": int(np.sign(forward.yaw_rate)),
            "net_buoyancy": 0.1,
            "movable_mass_x": xm,
        },
    ):
        trim = gc.solve_steady_spiral(model, **request)
        np.testing.assert_allclose(trim.u, forward.u, rtol=1e-8, atol=1e-11, err_msg=str(request))
        np.testing.assert_allclose(trim.x, forward.x, rtol=1e-8, atol=1e-11, err_msg=str(request))


def test_spiral_requests_that_cannot_turn_or_are_over_specified(model_of):
    model = model_of("slocum-like")
    with pytest.raises(TrimInfeasibleError, match="give no turn"):
        gc.solve_steady_spiral(model, flight_path_angle=math.radians(-25), net_buoyancy=0.1)
    with pytest.raises(TrimInfeasibleError, match="over-specified"):
        gc.solve_steady_spiral(
            model,
            flight_path_angle=math.radians(-25),
            speed=0.3,
            bank_angle=0.2,
            net_buoyancy=0.1,
            movable_mass_x=0.0,
            roll_mass_angle=0.3,
        )
