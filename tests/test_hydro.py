"""Coefficient models and added mass against closed forms (physics.md §2.2, §4)."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi import coefficient_report, hydro
from glider_casadi.dynamics import build_model
from glider_casadi.parameters import parameter_values, with_parameters

TWO_PI = 2 * math.pi


def _num(value) -> float:
    return float(np.array(ca.DM(value)).item())


def _quad(fun, lo, hi, n=60):
    x, w = np.polynomial.legendre.leggauss(n)
    y = lo + (hi - lo) * (x + 1) / 2
    return (hi - lo) / 2 * np.sum(w * fun(y))


def _chord(y, surface):
    return surface.root_chord * (1 - (1 - surface.taper) * np.abs(y) / (surface.span / 2))


def _wing_only(vehicle, **wing_changes):
    wing = dataclasses.replace(vehicle.wing, **wing_changes)
    return dataclasses.replace(vehicle, wing=wing, horizontal_tail=None, vertical_tail=None)


# ----------------------------------------------------------------------------- lift slope (§4(c))
@pytest.mark.parametrize("aspect, expected", [(4.0, 3.883), (6.0, 4.529)])
def test_helmbold_lift_slope_values(aspect, expected):
    assert _num(hydro.datcom_lift_slope(TWO_PI, aspect, 0.0)) == pytest.approx(expected, abs=5e-4)
    # the closed form for a0 = 2 pi: a = 2 pi A / (2 + sqrt(A^2 + 4))
    assert _num(hydro.datcom_lift_slope(TWO_PI, aspect, 0.0)) == pytest.approx(
        TWO_PI * aspect / (2 + math.sqrt(aspect**2 + 4)), rel=1e-14
    )


def test_helmbold_limits():
    """Slender-wing limit pi A / 2 as A -> 0; lifting-line a0 / (1 + a0/(pi A)) as A -> infinity."""
    assert _num(hydro.datcom_lift_slope(TWO_PI, 1e-3, 0.0)) == pytest.approx(math.pi * 1e-3 / 2, rel=1e-3)
    a0, aspect = 5.7, 200.0  # the two differ by (a0 / (pi A))^2 / 2 = 4e-5 relative
    assert _num(hydro.datcom_lift_slope(a0, aspect, 0.0)) == pytest.approx(a0 / (1 + a0 / (math.pi * aspect)), rel=1e-4)


def test_section_lift_slope_hand_value():
    """2 pi (1 + 0.77 t/c) times the viscous factor: NACA 0016 with factor 0.8 gives 5.65/rad."""
    assert _num(hydro.section_lift_slope(0.16, 0.8)) == pytest.approx(TWO_PI * 1.1232 * 0.8, rel=1e-14)
    assert _num(hydro.section_lift_slope(0.16, 0.8)) == pytest.approx(5.65, abs=5e-3)


# ----------------------------------------------------------------------------- K3D (§2.2)
@pytest.mark.parametrize(
    "aspect, expected",
    [
        (4 / math.pi, 0.637),
        (2.0, 0.768),
        (3.0, 0.858),
        (4.0, 0.904),
        (6.0, 0.947),
    ],
)
def test_finite_span_added_mass_factor(aspect, expected):
    assert _num(hydro.finite_span_added_mass_factor(aspect)) == pytest.approx(expected, abs=2e-3)


@pytest.mark.parametrize("m", [0.0, 0.1, 0.5, 0.9, 0.99, 0.9999])
def test_complete_elliptic_e_against_quadrature(m):
    """E(m) = int_0^{pi/2} sqrt(1 - m sin^2 t) dt; A&S 17.3.36 is good to 2e-8."""
    reference = _quad(lambda t: np.sqrt(1 - m * np.sin(t) ** 2), 0, math.pi / 2, n=200)
    assert _num(hydro.complete_elliptic_e(m)) == pytest.approx(reference, rel=0, abs=3e-8)


def test_complete_elliptic_e_end_points():
    assert _num(hydro.complete_elliptic_e(0.0)) == pytest.approx(math.pi / 2, abs=3e-8)
    assert _num(hydro.complete_elliptic_e(1.0)) == pytest.approx(1.0, abs=1e-9)


# ----------------------------------------------------------------------------- Oswald (§4(c))
@pytest.mark.parametrize("aspect, expected", [(4.0, 0.969), (6.0, 0.955)])
def test_oswald_planform_factor_rectangular(aspect, expected):
    assert _num(hydro.oswald_efficiency(1.0, aspect, 0.0, 0.0, 1.0)) == pytest.approx(expected, abs=1e-3)


def test_oswald_optimum_taper_and_hull_factor():
    e_opt = _num(hydro.oswald_efficiency(0.45, 6.0, 0.0, 0.0, 1.0))
    assert e_opt == pytest.approx(0.99, abs=3e-3)
    for taper in (0.2, 0.8, 1.0):
        assert _num(hydro.oswald_efficiency(taper, 6.0, 0.0, 0.0, 1.0)) < e_opt
    # hull interference 1 - 2 (d/b)^2 = 0.84 for d/b = 0.286 (physics.md §4(c))
    ratio = _num(hydro.oswald_efficiency(1.0, 6.0, 0.0, 0.28, 0.98)) / _num(
        hydro.oswald_efficiency(1.0, 6.0, 0.0, 0.0, 0.98)
    )
    assert ratio == pytest.approx(1 - 2 * (0.28 / 0.98) ** 2, rel=1e-14)
    assert ratio == pytest.approx(0.84, abs=5e-3)


def test_oswald_factor_of_swept_wings_is_physical():
    tapers = np.linspace(0.05, 1.0, 96)

    def best_taper(sweep_deg):
        e = [_num(hydro.oswald_efficiency(t, 8.0, math.radians(sweep_deg), 0.0, 1.0)) for t in tapers]
        return tapers[int(np.argmax(e))], max(e)

    taper0, _ = best_taper(0.0)
    taper30, e30 = best_taper(30.0)
    _, e45 = best_taper(45.0)
    assert taper0 == pytest.approx(0.45, abs=0.011)
    assert taper30 < taper0  # swept wings need less taper for a near-elliptic load
    assert e30 > 0.9 and e45 > 0.8


def test_swept_wing_has_the_datcom_lift_slope(presets):
    vehicle = presets["utp-rectangular"]  # rectangular: every chord line has the same sweep
    assert vehicle.wing.taper == 1.0
    sweep = math.radians(35.0)
    straight = hydro.surface_coefficients(vehicle, vehicle.wing, vertical=False)
    swept = hydro.surface_coefficients(vehicle, dataclasses.replace(vehicle.wing, sweep=sweep), vertical=False)
    aspect = _num(straight.aspect_ratio)
    kappa = _num(straight.section_lift_slope) / TWO_PI

    def datcom(tan2):
        return TWO_PI * aspect / (2 + math.sqrt(4 + aspect**2 / kappa**2 * (1 + tan2)))

    assert _num(swept.lift_slope) / _num(straight.lift_slope) == pytest.approx(
        datcom(math.tan(sweep) ** 2) / datcom(0.0), rel=1e-3
    )


# ----------------------------------------------------------------------------- drag (§4(c))
def test_skin_friction_laws_at_known_reynolds():
    re = 1e6
    assert _num(hydro.skin_friction(re, "laminar")) == pytest.approx(1.328e-3, rel=1e-14)
    assert _num(hydro.skin_friction(re, "ittc")) == pytest.approx(0.075 / 16, rel=1e-14)
    assert _num(hydro.skin_friction(re, "turbulent")) == pytest.approx(0.455 / 6**2.58, rel=1e-14)
    # textbook magnitudes at Re = 1e7: both turbulent laws give about 0.0030
    assert _num(hydro.skin_friction(1e7, "turbulent")) == pytest.approx(0.0030, rel=1e-2)
    assert _num(hydro.skin_friction(1e7, "ittc")) == pytest.approx(0.0030, rel=1e-12)
    # seed hull at 0.3 m/s: Re_L = 2.6e5, C_f = 0.0026 (laminar) to 0.0064 (ITTC-57), physics.md §4(c)
    re_l = 0.3 * 1.04 / 1.19e-6
    assert _num(hydro.skin_friction(re_l, "laminar")) == pytest.approx(0.0026, abs=1e-4)
    assert _num(hydro.skin_friction(re_l, "ittc")) == pytest.approx(0.0064, abs=1e-4)


def test_skin_friction_rejects_unknown_law():
    with pytest.raises(ValueError, match="skin-friction law"):
        hydro.skin_friction(1e5, "rough")


def test_profile_drag_of_seed_wings(presets, geometry_preset_name):
    vehicle = presets[geometry_preset_name]
    wing = vehicle.wing
    coeffs = hydro.surface_coefficients(vehicle, wing, vertical=False)
    cd0 = _num(coeffs.profile_drag)
    assert 0.012 <= cd0 <= 0.03
    mac = 2 / 3 * wing.root_chord * (1 + wing.taper + wing.taper**2) / (1 + wing.taper)
    re = vehicle.reference_speed * mac / vehicle.kinematic_viscosity
    assert 2e4 <= re <= 6e4  # physics.md §4(c) operating range
    t = 0.16
    assert wing.skin_friction == "laminar"  # Re_c ~ 3e4: laminar Blasius friction
    expected = 2 * 1.328 / math.sqrt(re) * (1 + 2 * t + 60 * t**4)
    expected *= getattr(wing, "profile_drag_factor", 1.0)  # uncertainty multiplier, 1 as derived
    assert cd0 == pytest.approx(expected, rel=1e-13)


def test_hull_axial_drag_of_seed_hull():
    """Hoerner factor 15.0 for l/d = 3.71 and D_hull(0.3 m/s) = 0.11-0.27 N (physics.md §4(c))."""
    re_l = 0.3 * 1.04 / 1.19e-6
    frontal = math.pi * 0.28**2 / 4
    for law, lo, hi in (("laminar", 0.10, 0.12), ("ittc", 0.26, 0.28)):
        cd = _num(hydro.hull_axial_drag_coefficient(1.04, 0.28, 0.3, 1.19e-6, law))
        assert cd / _num(hydro.skin_friction(re_l, law)) == pytest.approx(15.0, abs=0.05)
        drag = 0.5 * 1025 * 0.3**2 * frontal * cd
        assert lo <= drag <= hi, law


def test_flap_effectiveness_against_thin_airfoil_integral():
    """tau = -d(alpha_L0)/d(delta) from the thin-airfoil integral over a deflected flap."""
    for fraction in (0.1, 0.3, 0.5, 0.8):
        hinge = math.acos(2 * fraction - 1)  # x/c = (1 - cos t)/2 at the hinge, flap aft of it
        # alpha_L0 = -(1/pi) int_0^pi dz/dx (cos t - 1) dt with dz/dx = -delta on the flap
        integral = _quad(lambda t: -(np.cos(t) - 1), hinge, math.pi, n=40) / math.pi
        assert _num(hydro.flap_effectiveness(fraction)) == pytest.approx(integral, rel=1e-12)
    assert _num(hydro.flap_effectiveness(0.0)) == pytest.approx(0.0, abs=1e-15)
    assert _num(hydro.flap_effectiveness(1.0)) == pytest.approx(1.0, abs=1e-15)
    assert _num(hydro.flap_effectiveness(0.3)) == pytest.approx(0.66, abs=5e-3)


def test_body_lift_factor():
    assert _num(hydro.body_lift_factor(0.05, 0.1, 0.0, 1.0)) == 1.0  # no body
    assert _num(hydro.body_lift_factor(0.05, 0.1, 0.1, 1.0)) == pytest.approx(0.5 * 1.07 * 1.1**2, rel=1e-14)
    assert _num(hydro.body_lift_factor(0.09, 0.1, 0.28, 0.98)) == pytest.approx(0.98, rel=1e-15)  # capped


# ----------------------------------------------------------------------------- symbolic boundary
_SCALAR_FUNCS = [
    ("skin_friction_laminar", lambda a: hydro.skin_friction(a[0], "laminar"), [3e4]),
    ("skin_friction_turbulent", lambda a: hydro.skin_friction(a[0], "turbulent"), [3e4]),
    ("skin_friction_ittc", lambda a: hydro.skin_friction(a[0], "ittc"), [3e4]),
    ("section_lift_slope", lambda a: hydro.section_lift_slope(a[0], a[1]), [0.16, 0.8]),
    ("helmbold_lift_slope", lambda a: hydro.datcom_lift_slope(a[0], a[1], 0.0), [5.6, 8.2]),
    ("body_lift_factor", lambda a: hydro.body_lift_factor(a[0], a[1], a[2], a[3]), [0.084, 0.1176, 0.28, 0.98]),
    ("body_lift_factor_no_body", lambda a: hydro.body_lift_factor(a[0], a[1], a[2], a[3]), [0.08, 0.1, 0.0, 1.0]),
    (
        "oswald_efficiency",
        lambda a: hydro.oswald_efficiency(a[0], a[1], a[2], a[3], a[4]),
        [0.5, 10.9, 0.1, 0.28, 0.98],
    ),
    ("profile_drag", lambda a: hydro.profile_drag(a[0], a[1], a[2], a[3], "turbulent"), [0.1, 0.16, 0.3, 1.19e-6]),
    (
        "hull_axial_drag_coefficient",
        lambda a: hydro.hull_axial_drag_coefficient(a[0], a[1], a[2], a[3], "laminar"),
        [1.04, 0.28, 0.3, 1.19e-6],
    ),
    ("complete_elliptic_e", lambda a: hydro.complete_elliptic_e(a[0]), [0.7]),
    ("finite_span_added_mass_factor", lambda a: hydro.finite_span_added_mass_factor(a[0]), [8.2]),
    ("flap_effectiveness", lambda a: hydro.flap_effectiveness(a[0]), [0.3]),
]


@pytest.mark.parametrize("name, fun, args", _SCALAR_FUNCS, ids=[f[0] for f in _SCALAR_FUNCS])
def test_hydro_functions_float_and_sx_agree(name, fun, args):
    numeric = _num(fun(args))
    assert math.isfinite(numeric)
    sym = ca.SX.sym("a", len(args))
    graph = ca.Function(name, [sym], [fun([sym[i] for i in range(len(args))])])
    assert _num(graph(ca.DM(args))) == pytest.approx(numeric, rel=1e-14)


def test_surface_coefficients_float_and_symbolic_vehicle_agree(presets):
    vehicle = presets["utp-tapered"]
    p = ca.SX.sym("p", len(parameter_values(vehicle)))
    symbolic = with_parameters(vehicle, p)
    for name, vertical in (("wing", False), ("horizontal_tail", False), ("vertical_tail", True)):
        numeric = hydro.surface_coefficients(vehicle, getattr(vehicle, name), vertical)
        graph = hydro.surface_coefficients(symbolic, getattr(symbolic, name), vertical)
        fields = [f.name for f in dataclasses.fields(numeric)]
        fun = ca.Function("c", [p], [ca.SX(getattr(graph, f)) for f in fields])
        got = [_num(v) for v in fun(parameter_values(vehicle))]
        np.testing.assert_allclose(got, [_num(getattr(numeric, f)) for f in fields], rtol=1e-14, atol=1e-15)


def test_forces_float_and_symbolic_vehicle_agree(presets, preset_name):
    vehicle = presets[preset_name]
    nu = ca.DM([0.31, 0.02, 0.03, 0.05, -0.04, 0.06])
    p = ca.SX.sym("p", len(parameter_values(vehicle)))
    symbolic = hydro.hydrodynamics_for(with_parameters(vehicle, p), vehicle)
    fun = ca.Function("tau", [p], [symbolic.forces(nu, 0.05, -0.04), symbolic.added_mass()])
    tau_sym, ma_sym = fun(parameter_values(vehicle))
    numeric = hydro.hydrodynamics_for(vehicle)
    np.testing.assert_allclose(np.array(tau_sym), np.array(numeric.forces(nu, 0.05, -0.04)), rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(np.array(ma_sym), np.array(numeric.added_mass()), rtol=1e-13, atol=1e-16)


# ----------------------------------------------------------------------------- strip theory (§4(a))
def test_seed_wing_lift_slope_build_up(presets):
    """a = Helmbold(a0, A) * min(S_exp/S_ref * 1.07 (1 + d/b)^2, 0.98) composed by hand."""
    vehicle = presets["utp-rectangular"]
    c = hydro.surface_coefficients(vehicle, vehicle.wing, vertical=False)
    a0 = TWO_PI * (1 + 0.77 * 0.16) * 0.8
    aspect = 0.98**2 / (0.98 * 0.12)
    k = a0 / (math.pi * aspect)
    factor = min(0.70 / 0.98 * 1.07 * (1 + 0.28 / 0.98) ** 2, 0.98)
    assert _num(c.aspect_ratio) == pytest.approx(aspect, rel=1e-14)
    assert _num(c.lift_slope) == pytest.approx(a0 / (math.sqrt(1 + k**2) + k) * factor, rel=1e-13)
    # exposed panels carry the finite-wing slope, the hull carries the rest on the centreline
    assert _num(c.panel_lift_slope) == pytest.approx(a0 / (math.sqrt(1 + k**2) + k), rel=1e-13)
    assert _num(c.panel_lift_slope) * _num(c.exposed_area) + _num(c.carryover_lift) == pytest.approx(
        _num(c.lift_slope) * _num(c.area), rel=1e-13
    )


def _profile_area(vehicle, surf, vertical, weight=lambda s: 1.0):
    """Integral of C_d0(c) c w(s) ds over the exposed span: laminar Blasius friction at each strip's
    own chord Reynolds number, Hoerner form factor (both halves of a horizontal surface)."""
    t = int(surf.section[-2:]) / 100
    nu, speed = vehicle.kinematic_viscosity, vehicle.reference_speed
    tip = surf.span if vertical else surf.span / 2

    def fun(s):
        chord = surf.root_chord * (1 - (1 - surf.taper) * s / tip)
        return 2 * 1.328 / np.sqrt(speed * chord / nu) * (1 + 2 * t + 60 * t**4) * chord * weight(s)

    assert surf.skin_friction == "laminar"
    return surf.profile_drag_factor * (1 if vertical else 2) * _quad(fun, surf.exposed_root_offset, tip)


def _closed_form_setup(vehicle, name="wing", vertical=False):
    surf = getattr(vehicle, name)
    c = hydro.surface_coefficients(vehicle, surf, vertical)
    rho, speed = vehicle.water_density, vehicle.reference_speed
    # lift-slope area plus the profile-drag area (physics.md §4(a): Z_w = -1/2 rho V (a S + S C_D0))
    slope_area = _num(c.lift_slope) * _num(c.area) + _profile_area(vehicle, surf, vertical)
    return surf, c, rho, speed, slope_area


def test_wing_only_heave_damping(presets, geometry_preset_name):
    vehicle = _wing_only(presets[geometry_preset_name])
    _, _, rho, speed, slope_area = _closed_form_setup(vehicle)
    d = coefficient_report.damping_derivatives(vehicle)
    assert d["Z_w"] == pytest.approx(-0.5 * rho * speed * slope_area, rel=1e-7)
    assert d["Z_u"] == pytest.approx(0.0, abs=1e-12)
    assert d["X_w"] == pytest.approx(0.0, abs=1e-12)


def _log_friction_slope(law, reynolds):
    """d ln C_f / d ln Re of the friction laws: Blasius -1/2, Prandtl-Schlichting -2.58/ln Re,
    ITTC-57 -2/(log10 Re - 2)/ln 10."""
    if law == "laminar":
        return -0.5
    if law == "turbulent":
        return -2.58 / math.log(reynolds)
    return -2.0 / ((math.log10(reynolds) - 2) * math.log(10))


@pytest.mark.parametrize("reynolds_speed", ["reference", "actual"])
def test_wing_only_drag_derivative(presets, geometry_preset_name, reynolds_speed):
    """X_u = -rho V (S_F C_D,F (1 + k_h/2) + S_exp C_d0 (1 + k_w/2)) with k = d ln C_f/d ln Re when the
    Reynolds numbers follow the speed (k = 0 when frozen): D = 1/2 rho S C_d(V) V^2 differentiated
    by hand -- factor rho, not rho/2 (physics.md §4(a))."""
    vehicle = dataclasses.replace(_wing_only(presets[geometry_preset_name]), reynolds_speed=reynolds_speed)
    _, c, rho, speed, _ = _closed_form_setup(vehicle)
    hull = vehicle.hull
    hull_cd = _num(
        hydro.hull_axial_drag_coefficient(
            hull.length, hull.diameter, speed, vehicle.kinematic_viscosity, hull.skin_friction
        )
    ) * getattr(hull, "drag_factor", 1.0)
    hull_area = math.pi * hull.diameter**2 / 4 * hull_cd
    wing_area = _profile_area(vehicle, vehicle.wing, False)
    drag_area = hull_area + wing_area
    if reynolds_speed == "actual":
        k_hull = _log_friction_slope(hull.skin_friction, speed * hull.length / vehicle.kinematic_viscosity)
        k_wing = _log_friction_slope(vehicle.wing.skin_friction, 1.0)
    else:
        k_hull = k_wing = 0.0
    d = coefficient_report.damping_derivatives(vehicle)
    rtol = 1e-9 if vehicle.wing.taper == 1 else QUAD_RTOL
    expected = -rho * speed * (hull_area * (1 + k_hull / 2) + wing_area * (1 + k_wing / 2))
    assert d["X_u"] == pytest.approx(expected, rel=max(rtol, 1e-7))
    assert d["X_uu"] == pytest.approx(-0.5 * rho * drag_area, rel=rtol)


def _profile_y2(vehicle, wing):
    """Integral of C_d0(c(y)) c(y) y^2 dy over the exposed span (laminar, strip chord Reynolds)."""
    return _profile_area(vehicle, wing, False, weight=lambda y: y**2)


# The model integrates strip profile drag C_d0(c) c ~ c^(1/2) by 4-point Gauss (exact only for
# polynomials): relative error < 1e-3 for tapered surfaces, 0 for rectangular ones.
QUAD_RTOL = 1e-3


def test_wing_only_roll_damping(presets, geometry_preset_name):
    """K_p = -1/2 rho V (a_panel + C_d0) int_exposed c y^2 dy (strip theory, physics.md §4(a)); the
    lift carried over by the hull acts on the centreline and adds no roll damping."""
    vehicle = _wing_only(presets[geometry_preset_name])
    wing, c, rho, speed, _ = _closed_form_setup(vehicle)
    e, half = wing.exposed_root_offset, wing.span / 2
    cy2 = 2 * _quad(lambda y: _chord(y, wing) * y**2, e, half)
    expected = -0.5 * rho * speed * (_num(c.panel_lift_slope) * cy2 + _profile_y2(vehicle, wing))
    rtol = 1e-9 if wing.taper == 1 else QUAD_RTOL
    assert coefficient_report.damping_derivatives(vehicle)["K_p"] == pytest.approx(expected, rel=rtol)
    # for a wing without a hull cut-out this is the closed form c_r b^3 (1 + 3 taper)/48
    whole = _wing_only(presets[geometry_preset_name], exposed_root_offset=0.0)
    _, cw, *_ = _closed_form_setup(whole)
    closed = wing.root_chord * wing.span**3 * (1 + 3 * wing.taper) / 48
    assert coefficient_report.damping_derivatives(whole)["K_p"] == pytest.approx(
        -0.5 * rho * speed * (_num(cw.panel_lift_slope) * closed + _profile_y2(whole, whole.wing)), rel=rtol
    )


@pytest.mark.parametrize("x_wing", [-0.2, 0.15])
def test_wing_at_x_offset_pitch_derivatives(presets, x_wing):
    """Horizontal surface at x: Z_q = M_w = +1/2 rho V a S x, M_q = -1/2 rho V a S x^2."""
    vehicle = _wing_only(presets["utp-rectangular"], x=x_wing)
    _, _, rho, speed, slope_area = _closed_form_setup(vehicle)
    d = coefficient_report.damping_derivatives(vehicle)
    q_va = 0.5 * rho * speed * slope_area
    assert d["Z_q"] == pytest.approx(q_va * x_wing, rel=1e-7)
    assert d["M_w"] == pytest.approx(q_va * x_wing, rel=1e-7)
    assert d["M_q"] == pytest.approx(-q_va * x_wing**2, rel=1e-7)
    assert d["M_q"] < 0


def test_vertical_fin_yaw_derivatives(presets, geometry_preset_name):
    """Aft fin: N_v = -1/2 rho V eta a S x_f > 0 (weathercock), N_r = -1/2 rho V eta a S x_f^2 < 0."""
    full = presets[geometry_preset_name]
    no_fin = dataclasses.replace(full, vertical_tail=None)
    fin, _, rho, speed, slope_area = _closed_form_setup(full, "vertical_tail", vertical=True)
    assert fin.x < 0 and fin.sweep == 0.0
    with_fin, without = coefficient_report.damping_derivatives(full), coefficient_report.damping_derivatives(no_fin)
    q_va = 0.5 * rho * speed * fin.efficiency * slope_area
    assert with_fin["Y_v"] - without["Y_v"] == pytest.approx(-q_va, rel=QUAD_RTOL)
    assert with_fin["N_v"] - without["N_v"] == pytest.approx(-q_va * fin.x, rel=QUAD_RTOL)
    assert with_fin["N_r"] - without["N_r"] == pytest.approx(-q_va * fin.x**2, rel=QUAD_RTOL)
    assert with_fin["N_v"] > 0
    assert with_fin["N_r"] < 0


def test_elevator_derivatives(presets, geometry_preset_name):
    """Z_ds = -1/2 rho V^2 eta tau a S < 0 and M_ds = -x_t Z_ds < 0 for an aft tail (nose-down)."""
    vehicle = presets[geometry_preset_name]
    tail = vehicle.horizontal_tail
    c = hydro.surface_coefficients(vehicle, tail, vertical=False)
    rho, speed = vehicle.water_density, vehicle.reference_speed
    z_ds = -0.5 * rho * speed**2 * tail.efficiency * _num(c.control_effectiveness) * _num(c.lift_slope) * _num(c.area)
    d = coefficient_report.damping_derivatives(vehicle)
    assert d["Z_ds"] == pytest.approx(z_ds, rel=1e-9)
    assert d["M_ds"] == pytest.approx(-tail.x * z_ds, rel=1e-9)
    assert d["X_ds"] == pytest.approx(0.0, abs=1e-12)
    assert d["Z_ds"] < 0 and d["M_ds"] < 0


def test_rudder_derivatives(presets, geometry_preset_name):
    """Y_dr = -1/2 rho V^2 eta tau a S < 0 and N_dr = x_f Y_dr > 0 (nose to starboard)."""
    vehicle = presets[geometry_preset_name]
    fin = vehicle.vertical_tail
    c = hydro.surface_coefficients(vehicle, fin, vertical=True)
    rho, speed = vehicle.water_density, vehicle.reference_speed
    y_dr = -0.5 * rho * speed**2 * fin.efficiency * _num(c.control_effectiveness) * _num(c.lift_slope) * _num(c.area)
    d = coefficient_report.damping_derivatives(vehicle)
    assert d["Y_dr"] == pytest.approx(y_dr, rel=1e-9)
    assert d["N_dr"] == pytest.approx(fin.x * y_dr, rel=1e-9)
    assert d["N_dr"] > 0


def _datcom_downwash(vehicle, aspect):
    """DATCOM 4.4.1 low-speed downwash gradient by hand (unswept surfaces)."""
    wing, tail = vehicle.wing, vehicle.horizontal_tail
    k_a = 1 / aspect - 1 / (1 + aspect**1.7)
    k_l = (10 - 3 * wing.taper) / 7
    arm = wing.x - tail.x  # unswept: MAC quarter chords at the roots' x
    k_h = (1 - abs(tail.z - wing.z) / wing.span) / (2 * arm / wing.span) ** (1 / 3)
    return 4.44 * (k_a * k_l * k_h) ** 1.19


@pytest.mark.parametrize("downwash", ["datcom", "far-wake"])
def test_tail_heave_damping_includes_downwash(presets, downwash):
    """The tail sees alpha (1 - de/da): Delta Z_w = -1/2 rho V eta (a S (1 - de/da) + C_d0 S_exp),
    de/da by DATCOM 4.4.1 or the far-wake 2 a/(pi A); DATCOM is about 19 % lower here (the review
    of the paper study found the far wake 23 % above it on its presets)."""
    full = dataclasses.replace(presets["utp-rectangular"], downwash=downwash)
    no_tail = dataclasses.replace(full, horizontal_tail=None)
    tail, c, rho, speed, _ = _closed_form_setup(full, "horizontal_tail")
    wing = hydro.surface_coefficients(full, full.wing, vertical=False)
    far_wake = 2 * _num(wing.lift_slope) / (math.pi * _num(wing.aspect_ratio))
    datcom = _datcom_downwash(full, _num(wing.aspect_ratio))
    assert 1.15 < far_wake / datcom < 1.3
    de_da = datcom if downwash == "datcom" else far_wake
    assert _num(hydro.GeometryHydrodynamics(full).downwash_gradient()) == pytest.approx(de_da, rel=1e-14)
    expected = (
        -0.5
        * rho
        * speed
        * tail.efficiency
        * (_num(c.lift_slope) * _num(c.area) * (1 - de_da) + _profile_area(full, tail, False))
    )
    got = coefficient_report.damping_derivatives(full)["Z_w"] - coefficient_report.damping_derivatives(no_tail)["Z_w"]
    assert got == pytest.approx(expected, rel=QUAD_RTOL)


def test_damping_derivatives_match_finite_differences(presets):
    vehicle = presets["utp-tapered"]
    model = hydro.hydrodynamics_for(vehicle)
    speed = vehicle.reference_speed
    d = coefficient_report.damping_derivatives(vehicle)
    h = 1e-6
    base = np.array([speed, 0, 0, 0, 0, 0.0])
    # all 12 perturbed velocities in one numeric evaluation of the force model
    tau = {
        (j, sign): np.array(model.forces(ca.DM(base + sign * h * np.eye(6)[j]))).ravel()
        for j in range(6)
        for sign in (1, -1)
    }
    for name, (force, vel) in coefficient_report.DERIVATIVE_NAMES.items():
        i, j = "XYZKMN".index(force), "uvwpqr".index(vel)
        fd = (tau[j, 1][i] - tau[j, -1][i]) / (2 * h)
        assert d[name] == pytest.approx(fd, rel=1e-5, abs=1e-7), name


# ----------------------------------------------------------------------------- added mass
def test_added_mass_is_symmetric_positive_definite(presets, preset_name):
    ma = np.array(hydro.hydrodynamics_for(presets[preset_name]).added_mass())
    np.testing.assert_allclose(ma, ma.T, rtol=0, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(ma) > 0)


def test_wing_strip_added_mass_closed_forms(presets):
    """Rectangular wing strips at mid-chord x_m = x - c/4 (physics.md §2.2): Z_wdot = -K3D rho pi/4 int c^2,
    K_pdot = -K3D rho pi/4 int c^2 y^2, Z_qdot = +K3D rho pi/4 int c^2 x_m, M_qdot adds the section pitch."""
    vehicle = _wing_only(presets["utp-rectangular"])
    wing = vehicle.wing
    ma = np.array(hydro.hydrodynamics_for(vehicle).added_mass()) - np.array(hydro.hull_added_mass(vehicle))
    k3d = _num(hydro.finite_span_added_mass_factor(0.98 / 0.12))
    rho, c = vehicle.water_density, wing.root_chord
    span_exposed = wing.span - 2 * wing.exposed_root_offset
    e, half = wing.exposed_root_offset, wing.span / 2
    mu = k3d * rho * math.pi / 4
    x_mid = wing.x - c / 4
    assert ma[2, 2] == pytest.approx(mu * c**2 * span_exposed, rel=1e-13)
    assert ma[3, 3] == pytest.approx(mu * c**2 * 2 * _quad(lambda y: y**2, e, half), rel=1e-12)
    assert ma[2, 4] == pytest.approx(-mu * c**2 * span_exposed * x_mid, rel=1e-12)  # = -Z_qdot
    assert ma[4, 4] == pytest.approx(
        mu * c**2 * span_exposed * x_mid**2 + rho * math.pi * c**4 / 128 * span_exposed, rel=1e-12
    )
    # a symmetric wing couples neither sway nor yaw
    np.testing.assert_allclose(ma[[0, 1, 5], :], 0.0, rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------- K coefficients (§4(b))
def _r_bf(alpha, beta):
    ca_, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    return np.array([[ca_ * cb, -ca_ * sb, -sa], [sb, cb, 0.0], [sa * cb, -sa * sb, ca_]])


@pytest.mark.parametrize("speed, alpha, beta", [(0.3, 0.04, 0.0), (0.35, 0.08, -0.05), (0.2, -0.1, 0.12)])
def test_k_coefficient_forces_by_hand(presets, speed, alpha, beta):
    vehicle = presets["slocum-like"]
    k = vehicle.coefficients
    p, q, r = 0.03, -0.02, 0.05
    nu1 = speed * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta), math.sin(alpha) * math.cos(beta)])
    tau = np.array(hydro.KCoefficientHydrodynamics(vehicle).forces(ca.DM([*nu1, p, q, r]))).ravel()
    v2 = speed**2
    drag = (2.15 + 25.0 * alpha**2) * v2  # LG01 values of the preset
    lift = (0.0 + 132.5 * alpha) * v2
    side = k.K_beta * beta * v2
    moments = v2 * np.array([k.K_MR * beta + k.K_p * p, k.K_M0 + k.K_M * alpha + k.K_q * q, k.K_MY * beta + k.K_r * r])
    rbf = _r_bf(alpha, beta)
    np.testing.assert_allclose(tau[:3], rbf @ np.array([-drag, side, -lift]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(tau[3:], rbf @ moments, rtol=1e-12, atol=1e-15)
    if beta == 0.0:
        # wings-level: X = -D cos(a) + L sin(a), Z = -D sin(a) - L cos(a)
        assert tau[0] == pytest.approx(-drag * math.cos(alpha) + lift * math.sin(alpha), rel=1e-12)
        assert tau[2] == pytest.approx(-drag * math.sin(alpha) - lift * math.cos(alpha), rel=1e-12)


def test_munk_in_coefficients_removes_exactly_the_translational_munk_moment(presets):
    base = presets["slocum-like"]
    assert base.coefficients.munk_in_coefficients is False
    measured = dataclasses.replace(base, coefficients=dataclasses.replace(base.coefficients, munk_in_coefficients=True))
    x = np.zeros(12)
    x[3:6] = [0.1, -0.3, 0.2]
    x[6:12] = [0.3, 0.02, 0.04, 0.05, -0.03, 0.02]
    u = np.array([0.05, 0.01, 0.1])
    explicit = build_model(base).terms(x, u, parameter_values(base))
    removed = build_model(measured).terms(x, u, parameter_values(measured))
    a11 = np.array(base.coefficients.added_mass)[:3, :3]
    nu1 = x[6:9]
    munk = np.cross(a11 @ nu1, nu1)
    assert np.linalg.norm(munk) > 1e-3  # the test state has a Munk moment to remove
    diff = np.array(removed[1]).ravel() - np.array(explicit[1]).ravel()
    np.testing.assert_allclose(diff[:3], 0.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(diff[3:], -munk, rtol=1e-12, atol=1e-15)
    # pitch component for diagonal M_A is (m_f3 - m_f1) u w (physics.md §2.2)
    assert munk[1] == pytest.approx((70.0 - 5.0) * nu1[0] * nu1[2], rel=1e-12)
    assert munk[1] > 0  # nose-up for alpha > 0: destabilising
    np.testing.assert_array_equal(np.array(removed[0]), np.array(explicit[0]))
    np.testing.assert_array_equal(np.array(removed[2]), np.array(explicit[2]))


def test_geometry_model_removes_the_surfaces_munk_couple_only(presets):
    """The correction is -sum mu u w about y for horizontal surfaces and +sum mu u v about z for
    the fin, mu = K3D rho pi c^2/4 ds over the exposed span (the hull's Munk moment stays)."""
    vehicle = presets["utp-tapered"]
    model = hydro.GeometryHydrodynamics(vehicle)
    rho = vehicle.water_density
    assert np.allclose(np.array(model.munk_correction(ca.DM([0.3, 0, 0, 0, 0, 0]))), 0.0, atol=1e-15)

    def mu_total(surface, vertical):
        k3d = _num(hydro.surface_coefficients(vehicle, surface, vertical).added_mass_factor)
        if vertical:
            chord = lambda s: surface.root_chord * (1 - (1 - surface.taper) * s / surface.span)  # noqa: E731
            return k3d * rho * np.pi / 4 * _quad(lambda s: chord(s) ** 2, surface.exposed_root_offset, surface.span)
        return (
            2
            * k3d
            * rho
            * np.pi
            / 4
            * _quad(lambda y: _chord(y, surface) ** 2, surface.exposed_root_offset, surface.span / 2)
        )

    u, v, w = 0.3, 0.01, 0.02
    corr = np.array(model.munk_correction(ca.DM([u, v, w, 0, 0, 0]))).ravel()
    mu_h = mu_total(vehicle.wing, False) + mu_total(vehicle.horizontal_tail, False)
    mu_v = mu_total(vehicle.vertical_tail, True)
    np.testing.assert_allclose(corr, [0.0, -mu_h * u * w, mu_v * u * v], rtol=1e-10, atol=1e-15)


def test_bare_wing_moment_acts_at_the_quarter_chord(presets):
    """A rectangular wing alone (no hull added mass, no tail) in steady translation at small
    alpha: hydrodynamic force plus added-mass Coriolis moment puts the centre of pressure at the
    quarter chord (the Munk couple is counted once, physics.md §2.3)."""
    base = presets["utp-rectangular"]
    wing = dataclasses.replace(base.wing, x=0.1, exposed_root_offset=0.0)
    tiny_hull = dataclasses.replace(base.hull, length=0.02, diameter=0.001)
    vehicle = dataclasses.replace(base, wing=wing, horizontal_tail=None, vertical_tail=None, hull=tiny_hull)
    model = build_model(vehicle)
    alpha, speed = math.radians(3.0), 0.3
    x = model.state_vector(u=speed * math.cos(alpha), w=speed * math.sin(alpha))
    tau, coriolis, _, _ = (np.array(t).ravel() for t in model.terms(x, model.input_vector(), model.p))
    total = tau + coriolis
    # moment about the quarter-chord point r_qc = (0.1, 0, 0): M_qc = M - (r_qc x F)_y
    m_qc = total[4] - (0.0 * total[0] - 0.1 * total[2])
    assert abs(m_qc) < 1e-6 * abs(total[2]) * wing.root_chord


def test_derived_coefficients_report(presets, preset_name):
    vehicle = presets[preset_name]
    out = coefficient_report.derived_coefficients(vehicle)
    assert out["hydrodynamic_model"] == vehicle.hydro_kind
    assert np.array(out["added_mass_6x6"]).shape == (6, 6)
    if vehicle.hydro_kind == "geometry":
        assert set(out["surfaces"]) == {"wing", "horizontal_tail", "vertical_tail"}
        assert out["hull"]["lamb_k1"] == pytest.approx(0.09059, rel=1e-4)
        assert out["surfaces"]["wing"]["lift_slope_per_rad"] > 0
    elif preset_name == "slocum-like":
        assert out["k_coefficients"]["K_L"] == 132.5
    else:  # dimensionless form: K_L = 1/2 rho S C_L
        assert out["k_coefficients"]["K_L"] == pytest.approx(0.5 * 1004.0 * 0.1 * 7.5343, rel=1e-14)


def test_carry_over_follows_the_local_hull_diameter(presets):
    """The body factor uses the hull's mean diameter over the surface's root chord (by hand for
    the spheroid), not more than the cut-out; a tail moved behind the stern carries almost no
    lift across its root gap (the fuzz-review finding on tapering sterns)."""
    vehicle = presets["utp-rectangular"]
    hull, tail = vehicle.hull, vehicle.horizontal_tail
    xs = np.linspace(tail.x + tail.root_chord / 4, tail.x - 0.75 * tail.root_chord, 20001)
    radius = hull.diameter * np.sqrt(np.clip(1 - ((xs - hull.x_center) / (hull.length / 2)) ** 2, 0, None))
    by_hand = float(np.trapezoid(radius, xs) / (xs[-1] - xs[0]))
    got = _num(hydro.local_hull_diameter(hull, xs[0], xs[-1]))
    assert got == pytest.approx(by_hand, rel=2e-3)  # the stern's square-root end limits Gauss accuracy
    assert got < 2 * tail.exposed_root_offset  # the stern is narrower than the stated cut-out
    mid = _num(hydro.surface_coefficients(vehicle, tail, False).carryover_lift)
    behind = dataclasses.replace(vehicle, horizontal_tail=dataclasses.replace(tail, x=hull.x_center - hull.length))
    far = _num(hydro.surface_coefficients(behind, behind.horizontal_tail, False).carryover_lift)
    assert 0 <= far < 0.15 * mid


@pytest.mark.parametrize("preset", ["slocum-like", "utp-rectangular", "utp-tapered"])
def test_model_damping_derivatives_equal_the_vehicle_graph(presets, model_of, preset):
    """The model's tau_hyd Jacobian (one function per structure, p varied) gives the derivatives of
    the vehicle's own graph, at the reference speed and another, for a changed hull and wing."""
    model = model_of(preset)
    changes = {"hull.length": presets[preset].hull.length * 1.1}
    if presets[preset].wing is not None:
        changes["wing.span"] = presets[preset].wing.span * 0.9
    vehicle = gc.parameters.with_changes(presets[preset], **changes)
    for speed in (None, 0.45):
        expected = coefficient_report.damping_derivatives(vehicle, speed)
        got = coefficient_report.model_damping_derivatives(model, model.parameters_of(vehicle), speed)
        assert set(got) == set(expected)
        for name, value in expected.items():
            assert got[name] == pytest.approx(value, rel=1e-12, abs=1e-14), name
