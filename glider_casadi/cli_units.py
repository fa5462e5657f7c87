"""The command line's units: SI, except that every angle given on the command line is in degrees
(:data:`UNITS_RULE`); these helpers read numbers, bounds and constraints from the command line
into SI and show design values for people (angles in degrees, each with its unit)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from glider_casadi.design.metrics import get_metric
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import GliderError, LinearizationError, ModelError
from glider_casadi.parameters import is_angle_parameter, parameter_unit
from glider_casadi.stability import bryson_weights

UNITS_RULE = (
    "Units: SI, except that every angle given on the command line is in degrees: options such as "
    "--flight-path-angle, values of angle quantities in --grid, --set and --at (flight_path_angle, elevator, "
    "wing.sweep, ...), --design bounds of angle parameters and --constraint values of angle metrics. "
    "JSON output and NetCDF files are SI (radians); printed tables show angles in degrees."
)


def number(what: str, text: str, angle: bool) -> float:
    """A finite number from the command line; ModelError naming ``what`` otherwise."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise ModelError(f"{what} must be a finite number{' [deg]' if angle else ''}, got {text!r}")
    return value


def design_bounds(items: Sequence[str]) -> dict[str, tuple[float, float]]:
    """--design NAME=LO:HI entries in SI (bounds of angle parameters given in degrees)."""
    design = {}
    for item in items:
        name, sep, bounds = item.partition("=")
        parts = bounds.split(":")
        if not sep or len(parts) != 2:
            raise ModelError(f"--design takes NAME=LOWER:UPPER (e.g. wing.root_chord=0.06:0.2), got {item!r}")
        angle = is_angle_parameter(name)
        lo, hi = (number(f"--design {name} bound", v, angle) for v in parts)
        if name in design:
            raise ModelError(f"--design names {name} twice")
        design[name] = (math.radians(lo), math.radians(hi)) if angle else (lo, hi)
    return design


def shown_parameter(name: str, value: float) -> str:
    """A design value for a printed table: angles in degrees, each with its unit."""
    if is_angle_parameter(name):
        return f"{math.degrees(value):.6g} deg"
    try:
        unit = parameter_unit(name)
    except GliderError:
        unit = "-"
    return f"{value:.6g}" + ("" if unit == "-" else f" {unit}")


def constraint_in_si(constraint: tuple) -> tuple:
    """A --constraint tuple (metric, lower, upper[, point]) with the bounds of angle metrics
    (unit rad) converted from degrees (rates such as yaw_rate stay in rad/s)."""
    try:
        unit = get_metric(constraint[0]).unit
    except GliderError:
        return constraint  # (not a metric: optimize_design says what it takes)
    if unit != "rad":
        return constraint
    lo, hi = (None if v is None else math.radians(v) for v in constraint[1:3])
    return (constraint[0], lo, hi, *constraint[3:])


OPERATING_ANGLES = ("flight_path_angle", "roll_mass_angle", "rudder", "elevator", "pitch", "bank_angle")


def sweep_value(model: GliderModel, name: str, text: str) -> tuple[str, float]:
    """A CLI grid/--set entry in SI: angles (operating-point angles, vehicle angle parameters,
    names ending in _deg) are given in degrees."""
    base = name[:-4] if name.endswith("_deg") else name
    angle = base in OPERATING_ANGLES or (base in model.param_names and is_angle_parameter(base))
    value = number(name, text, angle)
    return base, math.radians(value) if angle else value


def lqr_weights(text: str | None, lin, which: str) -> np.ndarray:
    """The --Q or --R weight matrix ("paper": identity, "bryson", or comma-separated finite
    diagonal entries, one repeated) of the linear model ``lin``."""
    n = len(lin.state_names) if which == "Q" else len(lin.input_names)
    if text is None or text == "paper":
        return np.eye(n)
    if text == "bryson":
        return bryson_weights(lin)[0 if which == "Q" else 1]
    try:
        diag = [float(v) for v in text.split(",")]
    except ValueError:
        raise LinearizationError(
            f"--{which} must be 'paper', 'bryson' or {n} comma-separated numbers, got {text!r}"
        ) from None
    if not all(math.isfinite(v) for v in diag):
        raise LinearizationError(f"--{which} entries must be finite numbers, got {text!r}")
    if len(diag) == 1:
        diag = diag * n
    if len(diag) != n:
        raise LinearizationError(
            f"--{which} needs {n} diagonal entries for "
            f"{lin.state_names if which == 'Q' else lin.input_names}, got {len(diag)}"
        )
    return np.diag(diag)


__all__ = ["UNITS_RULE", "constraint_in_si", "design_bounds", "lqr_weights", "number", "shown_parameter", "sweep_value"]


def metric_list(text: str) -> list[str]:
    """A --metrics list: names separated by commas outside brackets, so that pattern metrics
    such as ``lqr_gain[elevator,theta]`` stay whole; ModelError for unbalanced brackets."""
    names: list[str] = []
    current: list[str] = []
    depth = 0
    for char in text:
        if char == "[":
            depth += 1
        elif char == "]":
            depth -= 1
            if depth < 0:
                raise ModelError(f"--metrics: unbalanced ']' in {text!r}")
        if char == "," and depth == 0:
            names.append("".join(current).strip())
            current = []
        else:
            current.append(char)
    if depth != 0:
        raise ModelError(f"--metrics: unbalanced '[' in {text!r}")
    names.append("".join(current).strip())
    return [n for n in names if n]


MAX_GRID_POINTS = 5_000_000  # points a --grid may ask for (the sweep holds every point's metrics in memory)


def sweep_grid(model: GliderModel, items: Sequence[str]) -> dict[str, np.ndarray]:
    """--grid NAME=START:STOP:N entries in SI (angles given in degrees), at most MAX_GRID_POINTS
    points in all (checked before any array is made)."""
    grid: dict[str, np.ndarray] = {}
    total = 1
    for item in items:
        name, _, spec = item.partition("=")
        parts = spec.split(":")
        if len(parts) != 3 or not name:
            raise ModelError(f"--grid takes NAME=START:STOP:N (e.g. wing.taper=0.3:1:8), got {item!r}")
        start, stop, count = parts
        try:
            n = int(count)
        except ValueError:
            raise ModelError(f"--grid {name}: N must be a whole number, got {count!r}") from None
        base, start_si = sweep_value(model, name, start)
        stop_si = sweep_value(model, name, stop)[1]
        if base in grid:
            raise ModelError(f"--grid names {base} twice")
        if n < 1:
            raise ModelError(f"--grid {base}: N must be at least 1, got {n}")
        total *= n
        if total > MAX_GRID_POINTS:
            raise ModelError(f"--grid asks for {total:.3g} points or more, above the limit of {MAX_GRID_POINTS:,}")
        grid[base] = np.linspace(start_si, stop_si, n)
    return grid
