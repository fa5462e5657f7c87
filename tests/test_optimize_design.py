"""Mission design optimisation (issue 10): against dense grids, independent re-verification,
sensitivities against re-optimisation, phase 1, Pareto fronts."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import DesignInfeasibleError, GliderError, ModelError

MISSION = [
    {"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1},
    {"kind": "glide", "flight_path_angle": math.radians(25), "net_buoyancy": -0.1},
]
DESIGN = {"wing.root_chord": (0.06, 0.2), "wing.span": (0.6, 1.2)}
CONSTRAINTS = [
    ("max_real_eigenvalue", None, -0.01),
    ("G_V", 0.3, None),
    ("wing.tip_chord_reynolds", 2e4, None),
    ("wing.area", None, 0.12),
]
OBJECTIVE = ("max", "horizontal_speed")


@pytest.fixture(scope="module")
def model(presets):
    return gc.build_model(presets["utp-rectangular"])


@pytest.fixture(scope="module")
def result(model):
    return gc.optimize_design(model, design=DESIGN, mission=MISSION, objective=OBJECTIVE, constraints=CONSTRAINTS)


def _grid_value(model, chord, span):
    """Mission mean horizontal speed of one design by ordinary trims, None if a constraint fails."""
    p = model.p.copy()
    p[model.param_index("wing.root_chord")] = chord
    p[model.param_index("wing.span")] = span
    speeds = []
    for pt in MISSION:
        try:
            trim = gc.solve_steady_glide(
                model, flight_path_angle=pt["flight_path_angle"], net_buoyancy=pt["net_buoyancy"], p=p
            )
        except GliderError:
            return None
        eig = gc.linearize(model, trim, "reduced", p=p).eigenvalues()
        margins = gc.stability_margins(model, trim, p=p)
        tip_re = trim.speed * chord * model.value("wing.taper", p) / model.value("kinematic_viscosity", p)
        if eig.real.max() > -0.01 or margins.G_V < 0.3 or tip_re < 2e4 or chord * span > 0.12 + 1e-12:
            return None
        speeds.append(trim.horizontal_speed)
    return float(np.mean(speeds))


def test_the_exact_hessian_takes_over_when_the_limited_memory_one_stops_early(model, result, monkeypatch):
    """IPOPT starts with L-BFGS (no Hessian to build); when it stops short of full tolerance the
    exact Hessian resumes from its iterate: the same optimum, to IPOPT's tolerance."""
    from glider_casadi.design import nlp, optimum

    monkeypatch.setattr(nlp, "LIMITED_MEMORY_ITERATIONS", 2)
    problem = optimum.design_problem(model, DESIGN, optimum.parse_mission(model, MISSION), OBJECTIVE, CONSTRAINTS)
    problem._solvers.clear()  # (rebuilt with the two-iteration budget)
    resumed = gc.optimize_design(model, design=DESIGN, mission=MISSION, objective=OBJECTIVE, constraints=CONSTRAINTS)
    built = {key[2] for key in problem._solvers if isinstance(key, tuple)}
    assert built == {"limited-memory", "exact"} and resumed.status == "Solve_Succeeded"
    assert resumed.iterations > 2
    for name in DESIGN:
        assert resumed.design[name] == pytest.approx(result.design[name], rel=1e-7, abs=1e-9)
    assert resumed.objective_value == pytest.approx(result.objective_value, rel=1e-9)
    problem._solvers.clear()  # (the module's other tests get the default budget back)


@pytest.mark.slow  # the mission NLP (the module's optimum) and a 2-D grid of trims
def test_optimum_beats_a_dense_grid_of_full_trims(model, result):
    values = [
        _grid_value(model, c, s) for c, s in itertools.product(np.linspace(0.06, 0.2, 8), np.linspace(0.6, 1.2, 8))
    ]
    feasible = [v for v in values if v is not None]
    assert len(feasible) > 5
    assert result.objective_value >= max(feasible) - 1e-9
    assert result.objective_value >= result.baseline_value


