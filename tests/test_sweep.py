"""Design sweeps: labelled datasets, any operating point, failures, parallel, Dask, resume, CLI."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.cli import main as cli_main
from glider_casadi.design.metrics import get_metric, register_metric
from glider_casadi.design.sweep import failure_messages
from glider_casadi.dynamics import build_model
from glider_casadi.errors import ModelError
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import RESIDUAL_TOL, solve_steady_glide
from glider_casadi.vehicles import dumps_vehicle, loads_vehicle

GAMMA = math.radians(-25.0)
GLIDE = {"kind": "glide", "flight_path_angle": GAMMA, "speed": 0.3}
GRID = {"wing.root_chord": [0.08, 0.12, 0.16], "wing.taper": [0.4, 0.7, 1.0]}
METRICS = (
    "net_buoyancy",
    "movable_mass_x",
    "alpha",
    "lift_to_drag",
    "glide_ratio",
    "max_real_eigenvalue",
    "wing.area",
    "wing.aspect_ratio",
    "min_chord_reynolds",
    "residual_norm",
)


@pytest.fixture(scope="module")
def base_sweep(model_of):
    return gc.sweep(model_of("utp-tapered"), GRID, operating_point=GLIDE, metrics=METRICS, progress=False, chunk_size=4)


def test_dataset_layout_units_and_attrs(base_sweep):
    ds = base_sweep
    assert list(ds["failure"].dims) == ["wing.root_chord", "wing.taper"]
    assert set(ds.dims) == {"wing.root_chord", "wing.taper", "failure_kind"}  # (and the message table's)
    np.testing.assert_array_equal(ds["wing.taper"].values, GRID["wing.taper"])
    assert ds["wing.root_chord"].attrs["units"] == "m" and ds["wing.taper"].attrs["units"] == "1"
    assert ds["net_buoyancy"].attrs["units"] == "kg" and ds["max_real_eigenvalue"].attrs["units"] == "s-1"
    assert all(ds[m].attrs["description"] for m in METRICS)
    assert json.loads(ds.attrs["operating_point"]) == GLIDE
    assert loads_vehicle(ds.attrs["vehicle_toml"]).name == "utp-tapered"
    assert (ds["failure"].values == 0).all() and ds.attrs["n_failed"] == 0
    assert (failure_messages(ds) == "").all() and ds["failure_message"].values.tolist() == [""]
    assert float(ds["residual_norm"].max()) <= RESIDUAL_TOL


@pytest.mark.parametrize(("chord", "taper"), [(0.08, 0.4), (0.08, 1.0), (0.16, 0.4), (0.16, 1.0)])
def test_values_equal_independent_solves_of_vehicles_from_files(base_sweep, model_of, presets, chord, taper):
    """Each grid point equals a cold trim of that vehicle written to TOML, read back and built."""
    model = model_of("utp-tapered")
    ds = base_sweep
    p = model.p.copy()
    p[model.param_index("wing.root_chord")], p[model.param_index("wing.taper")] = chord, taper
    vehicle = loads_vehicle(dumps_vehicle(with_parameters(presets["utp-tapered"], p)))
    own = build_model(vehicle)
    trim = solve_steady_glide(own, flight_path_angle=GAMMA, speed=0.3)
    point = ds.sel({"wing.root_chord": chord, "wing.taper": taper})
    assert float(point["net_buoyancy"]) == pytest.approx(trim.control("net_buoyancy"), rel=1e-8)
    assert float(point["movable_mass_x"]) == pytest.approx(trim.control("movable_mass_x"), rel=1e-7)
    assert float(point["alpha"]) == pytest.approx(trim.alpha, rel=1e-7)
    lin = gc.linearize(own, trim, "reduced", inputs=())
    assert float(point["max_real_eigenvalue"]) == pytest.approx(max(lin.eigenvalues().real), rel=1e-6)
    # hand formulas: trapezoid area and aspect ratio, tip-chord Reynolds number
    span = vehicle.wing.span
    area = span * chord * (1 + taper) / 2
    assert float(point["wing.area"]) == pytest.approx(area, rel=1e-12)
    assert float(point["wing.aspect_ratio"]) == pytest.approx(span**2 / area, rel=1e-12)
    assert float(point["min_chord_reynolds"]) == pytest.approx(
        0.3
        * min(
            chord * taper,
            vehicle.horizontal_tail.root_chord * vehicle.horizontal_tail.taper,
            vehicle.vertical_tail.root_chord * vehicle.vertical_tail.taper,
        )
        / vehicle.kinematic_viscosity,
        rel=1e-9,
    )
    # in a steady glide L/D = cot|gamma| and the glide ratio is the same number
    assert float(point["lift_to_drag"]) == pytest.approx(1 / math.tan(abs(GAMMA)), rel=1e-7)
    assert float(point["glide_ratio"]) == pytest.approx(1 / math.tan(abs(GAMMA)), rel=1e-7)


def test_operating_point_grid_and_spiral_sweep(model_of):
    model = model_of("utp-tapered")
    ds = gc.sweep(
        model,
        {"flight_path_angle": np.radians([-35, -25]), "speed": [0.25, 0.3]},
        operating_point={"kind": "glide"},
        metrics=("net_buoyancy", "sink_rate"),
        progress=False,
    )
    assert ds["flight_path_angle"].attrs["units"] == "rad" and "speed" not in ds.data_vars
    expected = -np.outer(np.sin(np.radians([-35, -25])), [0.25, 0.3])  # sink = -V sin(gamma)
    np.testing.assert_allclose(ds["sink_rate"].values, expected, rtol=1e-9)
    with pytest.raises(ModelError, match="grid coordinates"):
        gc.sweep(
            model,
            {"speed": [0.3]},
            operating_point={"kind": "glide", "flight_path_angle": GAMMA},
            metrics=("speed",),
            progress=False,
        )
    spiral = gc.sweep(
        model,
        {"roll_mass_angle": np.radians([-20, 20])},
        operating_point={"kind": "spiral", "net_buoyancy": 0.1, "movable_mass_x": 0.03},
        metrics=("turn_radius", "yaw_rate", "depth_per_turn"),
        progress=False,
    )
    radius, rate = spiral["turn_radius"].values, spiral["yaw_rate"].values
    assert np.all(np.sign(radius) == np.sign(rate))  # signed: positive turning to starboard
    assert radius[0] == pytest.approx(-radius[1], rel=1e-6)  # mirror symmetry of the vehicle
    assert np.all(spiral["depth_per_turn"].values > 0)


def test_failures_recorded_with_reasons(model_of):
    model = model_of("utp-tapered")
    ds = gc.sweep(
        model,
        {"mass.movable.x_range[1]": [0.01, 0.08], "wing.taper": [0.5, 1.5]},
        operating_point=GLIDE,
        metrics=("net_buoyancy",),
        progress=False,
    )
    failure = failure_messages(ds)
    assert failure.shape == (2, 2) and (failure != "").tolist() == (ds["failure"].values != 0).tolist()
    assert "VehicleValidationError" in failure[0, 1] and "taper" in failure[0, 1]
    assert "TrimInfeasibleError" in failure[0, 0] and "movable_mass_x" in failure[0, 0]
    assert failure[1, 0] == "" and np.isfinite(ds["net_buoyancy"].values[1, 0])
    assert np.isnan(ds["net_buoyancy"].values[0, 0]) and ds.attrs["n_failed"] == 3


def test_limits_in_p_match_the_vehicle_file(model_of, presets):
    """The rail narrowed in p refuses the trim exactly as the same vehicle built from its file."""
    model = model_of("utp-tapered")
    p = model.p.copy()
    p[model.param_index("mass.movable.x_range[1]")] = 0.01
    with pytest.raises(gc.errors.TrimInfeasibleError, match="movable_mass_x"):
        solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3, p=p)
    own = build_model(with_parameters(presets["utp-tapered"], p))
    with pytest.raises(gc.errors.TrimInfeasibleError, match="movable_mass_x"):
        solve_steady_glide(own, flight_path_angle=GAMMA, speed=0.3)


def test_workers_equal_serial(model_of, base_sweep):
    model = model_of("utp-tapered")
    forked = gc.sweep(model, GRID, operating_point=GLIDE, metrics=METRICS, progress=False, chunk_size=4, workers=2)
    assert forked.identical(base_sweep)


@pytest.mark.slow  # a local Dask cluster of two processes
def test_dask_equals_serial(model_of, base_sweep):
    model = model_of("utp-tapered")
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = gc.sweep(
            model, GRID, operating_point=GLIDE, metrics=METRICS, progress=False, chunk_size=4, client=client
        )
    assert remote.identical(base_sweep)


def test_kept_worker_pool_follows_the_registry_and_survives_a_dead_worker(model_of):
    """The forked pool kept between sweeps of a model is forked again when the metric registry
    changed (its workers would compute the old metric) or one of its workers died."""
    import importlib

    sweep_module = importlib.import_module("glider_casadi.design.sweep")
    model = model_of("slocum-like")
    grid = {"flight_path_angle": np.radians([-20.0, -25.0, -30.0, -35.0])}
    op = {"kind": "glide", "speed": 0.3}
    register_metric("test_pool_metric", "-", "pool test", evaluate=lambda model, trim: 1.0, replace=True)
    first = gc.sweep(
        model, grid, operating_point=op, metrics=["test_pool_metric"], workers=2, progress=False, chunk_size=1
    )
    register_metric("test_pool_metric", "-", "pool test", evaluate=lambda model, trim: 2.0, replace=True)
    second = gc.sweep(
        model, grid, operating_point=op, metrics=["test_pool_metric"], workers=2, progress=False, chunk_size=1
    )
    assert first["test_pool_metric"].values.tolist() == [1.0] * 4
    assert second["test_pool_metric"].values.tolist() == [2.0] * 4
    pool = sweep_module._POOLS[id(model)][3]
    os.kill(next(iter(pool._processes)), signal.SIGKILL)  # an idle worker dies
    time.sleep(0.5)
    third = gc.sweep(
        model, grid, operating_point=op, metrics=["test_pool_metric", "speed"], workers=2, progress=False, chunk_size=1
    )
    np.testing.assert_allclose(third["speed"].values, 0.3, rtol=1e-12)


def test_resume_after_keyboard_interrupt_equals_clean_run(model_of, base_sweep, tmp_path):
    model = model_of("utp-tapered")
    path = tmp_path / "sweep.nc"
    calls = {"n": 0}

    def interrupting(model, **kwargs):
        calls["n"] += 1
        if calls["n"] == 6:
            raise KeyboardInterrupt
        return solve_steady_glide(model, **kwargs)

    with pytest.raises(KeyboardInterrupt):
        gc.sweep(
            model,
            GRID,
            operating_point=GLIDE,
            metrics=METRICS,
            progress=False,
            chunk_size=4,
            checkpoint=path,
            solve=interrupting,
        )
    partial = gc.open_sweep(path)
    assert partial["chunk_done"].values.tolist() == [1, 0, 0]  # the first chunk only
    resumed = gc.sweep(
        model,
        GRID,
        operating_point=GLIDE,
        metrics=METRICS,
        progress=False,
        chunk_size=4,
        checkpoint=path,
        resume=True,
        solve=interrupting,
    )
    # chunk 0 was not recomputed for the sweep, only rechecked once (its 4 points, the resume's
    # sample of finished chunks): then the 5 points of chunks 1 and 2
    assert calls["n"] == 5 + 1 + 4 + 5
    clean = gc.sweep(
        model,
        GRID,
        operating_point=GLIDE,
        metrics=METRICS,
        progress=False,
        chunk_size=4,
        solve=lambda model, **kwargs: solve_steady_glide(model, **kwargs),
    )  # same chains, no interrupt
    for name in METRICS:
        np.testing.assert_array_equal(resumed[name].values, clean[name].values)
        np.testing.assert_allclose(resumed[name].values, base_sweep[name].values, rtol=1e-9, atol=1e-12)
    with pytest.raises(ModelError, match="exists: pass resume=True"):
        gc.sweep(model, GRID, operating_point=GLIDE, metrics=METRICS, progress=False, chunk_size=4, checkpoint=path)
    with pytest.raises(ModelError, match="different sweep"):
        gc.sweep(
            model,
            GRID,
            operating_point=GLIDE,
            metrics=METRICS[:2],
            progress=False,
            chunk_size=4,
            checkpoint=path,
            resume=True,
            solve=interrupting,
        )


KILLED_SCRIPT = textwrap.dedent("""
    import math, sys, time
    import glider_casadi as gc
    import importlib
    from glider_casadi.trim import solve_steady_glide
    sweep_module = importlib.import_module("glider_casadi.design.sweep")
    sweep_module.CHECKPOINT_INTERVAL_S = 0.0  # a checkpoint after every chunk
    sweep_module.CHECKPOINT_COST_FACTOR = 0.0
    def slow_solve(model, **kwargs):
        time.sleep(0.05)
        return solve_steady_glide(model, **kwargs)
    model = gc.build_model(gc.load_vehicle("utp-tapered"))
    gc.sweep(model, {"wing.root_chord": [0.08, 0.1, 0.12, 0.14, 0.16], "wing.taper": [0.4, 0.55, 0.7, 0.85, 1.0]},
             operating_point={"kind": "glide", "flight_path_angle": math.radians(-25), "speed": 0.3},
             metrics=("net_buoyancy", "alpha"), progress=False, chunk_size=3, checkpoint=sys.argv[1],
             solve=slow_solve)
