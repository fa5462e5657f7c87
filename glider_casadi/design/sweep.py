"""Design sweeps: trims over a Cartesian grid of vehicle parameters and operating-point
quantities, as a labelled ``xarray.Dataset``.

The flattened grid (last name fastest) is cut into fixed chunks of ``chunk_size`` points; each
chunk is one warm-start chain that starts cold. The chunk is the unit of work, of parallelism
(``workers`` forked processes or a Dask cluster) and of checkpointing, so serial, parallel,
distributed and resumed sweeps compute exactly the same numbers.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import math
import os
import threading
import time
import weakref
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from functools import lru_cache
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from glider_casadi.design.metrics import Metric, evaluate_metrics, registry_state, resolve_metrics
from glider_casadi.dynamics import GliderModel, build_model, synchronized
from glider_casadi.errors import GliderError, ModelError
from glider_casadi.parameters import parameter_unit
from glider_casadi.trim import TrimPoint, solve_steady_glide, solve_steady_spiral
from glider_casadi.trim.batch import solve_glide_batch
from glider_casadi.trim.request import glide_request
from glider_casadi.vehicles import dumps_vehicle, loads_vehicle

if TYPE_CHECKING:
    import xarray as xr
    from distributed import Client

    from glider_casadi.trim.request import GlideRequest

DEFAULT_CHUNK = 64
PROGRESS_MIN_POINTS = 50
CHECKPOINT_INTERVAL_S = 1.0
# operating-point quantities a grid or operating_point may hold, by kind (SI, radians)
OPERATING_QUANTITIES = {
    "glide": {
        "flight_path_angle": "rad",
        "speed": "m/s",
        "pitch": "rad",
        "net_buoyancy": "kg",
        "movable_mass_x": "m",
        "elevator": "rad",
    },
    "spiral": {
        "flight_path_angle": "rad",
        "speed": "m/s",
        "net_buoyancy": "kg",
        "movable_mass_x": "m",
        "roll_mass_angle": "rad",
        "rudder": "rad",
        "elevator": "rad",
        "turn_radius": "m",
        "yaw_rate": "rad/s",
        "bank_angle": "rad",
    },
}
OPERATING_OPTIONS = {"glide": ("free", "moment_balance"), "spiral": ("direction", "free")}
SOLVERS = {"glide": solve_steady_glide, "spiral": solve_steady_spiral}

Solver = Callable[..., TrimPoint]


@dataclass(frozen=True)
class SweepSpec:
    """Everything a worker needs to solve chunks (picklable but for a custom ``solve``).

    vehicle_toml, symbolic, viscous rebuild the model; base_p the parameters not swept;
    names/values the grid; param_index the p entry of each grid name (-1 for operating-point
    names); operating_point the fixed targets/controls; metrics by name; chunk_size points.
    """

    vehicle_toml: str
    symbolic: str
    viscous: bool
    compiled: bool | str
    base_p: tuple[float, ...]
    names: tuple[str, ...]
    values: tuple[tuple[float, ...], ...]
    param_index: tuple[int, ...]
    kind: str
    operating_point: tuple[tuple[str, Any], ...]
    metrics: tuple[str, ...]
    chunk_size: int
    solve: Solver | None = field(default=None, compare=False)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.values)

    @property
    def n_points(self) -> int:
        return int(np.prod(self.shape))

    @property
    def n_chunks(self) -> int:
        return -(-self.n_points // self.chunk_size)

    def chunk(self, k: int) -> range:
        return range(k * self.chunk_size, min((k + 1) * self.chunk_size, self.n_points))

    def fingerprint(self) -> str:
        """Hash of the sweep definition: a checkpoint resumes only the sweep that wrote it."""
        data = [
            self.vehicle_toml,
            self.symbolic,
            self.viscous,
            self.compiled,
            self.base_p,
            self.names,
            self.values,
            self.kind,
            [(k, repr(v)) for k, v in self.operating_point],
            self.metrics,
            self.chunk_size,
            getattr(self.solve, "__qualname__", None),
        ]
        return hashlib.sha256(json.dumps(data).encode()).hexdigest()


# ----------------------------------------------------------------------------- solving one chunk
@synchronized
def solve_chunk(model: GliderModel, spec: SweepSpec, k: int) -> tuple[int, np.ndarray, list[str]]:
    """Solve chunk ``k`` as one warm-start chain: (k, values (n x n_metrics), failure messages)."""
    indices = spec.chunk(k)
    base_p = np.array(spec.base_p)
    metrics = resolve_metrics(model, spec.kind, spec.metrics)
    solve = spec.solve or SOLVERS[spec.kind]
    op = dict(spec.operating_point)
    points = []
    for flat in indices:
        position = np.unravel_index(flat, spec.shape)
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
    """One verified trim, warm-started and retried cold; (trim, "") or (None, reason)."""
    try:
        model.vehicle_at(p)  # the grid point must be a valid vehicle
        try:
            trim = solve(model, p=p, warm_start=warm, **targets)
        except GliderError:
            if warm is None:
                raise
            trim = solve(model, p=p, warm_start=None, **targets)  # the cold failure names the reason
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


def _remote_chunk(spec: SweepSpec, k: int):
    """Dask task: solve chunk k on the worker's cached model."""
    return solve_chunk(_worker_model(spec.vehicle_toml, spec.symbolic, spec.viscous, spec.compiled), spec, k)


