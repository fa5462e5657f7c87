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


def _problem(model, design, mission, metrics):
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("glider", MissionComponent(model=model, design=design, mission=mission, metrics=metrics))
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


def test_example_reproduces_the_optimum_of_optimize_design():
    spec = importlib.util.spec_from_file_location("openmdao_wing", EXAMPLE)
    assert spec is not None and spec.loader is not None
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    result = example.main()
    found, reference = result["openmdao"], result["optimize_design"]
    for name in example.DESIGN:
        assert found[name] == pytest.approx(reference[name], rel=1e-6, abs=1e-7)
    assert found["objective"] == pytest.approx(reference["objective"], rel=1e-8)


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
