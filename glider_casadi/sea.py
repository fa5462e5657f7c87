"""The water at the vehicle (``[sea]``): gauge pressure and temperature beside the density
``water_density``, and the change of displaced volume they cause (theory §13, the ocean).

The model's ``net_buoyancy`` input is the ballast setting: the net buoyancy at the reference
state (``reference_density``, zero gauge pressure, the ``[buoyancy]`` reference temperature),
where the displaced volume V_ref follows from the mass budget. In other water the hull displaces

    V = V_ref + V_h (f(P, T) - 1) + V_p (g(P, T) - 1),   m0_local = m - rho V,

with V_h the compressible hull volume (``[buoyancy].hull_volume``), V_p = V_ref - V_ff - V_h the
rest (the pumped volume), f the hull's volume factor and g = f or 1 (``compress_pumped_volume``);
without a ``[buoyancy]`` table the hull is incompressible (f = g = 1) and only rho acts.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from glider_casadi.buoyancy_forms import volume_factor
from glider_casadi.field_checks import check_interval


@dataclass(frozen=True)
class SeaState:
    """Gauge pressure [Pa], temperature [deg C] and horizontal current [m/s, north and east]
    of the water at the vehicle (``[sea]``).

    Pressure and temperature compress and expand the hull by the ``[buoyancy]`` model's
    compressibility and thermal expansion (no effect without one). Default: 0 Pa and the
    ``[buoyancy]`` reference temperature (10 deg C without one), the reference state the ballast
    is stated at. The current moves the water: the model's velocities (u, v, w, p, q, r) are
    relative to the water, the position rates over ground add the current (Fossen's relative
    velocity nu_r = nu - nu_c; a uniform current changes no force). Default: still water.
    """

    pressure: float = 0.0
    temperature: float = 10.0
    current_north: float = 0.0
    current_east: float = 0.0

    def __post_init__(self):
        check_interval("sea.pressure", self.pressure, -1e5, 1.2e8, "Pa")
        check_interval("sea.temperature", self.temperature, -5.0, 40.0, "deg C")
        check_interval("sea.current_north", self.current_north, -5.0, 5.0, "m/s")
        check_interval("sea.current_east", self.current_east, -5.0, 5.0, "m/s")


def sea_displacement(vehicle, volume, center, free_flooding_volume):
    """Displaced volume [m^3] and its centre [m] in the vehicle's water from those at the
    reference state (``volume``, ``center``): the hull part V_h changes by V_h (f - 1) at the
    neutral hull's centre of buoyancy, the rest V_p = volume - V_ff - V_h by V_p (g - 1) at the
    ballast position (numbers or CasADi expressions)."""
    table = vehicle.buoyancy
    if table is None:
        return volume, center
    sea = vehicle.sea
    factor = volume_factor(table, sea.pressure, sea.temperature)
    hull = table.hull_volume
    rest = volume - free_flooding_volume - hull
    d_hull = hull * (factor - 1)
    d_rest = rest * (factor - 1) if table.compress_pumped_volume else 0.0
    new_volume = volume + d_hull + d_rest
    shifted = (
        volume * center
        + d_hull * ca.vertcat(*vehicle.mass.buoyancy_center)
        + d_rest * ca.vertcat(*vehicle.mass.ballast.position)
    )
    return new_volume, shifted / new_volume


__all__ = ["SeaState", "sea_displacement"]
