"""A sweep as data: the gridded ``xarray.Dataset`` with CF-1.10 attributes, its failures as
codes plus a message table, provenance, atomic checkpoint writes, resuming and reading.

Failures are stored CF style as an integer code per point (``failure``, 0 where the point was
solved) and a table of the distinct reasons along the ``failure_kind`` dimension
(``failure_message``, entry 0 empty), so their size does not grow with the longest message
times the number of points. Codes are numbered in the order of the flattened grid, so a sweep's
codes do not depend on how many processes ran it or whether it was resumed.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from glider_casadi.arguments import path_argument
from glider_casadi.design.metrics import Metric
from glider_casadi.design.sweep_spec import OPERATING_DESCRIPTIONS, OPERATING_QUANTITIES, SweepSpec
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import ModelError
from glider_casadi.io import git_commit, udunits, utc_now, vehicle_hash
from glider_casadi.parameters import parameter_unit

if TYPE_CHECKING:
    import xarray as xr

CONVENTIONS = "CF-1.10"
FAILURE_KIND = "failure_kind"  # the dimension of the message table
INTERNAL_VARIABLES = ("chunk_done",)  # kept in a checkpoint while the sweep runs, not in a finished file
PYTHON_COMMAND = "glider_casadi.design.sweep.sweep (Python)"


# ----------------------------------------------------------------------------- failures
def encode_failures(messages: Sequence[str] | np.ndarray) -> tuple[np.ndarray, list[str]]:
    """(codes, table) of per-point failure messages ("" where solved): ``codes[i]`` (int32) is 0
    for a solved point, else the index of its message in ``table``; ``table[0] == ""`` and the
    other messages follow in the order they first occur."""
    flat = np.asarray(messages, dtype=object).reshape(-1)
    codes = np.zeros(flat.size, dtype=np.int32)
    failed = np.flatnonzero(flat != "")
    index = {"": 0}  # message -> code, in the order of first occurrence
    codes[failed] = [index.setdefault(str(m), len(index)) for m in flat[failed].tolist()]
    return codes, list(index)


def failure_messages(ds: xr.Dataset) -> np.ndarray:
    """The failure message of every point of a sweep (``""`` where it was solved), an object
    array shaped like the grid; reads the codes and message table of this package's sweeps (and
    the string ``failure`` variable of files written before them)."""
    failure = ds["failure"]
    if failure.dtype.kind in "USO":  # a file from before the failure codes
        return np.asarray(failure.values, dtype=object).astype(str).astype(object)
    table = (
        np.asarray(ds["failure_message"].values, dtype=object) if "failure_message" in ds else np.array([""], object)
    )
    codes = np.asarray(failure.values)
    if codes.size and (codes.min() < 0 or codes.max() >= table.size):
        raise ModelError(
            f"the failure codes of this sweep range over [{codes.min()}, {codes.max()}], but its message "
            f"table has {table.size} entries"
        )
    return table[codes]


def failure_mask(ds: xr.Dataset) -> xr.DataArray:
    """True where a point of the sweep failed (on the grid's dimensions)."""
    failure = ds["failure"]
    if failure.dtype.kind in "USO":
        return failure.astype(str) != ""
    return failure != 0


def failure_counts(ds: xr.Dataset) -> dict[str, int]:
    """Failed points by error class (the text before the first ':' of each message), most
    frequent first."""
    messages = ds["failure_message"].values if "failure_message" in ds else None
    if messages is None:  # string failures: count them directly
        flat = failure_messages(ds).reshape(-1)
        messages, codes = np.unique(flat, return_inverse=True)
    else:
        codes = np.asarray(ds["failure"].values).reshape(-1)
    counts = np.bincount(codes, minlength=len(messages))
    out: dict[str, int] = {}
    for message, count in zip(messages, counts, strict=True):
        if message and count:
            kind = str(message).partition(":")[0].strip() or "failure"
            out[kind] = out.get(kind, 0) + int(count)
    return dict(sorted(out.items(), key=lambda item: -item[1]))


# ----------------------------------------------------------------------------- units and names
def coordinate_unit(name: str, kind: str) -> str:
    """The UDUNITS-2 unit of a grid coordinate (operating-point quantity or vehicle parameter)."""
    if name in OPERATING_QUANTITIES[kind]:
        return udunits(OPERATING_QUANTITIES[kind][name])
    unit = parameter_unit(name)
    block = re.findall(r"\[(\d+)\]", name)
    if unit == "kg, kg m, kg m^2" and len(block) == 2:  # the 6x6 added mass: by block
        rows = sum(int(i) >= 3 for i in block)
        return ("kg", "kg m", "kg m2")[rows]
    return udunits(unit)


def metric_unit(metric: Metric) -> str:
    """The UDUNITS-2 unit of a metric (its registry unit, respelled)."""
    try:
        return udunits(metric.unit)
    except ValueError:
        raise ModelError(
            f"metric {metric.name!r} has the unit {metric.unit!r}, which cannot be written as a UDUNITS-2 "
            "unit (use products, one '/', powers as m^2: e.g. 'kg m^2', 'm/s', '1/s', '-')"
        ) from None


def source() -> dict[str, str]:
    """The package version and, inside a git checkout, the commit (``"unknown"`` outside one)."""
    package = sys.modules.get("glider_casadi")  # (imported before any of its modules; no import circle)
    version = str(getattr(package, "__version__", "unknown"))
    return {"glider_casadi_version": version, "git_commit": git_commit() or "unknown"}


# ----------------------------------------------------------------------------- the Dataset
def sweep_dataset(
    model: GliderModel,
    spec: SweepSpec,
    metrics: tuple[Metric, ...],
    values: np.ndarray,
    failures: np.ndarray,
    done: np.ndarray | None = None,
    command: str | None = None,
) -> xr.Dataset:
    """The gridded Dataset of a sweep (CF-1.10: units, long names, provenance); with ``done``
    (a checkpoint) also the per-chunk completion flags ``chunk_done``. Time-stamped provenance
    (``date_created``, ``history``) is added when written (:func:`write_sweep`), so equal sweeps
    give identical Datasets."""
    import xarray as xr

    dims = spec.dims  # the grid names, or ("point",) for a point list
    coords = {}
    for n, v, i in zip(spec.names, spec.values, spec.param_index, strict=True):
        operating = i < 0
        coords[n] = (
            spec.dims[0] if spec.points else n,
            np.array(v),
            {
                "long_name": OPERATING_DESCRIPTIONS.get(n, n) if operating else f"vehicle parameter {n}",
                "units": coordinate_unit(n, spec.kind),
                "description": "operating-point quantity" if operating else "vehicle parameter",
            },
        )
    data: dict[str, Any] = {
        m.name: (
            dims,
            values[:, j].reshape(spec.shape),
            {"long_name": m.description, "units": metric_unit(m), "description": m.description},
        )
        for j, m in enumerate(metrics)
    }
    codes, table = encode_failures(failures)
    data["failure"] = (
        dims,
        codes.reshape(spec.shape),
        {
            "long_name": "failure code of the point: 0 where it was solved, else the index of its reason in "
            "failure_message",
            "units": "1",
            "description": "0 where the point succeeded; k > 0: the error and its reason are failure_message[k]",
        },
    )
    data["failure_message"] = (
        (FAILURE_KIND,),
        np.array(table, dtype=object),
        {"long_name": "reasons of the failed points by failure code (entry 0 empty: solved)"},
    )
    base_p = np.array(spec.base_p)
    vehicle = model.describe_vehicle(base_p)
    attrs = {
        "Conventions": CONVENTIONS,
        "title": f"glider_casadi {spec.kind} sweep of {vehicle}",
        "source": "glider_casadi {glider_casadi_version} (git commit {git_commit})".format(**source()),
        **source(),
        "command": command or PYTHON_COMMAND,
        "vehicle": vehicle,
        "vehicle_toml": spec.vehicle_toml,
        "vehicle_sha256": vehicle_hash(spec.vehicle_toml),
        "base_parameters_changed": json.dumps(model.changed_parameters(base_p)),
        "kind": spec.kind,
        "operating_point": json.dumps({"kind": spec.kind, **{k: v for k, v in spec.operating_point}}),
        "operating_point_units": json.dumps(
            {k: udunits(OPERATING_QUANTITIES[spec.kind].get(k, "-")) for k, _ in spec.operating_point}
        ),
        "metrics": json.dumps(list(spec.metrics)),
        "chunk_size": spec.chunk_size,
        "solve": getattr(spec.solve, "__qualname__", "default"),
        "fingerprint": spec.fingerprint(),
        "n_failed": int(np.count_nonzero(codes)),
    }
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    for name in spec.names:  # CF: no fill value on coordinates
        ds[name].encoding["_FillValue"] = None
    ds["failure_message"].encoding["dtype"] = str  # variable-length strings, not a char array
    if done is not None:
        ds["chunk_done"] = (
            "chunk",
            done.astype(np.int8),
            {"long_name": "1 where the chunk of points is finished (checkpoint only)", "units": "1"},
        )
    return ds


def history_line(command: str, resumed: bool = False) -> str:
    """One line of the CF ``history`` attribute: the UTC time, what ran, the package version and
    commit."""
    info = source()
    what = f"{command} (resumed)" if resumed else command
    return f"{utc_now()} {what} [glider_casadi {info['glider_casadi_version']}, git {info['git_commit']}]"


CF_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")  # CF-1.10 section 2.3: letters, digits, underscores


def cf_named(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with every variable and dimension name that CF does not allow (the dotted and
    bracketed names of parameters and metrics, e.g. ``wing.root_chord``, ``lqr_gain[elevator,theta]``)
    renamed to one it allows (``wing_root_chord``), the original kept in the attribute
    ``glider_casadi_name`` (:func:`own_named` undoes it)."""
    taken = set(map(str, ds.variables)) | set(map(str, ds.dims))
    renames: dict[str, str] = {}
    for name in sorted(taken):
        if CF_NAME.match(name):
            continue
        base = re.sub(r"[^A-Za-z0-9_]+", "_", name).strip("_") or "variable"
        base = base if base[0].isalpha() else f"v_{base}"
        new, k = base, 1
        while new in taken or new in renames.values():
            k += 1
            new = f"{base}_{k}"
        renames[name] = new
    if not renames:
        return ds
    out = ds.rename(renames)
    for old, new in renames.items():
        if new in out.variables:
            out[new].attrs["glider_casadi_name"] = old
    return out


def own_named(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with the names :func:`cf_named` changed given back (from ``glider_casadi_name``)."""
    renames = {
        str(n): str(v.attrs["glider_casadi_name"]) for n, v in ds.variables.items() if "glider_casadi_name" in v.attrs
    }
    if not renames:
        return ds
    out = ds.rename(renames)
    for name in renames.values():
        out[name].attrs.pop("glider_casadi_name", None)
    return out


def write_sweep(path: str | Path, ds: xr.Dataset, date_created: str, history: str) -> None:
    """Write a sweep atomically (temporary file, then rename), so a kill never leaves a torn
    file, with the time-stamped provenance ``date_created`` and ``history``. The temporary file
    lives in a folder created for it (``mkdtemp``: a new name, mode 0700, beside ``path``), so no
    file or symlink planted beforehand is followed or overwritten; the rename replaces ``path``
    itself, never the target of a symlink there."""
    path = Path(path)
    try:
        folder = tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent)
    except OSError as exc:
        raise ModelError(f"cannot write the sweep file {str(path)!r}: {exc}") from None
    tmp = Path(folder) / "sweep.nc"
    try:
        cf_named(ds.assign_attrs(date_created=date_created, history=history)).to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
        os.rmdir(folder)


def load_checkpoint(path: Path, spec: SweepSpec, values, failures, done) -> dict[str, str]:
    """Fill ``values``, ``failures`` and ``done`` from the checkpoint of the same sweep (a
    finished file counts every chunk done); returns its ``date_created`` and ``history``."""
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="netcdf4") as opened:
            ds = own_named(opened.load())
    except (OSError, ValueError) as exc:
        raise ModelError(f"checkpoint {str(path)!r} cannot be read as NetCDF: {exc}") from None
    if ds.attrs.get("fingerprint") != spec.fingerprint():
        raise ModelError(
            f"checkpoint {str(path)!r} was written by a different sweep (vehicle, grid, operating "
            "point, metrics or chunk size differ); remove it or use another path"
        )
    try:
        if "chunk_done" in ds:
            done[:] = ds["chunk_done"].values.astype(bool)
        else:
            done[:] = True  # a finished sweep
        for j, name in enumerate(spec.metrics):
            values[:, j] = ds[name].values.reshape(-1)
        failures[:] = failure_messages(ds).reshape(-1)
    except (KeyError, ValueError, TypeError, IndexError) as exc:
        raise ModelError(f"checkpoint {str(path)!r} does not hold this sweep's variables: {exc}") from None
    digest = ds.attrs.get("checkpoint_digest")
    if digest is not None and digest != checkpoint_digest(values, failures, done):
        raise ModelError(
            f"checkpoint {str(path)!r} was altered after it was written (its values, failures or chunk flags do "
            "not match its digest); remove it and run the sweep again"
        )
    if np.isinf(values).any():
        raise ModelError(f"checkpoint {str(path)!r} holds infinite values, which no sweep writes; remove it")
    return {"date_created": str(ds.attrs.get("date_created", "")), "history": str(ds.attrs.get("history", ""))}


