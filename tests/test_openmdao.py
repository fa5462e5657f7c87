"""OpenMDAO component (issue 23 item 3): exact partials of mission trims and metrics pass
``check_partials`` (central finite differences of the component's own re-solved trims) to 1e-6,
and the example's SLSQP run reproduces ``optimize_design``'s optimum."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

om = pytest.importorskip("openmdao.api")

import glider_casadi as gc  # noqa: E402
from glider_casadi.errors import ModelError  # noqa: E402
from glider_casadi.interfaces.openmdao import MissionComponent, om_name  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "openmdao_wing.py"
MISSION = [
    {"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1},
    {"kind": "glide", "flight_path_angle": math.radians(25), "net_buoyancy": -0.1},
    {
        "kind": "spiral",
        "flight_path_angle": math.radians(-25),
        "net_buoyancy": 0.1,
        "roll_mass_angle": math.radians(30),
    },
]
METRICS = ("horizontal_speed", "turn_radius_magnitude", "wing.tip_chord_reynolds", "G_H", "G_V", "lift_to_drag")


def _problem(model, design, mission, metrics, sigma=None):
    prob = om.Problem(reports=False)
    comp = MissionComponent(model=model, design=design, mission=mission, metrics=metrics, stability_sigma=sigma)
    prob.model.add_subsystem("glider", comp)
    prob.setup(force_alloc_complex=False)
    prob.run_model()
    return prob


def test_partials_agree_with_central_differences(model_of):
    model = model_of("utp-rectangular")
    design = ["wing.root_chord", "wing.span", "wing.x"]
    prob = _problem(model, design, MISSION, METRICS)
    data = prob.check_partials(method="fd", form="central", step=1e-6, out_stream=None)
    checked, worst = 0, 0.0
    for (of, _), entry in data["glider"].items():
        exact, fd = np.atleast_1d(entry["J_fwd"]).ravel(), np.atleast_1d(entry["J_fd"]).ravel()
        # relative 1e-6, above the differences' rounding floor (eps |y| / step ~ 1e-10 |y|): a
        # partial that is exactly zero (lift/drag at a fixed flight-path angle) differs by ~1e-9
        noise = 1e-8 * max(1.0, float(np.max(np.abs(prob.get_val(f"glider.{of}")))))
        assert np.all(np.abs(exact - fd) <= 1e-6 * np.abs(fd) + noise), (of, exact, fd)
        if np.all(np.abs(fd) > 1e3 * noise):
            worst = max(worst, float(np.max(np.abs(exact - fd) / np.abs(fd))))
        checked += 1
    # trims; speed, tip Re and L/D at 3 points; turn radius at the spiral; G_H, G_V at 2 glides
    assert checked == len(design) * (len(MISSION) + 3 * 3 + 1 + 2 * 2)
    assert worst <= 1e-6
    # the trims the component outputs are the ordinary trims at that design
    spiral = prob.get_val("glider.trim_2")
    assert spiral[5] != 0 and prob.get_val("glider.turn_radius_magnitude_2")[0] > 0


def test_stability_partials_agree_with_extrapolated_differences(model_of):
    """The Routh conditions of the spiral's 8x8 model amplify the trims' rounding (their central
    differences at step 1e-6 are noise at the 1e-6 level), so they are checked against Richardson-
    extrapolated central differences at steps 2e-4 and 1e-4 (truncation error O(h^4))."""
    model = model_of("utp-rectangular")
    prob = _problem(model, ["wing.root_chord", "wing.x"], MISSION, ("speed",), sigma=0.01)
    exact = {}
    data = prob.check_partials(method="fd", form="central", step=1e-6, out_stream=None)
    for (of, wrt), entry in data["glider"].items():
        if of.startswith("stability_"):
            exact[of, wrt] = np.ravel(entry["J_fwd"])
    assert len(exact) == 2 * len(MISSION)
    for wrt in ("wing:root_chord", "wing:x"):
        x0 = float(prob.get_val(f"glider.{wrt}")[0])

        def values(x, wrt=wrt):
            prob.set_val(f"glider.{wrt}", x)
            prob.run_model()
            return {k: prob.get_val(f"glider.{k}").copy() for k in (f"stability_{j}" for j in range(len(MISSION)))}

        def central(h, x0=x0, values=values):
            up, down = values(x0 + h), values(x0 - h)
            return {k: (up[k] - down[k]) / (2 * h) for k in up}

        coarse, fine = central(2e-4), central(1e-4)
        values(x0)
        for k in coarse:
            reference = (4 * fine[k] - coarse[k]) / 3
            # rtol 1e-6, above the differences' noise (about 1e-9 of the block's largest entry)
            floor = 1e-7 * np.max(np.abs(reference))
            np.testing.assert_allclose(exact[k, wrt], reference, rtol=1e-6, atol=floor, err_msg=f"{k} / {wrt}")


def _example():
    spec = importlib.util.spec_from_file_location("openmdao_wing", EXAMPLE)
    assert spec is not None and spec.loader is not None
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example


@pytest.mark.parametrize("problem", ["TWO_GLIDES", pytest.param("README", marks=pytest.mark.slow)])  # README: ~8 s
def test_example_reproduces_the_optimum_of_optimize_design(model_of, problem):
    """SLSQP on the component's exact partials lands on optimize_design's optimum (IPOPT on the
    one-NLP formulation): the two-glide problem, and the README mission with its spiral,
    stability (Routh outputs), turn-radius, Reynolds and G_V constraints."""
    example = _example()
    result = example.compare(model_of("utp-rectangular"), problem)
    found, reference = result["openmdao"], result["optimize_design"]
    for name in example.PROBLEMS[problem]["design"]:
        assert found[name] == pytest.approx(reference[name], rel=1e-6, abs=1e-7)
    assert found["objective"] == pytest.approx(reference["objective"], rel=1e-8)


def test_stability_outputs_are_positive_iff_the_modes_decay_faster_than_sigma(model_of):
    model = model_of("utp-rectangular")
    trim = gc.solve_steady_glide(model, **{k: v for k, v in MISSION[0].items() if k != "kind"})
    slowest = float(np.max(np.linalg.eigvals(gc.linearize(model, trim, "reduced", inputs=()).A).real))
    for sigma, stable in ((-slowest - 1e-3, True), (-slowest + 1e-3, False)):
        prob = om.Problem(reports=False)
        prob.model.add_subsystem(
            "glider",
            MissionComponent(
                model=model, design=["wing.x"], mission=MISSION[:1], metrics=("speed",), stability_sigma=sigma
            ),
        )
        prob.setup()
        prob.run_model()
        assert bool(np.all(prob.get_val("glider.stability_0") > 0)) == stable


def test_requests_the_component_cannot_serve_are_refused(model_of):
    model = model_of("utp-rectangular")
    free_more = [{**MISSION[0], "free": ["elevator"]}] if "elevator" in model.input_names else None
    with pytest.raises(ModelError, match="not smooth"):
        _problem(model, ["wing.x"], MISSION[:1], ("max_real_eigenvalue",))
    with pytest.raises(ModelError, match="defined at no point"):
        _problem(model, ["wing.x"], MISSION[:1], ("turn_radius",))
    if free_more is not None:
        with pytest.raises(ModelError, match="square trims"):
            _problem(model, ["wing.x"], free_more, ("speed",))
    assert om_name("wing.root_chord") == "wing:root_chord"
