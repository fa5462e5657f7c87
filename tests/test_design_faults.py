"""Faults of the mission design optimiser (issue 23, item 4), each against an independent truth:
optima inside their box and verified there by ordinary trims, no sensitivity where the problem's
structure changes, design variables without effect refused, internal limits reported active,
unbounded objectives explained, starts found away from a baseline that cannot fly the mission,
and one built problem for requests that differ only in values."""

from __future__ import annotations

import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design import optimum
from glider_casadi.design import problem as design_problems
from glider_casadi.design.mission import parse_mission
from glider_casadi.errors import (
    DesignInfeasibleError,
    GliderError,
    ModelError,
    TrimFailedError,
    TrimInfeasibleError,
)
from glider_casadi.trim import BETA_MAX

DIVE = {"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1}
SPIRAL = {
    "kind": "spiral",
    "flight_path_angle": math.radians(-25),
    "net_buoyancy": 0.1,
    "roll_mass_angle": math.radians(30),
    "free": ["rudder"],
}
SPAN = {"wing.span": (0.6, 1.2)}
FASTEST = ("max", "horizontal_speed")


@pytest.fixture(scope="module")
def model(model_of):
    return model_of("utp-rectangular")


@pytest.fixture(scope="module")
def fastest_dive(model):
    """The fastest -25 deg dive over the span (the span ends on its lower bound)."""
    return gc.optimize_design(model, design=SPAN, mission=[DIVE], objective=FASTEST)


def _forward_glide(model, trim, p):
    """The ordinary forward glide with a trim's controls under p."""
    return gc.solve_steady_glide(
        model, net_buoyancy=trim.control("net_buoyancy"), movable_mass_x=trim.control("movable_mass_x"), p=p
    )


@pytest.mark.parametrize(
    "preset, name, bounds, objective, side",
    [
        ("utp-tapered", "wing.taper", (0.3, 1.0), ("max", "wing.tip_chord_reynolds"), 1),  # (taper 1 + 1e-10 failed)
        ("utp-rectangular", "wing.root_chord", (0.06, 0.2), FASTEST, 0),
    ],
)
def test_the_optimum_lies_in_its_box_and_its_trims_verify_there(
    model_of, monkeypatch, preset, name, bounds, objective, side
):
    """IPOPT ends these optima about 1e-10 beyond a bound (checked, so the test exercises the
    fault); the design returned is projected onto the bound exactly and its glide re-solved there:
    the ordinary forward glide of the returned p reproduces it, with a residual far below the
    trim acceptance tolerance (1e-9) that an unpolished trim would only just meet."""
    model = model_of(preset)
    ipopt_design, polish = [], optimum._polish

    def spy(problem, z, *args):  # (records IPOPT's own answer)
        ipopt_design.append(z[0])
        return polish(problem, z, *args)

    monkeypatch.setattr(optimum, "_polish", spy)
    result = gc.optimize_design(model, design={name: bounds}, mission=[DIVE], objective=objective)
    lo, hi = bounds
    assert not lo <= ipopt_design[0] <= hi  # IPOPT's own answer leaves the box ...
    assert lo <= result.design[name] <= hi  # ... the returned design does not
    assert result.design[name] == bounds[side] and result.active[name] == ("lower", "upper")[side]
    assert result.p[model.param_index(name)] == result.design[name]
    (trim,) = result.trims
    np.testing.assert_array_equal(trim.p, result.p)
    assert trim.residual_norm <= 1e-12
    again = _forward_glide(model, trim, result.p)
    assert again.flight_path_angle == pytest.approx(DIVE["flight_path_angle"], abs=1e-9)
    np.testing.assert_allclose(again.x, trim.x, atol=1e-9)


def test_lateral_parameters_get_no_sensitivity_at_wings_level_glides(model, fastest_dive):
    """A glide imposes only the longitudinal rows of F: a lateral CG offset unbalances its sway,
    roll and yaw rows (checked on the full residual), so its 'sensitivity' is meaningless and is
    listed with its reason instead; the others still equal finite differences of re-optimised
    objectives, and one off-diagonal inertia entry alone is no valid vehicle either way."""
    result = fastest_dive
    (trim,) = result.trims
    for name, unbalanced in (("mass.static_cg[1]", True), ("hull.drag_factor", False)):
        p = result.p.copy()
        p[model.param_index(name)] += 1e-3
        lateral = model.residual(trim.x, trim.u, p)[[1, 3, 5]]
        assert (np.abs(lateral).max() > 1e-6) == unbalanced
        assert (name in result.invalid_sensitivities) == unbalanced
        assert (name in result.sensitivities) != unbalanced
    assert "lateral force rows" in result.invalid_sensitivities["mass.static_cg[1]"]
    assert "either way" in result.invalid_sensitivities["mass.static_inertia[0][1]"]
    assert "wing.taper" in result.sensitivities  # (taper 1: invalid one way only, the derivative holds the other)
    i, step = model.param_index("hull.drag_factor"), 1e-3
    values = []
    for sign in (1, -1):
        p = model.p.copy()
        p[i] += sign * step
        values.append(gc.optimize_design(model, design=SPAN, mission=[DIVE], objective=FASTEST, p=p).objective_value)
    fd = (values[0] - values[1]) / (2 * step)
    assert abs(fd) > 1e-3
    assert result.sensitivities["hull.drag_factor"] == pytest.approx(fd, rel=1e-4)
    assert '"mass.static_cg[1]": "perturbing it unbalances' in result.to_json()


def test_a_spiral_keeps_its_lateral_sensitivities(model):
    """At a spiral every row of F is imposed: the lateral CG offset is an ordinary parameter there."""
    result = gc.optimize_design(
        model, design={"vertical_tail.span": (0.1, 0.3)}, mission=[{**SPIRAL, "free": []}], objective=FASTEST
    )
    assert "mass.static_cg[1]" in result.sensitivities
    assert "mass.static_cg[1]" not in result.invalid_sensitivities


def test_a_design_variable_without_effect_is_refused(model):
    """The rows a wings-level glide imposes (surge, heave, pitch) do not change with the lateral
    CG offset (checked on the full residual: only the lateral rows, not imposed, do), nor does
    the objective, so as a design variable its optimum would be arbitrary."""
    trim = gc.solve_steady_glide(model, flight_path_angle=DIVE["flight_path_angle"], net_buoyancy=0.1)
    longitudinal = model.residual(trim.x, trim.u, model.p)[[0, 2, 4]]
    for y in (-0.01, 0.01):
        p = model.p.copy()
        p[model.param_index("mass.static_cg[1]")] = y
        residual = model.residual(trim.x, trim.u, p)
        np.testing.assert_allclose(residual[[0, 2, 4]], longitudinal, rtol=0, atol=1e-14)
        assert np.abs(residual[[1, 3, 5]]).max() > 1e-3
    with pytest.raises(ModelError, match=r"mass\.static_cg\[1\] has no effect"):
        gc.optimize_design(
            model, design={**SPAN, "mass.static_cg[1]": (-0.01, 0.01)}, mission=[DIVE], objective=FASTEST
        )


def test_internal_limits_are_reported_active(model, fastest_dive):
    """The least sideslip of a spiral with the rudder free ends on the solver's internal
    sideslip limit (20 deg): reported like any other active bound; an optimum off every
    internal limit reports none."""
    result = gc.optimize_design(
        model, design={"vertical_tail.span": (0.1, 0.3)}, mission=[SPIRAL], objective=("min", "beta")
    )
    assert result.trims[0].beta == pytest.approx(-BETA_MAX, abs=1e-8)
    assert result.active["sideslip[0] (internal limit)"] == "lower"
    assert not [label for label in fastest_dive.active if "internal limit" in label]


def test_an_unbounded_objective_says_what_to_bound(model):
    """With the rudder free the turn can be cancelled: the turn radius grows without bound and
    IPOPT's steps fail; the error says so and names the metric to bound."""
    with pytest.raises(TrimFailedError, match="may be unbounded") as caught:
        gc.optimize_design(
            model,
            design={"vertical_tail.span": (0.1, 0.3)},
            mission=[SPIRAL],
            objective=("max", "turn_radius_magnitude"),
        )
    assert caught.value.status in optimum.UNBOUNDED_STATUSES
    assert "('turn_radius_magnitude', None, UPPER)" in str(caught.value)


SHALLOW = {"kind": "glide", "flight_path_angle": math.radians(-6), "net_buoyancy": 0.2}


def test_a_mission_the_baseline_cannot_fly_starts_from_another_design(model):
    """The baseline span (0.98 m) has no -6 deg glide with 0.2 kg; longer spans have. The start
    search finds one, and the optimum (the least wing area) is the shortest span that flies it:
    the ordinary forward glide of the optimum reproduces the mission point, a 0.1 % shorter span
    has no such glide."""
    targets = {k: v for k, v in SHALLOW.items() if k != "kind"}
    with pytest.raises(GliderError):
        gc.solve_steady_glide(model, **targets)
    result = gc.optimize_design(
        model, design={"wing.span": (0.8, 1.6)}, mission=[SHALLOW], objective=("min", "wing.area")
    )
    search = result.start_search
    assert search is not None and search["designs_tried"] >= 1 and "has no trim" in search["baseline_failure"]
    assert 0.8 <= result.design["wing.span"] < search["design"]["wing.span"] <= 1.6
    assert result.objective_value < result.baseline_value
    again = _forward_glide(model, result.trims[0], result.p)
    assert again.flight_path_angle == pytest.approx(SHALLOW["flight_path_angle"], abs=1e-8)
    shorter = result.p.copy()
    shorter[model.param_index("wing.span")] *= 0.999
    with pytest.raises(GliderError):
        gc.solve_steady_glide(model, p=shorter, **targets)


def test_no_starting_design_flies_the_mission(model):
    """A 1 m/s dive at -25 deg needs more ballast than the vehicle has at both ends of the span
    box (ordinary trims): refused after the start search, saying how many designs were tried."""
    fast = {"flight_path_angle": math.radians(-25), "speed": 1.0}
    for span in SPAN["wing.span"]:
        p = model.p.copy()
        p[model.param_index("wing.span")] = span
        with pytest.raises(TrimInfeasibleError, match="outside the ballast range"):
            gc.solve_steady_glide(model, p=p, **fast)
    with pytest.raises(DesignInfeasibleError, match="none of 9 further starting designs"):
        gc.optimize_design(model, design=SPAN, mission=[{"kind": "glide", **fast}], objective=("min", "wing.area"))


def test_new_bounds_and_targets_reuse_the_built_problem(model, monkeypatch):
    """Requests differing only in a constraint bound, a decay rate and a flight-path target share
    one built problem; each is solved with its own values: the least area of 0.1 m^2 (chord
    0.12 m) sets the span, and the objective equals the ordinary trim's speed of that design."""

    def request(area, sigma, gamma_deg):
        mission = [{**DIVE, "flight_path_angle": math.radians(gamma_deg)}]
        constraints = [("wing.area", area, None), ("max_real_eigenvalue", None, -sigma)]
        return {"design": SPAN, "mission": mission, "objective": FASTEST, "constraints": constraints}

    def built(req):
        points = parse_mission(model, req["mission"])
        return optimum.design_problem(model, req["design"], points, req["objective"], req["constraints"])

    first, second = request(0.09, 0.01, -25), request(0.1, 0.005, -30)
    gc.optimize_design(model, **first)
    result = gc.optimize_design(model, **second)
    assert built(first) is built(second)
    chord = model.value("wing.root_chord", model.p)
    assert result.design["wing.span"] == pytest.approx(0.1 / chord, rel=1e-8)
    assert result.active["wing.area[0]"] == "lower"
    p = model.p.copy()
    p[model.param_index("wing.span")] = 0.1 / chord
    trim = gc.solve_steady_glide(model, flight_path_angle=math.radians(-30), net_buoyancy=0.1, p=p)
    assert result.objective_value == pytest.approx(trim.horizontal_speed, rel=1e-8)
    assert result.metrics[0]["max_real_eigenvalue"] <= -0.005
    monkeypatch.setattr(design_problems, "CACHE_SIZE", 1)  # the cache is bounded (least recently used first)
    built({**second, "objective": ("min", "horizontal_speed")})
    assert len(model.cache["design_problems"]) == 1
