"""Coefficient formulas of the geometry build-up (theory §4(a)/(c)): skin friction, section
and finite-wing lift slopes (Helmbold/DATCOM), Oswald efficiency, body carry-over, profile and
hull axial drag, the finite-span added-mass factor, flap effectiveness, and each lifting
surface's derived coefficients. All functions accept floats or CasADi expressions."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeAlias

import casadi as ca
import numpy as np

from glider_casadi import geometry
from glider_casadi.vehicle import Hull, LiftingSurface, Vehicle, section_thickness

# a float, or a CasADi SX/MX/DM expression (CasADi's operators do not type-check as one union)
Expr: TypeAlias = Any

# Reynolds number below which no friction law holds; C_f is held smoothly near its value there
RE_FLOOR = 1e3
MAX_THICKNESS_CHORD = 0.3  # chordwise position of maximum thickness of NACA 00xx sections


# ----------------------------------------------------------------------------- section and wing
def skin_friction(reynolds: Expr, law: str) -> Expr:
    """Flat-plate skin-friction coefficient C_f(Re) [-]: 'laminar' (Blasius 1.328/sqrt(Re)),
    'turbulent' (Prandtl-Schlichting 0.455/log10(Re)^2.58) or 'ittc' (0.075/(log10 Re - 2)^2)."""
    # smooth floor: Re + F exp(-Re/F) equals Re to 3e-7 F above 15 F, and stays >= F near V = 0
    reynolds = reynolds + RE_FLOOR * ca.exp(-reynolds / RE_FLOOR)
    if law == "laminar":
        return 1.328 / ca.sqrt(reynolds)
    if law == "turbulent":
        return 0.455 / (ca.log10(reynolds)) ** 2.58
    if law == "ittc":
        return 0.075 / (ca.log10(reynolds) - 2) ** 2
    raise ValueError(f"unknown skin-friction law {law!r}")  # validated in Hull


def section_lift_slope(thickness_ratio: Expr, factor: Expr) -> Expr:
    """2-D lift slope a0 [1/rad] = 2 pi (1 + 0.77 t/c) * factor (thickness, viscous factor)."""
    return 2 * np.pi * (1 + 0.77 * thickness_ratio) * factor


def datcom_lift_slope(a0: Expr, aspect: Expr, sweep_max_thickness: Expr) -> Expr:
    """DATCOM/Raymer finite-wing lift slope [1/rad] (incompressible, no body factor):
    2 pi A / (2 + sqrt(4 + (A/kappa)^2 (1 + tan^2 L_t))), kappa = a0/(2 pi); equals Helmbold
    for an unswept wing (theory §4(c))."""
    kappa = a0 / (2 * np.pi)
    return 2 * np.pi * aspect / (2 + ca.sqrt(4 + (aspect / kappa) ** 2 * (1 + ca.tan(sweep_max_thickness) ** 2)))


def sweep_at_chord_fraction(sweep_quarter: Expr, aspect: Expr, taper: Expr, fraction: Expr) -> Expr:
    """Sweep [rad] of the chord line at ``fraction`` from the quarter-chord sweep (theory §4(c))."""
    return ca.atan(ca.tan(sweep_quarter) - 4 / aspect * (fraction - 0.25) * (1 - taper) / (1 + taper))


def body_lift_factor(
    exposed_area: Expr, ref_area: Expr, body_diameter: Expr, span: Expr, mounted: Expr | None = None
) -> Expr:
    """DATCOM/Raymer fuselage factor (S_exp/S_ref) 1.07 (1 + d/b)^2, capped at 0.98 [-], for a
    surface mounted on a body of local diameter d; 1 for a whole surface (no exposed-root
    offset). ``mounted`` (default d > 0): whether the surface has its root cut-out; a cut-out
    where the body has shrunk (d -> 0, behind a stern) carries almost no lift across the gap."""
    factor = ca.fmin(exposed_area / ref_area * 1.07 * (1 + body_diameter / span) ** 2, 0.98)
    return ca.if_else(body_diameter > 0 if mounted is None else mounted, factor, 1.0)


def local_hull_diameter(hull: Hull, x_leading: Expr, x_trailing: Expr, nodes: int = 8) -> Expr:
    """Mean hull diameter [m] over the body-x interval of a surface's root chord (Gauss-Legendre
    over the spheroid's local diameter D sqrt(1 - ((x - x_c)/(L/2))^2), zero beyond its ends)."""
    points, weights = np.polynomial.legendre.leggauss(nodes)
    total = 0.0
    for xi, w in zip(points, weights, strict=True):
        x = 0.5 * (x_leading + x_trailing) + 0.5 * (x_leading - x_trailing) * xi
        inside = ca.fmax(1 - ((x - hull.x_center) / (hull.length / 2)) ** 2, 0)
        total = total + 0.5 * w * hull.diameter * ca.sqrt(inside + 1e-12)  # smooth at the ends (error 1e-6 D)
    return total


