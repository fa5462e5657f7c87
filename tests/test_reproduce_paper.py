"""Smoke test of the seed-paper study (quick mode) and unit tests of its claim computations."""

from __future__ import annotations

import json
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from studies import paper_claims as claims  # noqa: E402
from studies import paper_errors as errors  # noqa: E402
from studies.paper_decisive import CLAIMS  # noqa: E402

CLAIM_IDS = {
    "surge_velocity_tapered_pct",
    "heave_velocity_tapered_pct",
    "pitch_angle_tapered_pct",
    "pitch_moment_rectangular_higher",
    "spiral_radius_rectangular_smaller",
    "range_tapered_pct",
    "sink_rate_tapered_pct",
    "k_RW",
    "k_TW",
}


# The quick study takes about a minute: its readers are slow tests, kept on one xdist worker
# (``--dist loadgroup``).
@pytest.fixture(scope="module")
def quick_run(paper_quick):
    """(folder, results) of the quick study, run once per session through the command line
    (``glider-casadi reproduce-paper --quick``, conftest.paper_quick); results as in results.json."""
    return paper_quick


@pytest.mark.slow
@pytest.mark.xdist_group("paper-quick")
def test_quick_study_writes_report_json_and_figures(quick_run):
    out, results = quick_run
    report = (out / "report.md").read_text()
    data = json.loads((out / "results.json").read_text())
    assert {row["id"] for row in data["claims"]} == CLAIM_IDS
    for row in data["claims"]:
        assert row["verdict"] in ("holds", "does not hold", "not comparable")
        assert row["claim"] in report
    assert len(data["figures"]) >= 12
    for name in data["figures"]:
        assert (out / name).stat().st_size > 5000, name
    for fig in ("fig09", "fig16", "fig17", "fig18", "fig19", "glide_polar"):
        assert any(name.startswith(fig) for name in data["figures"]), fig
    assert data["paper_errors"] and data["sensitivity"]
    assert "## Sensitivity" in report and "## Errors in the paper" in report


@pytest.mark.slow
@pytest.mark.xdist_group("paper-quick")
def test_quick_study_numbers_are_trims_not_typed_values(quick_run):
    _, results = quick_run
    for group in ("own_operating_point", "same_controls", "spiral_same_controls"):
        for trim in results["trims"][group].values():
            assert trim["residual_norm"] <= 1e-9
    # the spiral radius from the simulated track agrees with the trim's V_h/|Omega|
    for check in results["spiral_check"].values():
        assert check["radius_from_simulated_track_m"] == pytest.approx(check["turn_radius_m"], rel=1e-6)


@pytest.mark.slow
@pytest.mark.xdist_group("paper-quick")
def test_cli_reproduce_paper_quick(quick_run):
    """The command line ran the study (exit status 0, checked by the shared run) in quick mode."""
    out, results = quick_run
    assert (out / "report.md").stat().st_size > 1000
    assert json.loads((out / "results.json").read_text())["quick"] is True
    assert results["quick"] is True


def test_percent_difference_known_values():
    assert claims.percent_difference(1.17, 1.0) == pytest.approx(17.0, rel=1e-12)
    assert claims.percent_difference(0.85, 1.0) == pytest.approx(-15.0, rel=1e-12)
    with pytest.raises(ValueError):
        claims.percent_difference(1.0, 0.0)


def test_circle_radius_from_track_recovers_known_circle():
    t = np.linspace(0.0, 1.5 * math.pi, 50)
    north, east = 3.0 + 7.5 * np.cos(t), -2.0 + 7.5 * np.sin(t)
    assert claims.circle_radius_from_track(north, east) == pytest.approx(7.5, rel=1e-10)


@pytest.mark.parametrize(
    ("paper", "ours", "verdict"),
    [
        (17.0, 16.0, "holds"),
        (17.0, 4.0, "does not hold"),
        (17.0, -3.0, "does not hold"),
        (15.0, 0.1, "does not hold"),
        (-10.0, -12.0, "holds"),
    ],
)
def test_percentage_verdict(paper, ours, verdict):
    assert claims.percentage_verdict(paper, ours)[0] == verdict


def test_paper_rotation_matrix_is_not_orthogonal_but_ours_is():
    from glider_casadi.frames import rot_zyx

    angles = (0.2, -0.3, 0.7)
    bad = errors.paper_rotation_matrix(*angles)
    good = np.array(rot_zyx(*angles))
    assert np.linalg.norm(bad.T @ bad - np.eye(3)) > 0.1
    assert np.allclose(good.T @ good, np.eye(3), atol=1e-14)


