"""Batched linear metrics (issue 23 item 5): the sweep's eigenvalue and margin metrics computed
for a whole chunk at once equal the one-trim definitions (``linearize`` + ``stability_margins``)
point by point, and a batch that cannot give a value falls back to the one-trim evaluation (its
value or its reason)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design.linear_metrics import TrimBatch, slowest_mode_time_constant
from glider_casadi.design.metrics import evaluate_metrics, get_metric, register_metric, resolve_metrics
from glider_casadi.linearize import linearize
from glider_casadi.stability import stability_margins

LINEAR = ("max_real_eigenvalue", "slowest_mode_damping_ratio", "slowest_mode_time_constant", "G_H", "G_V")


def _one_by_one(model, trim) -> list[float]:
    """The one-trim definitions, written out independently of the metric registry."""
    eig = np.linalg.eigvals(linearize(model, trim, "reduced", inputs=()).A)
    moving = eig[np.abs(eig) > 1e-9]
    lam = moving[np.argmax(moving.real)]
    margins = stability_margins(model, trim)
    return [eig.real.max(), -lam.real / abs(lam), 1 / abs(lam.real), margins.G_H, margins.G_V]


@pytest.mark.parametrize("vehicle", ["utp-tapered", "slocum-like"])
def test_batched_linear_metrics_equal_the_one_trim_definitions(model_of, vehicle):
    model = model_of(vehicle)
    trims = [
        gc.solve_steady_glide(model, flight_path_angle=math.radians(g), speed=0.3) for g in (-15.0, -25.0, -40.0, 30.0)
    ]
    values, errors = evaluate_metrics(model, trims, resolve_metrics(model, "glide", LINEAR))
    assert errors == [""] * len(trims)
    expected = np.array([_one_by_one(model, t) for t in trims])
    np.testing.assert_allclose(values, expected, rtol=1e-9, atol=1e-12)
    # and each registered one-trim function (the fallback path) agrees with its batch
    for j, name in enumerate(LINEAR):
        evaluate = get_metric(name).evaluate
        assert evaluate is not None
        one = [evaluate(model, t) for t in trims]
        np.testing.assert_allclose(values[:, j], one, rtol=1e-9, atol=1e-12)


def test_batched_eigenvalues_at_spirals(model_of):
    model = model_of("slocum-like")
    trims = [
        gc.solve_steady_spiral(model, flight_path_angle=math.radians(-25), speed=0.3, turn_radius=r) for r in (30, 50)
    ]
    names = ("max_real_eigenvalue", "slowest_mode_time_constant")
    values, errors = evaluate_metrics(model, trims, resolve_metrics(model, "spiral", names))
    assert errors == ["", ""]
    for k, trim in enumerate(trims):
        eig = np.linalg.eigvals(linearize(model, trim, "reduced", inputs=()).A)
        assert values[k, 0] == pytest.approx(eig.real.max(), rel=1e-9, abs=1e-12)
    assert TrimBatch(model, trims).A.shape == (2, 8, 8)


def test_neutral_slowest_mode_has_an_infinite_time_constant():
    """A purely imaginary slowest pair: 1/|Re| is inf (not NaN, so no one-by-one fallback)."""

    class Fake:
        eigenvalues = np.array([[1j, -1j, -2.0 + 0j]])

    assert slowest_mode_time_constant(Fake()).tolist() == [math.inf]  # type: ignore[arg-type]


def test_batch_nan_falls_back_to_the_one_trim_evaluation(model_of):
    model = model_of("utp-tapered")
    trims = [gc.solve_steady_glide(model, flight_path_angle=math.radians(g), speed=0.3) for g in (-20.0, -30.0)]
    calls = []

    def evaluate(m, trim):
        calls.append(trim.flight_path_angle)
        if trim.flight_path_angle < math.radians(-25):
            raise gc.errors.LinearizationError("no value at this trim (test)")
        return 7.0

    register_metric(
        "test_batched_fallback",
        "-",
        "batch gives NaN at the first trim",
        evaluate=evaluate,
        batch=lambda batch: np.array([np.nan, np.nan]),
        replace="test_batched_fallback" in gc.metric_names(),
    )
    values, errors = evaluate_metrics(model, trims, (get_metric("test_batched_fallback"),))
    assert values[0, 0] == 7.0 and np.isnan(values[1, 0])
    assert errors[0] == "" and "LinearizationError: no value at this trim (test)" in errors[1]
    assert len(calls) == 2


def test_batch_needs_an_evaluate_function():
    with pytest.raises(gc.errors.ModelError, match="batch= goes with evaluate="):
        register_metric("test_batch_only", "-", "x", expression=lambda s: s.speed, batch=lambda b: np.zeros(1))


def test_batched_linear_metrics_of_an_mx_model(model_of, mx_models):
    """The batch kernel of an MX-built model (differentiated by whole symbols) gives the SX model's values."""
    grid = {"flight_path_angle": np.radians([-20.0, -30.0])}
    op = {"kind": "glide", "speed": 0.3}
    sx = gc.sweep(model_of("utp-tapered"), grid, operating_point=op, metrics=LINEAR, progress=False)
    mx = gc.sweep(mx_models["utp-tapered"], grid, operating_point=op, metrics=LINEAR, progress=False)
    for name in LINEAR:
        np.testing.assert_allclose(mx[name].values, sx[name].values, rtol=1e-9, atol=1e-12)