""")


def slow_solve(model, **kwargs):
    """Same name as the killed run's solver: the checkpoint's fingerprint records it."""
    return solve_steady_glide(model, **kwargs)


@pytest.mark.slow  # a sweep in another process, killed
def test_resume_after_killed_process_equals_clean_run(model_of, tmp_path):
    path = tmp_path / "killed.nc"
    gc.sweep(
        model_of("utp-tapered"),
        {"wing.taper": [0.5]},
        operating_point=GLIDE,
        metrics=("alpha",),
        progress=False,
        checkpoint=tmp_path / "warm-up.nc",
    )
    gc.open_sweep(tmp_path / "warm-up.nc")  # (the first read loads xarray's backends: seconds the sweep would outrun)
    proc = subprocess.Popen([sys.executable, "-c", KILLED_SCRIPT, str(path)], env={**os.environ, "MPLBACKEND": "Agg"})
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            if path.exists():
                running = gc.open_sweep(path)
                assert "chunk_done" in running, "the sweep finished before it could be killed"
                if 2 <= int(running["chunk_done"].sum()) <= 6:  # (two chunks to spare before the kill)
                    break
            assert proc.poll() is None, "the sweep finished before it could be killed"
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    done = gc.open_sweep(path)["chunk_done"].values
    assert 2 <= done.sum() < 9
    grid = {"wing.root_chord": [0.08, 0.1, 0.12, 0.14, 0.16], "wing.taper": [0.4, 0.55, 0.7, 0.85, 1.0]}
    kwargs = {
        "operating_point": GLIDE,
        "metrics": ("net_buoyancy", "alpha"),
        "progress": False,
        "chunk_size": 3,
        "solve": slow_solve,
    }
    model = model_of("utp-tapered")
    resumed = gc.sweep(model, grid, checkpoint=path, resume=True, **kwargs)
    clean = gc.sweep(model, grid, **kwargs)
    assert resumed.identical(clean.assign_attrs(resumed.attrs))
    finished = gc.open_sweep(path)
    assert "chunk_done" not in finished  # a finished file keeps no checkpoint variables
    history = finished.attrs["history"].splitlines()
    assert len(history) == 2 and history[1].endswith("]") and "(resumed)" in history[1]


def test_registered_metric_and_bad_requests(model_of):
    model = model_of("utp-tapered")
    name = "test_sink_per_speed"
    if name not in gc.metric_names():
        register_metric(name, "-", "sink rate over speed", expression=lambda s: s.sink / s.speed)
    ds = gc.sweep(model, {"wing.taper": [0.5, 1.0]}, operating_point=GLIDE, metrics=(name,), progress=False)
    np.testing.assert_allclose(ds[name].values, math.sin(abs(GAMMA)), rtol=1e-9)
    assert get_metric(name).unit == "-"
    with pytest.raises(ModelError, match="neither a parameter"):
        gc.sweep(model, {"wing.chord": [0.1]}, operating_point=GLIDE, progress=False)
    with pytest.raises(ModelError, match="both swept"):
        gc.sweep(model, {"speed": [0.2, 0.3]}, operating_point=GLIDE, progress=False)
    with pytest.raises(ModelError, match="unknown metric"):
        gc.sweep(model, {"wing.taper": [0.5]}, operating_point=GLIDE, metrics=("nope",), progress=False)
    with pytest.raises(ModelError, match="defined for"):
        gc.sweep(model, {"wing.taper": [0.5]}, operating_point=GLIDE, metrics=("turn_radius",), progress=False)
    with pytest.raises(ModelError, match="kind"):
        gc.sweep(model, {"wing.taper": [0.5]}, operating_point={"speed": 0.3}, progress=False)
    with pytest.raises(ModelError, match="1-D"):
        gc.sweep(model, {"wing.taper": [[0.5]]}, operating_point=GLIDE, progress=False)
    with pytest.raises(ModelError, match="resume=True needs checkpoint"):
        gc.sweep(model, {"wing.taper": [0.5]}, operating_point=GLIDE, resume=True, progress=False)


def test_cli_sweep_and_plot_round_trip(model_of, tmp_path, capsys):
    out, fig = tmp_path / "cli.nc", tmp_path / "cli.png"
    code = cli_main(
        [
            "sweep",
            "--vehicle",
            "utp-tapered",
            "--kind",
            "glide",
            "--grid",
            "wing.root_chord=0.08:0.16:3",
            "wing.taper=0.4:1:3",
            "--set",
            "flight_path_angle=-25",
            "speed=0.3",
            "--metrics",
            "net_buoyancy,max_real_eigenvalue",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n_points"] == 9 and summary["dims"] == {"wing.root_chord": 3, "wing.taper": 3}
    ds = gc.open_sweep(out)
    python = gc.sweep(
        model_of("utp-tapered"),
        {"wing.root_chord": np.linspace(0.08, 0.16, 3), "wing.taper": np.linspace(0.4, 1, 3)},
        operating_point=GLIDE,
        metrics=("net_buoyancy", "max_real_eigenvalue"),
        progress=False,
    )
    np.testing.assert_allclose(ds["net_buoyancy"].values, python["net_buoyancy"].values, rtol=1e-12)
    assert (
        cli_main(
            [
                "plot-sweep",
                str(out),
                "--x",
                "wing.root_chord",
                "--y",
                "wing.taper",
                "--var",
                "net_buoyancy",
                "--out",
                str(fig),
            ]
        )
        == 0
    )
    assert fig.stat().st_size > 10_000
    capsys.readouterr()
    assert cli_main(["plot-sweep", str(out), "--x", "speed", "--var", "net_buoyancy", "--out", str(fig)]) == 2
    assert "not a dimension" in capsys.readouterr().err
    assert (
        cli_main(
            [
                "sweep",
                "--vehicle",
                "utp-tapered",
                "--kind",
                "glide",
                "--grid",
                "wing.taper=0.4:1",
                "--out",
                str(tmp_path / "x.nc"),
            ]
        )
        == 2
    )
    assert "NAME=START:STOP:N" in capsys.readouterr().err
    # a finished sweep is resumed without recomputation and gives the same file contents
    assert (
        cli_main(
            [
                "sweep",
                "--vehicle",
                "utp-tapered",
                "--kind",
                "glide",
                "--grid",
                "wing.root_chord=0.08:0.16:3",
                "wing.taper=0.4:1:3",
                "--set",
                "flight_path_angle=-25",
                "speed=0.3",
                "--metrics",
                "net_buoyancy,max_real_eigenvalue",
                "--out",
                str(out),
                "--resume",
                "--json",
            ]
        )
        == 0
    )
    assert gc.open_sweep(out).identical(ds)


def test_general_targets_and_options_in_sweeps(model_of):
    """Pitch targets and moment_balance go through the single solver (review regression: a
    TypeError), and option types are checked."""
    model = model_of("slocum-like")
    ds = gc.sweep(
        model,
        {"pitch": np.radians([-25, -20])},
        operating_point={"kind": "glide", "net_buoyancy": 0.1, "moment_balance": False},
        metrics=("speed", "alpha"),
        progress=False,
    )
    assert (ds["failure"].values == 0).all()
    for k, pitch in enumerate(np.radians([-25, -20])):
        single = solve_steady_glide(model, pitch=pitch, net_buoyancy=0.1, moment_balance=False)
        assert ds["speed"].values[k] == pytest.approx(single.speed, rel=1e-12)
        assert ds["alpha"].values[k] == pytest.approx(single.alpha, rel=1e-12)
    with pytest.raises(ModelError, match="moment_balance must be True or False"):
        gc.sweep(
            model,
            {"pitch": [-0.3]},
            operating_point={"kind": "glide", "net_buoyancy": 0.1, "moment_balance": "false"},
            progress=False,
        )
