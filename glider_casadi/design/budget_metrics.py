"""Expressions of the vehicle-budget metrics (mass properties at the trim, energy use), for the
metric registry (:mod:`glider_casadi.design.metrics` registers them); ``s`` is the registry's
:class:`~glider_casadi.design.metrics.PointSymbols` of a steady motion."""

from __future__ import annotations

from typing import Any

import casadi as ca

from glider_casadi.dynamics import mass_properties
from glider_casadi.errors import ModelError
from glider_casadi.steady_vehicle import require_moment_model


def energy_model(s: Any, metric: str):
    """The vehicle's energy model (ModelError naming ``metric`` without one)."""
    if s.vehicle.energy is None:
        raise ModelError(f"metric {metric!r} needs the vehicle's energy model ([energy] battery_energy, ...)")
    return s.vehicle.energy


def local_net_buoyancy(s: Any):
    """Net buoyancy [kg, heavy positive] in the trim's water, m - rho V (the ``net_buoyancy``
    input is the ballast setting at ``reference_density``; they differ by (rho_ref - rho) V)."""
    props = mass_properties_at(s)
    return props.mass - s.vehicle.water_density * props.displaced_volume


def mean_power(s: Any):
    """|m0| g |sink| / pump efficiency + hotel power [W] (ideal pump, no hotel load without an
    energy model), m0 the local net buoyancy m - rho V in the trim's water."""
    pumping = ca.fabs(local_net_buoyancy(s)) * s.vehicle.gravity * ca.fabs(s.sink)
    energy = s.vehicle.energy
    return pumping if energy is None else pumping / energy.pump_efficiency + energy.hotel_power


def range_per_energy(s: Any):
    """Horizontal distance per joule [m/J], with the local net buoyancy m - rho V."""
    if s.vehicle.energy is None:  # glide_ratio / (|m0| g)
        return s.horizontal_speed / ca.fabs(s.sink) / (ca.fabs(local_net_buoyancy(s)) * s.vehicle.gravity)
    return s.horizontal_speed / mean_power(s)


def mass_properties_at(s: Any):
    """Mass properties with the internal masses at the trim's positions (dynamics.mass_properties)."""
    movable_x = s.control("movable_mass_x") if "movable_mass_x" in s.model.input_names else None
    return mass_properties(s.vehicle, s.control("net_buoyancy"), movable_x, s.control("roll_mass_angle"))


def declared_mass_properties(s: Any):
    """:func:`mass_properties_at` for the mass-budget metrics: a steady-flight vehicle's CG,
    inertia and layout are placeholders (``Vehicle.undeclared``), so they are refused (ModelError)."""
    require_moment_model(s.vehicle, "a mass-budget metric (CG, CB, inertia, mass, volume)")
    return mass_properties_at(s)


MASS_METRICS = (
    ("vehicle_mass", "kg", "rigid-body mass incl. ballast water and surface structures", lambda m: m.mass),
    (
        "displaced_volume",
        "m^3",
        "displaced volume (hull, buoyancy engine, surface structures)",
        lambda m: m.displaced_volume,
    ),
    ("cg_x", "m", "x of the centre of gravity", lambda m: m.cg[0]),
    ("cg_z", "m", "z of the centre of gravity (down positive)", lambda m: m.cg[2]),
    ("cb_x", "m", "x of the centre of buoyancy", lambda m: m.buoyancy_center[0]),
    ("inertia_xx", "kg m^2", "roll moment of inertia about the CO", lambda m: m.inertia[0, 0]),
    ("inertia_yy", "kg m^2", "pitch moment of inertia about the CO", lambda m: m.inertia[1, 1]),
    ("inertia_zz", "kg m^2", "yaw moment of inertia about the CO", lambda m: m.inertia[2, 2]),
)


def _movable(s: Any, metric: str):
    movable = s.vehicle.mass.movable
    if movable is None:
        raise ModelError(f"metric {metric!r}: vehicle '{s.model.vehicle.name}' has no movable mass")
    return movable


# the internal layout as metrics of p (objectives and constraints of designs that size it)
LAYOUT_METRICS = (
    ("battery_mass", "kg", "mass of the movable (battery) mass", lambda s: _movable(s, "battery_mass").mass),
    (
        "rail_travel",
        "m",
        "travel of the sliding mass, x_range[1] - x_range[0]",
        lambda s: _movable(s, "rail_travel").x_range[1] - _movable(s, "rail_travel").x_range[0],
    ),
    (
        "ballast_capacity",
        "kg",
        "stroke of the buoyancy engine, net_buoyancy_range[1] - net_buoyancy_range[0]",
        lambda s: s.vehicle.mass.ballast.net_buoyancy_range[1] - s.vehicle.mass.ballast.net_buoyancy_range[0],
    ),
)


__all__ = [
    "LAYOUT_METRICS",
    "MASS_METRICS",
    "energy_model",
    "local_net_buoyancy",
    "mass_properties_at",
    "mean_power",
    "range_per_energy",
]