@pytest.mark.slow  # the module's optimum (about 5 s)
def test_every_constraint_holds_by_independent_linearisation_and_trim(model, result):
    p = result.p
    assert result.status == "Solve_Succeeded"
    for pt, trim in zip(MISSION, result.trims, strict=True):
        # the ordinary forward trim with the optimum's controls reproduces the mission point
        again = gc.solve_steady_glide(
            model, **{k: trim.control(k) for k in model.input_names if k != "roll_mass_angle" and k != "rudder"}, p=p
        )
        assert again.flight_path_angle == pytest.approx(pt["flight_path_angle"], abs=1e-8)
        np.testing.assert_allclose(again.x, trim.x, atol=1e-8)
        eig = gc.linearize(model, again, "reduced", p=p).eigenvalues()
        assert eig.real.max() <= -0.01 + 1e-7
        assert gc.stability_margins(model, again, p=p).G_V >= 0.3 - 1e-7
        taper = model.value("wing.taper", p)
        assert (
            again.speed * result.design["wing.root_chord"] * taper / model.value("kinematic_viscosity", p) >= 2e4 - 1e-3
        )
        lo, hi = model.input_limits(p)["movable_mass_x"]
        assert lo <= again.control("movable_mass_x") <= hi
    assert result.design["wing.root_chord"] * result.design["wing.span"] <= 0.12 + 1e-9
    assert "wing.area[0]" in result.active or "wing.tip_chord_reynolds[0]" in result.active
    json_text = result.to_json()
    assert '"sensitivities"' in json_text and "NaN" not in json_text


@pytest.mark.slow  # re-optimisations
@pytest.mark.parametrize("name, step", [("hull.drag_factor", 1e-3), ("wing.profile_drag_factor", 1e-3)])
def test_sensitivities_equal_finite_differences_of_reoptimised_objectives(model, result, name, step):
    i = model.param_index(name)
    values = []
    for sign in (1, -1):
        p = model.p.copy()
        p[i] += sign * step
        values.append(
            gc.optimize_design(
                model, design=DESIGN, mission=MISSION, objective=OBJECTIVE, constraints=CONSTRAINTS, p=p
            ).objective_value
        )
    fd = (values[0] - values[1]) / (2 * step)
    assert abs(fd) > 1e-4
    assert result.sensitivities[name] == pytest.approx(fd, rel=1e-3)


def test_phase1_finds_a_feasible_design_from_an_infeasible_start(model):
    p = model.p.copy()
    p[model.param_index("wing.root_chord")] = 0.07  # tip Reynolds number below 2.5e4 at the start
    result = gc.optimize_design(
        model,
        design=DESIGN,
        mission=MISSION,
        objective=("min", "wing.area"),
        constraints=[("wing.tip_chord_reynolds", 2.5e4, None)],
        p=p,
    )
    assert not result.baseline_feasible and result.phase1 is not None
    assert "wing.tip_chord_reynolds[0]" in result.phase1["start_violation"]
    assert all(m["wing.tip_chord_reynolds"] >= 2.5e4 - 1e-3 for m in result.metrics)


def test_no_feasible_design_names_the_blocking_constraint(model):
    with pytest.raises(DesignInfeasibleError, match="wing.tip_chord_reynolds"):
        gc.optimize_design(
            model,
            design={"wing.root_chord": (0.06, 0.13)},
            mission=MISSION,
            objective=OBJECTIVE,
            constraints=[("wing.tip_chord_reynolds", 1e5, None)],
        )


def test_malformed_requests_are_refused(model):
    with pytest.raises(ModelError, match="mission"):
        gc.optimize_design(model, design=DESIGN, mission=[], objective=OBJECTIVE)
    with pytest.raises(ModelError, match="not a smooth"):
        gc.optimize_design(model, design=DESIGN, mission=MISSION, objective=("max", "slowest_mode_damping_ratio"))
    with pytest.raises(ModelError, match="upper bound only"):
        gc.optimize_design(
            model,
            design=DESIGN,
            mission=MISSION,
            objective=OBJECTIVE,
            constraints=[("max_real_eigenvalue", -1.0, None)],
        )
    with pytest.raises(ModelError, match="outside its design bounds"):
        gc.optimize_design(model, design={"wing.root_chord": (0.2, 0.3)}, mission=MISSION, objective=OBJECTIVE)


