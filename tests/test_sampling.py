"""Sampling and global sensitivity (issue 23 item 2): space-filling samples of a box (their
defining properties), sweeps over a point list (the same numbers as the ordinary trims at those
points), and Sobol' indices checked on the Ishigami function and on a swept product metric
against their closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design.sampling import (
    global_sensitivity,
    saltelli_points,
    sample,
    sobol_indices_of,
    unit_sample,
)
from glider_casadi.design.sweep_spec import PointList
from glider_casadi.errors import ModelError

GLIDE = {"kind": "glide", "speed": 0.3}


# ----------------------------------------------------------------------------- samples
def test_latin_hypercube_puts_one_point_in_every_slice_of_every_axis():
    n = 50
    unit = unit_sample(n, 3, "latin-hypercube", seed=4)
    for j in range(3):
        assert sorted(np.floor(unit[:, j] * n).astype(int).tolist()) == list(range(n))


def test_sobol_points_are_balanced_and_need_a_power_of_two():
    unit = unit_sample(64, 2, "sobol", seed=1)
    for j in range(2):  # a (t, m, s)-net in base 2: every dyadic slice of an axis holds its share
        counts = np.bincount(np.floor(unit[:, j] * 8).astype(int), minlength=8)
        assert counts.tolist() == [8] * 8
    with pytest.raises(ModelError, match="power of 2.*use 64 or 128"):
        unit_sample(100, 2, "sobol")
    with pytest.raises(ModelError, match="method must be one of"):
        unit_sample(8, 2, "grid")


def test_sample_scales_into_the_box_and_is_reproducible():
    bounds = {"wing.span": (0.6, 1.2), "flight_path_angle": (math.radians(-40), math.radians(-15))}
    points = sample(bounds, 32, "halton", seed=3)
    assert len(points) == 32 and list(points.columns) == list(bounds)
    for name, (lo, hi) in bounds.items():
        assert np.all((points.columns[name] >= lo) & (points.columns[name] <= hi))
    again = sample(bounds, 32, "halton", seed=3)
    for name in bounds:
        np.testing.assert_array_equal(points.columns[name], again.columns[name])
    with pytest.raises(ModelError, match="lower < upper"):
        sample({"wing.span": (1.0, 0.5)}, 8)


def test_point_list_columns_must_have_one_length():
    with pytest.raises(ModelError, match="same length"):
        PointList({"wing.span": [0.8, 0.9], "speed": [0.3]})


# ----------------------------------------------------------------------------- point-list sweeps
def test_point_list_sweep_equals_the_ordinary_trims(model_of):
    model = model_of("utp-tapered")
    points = sample({"wing.root_chord": (0.08, 0.16), "flight_path_angle": (math.radians(-40), math.radians(-15))}, 8)
    ds = gc.sweep(model, points, operating_point=GLIDE, metrics=("alpha", "net_buoyancy", "G_V"), progress=False)
    assert ds["alpha"].dims == ("point",) and ds["wing.root_chord"].dims == ("point",)
    assert int(ds.attrs["n_failed"]) == 0
    for k in range(len(points)):
        p = model.p.copy()
        p[model.param_index("wing.root_chord")] = points.columns["wing.root_chord"][k]
        trim = gc.solve_steady_glide(model, p=p, speed=0.3, flight_path_angle=points.columns["flight_path_angle"][k])
        assert float(ds["alpha"][k]) == pytest.approx(trim.alpha, rel=1e-8, abs=1e-12)
        assert float(ds["net_buoyancy"][k]) == pytest.approx(trim.control("net_buoyancy"), rel=1e-8, abs=1e-12)
        assert float(ds["G_V"][k]) == pytest.approx(gc.stability_margins(model, trim).G_V, rel=1e-8)


# ----------------------------------------------------------------------------- Sobol' indices
def _ishigami_indices(a: float = 7.0, b: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form first-order and total indices of the Ishigami function on [-pi, pi]^3."""
    pi4, pi8 = math.pi**4, math.pi**8
    v1 = 0.5 * (1 + b * pi4 / 5) ** 2
    v2 = a**2 / 8
    v13 = 8 * b**2 * pi8 / 225
    v = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


