"""Design sweeps: trims over a Cartesian grid of vehicle parameters and operating-point
quantities, as a labelled ``xarray.Dataset``.

The flattened grid (last name fastest) is cut into fixed chunks of ``chunk_size`` points; each
chunk is one warm-start chain that starts cold. The chunk is the unit of work, of parallelism
(``workers`` forked processes or a Dask cluster) and of checkpointing, so serial, parallel,
distributed and resumed sweeps compute exactly the same numbers.
"""

from __future__ import annotations

import atexit
import dataclasses
import functools
import os
import threading
import time
import warnings
import weakref
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from functools import lru_cache
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from glider_casadi.design.chunk_log import ChunkLog, chunk_log_path, replay_chunk_log
from glider_casadi.design.metrics import (
    Metric,
    evaluate_metrics,
    get_metric,
    register_metric,
    registry_state,
    resolve_metrics,
    smooth_metric_function,
)
from glider_casadi.design.sweep_io import (
    PYTHON_COMMAND,
    checkpoint_digest,
    failure_mask,
    failure_messages,
    history_line,
    load_checkpoint,
    open_sweep,
    sweep_dataset,
    write_sweep,
)
from glider_casadi.design.sweep_spec import (
    OPERATING_OPTIONS,
    OPERATING_QUANTITIES,
    PointList,
    Solver,
    SweepSpec,
    make_spec,
)
from glider_casadi.dynamics import GliderModel, build_model, synchronized
from glider_casadi.errors import GliderError, ModelError, TrimFailedError
from glider_casadi.io import utc_now
from glider_casadi.trim import TrimPoint, solve_steady_glide, solve_steady_spiral
from glider_casadi.trim.batch import solve_glide_batch
from glider_casadi.trim.request import glide_request
from glider_casadi.vehicles import loads_vehicle

if TYPE_CHECKING:
    import xarray as xr
    from distributed import Client

    from glider_casadi.trim.request import GlideRequest

DEFAULT_CHUNK = 64
PROGRESS_MIN_POINTS = 50
CHECKPOINT_INTERVAL_S = 30.0  # at least this long between NetCDF checkpoint rewrites [s] (every chunk is
# appended to the chunk log at once, see design/chunk_log.py) ...
CHECKPOINT_COST_FACTOR = 10.0  # ... and at least this many times the last write's duration
MAX_SWEEP_VALUES = 100_000_000  # points x metrics of one sweep (800 MB of float64 in memory)
SOLVERS = {"glide": solve_steady_glide, "spiral": solve_steady_spiral}


# ----------------------------------------------------------------------------- solving one chunk
@synchronized
def solve_chunk(model: GliderModel, spec: SweepSpec, k: int) -> tuple[int, np.ndarray, list[str]]:
    """Solve chunk ``k`` as one warm-start chain: (k, values (n x n_metrics), failure messages)."""
    indices = spec.chunk(k)
    base_p = np.array(spec.base_p)
    metrics = guarded_metrics(model, resolve_metrics(model, spec.kind, spec.metrics))
    solve = spec.solve or SOLVERS[spec.kind]
    op = dict(spec.operating_point)
    points = []
    for flat in indices:
        position = spec.position(flat)
        p = base_p.copy()
        targets = dict(op)
        for name, idx, values, j in zip(spec.names, spec.param_index, spec.values, position, strict=True):
            if idx >= 0:
                p[idx] = values[j]
            else:
                targets[name] = values[j]
        points.append((p, targets))
    if spec.solve is None and spec.kind == "glide":
        trims, failures = _glide_chunk(model, points)
    else:
        trims, failures, warm = [], [], None
        for p, targets in points:
            trim, message = _solve_point(model, solve, p, targets, warm)
            trims.append(trim)
            failures.append(message)
            if trim is not None:
                warm = trim
    solved = [t for t in trims if t is not None]
    values, metric_errors = evaluate_metrics(model, solved, metrics)
    out = np.full((len(indices), len(metrics)), np.nan)
    rows = [i for i, t in enumerate(trims) if t is not None]
    out[rows] = values
    for row, error in zip(rows, metric_errors, strict=True):
        failures[row] = error.rstrip("; ")
    return k, out, failures


