"""Nonlinear lifting line of one lifting surface (``span_model = "lifting-line"``).

A discrete horseshoe-vortex lifting line (Phillips & Snyder, "Modern adaptation of Prandtl's
classic lifting-line theory", J. Aircraft 37(4), 2000, in its planar small-angle form): the
span, tip to tip, is cut into panels at cosine-spaced stations (finer at the tips); panel j
carries a horseshoe vortex of strength Gamma_j bound on its quarter-chord segment with two legs
trailing aft along -x in the surface's plane. The induced angle at the control point of panel i's
bound segment at the control station is alpha_i,ind = (1/V_i) sum_j D_ij Gamma_j (Biot-Savart; a straight segment
induces nothing on itself). With G = Gamma/V_ref the circulation equations read

    R_i(G) = G_i - 1/2 rho_i c_i C_l(alpha_i - sum_j D_ij G_j / rho_i, Re_i) = 0,   rho_i = V_i/V_ref,

(the Kutta-Joukowski lift of the panel equals its section lift at the effective angle). For a
linear section C_l = a0 alpha this is one linear solve; for a section polar it is solved by a
fixed number of Newton steps from the linear solution along a homotopy from the linear section
to the polar (:func:`polar_circulation`), unrolled in one CasADi function that the model graph
calls, so trims, Jacobians and the optimiser stay exact; the final residual is an output
(:func:`circulation_residual`, C_l units) that the trim check reads
(:mod:`glider_casadi.trim.circulation`: a trim is rejected where it exceeds RESIDUAL_TOLERANCE).

A vertical fin on the hull sees its mirror image in the hull (the image method behind its
doubled aspect ratio): it is solved on the span 2h with the image loading equal to its own.
Panels inside the hull (|s| < exposed_root_offset) are kept as wing: the hull carries the lift
of the gross wing across it (the classical gross-wing estimate of wing-body lift); they carry no
profile drag or section moment. Induced drag is each panel's lift times its induced angle.
All functions accept floats or CasADi expressions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeAlias

import casadi as ca
import numpy as np

from glider_casadi import geometry
from glider_casadi.added_mass import surface_frames
from glider_casadi.hydro_coefficients import profile_drag, section_lift_slope
from glider_casadi.sections import section_polar
from glider_casadi.vehicle import LiftingSurface, Vehicle, section_thickness

Expr: TypeAlias = Any

# panels per half span (a fin: on its real half; its image doubles them)
HALF_PANELS = 8
# Newton steps on the circulation equations of a section polar (from the linear solution), the
# last FINAL_STEPS on the polar itself (the others on the homotopy from the linear section)
NEWTON_STEPS = 20
FINAL_STEPS = 4
# the circulation residual (C_l units) a trim accepts
RESIDUAL_TOLERANCE = 1e-6
# regularised |v| [m/s] in divisions (as hydro.SPEED_EPS)
SPEED_EPS = 1e-9
# relative regulariser of |r1 x r2|^2 in the bound-segment term (a point on the segment's line)
_COLLINEAR_EPS = 1e-14


@dataclass(frozen=True)
class Panels:
    """Spanwise panels of a lifting line (floats or CasADi expressions).

    edges_s, edges_x: span station [m] and quarter-chord x [m] of the n + 1 panel edges, tip to
    tip (increasing s); s, x, chord [m]: control point on each bound segment and chord there; width [m]:
    panel span width."""

    edges_s: list
    edges_x: list
    s: list
    x: list
    chord: list
    width: list


def _segment(px, ps, ax, as_, bx, bs, scale2):
    """Normal velocity [1/m per unit circulation] at (px, ps) of a vortex segment A -> B in the plane."""
    r1x, r1s, r2x, r2s = px - ax, ps - as_, px - bx, ps - bs
    cross = r1x * r2s - r1s * r2x
    n1 = ca.sqrt(r1x**2 + r1s**2)
    n2 = ca.sqrt(r2x**2 + r2s**2)
    dot = (bx - ax) * (r1x / n1 - r2x / n2) + (bs - as_) * (r1s / n1 - r2s / n2)
    return cross / (cross**2 + _COLLINEAR_EPS * scale2**2) * dot / (4 * np.pi)


def _trailing(px, ps, ax, as_):
    """Normal velocity at (px, ps) of a vortex from A to infinity along -x, per unit circulation."""
    rx, rs = px - ax, ps - as_
    # (d x r)_n with d = (-1, 0): -r_s ... over |d x r|^2 = r_s^2, times (1 + d.r/|r|)
    return -1.0 / rs * (1 - rx / ca.sqrt(rx**2 + rs**2)) / (4 * np.pi)


def influence_matrix(panels: Panels) -> Expr:
    """D [1/m]: induced angle times speed at panel i's bound midpoint per unit circulation on panel
    j, alpha_i V_i = sum_j D_ij Gamma_j (positive: lift of panel j lowers panel i's angle)."""
    n = len(panels.s)
    span = panels.edges_s[-1] - panels.edges_s[0]
    rows = []
    for i in range(n):
        px, ps = panels.x[i], panels.s[i]
        row = []
        for j in range(n):
            ax, as_ = panels.edges_x[j], panels.edges_s[j]
            bx, bs = panels.edges_x[j + 1], panels.edges_s[j + 1]
            # horseshoe: infinity -> A, A -> B, B -> infinity (legs trailing aft)
            w = _trailing(px, ps, bx, bs) - _trailing(px, ps, ax, as_)
            if i != j:  # a straight segment induces nothing on its own line
                w = w + _segment(px, ps, ax, as_, bx, bs, span**2)
            row.append(w)
        rows.append(ca.horzcat(*row))
    return ca.vertcat(*rows)


def planform_panels(edges_s, edges_x, control_s, chord_at) -> Panels:
    """Panels between the given edge stations (span [m] and quarter-chord x [m], tip to tip),
    controlled at ``control_s`` [m] on each bound segment, with the chord ``chord_at(s)`` [m] there."""
    x = [
        xa + (sc - sa) / (sb - sa) * (xb - xa)
        for sa, sb, xa, xb, sc in zip(edges_s[:-1], edges_s[1:], edges_x[:-1], edges_x[1:], control_s, strict=True)
    ]
    width = [b - a for a, b in zip(edges_s[:-1], edges_s[1:], strict=True)]
    return Panels(list(edges_s), list(edges_x), list(control_s), x, [chord_at(si) for si in control_s], width)


def cosine_stations(half_span: Expr, half_panels: int = HALF_PANELS) -> tuple[list, list]:
    """Edge stations and control stations [m] tip to tip: y = -b/2 cos theta at equal steps of
    theta (finer at the tips, the root an edge), controls at the theta midpoints. With these the
    discrete lifting line is exact for the elliptic wing at any panel count (it equals Glauert's
    collocation) and converges fast for others."""
    theta = np.pi * np.arange(2 * half_panels + 1) / (2 * half_panels)
    mid = (theta[:-1] + theta[1:]) / 2
    return [-half_span * float(np.cos(t)) for t in theta], [-half_span * float(np.cos(t)) for t in mid]


def surface_panels(surface: LiftingSurface, vertical: bool, half_panels: int = HALF_PANELS) -> Panels:
    """Panels of a wing or tail (tip to tip) or of a fin and its image in the hull (span 2h)."""
    tip = surface.span if vertical else surface.span / 2
    edges, controls = cosine_stations(tip, half_panels)
    xs = [geometry.quarter_chord_x(surface, ca.fabs(s)) for s in edges]
    return planform_panels(
        edges, xs, controls, lambda s: surface.root_chord * (1 - (1 - surface.taper) * ca.fabs(s) / tip)
    )


def folded(matrix: Expr, n_real: int) -> Expr:
    """Fold a 2m x 2m influence matrix of a span and its mirror image (panel j <-> 2m - 1 - j,
    equal circulation) onto the m panels of the real half (the upper-index half, s > 0)."""
    n = 2 * n_real
    real = list(range(n_real, n))
    image = [n - 1 - j for j in real]
    return matrix[real, real] + matrix[real, image]


def linear_circulation(influence: Expr, chord: Expr, slope: Expr, alpha: Expr, speed_ratio: Expr) -> Expr:
    """G = Gamma/V_ref [m] of linear sections C_l = slope (alpha - alpha_ind): one linear solve."""
    n = influence.shape[0]
    half_ca = 0.5 * chord * slope
    return ca.solve(ca.DM.eye(n) + ca.diag(half_ca) @ influence, half_ca * speed_ratio * alpha)


def induced_angles(influence: Expr, g: Expr, speed_ratio: Expr) -> Expr:
    """Induced angle of each panel [rad] from G = Gamma/V_ref."""
    return (influence @ g) / speed_ratio


def homotopy_schedule(steps: int = NEWTON_STEPS) -> list[float]:
    """Weights lambda of the polar in the Newton steps: ramped from the linear section to the polar
    over the first ``steps - FINAL_STEPS`` steps, then ``FINAL_STEPS`` steps on the polar itself."""
    ramp = steps - FINAL_STEPS
    return [(k + 1) / ramp for k in range(ramp)] + [1.0] * FINAL_STEPS


def polar_circulation(influence, chord, alpha, speed_ratio, lift, slope, steps: int = NEWTON_STEPS):
    """G [m] of sections with C_l = ``lift(alpha_eff)`` -> (C_l, dC_l/dalpha) (vectors): from the
    lifting line of the linear slope ``slope`` [1/rad], ``steps`` Newton steps on
    R(G) = G - 1/2 rho c C_l,lambda(alpha - D G/rho) with C_l,lambda = (1 - lambda) slope alpha +
    lambda C_l (homotopy from the linear to the section polar, :func:`homotopy_schedule`: the
    polars of low-Re sections, flat then steep near zero lift, defeat a plain Newton from the
    linear solution). Returns G and the final residual in C_l units (G/(1/2 rho c) - C_l)."""
    n = influence.shape[0]
    half_ca = 0.5 * chord * slope
    eye = ca.DM.eye(n)
    g = ca.solve(eye + ca.diag(half_ca) @ influence, half_ca * speed_ratio * alpha)
    for weight in homotopy_schedule(steps):
        effective = alpha - induced_angles(influence, g, speed_ratio)
        cl, cl_slope = lift(effective)
        residual = g - 0.5 * speed_ratio * chord * ((1 - weight) * slope * effective + weight * cl)
        local_slope = (1 - weight) * slope + weight * cl_slope
        g = g - ca.solve(eye + ca.diag(0.5 * chord * local_slope) @ influence, residual)
    cl, _ = lift(alpha - induced_angles(influence, g, speed_ratio))
    return g, g / (0.5 * speed_ratio * chord) - cl


def polar_solver(polar, n: int, steps: int = NEWTON_STEPS) -> ca.Function:
    """The lifting line of a section polar on n panels as one never-inlined CasADi function
    ``(D, chord, alpha, ratio, reynolds, n_crit, slope) -> (G, residual)`` (:func:`polar_circulation`),
    built once per polar, n and steps: model graphs hold a call of it (and its derivatives), not
    the unrolled steps."""
    cache = polar.__dict__.setdefault("_lifting_line", {})
    key = (n, steps)
    if key not in cache:
        d = ca.MX.sym("D", n, n)
        chord, alpha, ratio, re, a = (ca.MX.sym(k, n) for k in ("chord", "alpha", "ratio", "re", "a"))
        n_crit, slope = ca.MX.sym("n_crit"), ca.MX.sym("slope")
        cl = ca.vertcat(*(c[0] for c in polar.coefficients_batch([(a[k], re[k], n_crit) for k in range(n)])))
        lift_fn = ca.Function("section_lift", [a, re, n_crit], [cl, ca.jtimes(cl, a, ca.DM.ones(n, 1))])
        g, residual = polar_circulation(d, chord, alpha, ratio, lambda x: lift_fn(x, re, n_crit), slope, steps)
        cache[key] = ca.Function(
            f"{polar.section}_lifting_line_{n}",
            [d, chord, alpha, ratio, re, n_crit, slope],
            [g, residual],
            ["D", "chord", "alpha", "ratio", "reynolds", "n_crit", "slope"],
            ["G", "residual"],
            {"never_inline": True},
        )
    return cache[key]


def surface_elements(
    vehicle: Vehicle, structure: LiftingSurface, surface: LiftingSurface, vertical, nu, shift, re_speed
):
    """Lifting-line elements of one surface: (r, n, v_x, v_n, speed, C_l dS [m^2], C_l dS |v|,
    drag area [m^2] (profile plus induced), C_m c dS [m^3]) with mirror elements adjacent, and the
    circulation residual [C_l units] (zeros for linear sections). ``structure``: the numeric
    surface (decides the section model); ``shift`` [rad]: flow rotation (downwash, flap)."""
    panels = surface_panels(surface, vertical)
    matrix = influence_matrix(panels)
    n_all = len(panels.s)
    rows = list(range(n_all // 2, n_all)) if vertical else list(range(n_all))
    if vertical:
        matrix = folded(matrix, n_all // 2)
    nu1, nu2 = nu[0:3], nu[3:6]
    thickness = section_thickness(surface.section, "section")
    kin = []
    for k in rows:
        s = panels.s[k]
        r, n, _ = surface_frames(
            surface, vertical, ca.fabs(s), 1.0 if vertical else float(np.sign(k - n_all / 2 + 0.5))
        )
        vel = nu1 + ca.cross(nu2, r)
        v_x, v_n = vel[0], ca.dot(vel, n)
        kin.append((r, n, v_x, v_n, ca.sqrt(v_x**2 + v_n**2 + SPEED_EPS**2)))
    speed = ca.vertcat(*(k[4] for k in kin))
    ratio = speed / ca.sqrt(ca.sumsqr(nu1) + SPEED_EPS**2)
    chord = ca.vertcat(*(panels.chord[k] for k in rows))
    width = ca.vertcat(*(panels.width[k] for k in rows))
    # exposed fraction of each panel (outside the hull): profile drag and section moment only there
    inner = ca.vertcat(*(ca.fmin(ca.fabs(panels.edges_s[k]), ca.fabs(panels.edges_s[k + 1])) for k in rows))
    exposed = ca.fmin(1.0, ca.fmax(0.0, (inner + width - surface.exposed_root_offset) / width))
    reynolds = re_speed * chord / vehicle.kinematic_viscosity
    slope = section_lift_slope(thickness, surface.section_lift_slope_factor)
    if structure.section_model == "polar":
        polar = section_polar(surface.section)
        alpha = ca.vertcat(*(ca.atan2(v_n, v_x) for _, _, v_x, v_n, _ in kin)) + shift
        g, residual = polar_solver(polar, len(rows))(matrix, chord, alpha, ratio, reynolds, surface.n_crit, slope)
        alpha_ind = induced_angles(matrix, g, ratio)
        values = polar.coefficients_batch(
            [(alpha[k] - alpha_ind[k], reynolds[k], surface.n_crit) for k in range(len(rows))]
        )
        cl = ca.vertcat(*(v[0] for v in values))
        cd = surface.profile_drag_factor * ca.vertcat(*(v[1] for v in values))
        cm = ca.vertcat(*(v[2] for v in values))
    else:
        # the bounded geometric angle 1/2 sin 2(alpha + shift) of the strip model
        alpha = ca.vertcat(
            *(
                (v_n * v_x * ca.cos(2 * shift) + 0.5 * (v_x**2 - v_n**2) * ca.sin(2 * shift)) / sp**2
                for _, _, v_x, v_n, sp in kin
            )
        )
        g = linear_circulation(matrix, chord, slope, alpha, ratio)
        alpha_ind = induced_angles(matrix, g, ratio)
        cl = slope * (alpha - alpha_ind)
        residual = ca.DM.zeros(len(rows), 1)
        cd = ca.vertcat(
            *(
                surface.profile_drag_factor
                * profile_drag(panels.chord[k], thickness, re_speed, vehicle.kinematic_viscosity, surface.skin_friction)
                for k in rows
            )
        )
        cm = ca.DM.zeros(len(rows), 1)
    elements = []
    for k, (r, n, v_x, v_n, sp) in enumerate(kin):
        area = chord[k] * width[k]
        la = cl[k] * area
        drag_area = cd[k] * area * exposed[k] + la * alpha_ind[k]
        elements.append((r, n, v_x, v_n, sp, la, la * sp, drag_area, cm[k] * area * chord[k] * exposed[k]))
    if vertical:  # single-sided fin: pad so elements pair up for the symmetric summation
        return [e for el in elements for e in (el, (*el[:5], 0.0, 0.0, 0.0, 0.0))], residual
    # pair each starboard panel with its mirror (panel k <-> n - 1 - k) for the symmetric sum
    half = n_all // 2
    return [elements[i] for k in range(half) for i in (half + k, half - 1 - k)], residual


def circulation_residual(vehicle: Vehicle, structure: Vehicle, nu: Expr, re_speed: Expr, shifts: dict) -> Expr:
    """Largest |residual| [C_l units] of the circulation equations over the lifting-line surfaces."""
    worst = 0.0
    for name, shift in shifts.items():
        surf, struct = getattr(vehicle, name), getattr(structure, name)
        if surf is None or struct.span_model != "lifting-line":
            continue
        _, residual = surface_elements(vehicle, struct, surf, name == "vertical_tail", nu, shift, re_speed)
        worst = ca.fmax(worst, ca.mmax(ca.fabs(residual)))
    return worst


__all__ = [
    "HALF_PANELS",
    "FINAL_STEPS",
    "NEWTON_STEPS",
    "RESIDUAL_TOLERANCE",
    "Panels",
    "circulation_residual",
    "cosine_stations",
    "folded",
    "homotopy_schedule",
    "induced_angles",
    "influence_matrix",
    "linear_circulation",
    "planform_panels",
    "polar_circulation",
    "polar_solver",
    "surface_elements",
    "surface_panels",
]
