"""A sweep file passes the IOOS compliance checker's CF-1.10 suite with every point scored
(dotted parameter and metric names are stored under CF names and read back unchanged)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design.sweep_io import cf_named, own_named


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory, model_of):
    path = tmp_path_factory.mktemp("cf") / "sweep.nc"
    grid = {"flight_path_angle": np.radians([-30.0, -20.0, -2.0]), "wing.root_chord": [0.1, 0.12]}
    ds = gc.sweep(
        model_of("utp-tapered"),
        grid,
        operating_point={"kind": "glide", "speed": 0.3},
        metrics=("glide_ratio", "wing.area", "lqr_gain[elevator,theta]"),
        checkpoint=path,
        progress=False,
    )
    return path, ds


def test_the_sweep_file_is_cf_1_10_compliant(sweep_file, tmp_path):
    runner = pytest.importorskip("compliance_checker.runner")
    path, _ = sweep_file
    runner.CheckSuite.load_all_available_checkers()
    report = tmp_path / "report.json"
    runner.ComplianceChecker.run_checker(
        str(path), ["cf:1.10"], verbose=0, criteria="strict", output_filename=str(report), output_format="json"
    )
    result = next(iter(json.loads(report.read_text()).values()))
    failed = [
        (item["name"], item["msgs"])
        for level in ("high_priorities", "medium_priorities", "low_priorities")
        for item in result.get(level, [])
        if item["value"][0] != item["value"][1]
    ]
    assert not failed and result["scored_points"] == result["possible_points"] > 100


def test_cf_names_are_given_back_on_reading(sweep_file):
    path, ds = sweep_file
    back = gc.design.open_sweep(path)
    assert sorted(map(str, back.variables)) == sorted(map(str, ds.variables))
    np.testing.assert_array_equal(back["wing.area"].values, ds["wing.area"].values)
    renamed = cf_named(ds)
    assert "wing_root_chord" in renamed.dims and "lqr_gain_elevator_theta" in renamed
    assert renamed["wing_area"].attrs["glider_casadi_name"] == "wing.area"
    assert sorted(map(str, own_named(renamed).variables)) == sorted(map(str, ds.variables))
