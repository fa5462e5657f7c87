"""Parameter sweeps and wing-geometry optimisation with trim constraints."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glider_casadi.design.optimize import optimize_glide_design
from glider_casadi.errors import ModelError, VehicleValidationError
from glider_casadi.trim import RESIDUAL_TOL, solve_steady_glide

GAMMA = math.radians(-25.0)


@pytest.mark.parametrize("objective", ["speed", "net_buoyancy"])
def test_optimum_is_a_verified_trim_and_locally_optimal(model_of, objective):
    model = model_of("utp-tapered")
    design = {"wing.root_chord": (0.08, 0.16), "wing.x": (-0.1, 0.05)}
    kwargs = {"net_buoyancy": 0.1} if objective == "speed" else {"speed": 0.3}
    result = optimize_glide_design(model, design=design, flight_path_angle=GAMMA, objective=objective, **kwargs)
    assert result.trim.residual_norm <= RESIDUAL_TOL
    assert result.trim.flight_path_angle == pytest.approx(GAMMA, abs=1e-9)
    better = (lambda a, b: a >= b - 1e-12) if objective == "speed" else (lambda a, b: a <= b + 1e-12)
    base_value = result.baseline.speed if objective == "speed" else result.baseline.control("net_buoyancy")
    assert better(result.objective_value, base_value)
    # independent local-optimality check: re-trim small feasible perturbations of each design variable
    for name, (lo, hi) in design.items():
        for step in (-1e-3, 1e-3):
            value = min(max(result.parameters[name] + step, lo), hi)
            p = result.p.copy()
            p[model.param_index(name)] = value
            if objective == "speed":
                probe = _speed_at(model, p, result)
                assert probe <= result.objective_value + 1e-9, (name, step)
            else:
                probe = solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3, p=p).control("net_buoyancy")
                assert probe >= result.objective_value - 1e-9, (name, step)


def _speed_at(model, p, result):
    """Speed of the glide at GAMMA with net buoyancy fixed, by bisection on the sliding mass."""
    m0 = result.trim.control("net_buoyancy")
    lo, hi = model.input_limits()["movable_mass_x"]
    x0 = result.trim.control("movable_mass_x")
    a, b = x0 - 0.01, x0 + 0.01

    def gamma(xp):
        return solve_steady_glide(model, net_buoyancy=m0, movable_mass_x=xp, p=p).flight_path_angle - GAMMA

    fa = gamma(a)
    for _ in range(50):
        mid = 0.5 * (a + b)
        fm = gamma(mid)
        if np.sign(fm) == np.sign(fa):
            a, fa = mid, fm
        else:
            b = mid
    return solve_steady_glide(model, net_buoyancy=m0, movable_mass_x=0.5 * (a + b), p=p).speed


def test_fixed_area_constraint_holds(model_of):
    model = model_of("utp-tapered")
    result = optimize_glide_design(
        model,
        design={"wing.root_chord": (0.08, 0.2), "wing.taper": (0.3, 1.0)},
        flight_path_angle=GAMMA,
        objective="speed",
        net_buoyancy=0.1,
        wing_area=0.0882,
    )
    chord, taper = result.parameters["wing.root_chord"], result.parameters["wing.taper"]
    assert 0.98 * chord * (1 + taper) / 2 == pytest.approx(0.0882, rel=1e-9)


def test_bad_requests(model_of):
    model = model_of("utp-tapered")
    with pytest.raises(ModelError, match="objective must be one of"):
        optimize_glide_design(model, design={"wing.taper": (0.3, 1.0)}, flight_path_angle=GAMMA, objective="range")
    with pytest.raises(ModelError, match="needs net_buoyancy"):
        optimize_glide_design(model, design={"wing.taper": (0.3, 1.0)}, flight_path_angle=GAMMA)
    with pytest.raises(VehicleValidationError, match="taper"):
        optimize_glide_design(model, design={"wing.taper": (0.3, 1.4)}, flight_path_angle=GAMMA, net_buoyancy=0.1)
    with pytest.raises(ModelError, match="not in this model"):
        optimize_glide_design(model, design={"wing.chord": (0.1, 0.2)}, flight_path_angle=GAMMA, net_buoyancy=0.1)


def test_cli_optimize_wing(capsys):
    import json

    from glider_casadi.cli import main

    assert (
        main(
            [
                "optimize-wing",
                "--vehicle",
                "utp-tapered",
                "--flight-path-angle",
                "-25",
                "--net-buoyancy",
                "0.1",
                "--design",
                "wing.root_chord=0.08:0.2",
                "wing.taper=0.3:1",
                "--wing-area",
                "0.0882",
                "--json",
            ]
        )
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["objective_value"] >= data["baseline_objective_value"] - 1e-12
    assert data["trim"]["residual_norm"] <= RESIDUAL_TOL
    assert set(data["parameters"]) == {"wing.root_chord", "wing.taper"}
    assert (
        main(
            [
                "optimize-wing",
                "--vehicle",
                "utp-tapered",
                "--flight-path-angle",
                "-25",
                "--net-buoyancy",
                "0.1",
                "--design",
                "wing.root_chord",
            ]
        )
        == 2
    )
    assert "NAME=LOWER:UPPER" in capsys.readouterr().err
