"""The seed paper's printed forms (eq. 16 matrix model, rotation matrix, margins, radius, range,
restoring row) evaluated with our geometry beside the corrected values: the errors table of the
paper study (theory §11)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from glider_casadi.coefficient_report import model_damping_derivatives
from glider_casadi.dynamics import GliderModel, mass_properties, restoring_forces
from glider_casadi.errors import GliderError
from glider_casadi.frames import rot_zyx
from glider_casadi.geometry import hull_volume
from glider_casadi.hydro import GeometryHydrodynamics
from glider_casadi.linearize import LinearModel
from glider_casadi.stability import LqrDesign, StabilityMargins, design_lqr
from glider_casadi.trim import TrimPoint
from studies.paper_claims import (
    HULL_LIFT_SLOPE_CLOSED_BODY,
    OPERATING_SPEED,
    PAPER,
    PUMP_EFFICIENCY,
    RANGE_ENERGY_J,
    PairMetrics,
    wing_of,
)


def paper_longitudinal_model(model: GliderModel, trim: TrimPoint) -> tuple[np.ndarray, np.ndarray]:
    """The paper's eq. 16 as printed: M x_dot = C_d x + D u with X_w, X_q in the heave row, the
    strip formulas X_u = -rho v S_H C_DH, X_w, Z_q = M_w = -rho v S_w C_LW x_w, M_q = ... x_w^2,
    no added mass, no Coriolis terms; evaluated with our geometry (theory §4(a), §8, §11).

    Choices the paper leaves open, made here: C_LW is the wing lift slope (so the strip terms
    carry the factor-2 error of theory §11 item 5); the hull's lift slope C_La,H in X_w is
    0 (a closed body has no potential lift, theory §4(c)); the heave row's "X_q" is the
    paper's Z_q formula (no separate X_q is given); x_w is the wing lever, positive aft; the
    input column uses our elevator derivatives Z_ds, M_ds (the paper's delta_s sign is unknown).
    The paper's scalar eq. 14 has Z_w, Z_q; the matrix form, rendered here, has X_w, X_q.
    """
    v = model.vehicle
    hydro = GeometryHydrodynamics(v)
    wing = hydro.coefficients()["wing"]
    rho, vel = v.water_density, OPERATING_SPEED
    hull_area = math.pi * v.hull.diameter**2 / 4
    cd_hull = float(hydro.hull_drag_coefficient())
    x_w = -wing_of(v).x  # lever, positive aft as the paper's x_w
    a_w = float(wing.lift_slope)
    s_w = float(wing.area)
    X_u = -rho * vel * hull_area * cd_hull
    X_w = -0.5 * rho * vel * (hull_area * (HULL_LIFT_SLOPE_CLOSED_BODY + cd_hull) + s_w * 2 * a_w)
    Z_q = -rho * vel * s_w * a_w * x_w
    M_w = -rho * vel * s_w * a_w * x_w
    M_q = -rho * vel * s_w * a_w * x_w**2
    X_q = Z_q  # the paper's heave row carries "X_w, X_q"; its X_q is the Z_q formula
    props = mass_properties(v, trim.control("net_buoyancy"), trim.controls.get("movable_mass_x"), 0.0)
    x_g, z_g = float(props.cg[0]), float(props.cg[2])
    i_yy = float(np.array(props.inertia)[1, 1])
    w_net = trim.control("net_buoyancy") * v.gravity
    weight = float(props.mass) * v.gravity
    th = trim.theta
    m = float(props.mass)
    mass = np.array([[m, 0, m * z_g, 0], [0, m, -m * x_g, 0], [m * z_g, -m * x_g, i_yy, 0], [0, 0, 0, 1]])
    cd = np.array(
        [
            [X_u, 0, 0, -w_net * math.cos(th)],
            [0, X_w, X_q, -w_net * math.sin(th)],
            [0, M_w, M_q, -weight * z_g * math.cos(th)],
            [0, 0, 1, 0],
        ]
    )
    d = model_damping_derivatives(model, trim.p)
    dvec = np.array([0.0, d["Z_ds"], d["M_ds"], 0.0])
    a = np.linalg.solve(mass, cd)
    b = np.linalg.solve(mass, dvec)[:, None]
    return a, b


def paper_form_gain(paper_model: tuple[np.ndarray, np.ndarray], trim: TrimPoint):
    """LQR gain (Q = I, R = 1) of the paper's printed eq. 16 model (A, B of
    :func:`paper_longitudinal_model` at ``trim``), rounded, or the failure."""
    a_paper, b_paper = paper_model
    try:
        paper_lin = LinearModel(a_paper, b_paper, ("u", "w", "q", "theta"), ("elevator",), "longitudinal", trim)
        return [round(float(v), 4) for v in design_lqr(paper_lin, np.eye(4), np.eye(1)).K.ravel()]
    except GliderError as exc:
        return f"not stabilisable: {exc}"


def paper_rotation_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    """The seed paper's printed rotation matrix (garbled, theory §1 / §11 item 2)."""
    s, c = math.sin, math.cos
    return np.array(
        [
            [
                c(theta) * c(phi),
                s(phi) * s(theta) * c(psi) - c(phi) * s(psi),
                c(phi) * s(theta) * c(psi) + s(phi) * s(psi),
            ],
            [
                c(theta) * c(psi),
                c(phi) * c(psi) + s(phi) * s(theta) * s(psi),
                -s(phi) * c(psi) + c(phi) * s(theta) * s(psi),
            ],
            [-s(theta), s(phi) * c(theta), c(phi) * c(theta)],
        ]
    )


