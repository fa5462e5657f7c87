"""Dask case: a 10^5-point (quick: 2,000-point) inverse-glide sweep (root chord x taper of
utp-tapered at -25 deg, 0.3 m/s, compiled kernels) serially and on a 2-process ``LocalCluster``
(one thread each, loopback), each after the same 2,000-point warm-up sweep (the workers build
their models and fill their per-process caches, as the serial process does).

Reported: the wall-clock speed-up over the serial sweep, and a CPU-normalised speed-up for a
loaded machine: serial CPU time / the wall time the Dask run would take on two idle cores,
``max(busiest worker's CPU, (workers' CPU + this process's CPU) / 2)`` (this process also runs
the scheduler); the per-point cost serial and in a worker, the measured per-task overhead and the
chunks per task chosen. Every point is checked against the serial sweep (identical Datasets).
"""

from __future__ import annotations

import math
import time

import numpy as np

import glider_casadi as gc
from benchmarks.harness import Settings, case, project_only

GAMMA = math.radians(-25.0)
OPERATING_POINT = {"kind": "glide", "flight_path_angle": GAMMA, "speed": 0.3}
METRICS = ("net_buoyancy", "movable_mass_x", "lift_to_drag", "glide_ratio")
# the workers' statistical profiler (a thread sampling every 10 ms) costs them ~10 % CPU; off, as
# docs/guide/clusters.md recommends for sweeps
PROFILER = False


def _grid(n_chord: int, n_taper: int) -> dict[str, np.ndarray]:
    return {"wing.root_chord": np.linspace(0.08, 0.16, n_chord), "wing.taper": np.linspace(0.3, 1.0, n_taper)}


def _worker_cpu(client) -> dict[str, float]:
    return client.run(time.process_time)


def measure_dask_sweep(n_chord: int, n_taper: int, n_workers: int = 2) -> dict[str, float]:
    """Serial and Dask timings of one sweep (see the module docstring): seconds, speed-ups, costs."""
    import dask
    import distributed

    from glider_casadi.design.sweep_dask import plan_tasks, task_overhead

    model = gc.build_model(gc.load_vehicle("utp-tapered"), compiled=True)
    grid = _grid(n_chord, n_taper)
    n = n_chord * n_taper

    def run(**kw):
        return gc.sweep(model, grid, operating_point=OPERATING_POINT, metrics=METRICS, progress=False, **kw)

    warm = _grid(40, 50)  # the same warm-up sweep serially and on the cluster (per-process caches)
    gc.sweep(model, warm, operating_point=OPERATING_POINT, metrics=METRICS, progress=False)
    w0, c0 = time.perf_counter(), time.process_time()
    serial = run()
    serial_wall, serial_cpu = time.perf_counter() - w0, time.process_time() - c0
    with (
        dask.config.set({"distributed.worker.profile.enabled": PROFILER}),
        distributed.LocalCluster(
            n_workers=n_workers, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        client.wait_for_workers(n_workers, timeout=60)
        w0 = time.perf_counter()
        gc.sweep(
            model, _grid(16, 16), operating_point=OPERATING_POINT, metrics=METRICS, progress=False, client=client
        )  # the workers build their models (kept for the next sweeps)
        first_wall = time.perf_counter() - w0
        gc.sweep(model, warm, operating_point=OPERATING_POINT, metrics=METRICS, progress=False, client=client)
        before = _worker_cpu(client)
        w0, c0 = time.perf_counter(), time.process_time()
        remote = run(client=client)
        dask_wall, parent_cpu = time.perf_counter() - w0, time.process_time() - c0
        after = _worker_cpu(client)
        overhead = task_overhead(client)
    if not remote.identical(serial):
        differ = {
            name: int(np.count_nonzero(~((serial[name].values == remote[name].values) | serial[name].isnull().values)))
            for name in serial.data_vars
        }
        attrs = sorted(k for k in serial.attrs if serial.attrs[k] != remote.attrs.get(k))
        raise RuntimeError(f"the Dask sweep differs from the serial one: points by variable {differ}, attrs {attrs}")
    if serial.attrs["n_failed"]:
        raise RuntimeError(f"{serial.attrs['n_failed']} points of the benchmark sweep failed")
    workers = [after[w] - before[w] for w in after]
    idle_wall = max(max(workers), (sum(workers) + parent_cpu) / n_workers)
    n_chunks = -(-n // 64)
    chunk_s = serial_cpu / n_chunks
    return {
        "points": n,
        "serial_wall": serial_wall,
        "serial_cpu": serial_cpu,
        "dask_wall": dask_wall,
        "parent_cpu": parent_cpu,
        "worker_cpu": sum(workers),
        "speedup_wall": serial_wall / dask_wall,
        "speedup_cpu_normalised": serial_cpu / idle_wall,
        "point_s_serial": serial_cpu / n,
        "point_s_worker": sum(workers) / n,
        "task_overhead_s": overhead,
        "first_sweep_wall": first_wall,
        "chunks_per_task": plan_tasks(n_chunks, n_workers, overhead, chunk_s).chunks_per_task,
    }


@case
def sweep_dask(settings: Settings) -> list[dict]:
    """Speed-up of a 2-process LocalCluster over the serial sweep: 10^5 points (quick: 2,000)."""
    shape = (40, 50) if settings.quick else (250, 400)
    r = measure_dask_sweep(*shape)
    row = project_only(
        f"sweep-{r['points']:.0f}-glides Dask LocalCluster 2x1 [utp-tapered]",
        settings,
        r["dask_wall"],
        "wall",
        f"wall time; {r['speedup_wall']:.2f}x the serial sweep's {r['serial_wall']:.3g} s wall "
        f"({r['speedup_cpu_normalised']:.2f}x CPU-normalised: serial CPU {r['serial_cpu']:.3g} s / "
        f"max(busiest worker, all CPU / 2)); {1e6 * r['point_s_serial']:.0f} us/point serial, "
        f"{1e6 * r['point_s_worker']:.0f} us/point in a worker; task overhead {1e3 * r['task_overhead_s']:.1f} ms, "
        f"{r['chunks_per_task']} chunks of 64 per task; a first 256-point sweep on the fresh cluster "
        f"(the workers build their models) {r['first_sweep_wall']:.2g} s wall",
    )
    row.update({k: r[k] for k in ("speedup_wall", "speedup_cpu_normalised", "task_overhead_s", "chunks_per_task")})
    return [row]
