"""Sweeps on a Dask cluster that pay for themselves: the sweep shipped once per worker, chunks
grouped into tasks long enough that the per-task cost of the scheduler is small, results
recorded (and checkpointed) as they finish.

The sweep's chunks (``chunk_size`` points, one warm-start chain each) stay the unit of work and
of checkpointing, so a Dask sweep computes exactly the serial numbers; only their grouping into
tasks is chosen here:

* the :class:`SweepSpec` (grid, vehicle TOML, operating point) is scattered to every worker
  once (``broadcast``) and the tasks name it, so a task carries a few chunk numbers only; each
  worker process builds its model once (the sweep's chunk task keeps it, keyed by the vehicle
  and model options), and compiled kernels come from the private kernel cache folder, which
  the workers of one machine (a ``LocalCluster``) or of a shared home folder (most SLURM/PBS
  sites) share: a library is compiled once and loaded by every process only after its SHA-256
  matches its record (:mod:`glider_casadi.private_cache`);
* the per-task overhead of the cluster is measured (round trips of empty tasks), the cost of a
  chunk on the workers by probe tasks of two chunks each (one per worker thread; the cheaper
  chunk counts: the first one also builds the worker's model), and the other
  chunks go out in tasks of ``ceil(max(MIN_TASK_S, OVERHEAD_FACTOR * overhead) / chunk cost)``
  chunks, as many as keep at least ``TASKS_PER_THREAD`` tasks per worker thread (the tail of
  the sweep stays short);
* results are gathered as tasks finish (``distributed.as_completed``) and each chunk goes to
  the sweep's ``record`` (its progress bar and checkpoint file) at once.

Measured numbers and the scaling model: the sweeps guide (clusters).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from glider_casadi.design.sweep_spec import SweepSpec
from glider_casadi.errors import ModelError

MIN_TASK_S = 0.5  # a task lasts at least this long [s] ...
OVERHEAD_FACTOR = 50.0  # ... and at least this many times the cluster's per-task overhead
TASKS_PER_THREAD = 3  # at least this many tasks per worker thread (load balance of the tail)
OVERHEAD_PROBES = 8  # empty tasks timed for the per-task overhead
PROBE_CHUNKS = 2  # chunks per probe task (the first one also builds the worker's model)

log = logging.getLogger("glider_casadi")

ChunkTask = Callable[[SweepSpec, int], tuple]  # (spec, k) -> (k, values, failures), on a worker


@dataclass(frozen=True)
class TaskPlan:
    """How a Dask sweep groups its chunks: ``chunks_per_task`` chunks per task, chosen from the
    measured per-task ``overhead_s`` [s] and per-chunk cost ``chunk_s`` [s] for ``threads``
    worker threads."""

    chunks_per_task: int
    overhead_s: float
    chunk_s: float
    threads: int

    @property
    def task_s(self) -> float:
        """The expected duration of one task [s]."""
        return self.chunks_per_task * self.chunk_s


def plan_tasks(n_chunks: int, threads: int, overhead_s: float, chunk_s: float) -> TaskPlan:
    """Chunks per task for ``n_chunks`` chunks on ``threads`` worker threads: tasks of at least
    ``max(MIN_TASK_S, OVERHEAD_FACTOR * overhead_s)`` seconds of ``chunk_s`` each, but no fewer
    than ``TASKS_PER_THREAD`` tasks per thread (at least one chunk a task)."""
    if threads < 1 or n_chunks < 0 or not (overhead_s >= 0 and chunk_s >= 0):
        raise ModelError(
            f"plan_tasks needs threads >= 1, n_chunks >= 0 and non-negative costs, got threads={threads}, "
            f"n_chunks={n_chunks}, overhead_s={overhead_s}, chunk_s={chunk_s}"
        )
    target = max(MIN_TASK_S, OVERHEAD_FACTOR * overhead_s)
    by_time = math.ceil(target / chunk_s) if chunk_s > 0 else n_chunks
    by_balance = n_chunks // (TASKS_PER_THREAD * threads)
    return TaskPlan(max(1, min(by_time, by_balance)), overhead_s, chunk_s, threads)


def batches(chunks: Sequence[int], size: int) -> list[list[int]]:
    """``chunks`` in consecutive groups of ``size`` (the last one shorter)."""
    return [list(chunks[i : i + size]) for i in range(0, len(chunks), size)]


def solve_chunks(chunk_task: ChunkTask, spec: SweepSpec, ks: Sequence[int]) -> tuple[list[tuple], list[float]]:
    """Dask task: chunks ``ks`` by ``chunk_task`` on this worker; (their results, the thread
    CPU time of each [s])."""
    results, costs = [], []
    for k in ks:
        t0 = time.thread_time()
        results.append(chunk_task(spec, k))
        costs.append(time.thread_time() - t0)
    return results, costs


def _empty_task(i: int) -> int:
    return i


def task_overhead(client: Any, n: int = OVERHEAD_PROBES) -> float:
    """The cluster's cost of one task [s]: the wall time of ``n`` empty tasks submitted at once,
    divided by ``n`` (scheduling, serialisation, the network round trip and the result)."""
    t0 = time.perf_counter()
    client.gather(client.map(_empty_task, range(n), pure=False))
    return (time.perf_counter() - t0) / n


def worker_threads(client: Any) -> int:
    """The number of worker threads of the cluster (waits up to 60 s for a first worker)."""
    client.wait_for_workers(1, timeout=60)
    return max(1, sum(int(n) for n in client.nthreads().values()))


def run_dask(client: Any, spec: SweepSpec, todo: list[int], record: Callable[[tuple], None], chunk_task: ChunkTask):
    """Solve chunks ``todo`` of ``spec`` on the Dask ``client``'s cluster, each chunk by
    ``chunk_task(spec, k)`` on a worker, handing every chunk's result to ``record`` as its task
    finishes; returns the :class:`TaskPlan` used. Cancels what is left when interrupted or when a
    task fails; a lost worker's tasks are recomputed by the scheduler."""
    try:
        from distributed import as_completed
    except ImportError:
        raise ModelError("client= needs dask.distributed: pip install 'glider_casadi[dask]'") from None
    threads = worker_threads(client)
    shipped = client.scatter(spec, broadcast=True, hash=False)  # once per worker, named by the tasks
    prefix = f"glider-sweep-{spec.fingerprint()[:16]}"
    # probes: two chunks per worker thread (the first also builds the worker's model)
    per_probe = PROBE_CHUNKS if len(todo) >= 2 * PROBE_CHUNKS * threads else 1
    probes = batches(todo[: per_probe * threads], per_probe)
    rest = todo[per_probe * threads :]
    overhead = task_overhead(client) if rest else 0.0
    futures = [
        client.submit(solve_chunks, chunk_task, shipped, group, key=f"{prefix}-{group[0]}-{group[-1]}", pure=False)
        for group in probes
    ]
    plan = TaskPlan(1, overhead, math.nan, threads)
    gathered = as_completed(futures)
    recorded: set[int] = set()
    try:
        for future in gathered:
            results, costs = future.result()
            for result in results:
                record(result)
                recorded.add(int(result[0]))
            if rest:  # the first probe back: size the other tasks by its chunk's cost
                plan = plan_tasks(len(rest), threads, overhead, min(costs))
                log.info(
                    "Dask sweep: %d chunks left in tasks of %d (%.2g s each; a chunk %.3g s, a task's overhead "
                    "%.2g s, %d worker threads)",
                    len(rest),
                    plan.chunks_per_task,
                    plan.task_s,
                    plan.chunk_s,
                    overhead,
                    threads,
                )
                for group in batches(rest, plan.chunks_per_task):
                    future = client.submit(
                        solve_chunks, chunk_task, shipped, group, key=f"{prefix}-{group[0]}-{group[-1]}", pure=False
                    )
                    futures.append(future)
                    gathered.add(future)
                rest = []
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        client.cancel(shipped)
    if recorded != set(todo):  # (never a silent gap of NaN in the sweep)
        missing = sorted(set(todo) - recorded)
        raise ModelError(
            f"the Dask sweep returned chunks {sorted(recorded - set(todo))[:5]} not asked for and missed "
            f"{len(missing)} of the {len(todo)} chunks asked for (first: {missing[:5]})"
        )
    return plan


__all__ = ["TaskPlan", "batches", "plan_tasks", "run_dask", "solve_chunks", "task_overhead", "worker_threads"]
