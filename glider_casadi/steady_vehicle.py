"""Steady-flight vehicles: a vehicle file that declares only what a steady-flight fit needs (the
mass, the ``[buoyancy]`` volume model and the force coefficients of ``[coefficients]``).

The steady glide of the flight-data tools (pitch imposed, surge and heave balanced) uses neither
the moment coefficients, the added mass, the inertias, the CG nor the hull envelope. When a file
with a ``[coefficients]`` table leaves them out, :func:`complete_steady_flight` fills the parts
the 6-DOF model's structure needs with neutral placeholders and lists them in the vehicle's
``undeclared`` field; the layout and displacement checks skip what was not declared, the file is
written back without them, and every computation that would use them (a trim with a moment
balance, a spiral, a simulation, a linearisation) raises a :class:`ModelError` naming what is
missing (:func:`require_moment_model`)."""

from __future__ import annotations

import copy
import math
from typing import Any

from glider_casadi.errors import ModelError

# the parts a moment balance or a dynamic simulation needs, as a file names them
MOMENT_PARTS = (
    "hull",
    "mass.static_cg",
    "mass.static_inertia",
    "mass.ballast",
    "coefficients.added_mass",
    "coefficients.C_M",
    "coefficients.C_q",
)


def complete_steady_flight(data: dict) -> tuple[dict, tuple[str, ...]]:
    """``data`` (a TOML-shaped vehicle dict) with the undeclared moment-model parts of a
    steady-flight vehicle filled in, and their names; unchanged (and ()) for a vehicle that
    declares them all or has no ``[coefficients]`` table (the geometry build-up needs them)."""
    if not isinstance(data, dict) or not isinstance(data.get("coefficients"), dict):
        return data, ()
    mass = data.get("mass")
    if not isinstance(mass, dict) or "static_mass" not in mass:
        return data, ()  # the loader reports the missing mass
    coefficients = data["coefficients"]
    missing = [
        part
        for part in MOMENT_PARTS
        if (part == "hull" and "hull" not in data)
        or (part.startswith("mass.") and part[5:] not in mass)
        or (part.startswith("coefficients.") and part[13:] not in coefficients)
    ]
    # a full 6-DOF file that only leaves moment coefficients at their defaults is not steady-only
    if not (set(missing) - {"coefficients.C_M", "coefficients.C_q"}):
        return data, ()
    out = copy.deepcopy(data)
    m = _number(mass["static_mass"])
    movable = mass.get("movable")
    if isinstance(movable, dict):
        m += _number(movable.get("mass", 0.0))
    rho = _number(data.get("water_density", 1025.0))
    length = _number(coefficients.get("reference_length", 1.0)) if "reference_area" in coefficients else 1.0
    length = length if math.isfinite(length) and length > 0 else 1.0
    if not (math.isfinite(m) and m > 0 and math.isfinite(rho) and rho > 0):
        return data, ()  # the dataclasses report the bad values
    if "hull" in missing:  # an envelope displacing the mass budget (checks only; not declared)
        diameter = min(math.sqrt(6 * m / rho / (math.pi * length)), 0.9 * length)
        out["hull"] = {"length": length, "diameter": diameter}
    target = out["mass"]
    if "mass.static_cg" in missing:
        target["static_cg"] = [0.0, 0.0, 0.0]
    if "mass.static_inertia" in missing:
        i = m * length**2
        target["static_inertia"] = [[0.02 * i, 0.0, 0.0], [0.0, 0.05 * i, 0.0], [0.0, 0.0, 0.05 * i]]
    if "mass.ballast" in missing:
        target["ballast"] = {"net_buoyancy_range": [-0.05 * m, 0.05 * m]}
    if "coefficients.added_mass" in missing:
        a, j = 0.5 * m, 0.05 * m * length**2
        diagonal = [0.05 * m, a, a, j, j, j]
        out["coefficients"]["added_mass"] = [[diagonal[r] if r == c else 0.0 for c in range(6)] for r in range(6)]
    return out, tuple(missing)


def declared_only(table: dict, undeclared: tuple[str, ...]) -> dict:
    """A TOML-shaped vehicle dict without the placeholder parts (the inverse of the completion)."""
    out = copy.deepcopy(table)
    for part in undeclared:
        section, _, key = part.partition(".")
        if not key:
            out.pop(section, None)
        elif isinstance(out.get(section), dict):
            out[section].pop(key, None)
    return out


def require_moment_model(vehicle, what: str) -> None:
    """Raise a ModelError when ``vehicle`` declares only the steady-flight model and ``what``
    (e.g. "a glide with moment_balance=True") needs the parts it left out."""
    undeclared = getattr(vehicle, "undeclared", ())
    if undeclared:
        raise ModelError(
            f"{what} needs the moment model, but vehicle '{vehicle.name}' declares only the steady-flight "
            f"model (mass, buoyancy, force coefficients); it does not give {list(undeclared)}. Add them to "
            "the vehicle file, or use the steady-flight tools (steady_glides, calibrate, "
            "solve_steady_glide with moment_balance=False)"
        )


def _number(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        return math.nan