_FORKED: dict[str, Any] = {}  # the parent's model, inherited by forked workers (set in each child only)


def _fork_init(key: int) -> None:
    """Worker start-up: the model the pool was forked for (inherited, looked up by its key)."""
    model = _POOL_MODELS[key]
    model.lock = threading.RLock()  # a lock held by another thread at fork time would never be released here
    _FORKED["model"] = model


def _forked_chunk(spec: SweepSpec, k: int):
    return solve_chunk(_FORKED["model"], spec, k)


# ----------------------------------------------------------------------------- the sweep
def sweep(
    model: GliderModel,
    grid: Mapping[str, Sequence[float] | np.ndarray],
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
) -> xr.Dataset:
    """Trims and metrics over the Cartesian product of ``grid`` as an ``xarray.Dataset``.

    Parameters
    ----------
    grid : {name: 1-D values}
        Dotted vehicle parameters (``wing.root_chord`` [m], ``wing.taper`` ...) and operating-point
        quantities (``flight_path_angle`` [rad], ``speed``, ``net_buoyancy``, ``movable_mass_x``,
        ``roll_mass_angle``, ``rudder``, ``turn_radius`` ...). One dimension per name, in order.
    operating_point : dict
        ``{"kind": "glide" | "spiral", ...}`` with the fixed targets and controls of
        :func:`solve_steady_glide` / :func:`solve_steady_spiral` (SI, radians; ``free`` and
        ``direction`` too).
    metrics : names from :mod:`glider_casadi.design.metrics` (default: every trim quantity,
        control, glide performance, surface sizes, slowest mode, and G_H, G_V for glides).
    workers : forked processes (each solving whole chunks); ``client``: a
        ``dask.distributed.Client`` instead (models rebuilt once per worker).
    checkpoint, resume : NetCDF file written as chunks finish; ``resume=True`` continues it
        without recomputing a finished chunk.
    solve : optional ``solve(model, p=..., warm_start=..., **targets) -> TrimPoint``.
    p : base parameter vector (default ``model.p``); chunk_size : points per warm-start chain.

    Failed points are NaN with the reason in the ``failure`` variable; nothing raises mid-sweep.
    """
    spec = _make_spec(model, grid, operating_point, metrics, solve, p, chunk_size)
    if not (isinstance(workers, int) and workers >= 1):
        raise ModelError(f"workers must be a positive integer, got {workers!r}")
    if client is not None and workers != 1:
        raise ModelError("give workers (forked processes) or client (Dask), not both")
    metric_objs = resolve_metrics(model, spec.kind, spec.metrics)
    values = np.full((spec.n_points, len(metric_objs)), np.nan)
    failures = np.full(spec.n_points, "", dtype=object)
    done = np.zeros(spec.n_chunks, dtype=bool)
    path = None if checkpoint is None else Path(checkpoint)
    if path is not None:
        if path.exists() and not resume:
            raise ModelError(f"checkpoint {str(path)!r} exists: pass resume=True to continue it, or remove it")
        if path.exists():
            _load_checkpoint(path, spec, values, failures, done)
    elif resume:
        raise ModelError("resume=True needs checkpoint= the file of the interrupted sweep")
    todo = [k for k in range(spec.n_chunks) if not done[k]]
    bar = _progress_bar(progress, spec, done)
    last_write = [time.monotonic()]

    def record(result) -> None:
        k, chunk_values, chunk_failures = result
        rows = spec.chunk(k)
        values[rows.start : rows.stop] = chunk_values
        failures[rows.start : rows.stop] = chunk_failures
        done[k] = True
        if bar is not None:
            bar.update(len(rows))
        if path is not None and time.monotonic() - last_write[0] >= CHECKPOINT_INTERVAL_S:
            _write(path, _dataset(model, spec, metric_objs, values, failures, done))
            last_write[0] = time.monotonic()

    try:
        if client is not None:
            _run_dask(client, spec, todo, record)
        elif workers > 1 and len(todo) > 1:
            _run_forked(model, spec, todo, workers, record)
        else:
            for k in todo:
                record(solve_chunk(model, spec, k))
    finally:
        if bar is not None:
            bar.close()
        if path is not None and todo:
            _write(path, _dataset(model, spec, metric_objs, values, failures, done))
    return _dataset(model, spec, metric_objs, values, failures, None)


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


