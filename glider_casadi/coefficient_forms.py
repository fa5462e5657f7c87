"""Model forms of the dimensionless ``[coefficients]`` that glider operators' flight models use
(the options of :class:`glider_casadi.vehicle.FlightCoefficients`).

* ``drag_scaling``: the zero-lift drag coefficient C_D0 as a constant ("constant", the default),
  times (q/q_ref)^s ("dynamic-pressure", q = rho V^2 / 2 [Pa], the Seaglider basestation's
  b q^s with s = -1/4, Eriksen et al. 2001) or times (Re/Re_ref)^s ("reynolds", Re = V l / nu
  with l the reference_length and nu the vehicle's kinematic_viscosity). s is ``drag_exponent``
  and q_ref [Pa] or Re_ref [-] is ``drag_reference``; both are entries of p.
* ``angle_unit``: "rad" (default) or "deg": the unit of the angle of attack in the lift and
  induced-drag terms, so C_L is per rad or per degree and C_D per rad^2 or per degree^2, as the
  source states them (the basestation's hd_a [1/deg], hd_c [1/deg^2]). The lateral and moment
  coefficients stay per radian.
* ``force_density``: "sample" (default: the forces scale with the water density of p, which
  steady_glides and calibrate set per sample) or "reference" (the forces use the fixed
  ``reference_density`` rho0 [kg/m^3], an entry of p, as the basestation's q = rho0 U^2 / 2;
  the buoyancy keeps the sample density).

All functions take numbers or CasADi expressions.
"""

from __future__ import annotations

import math

from glider_casadi.field_checks import check_interval, check_positive, require

DRAG_SCALINGS = ("constant", "dynamic-pressure", "reynolds")
ANGLE_UNITS = ("rad", "deg")
FORCE_DENSITIES = ("sample", "reference")


def check_forms(c) -> None:
    """Validate the form options of a FlightCoefficients ``c`` (strings and their numbers)."""
    require(
        c.drag_scaling in DRAG_SCALINGS,
        "coefficients.drag_scaling",
        "'constant' (C_D0), 'dynamic-pressure' (C_D0 (q/q_ref)^s) or 'reynolds' (C_D0 (Re/Re_ref)^s)",
        c.drag_scaling,
    )
    require(
        c.angle_unit in ANGLE_UNITS,
        "coefficients.angle_unit",
        "'rad' (C_L per rad, C_D per rad^2) or 'deg' (per degree, per degree^2)",
        c.angle_unit,
    )
    require(
        c.force_density in FORCE_DENSITIES,
        "coefficients.force_density",
        "'sample' (forces at the water density) or 'reference' (at reference_density, rho0)",
        c.force_density,
    )
    check_interval("coefficients.drag_exponent", c.drag_exponent, -1.0, 1.0, "-")
    check_positive("coefficients.drag_reference", c.drag_reference, "Pa or -")
    check_interval("coefficients.reference_density", c.reference_density, 900.0, 1100.0, "kg/m^3")


def force_density(c, water_density):
    """The density [kg/m^3] the coefficient forces use."""
    return c.reference_density if c.force_density == "reference" else water_density


def angle_in_unit(c, alpha):
    """The angle of attack [rad] in the unit of C_L and C_D."""
    return alpha * (180.0 / math.pi) if c.angle_unit == "deg" else alpha


def drag_speed_factor(c, speed_squared, rho, kinematic_viscosity):
    """The factor on C_D0 at speed^2 [m^2/s^2]: 1, (q/q_ref)^s or (Re/Re_ref)^s; ``speed_squared``
    should be kept off zero by the caller (negative powers of 0)."""
    if c.drag_scaling == "constant":
        return 1.0
    if c.drag_scaling == "dynamic-pressure":
        return (0.5 * rho * speed_squared / c.drag_reference) ** c.drag_exponent
    reynolds = speed_squared**0.5 * c.reference_length / kinematic_viscosity
    return (reynolds / c.drag_reference) ** c.drag_exponent


def describe_forms(c) -> str:
    """One line: the drag, angle unit and density forms of ``c``."""
    drag = {
        "constant": "D = q S (C_D0 + C_D a^2)",
        "dynamic-pressure": "D = q S (C_D0 (q/q_ref)^s + C_D a^2)",
        "reynolds": "D = q S (C_D0 (Re/Re_ref)^s + C_D a^2)",
    }[c.drag_scaling]
    rho = "rho0 = reference_density" if c.force_density == "reference" else "rho = the sample's water density"
    return f"{drag}, L = q S (C_L0 + C_L a), a in {c.angle_unit}, q = rho V^2/2 with {rho}"