def guarded_metrics(model: GliderModel, metrics: tuple[Metric, ...]) -> tuple[Metric, ...]:
    """The metrics of a sweep with user code kept from ending it: a numeric metric whose function
    raises anything (KeyError, TypeError, RuntimeError ...) raises ModelError naming it instead, so
    :func:`evaluate_metrics` marks the point with the reason and the sweep goes on; a smooth
    metric whose user expression raises becomes one that fails so at every point, while one the
    vehicle cannot have (a GliderError, e.g. ``endurance`` without an energy model) refuses the
    sweep before it starts."""
    out = []
    for metric in metrics:
        if metric.evaluate is not None:
            out.append(dataclasses.replace(metric, evaluate=_GuardedEvaluate(metric.name, metric.evaluate)))
            continue
        try:
            smooth_metric_function(model, (metric.name,))
        except GliderError:  # the metric does not exist for this vehicle (e.g. no energy model): no point has it
            raise
        except Exception as exc:  # (user code: anything it raises is its failure, reported per point)
            reason = f"its expression raised {type(exc).__name__}: {exc}"
            out.append(dataclasses.replace(metric, expression=None, evaluate=_Failing(reason)))
        else:
            out.append(metric)
    return tuple(out)


@dataclasses.dataclass(frozen=True)
class _GuardedEvaluate:
    """A numeric metric's function whose non-GliderError exceptions become ModelError (picklable)."""

    name: str
    evaluate: Any

    def __call__(self, model: GliderModel, trim: TrimPoint) -> float:
        try:
            value = self.evaluate(model, trim)
            return float(value)
        except GliderError:
            raise
        except Exception as exc:  # (user code: reported at the point, the sweep goes on)
            raise ModelError(f"raised {type(exc).__name__}: {exc}") from exc


@dataclasses.dataclass(frozen=True)
class _Failing:
    """A metric function that fails at every point with ``reason``."""

    reason: str

    def __call__(self, model: GliderModel, trim: TrimPoint) -> float:
        raise ModelError(self.reason)


def _glide_chunk(model: GliderModel, points: list[tuple[np.ndarray, dict]]):
    """Glides of a chunk by the batched Newton (square requests), the rest one by one."""
    requests: list[GlideRequest | None] = []
    messages: list[str] = []
    for p, targets in points:
        if (
            "pitch" in targets
            or "moment_balance" in targets
            or (("flight_path_angle" in targets) != ("speed" in targets))
        ):
            requests.append(None)  # a general target set: the single solver
            messages.append("one by one")
            continue
        try:
            model.vehicle_at(p)
            request = glide_request(model, p, **targets)
        except GliderError as exc:
            requests.append(None)
            messages.append(f"{type(exc).__name__}: {exc}")
            continue
        requests.append(request if request.square else None)
        messages.append("" if request.square else "one by one")
    results = solve_glide_batch(model, requests, np.array([p for p, _ in points]), [t for _, t in points])
    trims, failures, warm = [], [], None
    for (p, targets), result, message in zip(points, results, messages, strict=True):
        if message == "one by one":  # more free controls than equations: the single solver (IPOPT)
            result, message = _solve_point(model, solve_steady_glide, p, targets, warm)
        elif isinstance(result, GliderError):
            result, message = None, f"{type(result).__name__}: {result}"
        trims.append(result)
        failures.append(message)
        if result is not None:
            warm = result
    return trims, failures


