"""The parameter vector ``p`` of a vehicle: the numeric leaves of its dataclasses in a fixed
order, their names and units, and vehicles rebuilt from changed entries."""

from __future__ import annotations

import copy
import dataclasses
import re
from dataclasses import fields
from typing import Any

import numpy as np

from glider_casadi.errors import VehicleValidationError
from glider_casadi.names import input_names
from glider_casadi.vehicle import ANGLE_FIELDS, METADATA_FIELDS, LiftingSurface, Vehicle


def _leaves(obj: Any, prefix: str):
    """Yield (dotted name, value) of every numeric leaf in a fixed order."""
    if dataclasses.is_dataclass(obj):
        for f in fields(obj):
            if f.name in METADATA_FIELDS:
                continue
            value = getattr(obj, f.name)
            if value is None or isinstance(value, (str, bool)):
                continue
            yield from _leaves(value, f"{prefix}{f.name}" if not prefix else f"{prefix}.{f.name}")
    elif isinstance(obj, tuple):
        for i, v in enumerate(obj):
            yield from _leaves(v, f"{prefix}[{i}]")
    else:
        yield prefix, obj


# fields that neither enter p nor shape the model: the vehicle's labels
LABEL_FIELDS = ("name", "description")


def _skeleton(obj: Any) -> Any:
    """``obj`` with every numeric leaf replaced by "#": the strings, flags, optional parts
    (None) and tuple lengths that decide which graph the model builder makes."""
    if dataclasses.is_dataclass(obj):
        parts: list[Any] = [type(obj).__name__]
        for f in fields(obj):
            if f.name not in METADATA_FIELDS and f.name not in LABEL_FIELDS:
                parts.append((f.name, _skeleton(getattr(obj, f.name))))
        if isinstance(obj, LiftingSurface):
            parts.append(("has_control", obj.has_control))  # a flap exists: read from a number
        return tuple(parts)
    if isinstance(obj, tuple):
        return ("tuple", *(_skeleton(v) for v in obj))
    if obj is None or isinstance(obj, (str, bool)):
        return obj
    return "#"


def structure_key(vehicle: Vehicle) -> tuple:
    """What shapes a vehicle's model besides the values in p (hashable): its parts, strings,
    flags, tuple lengths and the predicates read from numbers (which flaps and movable-mass
    motions exist, hence the inputs). Two vehicles with equal keys have one model graph: the
    model of one, given the other's p, is the other's model (``build_model`` reuses it)."""
    return (_skeleton(vehicle), input_names(vehicle))


def parameter_names(vehicle: Vehicle) -> list[str]:
    """Dotted names of the model parameter vector ``p`` (numeric leaves of the vehicle)."""
    return [name for name, _ in _leaves(vehicle, "")]


def parameter_values(vehicle: Vehicle) -> np.ndarray:
    """Numeric parameter vector ``p`` of a vehicle, ordered as :func:`parameter_names`."""
    return np.array([float(v) for _, v in _leaves(vehicle, "")], dtype=float)


def _rebuild(obj: Any, values: list) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        changes = {}
        for f in fields(obj):
            value = getattr(obj, f.name)
            if f.name in METADATA_FIELDS or value is None or isinstance(value, (str, bool)):
                continue
            changes[f.name] = _rebuild(value, values)
        return dataclasses.replace(obj, **changes)
    if isinstance(obj, tuple):
        return tuple(_rebuild(v, values) for v in obj)
    return values.pop(0)


_FIELD_UNITS = {
    "span": "m",
    "root_chord": "m",
    "taper": "-",
    "sweep": "rad",
    "x": "m",
    "z": "m",
    "exposed_root_offset": "m",
    "control_chord_fraction": "-",
    "control_max_deflection": "rad",
    "efficiency": "-",
    "section_lift_slope_factor": "-",
    "profile_drag_factor": "-",
    "length": "m",
    "diameter": "m",
    "x_center": "m",
    "crossflow_drag_coefficient": "-",
    "crossflow_efficiency": "-",
    "drag_factor": "-",
    "viscous_lift_coefficient": "1/rad",
    "viscous_lift_center": "-",
    "mass": "kg",
    "free_flooding_volume": "m^3",
    "free_flooding_center": "m",
    "x_range": "m",
    "x_nominal": "m",
    "axis_z": "m",
    "eccentric_radius": "m",
    "roll_angle_range": "rad",
    "inertia": "kg m^2",
    "net_buoyancy_range": "kg",
    "position": "m",
    "static_mass": "kg",
    "static_cg": "m",
    "static_inertia": "kg m^2",
    "buoyancy_center": "m",
    "K_D0": "kg/m",
    "K_D": "kg/m",
    "K_L0": "kg/m",
    "K_L": "kg/m",
    "K_beta": "kg/m",
    "K_M0": "kg",
    "K_M": "kg",
    "K_MR": "kg",
    "K_MY": "kg",
    "K_p": "kg s",
    "K_q": "kg s",
    "K_r": "kg s",
    "added_mass": "kg, kg m, kg m^2",
    "water_density": "kg/m^3",
    "reference_density": "kg/m^3",
    "pressure": "Pa",
    "temperature": "deg C",
    "current_north": "m/s",
    "current_east": "m/s",
    "kinematic_viscosity": "m^2/s",
    "gravity": "m/s^2",
    "reference_speed": "m/s",
    "max_angle_of_attack": "rad",
    "reference_area": "m^2",
    "reference_length": "m",
    "C_D0": "-",
    "drag_exponent": "-",
    "drag_reference": "Pa or -",
    "C_D": "1/rad^2",
    "C_L0": "-",
    "C_L": "1/rad",
    "C_beta": "1/rad",
    "C_M0": "-",
    "C_M": "1/rad",
    "C_MR": "1/rad",
    "C_MY": "1/rad",
    "C_q": "s",
    "C_p": "s",
    "C_r": "s",
    "hull_volume": "m^3",
    "compressibility": "1/Pa",
    "thermal_expansion": "1/K",
    "reference_temperature": "deg C",
    "density": "kg/m^3",
    "shell_thickness": "m",
    "pump_efficiency": "-",
    "hotel_power": "W",
    "battery_energy": "J",
}


