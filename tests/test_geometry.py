"""Planform and hull quantities against closed forms, quadrature and physics.md §2.2, §4(c)."""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np
import pytest

from glider_casadi import geometry, hydro
from glider_casadi.errors import VehicleValidationError
from glider_casadi.vehicle import Hull, LiftingSurface

RHO = 1025.0
SEED_HULL = Hull(length=1.04, diameter=0.28)  # a = 0.52, b = 0.14 (physics.md §2.2)


def _num(value) -> float:
    return float(np.array(ca.DM(value)).item())


@functools.cache
def _gauss(n):
    return np.polynomial.legendre.leggauss(n)


def _quad(fun, lo, hi, n=60):
    """Gauss-Legendre quadrature with many more nodes than the package uses."""
    x, w = _gauss(n)
    y = lo + (hi - lo) * (x + 1) / 2
    return (hi - lo) / 2 * np.sum(w * fun(y))


def _chord(y, span, root_chord, taper):
    """Chord of a straight-tapered planform at spanwise station |y| (full span ``span``)."""
    return root_chord * (1 - (1 - taper) * np.abs(y) / (span / 2))


# ----------------------------------------------------------------------------- hull (§2.2)
def test_lamb_k_factors_of_seed_hull():
    k1, k2, kp = (_num(k) for k in geometry.lamb_k_factors(SEED_HULL))
    assert k1 == pytest.approx(0.09059, rel=1e-4)
    assert k2 == pytest.approx(0.84661, rel=1e-4)
    assert kp == pytest.approx(0.57369, rel=1e-4)
    assert _num(geometry.hull_eccentricity(SEED_HULL)) == pytest.approx(0.96308, rel=1e-5)


def _ellipsoid_constants(a, b, n=400):
    """alpha0, beta0 of a prolate spheroid from Lamb's ellipsoid integrals (Lamb §114),
    alpha0 = a b^2 int_0^inf dl / ((a^2 + l)^(3/2) (b^2 + l)), beta0 likewise with
    (a^2 + l)^(1/2) (b^2 + l)^2 -- independent of the closed logarithmic forms."""
    u, w = _gauss(n)
    u, w = (u + 1) / 2, w / 2
    lam = a**2 * u / (1 - u)
    dlam = a**2 / (1 - u) ** 2
    alpha0 = a * b**2 * np.sum(w * dlam / ((a**2 + lam) ** 1.5 * (b**2 + lam)))
    beta0 = a * b**2 * np.sum(w * dlam / ((a**2 + lam) ** 0.5 * (b**2 + lam) ** 2))
    return alpha0, beta0


@pytest.mark.parametrize("a, b", [(0.52, 0.14), (1.0, 0.5), (4.0, 1.0), (1.0, 0.9), (0.75, 0.125)])
def test_lamb_k_factors_against_ellipsoid_integrals(a, b):
    alpha0, beta0 = _ellipsoid_constants(a, b)
    assert alpha0 + 2 * beta0 == pytest.approx(2.0, rel=1e-8)  # identity of the integrals
    e2 = 1 - (b / a) ** 2
    expected = [
        alpha0 / (2 - alpha0),
        beta0 / (2 - beta0),
        e2**2 * (beta0 - alpha0) / ((2 - e2) * (2 * e2 - (2 - e2) * (beta0 - alpha0))),
    ]
    got = [_num(k) for k in geometry.lamb_k_factors(Hull(length=2 * a, diameter=2 * b))]
    np.testing.assert_allclose(got, expected, rtol=1e-7, atol=0)


def test_lamb_k_factors_slender_limit():
    """A needle has no axial added mass and the full 2-D cross-flow added mass (k2, k' -> 1)."""
    k1, k2, kp = (_num(k) for k in geometry.lamb_k_factors(Hull(length=1.0, diameter=1e-3)))
    assert k1 == pytest.approx(0.0, abs=1e-4)
    assert k2 == pytest.approx(1.0, abs=1e-4)
    assert kp == pytest.approx(1.0, abs=1e-3)


