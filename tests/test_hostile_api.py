"""The error contract of the public API (issue 26, item 2): every public function of
``glider_casadi.__all__``, driven with hostile values (wrong types, NaN, inf, negative, empty,
huge) in each argument, returns or raises a GliderError subclass with a message; never an
AttributeError, TypeError or ValueError from inside."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import GliderError

HOSTILE = [None, "x", "", math.nan, math.inf, -1, 0, -1e308, 1e308, [], {}, [math.nan], np.array([]), object(), True]
# long computations (optimisers, sweeps, code generation) are driven through their required
# arguments only; their keyword options have tests of their own
EXPENSIVE = {"calibrate", "optimize_design", "optimize_glide_design", "pareto", "sweep", "optimal_manoeuvre"}
EXPENSIVE_KEYWORDS = EXPENSIVE | {"export_c", "to_do_mpc", "to_acados_model", "glide_envelope"}
KEYWORD_ONLY = {
    "glide_branches": {"flight_path_angle": -0.4, "speed": 0.3},
    "steady_glides": {"pitch": [-0.35, -0.44]},
    # (n: 8 base points, not the default 256, for the calls whose hostile value is another option)
    "global_sensitivity": {
        "n": 8,
        "operating_point": {"kind": "glide", "speed": 0.3},
        "metrics": ["sink_rate"],
        "progress": False,
    },
}


@pytest.fixture(scope="module")
def valid(models, tmp_path_factory):
    model = models["slocum-like"]
    trim = gc.solve_steady_glide(model, flight_path_angle=-0.4, speed=0.3)
    lin = gc.linearize(model, trim, "longitudinal")
    folder = tmp_path_factory.mktemp("hostile")
    record = folder / "record.csv"  # a valid flight record: 20 samples of a dive at 0.1 m/s
    rows = [f"{t:.1f},{0.01 * t:.4f},-25.0,-200.0,1025.0" for t in np.arange(0.0, 200.0, 10.0)]
    record.write_text("time_s,pressure_dbar,pitch_deg,buoyancy_drive_cc,density_kg_m3\n" + "\n".join(rows) + "\n")
    return {
        "model": model,
        "vehicle_or_model": model,
        "vehicle": model.vehicle,
        "trim": trim,
        "start": trim,
        "end": trim,
        "linear_model": lin,
        "design": gc.design_lqr(lin, np.eye(4), np.eye(len(lin.input_names))),
        "Q": np.eye(4),
        "R": np.eye(len(lin.input_names)),
        "x0": trim.x,
        "t_final": 10.0,
        "base_u": trim.u,
        "changes": [],
        "path": folder / "v.toml",
        "directory": folder / "c",
        "name_or_path": "slocum-like",
        "buoyancy_drive": 100.0,
        "time": np.arange(10.0),
        "pressure": np.linspace(0.0, 1e5, 10),
        "grid": {"flight_path_angle": [-0.4]},
        "name": "hostile_probe_metric",
        "unit": "-",
        "description": "probe",
        "data": None,
        "source": record,
        "bounds": {"flight_path_angle": (-0.5, -0.3)},
        "n": 8,
    }


def _functions():
    for name in gc.__all__:
        function = getattr(gc, name)
        if callable(function) and not isinstance(function, type) and name not in ("metric_names", "preset_names"):
            yield name, function


def _required(function) -> list[str]:
    return [
        p.name
        for p in inspect.signature(function).parameters.values()
        if p.default is p.empty and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
    ]


def _call(function, args, kwargs):
    try:
        function(*args, **kwargs)
    except GliderError as exc:
        assert str(exc)
    except TypeError as exc:  # a call without a required keyword-only argument: the caller's slip, not input
        if "required keyword-only argument" not in str(exc):
            raise


@pytest.mark.parametrize(("name", "function"), list(_functions()), ids=[n for n, _ in _functions()])
def test_hostile_required_arguments_raise_glider_errors(valid, name, function, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # (files a call may write land here)
    required = _required(function)
    for i in range(len(required)):
        for value in HOSTILE:
            args = [valid[n] for n in required]
            args[i] = value
            _call(function, args, KEYWORD_ONLY.get(name, {}))


@pytest.mark.slow  # every keyword option of the cheap functions, 15 hostile values each
@pytest.mark.parametrize(
    ("name", "function"),
    [(n, f) for n, f in _functions() if n not in EXPENSIVE_KEYWORDS],
    ids=[n for n, _ in _functions() if n not in EXPENSIVE_KEYWORDS],
)
def test_hostile_keyword_arguments_raise_glider_errors(valid, name, function, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    required = _required(function)
    options = [p.name for p in inspect.signature(function).parameters.values() if p.default is not p.empty]
    for option in options:
        for value in HOSTILE:
            _call(function, [valid[n] for n in required], {**KEYWORD_ONLY.get(name, {}), option: value})
