"""Every root of an inverse glide with a non-linear section polar (issue 14)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import ModelError, TrimInfeasibleError
from glider_casadi.trim import RESIDUAL_TOL, glide_polar, trim_residual_norm


@pytest.fixture(scope="module")
def polar_model(presets):
    v = presets["utp-rectangular"]
    ballast = dataclasses.replace(v.mass.ballast, net_buoyancy_range=(-0.5, 0.5))
    vehicle = dataclasses.replace(
        v,
        mass=dataclasses.replace(v.mass, ballast=ballast),
        wing=dataclasses.replace(v.wing, section_model="polar"),
        horizontal_tail=dataclasses.replace(v.horizontal_tail, section_model="polar"),
    )
    return gc.build_model(vehicle)


@pytest.mark.parametrize("gamma_deg", [-13.0, 13.0])  # the polar (n_crit 9) glides no shallower than 12.1 deg
def test_both_roots_of_the_polar_are_found_and_verified(polar_model, gamma_deg):
    gamma, speed = math.radians(gamma_deg), 0.3
    trims = gc.glide_branches(polar_model, flight_path_angle=gamma, speed=speed)
    assert len(trims) == 2
    alphas = [t.alpha for t in trims]
    assert abs(alphas[0]) < abs(alphas[1])
    for t in trims:
        assert trim_residual_norm(polar_model, t) < RESIDUAL_TOL
        assert t.flight_path_angle == pytest.approx(gamma, abs=1e-9)
        assert t.speed == pytest.approx(speed, rel=1e-9)
        # independently: the straight-flight polar glides at gamma at this root's alpha
        pol = glide_polar(polar_model, {"elevator": 0.0}, np.array([t.alpha]), speed=speed)
        assert pol.flight_path_angle[0] == pytest.approx(gamma, abs=1e-8)
    assert "falls" in trims[0].extra["branch"] and "rises" in trims[1].extra["branch"]
    # different glides: the steeper-alpha root needs more ballast
    assert abs(trims[1].control("net_buoyancy")) > abs(trims[0].control("net_buoyancy"))
    single = gc.solve_steady_glide(polar_model, flight_path_angle=gamma, speed=speed)
    np.testing.assert_allclose(single.x, trims[0].x, atol=1e-9)


def test_a_root_beyond_the_actuators_is_reported(presets):
    v = presets["utp-rectangular"]
    vehicle = dataclasses.replace(
        v,
        wing=dataclasses.replace(v.wing, section_model="polar"),
        horizontal_tail=dataclasses.replace(v.horizontal_tail, section_model="polar"),
    )
    trims = gc.glide_branches(gc.build_model(vehicle), flight_path_angle=math.radians(-14), speed=0.3)
    assert len(trims) == 1 and len(trims[0].extra["roots_alpha_deg"]) == 2
    (reason,) = trims[0].extra["unreachable"].values()
    assert "ballast range" in reason


def test_no_root_and_non_square_requests_are_refused(polar_model):
    with pytest.raises(TrimInfeasibleError, match="0 roots"):
        gc.glide_branches(polar_model, flight_path_angle=math.radians(-5), speed=0.3)
    with pytest.raises(ModelError, match="samples"):
        gc.glide_branches(polar_model, flight_path_angle=math.radians(-25), speed=0.3, samples=1)
    with pytest.raises(ModelError, match="square"):
        gc.glide_branches(
            polar_model,
            flight_path_angle=math.radians(-25),
            speed=0.3,
            free=("net_buoyancy", "movable_mass_x", "elevator"),
        )


def test_a_spiral_beyond_a_fold_of_the_roll_continuation(presets):
    """With polar sections the spiral branch from the glide folds back in the roll-mass angle
    near 46 deg (utp-rectangular, -25 deg; 44.6 deg with the coarser tables before issue 24): the
    50 deg spiral is found on the other branch through a bank-angle scan, verified, and named as such."""
    from glider_casadi.trim import trim_residual_norm

    v = presets["utp-rectangular"]
    vehicle = dataclasses.replace(
        v,
        **{
            s: dataclasses.replace(getattr(v, s), section_model="polar")
            for s in ("wing", "horizontal_tail", "vertical_tail")
        },
    )
    model = gc.build_model(vehicle)
    glide = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3, elevator=0.0)
    spiral = gc.solve_steady_spiral(
        model,
        flight_path_angle=math.radians(-25),
        elevator=0.0,
        net_buoyancy=glide.control("net_buoyancy"),
        roll_mass_angle=math.radians(50),
    )
    assert "fold" in spiral.extra["branch"]
    assert spiral.flight_path_angle == pytest.approx(math.radians(-25), abs=1e-9)
    assert spiral.control("roll_mass_angle") == pytest.approx(math.radians(50), abs=1e-12)
    assert trim_residual_norm(model, spiral) < RESIDUAL_TOL