def test_a_spiral_constraint_and_a_pareto_front_are_monotone(model):
    mission = [
        MISSION[0],
        {
            "kind": "spiral",
            "flight_path_angle": math.radians(-25),
            "net_buoyancy": 0.1,
            "roll_mass_angle": math.radians(30),
        },
    ]
    design = {"wing.root_chord": (0.08, 0.2), "vertical_tail.span": (0.1, 0.3)}
    front = gc.pareto(
        model,
        design=design,
        mission=mission,
        n=5,
        objectives=(("max", "horizontal_speed"), ("min", "turn_radius_magnitude")),
    )
    assert (front.status == "Solve_Succeeded").all()
    a, b = front.objective_a.values, front.objective_b.values
    assert np.all(np.diff(b) < 0)  # tighter turns along the front ...
    assert np.all(np.diff(a) <= 1e-9)  # ... cost speed
    # a constrained optimum lies on the front: turn radius <= the middle level
    level = float(b[2])
    result = gc.optimize_design(
        model,
        design=design,
        mission=mission,
        objective=("max", "horizontal_speed"),
        constraints=[("turn_radius_magnitude", None, level, 1)],
    )
    assert result.objective_value == pytest.approx(a[2], rel=1e-6)
    assert result.metrics[1]["turn_radius_magnitude"] <= level + 1e-6


@pytest.mark.slow  # the command line builds and solves the NLP again (about 10 s)
def test_cli_round_trip_with_a_mission_file(model, result, tmp_path, capsys):
    import json

    from glider_casadi.cli import main

    mission = tmp_path / "mission.toml"
    mission.write_text(
        '[[point]]\nkind = "glide"\nflight_path_angle_deg = -25\nnet_buoyancy = 0.1\n\n'
        '[[point]]\nkind = "glide"\nflight_path_angle_deg = 25\nnet_buoyancy = -0.1\n'
    )
    argv = [
        "optimize-wing",
        "--vehicle",
        "utp-rectangular",
        "--mission",
        str(mission),
        "--objective",
        "max:horizontal_speed",
        "--design",
        "wing.root_chord=0.06:0.2",
        "wing.span=0.6:1.2",
        "--constraint",
        "max_real_eigenvalue<=-0.01",
        "--constraint",
        "G_V>=0.3",
        "--constraint",
        "wing.tip_chord_reynolds>=2e4",
        "--constraint",
        "wing.area<=0.12",
        "--json",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["objective_value"] == pytest.approx(result.objective_value, rel=1e-8)
    assert out["design"] == pytest.approx(result.design, rel=1e-6)
    assert main(argv[:-1] + ["--constraint", "G_V=0.3"]) == 2
    assert "METRIC<=VALUE" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.xdist_group("design-quick")
def test_wing_design_study_quick(design_quick):
    """``glider-casadi design-study --quick`` (run once per session, conftest.design_quick; about a
    minute and 3 GB, in its own process)."""
    out, results = design_quick
    report = (out / "report.md").read_text()
    opt = results["optimum"]
    assert f"{opt['objective_value']:.6g}" in report
    assert opt["objective_value"] > opt["baseline_value"]
    assert opt["metrics"][-1]["turn_radius_magnitude"] <= 25 + 1e-6
    # (the quick run constrains the modes at the glides only; the full study at every point)
    assert results["setup"]["stability_at"] == "the glides (quick run)"
    assert all(m["max_real_eigenvalue"] <= -0.01 for m in opt["metrics"][:-1])
    front = results["front"]
    ok = [k for k, s in enumerate(front["status"]) if s == "Solve_Succeeded"]
    assert len(ok) >= 3
    radii = [front["turn_radius_m"][k] for k in ok]
    assert radii == sorted(radii, reverse=True)
    assert (out / "wing_design_front.png").stat().st_size > 1000