def oswald_efficiency(taper: Expr, aspect: Expr, sweep: Expr, body_diameter: Expr, span: Expr) -> Expr:
    """Oswald factor e [-]: Nita & Scholz planform factor e_th(taper, A, sweep [rad]) times the
    body interference factor 1 - 2 (d/b)^2 (theory §4(c), with the sign of the sweep term
    corrected)."""
    # Nita & Scholz print exp(+0.0375 L25); the exponent must be negative (the optimum taper
    # falls with sweep, as the theory page §4(c) states)
    dlam = -0.357 + 0.45 * ca.exp(-0.0375 * sweep * 180 / np.pi)
    t = ca.fmax(taper - dlam, 0.0)  # the fit is for taper - dlam >= 0; hold it at the boundary below
    f = 0.0524 * t**4 - 0.15 * t**3 + 0.1659 * t**2 - 0.0706 * t + 0.0119
    return 1 / (1 + f * aspect) * (1 - 2 * (body_diameter / span) ** 2)


def profile_drag(chord: Expr, thickness_ratio: Expr, speed: Expr, viscosity: Expr, law: str) -> Expr:
    """Section profile drag C_d0 = 2 C_f(Re_c) (1 + 2 t/c + 60 (t/c)^4) [-] (Hoerner)."""
    return 2 * skin_friction(speed * chord / viscosity, law) * (1 + 2 * thickness_ratio + 60 * thickness_ratio**4)


def hull_axial_drag_coefficient(length: Expr, diameter: Expr, speed: Expr, viscosity: Expr, law: str) -> Expr:
    """Hull axial drag on frontal area C_D,F = C_f(Re_L)[3 l/d + 4.5 (d/l)^0.5 + 21 (d/l)^2]."""
    ratio = diameter / length
    return skin_friction(speed * length / viscosity, law) * (3 / ratio + 4.5 * ca.sqrt(ratio) + 21 * ratio**2)


def complete_elliptic_e(m: Expr) -> Expr:
    """Complete elliptic integral of the second kind E(m), m = k^2 (A&S 17.3.36, |err| < 2e-8)."""
    m1 = ca.fmax(1 - m, 1e-12)
    poly = 1 + m1 * (0.44325141463 + m1 * (0.06260601220 + m1 * (0.04757383546 + m1 * 0.01736506451)))
    logp = m1 * (0.24998368310 + m1 * (0.09200180037 + m1 * (0.04069697526 + m1 * 0.00526449639)))
    return poly + logp * ca.log(1 / m1)


def finite_span_added_mass_factor(aspect: Expr) -> Expr:
    """K3D = 1/E(k), k^2 = 1 - (4/(pi A))^2: elliptic-planform added-mass ratio [-] (theory §2.2)."""
    return 1 / complete_elliptic_e(ca.fmax(1 - (4 / (np.pi * aspect)) ** 2, 0))


def flap_effectiveness(chord_fraction: Expr) -> Expr:
    """Thin-airfoil flap effectiveness tau = d(alpha_0)/d(delta) [-]."""
    theta_f = ca.acos(2 * chord_fraction - 1)
    return 1 - (theta_f - ca.sin(theta_f)) / np.pi


