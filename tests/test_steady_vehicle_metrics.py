"""A steady-flight vehicle (no moment model: its CG, inertia, added mass and moment coefficients
are placeholders) gets no stability or mass-budget metrics from a sweep: the linear metrics fail
at every point with the reason, the mass-budget ones are refused, while the steady-flight metrics
(speed, range per energy) are computed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design.sweep_io import failure_messages
from glider_casadi.errors import ModelError

OP = {"kind": "glide", "flight_path_angle": math.radians(-25), "speed": 0.25, "moment_balance": False}


@pytest.fixture(scope="module")
def steady_model():
    return gc.build_model(gc.load_vehicle("seaglider-basestation"))


def test_linear_metrics_of_a_steady_flight_vehicle_fail_with_the_reason(steady_model):
    ds = gc.sweep(
        steady_model,
        {"water_density": [1020.0, 1025.0]},
        operating_point=OP,
        metrics=["max_real_eigenvalue", "speed"],
        progress=False,
    )
    assert np.isnan(ds["max_real_eigenvalue"].values).all() and (ds["failure"].values != 0).all()
    assert all("needs the moment model" in m for m in failure_messages(ds).reshape(-1))


def test_mass_budget_metrics_are_refused_and_steady_metrics_computed(steady_model):
    with pytest.raises(ModelError, match="mass-budget metric .* needs the moment model"):
        gc.sweep(steady_model, {"water_density": [1020.0]}, operating_point=OP, metrics=["inertia_xx"], progress=False)
    ds = gc.sweep(
        steady_model, {"water_density": [1020.0]}, operating_point=OP, metrics=["range_per_energy"], progress=False
    )
    assert np.isfinite(ds["range_per_energy"].values).all() and (ds["failure"].values == 0).all()
