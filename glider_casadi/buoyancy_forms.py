"""The volume laws of a ``[buoyancy]`` model: the hull's volume factor under pressure and
temperature, the displaced volume with the pumped volume, and the net buoyancy they give (pure
formulas on numbers or CasADi expressions; :mod:`glider_casadi.buoyancy` is the user-facing API)."""

from __future__ import annotations

import casadi as ca
import numpy as np


def volume_factor(buoyancy, pressure, temperature):
    """The hull's volume factor f(P, T) of a ``[buoyancy]`` model: 1 - kappa P + a_T (T - T_ref)
    ("linear") or exp(-kappa P + a_T (T - T_ref)) ("exponential"); P gauge [Pa], T [deg C]
    (numbers, arrays or CasADi expressions)."""
    argument = -buoyancy.compressibility * pressure + buoyancy.thermal_expansion * (
        temperature - buoyancy.reference_temperature
    )
    if buoyancy.compression != "exponential":
        return 1 + argument
    return ca.exp(argument) if isinstance(argument, (ca.SX, ca.MX, ca.DM)) else np.exp(argument)


def displaced_volume(buoyancy, drive_cc, pressure, temperature):
    """Displaced volume [m^3] of a ``[buoyancy]`` model: V_h f(P, T) + V_bp, with V_bp =
    drive_cc 1e-6 m^3 multiplied by f(P, T) too when ``compress_pumped_volume``."""
    factor = volume_factor(buoyancy, pressure, temperature)
    pumped = drive_cc * 1e-6
    if buoyancy.compress_pumped_volume:
        return (buoyancy.hull_volume + pumped) * factor
    return buoyancy.hull_volume * factor + pumped


def net_buoyancy_expression(vehicle, drive_cc, density, pressure, temperature):
    """Net buoyancy m0 [kg] (heavy positive) of a vehicle with a ``[buoyancy]`` model:
    m - rho V(P, T) with V of :func:`displaced_volume`, P gauge [Pa], T [deg C], m the vehicle's
    mass (numbers or CasADi expressions)."""
    volume = displaced_volume(vehicle.buoyancy, drive_cc, pressure, temperature)
    return vehicle.mass.neutral_mass - density * volume
