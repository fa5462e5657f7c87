"""The lifting line (span_model = "lifting-line", issue 24 item 3): classical closed forms and
Glauert's series with linear sections, AeroSandbox's vortex lattice for the utp wings, the polar
iteration's residual, and trims and linearisations against finite differences."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi import lifting_line as ll
from glider_casadi.errors import VehicleValidationError
from glider_casadi.sections import section_polar


def _linear_wing(chord_at, span, a0, area, half_panels=ll.HALF_PANELS):
    """(C_L per rad, span efficiency) of a flat unswept wing of linear sections from the module's solver."""
    edges, controls = ll.cosine_stations(span / 2, half_panels)
    panels = ll.planform_panels(edges, [0.0] * len(edges), controls, chord_at)
    d = ll.influence_matrix(panels)
    c, w = ca.DM(panels.chord), ca.DM(panels.width)
    ones = ca.DM.ones(c.shape[0], 1)
    alpha = 0.05
    g = ll.linear_circulation(d, c, a0, alpha * ones, ones)
    ai = ll.induced_angles(d, g, ones)
    cl = a0 * (alpha - ai)
    lift = float(ca.sum1(cl * c * w)) / area
    drag = float(ca.sum1(cl * c * w * ai)) / area
    aspect = span**2 / area
    return lift / alpha, lift**2 / (math.pi * aspect * drag)


def _glauert_rectangular(aspect, a0, terms=60):
    """Glauert's series for a rectangular wing (Anderson, Fundamentals of Aerodynamics, sec. 5.3.2):
    sum A_n sin(n t) (4b/(a0 c) + n/sin t) = alpha at collocation points; C_L = pi A A_1,
    C_Di = pi A sum n A_n^2 (symmetric loading: odd n). Returns (C_L per rad, e)."""
    n = np.arange(1, 2 * terms, 2)
    theta = np.linspace(0, np.pi / 2, terms + 1)[1:]
    mu = a0 / (4 * aspect)  # a0 c/(4 b) for a chord c = b/A
    m = np.sin(np.outer(theta, n)) * (1 + mu * n / np.sin(theta)[:, None])
    coeff = np.linalg.solve(m, mu * np.ones(terms))  # per unit alpha
    lift = math.pi * aspect * coeff[0]
    drag = math.pi * aspect * np.sum(n * coeff**2)
    return lift, lift**2 / (math.pi * aspect * drag)


@pytest.mark.parametrize("a0", [2 * math.pi, 5.0])
@pytest.mark.parametrize("aspect", [4.0, 8.0, 12.0])
def test_elliptic_wing_gives_prandtls_slope_and_unit_span_efficiency(aspect, a0):
    span = 1.0
    root = 4 * span / (math.pi * aspect)  # elliptic: S = pi b c0 / 4
    area = math.pi * span * root / 4
    slope, e = _linear_wing(lambda s: root * math.sqrt(max(0.0, 1 - (2 * s / span) ** 2)), span, a0, area)
    want = a0 / (1 + a0 / (math.pi * aspect))
    assert slope == pytest.approx(want, rel=0.01)
    assert e == pytest.approx(1.0, rel=0.01)


@pytest.mark.parametrize("aspect", [4.0, 6.0, 10.0])
def test_rectangular_wing_matches_glauerts_series(aspect):
    a0, span = 2 * math.pi, 1.0
    chord = span / aspect
    slope, e = _linear_wing(lambda s: chord, span, a0, span * chord)
    want_slope, want_e = _glauert_rectangular(aspect, a0)
    assert slope == pytest.approx(want_slope, rel=0.01)
    assert e == pytest.approx(want_e, rel=0.01)
    # and the series itself against the elliptic bound: a rectangular wing is less efficient
    assert want_e < 1.0 and want_slope < a0 / (1 + a0 / (math.pi * aspect))


