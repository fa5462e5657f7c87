"""Hydrodynamic coefficient models and added mass (theory §2.2, §4); the coefficient
formulas live in :mod:`glider_casadi.hydro_coefficients`, the added mass in
:mod:`glider_casadi.added_mass` (re-exported here).

Two models share one interface, :class:`Hydrodynamics`: ``added_mass()`` (6x6 M_A about the
CO, Fossen sign) and ``forces(nu, elevator, rudder)`` (6-vector tau_hyd in body axes):

* :class:`GeometryHydrodynamics` builds everything from the geometry: strip-wise lift and drag
  on wings and tails (Helmbold/DATCOM lift slope, taper-dependent Oswald factor, NACA profile
  drag at each strip's chord Reynolds number at the flow speed, flap effectiveness, wing downwash at the tail), hull
  axial drag (Hoerner) and viscous cross-flow (Jorgensen), Lamb's hull added mass and strip
  added mass of the surfaces. Damping derivatives follow from the strip kinematics
  v_i = nu1 + nu2 x r_i, so pitch, yaw and roll damping are exact strip integrals.
  The Munk moment is *not* in these coefficients: it comes from the explicit added-mass
  Coriolis term (theory §2.3 option (i)).
* :class:`KCoefficientHydrodynamics` uses given Graver/Zhang K coefficients and a given
  added-mass matrix. With ``munk_in_coefficients`` the translational Munk moment is removed
  from the Coriolis term (option (ii)) so it is not counted twice.

All functions accept floats or CasADi expressions.
"""

from __future__ import annotations

from typing import Any, TypeAlias

import casadi as ca
import numpy as np

from glider_casadi import geometry, lifting_line
from glider_casadi.added_mass import hull_added_mass, surface_added_mass, surface_frames, surface_munk_couple
from glider_casadi.coefficient_forms import angle_in_unit, drag_speed_factor, force_density
from glider_casadi.errors import ModelError
from glider_casadi.frames import body_from_flow, flow_angles
from glider_casadi.hydro_coefficients import (
    MAX_THICKNESS_CHORD,
    RE_FLOOR,
    SurfaceCoefficients,
    body_lift_factor,
    complete_elliptic_e,
    datcom_lift_slope,
    finite_span_added_mass_factor,
    flap_effectiveness,
    hull_axial_drag_coefficient,
    local_hull_diameter,
    oswald_efficiency,
    profile_drag,
    section_lift_slope,
    skin_friction,
    surface_coefficients,
    sweep_at_chord_fraction,
)
from glider_casadi.sections import section_polar
from glider_casadi.vehicle import FlightCoefficients, KCoefficients, LiftingSurface, Vehicle, section_thickness

# a float, or a CasADi SX/MX/DM expression (every function here accepts both; CasADi's operators
# do not type-check as one union, hence Any)
Expr: TypeAlias = Any

# regularisation of |v| in divisions [m/s]; changes forces by O(1e-18) relative at glide speeds
SPEED_EPS = 1e-9
# the downwash lag's smooth speed floor V_0 [m/s]: the lag l/V and alpha_dot's 1/(u^2 + w^2) take
# V_f^2 = V^2 + V_0^2 exp(-V^2/V_0^2) (so M - A stays positive definite at rest; exp(-25) = 1e-11
# at 0.3 m/s). A constant, not a fraction of reference_speed, which only reports
LAG_SPEED_FLOOR = 0.06


def _floored(square, floor2):
    """A squared speed with a smooth floor: s + f exp(-s/f) >= f, monotonic, s + O(exp(-s/f))."""
    return square + floor2 * ca.exp(-square / floor2)


# ----------------------------------------------------------------------------- force models
def _lift_area(panel_slope_area, v_x, v_n, shift, speed):
    """Lift coefficient times area [m^2] (and times |v| [m^3/s]) of an element:
    a S sin(alpha + shift) cos(alpha + shift), alpha = atan2(v_n, v_x) (= a S (alpha + shift) for
    small angles, bounded at 90 deg), written without atan2 so it is smooth at rest."""
    sin2a_v = 2 * v_n * v_x / speed  # |v| sin(2 alpha)
    cos2a_v = (v_x**2 - v_n**2) / speed  # |v| cos(2 alpha)
    la_v = panel_slope_area / 2 * (sin2a_v * ca.cos(2 * shift) + cos2a_v * ca.sin(2 * shift))
    return la_v / speed, la_v


