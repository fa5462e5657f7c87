"""Vehicle files: dict <-> dataclass conversion, TOML text, and the shipped presets (the
``*.toml`` files of this folder).

TOML files give angles in degrees under keys ending in ``_deg`` (the human edge), or in
radians under ``_rad`` (written when no double in degrees converts back exactly, so the round
trip is lossless). Every value is validated by the dataclasses of :mod:`glider_casadi.vehicle`.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import fields
from pathlib import Path
from typing import Any

from glider_casadi.arguments import instance_argument, path_argument
from glider_casadi.errors import ModelError, UnknownVehicleError, VehicleValidationError
from glider_casadi.field_checks import is_number, require
from glider_casadi.sea import SeaState
from glider_casadi.steady_vehicle import complete_steady_flight, declared_only
from glider_casadi.vehicle import (
    ANGLE_FIELDS,
    ANGLE_INPUTS,
    INPUT_ORDER,
    METADATA_FIELDS,
    Ballast,
    Buoyancy,
    EnergyModel,
    FlightCoefficients,
    Hull,
    KCoefficients,
    LiftingSurface,
    MassBudget,
    MovableMass,
    SurfaceStructure,
    Vehicle,
)
from glider_casadi.vehicle_checks import check_layout, vehicle_warnings

PRESET_DIR = Path(__file__).parent

# ----------------------------------------------------------------------------- dict <-> dataclass
_NESTED: dict[type, dict[str, type]] = {
    Vehicle: {
        "hull": Hull,
        "wing": LiftingSurface,
        "horizontal_tail": LiftingSurface,
        "vertical_tail": LiftingSurface,
        "coefficients": KCoefficients,
        "mass": MassBudget,
        "buoyancy": Buoyancy,
        "sea": SeaState,
        "energy": EnergyModel,
    },
    MassBudget: {"movable": MovableMass, "ballast": Ballast},
    LiftingSurface: {"structure": SurfaceStructure},
}


def _to_float(path: str, value: Any) -> float:
    try:
        return float(value)
    except OverflowError:
        raise VehicleValidationError(f"{path} must be a number representable as a double, got {value!r}") from None


def _convert(path: str, value: Any, annotation: str) -> Any:
    """Check the TOML type of one value against the dataclass annotation and convert."""
    ann = annotation.replace(" ", "").removesuffix("|None")
    if ann == "str":
        require(isinstance(value, str), path, "a string", value)
        return value
    if ann == "bool":
        require(isinstance(value, bool), path, "true or false", value)
        return value
    if ann == "float":
        require(is_number(value), path, "a number", value)
        return _to_float(path, value)
    if ann in ("Vec3", "tuple[float,float]"):
        n = 3 if ann == "Vec3" else 2
        require(
            isinstance(value, list) and len(value) == n and all(is_number(v) for v in value),
            path,
            f"a list of {n} numbers",
            value,
        )
        return tuple(_to_float(path, v) for v in value)
    if ann in ("Mat3", "tuple[tuple[float,...],...]"):
        n = 3 if ann == "Mat3" else 6
        require(
            isinstance(value, list)
            and len(value) == n
            and all(isinstance(r, list) and len(r) == n and all(is_number(v) for v in r) for r in value),
            path,
            f"a {n}x{n} list of lists of numbers",
            value,
        )
        return tuple(tuple(_to_float(path, v) for v in r) for r in value)
    raise AssertionError(f"unsupported annotation {annotation}")  # programming error


def _build(cls: type, data: Any, path: str) -> Any:
    """Dataclass ``cls`` from a TOML table, with type checks, angle keys and nested tables."""
    require(isinstance(data, dict), path, "a table", data)
    known = {f.name: f for f in fields(cls)}
    nested = _NESTED.get(cls, {})
    toml_names = {(f"{n}_deg" if n in ANGLE_FIELDS else n): n for n in known}
    toml_names.update({f"{n}_rad": n for n in known if n in ANGLE_FIELDS})
    unknown = sorted(set(data) - set(toml_names))
    if unknown:
        raise VehicleValidationError(f"{path}: unknown key(s) {unknown}; expected some of {sorted(toml_names)}")
    kwargs = {}
    for key, value in data.items():
        name = toml_names[key]
        where = key if path == "vehicle" else f"{path}.{key}"
        if name in kwargs:
            raise VehicleValidationError(f"{path}: give {name}_deg or {name}_rad, not both")
        if name in nested:
            target = nested[name]
            if target is KCoefficients and isinstance(value, dict) and "reference_area" in value:
                target = FlightCoefficients  # the dimensionless form
            kwargs[name] = _build(target, value, where)
            continue
        if cls is Vehicle and name == "sources":
            require(
                isinstance(value, dict) and all(isinstance(v, str) for v in value.values()),
                "sources",
                "a table of strings",
                value,
            )
            kwargs[name] = tuple(sorted(value.items()))
            continue
        if cls is Vehicle and name == "undeclared":
            raise VehicleValidationError(
                "undeclared is set by the loader (the parts a steady-flight vehicle leaves out), not by the file"
            )
        if cls is Vehicle and name == "rate_limits":
            kwargs[name] = _rate_limits(value)
            continue
        converted = _convert(where, value, str(known[name].type))
        if name in ANGLE_FIELDS and key.endswith("_deg"):
            converted = (
                tuple(math.radians(v) for v in converted) if isinstance(converted, tuple) else math.radians(converted)
            )
        kwargs[name] = converted
    missing = [
        n
        for n, f in known.items()
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING and n not in kwargs
    ]
    if missing:
        pretty = [f"{m}_deg" if m in ANGLE_FIELDS else m for m in missing]
        raise VehicleValidationError(f"{path}: missing required key(s) {pretty}")
    return cls(**kwargs)


def _rate_limits(table: Any) -> tuple[tuple[str, float], ...]:
    """``[rate_limits]``: input name = largest rate [SI/s], or ``<angle input>_deg`` [deg/s]."""
    require(isinstance(table, dict), "rate_limits", "a table of input rates", table)
    out = {}
    for key, value in table.items():
        name = key[:-4] if key.endswith("_deg") else key
        require(name in INPUT_ORDER, f"rate_limits.{key}", f"an input name, one of {INPUT_ORDER}", key)
        if key.endswith("_deg"):
            require(name in ANGLE_INPUTS, f"rate_limits.{key}", f"an angle input, one of {ANGLE_INPUTS}", key)
        require(name not in out, f"rate_limits.{name}", "given once (SI or _deg)", table)
        rate = _to_float(f"rate_limits.{key}", value)
        out[name] = math.radians(rate) if key.endswith("_deg") else rate
    return tuple(sorted(out.items()))


def vehicle_from_dict(data: dict) -> Vehicle:
    """Build and validate a :class:`Vehicle` from a TOML-shaped dict.

    Raises
    ------
    VehicleValidationError
        Naming the field, the expected type or range, and the value given.
    """
    data, undeclared = complete_steady_flight(data)
    vehicle = _build(Vehicle, data, "vehicle")
    if undeclared:
        vehicle = dataclasses.replace(vehicle, undeclared=undeclared)
    return check_layout(vehicle)


def _degrees_exact(rad: float) -> float | None:
    """Degrees value that converts back to exactly ``rad``, or None when no double does."""
    deg = math.degrees(rad)
    for _ in range(8):
        back = math.radians(deg)
        if back == rad:
            return deg
        deg = math.nextafter(deg, math.inf if back < rad else -math.inf)
    return None


def _angle_entry(name: str, value: Any) -> tuple[str, Any]:
    """TOML key and value of an angle field: degrees when exact, else radians (lossless)."""
    values = list(value) if isinstance(value, tuple) else [value]
    degrees = [_degrees_exact(v) for v in values]
    if any(d is None for d in degrees):
        return f"{name}_rad", (values if isinstance(value, tuple) else value)
    return f"{name}_deg", (degrees if isinstance(value, tuple) else degrees[0])


def _to_plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        out = {}
        for f in fields(obj):
            value = getattr(obj, f.name)
            if value is None or f.name in METADATA_FIELDS:
                continue
            if f.name in ANGLE_FIELDS:
                key, value = _angle_entry(f.name, value)
            else:
                key = f.name
            out[key] = _to_plain(value)
        return out
    if isinstance(obj, tuple):
        return [_to_plain(v) for v in obj]
    return obj


def vehicle_to_dict(vehicle: Vehicle) -> dict:
    """TOML-shaped dict of a vehicle (inverse of :func:`vehicle_from_dict`)."""
    out = declared_only(_to_plain(vehicle), vehicle.undeclared)
    if vehicle.rate_limits:
        out["rate_limits"] = dict(vehicle.rate_limits)
    if vehicle.sources:
        out["sources"] = dict(vehicle.sources)
    return out


# ----------------------------------------------------------------------------- TOML text
_TOML_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value))
    if isinstance(value, str):
        return (
            '"'
            + "".join(_TOML_ESCAPES.get(ch, ch if ch >= " " and ch != "\x7f" else f"\\u{ord(ch):04x}") for ch in value)
            + '"'
        )
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(type(value))  # pragma: no cover


def _toml_table(lines: list[str], header: str, table: dict) -> None:
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
    if header:
        lines.append(f"\n[{header}]")
    for key, value in scalars.items():
        name = key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_value(key)
        lines.append(f"{name} = {_toml_value(value)}")
    for key, value in table.items():
        if isinstance(value, dict):
            _toml_table(lines, f"{header}.{key}" if header else key, value)


def dumps_vehicle(vehicle: Vehicle) -> str:
    """TOML text of a vehicle; :func:`loads_vehicle` reads it back to an equal vehicle."""
    lines: list[str] = [
        f"# glider_casadi vehicle {_toml_value(vehicle.name)}. Angles in degrees (keys *_deg) or radians (*_rad), "
        "all else SI."
    ]
    _toml_table(lines, "", vehicle_to_dict(vehicle))
    return "\n".join(lines) + "\n"


MAX_FILE_CHARS = 1_000_000  # a vehicle file is a few kB; larger text is refused unparsed
MAX_NESTING = 32  # brackets or braces open at once (a vehicle file needs 3)


def loads_vehicle(text: str) -> Vehicle:
    """Vehicle from TOML text (at most MAX_FILE_CHARS characters and MAX_NESTING levels of
    arrays and inline tables, checked before parsing)."""
    if len(text) > MAX_FILE_CHARS:
        raise VehicleValidationError(f"vehicle file must have at most {MAX_FILE_CHARS} characters, got {len(text)}")
    depth = _nesting(text)
    if depth > MAX_NESTING:
        raise VehicleValidationError(
            f"vehicle file must nest arrays and inline tables at most {MAX_NESTING} deep, got {depth}"
        )
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise VehicleValidationError(f"vehicle file is not valid TOML: {exc}") from None
    return vehicle_from_dict(data)


def _nesting(text: str) -> int:
    """Deepest nesting of [ and { outside strings and comments (an upper bound of TOML's: table
    headers count one level)."""
    depth = deepest = 0
    quote = ""
    comment = False
    escaped = False
    for ch in text:
        if comment:
            comment = ch != "\n"
        elif quote:
            if escaped:
                escaped = False
            elif ch == "\\" and quote == '"':
                escaped = True
            elif ch in (quote, "\n"):  # (a line break ends a one-line string: TOML's error then)
                quote = ""
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            comment = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth = max(depth - 1, 0)
    return deepest


def save_vehicle(vehicle: Vehicle, path: str | Path) -> Path:
    """Write a vehicle as TOML to ``path``; returns the path."""
    instance_argument(vehicle, Vehicle, "vehicle", "gc.load_vehicle(...)")
    path = path_argument(path, "path")
    text = dumps_vehicle(vehicle)
    try:
        path.write_text(text)
    except OSError as exc:
        raise ModelError(f"cannot write the vehicle file {str(path)!r}: {exc}") from None
    return path


def preset_names() -> list[str]:
    """Names of the shipped presets."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def load_vehicle(name_or_path: str | Path, strict: bool = False) -> Vehicle:
    """Load a preset by name (see :func:`preset_names`) or a vehicle TOML file by path.

    ``strict=True`` turns the physical-consistency warnings (:func:`vehicle_warnings`: hull
    displacement vs mass budget, CG above the CB, inertias that break the triangle inequality)
    into a VehicleValidationError; by default published vehicles with such small
    inconsistencies load. The envelope's displacement never fails a vehicle with a
    ``[coefficients]`` table (its forces do not use the envelope): no fictitious hull is needed.

    name_or_path: a preset name (``gc.preset_names()``) or the path of a TOML file."""
    candidate = path_argument(name_or_path, "vehicle (a preset name or a TOML path)", UnknownVehicleError)
    if isinstance(name_or_path, str) and name_or_path in preset_names():
        candidate = PRESET_DIR / f"{name_or_path}.toml"
    if not candidate.is_file():
        raise UnknownVehicleError(
            f"vehicle must be a preset name {preset_names()} or an existing TOML file, got {str(name_or_path)!r}"
        )
    try:
        text = candidate.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UnknownVehicleError(f"vehicle file {str(candidate)!r} cannot be read as UTF-8 TOML: {exc}") from None
    vehicle = loads_vehicle(text)
    if not isinstance(strict, bool):
        raise UnknownVehicleError(f"strict must be True or False, got {strict!r:.40}")
    if strict:
        problems = vehicle_warnings(vehicle)
        if vehicle.coefficients is not None:  # the force model does not use the envelope: a warning only
            problems = [w for w in problems if not w.startswith("the hull envelope displaces")]
        if problems:
            raise VehicleValidationError(f"vehicle {vehicle.name!r} fails the strict checks: " + "; ".join(problems))
    return vehicle


__all__ = [
    "load_vehicle",
    "save_vehicle",
    "loads_vehicle",
    "dumps_vehicle",
    "preset_names",
    "vehicle_from_dict",
    "vehicle_to_dict",
    "PRESET_DIR",
]
