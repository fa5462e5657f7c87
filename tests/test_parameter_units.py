"""Every entry of p has a unit, for every preset and model form (a new field without a unit
breaks ``model.units``, the sweep files' CF units and the docs' vehicle-file reference)."""

from __future__ import annotations

import dataclasses

import pytest

import glider_casadi as gc
from glider_casadi.parameters import parameter_unit


@pytest.mark.parametrize("name", gc.preset_names())
def test_every_parameter_of_every_preset_has_a_unit(name):
    model = gc.build_model(gc.load_vehicle(name))
    units = model.units.parameter
    assert set(units) == set(model.param_names)
    assert all(isinstance(u, str) and u for u in units.values())


def test_the_drag_reference_unit_follows_the_drag_scaling():
    vehicle = gc.load_vehicle("seaglider-basestation")
    assert vehicle.coefficients.drag_scaling == "dynamic-pressure"
    assert parameter_unit("coefficients.drag_reference", vehicle) == "Pa"
    reynolds = dataclasses.replace(
        vehicle, coefficients=dataclasses.replace(vehicle.coefficients, drag_scaling="reynolds")
    )
    assert parameter_unit("coefficients.drag_reference", reynolds) == "-"