def _surface_lift_slope(vehicle, surface, alpha=0.035):
    """C_L per rad on the gross area of one horizontal surface of the vehicle (lifting line)."""
    nu = ca.DM([math.cos(alpha), 0, math.sin(alpha), 0, 0, 0])
    local, _ = ll.surface_elements(vehicle, surface, surface, False, nu, 0.0, 1.0)
    area = surface.span * surface.root_chord * (1 + surface.taper) / 2
    return float(sum(float(e[5]) for e in local)) / area / math.sin(2 * alpha) * 2


@pytest.mark.parametrize("preset", ["utp-rectangular", "utp-tapered"])
def test_utp_wing_lift_slope_agrees_with_aerosandbox_lifting_line(presets, preset):
    """AeroSandbox's LiftingLine (horseshoe vortices, NeuralFoil sections at C_l(alpha_geometric)
    with 2 pi for the induced part) on the gross wing, against ours with the linear section of
    NeuralFoil's lift slope at the same Reynolds number (air at 50 m/s, Re 4e5)."""
    asb = pytest.importorskip("aerosandbox")
    wing = presets[preset].wing
    af = asb.Airfoil("naca0016")
    speed, nu_air = 50.0, 1.46e-5
    reynolds = speed * geometry_mac(wing) / nu_air
    nf = [
        float(np.ravel(af.get_aero_from_neuralfoil(alpha=a, Re=reynolds, mach=speed / 340.0)["CL"])[0])
        for a in (-2.0, 2.0)
    ]
    a0 = (nf[1] - nf[0]) / math.radians(4.0)
    section = dataclasses.replace(wing, section_lift_slope_factor=a0 / (2 * math.pi * (1 + 0.77 * 0.16)))
    ours = _surface_lift_slope(presets[preset], section)
    xsecs = [
        asb.WingXSec(xyz_le=[0, 0, 0], chord=wing.root_chord, airfoil=af),
        asb.WingXSec(xyz_le=[0, wing.span / 2, 0], chord=wing.root_chord * wing.taper, airfoil=af),
    ]
    plane = asb.Airplane(wings=[asb.Wing(xsecs=xsecs, symmetric=True)])
    cl = [
        asb.LiftingLine(plane, asb.OperatingPoint(velocity=speed, alpha=a), spanwise_resolution=12).run()["CL"]
        for a in (-2.0, 2.0)
    ]
    theirs = (cl[1] - cl[0]) / math.radians(4.0)
    assert ours == pytest.approx(theirs, rel=0.03)


def geometry_mac(wing):
    """Mean aerodynamic chord [m] of a trapezoid."""
    t = wing.taper
    return 2 / 3 * wing.root_chord * (1 + t + t * t) / (1 + t)


def test_fin_with_its_image_is_the_mirrored_wing(presets):
    """A fin on the hull (image method) carries the lift of one half of the wing of span 2h."""
    fin = presets["utp-rectangular"].vertical_tail
    v = presets["utp-rectangular"]
    beta = math.radians(2.0)
    nu = ca.DM([math.cos(beta), math.sin(beta), 0, 0, 0, 0])
    local, _ = ll.surface_elements(v, fin, fin, True, nu, 0.0, 1.0)
    fin_lift = sum(float(e[5]) for e in local)
    wing = dataclasses.replace(fin, span=2 * fin.span)
    nu_w = ca.DM([math.cos(beta), 0, math.sin(beta), 0, 0, 0])
    wing_lift = sum(float(e[5]) for e in ll.surface_elements(v, wing, wing, False, nu_w, 0.0, 1.0)[0])
    assert fin_lift == pytest.approx(wing_lift / 2, rel=1e-9)