def test_lamb_k_factors_approach_the_sphere_limit():
    """A sphere has k1 = k2 = 1/2 and k' = 0; the stoutest admissible hull (d = 0.95 l) is close to
    that, and the factors move monotonically towards it; stouter hulls are rejected."""
    previous = None
    for ratio in (0.5, 0.7, 0.85, 0.95):
        k1, k2, kp = (_num(k) for k in geometry.lamb_k_factors(Hull(length=1.0, diameter=ratio)))
        if previous is not None:
            assert k1 > previous[0] and k2 < previous[1] and kp < previous[2]
        previous = (k1, k2, kp)
    np.testing.assert_allclose(previous, [0.5, 0.5, 0.0], rtol=0, atol=0.05)
    with pytest.raises(VehicleValidationError, match="hull.diameter"):
        Hull(length=1.0, diameter=0.99)


def test_lamb_k_factors_very_slender_hull_is_finite():
    k1, k2, kp = (_num(k) for k in geometry.lamb_k_factors(Hull(length=1.0, diameter=1e-9)))
    np.testing.assert_allclose([k1, k2, kp], [0.0, 1.0, 1.0], rtol=0, atol=1e-6)


def test_hull_volume_and_displaced_mass():
    a, b = 0.52, 0.14
    volume = _num(geometry.hull_volume(SEED_HULL))
    # independent: integral of pi r(x)^2 dx of the spheroid
    by_quadrature = _quad(lambda x: np.pi * b**2 * (1 - (x / a) ** 2), -a, a)
    assert volume == pytest.approx(by_quadrature, rel=1e-12)
    assert RHO * volume == pytest.approx(43.76, rel=2e-4)  # physics.md §2.2 m_f


def test_hull_added_mass_values(presets):
    """physics.md §2.2: X_udot = -3.964 kg, Y_vdot = Z_wdot = -37.05 kg, M_qdot = N_rdot = -1.456 kg m^2."""
    vehicle = presets["utp-rectangular"]
    assert (vehicle.hull.length, vehicle.hull.diameter, vehicle.water_density) == (1.04, 0.28, RHO)
    ma = np.array(hydro.hull_added_mass(vehicle))
    np.testing.assert_allclose(np.diag(ma), [3.964, 37.05, 37.05, 0.0, 1.456, 1.456], rtol=5e-4, atol=1e-12)
    np.testing.assert_allclose(ma - np.diag(np.diag(ma)), 0.0, rtol=0, atol=1e-12)
    assert ma[2, 2] - ma[0, 0] == pytest.approx(33.08, rel=5e-4)  # Munk coefficient m_f3 - m_f1


def test_hull_added_mass_transport_to_an_offset_centre(presets):
    """Hull centre at x_c: M_A(CO) = H^T M_A H gives M[2,4] = -m3 x_c, M[1,5] = m2 x_c,
    M[4,4] = M_qdot + m3 x_c^2 (strip-theory signs of physics.md §2.2)."""
    import dataclasses

    base = presets["utp-rectangular"]
    x_c = 0.1
    vehicle = dataclasses.replace(base, hull=dataclasses.replace(base.hull, x_center=x_c))
    m0 = np.array(hydro.hull_added_mass(base))
    ma = np.array(hydro.hull_added_mass(vehicle))
    m2, m3, iq, ir = m0[1, 1], m0[2, 2], m0[4, 4], m0[5, 5]
    expected = np.diag(np.diag(m0)).astype(float)
    expected[2, 4] = expected[4, 2] = -m3 * x_c
    expected[1, 5] = expected[5, 1] = m2 * x_c
    expected[4, 4] = iq + m3 * x_c**2
    expected[5, 5] = ir + m2 * x_c**2
    np.testing.assert_allclose(ma, expected, rtol=1e-12, atol=1e-12)