def _run_dask(client, spec: SweepSpec, todo: list[int], record) -> None:
    """Chunks as Dask tasks; a lost worker's chunks are recomputed by the scheduler."""
    try:
        from distributed import as_completed as dask_completed
    except ImportError:
        raise ModelError("client= needs dask.distributed: pip install 'glider_casadi[dask]'") from None
    futures = [
        client.submit(_remote_chunk, spec, k, key=f"glider-sweep-{spec.fingerprint()[:16]}-{k}", pure=True)
        for k in todo
    ]
    try:
        for future in dask_completed(futures):
            record(future.result())
    except BaseException:
        client.cancel(futures)
        raise


def _progress_bar(progress: bool, spec: SweepSpec, done: np.ndarray):
    if not progress or spec.n_points < PROGRESS_MIN_POINTS:
        return None
    from tqdm.auto import tqdm

    finished = sum(len(spec.chunk(k)) for k in np.where(done)[0])
    return tqdm(total=spec.n_points, initial=finished, unit="pt", desc="sweep", leave=False)


# ----------------------------------------------------------------------------- validation
def _make_spec(model, grid, operating_point, metrics, solve, p, chunk_size) -> SweepSpec:
    if not isinstance(model, GliderModel):
        raise ModelError(f"sweep needs a GliderModel (build_model(vehicle)), got {type(model).__name__}")
    if not isinstance(grid, Mapping) or not grid:
        raise ModelError("grid must map at least one name to 1-D values, e.g. {'wing.taper': [0.5, 1.0]}")
    op = dict(operating_point or {})
    kind = op.pop("kind", None)
    if kind not in OPERATING_QUANTITIES:
        raise ModelError(f"operating_point must give kind 'glide' or 'spiral', got {kind!r}")
    allowed = set(OPERATING_QUANTITIES[kind]) | set(OPERATING_OPTIONS[kind])
    for key, value in op.items():
        if key not in allowed:
            raise ModelError(f"operating_point of a {kind} takes {sorted(allowed)}, got {key!r}")
        if key == "moment_balance" and not isinstance(value, bool):
            raise ModelError(f"operating_point moment_balance must be True or False, got {value!r}")
        if key == "direction" and value not in (1, -1):
            raise ModelError(f"operating_point direction must be +1 (starboard) or -1 (port), got {value!r}")
        if key == "free" and not (isinstance(value, (tuple, list)) and all(isinstance(n, str) for n in value)):
            raise ModelError(f"operating_point free must be a tuple of control names, got {value!r}")
        if key in OPERATING_QUANTITIES[kind] and not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise ModelError(f"operating_point {key} must be a finite number (SI, rad), got {value!r}")
    names, values, index = [], [], []
    for name, raw in grid.items():
        try:
            arr = np.asarray(raw, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(f"grid values of {name!r} must be numbers, got {raw!r}") from None
        if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
            raise ModelError(f"grid values of {name!r} must be a non-empty 1-D array of finite numbers, got {raw!r}")
        if len(np.unique(arr)) != arr.size:
            raise ModelError(f"grid values of {name!r} must not repeat, got {arr.tolist()}")
        if name in OPERATING_QUANTITIES[kind]:
            if name in op:
                raise ModelError(f"{name!r} is both swept in grid and fixed in operating_point")
            index.append(-1)
        elif name in model.param_names:
            index.append(model.param_index(name))
        else:
            raise ModelError(
                f"grid name {name!r} is neither a parameter of the model (model.param_names) nor an "
                f"operating-point quantity of a {kind} ({sorted(OPERATING_QUANTITIES[kind])})"
            )
        names.append(name)
        values.append(tuple(float(v) for v in arr))
    metric_names = tuple(m.name for m in resolve_metrics(model, kind, metrics))
    clash = [n for n in metric_names if n in names]
    if clash and metrics is not None:
        raise ModelError(f"metrics {clash} are grid coordinates of this sweep already; drop them from metrics")
    metric_names = tuple(n for n in metric_names if n not in names)
    if not (isinstance(chunk_size, int) and chunk_size >= 1):
        raise ModelError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    base_p = model.check_p(p)
    return SweepSpec(
        dumps_vehicle(model.vehicle),
        model.symbolic,
        model.viscous,
        model.compiled,
        tuple(map(float, base_p)),
        tuple(names),
        tuple(values),
        tuple(index),
        kind,
        tuple(sorted(op.items())),
        metric_names,
        chunk_size,
        solve,
    )


# ----------------------------------------------------------------------------- Dataset and checkpoint
def _coordinate_unit(name: str, kind: str) -> str:
    return OPERATING_QUANTITIES[kind][name] if name in OPERATING_QUANTITIES[kind] else parameter_unit(name)


def _dataset(model: GliderModel, spec: SweepSpec, metrics: tuple[Metric, ...], values, failures, done):
    """The gridded Dataset; with ``done`` (a checkpoint) also the per-chunk completion flags."""
    import xarray as xr

    dims = spec.names
    coords = {
        n: (
            n,
            np.array(v),
            {
                "units": _coordinate_unit(n, spec.kind),
                "description": "operating-point quantity" if i < 0 else "vehicle parameter",
            },
        )
        for n, v, i in zip(spec.names, spec.values, spec.param_index, strict=True)
    }
    data = {
        m.name: (dims, values[:, j].reshape(spec.shape), {"units": m.unit, "description": m.description})
        for j, m in enumerate(metrics)
    }
    data["failure"] = (
        dims,
        np.array(failures, dtype=str).reshape(spec.shape),
        {"description": "empty where the point succeeded, else the error and its reason"},
    )
    base_p = np.array(spec.base_p)
    attrs = {
        "title": f"glider_casadi {spec.kind} sweep of {model.describe_vehicle(base_p)}",
        "vehicle": model.describe_vehicle(base_p),
        "vehicle_toml": spec.vehicle_toml,
        "base_parameters_changed": json.dumps(model.changed_parameters(base_p)),
        "kind": spec.kind,
        "operating_point": json.dumps({"kind": spec.kind, **{k: v for k, v in spec.operating_point}}),
        "operating_point_units": json.dumps(
            {k: OPERATING_QUANTITIES[spec.kind].get(k, "-") for k, _ in spec.operating_point}
        ),
        "metrics": json.dumps(list(spec.metrics)),
        "chunk_size": spec.chunk_size,
        "solve": getattr(spec.solve, "__qualname__", "default"),
        "fingerprint": spec.fingerprint(),
        "n_failed": int(sum(bool(f) for f in failures)),
    }
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    if done is not None:
        ds["chunk_done"] = ("chunk", done.astype(np.int8), {"description": "1 where the chunk is finished"})
    return ds


def _write(path: Path, ds) -> None:
    """Write atomically (temporary file, then rename), so a kill never leaves a torn file."""
    tmp = path.with_name(path.name + ".tmp")
    ds.to_netcdf(tmp, engine="netcdf4")
    os.replace(tmp, path)


def _load_checkpoint(path: Path, spec: SweepSpec, values, failures, done) -> None:
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds.load()
    except (OSError, ValueError) as exc:
        raise ModelError(f"checkpoint {str(path)!r} cannot be read as NetCDF: {exc}") from None
    if ds.attrs.get("fingerprint") != spec.fingerprint():
        raise ModelError(
            f"checkpoint {str(path)!r} was written by a different sweep (vehicle, grid, operating "
            "point, metrics or chunk size differ); remove it or use another path"
        )
    if "chunk_done" in ds:
        done[:] = ds["chunk_done"].values.astype(bool)
    else:
        done[:] = True  # a finished sweep
    for j, name in enumerate(spec.metrics):
        values[:, j] = ds[name].values.reshape(-1)
    failures[:] = ds["failure"].values.reshape(-1).astype(str)


def open_sweep(path: str | Path) -> xr.Dataset:
    """Open a sweep written by ``sweep(..., checkpoint=...)`` or the CLI (loaded into memory)."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise ModelError(f"sweep file {str(path)!r} does not exist")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise ModelError(f"{str(path)!r} cannot be read as a NetCDF sweep: {exc}") from None


__all__ = ["sweep", "solve_chunk", "open_sweep", "SweepSpec", "OPERATING_QUANTITIES"]
