"""Physical checks of a vehicle beyond types and ranges: the layout errors a naval architect
would not let pass (:func:`check_layout`) and the consistency warnings published data sets may
carry (:func:`vehicle_warnings`)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Collection
from dataclasses import fields
from functools import lru_cache
from typing import Any

import numpy as np

from glider_casadi.field_checks import is_number, require
from glider_casadi.vehicle import METADATA_FIELDS, SURFACE_NAMES, Hull, Mat3, Vehicle

ENVELOPE_TOL = 0.05  # positions may lie this fraction of the hull's semi-axes outside its envelope
DISPLACEMENT_RANGE = (0.5, 2.0)  # hull-envelope displacement over the mass budget, outside: an error
SPAN_PER_LENGTH = 10.0  # largest surface span over hull length
# the top-level vehicle fields check_layout reads (besides which parts exist)
_LAYOUT_FIELDS = frozenset(("hull", "mass", "water_density", *SURFACE_NAMES))


def _numeric(obj: Any) -> bool:
    """Whether every leaf of a dataclass tree is a number (not a CasADi symbol)."""
    if dataclasses.is_dataclass(obj):
        return all(
            _numeric(getattr(obj, f.name))
            for f in fields(obj)
            if f.name not in METADATA_FIELDS and not isinstance(getattr(obj, f.name), (str, bool, type(None)))
        )
    if isinstance(obj, tuple):
        return all(_numeric(v) for v in obj)
    return is_number(obj)


def _inside_hull(hull: Hull, point, tol: float = ENVELOPE_TOL) -> bool:
    """Whether a body-frame point [m] lies in the hull's spheroid envelope grown by ``tol``."""
    x, y, z = point
    a, b = hull.length / 2 * (1 + tol), hull.diameter / 2 * (1 + tol)
    try:
        return ((x - hull.x_center) / a) ** 2 + (y * y + z * z) / (b * b) <= 1.0
    except (OverflowError, ZeroDivisionError):  # values beyond any vehicle (b^2 underflows): outside
        return False


@lru_cache(maxsize=256)
def _largest_moment(inertia: Mat3) -> float:
    """Largest principal moment [kg m^2] of an inertia matrix (cached: sweeps rarely change it)."""
    return float(np.linalg.eigvalsh(np.array(inertia, float)).max())