def test_hull_wetted_area():
    a, b = 0.52, 0.14
    area = _num(geometry.hull_wetted_area(SEED_HULL))
    assert area == pytest.approx(0.740, rel=1e-3)  # physics.md §4(c)
    # independent: surface of revolution with x = a cos t, r = b sin t
    by_quadrature = _quad(
        lambda t: 2 * np.pi * b * np.sin(t) * np.sqrt((a * np.sin(t)) ** 2 + (b * np.cos(t)) ** 2), 0, np.pi
    )
    assert area == pytest.approx(by_quadrature, rel=1e-10)


def test_hull_frontal_and_planform_area():
    assert _num(geometry.hull_frontal_area(SEED_HULL)) == pytest.approx(0.0616, rel=1e-3)  # §4(c)
    assert _num(geometry.hull_planform_area(SEED_HULL)) == pytest.approx(np.pi * 0.52 * 0.14, rel=1e-14)


def test_hull_strips_integrate_the_side_area():
    strips = geometry.hull_strips(SEED_HULL)
    side = sum(d * w for _, d, w in strips)
    assert side == pytest.approx(np.pi * 0.52 * 0.14, rel=2e-3)
    assert sum(w for _, _, w in strips) == pytest.approx(1.04, rel=1e-12)
    xs = [x for x, _, _ in strips]
    assert min(xs) > -0.52 and max(xs) < 0.52


# ----------------------------------------------------------------------------- planforms (§4(c))
@pytest.mark.parametrize(
    "span, root_chord, taper",
    [
        (0.98, 0.12, 1.0),
        (0.98, 0.12, 0.5),
        (0.3, 0.07, 0.7),
        (1.7, 0.3, 0.1),
    ],
)
def test_planform_quantities_against_trapezoid_integrals(span, root_chord, taper):
    half = span / 2
    area = _quad(lambda y: _chord(y, span, root_chord, taper), 0, half) * 2
    mac = 2 / area * _quad(lambda y: _chord(y, span, root_chord, taper) ** 2, 0, half)
    y_mac = 2 / area * _quad(lambda y: _chord(y, span, root_chord, taper) * y, 0, half)
    assert _num(geometry.planform_area(span, root_chord, taper)) == pytest.approx(area, rel=1e-13)
    assert _num(geometry.mean_aerodynamic_chord(root_chord, taper)) == pytest.approx(mac, rel=1e-13)
    assert _num(geometry.mac_spanwise_position(span, taper)) == pytest.approx(y_mac, rel=1e-13)
    assert _num(geometry.aspect_ratio(span, area)) == pytest.approx(span**2 / area, rel=1e-14)


def test_planform_quantities_hand_values():
    """Tapered seed wing b = 0.98 m, c_r = 0.12 m, taper 0.5 (utp-tapered sources: S = 0.0882, A = 10.9)."""
    assert _num(geometry.planform_area(0.98, 0.12, 0.5)) == pytest.approx(0.0882, rel=1e-12)
    assert _num(geometry.mean_aerodynamic_chord(0.12, 0.5)) == pytest.approx(0.28 / 3, rel=1e-12)
    assert _num(geometry.mac_spanwise_position(0.98, 0.5)) == pytest.approx(0.98 / 6 * 2 / 1.5, rel=1e-12)
    assert _num(geometry.aspect_ratio(0.98, 0.0882)) == pytest.approx(10.8889, rel=1e-5)


def test_rectangular_planform_is_the_taper_one_limit():
    span, chord = 0.98, 0.12
    assert _num(geometry.planform_area(span, chord, 1.0)) == pytest.approx(span * chord, rel=1e-15)
    assert _num(geometry.mean_aerodynamic_chord(chord, 1.0)) == pytest.approx(chord, rel=1e-15)
    assert _num(geometry.mac_spanwise_position(span, 1.0)) == pytest.approx(span / 4, rel=1e-15)
    # continuity: taper -> 1 from below approaches the rectangular values
    for fun, args in (
        (geometry.planform_area, (span, chord)),
        (geometry.mean_aerodynamic_chord, (chord,)),
        (geometry.mac_spanwise_position, (span,)),
        (geometry.chord_y2_integral, (span, chord)),
        (geometry.chord2_y2_integral, (span, chord)),
        (geometry.chord_squared_integral, (span, chord)),
    ):
        at_one = _num(fun(*args, 1.0))
        near = _num(fun(*args, 1.0 - 1e-9))
        assert near == pytest.approx(at_one, rel=1e-8), fun.__name__