def test_sobol_indices_of_the_ishigami_function():
    def ishigami(x):
        return np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])

    bounds = {f"x{i}": (-math.pi, math.pi) for i in (1, 2, 3)}
    result = sobol_indices_of(ishigami, bounds, 2**14, seed=7)
    first, total = _ishigami_indices()
    np.testing.assert_allclose([result.first[n] for n in bounds], first, atol=0.02)
    np.testing.assert_allclose([result.total[n] for n in bounds], total, atol=0.02)
    for i, name in enumerate(bounds):  # the bootstrap intervals hold the true values
        lo, hi = result.total_interval[name]
        assert lo - 0.01 <= total[i] <= hi + 0.01
    assert result.n_used == 2**14 and result.n_dropped == 0


def test_global_sensitivity_of_a_swept_wing_area(model_of):
    """wing.area of the rectangular wing is span x chord: for independent uniforms X1 X2 the
    partial variances are Var(X1) E[X2]^2, Var(X2) E[X1]^2 and Var(X1) Var(X2) (interaction)."""
    model = model_of("utp-rectangular")
    bounds = {"wing.span": (0.6, 1.2), "wing.root_chord": (0.06, 0.2)}
    indices, ds = global_sensitivity(
        model,
        bounds,
        64,
        operating_point={"kind": "glide", "flight_path_angle": -0.44, "speed": 0.3},
        metrics=("wing.area",),
        progress=False,
    )
    assert ds["wing.area"].size == 64 * 4 and int(ds.attrs["n_failed"]) == 0
    np.testing.assert_allclose(ds["wing.area"], ds["wing.span"] * ds["wing.root_chord"], rtol=1e-12)
    (m1, w1), (m2, w2) = [((lo + hi) / 2, (hi - lo) ** 2 / 12) for lo, hi in bounds.values()]
    v1, v2, v12 = w1 * m2**2, w2 * m1**2, w1 * w2
    v = v1 + v2 + v12
    area = indices["wing.area"]
    assert area.first["wing.span"] == pytest.approx(v1 / v, abs=0.05)
    assert area.first["wing.root_chord"] == pytest.approx(v2 / v, abs=0.05)
    assert area.total["wing.span"] == pytest.approx((v1 + v12) / v, abs=0.05)
    assert area.total["wing.root_chord"] == pytest.approx((v2 + v12) / v, abs=0.05)


def test_saltelli_design_layout():
    points = saltelli_points({"a": (0, 1), "b": (2, 3)}, 8, seed=0)
    a, b = (np.asarray(points.columns[k]).reshape(4, 8) for k in "ab")
    np.testing.assert_array_equal(a[2], a[1])  # AB_a: column a from B ...
    np.testing.assert_array_equal(b[2], b[0])  # ... the rest from A
    np.testing.assert_array_equal(a[3], a[0])
    np.testing.assert_array_equal(b[3], b[1])


def test_point_list_sweep_checkpoint_round_trip(model_of, tmp_path):
    model = model_of("utp-tapered")
    points = sample({"wing.root_chord": (0.08, 0.16), "speed": (0.25, 0.4)}, 6, "latin-hypercube")
    op = {"kind": "glide", "flight_path_angle": math.radians(-25)}
    path = tmp_path / "points.nc"
    ds = gc.sweep(model, points, operating_point=op, metrics=("alpha",), checkpoint=path, chunk_size=2, progress=False)
    back = gc.open_sweep(path)
    assert back["alpha"].dims == ("point",) and "chunk_done" not in back
    np.testing.assert_array_equal(back["alpha"].values, ds["alpha"].values)
    np.testing.assert_array_equal(back["speed"].values, points.columns["speed"])
    resumed = gc.sweep(
        model,
        points,
        operating_point=op,
        metrics=("alpha",),
        checkpoint=path,
        resume=True,
        chunk_size=2,
        progress=False,
    )
    assert resumed.drop_attrs().identical(ds.drop_attrs())