def _polar_lift_areas(strips, shift):
    """Lift, profile-drag and pitching-moment areas of the strips of one surface with a section
    polar: C_l, C_d [m^2] and C_m c [m^3] (about the quarter chord) at the effective angle factor
    x (alpha + shift) and each strip's chord Reynolds number, times c ds; ``strips``: (polar info,
    v_x, v_n, speed) of each. One batched polar call for the whole surface (a CasADi graph
    holds one call of the tables per surface, not one per strip)."""
    polar = strips[0][0][0]
    args = []
    for (_, _, factor, reynolds, _, _, n_crit), v_x, v_n, _ in strips:
        args.append((factor * (ca.atan2(v_n, v_x) + shift), reynolds, n_crit))
    values = polar.coefficients_batch(args)
    out = []
    for ((_, chord_area, _, _, drag_factor, chord, _), _, _, speed), (cl, cd, cm) in zip(strips, values, strict=True):
        la = cl * chord_area
        out.append((la, la * speed, drag_factor * cd * chord_area, cm * chord_area * chord))
    return out


def _surface_forces(rho, efficiency, coeffs: SurfaceCoefficients, elements, shift):
    """Force and moment [N, N m] of one surface from its elements.

    ``elements``: list of (r, n, velocity, slope x area [m^2/rad], profile-drag area C_d0 dS
    [m^2], polar) with mirror elements adjacent; ``polar`` (or None for the thin-airfoil lift
    a sin(a) cos(a)) is (SectionPolar, c ds [m^2], effective angle factor, chord Reynolds number,
    profile-drag factor, chord [m], n_crit), and then lift and profile drag come from the section's C_l and C_d.
    Lift of each element is normal to its in-plane velocity (chord and normal components;
    spanwise flow ignored), drag along it. Induced drag of the surface is
    q S C_L^2/(pi e A) with C_L referred to the reference area, shared out in proportion to each
    element's lift, so carried-over lift and local rates are counted consistently.
    """
    local = []
    total_lift_area = 0
    kinematics = []
    for _, n, vel, _, _, _ in elements:
        v_x, v_n = vel[0], ca.dot(vel, n)
        kinematics.append((v_x, v_n, ca.sqrt(v_x**2 + v_n**2 + SPEED_EPS**2)))
    polar_rows = [i for i, element in enumerate(elements) if element[5] is not None]
    polar_areas = dict(
        zip(polar_rows, _polar_lift_areas([(elements[i][5], *kinematics[i]) for i in polar_rows], shift), strict=True)
        if polar_rows
        else ()
    )
    for i, ((r, n, _, slope_area, profile_drag_area, _), (v_x, v_n, speed)) in enumerate(
        zip(elements, kinematics, strict=True)
    ):
        if i in polar_areas:
            la, la_v, profile_drag_area, moment_area = polar_areas[i]
        else:
            la, la_v = _lift_area(slope_area, v_x, v_n, shift, speed)
            moment_area = 0.0  # thin symmetric section: no moment about the quarter chord
        local.append((r, n, v_x, v_n, speed, la, la_v, profile_drag_area, moment_area))
        total_lift_area = total_lift_area + la
    cl_ref = total_lift_area / coeffs.area
    induced = cl_ref / (np.pi * coeffs.oswald * coeffs.aspect_ratio)
    return _element_forces(rho, efficiency, [(*e[:7], e[7] + e[5] * induced, e[8]) for e in local])