def parameter_unit(name: str) -> str:
    """SI unit of a dotted parameter name (e.g. 'wing.sweep' -> 'rad', 'mass.static_cg[2]' -> 'm')."""
    field_name = re.sub(r"\[\d+\]", "", name).split(".")[-1]
    if field_name not in _FIELD_UNITS:
        raise VehicleValidationError(f"unknown parameter {name!r}")
    return _FIELD_UNITS[field_name]


def is_angle_parameter(name: str) -> bool:
    """Whether a dotted parameter is an angle [rad] (given in degrees at the human edge)."""
    return re.sub(r"\[\d+\]", "", name).split(".")[-1] in ANGLE_FIELDS


def with_parameters(vehicle: Vehicle, p: Any) -> Vehicle:
    """Copy of ``vehicle`` whose numeric leaves are replaced by the entries of ``p``.

    ``p`` may be a NumPy array (the result is validated) or a CasADi column vector (symbolic
    leaves skip validation; used by the model builder so one graph serves a sweep).
    """
    n = len(parameter_names(vehicle))
    if p.shape[0] != n:
        raise VehicleValidationError(f"parameter vector must have {n} entries, got {p.shape[0]}")
    values = [float(p[i]) if isinstance(p, np.ndarray) else p[i] for i in range(n)]
    return _rebuild(vehicle, values)


_TOKEN = re.compile(r"[A-Za-z_]\w*|\[\d+\]")


def _apply_changes(obj: Any, changes: dict[tuple[str, ...], float]) -> Any:
    """``obj`` with the leaves at the token paths of ``changes`` replaced; each changed
    dataclass is rebuilt once (so its validation runs on the final values)."""
    if () in changes:
        return changes[()]
    groups: dict[str, dict[tuple[str, ...], float]] = {}
    for tokens, value in changes.items():
        groups.setdefault(tokens[0], {})[tokens[1:]] = value
    if dataclasses.is_dataclass(obj):
        return _replaced(obj, {k: _apply_changes(getattr(obj, k), sub) for k, sub in groups.items()})
    items = list(obj)
    for key, sub in groups.items():
        items[int(key[1:-1])] = _apply_changes(items[int(key[1:-1])], sub)
    return tuple(items)


def _replaced(obj: Any, fields: dict[str, Any]) -> Any:
    """``dataclasses.replace(obj, **fields)`` for the frozen vehicle dataclasses (no InitVar or
    init=False fields) without the generic ``__init__``: a copy with the fields set, validated by
    its ``__post_init__`` as replace would."""
    new = copy.copy(obj)
    for name, value in fields.items():
        object.__setattr__(new, name, value)
    post_init = getattr(type(new), "__post_init__", None)
    if post_init is not None:
        post_init(new)
    return new


def with_changed_leaves(vehicle: Vehicle, changes: dict[str, float]) -> Vehicle:
    """Copy of ``vehicle`` with the named parameter entries changed, validated: only the
    sub-structures that hold a change (and their parents) are rebuilt, so this costs a fraction
    of :func:`with_parameters` when a few entries change. Names must be parameter names."""
    return _apply_changes(vehicle, {tuple(_TOKEN.findall(name)): float(value) for name, value in changes.items()})


def with_changes(vehicle: Vehicle, **dotted: float) -> Vehicle:
    """Copy of ``vehicle`` with dotted parameters changed, e.g. ``{'wing.root_chord': 0.1}``.

    Pass as ``with_changes(v, **{"wing.root_chord": 0.1})``. The result is validated.
    """
    names = parameter_names(vehicle)
    p = parameter_values(vehicle)
    for key, value in dotted.items():
        if key not in names:
            raise VehicleValidationError(f"unknown parameter {key!r}; expected one of {names}")
        p[names.index(key)] = value
    return with_parameters(vehicle, p)


__all__ = [
    "LABEL_FIELDS",
    "parameter_names",
    "parameter_values",
    "structure_key",
    "parameter_unit",
    "is_angle_parameter",
    "with_parameters",
    "with_changed_leaves",
    "with_changes",
]
