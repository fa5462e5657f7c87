"""Optional parts of a vehicle definition: the structure of a lifting surface (for its mass
budget, :mod:`glider_casadi.surface_mass`) and the energy model (``range_per_energy`` and the
endurance metrics). Defined apart from :mod:`glider_casadi.vehicle`, which holds them as
optional fields (None: off, the vehicle as before)."""

from __future__ import annotations

from dataclasses import dataclass

from glider_casadi.field_checks import check_interval, check_nonneg, check_positive, require


@dataclass(frozen=True)
class SurfaceStructure:
    """Material and structure of a lifting surface, for its mass, displaced volume, CG, CB and
    inertia (:mod:`glider_casadi.surface_mass`; none when a surface has no ``structure``).

    kind: "solid" (the whole NACA section of material) or "shell" (a sealed hollow skin of
    ``shell_thickness`` [m] along the section's perimeter); density [kg/m^3] of the material.
    Both displace the full section volume.
    """

    density: float
    kind: str = "solid"
    shell_thickness: float = 0.0

    def __post_init__(self):
        require(self.kind in ("solid", "shell"), "structure.kind", "'solid' or 'shell'", self.kind)
        check_interval("structure.density", self.density, 0.0, 25000.0, "kg/m^3", lo_open=True)
        if self.kind == "shell":
            check_interval("structure.shell_thickness", self.shell_thickness, 0.0, 0.05, "m", lo_open=True)
        else:
            check_nonneg("structure.shell_thickness", self.shell_thickness, "m")


@dataclass(frozen=True)
class EnergyModel:
    """Energy use of the vehicle for ``range_per_energy`` and the endurance metrics.

    pump_efficiency [-] of the buoyancy engine (hydraulic work / electric energy), hotel_power
    [W] drawn continuously (sensors, computer, attitude actuators), battery_energy [J] usable.
    Without an energy model the pump is ideal and there is no hotel load (today's numbers).
    """

    pump_efficiency: float = 1.0
    hotel_power: float = 0.0
    battery_energy: float = 3.6e6

    def __post_init__(self):
        check_interval("energy.pump_efficiency", self.pump_efficiency, 0.0, 1.0, "-", lo_open=True)
        check_nonneg("energy.hotel_power", self.hotel_power, "W")
        check_positive("energy.battery_energy", self.battery_energy, "J")


__all__ = ["EnergyModel", "SurfaceStructure"]