def _solve_point(model: GliderModel, solve: Solver, p: np.ndarray, targets: dict, warm: TrimPoint | None):
    """One verified trim, warm-started; (trim, "") or (None, reason). A solver that did not
    converge from the warm start (TrimFailedError) is retried cold, and the cold failure names
    the reason; a verdict on the request itself (infeasible, invalid vehicle or request) does
    not depend on the start and is not computed twice."""
    try:
        model.vehicle_at(p)  # the grid point must be a valid vehicle
        try:
            trim = solve(model, p=p, warm_start=warm, **targets)
        except TrimFailedError:
            if warm is None:
                raise
            trim = solve(model, p=p, warm_start=None, **targets)
    except GliderError as exc:
        return None, f"{type(exc).__name__}: {exc}"
    if not isinstance(trim, TrimPoint):
        return None, f"ModelError: solve returned {type(trim).__name__}, expected a TrimPoint"
    return trim, ""


@lru_cache(maxsize=8)
def _worker_model(vehicle_toml: str, symbolic: str, viscous: bool, compiled: bool | str) -> GliderModel:
    """The model of a worker process, rebuilt once per vehicle (not pickled per point); its lock
    serialises the worker's threads."""
    return build_model(loads_vehicle(vehicle_toml), symbolic=symbolic, viscous=viscous, compiled=compiled)


def _remote_chunk(spec: SweepSpec, k: int, metrics: tuple[Metric, ...] = ()):
    """Dask task: solve chunk k on the worker's cached model. ``metrics``: the sweep's metric
    definitions as the client resolved them (pickled with the task, so user metrics registered
    on the client exist on the worker too); those the worker's registry lacks are registered."""
    for metric in metrics:
        try:
            get_metric(metric.name)  # (built-in, registered, or a pattern metric such as lqr_gain[...])
        except ModelError:
            register_metric(
                metric.name,
                metric.unit,
                metric.description,
                expression=metric.expression,
                evaluate=metric.evaluate,
                kinds=metric.kinds,
                replace=True,
            )
    return solve_chunk(_worker_model(spec.vehicle_toml, spec.symbolic, spec.viscous, spec.compiled), spec, k)


_FORKED: dict[str, Any] = {}  # the parent's model, inherited by forked workers (set in each child only)


def _fork_init(key: int) -> None:
    """Worker start-up: the model the pool was forked for (inherited, looked up by its key), and
    a watchdog that ends the worker when its parent is gone (killed by any signal, even SIGKILL:
    the worker is then re-parented, which it notices within PARENT_POLL_S)."""
    model = _POOL_MODELS[key]
    model.lock = threading.RLock()  # a lock held by another thread at fork time would never be released here
    _FORKED["model"] = model
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True, name="parent-watch").start()


PARENT_POLL_S = 0.2  # [s] how often a forked worker checks that its parent is alive


def _exit_with_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)  # (orphaned: nobody collects this worker's results)


def available_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _forked_chunk(spec: SweepSpec, k: int):
    return solve_chunk(_FORKED["model"], spec, k)


