"""Net buoyancy from a vehicle's ``[buoyancy]`` model (hull volume, compressibility, thermal
expansion) and the buoyancy engine's pumped volume."""

from __future__ import annotations

import numpy as np

from glider_casadi.arguments import model_argument
from glider_casadi.errors import ModelError


def net_buoyancy_expression(vehicle, drive_cc, density, pressure, temperature):
    """Net buoyancy m0 [kg] (heavy positive) of a vehicle with a ``[buoyancy]`` model:
    m - rho (V_h (1 - eps P + a_T (T - T_ref)) + V_bp), V_bp = drive_cc 1e-6 m^3, P gauge [Pa],
    T [deg C], m the vehicle's mass (numbers or CasADi expressions)."""
    b = vehicle.buoyancy
    volume = (
        b.hull_volume
        * (1 - b.compressibility * pressure + b.thermal_expansion * (temperature - b.reference_temperature))
        + drive_cc * 1e-6
    )
    return vehicle.mass.neutral_mass - density * volume


def net_buoyancy(model, buoyancy_drive, density=None, pressure=0.0, temperature=None, p=None) -> np.ndarray:
    """Net buoyancy [kg] from the buoyancy engine's volume [cm^3, positive = more buoyant], the
    water density [kg/m^3] (default the parameter vector's), gauge pressure [Pa] and temperature
    [deg C] (default the model's reference), by the vehicle's ``[buoyancy]`` model."""
    vehicle = model_argument(model).vehicle_at(p)
    if vehicle.buoyancy is None:
        raise ModelError(
            f"vehicle '{vehicle.name}' has no [buoyancy] model (hull volume, compressibility); "
            "give net_buoyancy in kg instead"
        )
    density = vehicle.water_density if density is None else density
    temperature = vehicle.buoyancy.reference_temperature if temperature is None else temperature
    return np.asarray(
        net_buoyancy_expression(
            vehicle,
            np.asarray(buoyancy_drive, float),
            np.asarray(density, float),
            np.asarray(pressure, float),
            np.asarray(temperature, float),
        )
    )


def given_net_buoyancy(model, p, net_buoyancy_kg, buoyancy_drive, pressure, temperature) -> float | None:
    """The net buoyancy a trim request means: ``net_buoyancy_kg``, or that of ``buoyancy_drive``
    [cm^3] at the density of ``p`` (not both)."""
    if buoyancy_drive is None:
        return net_buoyancy_kg
    if net_buoyancy_kg is not None:
        raise ModelError("give net_buoyancy [kg] or buoyancy_drive [cm^3], not both")
    return float(net_buoyancy(model, buoyancy_drive, None, pressure, temperature, p))
