"""Tests of glider_casadi.linearize (physics.md §8).

The AD Jacobians are compared with central finite differences of the nonlinear model and with
python-control's own numerical linearisation; structural properties (longitudinal/lateral
decoupling at a symmetric wings-level glide, cyclic states, kinematic entries) are checked
against closed-form expressions.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from glider_casadi.dynamics import STATE_NAMES
from glider_casadi.errors import LinearizationError
from glider_casadi.linearize import LATERAL, LONGITUDINAL, LinearModel, full_jacobians, linearize
from glider_casadi.trim import solve_steady_glide, solve_steady_spiral

DEG = math.radians
PRESETS = ("slocum-like", "utp-rectangular", "utp-tapered")
IDX = {name: i for i, name in enumerate(STATE_NAMES)}


@pytest.fixture(scope="module")
def trim_of(model_of):
    """Trims by (preset, kind): glides at -25 deg, 0.3 m/s; spirals with a 10 deg roll-mass angle."""
    cache = {}

    def get(name, kind):
        key = (name, kind)
        if key not in cache:
            model = model_of(name)
            glide = solve_steady_glide(model, flight_path_angle=DEG(-25.0), speed=0.3)
            if kind == "glide":
                cache[key] = glide
            elif kind == "climb":
                cache[key] = solve_steady_glide(model, flight_path_angle=DEG(30.0), speed=0.25)
            else:
                cache[key] = solve_steady_spiral(
                    model,
                    net_buoyancy=glide.control("net_buoyancy"),
                    movable_mass_x=glide.control("movable_mass_x"),
                    roll_mass_angle=DEG(10.0),
                )
        return cache[key]

    return get


def central_differences(model, x, u, h=1e-6):
    """A, B by central differences of model.xdot with step h (absolute)."""
    n, m = len(x), len(u)
    a, b = np.zeros((n, n)), np.zeros((n, m))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        a[:, i] = (model.xdot(x + e, u) - model.xdot(x - e, u)) / (2 * h)
    for j in range(m):
        e = np.zeros(m)
        e[j] = h
        b[:, j] = (model.xdot(x, u + e) - model.xdot(x, u - e)) / (2 * h)
    return a, b


def rot_zyx(phi, theta, psi):
    """Body -> NED rotation written out (physics.md §1)."""
    c, s = math.cos, math.sin
    return np.array(
        [
            [
                c(psi) * c(theta),
                -s(psi) * c(phi) + c(psi) * s(theta) * s(phi),
                s(psi) * s(phi) + c(psi) * c(phi) * s(theta),
            ],
            [
                s(psi) * c(theta),
                c(psi) * c(phi) + s(phi) * s(theta) * s(psi),
                -c(psi) * s(phi) + s(theta) * s(psi) * c(phi),
            ],
            [-s(theta), c(theta) * s(phi), c(theta) * c(phi)],
        ]
    )


CASES = [(name, "glide") for name in PRESETS] + [
    ("slocum-like", "spiral"),
    ("utp-tapered", "spiral"),
    ("utp-rectangular", "climb"),
]


# ----------------------------------------------------------------------------- AD vs numerical
@pytest.mark.parametrize("name,kind", CASES)
def test_jacobians_equal_central_differences(model_of, trim_of, name, kind):
    model, trim = model_of(name), trim_of(name, kind)
    lin = linearize(model, trim, "full")
    a_fd, b_fd = central_differences(model, trim.x, trim.u)
    np.testing.assert_allclose(lin.A, a_fd, rtol=0, atol=1e-8 * np.abs(lin.A).max())
    np.testing.assert_allclose(lin.B, b_fd, rtol=0, atol=1e-8 * np.abs(lin.B).max())
    assert lin.A.shape == (12, 12) and lin.B.shape == (12, len(model.input_names))
    assert lin.state_names == STATE_NAMES and lin.input_names == model.input_names


@pytest.mark.parametrize("name,kind", CASES)
def test_jacobians_agree_with_python_control_linearize(model_of, trim_of, name, kind):
    model, trim = model_of(name), trim_of(name, kind)
    import control  # (here, not at collection: importing python-control takes about 1 CPU-s)

    m = len(model.input_names)
    sys = control.nlsys(updfcn=lambda t, x, u, params: model.xdot(x, u), states=12, inputs=m, outputs=12)
    ref = control.linearize(sys, trim.x, trim.u)
    lin = linearize(model, trim, "full")
    # python-control uses forward differences (eps = 1e-6): O(eps) truncation error
    np.testing.assert_allclose(lin.A, ref.A, rtol=0, atol=1e-5 * np.abs(lin.A).max())
    np.testing.assert_allclose(lin.B, ref.B, rtol=0, atol=1e-5 * np.abs(lin.B).max())


def test_jacobians_away_from_equilibrium(model_of, trim_of):
    """The Jacobians are exact at any (x, u), not only at trims (where M^-1 dF = d(M^-1 F))."""
    model, trim = model_of("utp-rectangular"), trim_of("utp-rectangular", "glide")
    x = trim.x + np.array([1.0, -2.0, 3.0, 0.05, -0.04, 0.3, 0.02, 0.01, -0.01, 0.01, -0.02, 0.015])
    u = trim.u + np.array([0.01, -0.01, 0.1, 0.05, -0.05])
    a, b = full_jacobians(model, x, u)
    a_fd, b_fd = central_differences(model, x, u)
    np.testing.assert_allclose(a, a_fd, rtol=0, atol=1e-8 * np.abs(a).max())
    np.testing.assert_allclose(b, b_fd, rtol=0, atol=1e-8 * np.abs(b).max())


@pytest.mark.parametrize("name", [*PRESETS, "utp-tapered-polar"])
def test_implicit_form_jacobians_equal_differentiating_through_f(model_of, presets, name):
    """A, B from the implicit form (one factorisation of M_acc) equal the Jacobians of f itself
    (CasADi through f's linear solve) at random states and inputs, away from equilibrium; also
    with section polars (whose graph names nu_dot in vanishing terms)."""
    import dataclasses

    from glider_casadi.dynamics import build_model
    from glider_casadi.linearize import jacobian_expressions

    if name == "utp-tapered-polar":
        v = presets["utp-tapered"]
        polar = {s: dataclasses.replace(getattr(v, s), section_model="polar") for s in ("wing", "horizontal_tail")}
        model = build_model(dataclasses.replace(v, **polar))
    else:
        model = model_of(name)
    x, u, p = ca.SX.sym("x", 12), ca.SX.sym("u", len(model.input_names)), ca.SX.sym("p", len(model.param_names))
    xdot = model.f(x, u, p)
    through_f = ca.Function("through_f", [x, u, p], [ca.jacobian(xdot, x), ca.jacobian(xdot, u), xdot])
    implicit = ca.Function("implicit", [x, u, p], list(jacobian_expressions(model, x, u, p)))
    rng = np.random.default_rng(7)
    lo, hi = model.input_bounds()
    for _ in range(10):
        xs = np.concatenate(
            [
                rng.normal(0, 5, 3),
                rng.uniform(-0.6, 0.6, 3),
                [rng.uniform(0.1, 0.6)],
                rng.normal(0, 0.05, 2),
                rng.normal(0, 0.1, 3),
            ]
        )
        us = rng.uniform(lo, hi)
        for want, got in zip(through_f(xs, us, model.p), implicit(xs, us, model.p), strict=True):
            want, got = np.array(want), np.array(got)
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * max(1.0, np.abs(want).max()))


# ----------------------------------------------------------------------------- structure
@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("kind", ["glide", "climb"])
def test_wings_level_glide_is_block_decoupled(model_of, trim_of, name, kind):
    model, trim = model_of(name), trim_of(name, kind)
    lin = linearize(model, trim, "full")
    lon = [IDX[s] for s in LONGITUDINAL]
    lat = [IDX[s] for s in LATERAL]
    scale = np.abs(lin.A).max()
    np.testing.assert_allclose(lin.A[np.ix_(lon, lat)], 0.0, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(lin.A[np.ix_(lat, lon)], 0.0, rtol=0, atol=1e-12 * scale)
    # lateral actuators do not act on the longitudinal block, and vice versa
    lon_in = [i for i, n in enumerate(model.input_names) if n in ("net_buoyancy", "movable_mass_x", "elevator")]
    lat_in = [i for i, n in enumerate(model.input_names) if n in ("roll_mass_angle", "rudder")]
    bscale = np.abs(lin.B).max()
    np.testing.assert_allclose(lin.B[np.ix_(lon, lat_in)], 0.0, rtol=0, atol=1e-12 * bscale)
    np.testing.assert_allclose(lin.B[np.ix_(lat, lon_in)], 0.0, rtol=0, atol=1e-12 * bscale)
    # the 4-state blocks are the sub-blocks of the full model
    lon_model = linearize(model, trim, "longitudinal")
    lat_model = linearize(model, trim, "lateral")
    np.testing.assert_array_equal(lon_model.A, lin.A[np.ix_(lon, lon)])
    np.testing.assert_array_equal(lat_model.A, lin.A[np.ix_(lat, lat)])
    np.testing.assert_array_equal(lon_model.B, lin.B[np.ix_(lon, lon_in)])
    assert lon_model.state_names == ("u", "w", "q", "theta")
    assert lat_model.state_names == ("v", "p", "r", "phi")


def test_spiral_is_coupled(model_of, trim_of):
    model, trim = model_of("slocum-like"), trim_of("slocum-like", "spiral")
    lin = linearize(model, trim, "full")
    lon = [IDX[s] for s in LONGITUDINAL]
    lat = [IDX[s] for s in LATERAL]
    assert np.abs(lin.A[np.ix_(lon, lat)]).max() > 1e-6 * np.abs(lin.A).max()


@pytest.mark.parametrize("reduce", ["longitudinal", "lateral"])
@pytest.mark.parametrize("name", ["slocum-like", "utp-tapered"])
def test_longitudinal_or_lateral_at_a_spiral_raises(model_of, trim_of, reduce, name):
    with pytest.raises(LinearizationError, match="wings-level glide"):
        linearize(model_of(name), trim_of(name, "spiral"), reduce)


@pytest.mark.parametrize("name", PRESETS)
def test_full_model_at_glide_has_four_cyclic_zero_eigenvalues(model_of, trim_of, name):
    lin = linearize(model_of(name), trim_of(name, "glide"), "full")
    eig = np.linalg.eigvals(lin.A)
    assert np.sum(np.abs(eig) < 1e-9) == 4
    # the four zero eigenvalues belong to N, E, D, psi: nothing depends on N, E, D, and psi
    # only rotates the horizontal velocity (rows N, E)
    for s in ("N", "E", "D"):
        np.testing.assert_array_equal(lin.A[:, IDX[s]], 0.0)
    np.testing.assert_array_equal(np.delete(lin.A[:, IDX["psi"]], [IDX["N"], IDX["E"]]), 0.0)


@pytest.mark.parametrize(
    "name,kind", [(n, "glide") for n in PRESETS] + [("slocum-like", "spiral"), ("utp-tapered", "spiral")]
)
def test_reduced_model_has_no_zero_eigenvalue(model_of, trim_of, name, kind):
    model, trim = model_of(name), trim_of(name, kind)
    red = linearize(model, trim, "reduced")
    assert red.state_names == ("u", "v", "w", "p", "q", "r", "phi", "theta")
    eig = np.linalg.eigvals(red.A)
    assert eig.shape == (8,)
    assert np.sum(np.abs(eig) < 1e-9) == 0
    np.testing.assert_allclose(np.sort_complex(red.eigenvalues()), np.sort_complex(eig), rtol=1e-12)
    full = linearize(model, trim, "full")
    idx = [IDX[s] for s in red.state_names]
    np.testing.assert_array_equal(red.A, full.A[np.ix_(idx, idx)])


@pytest.mark.parametrize("name,kind", CASES)
def test_kinematic_entries(model_of, trim_of, name, kind):
    model, trim = model_of(name), trim_of(name, kind)
    a = linearize(model, trim, "full").A
    phi, theta, psi = trim.x[3], trim.x[4], trim.x[5]
    u, v, w = trim.x[6:9]
    c, s = math.cos, math.sin
    # physics.md §8: dD/dtheta = -u c(theta) - w s(theta) at phi = 0; general form with phi
    expected = -u * c(theta) - v * s(theta) * s(phi) - w * s(theta) * c(phi)
    np.testing.assert_allclose(a[IDX["D"], IDX["theta"]], expected, rtol=1e-12, atol=1e-15)
    if kind != "spiral":
        np.testing.assert_allclose(a[IDX["D"], IDX["theta"]], -u * c(theta) - w * s(theta), rtol=1e-12)
    np.testing.assert_allclose(
        a[IDX["D"], IDX["phi"]], v * c(theta) * c(phi) - w * c(theta) * s(phi), rtol=1e-12, atol=1e-15
    )
    # position rows: d(eta1_dot)/d(nu1) = R_zyx
    np.testing.assert_allclose(a[0:3, 6:9], rot_zyx(phi, theta, psi), rtol=1e-12, atol=1e-15)
    # heading: d(N_dot)/d(psi) = -E_dot, d(E_dot)/d(psi) = N_dot
    xdot = model.xdot(trim.x, trim.u)
    np.testing.assert_allclose(a[IDX["N"], IDX["psi"]], -xdot[1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a[IDX["E"], IDX["psi"]], xdot[0], rtol=1e-12, atol=1e-15)
    # Euler-rate rows: theta_dot = c(phi) q - s(phi) r
    np.testing.assert_allclose(a[IDX["theta"], IDX["q"]], c(phi), rtol=1e-12)
    np.testing.assert_allclose(a[IDX["theta"], IDX["r"]], -s(phi), rtol=1e-12, atol=1e-15)
    # kinematic rows carry no input
    np.testing.assert_array_equal(linearize(model, trim, "full").B[0:6], 0.0)


def test_dynamic_rows_are_mass_matrix_inverse_times_force_jacobian(model_of, trim_of):
    """At a trim F = 0, so d(M_acc^-1 F)/dx = M_acc^-1 dF/dx (physics.md §2.3, §8; M_acc the mass
    matrix plus the downwash lag)."""
    model, trim = model_of("utp-tapered"), trim_of("utp-tapered", "glide")
    x = ca.SX.sym("x", 12)
    dF = ca.Function("dF", [x], [ca.jacobian(model.F(x, trim.u, model.p), x)])
    expected = np.linalg.solve(model.acceleration_matrix(trim.x, trim.u), np.array(dF(trim.x)))
    a = linearize(model, trim, "full").A
    np.testing.assert_allclose(a[6:12], expected, rtol=0, atol=1e-10 * np.abs(expected).max())


# ----------------------------------------------------------------------------- API
def test_to_statespace_is_labelled(model_of, trim_of):
    model, trim = model_of("utp-rectangular"), trim_of("utp-rectangular", "glide")
    lin = linearize(model, trim, "longitudinal", inputs=("elevator",))
    import control  # (here, not at collection: importing python-control takes about 1 CPU-s)

    sys = lin.to_statespace()
    assert isinstance(sys, control.StateSpace)
    assert list(sys.state_labels) == ["u", "w", "q", "theta"]
    assert list(sys.input_labels) == ["elevator"]
    np.testing.assert_array_equal(sys.A, lin.A)
    np.testing.assert_array_equal(sys.B, lin.B)
    np.testing.assert_array_equal(sys.C, np.eye(4))
    np.testing.assert_array_equal(sys.D, np.zeros((4, 1)))
    full = linearize(model, trim, "full").to_statespace()
    assert list(full.state_labels) == list(STATE_NAMES)
    assert list(full.input_labels) == list(model.input_names)
    # python-control's poles are the model's eigenvalues
    np.testing.assert_allclose(np.sort_complex(sys.poles()), np.sort_complex(lin.eigenvalues()), rtol=1e-9)


def test_default_inputs_follow_the_reduction(model_of, trim_of):
    model, trim = model_of("utp-rectangular"), trim_of("utp-rectangular", "glide")
    assert linearize(model, trim, "longitudinal").input_names == ("net_buoyancy", "movable_mass_x", "elevator")
    assert linearize(model, trim, "lateral").input_names == ("roll_mass_angle", "rudder")
    assert linearize(model, trim, "reduced").input_names == model.input_names
    lin = linearize(model, trim, "longitudinal", inputs=("elevator",))
    full = linearize(model, trim, "full")
    np.testing.assert_array_equal(
        lin.B[:, 0], full.B[[IDX[s] for s in LONGITUDINAL], model.input_names.index("elevator")]
    )
    assert isinstance(lin, LinearModel) and lin.trim is trim and lin.reduction == "longitudinal"
    assert lin.state_index("q") == 2
    with pytest.raises(LinearizationError, match="state must be one of"):
        lin.state_index("psi")


def test_bad_requests(model_of, trim_of):
    model, trim = model_of("utp-rectangular"), trim_of("utp-rectangular", "glide")
    with pytest.raises(LinearizationError, match="reduce must be one of"):
        linearize(model, trim, "vertical")
    with pytest.raises(LinearizationError, match="inputs must be among"):
        linearize(model, trim, "full", inputs=("aileron",))
    other = trim_of("slocum-like", "glide")
    with pytest.raises(LinearizationError, match="do not match"):
        linearize(model, other, "full")
