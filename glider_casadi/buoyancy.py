"""Net buoyancy from a vehicle's ``[buoyancy]`` model (hull volume, compressibility, thermal
expansion) and the buoyancy engine's pumped volume."""

from __future__ import annotations

import numpy as np

from glider_casadi.arguments import model_argument
from glider_casadi.buoyancy_forms import net_buoyancy_expression
from glider_casadi.errors import ModelError


def net_buoyancy(model, buoyancy_drive, density=None, pressure=0.0, temperature=None, p=None) -> np.ndarray:
    """Net buoyancy [kg] from the buoyancy engine's volume [cm^3, positive = more buoyant], the
    water density [kg/m^3] (default the parameter vector's), gauge pressure [Pa] and temperature
    [deg C] (default the model's reference), by the vehicle's ``[buoyancy]`` model:

        m0 = m - rho V,   V = V_h f(P, T) + V_bp g(P, T)

    with m the vehicle's mass (static + movable) [kg], V_h ``buoyancy.hull_volume`` [m^3],
    V_bp = 1e-6 ``buoyancy_drive`` [m^3], kappa ``buoyancy.compressibility`` [1/Pa], a_T
    ``buoyancy.thermal_expansion`` [1/K], T_ref ``buoyancy.reference_temperature`` [deg C], and
    the forms chosen in the vehicle's ``[buoyancy]`` table:

    - ``compression = "linear"`` (default): f = 1 - kappa P + a_T (T - T_ref), first order in
      P and T (the form of gliderflight and most flight models);
    - ``compression = "exponential"``: f = exp(-kappa P + a_T (T - T_ref)), the Seaglider
      basestation's form (Eriksen et al. 2001; exact for constant kappa and a_T);
    - ``compress_pumped_volume = false`` (default): g = 1, the pumped volume is not compressed
      (an external bladder of incompressible oil);
    - ``compress_pumped_volume = true``: g = f, the pumped volume is compressed with the hull
      (the basestation's volmax + vbd model, where the VBD volume is part of the compressed
      displacement).

    buoyancy_drive: engine volume V_bp [cm^3]; p: parameter vector [SI] (default the model's).
    """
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
