"""Added mass of the geometry build-up (theory §2.1-§2.3): Lamb's spheroidal hull, strip
theory of the lifting surfaces, and the surfaces' 2-D Munk couples (already in their
quarter-chord lift, so the model subtracts them from the added-mass Coriolis term)."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from glider_casadi import geometry
from glider_casadi.frames import skew
from glider_casadi.hydro_coefficients import surface_coefficients
from glider_casadi.vehicle import LiftingSurface, Vehicle

Expr = Any


# ----------------------------------------------------------------------------- added mass helpers
def _transport(matrix, r):
    """Move a 6x6 added-mass matrix from point r to the CO: H(r)^T M H(r) (theory §2.1)."""
    h = ca.vertcat(ca.horzcat(ca.DM.eye(3), skew(r).T), ca.horzcat(ca.DM.zeros(3, 3), ca.DM.eye(3)))
    return h.T @ matrix @ h


def hull_added_mass(vehicle: Vehicle) -> Expr:
    """Lamb added mass of the spheroidal hull about the CO, diag(k1 m, k2 m, k2 m, 0, k' I, k' I)."""
    hull = vehicle.hull
    a, b = geometry.hull_semi_axes(hull)
    k1, k2, kp = geometry.lamb_k_factors(hull)
    m_f = vehicle.water_density * geometry.hull_volume(hull)
    i_fy = m_f * (a**2 + b**2) / 5
    centre = ca.diag(ca.vertcat(k1 * m_f, k2 * m_f, k2 * m_f, 0, kp * i_fy, kp * i_fy))
    return _transport(centre, ca.vertcat(hull.x_center, 0, 0))


def surface_frames(surface: LiftingSurface, vertical: bool, s, side):
    """Strip position r [m], plate normal n and span axis of a strip at span station s."""
    x = geometry.quarter_chord_x(surface, s)
    if vertical:
        return ca.vertcat(x, 0, surface.z - s), ca.DM([0, 1, 0]), ca.DM([0, 0, 1])
    return ca.vertcat(x, side * s, surface.z), ca.DM([0, 0, 1]), ca.DM([0, 1, 0])


def _added_mass_strips(vehicle: Vehicle, surface: LiftingSurface, vertical: bool):
    """Added-mass strips: (mu [kg], mid-chord position r [m], normal n, span axis, pitch inertia [kg m^2]).

    mu = K3D rho pi c^2/4 ds acts normal to the plate at mid-chord; the section's own pitch
    inertia rho pi c^4/128 ds acts about the span axis (theory §2.2).
    """
    k3d = surface_coefficients(vehicle, surface, vertical).added_mass_factor
    rho = vehicle.water_density
    for s, chord, weight, side in geometry.surface_strips(surface, vertical):
        r, n, span_axis = surface_frames(surface, vertical, s, side)
        r_mid = r - ca.vertcat(chord / 4, 0, 0)
        yield (k3d * rho * np.pi * chord**2 / 4 * weight, r_mid, n, span_axis, rho * np.pi * chord**4 / 128 * weight)


def surface_added_mass(vehicle: Vehicle, surface: LiftingSurface, vertical: bool) -> Expr:
    """Strip-theory added mass of a surface: sum mu_i xi_i xi_i^T + section pitch inertia."""
    total = ca.DM.zeros(6, 6)
    for mu, r_mid, n, span_axis, pitch in _added_mass_strips(vehicle, surface, vertical):
        xi = ca.vertcat(n, ca.cross(r_mid, n))
        rot = ca.vertcat(ca.DM.zeros(3, 1), span_axis)
        total = total + mu * (xi @ xi.T) + pitch * (rot @ rot.T)
    return total


def surface_munk_couple(vehicle: Vehicle, surface: LiftingSurface, vertical: bool, nu: Expr) -> Expr:
    """Sum of the strips' 2-D Munk couples mu (n.v)((n x v).e_s) e_s [N m] at local velocity v.

    Lift applied at the quarter chord already contains this couple (for a flat plate
    L c/4 = rho pi c^2/4 u w about mid-chord), so the model subtracts it from the added-mass
    Coriolis term of the surfaces (theory §2.3: count the Munk moment once).
    """
    total = ca.DM.zeros(3, 1)
    for mu, r_mid, n, span_axis, _ in _added_mass_strips(vehicle, surface, vertical):
        vel = nu[0:3] + ca.cross(nu[3:6], r_mid)
        total = total + mu * ca.dot(n, vel) * ca.dot(ca.cross(n, vel), span_axis) * span_axis
    return total