def check_layout(vehicle: Vehicle, numeric: bool | None = None, changed: Collection[str] | None = None) -> Vehicle:
    """Errors a naval architect would not let pass: masses and parts outside the hull, surfaces
    larger than any glider, displacement and inertias impossible for the mass and size. Applied
    to every vehicle file and to every parameter vector a model solves with; vehicles assembled
    in code (idealised test bodies) are checked only when passed here. ``numeric``: whether every
    leaf is a number, when the caller knows (None: inspected). ``changed``: the top-level fields
    (e.g. 'wing', 'mass', 'water_density') in which ``vehicle`` differs from one that passed
    this check; only the checks that read one of them run (None: all). Returns the vehicle."""
    if not (_numeric(vehicle) if numeric is None else numeric):  # symbolic vehicles: nothing to check
        return vehicle
    if "hull" in vehicle.undeclared:  # a steady-flight vehicle: no envelope, no layout to check
        return vehicle
    if changed is not None and not _LAYOUT_FIELDS.intersection(changed):
        return vehicle
    body = changed is None or "hull" in changed or "mass" in changed  # every check reads these
    hull, mass = vehicle.hull, vehicle.mass
    # messages are formatted on failure only (this runs for every new p of a sweep)

    def where() -> str:
        return (
            f"the hull envelope (length {hull.length:g} m, diameter {hull.diameter:g} m, "
            f"centre x = {hull.x_center:g} m)"
        )

    movable = mass.movable
    if body:
        points = [
            ("mass.static_cg", mass.static_cg),
            ("mass.buoyancy_center", mass.buoyancy_center),
            ("mass.ballast.position", mass.ballast.position),
            ("mass.free_flooding_center", mass.free_flooding_center),
        ]
        if movable is not None:
            for end, x in zip(("min", "max"), movable.x_range, strict=True):
                points.append((f"mass.movable.x_range ({end})", (x, 0.0, movable.axis_z + movable.eccentric_radius)))
        for name, point in points:
            if not _inside_hull(hull, point):
                require(False, name, f"inside {where()}", list(point))
    for name in SURFACE_NAMES:
        surf = getattr(vehicle, name)
        if surf is None or not (body or name in changed):  # type: ignore[operator]
            continue
        if not _inside_hull(hull, (surf.x, 0.0, surf.z), tol=0.25):
            require(False, f"{name}.x, {name}.z", f"a root near {where()}", [surf.x, surf.z])
        if not surf.span <= SPAN_PER_LENGTH * hull.length:
            require(
                False,
                f"{name}.span",
                f"at most {SPAN_PER_LENGTH:g} hull lengths ({SPAN_PER_LENGTH * hull.length:g} m)",
                surf.span,
            )
        if not surf.root_chord <= hull.length:
            require(False, f"{name}.root_chord", f"at most the hull length {hull.length:g} m", surf.root_chord)
    if not (body or "water_density" in changed):  # type: ignore[operator]
        return vehicle
    try:
        volume = math.pi / 6 * hull.length * hull.diameter**2
        ratio = volume * vehicle.water_density / (mass.neutral_mass + vehicle.water_density * mass.free_flooding_volume)
    except OverflowError:
        volume, ratio = math.inf, math.inf
    if not (DISPLACEMENT_RANGE[0] <= ratio <= DISPLACEMENT_RANGE[1] or vehicle.coefficients is not None):
        require(
            False,
            "mass",
            f"a mass budget the hull can carry: its envelope displaces {volume * vehicle.water_density:.4g} kg, "
            f"the budget must lie within x{1 / DISPLACEMENT_RANGE[1]:g} to x{1 / DISPLACEMENT_RANGE[0]:g} of that",
            f"{mass.neutral_mass:.4g} kg",
        )
    try:
        reach = (hull.length / 2) ** 2 + (hull.diameter / 2) ** 2
    except OverflowError:
        reach = math.inf
    for name, value, m in (
        ("mass.static_inertia", mass.static_inertia, mass.static_mass),
        ("mass.movable.inertia", movable.inertia if movable else None, movable.mass if movable else 0),
    ):
        if value is None:
            continue
        largest = _largest_moment(value)
        if not largest <= m * reach * (1 + 1e-9):
            require(
                False,
                name,
                f"at most m (L^2 + D^2)/4 = {m * reach:.4g} kg m^2 (no mass inside the hull has more)",
                f"largest principal moment {largest:.4g}",
            )
    return vehicle


def vehicle_warnings(vehicle: Vehicle) -> list[str]:
    """Physical consistency warnings that are not errors (theory §3): the hull envelope's
    displacement versus the mass budget, and a CG above the CB (no pendulum stability)."""
    from glider_casadi.geometry import hull_volume  # geometry imports this module

    out = []
    envelope = float(hull_volume(vehicle.hull)) * vehicle.water_density
    flooded = vehicle.water_density * float(vehicle.mass.free_flooding_volume)
    neutral = float(vehicle.mass.neutral_mass) + flooded
    if "hull" not in vehicle.undeclared and abs(envelope - neutral) > 0.02 * neutral:
        out.append(
            f"the hull envelope displaces {envelope:.2f} kg but the mass budget is {neutral:.2f} kg "
            f"({100 * (envelope / neutral - 1):+.1f} %"
            f"{f', with {flooded:.2f} kg of free-flooding water' if flooded else ''}); "
            "the model takes the displaced volume from the mass budget and the envelope for added mass and drag"
        )
    cg_z = (
        vehicle.mass.static_mass * vehicle.mass.static_cg[2]
        + (
            vehicle.mass.movable.mass * (vehicle.mass.movable.axis_z + vehicle.mass.movable.eccentric_radius)
            if vehicle.mass.movable
            else 0.0
        )
    ) / neutral
    if cg_z <= vehicle.mass.buoyancy_center[2] and "mass.static_cg" not in vehicle.undeclared:
        out.append(
            f"the CG (z = {cg_z:.4f} m) is not below the CB (z = {vehicle.mass.buoyancy_center[2]:.4f} m): "
            "no pendulum stability in roll and pitch"
        )
    inertias = {"mass.static_inertia": vehicle.mass.static_inertia}
    if vehicle.mass.movable is not None:
        inertias["mass.movable.inertia"] = vehicle.mass.movable.inertia
    for name, value in inertias.items():
        e = np.sort(np.linalg.eigvalsh(np.array(value, float)))
        if e[0] + e[1] < e[2] * (1 - 1e-9):
            out.append(
                f"{name} breaks the triangle inequality of principal moments (I1 + I2 = {e[0] + e[1]:.4g} < "
                f"I3 = {e[2]:.4g} kg m^2): no rigid body has it"
            )
    return out