# ----------------------------------------------------------------------------- the sweep
def sweep(
    model: GliderModel,
    grid: Mapping[str, Sequence[float] | np.ndarray] | PointList,
    *,
    operating_point: Mapping[str, Any] | None = None,
    metrics: Sequence[str] | None = None,
    workers: int = 1,
    client: Client | None = None,
    checkpoint: str | Path | None = None,
    resume: bool = False,
    progress: bool = True,
    solve: Solver | None = None,
    p: np.ndarray | None = None,
    chunk_size: int = DEFAULT_CHUNK,
    command: str | None = None,
) -> xr.Dataset:
    """Trims and metrics over the Cartesian product of ``grid`` as an ``xarray.Dataset``.

    progress: show a progress bar (a line log when not on a terminal).

    Parameters
    ----------
    grid : {name: 1-D values}
        Dotted vehicle parameters (``wing.root_chord`` [m], ``wing.taper`` ...) and operating-point
        quantities (``flight_path_angle`` [rad], ``speed``, ``net_buoyancy``, ``movable_mass_x``,
        ``roll_mass_angle``, ``rudder``, ``turn_radius`` ...). One dimension per name, in order;
        or a :class:`PointList` of n points (e.g. :func:`glider_casadi.sample`): one dimension
        ``point``, the names coordinates along it.
    operating_point : dict
        ``{"kind": "glide" | "spiral", ...}`` with the fixed targets and controls of
        :func:`solve_steady_glide` / :func:`solve_steady_spiral` (SI, radians; ``free`` and
        ``direction`` too).
    metrics : names from :mod:`glider_casadi.design.metrics` (default: every trim quantity,
        control, glide performance, surface sizes, slowest mode, and G_H, G_V for glides).
    workers : forked processes (each solving whole chunks); ``client``: a
        ``dask.distributed.Client`` instead (models rebuilt once per worker).
    checkpoint, resume : NetCDF file of the sweep; each finished chunk is appended at once to its
        chunk log ``<checkpoint>.chunks`` (cost of the chunk, not of the sweep; see
        :mod:`glider_casadi.design.chunk_log`), the NetCDF file rewritten every
        CHECKPOINT_INTERVAL_S at most and at the end (the log then removed). ``resume=True``
        continues from both without recomputing a finished chunk (two of them, at random, are
        recomputed to check the files).
    solve : optional ``solve(model, p=..., warm_start=..., **targets) -> TrimPoint``.
    p : base parameter vector (default ``model.p``); chunk_size : points per warm-start chain.
    command : what ran the sweep, for the provenance attributes (``command``, and ``history``
        in the checkpoint file); default the Python function.

    Failed points are NaN, with a code in the ``failure`` variable (0 where solved) and the
    reason in the ``failure_message`` table (:func:`failure_messages` gives every point's);
    nothing raises mid-sweep. The Dataset follows CF-1.10 (units in UDUNITS-2 spelling, long
    names, the package version and git commit); a checkpoint file also records its creation time
    and history, and keeps the per-chunk flags ``chunk_done`` only until the sweep is finished.
    """
    spec = make_spec(model, grid, operating_point, metrics, solve, p, chunk_size)
    if not (isinstance(workers, int) and workers >= 1):
        raise ModelError(f"workers must be a positive integer, got {workers!r}")
    if client is not None and workers != 1:
        raise ModelError("give workers (forked processes) or client (Dask), not both")
    cpus = available_cpus()
    if workers > cpus:
        warnings.warn(
            f"workers={workers} is more than the {cpus} CPUs this process may use: capped at {cpus}",
            RuntimeWarning,
            stacklevel=2,
        )
        workers = cpus
    metric_objs = resolve_metrics(model, spec.kind, spec.metrics)
    if spec.n_points * max(1, len(metric_objs)) > MAX_SWEEP_VALUES:
        raise ModelError(
            f"this sweep has {spec.n_points:,} points x {len(metric_objs)} metrics, above the limit of "
            f"{MAX_SWEEP_VALUES:,} values held in memory: split the grid"
        )
    values = np.full((spec.n_points, len(metric_objs)), np.nan)
    failures = np.full(spec.n_points, "", dtype=object)
    done = np.zeros(spec.n_chunks, dtype=bool)
    command = command or PYTHON_COMMAND
    path = None if checkpoint is None else Path(checkpoint)
    provenance = {"date_created": utc_now(), "history": history_line(command)}
    log_file = None if path is None else chunk_log_path(path)
    if path is not None and log_file is not None:
        if (path.exists() or log_file.exists()) and not resume:
            raise ModelError(f"checkpoint {str(path)!r} exists: pass resume=True to continue it, or remove it")
        if path.exists():
            earlier = load_checkpoint(path, spec, values, failures, done)
            provenance = {
                "date_created": earlier["date_created"] or provenance["date_created"],
                "history": "\n".join(h for h in (earlier["history"], history_line(command, resumed=True)) if h),
            }
        if log_file.exists() or log_file.is_symlink():
            replay_chunk_log(log_file, spec, values, failures, done)
        if done.any():
            _recheck_sample(model, spec, path, values, failures, done)
    elif resume:
        raise ModelError("resume=True needs checkpoint= the file of the interrupted sweep")
    todo = [k for k in range(spec.n_chunks) if not done[k]]
    bar = _progress_bar(progress, spec, done)
    chunk_log = ChunkLog(log_file, spec) if log_file is not None and todo else None

    def write() -> None:
        assert path is not None
        finished = bool(done.all())  # a finished file keeps no internal variables
        ds = sweep_dataset(model, spec, metric_objs, values, failures, None if finished else done, command)
        write_sweep(path, ds.assign_attrs(checkpoint_digest=checkpoint_digest(values, failures, done)), **provenance)

    writes = {"last": time.monotonic(), "interval": CHECKPOINT_INTERVAL_S, "count": 0}

    def record(result) -> None:
        k, chunk_values, chunk_failures = result
        rows = spec.chunk(k)
        values[rows.start : rows.stop] = chunk_values
        failures[rows.start : rows.stop] = chunk_failures
        done[k] = True
        if chunk_log is not None:
            chunk_log.append(k, chunk_values, chunk_failures)
        if bar is not None:
            bar.update(len(rows))
        if path is not None and time.monotonic() - writes["last"] >= writes["interval"]:
            t0 = time.monotonic()
            write()
            writes["count"] += 1
            # large sweeps spend at most 1/CHECKPOINT_COST_FACTOR of their time writing (timed
            # from the second write: the first one also loads the NetCDF libraries)
            took = time.monotonic() - t0 if writes["count"] > 1 else 0.0
            writes.update(last=time.monotonic(), interval=max(CHECKPOINT_INTERVAL_S, CHECKPOINT_COST_FACTOR * took))

    try:
        if client is not None:  # (the spec shipped once per worker, chunks grouped into measured tasks)
            from glider_casadi.design.sweep_dask import run_dask

            run_dask(client, spec, todo, record, functools.partial(_remote_chunk, metrics=metric_objs))
        elif workers > 1 and len(todo) > 1:
            _run_forked(model, spec, todo, min(workers, len(todo)), record)
        else:
            for k in todo:
                record(solve_chunk(model, spec, k))
    finally:
        if bar is not None:
            bar.close()
        if chunk_log is not None:
            chunk_log.close()
        if path is not None and todo:
            write()
        if log_file is not None and done.all():
            log_file.unlink(missing_ok=True)  # (the finished file holds every chunk)
    return sweep_dataset(model, spec, metric_objs, values, failures, None, command)


