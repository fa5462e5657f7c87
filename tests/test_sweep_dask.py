"""Dask sweeps that scale: task sizing from measured costs (hand formulas), chunks grouped into
tasks and recorded once each, and the cluster recipe of notes/scale.md run end to end against a
LocalCluster (the same code a SLURM/PBS or Kubernetes cluster runs, with another cluster object)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design.sweep_dask import MIN_TASK_S, TASKS_PER_THREAD, batches, plan_tasks, run_dask
from glider_casadi.design.sweep_spec import make_spec
from glider_casadi.errors import ModelError

distributed = pytest.importorskip("distributed")

GLIDE = {"kind": "glide", "flight_path_angle": math.radians(-25.0), "speed": 0.3}
METRICS = ("net_buoyancy", "movable_mass_x", "lift_to_drag", "residual_norm")


# ----------------------------------------------------------------------------- sizing (no cluster)
def test_plan_tasks_by_time_overhead_and_balance():
    # 10 ms chunks, 5 ms overhead: 50 x 5 ms = 0.25 s < MIN_TASK_S = 0.5 s -> ceil(0.5 / 0.01) = 50
    assert MIN_TASK_S == 0.5
    assert plan_tasks(10_000, 2, 0.005, 0.010).chunks_per_task == 50
    # a slow cluster (20 ms a task): 50 x 20 ms = 1 s -> 100 chunks of 10 ms
    assert plan_tasks(10_000, 2, 0.020, 0.010).chunks_per_task == 100
    # few chunks: at least TASKS_PER_THREAD tasks per thread -> 100 // (3 * 4) = 8
    assert TASKS_PER_THREAD == 3
    assert plan_tasks(100, 4, 0.005, 0.010).chunks_per_task == 8
    # chunks longer than the target, or fewer chunks than threads: one chunk a task
    assert plan_tasks(10_000, 2, 0.005, 2.0).chunks_per_task == 1
    assert plan_tasks(3, 8, 0.005, 0.010).chunks_per_task == 1
    plan = plan_tasks(10_000, 2, 0.005, 0.010)
    assert plan.task_s == pytest.approx(0.5)


def test_plan_tasks_refuses_nonsense():
    with pytest.raises(ModelError, match="threads >= 1"):
        plan_tasks(10, 0, 0.005, 0.01)
    with pytest.raises(ModelError, match="non-negative"):
        plan_tasks(10, 2, -1.0, 0.01)
    with pytest.raises(ModelError, match="non-negative"):
        plan_tasks(10, 2, 0.005, math.nan)


def test_batches_cover_every_chunk_once_in_order():
    groups = batches(list(range(10)), 4)
    assert groups == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9]]
    assert batches([], 3) == []


# ----------------------------------------------------------------------------- on a LocalCluster
@pytest.fixture(scope="module")
def client():
    with (
        distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def test_run_dask_groups_measured_chunks_and_records_each_once(client, model_of):
    """120 chunks of ~4 ms CPU each on 2 threads: 2 probe tasks of 2 chunks, then tasks of
    plan_tasks(116 chunks) = min(ceil(0.5 s / 4 ms), 116 // 6) = 19 chunks (balance-bound)."""
    model = model_of("utp-tapered")
    spec = make_spec(model, {"wing.taper": np.linspace(0.4, 1.0, 120)}, GLIDE, METRICS[:1], None, None, 1)

    def busy_chunk(spec, k):  # (nested: shipped to the workers by value)
        t0 = time.thread_time()
        while time.thread_time() - t0 < 0.004:
            pass
        return k, np.full((1, 1), float(k)), [""]

    seen: list[int] = []
    plan = run_dask(client, spec, list(range(120)), lambda result: seen.append(result[0]), busy_chunk)
    assert sorted(seen) == list(range(120))  # every chunk exactly once
    assert 0.003 < plan.chunk_s < 0.05  # the probe measured the chunk's CPU time
    assert plan.chunks_per_task == plan_tasks(116, 2, plan.overhead_s, plan.chunk_s).chunks_per_task
    assert plan.chunks_per_task == 116 // (TASKS_PER_THREAD * 2)  # bound by balance here


def test_run_dask_cancels_and_raises_when_a_task_fails(client, model_of):
    model = model_of("utp-tapered")
    spec = make_spec(model, {"wing.taper": np.linspace(0.4, 1.0, 12)}, GLIDE, METRICS[:1], None, None, 1)

    def failing_chunk(spec, k):
        if k == 5:
            raise ModelError("chunk 5 broke")
        return k, np.zeros((1, 1)), [""]

    with pytest.raises(ModelError, match="chunk 5 broke"):
        run_dask(client, spec, list(range(12)), lambda result: None, failing_chunk)


def test_run_dask_refuses_a_missing_chunk(client, model_of):
    """A chunk task that answers for another chunk leaves a gap: an error, never silent NaN."""
    model = model_of("utp-tapered")
    spec = make_spec(model, {"wing.taper": np.linspace(0.4, 1.0, 4)}, GLIDE, METRICS[:1], None, None, 1)

    def wrong_chunk(spec, k):
        return min(k, 2), np.zeros((1, 1)), [""]

    with pytest.raises(ModelError, match=r"missed 1 of the 4 chunks asked for \(first: \[3\]\)"):
        run_dask(client, spec, list(range(4)), lambda result: None, wrong_chunk)


def run_recipe(client, model: gc.GliderModel, checkpoint) -> tuple:
    """The recipe of notes/scale.md after its cluster line: a sweep on the cluster, checkpointed
    as its tasks finish, and read back from its file."""
    grid = {"wing.root_chord": np.linspace(0.08, 0.16, 12), "wing.taper": np.linspace(0.4, 1.0, 10)}
    ds = gc.sweep(
        model, grid, operating_point=GLIDE, metrics=METRICS, client=client, checkpoint=checkpoint, progress=False
    )
    return ds, grid


def test_cluster_recipe_end_to_end(client, model_of, tmp_path):
    """The recipe's sweep equals the serial sweep point for point, every point verified, and
    its checkpoint file is the finished sweep."""
    model = model_of("utp-tapered")
    path = tmp_path / "wing.nc"
    remote, grid = run_recipe(client, model, path)
    serial = gc.sweep(model, grid, operating_point=GLIDE, metrics=METRICS, progress=False)
    assert remote.identical(serial)
    assert int(remote.attrs["n_failed"]) == 0
    assert float(remote["residual_norm"].max()) < 1e-8
    stored = gc.open_sweep(path)
    assert "chunk_done" not in stored
    for name in METRICS:
        np.testing.assert_array_equal(stored[name].values, serial[name].values)


def test_slurm_recipe_writes_a_job_script():
    """The SLURM cluster of the recipe (dask-jobqueue): its job script asks for what the recipe
    says (no SLURM needed: the script is only written)."""
    jobqueue = pytest.importorskip("dask_jobqueue")
    with jobqueue.SLURMCluster(
        cores=8,
        processes=8,
        memory="16GB",
        walltime="02:00:00",
        job_extra_directives=["--exclusive"],
        job_script_prologue=["export OMP_NUM_THREADS=1"],
        scheduler_options={"dashboard_address": ":0"},
    ) as cluster:
        script = cluster.job_script()
    assert "#SBATCH -n 1" in script and "#SBATCH --cpus-per-task=8" in script
    assert "#SBATCH --exclusive" in script and "#SBATCH -t 02:00:00" in script
    assert "--nworkers 8" in script and "--nthreads 1" in script
    assert "export OMP_NUM_THREADS=1" in script