@pytest.mark.parametrize("taper", [1.0, 0.7, 0.5, 0.25])
def test_strip_integrals_against_quadrature(taper):
    span, root_chord = 0.98, 0.12

    def chord(y):
        return _chord(y, span, root_chord, taper)

    half = span / 2
    cy2 = 2 * _quad(lambda y: chord(y) * y**2, 0, half)
    c2y2 = 2 * _quad(lambda y: chord(y) ** 2 * y**2, 0, half)
    c2 = 2 * _quad(lambda y: chord(y) ** 2, 0, half)
    assert _num(geometry.chord_y2_integral(span, root_chord, taper)) == pytest.approx(cy2, rel=1e-12)
    assert _num(geometry.chord2_y2_integral(span, root_chord, taper)) == pytest.approx(c2y2, rel=1e-12)
    assert _num(geometry.chord_squared_integral(span, root_chord, taper)) == pytest.approx(c2, rel=1e-12)


def _surface(**kw):
    base = dict(span=0.98, root_chord=0.12, taper=0.5, exposed_root_offset=0.14, x=-0.03)
    base.update(kw)
    return LiftingSurface(**base)


@pytest.mark.parametrize("taper, offset", [(1.0, 0.14), (0.5, 0.14), (0.3, 0.0), (0.8, 0.3)])
def test_surface_strips_integrate_exposed_polynomials_exactly(taper, offset):
    surf = _surface(taper=taper, exposed_root_offset=offset)
    half = surf.span / 2

    def chord(y):
        return _chord(y, surf.span, surf.root_chord, taper)

    strips = geometry.surface_strips(surf, vertical=False)
    assert sorted({side for *_, side in strips}) == [-1.0, 1.0]
    assert all(offset <= s <= half for s, *_ in strips)
    exposed = 2 * _quad(chord, offset, half)
    closed_form = 2 * surf.root_chord * ((half - offset) - (1 - taper) * (half**2 - offset**2) / (2 * half))
    assert exposed == pytest.approx(closed_form, rel=1e-13)
    assert _num(geometry.exposed_area(surf, vertical=False)) == pytest.approx(closed_form, rel=1e-13)
    # degree-3 and degree-4 integrands are still exact with 4 Gauss nodes per half span
    assert sum(c * w * s**2 for s, c, w, _ in strips) == pytest.approx(
        2 * _quad(lambda y: chord(y) * y**2, offset, half), rel=1e-12
    )
    assert sum(c**2 * w * s**2 for s, c, w, _ in strips) == pytest.approx(
        2 * _quad(lambda y: chord(y) ** 2 * y**2, offset, half), rel=1e-12
    )
    # every strip has the chord of the full trapezoid at its station
    for s, c, _, _ in strips:
        assert c == pytest.approx(chord(s), rel=1e-14)


def test_vertical_fin_strips_and_reference_area():
    fin = LiftingSurface(span=0.12, root_chord=0.08, taper=0.6, x=-0.45, z=-0.06)
    strips = geometry.surface_strips(fin, vertical=True)
    assert {side for *_, side in strips} == {1.0}
    area = 0.12 * 0.08 * (1 + 0.6) / 2
    assert _num(geometry.exposed_area(fin, vertical=True)) == pytest.approx(area, rel=1e-13)
    assert _num(geometry.reference_area(fin, vertical=True)) == pytest.approx(area, rel=1e-13)
    # the fin sees its image in the hull: A = (2 h)^2 / (2 S)
    assert _num(geometry.effective_aspect_ratio(fin, vertical=True)) == pytest.approx(
        (2 * 0.12) ** 2 / (2 * area), rel=1e-13
    )


def test_reference_area_of_a_wing_is_the_gross_trapezoid():
    wing = _surface()
    assert _num(geometry.reference_area(wing, vertical=False)) == pytest.approx(0.0882, rel=1e-13)
    assert _num(geometry.effective_aspect_ratio(wing, vertical=False)) == pytest.approx(0.98**2 / 0.0882, rel=1e-13)


