"""500 seeded trim requests against stored verdicts and roots (tests/data/trim_reference.json).

The requests were drawn once (numpy default_rng(1000) for slocum-like, (1001) for utp-tapered):
70 inverse glides (|gamma| 8-60 deg, a quarter climbing, speed 0.1-0.8 m/s), 40 forward glides
(net buoyancy over the ballast range, the sliding mass set in 60 %), 20 general glides (pitch or
angle with net buoyancy, or angle and speed without moment balance), 60 inverse spirals (gamma
-12 to -45 deg, radius 5-120 m or a yaw rate, both directions, net buoyancy held in 20 %), 45
forward spirals and 15 general spirals (a turn input or a bank angle). The stored results are
those of the code before and after the trim path was restructured (identical, bit for bit), so
any change of a verdict or a root beyond 1e-10 is a change of the solvers, to be explained.
The suite checks every STRIDE-th request (default 4: 125 of them, about 12 s of CPU);
``GLIDER_CASADI_REFERENCE_STRIDE=1`` checks all 500 (about 50 s).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import GliderError

REFERENCE = json.loads((Path(__file__).parent / "data" / "trim_reference.json").read_text())["requests"]
ROOT_TOL = 1e-10
STRIDE = int(os.environ.get("GLIDER_CASADI_REFERENCE_STRIDE", "4"))


@pytest.fixture(scope="module")
def interpreted_models():
    return {}


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", ["slocum-like", "utp-tapered"])
@pytest.mark.parametrize("kind", ["glide", "spiral"])
def test_seeded_trims_keep_their_verdicts_and_roots(vehicle, kind, interpreted_models):
    if vehicle not in interpreted_models:
        interpreted_models[vehicle] = gc.build_model(gc.load_vehicle(vehicle), compiled=False)
    model = interpreted_models[vehicle]
    solve = gc.solve_steady_glide if kind == "glide" else gc.solve_steady_spiral
    cases = [r for r in REFERENCE[::STRIDE] if r["vehicle"] == vehicle and r["kind"] == kind]
    assert len(cases) >= 100 // STRIDE
    changed = []
    for case in cases:
        try:
            trim = solve(model, **case["arguments"])
        except GliderError as exc:
            if type(exc).__name__ != case["verdict"]:
                changed.append((case["arguments"], case["verdict"], type(exc).__name__, str(exc)))
            continue
        w = np.concatenate([[trim.speed, trim.alpha, trim.beta, trim.phi, trim.theta, trim.yaw_rate], trim.u])
        if case["verdict"] != "ok":
            changed.append((case["arguments"], case["verdict"], "solved", w.tolist()))
        elif not np.allclose(w, case["w"], rtol=ROOT_TOL, atol=ROOT_TOL):
            changed.append((case["arguments"], "root", float(np.max(np.abs(w - case["w"])))))
    assert changed == []
