"""Mass, displaced volume, CG, CB and inertia of the lifting surfaces from their geometry and
structure (``LiftingSurface.structure``, :class:`glider_casadi.vehicle_parts.SurfaceStructure`),
and the mass-budget rule that keeps the vehicle neutral when a surface changes.

Section (per unit chord, from the NACA 4-digit half-thickness y_t(x) = 5 t (0.2969 sqrt(x) -
0.1260 x - 0.3516 x^2 + 0.2843 x^3 - 0.1015 x^4), x in [0, 1], t the section's thickness ratio;
integrated numerically once per t): area a = int 2 y_t dx (a = 0.6851 t for the 4-digit family),
perimeter P = int dl over both sides, their chordwise centroids x_a, x_P (from the leading edge)
and the second moments about them (variances, per unit chord^2) s_x^2 and s_z^2 (thickness
direction: int 2 y_t^3 / 3 dx / a for the area, int y_t^2 dl / P for the perimeter).

Surface (chord c(s) = c_r (1 - (1 - lambda) s / s_tip) at the spanwise distance s from the root,
over the exposed part s in [exposed_root_offset, s_tip], both halves of a horizontal surface):

* line mass mu(s) = rho_m a c(s)^2 (solid) or rho_m tau P c(s) (shell of wall tau, thin-wall
  area tau P c); line volume a c(s)^2 for both (a shell is sealed: it displaces its outer volume);
* section centroid r(s) = (x - s tan(sweep) + (1/4 - x_c) c(s), +-s, z) for a horizontal surface,
  (x - s tan(sweep) + (1/4 - x_c) c(s), 0, z - s) for a fin (x, z: its root quarter-chord point);
* m = int mu ds, first moment int mu r ds, volume V = int a c^2 ds with centre int a c^2 r_a ds / V,
  inertia about the CO int mu [(|r|^2 I - r r^T) + spread] ds, where the section's own spread adds
  mu c^2 s_x^2 to I_yy and I_zz and mu c^2 s_z^2 to the two axes across its thickness direction
  (I_xx, I_yy for a horizontal surface; I_xx, I_zz for a fin); the strips are thin spanwise.

The integrals are Gauss-Legendre sums over :func:`glider_casadi.geometry.surface_strips`, exact
for these polynomials in s (degree <= 4).

Mass budget (the rule): the vehicle's ``mass`` budget (static mass, CG, inertia, buoyancy centre)
describes it without the surface structures. A surface structure adds its mass at its CG and its
displaced volume at its centre of volume, and trim ballast m_t = rho_ref V - m (negative: lead removed)
at the static CG keeps the vehicle neutral at its reference density (zero net buoyancy with the
ballast engine at zero), so a larger wing changes mass, volume, CG, CB and inertia and the trims
re-ballast through the sliding mass and the buoyancy engine as usual.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.geometry import surface_strips
from glider_casadi.vehicle import LiftingSurface, Vehicle, section_thickness

SURFACES = (("wing", False), ("horizontal_tail", False), ("vertical_tail", True))
SECTION_POINTS = 4001  # cosine-spaced stations of the section integrals


@dataclass(frozen=True)
class SectionConstants:
    """Per-unit-chord constants of a NACA 00xx section (see the module text): area, perimeter,
    chordwise centroids from the leading edge and variances (chordwise, across the thickness)."""

    area: float
    perimeter: float
    area_centroid: float
    perimeter_centroid: float
    area_var_x: float
    area_var_z: float
    perimeter_var_x: float
    perimeter_var_z: float


@functools.lru_cache(maxsize=32)
def section_constants(thickness_ratio: float) -> SectionConstants:
    """The section constants of the NACA 4-digit thickness form of ratio ``thickness_ratio``."""
    theta = np.linspace(0.0, math.pi, SECTION_POINTS)
    x = (1 - np.cos(theta)) / 2
    t = thickness_ratio
    y = 5 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1015 * x**4)
    area = np.trapezoid(2 * y, x)
    x_a = np.trapezoid(2 * y * x, x) / area
    var_x = np.trapezoid(2 * y * (x - x_a) ** 2, x) / area
    var_z = np.trapezoid(2 * y**3 / 3, x) / area
    dl = np.hypot(np.diff(x), np.diff(y))  # one side; the other mirrors it
    xm, ym = (x[1:] + x[:-1]) / 2, (y[1:] + y[:-1]) / 2
    perimeter = 2 * dl.sum()
    x_p = 2 * np.sum(dl * xm) / perimeter
    return SectionConstants(
        float(area),
        float(perimeter),
        float(x_a),
        float(x_p),
        float(var_x),
        float(var_z),
        float(2 * np.sum(dl * (xm - x_p) ** 2) / perimeter),
        float(2 * np.sum(dl * ym**2) / perimeter),
    )


@dataclass(frozen=True)
class SurfaceMass:
    """Mass [kg], first moment of mass [kg m] and inertia about the CO [kg m^2] of surface
    structures, their displaced volume [m^3] and its first moment [m^4] (floats or CasADi)."""

    mass: Any
    first_moment: Any
    inertia: Any
    volume: Any
    volume_moment: Any

    @property
    def cg(self) -> Any:
        return self.first_moment / self.mass

    @property
    def volume_center(self) -> Any:
        return self.volume_moment / self.volume


def surface_mass(surface: LiftingSurface, vertical: bool) -> SurfaceMass:
    """Mass properties of one surface with a structure (see the module text)."""
    structure = surface.structure
    if structure is None:
        raise ValueError("surface_mass needs a surface with a structure")
    k = section_constants(section_thickness(surface.section))
    shell = structure.kind == "shell"
    x_c = k.perimeter_centroid if shell else k.area_centroid
    var_x = k.perimeter_var_x if shell else k.area_var_x
    var_t = k.perimeter_var_z if shell else k.area_var_z
    tan_sweep = ca.tan(surface.sweep)
    mass, first, volume, vol_first = 0, ca.DM.zeros(3), 0, ca.DM.zeros(3)
    inertia = ca.DM.zeros(3, 3)
    for s, chord, weight, side in surface_strips(surface, vertical):
        line = structure.density * (structure.shell_thickness * k.perimeter * chord if shell else k.area * chord**2)
        dm = line * weight
        x_mass = surface.x - s * tan_sweep + (0.25 - x_c) * chord
        x_vol = surface.x - s * tan_sweep + (0.25 - k.area_centroid) * chord
        if vertical:
            r, r_v = ca.vertcat(x_mass, 0, surface.z - s), ca.vertcat(x_vol, 0, surface.z - s)
            spread = ca.diag(ca.vertcat(var_t, var_x, var_x + var_t)) * chord**2
        else:
            r, r_v = ca.vertcat(x_mass, side * s, surface.z), ca.vertcat(x_vol, side * s, surface.z)
            spread = ca.diag(ca.vertcat(var_t, var_x + var_t, var_x)) * chord**2
        dv = k.area * chord**2 * weight
        mass = mass + dm
        first = first + dm * r
        inertia = inertia + dm * (ca.dot(r, r) * ca.DM.eye(3) - r @ r.T + spread)
        volume = volume + dv
        vol_first = vol_first + dv * r_v
    return SurfaceMass(mass, first, inertia, volume, vol_first)


def surface_mass_budget(vehicle: Vehicle) -> SurfaceMass | None:
    """The structures of every lifting surface together, with the trim ballast of the rule (see
    the module text) included in mass, first moment and inertia; None when no surface has one."""
    parts = [
        surface_mass(getattr(vehicle, name), vertical)
        for name, vertical in SURFACES
        if getattr(vehicle, name) is not None and getattr(vehicle, name).structure is not None
    ]
    if not parts:
        return None
    mass = sum(p.mass for p in parts)
    first = sum((p.first_moment for p in parts), ca.DM.zeros(3))
    inertia = sum((p.inertia for p in parts), ca.DM.zeros(3, 3))
    volume = sum(p.volume for p in parts)
    vol_first = sum((p.volume_moment for p in parts), ca.DM.zeros(3))
    rho_ref = vehicle.reference_density  # (filled with water_density when a file leaves it out)
    assert rho_ref is not None
    ballast = rho_ref * volume - mass  # trim ballast at the static CG (neutral at rho_ref)
    r_s = ca.vertcat(*vehicle.mass.static_cg)
    inertia = inertia + ballast * (ca.dot(r_s, r_s) * ca.DM.eye(3) - r_s @ r_s.T)
    return SurfaceMass(mass + ballast, first + ballast * r_s, inertia, volume, vol_first)


__all__ = ["SectionConstants", "SurfaceMass", "section_constants", "surface_mass", "surface_mass_budget"]
