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
from glider_casadi.sections import load_table, neuralfoil_coefficients, section_polar
from glider_casadi.trim import steady_state


def test_interpolants_reproduce_the_table_at_its_nodes():
    table = load_table("NACA0016")
    polar = section_polar("NACA0016")
    alpha = np.radians(table["alpha_deg"])
    inside = [k for k, n in enumerate(table["n_crit"]) if 1.5 <= n <= 11.5]  # beyond: the C1 run-out
    for i in np.where(np.abs(alpha) <= math.radians(16.0))[0][::5]:  # below the flat-plate blend
        for j in range(4, len(table["log10_re"]) - 4, 5):
            for k in inside[::3]:
                re, n_crit = 10 ** table["log10_re"][j], table["n_crit"][k]
                assert float(polar.cl(alpha[i], re, n_crit)) == pytest.approx(table["CL"][i][j][k], abs=1e-9)
                assert float(polar.cd(alpha[i], re, n_crit)) == pytest.approx(table["CD"][i][j][k], abs=1e-9)


@pytest.mark.parametrize("section", ["NACA0012", "NACA0016"])
def test_interpolants_between_nodes_follow_neuralfoil(section):
    """Off-node error against NeuralFoil itself (same network, xlarge) at random points of
    alpha -12...12 deg, Re 5e3...2e5, for the band's n_crit 2, 5, 9 and n_crit 4 and 7:
    <= 0.02 in C_l and <= 3 % in C_d (issue 24; measured: 0.006 in C_l and 0.4 % in C_d at worst)."""
    pytest.importorskip("neuralfoil")
    polar = section_polar(section)
    rng = np.random.default_rng(24)
    n = 400
    x = ca.MX.sym("x", 3)
    batch = ca.Function("polar", [x], [ca.vertcat(*polar.coefficients(x[0], x[1], x[2]))]).map(n)
    for n_crit in (2.0, 5.0, 9.0, 4.0, 7.0):
        alpha = rng.uniform(-12.0, 12.0, n)
        reynolds = 10 ** rng.uniform(math.log10(5e3), math.log10(2e5), n)
        truth = neuralfoil_coefficients(section, alpha, reynolds, n_crit)
        ours = np.array(batch(np.vstack([np.radians(alpha), reynolds, np.full(n, n_crit)])))
        assert np.abs(ours[0] - truth["CL"]).max() <= 0.02, n_crit
        assert np.abs(ours[1] / truth["CD"] - 1).max() <= 0.03, n_crit


def test_no_kink_along_reynolds_number():
    """C_l and C_d are C1 in Re across the old table clamp at 1e4 and through the new floor's
    run-out (10^2.25 ... 10^2.75): the AD derivative along log10 Re is continuous (left and right
    one-sided finite differences agree with it) and matches central differences everywhere."""
    polar = section_polar("NACA0016")
    log_re = ca.SX.sym("log_re")
    alpha = math.radians(4.0)
    values = ca.vertcat(*polar.coefficients(alpha, 10**log_re, 9.0)[:2])
    f = ca.Function("f", [log_re], [values, ca.jacobian(values, log_re)])
    for x0 in (4.0, 2.25, 2.5, 2.75, 6.25, 6.5):
        h = 1e-5
        left = (np.array(f(x0)[0]) - np.array(f(x0 - h)[0])).ravel() / h
        right = (np.array(f(x0 + h)[0]) - np.array(f(x0)[0])).ravel() / h
        exact = np.array(f(x0)[1]).ravel()
        np.testing.assert_allclose(left, right, rtol=1e-3, atol=1e-5 * (1 + np.abs(exact).max()))
        np.testing.assert_allclose(exact, 0.5 * (left + right), rtol=1e-3, atol=1e-5)
    # below the floor: constant (saturated), not extrapolated
    below = np.array(f(1.5)[0]).ravel()
    np.testing.assert_allclose(np.array(f(1.0)[0]).ravel(), below, rtol=0, atol=0)
    assert float(np.abs(np.array(f(1.0)[1])).max()) == 0.0


def test_n_crit_changes_the_low_reynolds_lift():
    """NeuralFoil's NACA 0016 at Re 3e4, alpha 2 deg (issue 24): C_l 0.025 at n_crit 9, 0.439 at 5,
    0.240 at 2 (the laminar-bubble lift loss only in quiet water)."""
    polar = section_polar("NACA0016")
    a = math.radians(2.0)
    for n_crit, expected in ((9.0, 0.025), (5.0, 0.439), (2.0, 0.240)):
        assert float(polar.cl(a, 3e4, n_crit)) == pytest.approx(expected, abs=0.01)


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


@pytest.mark.slow  # a polar model build and three trims (about 6 s)
def test_n_crit_is_a_parameter_of_p(presets):
    """wing.n_crit is an entry of p: a trim of one polar model with n_crit 5 set through p equals
    the trim of the vehicle built with n_crit 5 (same graph, no rebuild), and differs from n_crit 9."""
    base = presets["utp-tapered"]
    polar_wing = dataclasses.replace(base.wing, section_model="polar")
    vehicle = dataclasses.replace(base, wing=polar_wing)
    model = gc.build_model(vehicle)
    assert "wing.n_crit" in model.param_names
    p = np.array(model.p, float)
    p[model.param_index("wing.n_crit")] = 5.0
    gamma = math.radians(-25)
    through_p = gc.solve_steady_glide(model, flight_path_angle=gamma, speed=0.3, p=p)
    rebuilt = gc.solve_steady_glide(
        dataclasses.replace(vehicle, wing=dataclasses.replace(polar_wing, n_crit=5.0)),
        flight_path_angle=gamma,
        speed=0.3,
    )
    default = gc.solve_steady_glide(model, flight_path_angle=gamma, speed=0.3)
    assert through_p.alpha == pytest.approx(rebuilt.alpha, rel=1e-9, abs=1e-12)
    assert abs(through_p.alpha - default.alpha) > 1e-3


def test_bad_n_crit_is_refused(presets):
    base = presets["utp-tapered"]
    with pytest.raises(VehicleValidationError, match=r"wing.n_crit.*\[1, 12\]"):
        dataclasses.replace(base, wing=dataclasses.replace(base.wing, n_crit=20.0))
