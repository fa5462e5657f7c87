"""A vehicle varied through p behaves exactly like the same vehicle loaded from its file: limits,
Reynolds numbers, trims, linearisation; every result carries its p."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.dynamics import build_model
from glider_casadi.errors import GliderError, LinearizationError, SimulationError
from glider_casadi.parameters import with_parameters
from glider_casadi.vehicles import dumps_vehicle, loads_vehicle

GAMMA = math.radians(-25.0)
PERTURBED = (
    "wing.root_chord",
    "wing.taper",
    "wing.x",
    "mass.static_cg[2]",
    "mass.movable.x_range[0]",
    "mass.movable.x_range[1]",
    "mass.ballast.net_buoyancy_range[1]",
    "max_angle_of_attack",
    "reference_speed",
    "hull.length",
)


def _outcome(fn):
    """A trim's controls and state, or the error type and message."""
    try:
        trim = fn()
    except GliderError as exc:
        return type(exc).__name__, str(exc)
    return trim


def _same(a, b, rtol=1e-8):
    if isinstance(a, tuple) or isinstance(b, tuple):
        assert isinstance(a, tuple) and isinstance(b, tuple), (a, b)
        assert a == b  # same error, same admissible range in the message
        return
    np.testing.assert_allclose(a.u, b.u, rtol=rtol, atol=1e-12)
    np.testing.assert_allclose(a.x, b.x, rtol=rtol, atol=1e-12)


@pytest.mark.parametrize("draw", range(4))
def test_p_perturbation_equals_vehicle_file(model_of, presets, draw):
    rng = np.random.default_rng(1000 + draw)
    name = "utp-tapered"
    model, vehicle = model_of(name), presets[name]
    p = model.p.copy()
    for key in PERTURBED:
        i = model.param_index(key)
        p[i] *= 1 + rng.uniform(-0.25, 0.25)
    p[model.param_index("wing.taper")] = min(p[model.param_index("wing.taper")], 1.0)
    own = build_model(loads_vehicle(dumps_vehicle(with_parameters(vehicle, p))))
    assert own.input_limits() == model.input_limits(p)
    for request in (
        {"flight_path_angle": GAMMA, "speed": 0.3},
        {"flight_path_angle": math.radians(-40), "speed": 0.45},
        {"flight_path_angle": math.radians(-12), "speed": 0.5},
        {"flight_path_angle": math.radians(-60), "speed": 0.3},
        {"net_buoyancy": 0.1, "movable_mass_x": 0.02},
        {"net_buoyancy": -0.12, "movable_mass_x": -0.03},
    ):
        shared = _outcome(lambda request=request: gc.solve_steady_glide(model, p=p, **request))
        alone = _outcome(lambda request=request: gc.solve_steady_glide(own, **request))
        _same(shared, alone)
        if not isinstance(shared, tuple):
            np.testing.assert_array_equal(shared.p, p)
            assert shared.residual_norm <= gc.trim.RESIDUAL_TOL
            # linearisation at the trim uses trim.p: equal to the vehicle's own model
            np.testing.assert_allclose(gc.linearize(model, shared).A, gc.linearize(own, alone).A, rtol=1e-7, atol=1e-10)
            assert (
                pytest.approx(gc.stability_margins(own, alone).G_V, rel=1e-7) == gc.stability_margins(model, shared).G_V
            )


def test_trim_carries_p_and_foreign_p_refused(model_of):
    model = model_of("utp-tapered")
    p = model.p.copy()
    p[model.param_index("wing.root_chord")] *= 1.3
    trim = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3, p=p)
    assert "wing.root_chord=" in trim.vehicle_name and trim.to_json()["vehicle"] == trim.vehicle_name
    own = gc.linearize(model, trim)
    with pytest.raises(LinearizationError, match="does not describe the vehicle"):
        gc.linearize(model, trim, p=model.p)
    with pytest.raises(LinearizationError, match="does not describe the vehicle"):
        gc.stability_margins(model, trim, p=model.p)
    # a p that keeps the trim an equilibrium (an unused reporting parameter) is accepted
    same = p.copy()
    same[model.param_index("reference_speed")] = 0.5
    np.testing.assert_allclose(gc.linearize(model, trim, p=same).A, own.A, rtol=1e-12)
    # simulation from the trim stays on it under trim.p (and drifts under the preset's p)
    run = gc.simulate(model, trim, 20.0, u=trim.u, dt=1.0)
    np.testing.assert_array_equal(run.p, p)
    np.testing.assert_allclose(run.x[-1, 6:], trim.x[6:], atol=1e-7)
    drift = gc.simulate(model, trim.x, 20.0, u=trim.u, dt=1.0, p=model.p)
    assert np.abs(drift.x[-1, 6:] - trim.x[6:]).max() > 1e-4
    design = gc.design_lqr(
        gc.linearize(model, trim, "longitudinal", inputs=("elevator",)),
        *gc.paper_weights(gc.linearize(model, trim, "longitudinal", inputs=("elevator",))),
    )
    law = gc.lqr_law(design, model, trim)
    np.testing.assert_array_equal(law.p, p)
    closed = gc.simulate(model, trim.x, 5.0, control=law, dt=0.5)
    np.testing.assert_array_equal(closed.p, p)
    with pytest.raises(SimulationError, match="entries"):
        gc.simulate(model, trim.x, 5.0, u=trim.u, p=p[:-1])


def test_reynolds_numbers_follow_the_speed(presets):
    """reference_speed only reports: the same 0.3 m/s glide needs the same buoyancy whatever it is;
    frozen Reynolds numbers (reynolds_speed='reference') make the result depend on it."""
    base = presets["utp-tapered"]
    results = {}
    for mode in ("actual", "reference"):
        for ref in (0.3, 0.6):
            model = build_model(dataclasses.replace(base, reference_speed=ref, reynolds_speed=mode))
            results[mode, ref] = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3).control(
                "net_buoyancy"
            )
    assert results["actual", 0.3] == pytest.approx(results["actual", 0.6], rel=1e-9)
    assert results["reference", 0.3] == pytest.approx(results["actual", 0.3], rel=1e-9)  # equal where V = V_ref
    assert results["reference", 0.6] < 0.95 * results["reference", 0.3]  # frozen at a higher Re: less friction
