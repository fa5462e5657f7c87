"""Section polars: NeuralFoil tables as smooth CasADi interpolants, and their use in the strip model."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi import hydro
from glider_casadi.errors import VehicleValidationError
from glider_casadi.sections import load_table, naca4_coordinates, section_polar
from glider_casadi.trim import steady_state


def test_interpolants_reproduce_the_table_at_its_nodes():
    table = load_table("NACA0016")
    polar = section_polar("NACA0016")
    alpha = np.radians(table["alpha_deg"])
    for i in np.where(np.abs(alpha) <= math.radians(16.0))[0][::3]:  # below the flat-plate blend
        for j in range(0, len(table["log10_re"]), 3):
            re = 10 ** table["log10_re"][j]
            assert float(polar.cl(alpha[i], re)) == pytest.approx(table["CL"][i][j], abs=1e-9)
            assert float(polar.cd(alpha[i], re)) == pytest.approx(table["CD"][i][j], abs=1e-9)


def test_interpolants_between_nodes_follow_neuralfoil():
    neuralfoil = pytest.importorskip("neuralfoil")
    polar = section_polar("NACA0012")
    alphas, reynolds = np.array([2.5, 5.5]), np.array([1.5e5, 7e5])
    out = neuralfoil.get_aero_from_coordinates(
        naca4_coordinates("NACA0012"), alpha=np.repeat(alphas, 2), Re=np.tile(reynolds, 2), model_size="xlarge"
    )
    for k, (a, re) in enumerate(zip(np.repeat(alphas, 2), np.tile(reynolds, 2), strict=True)):
        assert float(polar.cl(math.radians(a), re)) == pytest.approx(out["CL"][k], rel=0.03)
        assert float(polar.cd(math.radians(a), re)) == pytest.approx(out["CD"][k], rel=0.05)


def test_naca0012_at_re_1e6_matches_published_ranges():
    """Lift slope 0.90-1.05 x 2 pi per rad and C_d0 0.005-0.010 (wind-tunnel and XFOIL spread)."""
    polar = section_polar("NACA0012")
    alphas = np.radians(np.linspace(-2, 2, 9))
    slope = np.polyfit(alphas, [float(polar.cl(a, 1e6)) for a in alphas], 1)[0]
    assert 0.90 * 2 * math.pi <= slope <= 1.05 * 2 * math.pi
    assert 0.005 <= float(polar.cd(0.0, 1e6)) <= 0.010


def test_polar_is_smooth_bounded_and_ad_matches_fd():
    polar = section_polar("NACA0016")
    a, re = ca.SX.sym("a"), ca.SX.sym("re")
    f = ca.Function("f", [a, re], [ca.vertcat(polar.cl(a, re), polar.cd(a, re), polar.cm(a, re))])
    jac = ca.Function("j", [a, re], [ca.jacobian(f(a, re), ca.vertcat(a, re))])
    for alpha, reynolds in ((0.05, 3e4), (0.2, 8e4), (0.6, 2e5), (-0.3, 1.2e4)):
        exact = np.array(jac(alpha, reynolds))
        h_a, h_r = 1e-6, 1e-3 * reynolds
        fd = np.column_stack(
            [
                (np.array(f(alpha + h_a, reynolds)) - np.array(f(alpha - h_a, reynolds))).ravel() / (2 * h_a),
                (np.array(f(alpha, reynolds + h_r)) - np.array(f(alpha, reynolds - h_r))).ravel() / (2 * h_r),
            ]
        )
        np.testing.assert_allclose(exact, fd, rtol=1e-4, atol=1e-7)
    # every angle, reversed flow included, gives bounded coefficients (flat plate beyond the table)
    values = np.array([np.array(f(x, 5e4)).ravel() for x in np.linspace(-math.pi, math.pi, 181)])
    assert np.all(np.isfinite(values)) and np.abs(values).max() < 3
    assert float(polar.cl(math.radians(45), 5e4)) == pytest.approx(1.0, abs=0.02)  # sin(2a) at 45 deg


def _wing_only(vehicle, section_model):
    wing = dataclasses.replace(vehicle.wing, section_model=section_model)
    return dataclasses.replace(vehicle, wing=wing, horizontal_tail=None, vertical_tail=None)


def _lift_drag(vehicle, alpha, speed):
    tau = np.array(
        hydro.hydrodynamics_for(vehicle).forces(ca.DM(np.array(steady_state(speed, alpha, 0, 0, 0, 0))[6:12]))
    ).ravel()
    lift = tau[0] * math.sin(alpha) - tau[2] * math.cos(alpha)
    drag = -(tau[0] * math.cos(alpha) + tau[2] * math.sin(alpha))
    return lift, drag


@pytest.mark.parametrize("alpha_deg", [2.0, 6.0])
def test_polar_wing_lift_by_hand(presets, alpha_deg):
    """Lift difference polar - thin-airfoil = q sum (C_l(k alpha, Re_c) - a_p sin a cos a) c ds over
    the strips (hull, carry-over and induced drag are the same and do not lift)."""
    base = presets["utp-tapered"]
    alpha, speed = math.radians(alpha_deg), 0.3
    polar_vehicle, thin_vehicle = _wing_only(base, "polar"), _wing_only(base, "thin-airfoil")
    c = hydro.surface_coefficients(polar_vehicle, polar_vehicle.wing, False)
    polar = section_polar(base.wing.section)
    expected = 0.0
    for _, chord, weight, _ in gc.geometry.surface_strips(polar_vehicle.wing, False):
        re = speed * float(chord) / base.kinematic_viscosity
        cl_polar = float(polar.cl(float(c.effective_angle_factor) * alpha, re))
        cl_thin = float(c.panel_lift_slope) * math.sin(alpha) * math.cos(alpha)
        expected += 0.5 * base.water_density * speed**2 * (cl_polar - cl_thin) * float(chord) * float(weight)
    lift_polar, _ = _lift_drag(polar_vehicle, alpha, speed)
    lift_thin, _ = _lift_drag(thin_vehicle, alpha, speed)
    assert lift_polar - lift_thin == pytest.approx(expected, rel=1e-9)


@pytest.mark.slow  # NeuralFoil polar models
def test_polar_wing_glide_trims_and_costs_more_buoyancy(presets):
    base = presets["utp-tapered"]
    results = {}
    for section_model in ("thin-airfoil", "polar"):
        vehicle = dataclasses.replace(base, wing=dataclasses.replace(base.wing, section_model=section_model))
        trim = gc.solve_steady_glide(gc.build_model(vehicle), flight_path_angle=math.radians(-25), speed=0.3)
        assert trim.residual_norm <= gc.trim.RESIDUAL_TOL
        results[section_model] = trim
    # NACA 0016 at Re 3e4: lower lift slope near zero and higher profile drag (about 0.04) than thin airfoil
    assert results["polar"].alpha > 1.5 * results["thin-airfoil"].alpha
    assert results["polar"].control("net_buoyancy") > 1.1 * results["thin-airfoil"].control("net_buoyancy")


def test_bad_section_model_is_refused(presets):
    base = presets["utp-tapered"]
    with pytest.raises(VehicleValidationError, match="section_model"):
        dataclasses.replace(base, wing=dataclasses.replace(base.wing, section_model="xfoil"))
