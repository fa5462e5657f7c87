"""What a sweep is: the operating-point quantities a grid may hold, and the checked, picklable
:class:`SweepSpec` (vehicle, grid, operating point, metrics, chunking) that every worker solves
chunks of and that fingerprints a checkpoint.

A grid is a Cartesian product (a mapping name -> 1-D values, one dimension each) or a
:class:`PointList` (n points given coordinate by coordinate, one dimension ``point``), e.g. the
space-filling samples of :func:`glider_casadi.design.sampling.sample`."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from glider_casadi.design.metrics import resolve_metrics
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import ModelError
from glider_casadi.trim import TrimPoint
from glider_casadi.vehicles import dumps_vehicle

# operating-point quantities a grid or operating_point may hold, by kind (SI, radians), with
# their units and descriptions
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
OPERATING_DESCRIPTIONS = {
    "flight_path_angle": "flight-path angle, negative descending",
    "speed": "speed through the water",
    "pitch": "pitch angle",
    "net_buoyancy": "net buoyancy, positive heavy",
    "movable_mass_x": "sliding-mass x position in the body frame",
    "elevator": "elevator angle, positive nose-down",
    "roll_mass_angle": "roll-mass angle about the body x axis",
    "rudder": "rudder angle, positive nose-to-starboard",
    "turn_radius": "turning radius of the helix",
    "yaw_rate": "yaw rate about the vertical, positive turning to starboard",
    "bank_angle": "bank (roll) angle, positive starboard down",
}
OPERATING_OPTIONS = {"glide": ("free", "moment_balance"), "spiral": ("direction", "free")}

Solver = Callable[..., TrimPoint]
POINT_DIM = "point"  # the dimension of a point-list sweep


@dataclass(frozen=True)
class PointList:
    """n sweep points given coordinate by coordinate: ``columns`` {name: n values} (vehicle
    parameters and operating-point quantities as in a grid, SI, radians), every column of the
    same length; a sweep over it has the one dimension ``point`` with each name a coordinate
    along it. Values may repeat (e.g. the same wing at several speeds)."""

    columns: Mapping[str, Any]

    def __post_init__(self) -> None:
        if not isinstance(self.columns, Mapping) or not self.columns:
            raise ModelError("a PointList needs at least one column {name: values}")
        checked = {}
        for name, raw in self.columns.items():
            try:
                arr = np.asarray(raw, dtype=float)
            except (TypeError, ValueError):
                raise ModelError(f"point-list values of {name!r} must be numbers, got {raw!r}") from None
            if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
                raise ModelError(f"point-list values of {name!r} must be a non-empty 1-D array of finite numbers")
            checked[str(name)] = arr
        sizes = {n: a.size for n, a in checked.items()}
        if len(set(sizes.values())) != 1:
            raise ModelError(f"every point-list column must have the same length, got {sizes}")
        object.__setattr__(self, "columns", checked)

    def __len__(self) -> int:
        return next(iter(self.columns.values())).size

    def items(self):
        """(name, values) of each column, as a mapping's items."""
        return self.columns.items()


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
    points: bool = False  # a point list (one dimension "point"), not a Cartesian grid

    @property
    def shape(self) -> tuple[int, ...]:
        return (len(self.values[0]),) if self.points else tuple(len(v) for v in self.values)

    @property
    def dims(self) -> tuple[str, ...]:
        """The Dataset's dimensions: the grid names, or ``("point",)`` for a point list."""
        return (POINT_DIM,) if self.points else self.names

    def position(self, flat: int) -> tuple[int, ...]:
        """Index into each name's values of the flat point number ``flat``."""
        if self.points:
            return (int(flat),) * len(self.names)
        return tuple(int(i) for i in np.unravel_index(flat, self.shape))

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
        if self.points:  # (so a Cartesian sweep's fingerprint is what it always was)
            data.append(POINT_DIM)
        return hashlib.sha256(json.dumps(data).encode()).hexdigest()


def make_spec(model, grid, operating_point, metrics, solve, p, chunk_size) -> SweepSpec:
    """The checked :class:`SweepSpec` of a :func:`~glider_casadi.design.sweep.sweep` call
    (arguments as there); raises ModelError naming what is wrong."""
    if not isinstance(model, GliderModel):
        raise ModelError(f"sweep needs a GliderModel (build_model(vehicle)), got {type(model).__name__}")
    points = isinstance(grid, PointList)
    if not points and (not isinstance(grid, Mapping) or not grid):
        raise ModelError(
            "grid must map at least one name to 1-D values, e.g. {'wing.taper': [0.5, 1.0]}, or be a PointList"
        )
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
        if not points and len(np.unique(arr)) != arr.size:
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
        points,
    )


__all__ = ["OPERATING_QUANTITIES", "OPERATING_OPTIONS", "POINT_DIM", "PointList", "SweepSpec", "make_spec"]