def checkpoint_digest(values: np.ndarray, failures: np.ndarray, done: np.ndarray) -> str:
    """SHA-256 of a sweep's values (NaN canonical), failure messages and chunk flags, stored in a
    checkpoint and checked when it is resumed (against accidents and edits of the numbers; a
    deliberate forger could recompute it, which the recomputed sample of :func:`sweep` catches)."""
    h = hashlib.sha256()
    v = np.ascontiguousarray(values, dtype=np.float64)
    h.update(np.where(np.isnan(v), np.nan, v).tobytes())
    h.update("\0".join(str(m) for m in np.asarray(failures).reshape(-1)).encode("utf-8", "surrogatepass"))
    h.update(np.asarray(done, dtype=np.uint8).tobytes())
    return h.hexdigest()


def open_sweep(path: str | Path) -> xr.Dataset:
    """Open a sweep written by ``sweep(..., checkpoint=...)`` or the CLI (loaded into memory);
    :func:`failure_messages` gives each point's reason.

    path: a NetCDF file written by :func:`sweep`."""
    import xarray as xr

    path = path_argument(path, "sweep file")
    if not path.exists():
        raise ModelError(f"sweep file {str(path)!r} does not exist")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return own_named(ds.load())
    except (OSError, ValueError) as exc:
        raise ModelError(f"{str(path)!r} cannot be read as a NetCDF sweep: {exc}") from None


__all__ = [
    "encode_failures",
    "failure_counts",
    "failure_mask",
    "failure_messages",
    "open_sweep",
    "sweep_dataset",
    "write_sweep",
]
