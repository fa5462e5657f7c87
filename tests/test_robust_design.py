"""Robust design over model scenarios (issue 23 item 2): ``optimize_design(..., scenarios=...)``.

The optimum over three members of the paper band satisfies every constraint in every member,
checked by independent trims (the ordinary glide solver from cold at each member's parameters,
eigenvalues of the ordinary linearisation, the tip-chord Reynolds number by its hand formula),
while the nominal optimum does not; the worst-case objective is the least of the members'
independently computed mission means; one scenario equal to the baseline reproduces the nominal
optimum."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design.robust import paper_band, scenario_parameters
from glider_casadi.errors import ModelError

MISSION = [
    {"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1},
    {"kind": "glide", "flight_path_angle": math.radians(25), "net_buoyancy": -0.1},
]
DESIGN = {"wing.root_chord": (0.06, 0.2), "wing.x": (-0.1, 0.1)}
OBJECTIVE = ("max", "horizontal_speed")
RE_MIN, SIGMA, GV_MIN = 2e4, 0.01, 0.65
CONSTRAINTS = [("max_real_eigenvalue", None, -SIGMA), ("wing.tip_chord_reynolds", RE_MIN, None), ("G_V", GV_MIN, None)]
MEMBERS = ("fin size x1.3", "section lift slope x0.7", "section lift slope x1.3")


@pytest.fixture(scope="module")
def model(model_of):
    return model_of("utp-rectangular")


@pytest.fixture(scope="module")
def members(model):
    band = paper_band(model)
    return {name: band[name] for name in MEMBERS}


def _member_p(model, design: dict, changes: dict) -> np.ndarray:
    p = model.p.copy()
    for name, value in {**changes, **design}.items():
        p[model.param_index(name)] = value
    return p


def _independent_check(model, p: np.ndarray) -> tuple[float, dict[str, float]]:
    """(mission mean horizontal speed, worst slack of each constraint) by cold ordinary trims."""
    vehicle = model.vehicle_at(p)
    speeds, slack = [], {"eig": math.inf, "re": math.inf, "gv": math.inf}
    for point in MISSION:
        trim = gc.solve_steady_glide(model, p=p, **{k: v for k, v in point.items() if k != "kind"})
        eig = np.linalg.eigvals(gc.linearize(model, trim, "reduced", inputs=()).A)
        tip_re = trim.speed * vehicle.wing.root_chord * vehicle.wing.taper / vehicle.kinematic_viscosity
        slack["eig"] = min(slack["eig"], -SIGMA - float(eig.real.max()))
        slack["re"] = min(slack["re"], tip_re / RE_MIN - 1)
        slack["gv"] = min(slack["gv"], gc.stability_margins(model, trim).G_V - GV_MIN)
        speeds.append(trim.horizontal_speed)
    return float(np.mean(speeds)), slack


@pytest.fixture(scope="module")
def robust_mean(model, members):
    return gc.optimize_design(
        model, design=DESIGN, mission=MISSION, objective=OBJECTIVE, constraints=CONSTRAINTS, scenarios=members
    )


def test_robust_optimum_meets_every_constraint_in_every_member_by_independent_trims(model, members, robust_mean):
    result = robust_mean
    assert result.scenario_names == MEMBERS and result.status == "Solve_Succeeded"
    for k, (name, changes) in enumerate(members.items()):
        p = _member_p(model, result.design, changes)
        np.testing.assert_array_equal(result.scenario_p[k], p)
        mean_speed, slack = _independent_check(model, p)
        assert min(slack.values()) >= -1e-6, (name, slack)
        assert result.scenario_values[k] == pytest.approx(mean_speed, rel=1e-8)
        assert len(result.trims[k]) == len(MISSION) and all(t.residual_norm <= 1e-9 for t in result.trims[k])
    assert result.objective_value == pytest.approx(np.mean(result.scenario_values), rel=1e-12)
    lo, hi = DESIGN["wing.root_chord"]
    assert lo <= result.design["wing.root_chord"] <= hi
    text = json.loads(result.to_json())
    assert text["scenario_names"] == list(MEMBERS) and len(text["trims"][MEMBERS[0]]) == len(MISSION)


def test_the_nominal_optimum_is_not_robust(model, members, robust_mean):
    """The nominal optimum's chord misses the tip-chord Reynolds bound in the larger-fin member
    (slower there); the robust chord is larger and holds it (the constraint is active there)."""
    nominal = gc.optimize_design(model, design=DESIGN, mission=MISSION, objective=OBJECTIVE, constraints=CONSTRAINTS)
    _, slack = _independent_check(model, _member_p(model, nominal.design, members["fin size x1.3"]))
    assert slack["re"] < -1e-4
    assert robust_mean.design["wing.root_chord"] > nominal.design["wing.root_chord"] * (1 + 1e-3)
    assert any(k.startswith("wing.tip_chord_reynolds") and k.endswith("@fin size x1.3") for k in robust_mean.active)


def test_worst_case_objective_is_the_least_member_value(model, members):
    result = gc.optimize_design(
        model,
        design=DESIGN,
        mission=MISSION,
        objective=OBJECTIVE,
        constraints=CONSTRAINTS,
        scenarios=members,
        scenario_objective="worst-case",
    )
    values = [_independent_check(model, _member_p(model, result.design, c))[0] for c in members.values()]
    assert result.objective_value == pytest.approx(min(values), rel=1e-8)
    np.testing.assert_allclose(result.scenario_values, values, rtol=1e-8)


def test_one_baseline_scenario_reproduces_the_nominal_optimum(model):
    kwargs = dict(design=DESIGN, mission=MISSION, objective=OBJECTIVE, constraints=CONSTRAINTS)
    nominal = gc.optimize_design(model, **kwargs)
    robust = gc.optimize_design(model, **kwargs, scenarios=[{}])
    for name in DESIGN:
        assert robust.design[name] == pytest.approx(nominal.design[name], rel=1e-7, abs=1e-9)
    assert robust.objective_value == pytest.approx(nominal.objective_value, rel=1e-9)


def test_bad_scenarios_are_refused(model):
    with pytest.raises(ModelError, match="changes wing.x, a design variable"):
        scenario_parameters(model, [{"wing.x": 0.0}], model.p, DESIGN)
    with pytest.raises(ModelError, match="at least one scenario"):
        scenario_parameters(model, [], model.p, DESIGN)
    with pytest.raises(ModelError, match="not a valid vehicle"):
        scenario_parameters(model, {"bad": {"wing.span": -1.0}}, model.p, DESIGN)
    with pytest.raises(ModelError, match="scenario_objective must be one of"):
        gc.optimize_design(
            model, design=DESIGN, mission=MISSION, objective=OBJECTIVE, scenarios=[{}], scenario_objective="median"
        )
