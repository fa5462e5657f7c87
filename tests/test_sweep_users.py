"""Sweeps that survive their users (issue 26, item 5): a failing user metric marks its points and
the sweep goes on, reserved names are refused, bracketed metric names work on the command line,
worker pools end with their parent, and ``workers`` is capped at the CPUs."""

from __future__ import annotations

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
from glider_casadi.cli_units import metric_list
from glider_casadi.design.metrics import RESERVED_NAMES, register_metric
from glider_casadi.design.sweep import available_cpus, failure_messages
from glider_casadi.errors import ModelError

GRID = {"flight_path_angle": np.radians([-20.0, -25.0, -30.0])}
OP = {"kind": "glide", "speed": 0.3}


def _speed_or_raise(model, trim):
    if trim.flight_path_angle < math.radians(-22.0):
        return {"a": 1}["missing"]  # KeyError at the steeper points only
    return trim.speed


@pytest.mark.parametrize(
    "bad",
    [
        lambda model, trim: {}["x"],
        lambda model, trim: None + 1,
        lambda model, trim: (_ for _ in ()).throw(RuntimeError("user code broke")),
        lambda model, trim: [1.0, 2.0],
    ],
    ids=["KeyError", "TypeError", "RuntimeError", "not-a-number"],
)
def test_a_failing_user_metric_marks_its_points_and_the_sweep_goes_on(model_of, bad):
    register_metric("test_user_bad", "-", "fails", evaluate=bad, replace=True)
    ds = gc.sweep(model_of("slocum-like"), GRID, operating_point=OP, metrics=["test_user_bad", "speed"], progress=False)
    np.testing.assert_allclose(ds["speed"].values, 0.3, rtol=1e-12)  # the other metric is computed
    assert np.all(np.isnan(ds["test_user_bad"].values))
    messages = failure_messages(ds)
    assert all(m.startswith("metric test_user_bad: ModelError: raised ") for m in messages), messages


def test_a_user_metric_failing_at_some_points_only(model_of):
    register_metric("test_user_partial", "m/s", "speed or KeyError", evaluate=_speed_or_raise, replace=True)
    ds = gc.sweep(model_of("slocum-like"), GRID, operating_point=OP, metrics=["test_user_partial"], progress=False)
    values, messages = ds["test_user_partial"].values, failure_messages(ds)
    assert values[0] == pytest.approx(0.3, rel=1e-12) and messages[0] == ""
    assert np.all(np.isnan(values[1:])) and all("KeyError" in m for m in messages[1:])


def test_a_smooth_user_metric_whose_expression_fails_marks_every_point(model_of):
    register_metric("test_user_badexpr", "-", "no such symbol", expression=lambda s: s.no_such_field, replace=True)
    ds = gc.sweep(
        model_of("slocum-like"), GRID, operating_point=OP, metrics=["test_user_badexpr", "alpha"], progress=False
    )
    assert np.all(np.isfinite(ds["alpha"].values)) and np.all(np.isnan(ds["test_user_badexpr"].values))
    assert all("AttributeError" in m for m in failure_messages(ds))


@pytest.mark.parametrize("name", sorted(RESERVED_NAMES) + ["", "a,b", "bell\a"])
def test_reserved_and_unprintable_metric_names_are_refused(name):
    with pytest.raises(ModelError, match="metric name must be"):
        register_metric(name, "-", "clash", evaluate=lambda model, trim: 1.0)


@pytest.mark.parametrize(
    "text, names",
    [
        ("speed,alpha", ["speed", "alpha"]),
        ("lqr_gain[elevator,theta], speed", ["lqr_gain[elevator,theta]", "speed"]),
        ("speed,,lqr_gain[elevator,q]", ["speed", "lqr_gain[elevator,q]"]),
    ],
)
def test_cli_metric_lists_keep_bracketed_names_whole(text, names):
    assert metric_list(text) == names


@pytest.mark.parametrize("text", ["lqr_gain[elevator,theta", "speed]", "a[[b]"])
def test_cli_metric_lists_refuse_unbalanced_brackets(text):
    with pytest.raises(ModelError, match="unbalanced"):
        metric_list(text)


def test_workers_beyond_the_cpus_are_capped_with_a_warning(model_of):
    model = model_of("slocum-like")
    serial = gc.sweep(model, GRID, operating_point=OP, metrics=["alpha"], progress=False, chunk_size=1)
    with pytest.warns(RuntimeWarning, match=f"capped at {available_cpus()}"):
        many = gc.sweep(
            model,
            GRID,
            operating_point=OP,
            metrics=["alpha"],
            progress=False,
            chunk_size=1,
            workers=available_cpus() + 3,
        )
    assert many["alpha"].identical(serial["alpha"])


ORPHAN_SCRIPT = textwrap.dedent(
    """
    import sys, time, numpy as np, glider_casadi as gc
    import importlib
    sw = importlib.import_module("glider_casadi.design.sweep")
    model = gc.build_model(gc.load_vehicle("slocum-like"))
    grid = {"flight_path_angle": np.radians([-20.0, -25.0, -30.0, -35.0])}
    gc.sweep(model, grid, operating_point={"kind": "glide", "speed": 0.3}, metrics=["alpha"], workers=2,
             progress=False, chunk_size=1)
    pool = sw._POOLS[id(model)][3]  # the kept pool: its workers idle after the sweep
    print(" ".join(str(pid) for pid in pool._processes), flush=True)
    time.sleep(60)
    """
)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (ended, not yet collected by its new parent) counts as ended
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return True


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forked pools and /proc: Linux")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_kept_worker_pools_end_with_their_parent(sig):
    """Before: 4 of 4 workers outlived a SIGTERM of the parent."""
    env = {**os.environ, "PYTHONPATH": os.getcwd(), "GLIDER_CASADI_COMPILE": "0"}
    proc = subprocess.Popen([sys.executable, "-c", ORPHAN_SCRIPT], stdout=subprocess.PIPE, text=True, env=env)
    try:
        pids = [int(x) for x in proc.stdout.readline().split()]
        assert len(pids) == 2 and all(_alive(pid) for pid in pids)
        proc.send_signal(sig)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 5
        while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(pid) for pid in pids)
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.slow  # a local Dask cluster of two processes (about 5 s)
def test_user_metrics_travel_to_dask_workers(model_of):
    """User metrics (a numeric lambda and a smooth expression) registered on the client only are
    computed on the workers, equal to the serial sweep (before: unknown metric on the workers)."""
    distributed = pytest.importorskip("distributed")
    register_metric("test_user_twice_speed", "m/s", "2 V", evaluate=lambda model, trim: 2 * trim.speed, replace=True)
    register_metric("test_user_sink_ratio", "-", "sink/V", expression=lambda s: s.sink / s.speed, replace=True)
    model = model_of("slocum-like")
    names = ["test_user_twice_speed", "test_user_sink_ratio", "alpha"]
    serial = gc.sweep(model, GRID, operating_point=OP, metrics=names, progress=False, chunk_size=1)
    with (
        distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = gc.sweep(model, GRID, operating_point=OP, metrics=names, progress=False, chunk_size=1, client=client)
    np.testing.assert_allclose(remote["test_user_twice_speed"].values, 0.6, rtol=1e-12)
    np.testing.assert_allclose(remote["test_user_sink_ratio"].values, -np.sin(GRID["flight_path_angle"]), rtol=1e-9)
    assert remote.identical(serial)