@pytest.mark.slow
def test_wing_planform_study_quick(tmp_path, model_of):
    from studies import wing_planform

    results = wing_planform.main(tmp_path, quick=True)
    assert (tmp_path / "wing_planform.png").stat().st_size > 5000
    assert "Optimum at fixed area" in (tmp_path / "wing_planform.md").read_text()
    fixed_area = results["cases"]["fixed span and area"]
    np.testing.assert_allclose(fixed_area["area_m2"], results["fixed_area_m2"], rtol=1e-12)
    # the swept (warm-started) trims equal cold solves of the same wings
    import math

    import glider_casadi as gc

    model = model_of("utp-tapered")
    for case in results["cases"].values():
        for k in (0, -1):
            p = model.p.copy()
            p[model.param_index("wing.taper")] = case["taper"][k]
            p[model.param_index("wing.root_chord")] = case["root_chord_m"][k]
            cold = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3, p=p)
            assert case["net_buoyancy_for_0.3_m_s_kg"][k] == pytest.approx(cold.control("net_buoyancy"), rel=1e-9)
    # the optimum at fixed area is no worse than any swept fixed-area taper
    assert results["optimum_fixed_area"]["net_buoyancy_kg"] <= min(fixed_area["net_buoyancy_for_0.3_m_s_kg"]) + 1e-9


@pytest.mark.slow
@pytest.mark.xdist_group("paper-quick")
def test_quick_study_gives_both_comparisons_and_three_way_verdicts(quick_run):
    out, results = quick_run
    decisive = results["decisive"]
    assert set(decisive["verdicts"]) == {"paper", "fair"}
    for verdicts in decisive["verdicts"].values():
        assert set(verdicts) == set(CLAIMS)
        for row in verdicts.values():
            assert row["verdict"] in ("holds", "does not hold", "unresolved")
            assert (row["verdict"] == "unresolved") == bool(row["flips_with"])
    wings = decisive["results"]["fair"]["baseline (thin-airfoil)"]["wing"]
    assert wings["tapered"]["area_m2"] == pytest.approx(wings["rectangular"]["area_m2"], rel=1e-12)
    paper_wings = decisive["results"]["paper"]["baseline (thin-airfoil)"]["wing"]
    assert paper_wings["tapered"]["area_m2"] == pytest.approx(0.75 * paper_wings["rectangular"]["area_m2"], rel=1e-9)
    assert "NeuralFoil polar sections" in decisive["results"]["paper"]
    assert (out / "section_polar_naca0016.png").stat().st_size > 10_000
    report = (out / "report.md").read_text()
    assert "two comparisons, three-way verdicts" in report and "unresolved" in report


@pytest.mark.slow
def test_pair_evaluator_solves_each_glider_once_and_matches_direct_metrics():
    """The decisive comparisons' evaluator reuses the rectangular glider of a band member across
    the paper and fair comparisons (one vehicle in both) and its values are those of a direct
    evaluation of the pair."""
    from glider_casadi.vehicles import load_vehicle
    from studies import paper_decisive as decisive

    vehicles = {k: load_vehicle(name) for k, name in claims.GLIDERS.items()}
    evaluator = decisive.PairEvaluator()
    paper = evaluator.pair(decisive.comparison_vehicles(vehicles, "paper"))
    rectangular = evaluator.glider(vehicles["rectangular"])
    fair = evaluator.pair(decisive.comparison_vehicles(vehicles, "fair"))
    assert evaluator.glider(vehicles["rectangular"]) is rectangular  # solved once, reused by the fair pair
    radius = "spiral_radius_constant_gamma_rectangular_m"
    assert fair["values"][radius] == paper["values"][radius]
    models = {k: claims.study_model(v) for k, v in vehicles.items()}
    direct = claims.pair_metrics(models, {k: m.p for k, m in models.items()}).claim_values()
    for key, value in direct.items():
        assert paper["values"][key] == pytest.approx(value, rel=1e-12, abs=1e-12), key


def test_glide_chain_reports_failures_and_warm_starts(model_of):
    """The study's sliding-mass sweeps: a failed point gives the solver's reason, a solved point
    the verified trim; the chain's trims equal cold solves to the solver tolerance."""
    from glider_casadi.trim import TrimPoint, solve_steady_glide
    from studies.paper_sweeps import glide_chain

    model = model_of("utp-rectangular")
    m0 = 0.09
    settings = [{"net_buoyancy": m0, "movable_mass_x": x, "elevator": 0.0} for x in (-0.08, 0.03, 0.05)]
    runs = glide_chain(model, settings)
    assert isinstance(runs[0], str) and runs[0].startswith("TrimInfeasibleError: ")
    for run, controls in zip(runs[1:], settings[1:], strict=True):
        assert isinstance(run, TrimPoint)
        cold = solve_steady_glide(model, **controls)
        np.testing.assert_allclose(run.x, cold.x, rtol=1e-9, atol=1e-12)
