"""The ocean the glider flies in: water that changes with depth (density, pressure,
temperature) and its effect on net buoyancy, and horizontal currents (theory §13)."""

from glider_casadi.ocean.current import (
    CURRENT_PARAMETERS,
    Current,
    GroundMotion,
    ground_motion,
    water_ode,
    with_current,
)
from glider_casadi.ocean.local import SEA_PARAMETERS, ballast_for, local_net_buoyancy, trim_water, with_sea
from glider_casadi.ocean.profile import OceanProfile, OceanProfileError

__all__ = [
    "CURRENT_PARAMETERS",
    "Current",
    "GroundMotion",
    "ground_motion",
    "water_ode",
    "with_current",
    "SEA_PARAMETERS",
    "OceanProfile",
    "OceanProfileError",
    "ballast_for",
    "local_net_buoyancy",
    "trim_water",
    "with_sea",
]