def _element_forces(rho, efficiency, local):
    """Force and moment [N, N m] of elements (r, n, v_x, v_n, speed, lift area, lift area x speed,
    drag area, moment area), mirror elements adjacent (summed in pairs so symmetric flow cancels exactly)."""
    e1 = ca.DM([1, 0, 0])
    force, moment = ca.DM.zeros(3, 1), ca.DM.zeros(3, 1)
    for k in range(0, len(local), 2):
        f_pair, m_pair = ca.DM.zeros(3, 1), ca.DM.zeros(3, 1)
        for r, n, v_x, v_n, speed, _, la_v, drag_area, moment_area in local[k : k + 2]:
            f = 0.5 * rho * efficiency * (la_v * (v_n * e1 - v_x * n) - drag_area * speed * (v_x * e1 + v_n * n))
            f_pair = f_pair + f
            # section couple about n x e1, the axis whose rotation raises the section's angle of attack
            m_pair = m_pair + ca.cross(r, f) + 0.5 * rho * efficiency * moment_area * speed**2 * ca.cross(n, e1)
        force, moment = force + f_pair, moment + m_pair
    return force, moment


class Hydrodynamics:
    """Interface of a hydrodynamic model: added mass and forces in body axes about the CO."""

    def __init__(self, vehicle: Vehicle, structure: Vehicle | None = None):
        self.vehicle = vehicle
        # numeric twin of ``vehicle`` deciding structure (which flaps exist) when values are symbolic
        self.structure = structure if structure is not None else vehicle

    def added_mass(self) -> Expr:
        """6x6 added-mass matrix M_A [kg, kg m, kg m^2] about the CO (positive diagonal)."""
        raise NotImplementedError

    def forces(self, nu: Expr, elevator: Expr = 0.0, rudder: Expr = 0.0) -> Expr:
        """tau_hyd [N, N m] for body velocity nu (relative to the water) and flap angles [rad]."""
        raise NotImplementedError

    def munk_correction(self, nu: Expr) -> Expr:
        """Moment [N m] added to the Coriolis term to avoid double-counting the Munk moment."""
        return ca.DM.zeros(3, 1)

    def downwash_lag_matrix(self, nu: Expr) -> Expr:
        """A(nu) with tau_lag = A(nu) nu_dot [kg, kg m]: forces from flow-angle rates (none here)."""
        return ca.DM.zeros(6, 6)


