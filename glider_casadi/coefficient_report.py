"""Derived coefficients of a vehicle as plain numbers: damping and control derivatives, section
data at the operating Reynolds number, the full coefficient report (``glider-casadi show``)."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from glider_casadi import geometry
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import VehicleValidationError
from glider_casadi.hydro import GeometryHydrodynamics, KCoefficientHydrodynamics, hydrodynamics_for
from glider_casadi.sections import section_polar
from glider_casadi.vehicle import Vehicle

DERIVATIVE_NAMES = {
    "X_u": ("X", "u"),
    "X_w": ("X", "w"),
    "Z_u": ("Z", "u"),
    "Z_w": ("Z", "w"),
    "Z_q": ("Z", "q"),
    "M_u": ("M", "u"),
    "M_w": ("M", "w"),
    "M_q": ("M", "q"),
    "Y_v": ("Y", "v"),
    "Y_r": ("Y", "r"),
    "Y_p": ("Y", "p"),
    "N_v": ("N", "v"),
    "N_r": ("N", "r"),
    "N_p": ("N", "p"),
    "K_v": ("K", "v"),
    "K_p": ("K", "p"),
    "K_r": ("K", "r"),
}
_FORCE_INDEX = {"X": 0, "Y": 1, "Z": 2, "K": 3, "M": 4, "N": 5}
_VEL_INDEX = {"u": 0, "v": 1, "w": 2, "p": 3, "q": 4, "r": 5}


def damping_derivatives(vehicle: Vehicle, speed: float | None = None) -> dict[str, float]:
    """Linear hydrodynamic derivatives dtau_hyd/dnu [SI] in straight level flow at ``speed``
    (default the reference speed), and control derivatives X/Z/M_delta_s, Y/N_delta_r per rad.

    These exclude the added-mass Coriolis (Munk) terms, which the model carries separately.
    """
    speed = vehicle.reference_speed if speed is None else speed
    hydro = hydrodynamics_for(vehicle)
    nu = ca.SX.sym("nu", 6)
    delta = ca.SX.sym("delta", 2)
    tau = hydro.forces(nu, delta[0], delta[1])
    jac = ca.Function("hydro_jacobian", [nu, delta], [ca.jacobian(tau, nu), ca.jacobian(tau, delta), tau])
    j_nu, j_delta, tau0 = (np.array(m) for m in jac(ca.DM([speed, 0, 0, 0, 0, 0]), ca.DM.zeros(2)))
    flaps: dict[str, np.ndarray] = {
        name: j_delta[:, k] for k, name in enumerate(("elevator", "rudder")) if _has_flap(vehicle, name)
    }
    return _derivatives(j_nu, flaps, tau0, speed)


def model_damping_derivatives(model: GliderModel, p=None, speed: float | None = None) -> dict[str, float]:
    """:func:`damping_derivatives` of the vehicle of ``p`` (default ``model.p``) from the model's
    own tau_hyd (one Jacobian function per structure, no graph built per vehicle); control
    derivatives for the flaps that are inputs of the model."""
    p = model.check_p(p)
    speed = float(p[model.param_index("reference_speed")]) if speed is None else speed
    if "hydro_jacobian" not in model.shared:
        x = ca.SX.sym("x", 12)
        u = ca.SX.sym("u", len(model.input_names))
        p_sym = ca.SX.sym("p", len(model.param_names))
        tau = model.terms(x, u, p_sym)[0]
        model.shared["hydro_jacobian"] = ca.Function(
            "hydro_jacobian", [x, u, p_sym], [ca.jacobian(tau, x[6:12]), ca.jacobian(tau, u), tau]
        )
    x0 = np.zeros(12)
    x0[6] = speed
    u0 = np.array([model.nominal_inputs()[name] for name in model.input_names])
    for name in ("elevator", "rudder"):
        if name in model.input_names:
            u0[model.input_index(name)] = 0.0
    j_nu, j_u, tau0 = (np.array(m) for m in model.shared["hydro_jacobian"](x0, u0, p))
    flaps: dict[str, np.ndarray] = {
        name: j_u[:, model.input_index(name)] for name in ("elevator", "rudder") if name in model.input_names
    }
    return _derivatives(j_nu, flaps, tau0, speed)


def _has_flap(vehicle: Vehicle, name: str) -> bool:
    surface = vehicle.horizontal_tail if name == "elevator" else vehicle.vertical_tail
    return surface is not None and surface.has_control


def _derivatives(j_nu: np.ndarray, flaps: dict[str, np.ndarray], tau0: np.ndarray, speed: float) -> dict[str, float]:
    """The named derivatives from dtau/dnu (6x6), dtau/d(flap) columns and tau at (speed, 0, ...)."""
    out = {name: float(j_nu[_FORCE_INDEX[f], _VEL_INDEX[v]]) for name, (f, v) in DERIVATIVE_NAMES.items()}
    if "elevator" in flaps:
        column = flaps["elevator"]
        out.update(X_ds=float(column[0]), Z_ds=float(column[2]), M_ds=float(column[4]))
    if "rudder" in flaps:
        column = flaps["rudder"]
        out.update(Y_dr=float(column[1]), N_dr=float(column[5]))
    out["X_uu"] = float(tau0[0, 0]) / speed**2  # X = X_uu u^2 in straight flow [kg/m]
    return out


def _num(value) -> float:
    return float(np.array(ca.DM(value)).item())


def section_summary(section: str, reynolds: float) -> dict[str, Any]:
    """The section polar at one chord Reynolds number: lift slope near zero (+-2 deg fit)
    [1/rad], C_d0, C_l,max and its angle [deg] up to 16 deg; None values when the section has no
    table and NeuralFoil is not installed."""
    try:
        polar = section_polar(section)
    except VehicleValidationError as exc:
        return {"reynolds": reynolds, "available": False, "reason": str(exc)}
    small = np.radians(np.linspace(-2, 2, 9))
    slope = float(np.polyfit(small, [float(polar.cl(a, reynolds)) for a in small], 1)[0])
    angles = np.radians(np.arange(0.0, 16.01, 0.25))
    cls = np.array([float(polar.cl(a, reynolds)) for a in angles])
    return {
        "reynolds": reynolds,
        "available": True,
        "lift_slope_near_zero_per_rad": slope,
        "lift_slope_over_2pi": slope / (2 * np.pi),
        "cd0": float(polar.cd(0.0, reynolds)),
        "cl_max": float(cls.max()),
        "alpha_cl_max_deg": float(np.degrees(angles[int(np.argmax(cls))])),
    }


def derived_coefficients(vehicle: Vehicle) -> dict[str, Any]:
    """Every derived coefficient of a vehicle as plain floats, keyed with units.

    Contains the surfaces' geometry, lift slopes and drag polar (geometry build-up), the hull
    quantities, the K coefficients (K model), the 6x6 added-mass matrix and the damping and
    control derivatives at the reference speed.
    """
    hydro = hydrodynamics_for(vehicle)
    out: dict[str, Any] = {"hydrodynamic_model": vehicle.hydro_kind, "reference_speed_m_s": vehicle.reference_speed}
    hull = vehicle.hull
    k1, k2, kp = geometry.lamb_k_factors(hull)
    out["hull"] = {
        "envelope_volume_m3": _num(geometry.hull_volume(hull)),
        "wetted_area_m2": _num(geometry.hull_wetted_area(hull)),
        "frontal_area_m2": _num(geometry.hull_frontal_area(hull)),
        "planform_area_m2": _num(geometry.hull_planform_area(hull)),
        "lamb_k1": _num(k1),
        "lamb_k2": _num(k2),
        "lamb_k_prime": _num(kp),
    }
    if isinstance(hydro, GeometryHydrodynamics):
        out["hull"]["axial_drag_coefficient_frontal"] = _num(hydro.hull_drag_coefficient())
        out["hull"]["reynolds_length"] = vehicle.reference_speed * hull.length / vehicle.kinematic_viscosity
        surfaces = {}
        for name, c in hydro.coefficients().items():
            surfaces[name] = {
                "area_m2": _num(c.area),
                "exposed_area_m2": _num(c.exposed_area),
                "aspect_ratio": _num(c.aspect_ratio),
                "mac_m": _num(c.mac),
                "reynolds_mac": _num(c.reynolds),
                "section_lift_slope_per_rad": _num(c.section_lift_slope),
                "lift_slope_per_rad": _num(c.lift_slope),
                "panel_lift_slope_per_rad": _num(c.panel_lift_slope),
                "carryover_lift_m2_per_rad": _num(c.carryover_lift),
                "profile_drag_cd0": _num(c.profile_drag),
                "oswald_e": _num(c.oswald),
                "induced_drag_factor_k": _num(1 / (np.pi * c.oswald * c.aspect_ratio)),
                "added_mass_factor_k3d": _num(c.added_mass_factor),
                "control_effectiveness_tau": _num(c.control_effectiveness),
                "section_model": getattr(vehicle, name).section_model,
                "section_at_reference_reynolds": section_summary(getattr(vehicle, name).section, _num(c.reynolds)),
            }
        out["surfaces"] = surfaces
        if vehicle.horizontal_tail is not None:
            out["downwash_gradient"] = _num(hydro.downwash_gradient())
    elif isinstance(hydro, KCoefficientHydrodynamics):  # hydrodynamics_for builds one of the two
        k = hydro.k_coefficients()  # from the dimensionless form at water_density when given so
        out["k_coefficients"] = {
            name: float(getattr(k, name))
            for name in ("K_D0", "K_D", "K_L0", "K_L", "K_M0", "K_M", "K_q", "K_beta", "K_MR", "K_p", "K_MY", "K_r")
        }
        out["munk_in_coefficients"] = k.munk_in_coefficients
    out["added_mass_6x6"] = np.array(ca.DM(hydro.added_mass())).tolist()
    out["added_mass_units"] = "rows/cols u, v, w, p, q, r: [kg] translational, [kg m] coupling, [kg m^2] rotational"
    out["damping_derivatives"] = damping_derivatives(vehicle)
    out["damping_derivatives_units"] = (
        "force/velocity [N s/m]; force/rate and moment/velocity [N s]; "
        "moment/rate [N m s]; X/Z/Y_ds, _dr [N/rad]; M/N_ds, _dr [N m/rad]; "
        "X_uu [N s^2/m^2]; at the reference speed, straight flow"
    )
    return out