def test_polar_iteration_converges_where_plain_newton_does_not():
    """The low-Re NACA 0016 polar (n_crit 9: flat, then 2x the thin-airfoil slope near 1.5 deg)."""
    polar = section_polar("NACA0016")
    wing = gc.load_vehicle("utp-rectangular").wing
    panels = ll.surface_panels(wing, False)
    d = ca.evalf(ll.influence_matrix(panels))
    n = d.shape[0]
    chord = ca.evalf(ca.vertcat(*panels.chord))
    ones = ca.DM.ones(n, 1)
    slope = 2 * math.pi * (1 + 0.77 * 0.16) * 0.8
    for alpha_deg in (0.8, 1.5, 3.2, 6.0):
        args = (d, chord, math.radians(alpha_deg) * ones, ones, 3.6e4 * ones, 9.0, slope)
        g, residual = ll.polar_solver(polar, n)(*args)
        assert float(ca.mmax(ca.fabs(residual))) < ll.RESIDUAL_TOLERANCE
        # the solution satisfies the circulation equations: G = 1/2 c C_l(alpha - D G)
        alpha_eff = math.radians(alpha_deg) - d @ g
        cl = ca.vertcat(*(polar.cl(alpha_eff[k], 3.6e4, 9.0) for k in range(n)))
        np.testing.assert_allclose(np.array(g), np.array(0.5 * chord * cl), atol=1e-9)
    # too few steps are seen by the residual (not silently accepted)
    _, short = ll.polar_solver(polar, n, steps=ll.FINAL_STEPS + 1)(
        d, chord, math.radians(3.2) * ones, ones, 3.6e4 * ones, 9.0, slope
    )
    assert float(ca.mmax(ca.fabs(short))) > ll.RESIDUAL_TOLERANCE


def test_unknown_span_model_is_refused(presets):
    v = presets["utp-rectangular"]
    with pytest.raises(VehicleValidationError, match="span_model"):
        gc.build_model(dataclasses.replace(v, wing=dataclasses.replace(v.wing, span_model="vlm")))


@pytest.fixture(scope="module")
def polar_ll_model(presets):
    v = presets["utp-rectangular"]
    surfaces = {
        s: dataclasses.replace(getattr(v, s), section_model="polar", span_model="lifting-line")
        for s in ("wing", "horizontal_tail")
    }
    surfaces["vertical_tail"] = dataclasses.replace(v.vertical_tail, span_model="lifting-line")
    return gc.build_model(dataclasses.replace(v, **surfaces), compiled=False)


@pytest.mark.slow  # about 15 s: the first trim of the model builds its Newton kernels
def test_lifting_line_trim_is_verified_and_its_jacobian_matches_finite_differences(polar_ll_model):
    model = polar_ll_model
    trim = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    assert trim.extra["lifting_line_residual"] < ll.RESIDUAL_TOLERANCE
    assert np.linalg.norm(model.residual(trim.x, trim.u)) < 1e-8
    x0, u0 = np.asarray(trim.x, float), np.asarray(trim.u, float)
    x = ca.SX.sym("x", 12)
    jac = ca.Function("j", [x], [ca.jacobian(model.F(x, u0, model.p), x)])
    exact = np.array(jac(x0))
    h = 1e-6
    fd = np.column_stack(
        [(model.residual(x0 + h * e, u0) - model.residual(x0 - h * e, u0)) / (2 * h) for e in np.eye(12)]
    )
    np.testing.assert_allclose(exact, fd, rtol=1e-5, atol=1e-7 * np.abs(exact).max())
    lin = gc.linearize(model, trim)
    a = np.asarray(lin.A)
    n = a.shape[0]
    assert n == 12
    fd_a = np.column_stack([(model.xdot(x0 + h * e, u0) - model.xdot(x0 - h * e, u0)) / (2 * h) for e in np.eye(12)])
    np.testing.assert_allclose(a, fd_a, rtol=1e-5, atol=1e-6 * np.abs(a).max())


@pytest.mark.slow
def test_lifting_line_changes_the_polar_trim_and_keeps_the_strip_default(presets, polar_ll_model):
    v = presets["utp-rectangular"]
    assert v.wing.span_model == "strip"
    polar = {s: dataclasses.replace(getattr(v, s), section_model="polar") for s in ("wing", "horizontal_tail")}
    strip = gc.solve_steady_glide(
        gc.build_model(dataclasses.replace(v, **polar)), flight_path_angle=math.radians(-25), speed=0.3
    )
    line = gc.solve_steady_glide(polar_ll_model, flight_path_angle=math.radians(-25), speed=0.3)
    # same vehicle, another span model: a different but nearby glide
    assert 0.01 < abs(math.degrees(line.alpha - strip.alpha)) < 1.5