class GeometryHydrodynamics(Hydrodynamics):
    """Coefficients from geometry (component build-up, theory §4(a)/(c))."""

    def _surfaces(self):
        v = self.vehicle
        return [
            (name, getattr(v, name), name == "vertical_tail")
            for name in ("wing", "horizontal_tail", "vertical_tail")
            if getattr(v, name) is not None
        ]

    def coefficients(self) -> dict[str, SurfaceCoefficients]:
        """Derived coefficients of each surface by name (computed once per instance: the model
        build asks for them about a dozen times)."""
        cached = self.__dict__.get("_coefficients")
        if cached is None:
            cached = {name: surface_coefficients(self.vehicle, surf, vert) for name, surf, vert in self._surfaces()}
            self.__dict__["_coefficients"] = cached
        return cached

    def hull_drag_coefficient(self, speed: Expr | None = None) -> Expr:
        """Hull axial drag coefficient on frontal area at ``speed`` [m/s] (default the reference speed) [-]."""
        v = self.vehicle
        speed = v.reference_speed if speed is None else speed
        return v.hull.drag_factor * hull_axial_drag_coefficient(
            v.hull.length, v.hull.diameter, speed, v.kinematic_viscosity, v.hull.skin_friction
        )

    def reynolds_speed(self, nu1: Expr) -> Expr:
        """Speed [m/s] that sets the Reynolds numbers: |nu1| (smooth) or the frozen reference speed."""
        if self.structure.reynolds_speed == "reference":
            return self.vehicle.reference_speed
        return ca.sqrt(ca.sumsqr(nu1) + SPEED_EPS**2)

    def downwash_gradient(self) -> Expr:
        """d(epsilon)/d(alpha) at the horizontal tail [-]: the vehicle's ``downwash`` model,
        "datcom" (DATCOM 4.4.1, low speed: 4.44 [K_A K_lambda K_H sqrt(cos L_c/4)]^1.19 with
        K_A = 1/A - 1/(1 + A^1.7), K_lambda = (10 - 3 lambda)/7, K_H = (1 - |h_H|/b)/(2 l_H/b)^(1/3),
        l_H and h_H the tail's distance behind and above the wing at their MAC quarter chords) or
        "far-wake" (lifting line far behind the wing: 2 a_w/(pi A_w))."""
        v = self.vehicle
        wing = self.coefficients()["wing"]
        if self.structure.downwash == "far-wake":
            return 2 * wing.lift_slope / (np.pi * wing.aspect_ratio)
        w, t = v.wing, v.horizontal_tail
        if w is None or t is None:
            raise ModelError(f"vehicle '{v.name}': the downwash gradient needs a wing and a horizontal tail")
        aspect = wing.aspect_ratio
        k_a = 1 / aspect - 1 / (1 + aspect**1.7)
        k_lambda = (10 - 3 * w.taper) / 7
        x_w = geometry.quarter_chord_x(w, geometry.mac_spanwise_position(w.span, w.taper))
        x_t = geometry.quarter_chord_x(t, geometry.mac_spanwise_position(t.span, t.taper))
        arm = ca.fmax(x_w - x_t, 1e-3 * w.span)  # the tail behind the wing
        k_h = (1 - ca.fabs(t.z - w.z) / w.span) / (2 * arm / w.span) ** (1 / 3)
        return 4.44 * (k_a * k_lambda * k_h * ca.sqrt(ca.cos(w.sweep))) ** 1.19

    def added_mass(self) -> Expr:
        total = hull_added_mass(self.vehicle)
        for _, surf, vert in self._surfaces():
            total = total + surface_added_mass(self.vehicle, surf, vert)
        return 0.5 * (total + total.T)

    def munk_correction(self, nu: Expr) -> Expr:
        """Remove the surfaces' 2-D Munk couples, already in their quarter-chord lift."""
        total = ca.DM.zeros(3, 1)
        for _, surf, vert in self._surfaces():
            total = total - surface_munk_couple(self.vehicle, surf, vert, nu)
        return total

    def _tail_shift(self, name: str, nu1, elevator, rudder):
        """Flow rotation [rad] a surface sees: the wing's downwash at the horizontal tail,
        epsilon = de/da (1/2) sin(2 alpha), and the flap's tau delta."""
        coeffs = self.coefficients()[name]
        shift = 0.0
        if name == "horizontal_tail":
            if self.vehicle.wing is not None:
                u, w = nu1[0], nu1[2]
                shift = -self.downwash_gradient() * u * w / (u**2 + w**2 + SPEED_EPS**2)
            horizontal_tail = self.structure.horizontal_tail
            if horizontal_tail is not None and horizontal_tail.has_control:
                shift = shift + coeffs.control_effectiveness * elevator
        vertical_tail = self.structure.vertical_tail
        if name == "vertical_tail" and vertical_tail is not None and vertical_tail.has_control:
            shift = coeffs.control_effectiveness * rudder
        return shift

    def _surface_force(self, name: str, surf: LiftingSurface, vert: bool, nu, shift):
        """Force and moment [N, N m] of one surface at body velocity nu and flow rotation shift."""
        v = self.vehicle
        nu1, nu2 = nu[0:3], nu[3:6]
        c = self.coefficients()[name]
        re_speed = self.reynolds_speed(nu1)
        if getattr(self.structure, name).span_model == "lifting-line":
            local, _ = lifting_line.surface_elements(v, getattr(self.structure, name), surf, vert, nu, shift, re_speed)
            return _element_forces(v.water_density, surf.efficiency, local)
        elements = []
        thickness = section_thickness(surf.section, "section")
        polar = section_polar(surf.section) if getattr(self.structure, name).section_model == "polar" else None
        for s_, chord, weight, side in geometry.surface_strips(surf, vert):
            r, n, _ = surface_frames(surf, vert, s_, side)
            # profile drag at the strip's own chord Reynolds number (tips are at lower Re)
            cd0 = surf.profile_drag_factor * profile_drag(
                chord, thickness, re_speed, v.kinematic_viscosity, surf.skin_friction
            )
            strip_polar = (
                None
                if polar is None
                else (
                    polar,
                    chord * weight,
                    c.effective_angle_factor,
                    re_speed * chord / v.kinematic_viscosity,
                    surf.profile_drag_factor,
                    chord,
                    surf.n_crit,
                )
            )
            elements.append(
                (r, n, nu1 + ca.cross(nu2, r), c.panel_lift_slope * chord * weight, cd0 * chord * weight, strip_polar)
            )
        if vert:  # single-sided fin: pad so elements pair up for the symmetric summation
            elements = [e for el in elements for e in (el, (el[0], el[1], el[2], 0.0, 0.0, None))]
        r0, n0, _ = surface_frames(surf, vert, 0.0, 1.0)
        carry = (r0, n0, nu1 + ca.cross(nu2, r0), c.carryover_lift, 0.0, None)
        elements += [carry, (r0, n0, carry[2], 0.0, 0.0, None)]
        return _surface_forces(v.water_density, surf.efficiency, c, elements, shift)

    def surface_shift(self, name: str, nu: Expr, elevator: Expr = 0.0, rudder: Expr = 0.0) -> Expr:
        """Flow rotation [rad] the lifting surface ``name`` sees: downwash and flap."""
        return self._tail_shift(name, nu[0:3], elevator, rudder)

    def surface_force(self, name: str, nu: Expr, elevator: Expr = 0.0, rudder: Expr = 0.0, extra_shift: Expr = 0.0):
        """Force and moment [N, N m] of the lifting surface ``name`` at body velocity nu with its
        downwash and flap shifts plus ``extra_shift`` [rad] of flow rotation (unsteady lift)."""
        surf = getattr(self.vehicle, name)
        shift = self._tail_shift(name, nu[0:3], elevator, rudder) + extra_shift
        return self._surface_force(name, surf, name == "vertical_tail", nu, shift)

    def downwash_lag_matrix(self, nu: Expr) -> Expr:
        """A(nu) [kg, kg m] with tau_lag = A(nu) nu_dot: the downwash lag at the horizontal tail.

        The tail sees the wing's downwash of tau = l/V earlier (l from the wing's to the tail's MAC
        quarter chord, V = |nu1|): epsilon(t - tau) = epsilon - tau d(epsilon)/dt, so its flow
        rotation grows by de/da tau cos(2 alpha) alpha_dot, alpha_dot = (u w_dot - w u_dot)/(u^2 + w^2),
        and tau_lag = d(tau_tail)/d(shift) times that (the classic Z_wdot, M_wdot of the tail; Etkin
        & Reid, Dynamics of Flight, 3rd ed., sec. 5.8). The dynamics solve (M - A) nu_dot = F.

        Bounded at any speed: V^2 in l/V and u^2 + w^2 in alpha_dot take the smooth floor
        s + V_0^2 exp(-s/V_0^2), V_0 = ``LAG_SPEED_FLOOR`` = 0.06 m/s (relative change
        exp(-V^2/V_0^2): 1e-11 at 0.3 m/s), and the term fades as V_f^2 / (V_f^2 +
        |omega|^2 l^2) where the rotation dominates the tail's flow (the downwash, a flow angle
        of the wing's flow, shrinks there; second order in the rotation: no change to a
        linearisation about a glide). So A stays bounded and M - A positive definite."""
        v = self.vehicle
        if not self.structure.downwash_lag or v.wing is None or v.horizontal_tail is None:
            return ca.DM.zeros(6, 6)
        nu1 = nu[0:3]
        sym = ca.MX if isinstance(nu, ca.MX) else ca.SX
        extra: Expr = sym.sym("shift")  # SX or MX like nu (one type for CasADi's overloads)
        base = self._tail_shift("horizontal_tail", nu1, 0.0, 0.0)
        f, m = self._surface_force("horizontal_tail", v.horizontal_tail, False, nu, base + extra)
        per_shift = ca.substitute(ca.jacobian(ca.vertcat(f, m), extra), extra, 0.0)
        w_, t = v.wing, v.horizontal_tail
        x_w = geometry.quarter_chord_x(w_, geometry.mac_spanwise_position(w_.span, w_.taper))
        x_t = geometry.quarter_chord_x(t, geometry.mac_spanwise_position(t.span, t.taper))
        u, w = nu1[0], nu1[2]
        floor2 = LAG_SPEED_FLOOR**2  # smooth floor V_0 on the speeds
        plane = _floored(u**2 + w**2, floor2)
        arm = ca.fmax(x_w - x_t, 0.0)
        speed2 = _floored(ca.sumsqr(nu1), floor2)  # V_f^2 = V^2 + V_0^2 exp(-V^2/V_0^2)
        delay = arm / ca.sqrt(speed2)
        # the downwash is a flow angle of the wing's flow (V); at a tail whose flow the rotation
        # dominates it is that much smaller: V_f^2 / (V_f^2 + |omega|^2 l^2) (1 + O(omega^2))
        fade = speed2 / (speed2 + ca.sumsqr(nu[3:6]) * arm**2)
        gain = self.downwash_gradient() * delay * fade * (u**2 - w**2) / plane / plane
        row = ca.horzcat(-w, 0, u, 0, 0, 0)  # alpha_dot (u^2 + w^2) = u w_dot - w u_dot
        out = gain * per_shift @ row
        if isinstance(out, ca.SX) and not ca.symvar(out):  # numeric vehicle and state: a number
            out = ca.evalf(out)
        return out

    def hull_lift(self, nu: Expr) -> tuple[Expr, Expr]:
        """Linear viscous lift of the hull [N, N m]: L = 1/2 rho d^2 c_L,d V^2 sin(a) cos(a) normal to
        the flow in the plane of the body axis, at viscous_lift_center of the length aft of the nose
        (Z = -1/2 rho d^2 c_L,d u w for small angles; Prestero 2001, sec. 3.4, after Hoerner; the
        alternative theory §4(c) lists beside Jorgensen's normal force)."""
        hull = self.vehicle.hull
        r = ca.vertcat(hull.x_center + hull.length / 2 - hull.viscous_lift_center * hull.length, 0, 0)
        vel = nu[0:3] + ca.cross(nu[3:6], r)
        speed = ca.sqrt(ca.sumsqr(vel) + SPEED_EPS**2)
        scale = 0.5 * self.vehicle.water_density * hull.diameter**2 * hull.viscous_lift_coefficient * vel[0] / speed
        f = scale * ca.vertcat(vel[1] ** 2 + vel[2] ** 2, -vel[0] * vel[1], -vel[0] * vel[2])
        return f, ca.cross(r, f)

    def forces(self, nu: Expr, elevator: Expr = 0.0, rudder: Expr = 0.0) -> Expr:
        v = self.vehicle
        rho = v.water_density
        nu1, nu2 = nu[0:3], nu[3:6]
        force = ca.DM.zeros(3, 1)
        moment = ca.DM.zeros(3, 1)
        re_speed = self.reynolds_speed(nu1)
        for name, surf, vert in self._surfaces():
            f, m = self._surface_force(name, surf, vert, nu, self._tail_shift(name, nu1, elevator, rudder))
            force, moment = force + f, moment + m
        # hull: axial drag at the hull centre, linear viscous lift and viscous cross-flow strips
        hull = v.hull
        r_h = ca.vertcat(hull.x_center, 0, 0)
        vel_h = nu1 + ca.cross(nu2, r_h)
        f_ax = (
            -0.5
            * rho
            * geometry.hull_frontal_area(hull)
            * self.hull_drag_coefficient(re_speed)
            * vel_h[0]
            * ca.sqrt(vel_h[0] ** 2 + SPEED_EPS**2)
        )
        f_h = ca.vertcat(f_ax, 0, 0)
        f_l, m_l = self.hull_lift(nu)
        force = force + f_h + f_l
        moment = moment + ca.cross(r_h, f_h) + m_l
        cdc = hull.crossflow_efficiency * hull.crossflow_drag_coefficient
        for x, diameter, weight in geometry.hull_strips(hull):
            r = ca.vertcat(x, 0, 0)
            vel = nu1 + ca.cross(nu2, r)
            cross = ca.sqrt(vel[1] ** 2 + vel[2] ** 2 + SPEED_EPS**2)
            f = -0.5 * rho * cdc * diameter * weight * cross * ca.vertcat(0, vel[1], vel[2])
            force = force + f
            moment = moment + ca.cross(r, f)
        return ca.vertcat(force, moment)


