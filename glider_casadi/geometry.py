"""Planform and hull quantities (theory §2.2, §4(c)).

Every function accepts floats or CasADi expressions (it only uses CasADi's elementwise math,
which returns floats for float input), so geometry can become a decision variable.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from glider_casadi.vehicle import Hull, LiftingSurface

# Gauss-Legendre nodes per half-span and along the hull: exact for polynomials of degree
# 2n-1, so every trapezoidal strip integral (degree <= 5 in y) is exact with n = 4.
SPAN_NODES = 4
HULL_NODES = 8


# ----------------------------------------------------------------------------- planforms
def planform_area(span, root_chord, taper):
    """Area S [m^2] of a trapezoidal planform of full span ``span`` (theory §4(c))."""
    return span * root_chord * (1 + taper) / 2


def mean_aerodynamic_chord(root_chord, taper):
    """Mean aerodynamic chord c_bar [m] = (2/3) c_r (1 + l + l^2)/(1 + l)."""
    return 2.0 / 3.0 * root_chord * (1 + taper + taper**2) / (1 + taper)


def mac_spanwise_position(span, taper):
    """Spanwise position y_mac [m] of the MAC from the root: (b/6)(1 + 2l)/(1 + l)."""
    return span / 6 * (1 + 2 * taper) / (1 + taper)


def aspect_ratio(span, area):
    """Aspect ratio A = b^2 / S [-]."""
    return span**2 / area


def chord_squared_integral(span, root_chord, taper):
    """Integral of c^2 dy over the full span [m^3] (= S c_bar, theory §2.2)."""
    return planform_area(span, root_chord, taper) * mean_aerodynamic_chord(root_chord, taper)


def chord_y2_integral(span, root_chord, taper):
    """Integral of c y^2 dy over the full span [m^4] = c_r b^3 (1 + 3l)/48 (roll damping)."""
    return root_chord * span**3 * (1 + 3 * taper) / 48


def chord2_y2_integral(span, root_chord, taper):
    """Integral of c^2 y^2 dy over the full span [m^5] (roll added inertia, theory §2.2)."""
    one_minus = 1 - taper
    return root_chord**2 * span**3 / 4 * (1.0 / 3 - one_minus / 2 + one_minus**2 / 5)


def surface_strips(surface: LiftingSurface, vertical: bool):
    """Gauss-Legendre strips over the exposed part of a surface.

    Returns a list of ``(s, chord, ds_weight, side)`` where s [m] is the distance from the root
    along the span, chord [m] the local chord, ds_weight [m] the quadrature weight and side
    +1/-1 the starboard/port half (always +1 for a vertical fin, whose span is its height).
    Strips cover s in [exposed_root_offset, tip], with the chord of the full trapezoid.
    """
    tip = surface.span if vertical else surface.span / 2
    start = surface.exposed_root_offset
    nodes, weights = np.polynomial.legendre.leggauss(SPAN_NODES)
    strips = []
    sides = (1.0,) if vertical else (1.0, -1.0)
    for xi, wi in zip(nodes, weights, strict=True):  # mirror strips adjacent, so symmetric sums cancel exactly
        s = start + (tip - start) * (xi + 1) / 2
        chord = surface.root_chord * (1 - (1 - surface.taper) * s / tip)
        for side in sides:
            strips.append((s, chord, (tip - start) / 2 * wi, side))
    return strips


def exposed_area(surface: LiftingSurface, vertical: bool):
    """Planform area outside the hull [m^2] (both halves for a horizontal surface)."""
    return sum(c * w for _, c, w, _ in surface_strips(surface, vertical))


def reference_area(surface: LiftingSurface, vertical: bool):
    """Gross planform area [m^2]: the trapezoid continued to the centreline.

    A vertical fin's "span" is its height; its area is that of one half of a trapezoid of span 2h.
    """
    if vertical:
        return planform_area(2 * surface.span, surface.root_chord, surface.taper) / 2
    return planform_area(surface.span, surface.root_chord, surface.taper)


def effective_aspect_ratio(surface: LiftingSurface, vertical: bool):
    """Aspect ratio [-]; a fin mounted on the hull sees its image in the hull (factor 2)."""
    if vertical:
        return 2 * surface.span**2 / reference_area(surface, vertical=True)
    return aspect_ratio(surface.span, reference_area(surface, vertical=False))


def quarter_chord_x(surface: LiftingSurface, s):
    """x [m] of the quarter-chord point at span station s (swept back for sweep > 0)."""
    return surface.x - s * ca.tan(surface.sweep)


# ----------------------------------------------------------------------------- hull
def hull_semi_axes(hull: Hull):
    """Semi-axes (a, b) [m] of the prolate spheroid."""
    return hull.length / 2, hull.diameter / 2


def hull_volume(hull: Hull):
    """Envelope volume (4/3) pi a b^2 [m^3]."""
    a, b = hull_semi_axes(hull)
    return 4.0 / 3.0 * np.pi * a * b**2


def hull_eccentricity(hull: Hull):
    """Meridional eccentricity e = sqrt(1 - (b/a)^2) [-]."""
    a, b = hull_semi_axes(hull)
    return ca.sqrt(1 - (b / a) ** 2)


def hull_wetted_area(hull: Hull):
    """Wetted area 2 pi b^2 (1 + a/(b e) asin e) [m^2]."""
    a, b = hull_semi_axes(hull)
    e = hull_eccentricity(hull)
    return 2 * np.pi * b**2 * (1 + a / (b * e) * ca.asin(e))


def hull_frontal_area(hull: Hull):
    """Frontal area pi d^2/4 [m^2]."""
    return np.pi * hull.diameter**2 / 4


def hull_planform_area(hull: Hull):
    """Side (planform) area pi a b [m^2] (Jorgensen's A_p; the cross-flow drag itself integrates
    strips of the local diameter)."""
    a, b = hull_semi_axes(hull)
    return np.pi * a * b


def lamb_k_factors(hull: Hull):
    """Lamb's added-mass factors (k1, k2, k') of a prolate spheroid (theory §2.2)."""
    a, b = hull_semi_axes(hull)
    e = hull_eccentricity(hull)
    one_minus_e2 = (b / a) ** 2  # exact even when e rounds to 1 for very slender hulls
    ell = 2 * ca.log((1 + e) * a / b)  # = ln((1 + e)/(1 - e)) without the division by 1 - e
    alpha0 = 2 * one_minus_e2 / e**3 * (ell / 2 - e)
    beta0 = 1 / e**2 - one_minus_e2 / (2 * e**3) * ell
    k1 = alpha0 / (2 - alpha0)
    k2 = beta0 / (2 - beta0)
    kp = e**4 * (beta0 - alpha0) / ((1 + one_minus_e2) * (2 * e**2 - (1 + one_minus_e2) * (beta0 - alpha0)))
    return k1, k2, kp


def hull_strips(hull: Hull):
    """Gauss-Legendre stations along the hull: list of (x [m], local diameter [m], weight [m])."""
    a, _ = hull_semi_axes(hull)
    nodes, weights = np.polynomial.legendre.leggauss(HULL_NODES)
    out = []
    for xi, wi in zip(nodes, weights, strict=True):
        diameter = hull.diameter * np.sqrt(1 - xi**2)
        out.append((hull.x_center + a * xi, diameter, a * wi))
    return out
