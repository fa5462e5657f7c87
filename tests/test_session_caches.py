"""The session models' memory is bounded: tests/conftest.py drops the design optimiser's built
problems (``model.cache[name]`` for ``name`` in ``PROBLEM_CACHES``) at the end of every test
module. This checks that the optimiser keeps them there, so that the release cannot silently stop
working when a cache is renamed."""

from __future__ import annotations

import math

from conftest import PROBLEM_CACHES

from glider_casadi.design import optimum
from glider_casadi.design.mission import parse_mission


def test_built_design_problems_are_kept_where_conftest_releases_them(model_of):
    model = model_of("utp-rectangular")
    points = parse_mission(model, [{"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1}])
    problem = optimum.design_problem(model, {"wing.span": (0.6, 1.2)}, points, ("max", "horizontal_speed"), [])
    held = [entry for name in PROBLEM_CACHES for entry in (model.cache.get(name) or {}).values()]
    assert any(entry is problem for entry in held), sorted(model.cache)