class KCoefficientHydrodynamics(Hydrodynamics):
    """Given K coefficients in the flow frame (theory §4(b), [LG01], [Z13])."""

    def added_mass(self) -> Expr:
        mat = ca.vertcat(*[ca.horzcat(*row) for row in self.k_coefficients().added_mass])
        return 0.5 * (mat + mat.T)

    def k_coefficients(self) -> KCoefficients:
        """The K coefficients (from the dimensionless form at the water density when given so)."""
        k = self.vehicle.coefficients
        if k is None:
            raise ModelError(f"vehicle '{self.vehicle.name}' has no K coefficients (it uses the geometry build-up)")
        return k.k_form(self.vehicle.water_density) if isinstance(k, FlightCoefficients) else k

    def forces(self, nu: Expr, elevator: Expr = 0.0, rudder: Expr = 0.0) -> Expr:
        k = self.k_coefficients()
        speed, alpha, beta = flow_angles(nu[0:3])
        v2 = speed**2
        p, q, r = nu[3], nu[4], nu[5]
        c = self.vehicle.coefficients
        if isinstance(c, FlightCoefficients):  # the model forms of the dimensionless table
            a = angle_in_unit(c, alpha)
            rho = force_density(c, self.vehicle.water_density)
            factor = drag_speed_factor(c, v2 + SPEED_EPS**2, rho, self.vehicle.kinematic_viscosity)
        else:
            a, factor = alpha, 1.0
        drag = (k.K_D0 * factor + k.K_D * a**2) * v2
        side = k.K_beta * beta * v2
        lift = (k.K_L0 + k.K_L * a) * v2
        t1 = (k.K_MR * beta + k.K_p * p) * v2
        t2 = (k.K_M0 + k.K_M * alpha + k.K_q * q) * v2
        t3 = (k.K_MY * beta + k.K_r * r) * v2
        rbf = body_from_flow(alpha, beta)
        return ca.vertcat(rbf @ ca.vertcat(-drag, side, -lift), rbf @ ca.vertcat(t1, t2, t3))

    def munk_correction(self, nu: Expr) -> Expr:
        if not self.k_coefficients().munk_in_coefficients:
            return ca.DM.zeros(3, 1)
        a11 = self.added_mass()[0:3, 0:3]
        nu1 = nu[0:3]
        return -ca.cross(a11 @ nu1, nu1)


def hydrodynamics_for(vehicle: Vehicle, structure: Vehicle | None = None) -> Hydrodynamics:
    """The vehicle's hydrodynamic model: K coefficients if given, else the geometry build-up.

    ``structure`` is the numeric vehicle when ``vehicle`` carries CasADi symbols."""
    if vehicle.coefficients is not None:
        return KCoefficientHydrodynamics(vehicle, structure)
    return GeometryHydrodynamics(vehicle, structure)


__all__ = [
    "MAX_THICKNESS_CHORD",
    "RE_FLOOR",
    "SPEED_EPS",
    "GeometryHydrodynamics",
    "Hydrodynamics",
    "KCoefficientHydrodynamics",
    "SurfaceCoefficients",
    "body_lift_factor",
    "complete_elliptic_e",
    "datcom_lift_slope",
    "finite_span_added_mass_factor",
    "flap_effectiveness",
    "hull_added_mass",
    "hull_axial_drag_coefficient",
    "hydrodynamics_for",
    "local_hull_diameter",
    "oswald_efficiency",
    "profile_drag",
    "section_lift_slope",
    "skin_friction",
    "surface_added_mass",
    "surface_coefficients",
    "surface_munk_couple",
    "sweep_at_chord_fraction",
]
