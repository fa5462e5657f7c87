"""The ocean the glider flies in: water that changes with depth (density, pressure,
temperature) and its effect on net buoyancy (notes/ocean.md)."""

from glider_casadi.ocean.local import SEA_PARAMETERS, ballast_for, local_net_buoyancy, trim_water, with_sea
from glider_casadi.ocean.profile import OceanProfile, OceanProfileError

__all__ = [
    "SEA_PARAMETERS",
    "OceanProfile",
    "OceanProfileError",
    "ballast_for",
    "local_net_buoyancy",
    "trim_water",
    "with_sea",
]
