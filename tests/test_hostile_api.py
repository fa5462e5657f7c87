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


# The public classes' constructors and methods: each entry (a label, a callable, its valid
# arguments by name) is driven with every hostile value in each argument in turn. Result
# dataclasses that only the package builds (TrimPoint, LinearModel, RobustDesignResult, ...) are
# covered through their methods; their ``to_json`` take no arguments.
def _methods(valid):
    model, trim, lin = valid["model"], valid["trim"], valid["linear_model"]
    result = gc.simulate(model, trim, 1.0, u=trim.u)
    symbols = model.symbols()
    return [
        ("PointList", gc.PointList, {"columns": {"flight_path_angle": [-0.4, -0.3]}}),
        ("TrimPoint.track", trim.track, {"t": [0.0, 1.0]}),
        ("TrimPoint.control", trim.control, {"name": trim.input_names[0]}),
        ("LinearModel.state_index", lin.state_index, {"name": lin.state_names[0]}),
        ("LinearModel.to_statespace", lin.to_statespace, {"outputs": None}),
        ("SimulationResult.state", result.state, {"name": "theta"}),
        ("SimulationResult.wrapped", result.wrapped, {"name": "psi"}),
        ("SimulationResult.input", result.input, {"name": result.input_names[0]}),
        ("GliderModel.symbols", model.symbols, {"kind": "SX", "parameters": "dynamic", "p": None}),
        ("ModelSymbols.function", symbols.function, {"name": "probe", "outputs": ("f",)}),
        ("Vehicle.source", model.vehicle.source, {"key": "mass.hull"}),
    ]


def _ocean_methods(valid, folder):
    model = valid["model"]
    profile = gc.OceanProfile.from_table([0.0, 100.0, 500.0], [1024.0, 1026.0, 1027.5])
    table = folder / "profile.csv"
    table.write_text("depth,density,temperature\n0,1024,15\n100,1026,10\n500,1027.5,5\n")
    depths, densities = [0.0, 100.0], [1025.0, 1026.0]
    return [
        ("OceanProfile.from_table", gc.OceanProfile.from_table, {"depth": depths, "density": densities}),
        (
            "OceanProfile.from_table(options)",
            gc.OceanProfile.from_table,
            dict(
                depth=depths,
                density=densities,
                temperature=[12.0, 8.0],
                salinity=[35.0, 35.0],
                pressure=[0.0, 1.0e6],
                gravity=9.81,
                source="probe",
            ),
        ),
        ("OceanProfile.uniform", gc.OceanProfile.uniform, {"density": 1025.0, "temperature": 10.0, "max_depth": 1e3}),
        (
            "OceanProfile.pycnocline",
            gc.OceanProfile.pycnocline,
            dict(
                density_top=1024.0,
                density_bottom=1027.0,
                depth=50.0,
                thickness=10.0,
                temperature_top=15.0,
                temperature_bottom=5.0,
                gravity=9.81,
            ),
        ),
        (
            "OceanProfile.from_teos10",
            gc.OceanProfile.from_teos10,
            dict(
                depth=depths, practical_salinity=[35.0, 35.0], temperature=[12.0, 8.0], latitude=45.0, longitude=-30.0
            ),
        ),
        ("OceanProfile.from_file", gc.OceanProfile.from_file, {"path": table}),
        ("OceanProfile.at", profile.at, {"depth": 50.0}),
        ("OceanProfile.parameters", profile.parameters, {"model": model, "depth": 50.0, "p": model.p}),
    ]


def _campaign(entries) -> list[str]:
    failures = []
    for label, method, arguments in entries:
        method(**arguments)  # the valid call works (else the table is wrong)
        for name in arguments:
            for value in HOSTILE:
                try:
                    method(**{**arguments, name: value})
                except GliderError as exc:
                    assert str(exc), (label, name, value)
                except Exception as exc:  # noqa: BLE001 (every failure is listed)
                    failures.append(f"{label}({name}={value!r:.30}): {type(exc).__name__}: {str(exc):.80}")
    return failures


def test_hostile_class_arguments_raise_glider_errors(valid, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    failures = _campaign(_methods(valid))
    assert not failures, f"{len(failures)} calls raised no GliderError:\n" + "\n".join(failures)


def test_hostile_ocean_profile_arguments_raise_glider_errors(valid, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    failures = _campaign(_ocean_methods(valid, tmp_path))
    assert not failures, f"{len(failures)} calls raised no GliderError:\n" + "\n".join(failures)