@dataclass(frozen=True)
class SurfaceCoefficients:
    """Derived coefficients of one lifting surface (floats, or CasADi for symbolic vehicles).

    area, exposed_area [m^2]; aspect_ratio [-]; mac [m]; section_lift_slope, lift_slope [1/rad]
    (wing-body lift slope referenced to ``area``); panel_lift_slope [1/rad] of the exposed
    strips (the finite-wing slope); carryover_lift [m^2/rad]: lift slope times area carried by
    the hull between the exposed roots (a_ref S - a_panel S_exp, acting on the centreline);
    profile_drag [-] on the MAC (for reporting; the force model evaluates each strip at its own
    chord); oswald [-]; added_mass_factor K3D [-]; control_effectiveness tau [-];
    reynolds [-] at the reference speed on the MAC; effective_angle_factor [-]: the finite-wing
    slope over the section slope (thin-airfoil, no viscous factor), the lifting-line ratio of
    the angle a section of the finite wing sees to the geometric angle (used with polars).
    """

    area: Any
    exposed_area: Any
    aspect_ratio: Any
    mac: Any
    section_lift_slope: Any
    lift_slope: Any
    panel_lift_slope: Any
    carryover_lift: Any
    profile_drag: Any
    oswald: Any
    added_mass_factor: Any
    control_effectiveness: Any
    reynolds: Any
    effective_angle_factor: Any


def surface_coefficients(vehicle: Vehicle, surface: LiftingSurface, vertical: bool) -> SurfaceCoefficients:
    """Coefficients of a wing, horizontal tail (vertical=False) or fin (vertical=True)."""
    t = section_thickness(surface.section, "section")
    area = geometry.reference_area(surface, vertical)
    exposed = geometry.exposed_area(surface, vertical)
    aspect = geometry.effective_aspect_ratio(surface, vertical)
    mac = geometry.mean_aerodynamic_chord(surface.root_chord, surface.taper)
    a0 = section_lift_slope(t, surface.section_lift_slope_factor)
    # the body's diameter where the root sits: the cut-out, or less where the hull narrows
    # towards its ends (a tail on a tapering stern carries little lift across the hull)
    local_d = local_hull_diameter(
        vehicle.hull, surface.x + surface.root_chord / 4, surface.x - 0.75 * surface.root_chord
    )
    body_d = ca.fmin(2 * surface.exposed_root_offset, local_d) if not vertical else 2 * surface.exposed_root_offset
    span = 2 * surface.span if vertical else surface.span
    sweep_t = sweep_at_chord_fraction(surface.sweep, aspect, surface.taper, MAX_THICKNESS_CHORD)
    a_wing = datcom_lift_slope(a0, aspect, sweep_t)
    a_ref = a_wing * body_lift_factor(exposed, area, body_d, span, mounted=surface.exposed_root_offset > 0)
    a_panel = a_wing * ca.fmin(1.0, a_ref * area / (a_wing * exposed))
    law = surface.skin_friction
    return SurfaceCoefficients(
        area=area,
        exposed_area=exposed,
        aspect_ratio=aspect,
        mac=mac,
        section_lift_slope=a0,
        lift_slope=a_ref,
        panel_lift_slope=a_panel,
        carryover_lift=ca.fmax(a_ref * area - a_panel * exposed, 0.0),
        profile_drag=surface.profile_drag_factor
        * profile_drag(mac, t, vehicle.reference_speed, vehicle.kinematic_viscosity, law),
        oswald=oswald_efficiency(surface.taper, aspect, surface.sweep, body_d, span),
        added_mass_factor=finite_span_added_mass_factor(aspect),
        control_effectiveness=flap_effectiveness(surface.control_chord_fraction),
        reynolds=vehicle.reference_speed * mac / vehicle.kinematic_viscosity,
        effective_angle_factor=datcom_lift_slope(section_lift_slope(t, 1.0), aspect, sweep_t)
        / section_lift_slope(t, 1.0),
    )