RECHECKED_CHUNKS = 2  # finished chunks of a resumed checkpoint recomputed and compared
RECHECK_RTOL = 1e-9  # relative agreement asked of them (compiled and interpreted kernels differ by ~1e-13)


def _recheck_sample(model: GliderModel, spec: SweepSpec, path: Path, values, failures, done) -> None:
    """Recompute RECHECKED_CHUNKS finished chunks of a resumed checkpoint, picked at random (so a
    forger cannot know which), and refuse the file unless they agree: values to RECHECK_RTOL (NaN
    where NaN), failed where failed."""
    finished = np.flatnonzero(done)
    if finished.size == 0:
        return
    rng = np.random.default_rng(int.from_bytes(os.urandom(8), "little"))
    for k in rng.choice(finished, min(RECHECKED_CHUNKS, finished.size), replace=False):
        _, fresh, fresh_failures = solve_chunk(model, spec, int(k))
        rows = spec.chunk(int(k))
        stored, stored_failures = values[rows.start : rows.stop], failures[rows.start : rows.stop]
        same_nan = np.array_equal(np.isnan(fresh), np.isnan(stored))
        close = np.allclose(fresh, stored, rtol=RECHECK_RTOL, atol=1e-12, equal_nan=True)
        same_failed = [bool(m) for m in fresh_failures] == [bool(m) for m in stored_failures]
        if not (same_nan and close and same_failed):
            raise ModelError(
                f"checkpoint {str(path)!r}: chunk {int(k)} recomputed does not match the stored values or failures "
                "(the file was altered or written by other code); remove it and run the sweep again"
            )


