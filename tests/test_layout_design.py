"""Internal layout as design variables (issue 23 item 1): the buoyancy engine's capacity and the
battery (sliding-mass) mass sized by optimize_design against the actuator limits they imply,
checked by independent ordinary trims at the optimum."""

from __future__ import annotations

import dataclasses
import math

import pytest

import glider_casadi as gc
from glider_casadi.errors import TrimFailedError, TrimInfeasibleError

DIVE_CLIMB_SPEED = [
    {"kind": "glide", "flight_path_angle": math.radians(-30), "speed": 0.45},
    {"kind": "glide", "flight_path_angle": math.radians(30), "speed": 0.45},
]
DIVE_CLIMB_BALLAST = [
    {"kind": "glide", "flight_path_angle": math.radians(-35), "net_buoyancy": 0.2},
    {"kind": "glide", "flight_path_angle": math.radians(35), "net_buoyancy": -0.2},
]


@pytest.fixture(scope="module")
def model(model_of):
    return model_of("utp-rectangular")


def _trim(model, point, p=None):
    return gc.solve_steady_glide(model, p=p, **{k: v for k, v in point.items() if k != "kind"})


def test_the_smallest_pump_flies_the_fastest_glides_at_its_limit(model):
    """Minimising the heavy-side capacity of the engine leaves exactly the net buoyancy the
    0.45 m/s dive needs (independent inverse glide at the baseline: same vehicle otherwise)."""
    name = "mass.ballast.net_buoyancy_range[1]"
    result = gc.optimize_design(
        model, design={name: (0.1, 0.25)}, mission=DIVE_CLIMB_SPEED, objective=("min", "ballast_capacity")
    )
    need = _trim(model, DIVE_CLIMB_SPEED[0]).control("net_buoyancy")
    assert result.design[name] == pytest.approx(need, rel=1e-8)
    assert result.active == {"net_buoyancy_limit[0]": "upper"}
    lo = model.vehicle.mass.ballast.net_buoyancy_range[0]
    assert result.objective_value == pytest.approx(need - lo, rel=1e-8)


def test_the_lightest_battery_trims_at_the_end_of_its_rail(model):
    """A lighter sliding mass needs more travel for the same pitch moment: the lightest battery
    that trims the 35 deg dive puts it at the forward end of the rail, and 1 % lighter cannot."""
    result = gc.optimize_design(
        model, design={"mass.movable.mass": (1.0, 12.0)}, mission=DIVE_CLIMB_BALLAST, objective=("min", "battery_mass")
    )
    lightest = result.design["mass.movable.mass"]
    assert result.objective_value == pytest.approx(lightest, rel=1e-12)
    x_max = model.vehicle.mass.movable.x_range[1]
    p = result.p
    # independent: the dive with the sliding mass held at the rail end needs exactly the mission's ballast
    dive = gc.solve_steady_glide(
        model, p=p, flight_path_angle=DIVE_CLIMB_BALLAST[0]["flight_path_angle"], movable_mass_x=x_max
    )
    assert dive.control("net_buoyancy") == pytest.approx(DIVE_CLIMB_BALLAST[0]["net_buoyancy"], rel=1e-7)
    lighter = p.copy()
    lighter[model.param_index("mass.movable.mass")] = 0.99 * lightest
    with pytest.raises((TrimInfeasibleError, TrimFailedError)):  # no glide within the rail
        _trim(model, DIVE_CLIMB_BALLAST[0], lighter)
    heavier = p.copy()
    heavier[model.param_index("mass.movable.mass")] = 1.01 * lightest
    assert _trim(model, DIVE_CLIMB_BALLAST[0], heavier).control("movable_mass_x") < x_max


def test_layout_metrics_read_the_vehicle(presets):
    vehicle = presets["utp-rectangular"]
    model = gc.build_model(dataclasses.replace(vehicle), compiled=False)
    ds = gc.sweep(
        model,
        {"mass.movable.mass": [4.0, 6.0]},
        operating_point={"kind": "glide", "flight_path_angle": -0.5, "speed": 0.3},
        metrics=("battery_mass", "rail_travel", "ballast_capacity"),
        progress=False,
    )
    assert ds["battery_mass"].values.tolist() == [4.0, 6.0]
    lo, hi = vehicle.mass.movable.x_range
    assert float(ds["rail_travel"][0]) == pytest.approx(hi - lo, rel=1e-15)
    lo, hi = vehicle.mass.ballast.net_buoyancy_range
    assert float(ds["ballast_capacity"][1]) == pytest.approx(hi - lo, rel=1e-15)