def test_quarter_chord_sweeps_back():
    wing = _surface(sweep=math.radians(20))
    assert _num(geometry.quarter_chord_x(wing, 0.0)) == pytest.approx(-0.03, rel=1e-15)
    assert _num(geometry.quarter_chord_x(wing, 0.4)) == pytest.approx(
        -0.03 - 0.4 * math.tan(math.radians(20)), rel=1e-14
    )


def test_preset_wing_areas(presets):
    """Exposed area of the seed wings: rectangular 0.12 x 0.70 m; tapered from the trapezoid."""
    rect = presets["utp-rectangular"].wing
    taper = presets["utp-tapered"].wing
    assert _num(geometry.exposed_area(rect, False)) == pytest.approx(0.12 * 0.70, rel=1e-13)
    expected = 2 * 0.12 * ((0.49 - 0.14) - 0.5 * (0.49**2 - 0.14**2) / (2 * 0.49))
    assert _num(geometry.exposed_area(taper, False)) == pytest.approx(expected, rel=1e-13)


# ----------------------------------------------------------------------------- symbolic boundary
_PLANFORM_FUNCS = [
    (geometry.planform_area, (0.98, 0.12, 0.5)),
    (geometry.mean_aerodynamic_chord, (0.12, 0.5)),
    (geometry.mac_spanwise_position, (0.98, 0.5)),
    (geometry.aspect_ratio, (0.98, 0.0882)),
    (geometry.chord_squared_integral, (0.98, 0.12, 0.5)),
    (geometry.chord_y2_integral, (0.98, 0.12, 0.5)),
    (geometry.chord2_y2_integral, (0.98, 0.12, 0.5)),
]


@pytest.mark.parametrize("fun, args", _PLANFORM_FUNCS, ids=lambda v: getattr(v, "__name__", ""))
def test_planform_functions_float_and_sx_agree(fun, args):
    sym = ca.SX.sym("a", len(args))
    graph = ca.Function("g", [sym], [fun(*[sym[i] for i in range(len(args))])])
    value = fun(*args)
    assert isinstance(value, float)
    assert _num(graph(ca.DM(args))) == pytest.approx(value, rel=1e-15)


def test_hull_functions_float_and_sx_agree():
    sym = ca.SX.sym("h", 2)
    hull = Hull(length=sym[0], diameter=sym[1])  # symbolic leaves skip validation
    outs = [
        geometry.hull_volume(hull),
        geometry.hull_wetted_area(hull),
        geometry.hull_frontal_area(hull),
        geometry.hull_planform_area(hull),
        *geometry.lamb_k_factors(hull),
    ]
    graph = ca.Function("h", [sym], outs)
    got = [_num(v) for v in graph(ca.DM([1.04, 0.28]))]
    expected = [
        _num(v)
        for v in (
            geometry.hull_volume(SEED_HULL),
            geometry.hull_wetted_area(SEED_HULL),
            geometry.hull_frontal_area(SEED_HULL),
            geometry.hull_planform_area(SEED_HULL),
            *geometry.lamb_k_factors(SEED_HULL),
        )
    ]
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=0)


def test_surface_strips_float_and_sx_agree():
    sym = ca.SX.sym("s", 4)
    surf = LiftingSurface(span=sym[0], root_chord=sym[1], taper=sym[2], exposed_root_offset=sym[3])
    graph = ca.Function(
        "s",
        [sym],
        [
            geometry.exposed_area(surf, False),
            geometry.reference_area(surf, False),
            geometry.effective_aspect_ratio(surf, False),
        ],
    )
    numeric = _surface()
    got = [_num(v) for v in graph(ca.DM([0.98, 0.12, 0.5, 0.14]))]
    expected = [
        _num(geometry.exposed_area(numeric, False)),
        _num(geometry.reference_area(numeric, False)),
        _num(geometry.effective_aspect_ratio(numeric, False)),
    ]
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=0)