def paper_error_rows(
    models: dict[str, GliderModel],
    base: PairMetrics,
    lqr_paper: dict[str, LqrDesign],
    lqr_bryson: dict[str, LqrDesign],
    margins: dict[str, StabilityMargins],
    paper_models: dict[str, tuple[np.ndarray, np.ndarray]],
    paper_gains: dict[str, Any],
) -> list[dict[str, Any]]:
    """The paper's errors (theory §11) with as-printed and corrected numbers side by side;
    ``paper_models``, ``paper_gains``: each glider's eq. 16 model as printed and its LQR gain
    (:func:`paper_longitudinal_model`, :func:`paper_form_gain`)."""
    rows = []
    k = "rectangular"
    model, trim = models[k], base.own[k]
    v = model.vehicle
    # 1 and 5: strip-theory derivatives and the heave row of C_d
    hydro = GeometryHydrodynamics(v)
    wing = hydro.coefficients()["wing"]
    rho, vel, lever = v.water_density, OPERATING_SPEED, -wing_of(v).x
    a_w, s_w = float(wing.lift_slope), float(wing.area)
    d_trim = margins[k].derivatives
    rows.append(
        {
            "item": "strip-theory Z_q, M_w (wing): -rho v S C_LW x_w vs -1/2 rho v S C_La l_w [N s]",
            "as_printed": -rho * vel * s_w * a_w * lever,
            "corrected": -0.5 * rho * vel * s_w * a_w * lever,
            "full_model": {
                "Z_q hydrodynamic": d_trim["Z_q_hydro"],
                "Z_q total": d_trim["Z_q_total"],
                "M_w hydrodynamic": d_trim["M_w_hydro"],
                "M_w total": d_trim["M_w_total"],
            },
            "note": "full model at the trim: 'hydrodynamic' = wing, tail and hull lift/cross-flow; 'total' adds "
            "the added-mass Coriolis terms: (m - X_udot) u0 in Z_q and the hull Munk moment in M_w, "
            "which makes M_w > 0 (statically unstable in pitch; BG restores it)",
        }
    )
    rows.append(
        {
            "item": "strip-theory M_q (wing): -rho v S C_LW x_w^2 vs -1/2 rho v S C_La l_w^2 [N m s]",
            "as_printed": -rho * vel * s_w * a_w * lever**2,
            "corrected": -0.5 * rho * vel * s_w * a_w * lever**2,
            "full_model": {"M_q hydrodynamic": d_trim["M_q_hydro"], "M_q total": d_trim["M_q_total"]},
            "note": "the tail dominates M_q in the full model",
        }
    )
    eig_paper = np.linalg.eigvals(paper_models[k][0])
    k_paper = paper_gains[k]
    rows.append(
        {
            "item": "eq. 16 matrix form as printed (X_w, X_q in the heave row, no added mass/Coriolis; choices "
            "in paper_longitudinal_model) vs exact Jacobian",
            "as_printed": {"eigenvalues": [[e.real, e.imag] for e in eig_paper], "lqr_K": k_paper},
            "corrected": {
                "eigenvalues": [[e.real, e.imag] for e in lqr_paper[k].linear_model.eigenvalues()],
                "lqr_K": lqr_paper[k].K.ravel().tolist(),
            },
            "note": "heave row must hold Z_w, Z_q + (m - X_udot) u0; theta column (W-B) terms; Munk term in M_w",
        }
    )
    # 3, 4: G_V sign
    d = margins[k].derivatives
    m_u = d["mass_kg"] * d["u0_m_s"]
    sign_only = 1 - d["M_w_hydro"] * (d["Z_q_hydro"] + m_u) / (d["M_q_hydro"] * d["Z_w_hydro"])
    rows.append(
        {
            "item": "vertical margin G_V: (Z_q - m u) as printed vs (Z_q + m u), z-down",
            "as_printed": margins[k].G_V_paper,
            "corrected": {
                "sign corrected, hydrodynamic derivatives": sign_only,
                "total derivatives incl. added mass and Munk": margins[k].G_V,
            },
            "note": "positive margin = stable, negative = unstable (the paper says 'non-zero = unstable'); "
            f"eigenvalue verdict: {'stable' if margins[k].eigen_stable else 'unstable'}",
        }
    )
    # 6: spiral radius
    sp = base.spiral[k]
    rows.append(
        {
            "item": "spiral radius R = m V^2/L vs R = V_h/|Omega| of the 6-DOF trim",
            "as_printed": sp.extra["paper_turn_radius_m"],
            "corrected": sp.turn_radius,
            "note": "m V^2/L ignores bank, V_h and added mass (theory §7)",
        }
    )
    # 7: range formula
    glide = base.glide[k]
    lift_to_drag = 1 / math.tan(abs(glide.flight_path_angle))
    paper_range = lift_to_drag * glide.speed**2 / (2 * v.gravity)
    m0 = abs(glide.control("net_buoyancy"))
    energy_range = PUMP_EFFICIENCY * RANGE_ENERGY_J * lift_to_drag / (m0 * v.gravity)
    rows.append(
        {
            "item": f"range R = (L/D) v^2/(2g) vs eta_p E (L/D)/(|m0| g) [m] (E = {RANGE_ENERGY_J / 1e6:g} MJ, "
            f"eta_p = {PUMP_EFFICIENCY:g} assumed)",
            "as_printed": paper_range,
            "corrected": energy_range,
            "note": "the paper's expression is a kinetic-energy glide of centimetres, not a mission range",
        }
    )
    # 2: rotation matrix
    angles_deg = (10.0, 20.0, 30.0)
    angles = tuple(math.radians(a) for a in angles_deg)
    r_paper = paper_rotation_matrix(*angles)
    r_true = np.array(rot_zyx(*angles))
    rows.append(
        {
            "item": f"rotation matrix at (phi, theta, psi) = {angles_deg} deg: ||R^T R - I||",
            "as_printed": float(np.linalg.norm(r_paper.T @ r_paper - np.eye(3))),
            "corrected": float(np.linalg.norm(r_true.T @ r_true - np.eye(3))),
            "note": "the printed matrix is not a rotation",
        }
    )
    # 10: restoring moment sixth row, evaluated with the model's mass properties at a rolled
    # attitude with the roll mass off-centre (y_g != 0)
    phi_deg, theta_deg, roll_deg = 20.0, -25.0, 30.0
    phi, theta, roll = math.radians(phi_deg), math.radians(theta_deg), math.radians(roll_deg)
    props = mass_properties(v, trim.control("net_buoyancy"), trim.controls.get("movable_mass_x"), roll)
    weight, buoy = float(props.mass) * v.gravity, v.water_density * v.gravity * float(props.displaced_volume)
    xgw = float(props.cg[0]) * weight - float(props.buoyancy_center[0]) * buoy
    ygw = float(props.cg[1]) * weight - float(props.buoyancy_center[1]) * buoy
    model_row = float(np.array(restoring_forces(v, props, phi, theta))[5, 0])
    rows.append(
        {
            "item": f"eq. 9 sixth row (yaw restoring) at phi = {phi_deg:g}, theta = {theta_deg:g} deg, "
            f"roll mass at {roll_deg:g} deg [N m]",
            "as_printed": xgw * math.cos(theta) * math.sin(phi) + ygw * math.sin(theta),
            "corrected": model_row,
            "note": "the model's g(eta) (theory §3); the printed row has the opposite sign (MSS 2013 fix)",
        }
    )
    # 8: level-flight linearisation point
    level = trim.x.copy()
    level[model.state_index("theta")] = 0.0
    level[model.state_index("u")] = OPERATING_SPEED
    level[model.state_index("w")] = 0.0
    f_level = model.residual(level, trim.u)
    rows.append(
        {
            "item": "linearising 'about steady forward speed 0.3 m/s' (u0 = 0.3, w0 = theta0 = 0): |F| [N, N m]",
            "as_printed": float(np.linalg.norm(f_level)),
            "corrected": float(np.linalg.norm(model.residual(trim.x, trim.u))),
            "note": "level flight is not an equilibrium of a buoyancy glider; we linearise at the glide",
        }
    )
    # 11: mass budget
    rows.append(
        {
            "item": f"mass budget: the paper's mass vs the displacement of its {v.hull.length:g} x "
            f"{v.hull.diameter:g} m spheroid [kg]",
            "as_printed": PAPER["mass_kg"][0],
            "corrected": float(hull_volume(v.hull)) * v.water_density,
            "note": "not a correction: the presets keep 40 kg and take the displaced volume from the mass budget "
            "(see assumptions)",
        }
    )
    # 9: Q = I
    rows.append(
        {
            "item": "LQR weights Q = I (mixed units) vs Bryson scaling: gain K [u, w, q, theta]",
            "as_printed": lqr_paper[k].K.ravel().tolist(),
            "corrected": lqr_bryson[k].K.ravel().tolist(),
            "note": "Bryson: Q_ii = 1/x_max^2, R = 1/delta_max^2 with the excursions of glider_casadi.stability",
        }
    )
    return rows