def _run_forked(model: GliderModel, spec: SweepSpec, todo: list[int], workers: int, record) -> None:
    """Chunks on ``workers`` forked processes that inherit the model. Sweeps with the built-in
    solvers keep the pool for the next sweep of the same model (see ``_worker_pool``); a custom
    ``solve`` gets a pool of its own, forked now, so it sees everything defined until this call."""
    reusable = spec.solve is None
    pool = _worker_pool(model, workers) if reusable else _new_pool(model, workers)
    try:
        try:
            futures = [pool.submit(_forked_chunk, spec, k) for k in todo]
        except BrokenProcessPool:  # a worker of the kept pool died while idle: fork afresh once
            _close_pool(model)
            pool = _worker_pool(model, workers)
            futures = [pool.submit(_forked_chunk, spec, k) for k in todo]
        try:
            for future in as_completed(futures):
                record(future.result())
        except BaseException:
            for future in futures:
                future.cancel()
            _close_pool(model)  # a crashed or interrupted pool is not reused
            raise
    finally:
        if not reusable:
            pool.shutdown(wait=True, cancel_futures=True)


# forked worker pools by model: forking and warming up two workers costs about as much as 300
# grid points, so repeated sweeps of one model (design loops, benchmarks) reuse them while what
# the workers inherited still holds (the same model and metric registry); a pool ends with its
# model, with another worker count or registry, after a failure, or at exit
_POOLS: dict[int, tuple[weakref.ref, int, tuple, ProcessPoolExecutor]] = {}
_POOL_MODELS: weakref.WeakValueDictionary[int, GliderModel] = weakref.WeakValueDictionary()


def _new_pool(model: GliderModel, workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes forked (at the first task) from this process."""
    if "fork" not in _start_methods():
        raise ModelError("workers > 1 needs the 'fork' start method (Linux/macOS)")
    _POOL_MODELS[id(model)] = model  # weakly: a pool does not keep its model alive
    return ProcessPoolExecutor(
        max_workers=workers, mp_context=get_context("fork"), initializer=_fork_init, initargs=(id(model),)
    )


def _worker_pool(model: GliderModel, workers: int) -> ProcessPoolExecutor:
    """The kept pool of ``workers`` processes for ``model`` (forked on first use)."""
    state = registry_state()
    entry = _POOLS.get(id(model))
    if entry is not None and entry[0]() is model and entry[1] == workers and entry[2] == state:
        return entry[3]
    _close_pool(model)
    pool = _new_pool(model, workers)
    _POOLS[id(model)] = (weakref.ref(model), workers, state, pool)
    weakref.finalize(model, _close_key, id(model), pool)
    return pool


def _close_pool(model: GliderModel) -> None:
    entry = _POOLS.pop(id(model), None)
    if entry is not None:
        entry[3].shutdown(wait=False, cancel_futures=True)


def _close_key(key: int, pool: ProcessPoolExecutor) -> None:
    if key in _POOLS and _POOLS[key][3] is pool:
        del _POOLS[key]
    pool.shutdown(wait=False, cancel_futures=True)


@atexit.register
def _close_all_pools() -> None:
    for entry in list(_POOLS.values()):
        entry[3].shutdown(wait=True, cancel_futures=True)
    _POOLS.clear()


def _start_methods() -> list[str]:
    import multiprocessing

    return multiprocessing.get_all_start_methods()


def _progress_bar(progress: bool, spec: SweepSpec, done: np.ndarray):
    if not progress or spec.n_points < PROGRESS_MIN_POINTS:
        return None
    from glider_casadi.progress import progress as reporter  # tqdm on a terminal, log lines elsewhere

    finished = sum(len(spec.chunk(k)) for k in np.where(done)[0])
    return reporter(spec.n_points, "sweep", unit="pt", initial=finished)


__all__ = [
    "sweep",
    "solve_chunk",
    "open_sweep",
    "failure_messages",
    "failure_mask",
    "SweepSpec",
    "OPERATING_QUANTITIES",
    "OPERATING_OPTIONS",
]
