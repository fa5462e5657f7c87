"""Metrics in other water (review of issue 25/27): range_per_energy and mean_power use the local net
buoyancy m - rho V, not the ballast setting; horizontal_speed is through the water.

Independent truths: the hand formula m0_local = m0_set + (rho_ref - rho) V_ref of a pumped
glider (the displaced volume stays at V_ref = neutral_mass / rho_ref), glide_ratio / (|m0| g),
and speed cos(gamma) through the water against the over-ground speed with a current.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design import get_metric
from glider_casadi.ocean import local_net_buoyancy, with_current
from glider_casadi.vehicle import EnergyModel

GAMMA = math.radians(-25.0)
OP = {"kind": "glide", "flight_path_angle": GAMMA, "speed": 0.3}


def test_range_per_energy_uses_the_local_net_buoyancy(model_of):
    model = model_of("utp-tapered")
    v = model.vehicle
    names = ["net_buoyancy", "range_per_energy", "horizontal_speed", "sink_rate"]
    ds = gc.sweep(model, {"water_density": [1025.0, 1027.0]}, operating_point=OP, metrics=names, progress=False)
    v_ref = v.mass.neutral_mass / v.reference_density
    local = ds["net_buoyancy"].values + (v.reference_density - np.array([1025.0, 1027.0])) * v_ref
    hand = ds["horizontal_speed"].values / np.abs(ds["sink_rate"].values) / (np.abs(local) * v.gravity)
    np.testing.assert_allclose(ds["range_per_energy"].values, hand, rtol=1e-9)
    # the same trim at 1027 by solve_steady_glide: local net buoyancy from the model
    trim = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3, density=1027.0)
    assert local_net_buoyancy(model, trim) == pytest.approx(local[1], rel=1e-8)
    # numbers: 2.539 -> 2.534 m/J (with the setting it was 2.539 -> 1.330)
    assert ds["range_per_energy"].values == pytest.approx([2.5386, 2.5336], abs=2e-4)


def test_mean_power_uses_the_local_net_buoyancy(presets):
    base = presets["utp-tapered"]
    vehicle = dataclasses.replace(base, energy=EnergyModel(pump_efficiency=0.5, hotel_power=0.3, battery_energy=1e6))
    model = gc.build_model(vehicle, compiled=False)
    names = ["net_buoyancy", "mean_power", "range_per_energy", "horizontal_speed", "sink_rate"]
    ds = gc.sweep(model, {"water_density": [1023.0, 1027.0]}, operating_point=OP, metrics=names, progress=False)
    v_ref = base.mass.neutral_mass / base.reference_density
    local = ds["net_buoyancy"].values + (base.reference_density - np.array([1023.0, 1027.0])) * v_ref
    power = np.abs(local) * base.gravity * np.abs(ds["sink_rate"].values) / 0.5 + 0.3
    np.testing.assert_allclose(ds["mean_power"].values, power, rtol=1e-9)
    np.testing.assert_allclose(ds["range_per_energy"].values, ds["horizontal_speed"].values / power, rtol=1e-9)


def test_horizontal_speed_is_through_the_water(model_of):
    model = model_of("utp-tapered")
    description = get_metric("horizontal_speed").description
    assert "through the water" in description and not description.startswith("speed over ground")
    assert "over ground" in get_metric("ground_speed").description
    p = with_current(model, north=-0.1)
    ds = gc.sweep(
        model,
        {"speed": [0.3]},
        operating_point={"kind": "glide", "flight_path_angle": GAMMA},
        metrics=["horizontal_speed", "ground_speed"],
        p=p,
        progress=False,
    )
    assert float(ds["horizontal_speed"][0]) == pytest.approx(0.3 * math.cos(GAMMA), rel=1e-9)
    assert float(ds["ground_speed"][0]) == pytest.approx(0.3 * math.cos(GAMMA) - 0.1, rel=1e-9)
