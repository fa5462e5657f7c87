"""Tests of glider_casadi.stability: modes, straight-line margins, Routh-Hurwitz, LQR (§8, §9).

References: the scalar LQR closed form, the continuous algebraic Riccati equation, polynomial
roots from NumPy, the Routh criteria for cubics and quartics written out, and stability
derivatives recomputed here from CasADi Jacobians of the force residual.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from glider_casadi.dynamics import build_model
from glider_casadi.errors import LinearizationError
from glider_casadi.linearize import LinearModel, linearize
from glider_casadi.parameters import with_changes
from glider_casadi.stability import (
    bryson_weights,
    design_lqr,
    modes,
    paper_weights,
    routh_hurwitz,
    stability_margins,
)
from glider_casadi.trim import solve_steady_glide, solve_steady_spiral
from glider_casadi.vehicles import load_vehicle

DEG = math.radians
PRESETS = ("slocum-like", "utp-rectangular", "utp-tapered")
PAPER_GAINS = {"utp-rectangular": [0.1166, -0.0042, 0.0080, 0.0276], "utp-tapered": [0.1496, -0.0034, 0.0075, 0.0275]}
MODE_NAMES = {
    "cyclic (position/heading)",
    "phugoid-like",
    "surge",
    "heave-pitch",
    "heave-pitch oscillation",
    "roll",
    "roll oscillation",
    "spiral",
    "sway-yaw",
    "sway-yaw oscillation",
    "coupled",
}


@pytest.fixture(scope="module")
def unstable_slocum():
    """slocum-like with a weathercock-unstable yaw coefficient (K_MY < 0)."""
    return build_model(with_changes(load_vehicle("slocum-like"), **{"coefficients.K_MY": -60.0}))


@pytest.fixture(scope="module")
def model_of(models, unstable_slocum):
    """Preset models by name, plus 'slocum-unstable'."""
    return lambda name: unstable_slocum if name == "slocum-unstable" else models[name]


@pytest.fixture(scope="module")
def glide_of(model_of):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = solve_steady_glide(model_of(name), flight_path_angle=DEG(-25.0), speed=0.3)
        return cache[name]

    return get


def riccati_residual(a, b, q, r, p):
    """Relative residual of A'P + PA - P B R^-1 B' P + Q = 0."""
    res = a.T @ p + p @ a - p @ b @ np.linalg.solve(r, b.T @ p) + q
    return np.linalg.norm(res) / max(np.linalg.norm(q), np.linalg.norm(p), 1.0)


def check_lqr(design, q, r):
    a, b = design.linear_model.A, design.linear_model.B
    p = design.P
    assert design.K.shape == (b.shape[1], a.shape[0])
    np.testing.assert_allclose(p, p.T, rtol=0, atol=1e-10 * np.abs(p).max())
    assert np.linalg.eigvalsh(0.5 * (p + p.T)).min() > 0
    assert riccati_residual(a, b, q, r, p) < 1e-9
    np.testing.assert_allclose(design.K, np.linalg.solve(r, b.T @ p), rtol=1e-9, atol=1e-12 * np.abs(design.K).max())
    closed = np.linalg.eigvals(a - b @ design.K)
    assert np.all(closed.real < 0)
    np.testing.assert_allclose(np.sort_complex(design.closed_loop_eigenvalues), np.sort_complex(closed), rtol=1e-9)
    assert design.riccati_residual < 1e-9


# ----------------------------------------------------------------------------- LQR
@pytest.mark.parametrize("name", ["utp-rectangular", "utp-tapered"])
@pytest.mark.parametrize("weights", ["bryson", "paper"])
@pytest.mark.parametrize("reduce", ["longitudinal", "lateral"])
def test_lqr_solves_the_riccati_equation(model_of, glide_of, name, weights, reduce):
    lin = linearize(model_of(name), glide_of(name), reduce)
    q, r = bryson_weights(lin) if weights == "bryson" else paper_weights(lin)
    check_lqr(design_lqr(lin, q, r), q, r)


def test_lqr_on_the_reduced_slocum_model(model_of, glide_of):
    lin = linearize(model_of("slocum-like"), glide_of("slocum-like"), "reduced")
    q, r = bryson_weights(lin)
    check_lqr(design_lqr(lin, q, r), q, r)


@pytest.mark.parametrize(
    "a,b,q,r",
    [
        (-0.5, 1.0, 1.0, 1.0),
        (0.3, 2.0, 0.5, 4.0),
        (2.0, -0.7, 10.0, 0.1),
        (0.0, 1.0, 1.0, 1.0),
        (-3.0, 0.01, 100.0, 1e-3),
    ],
)
def test_scalar_lqr_matches_the_analytic_solution(glide_of, a, b, q, r):
    lin = LinearModel(np.array([[a]]), np.array([[b]]), ("w",), ("elevator",), "longitudinal", glide_of("slocum-like"))
    design = design_lqr(lin, [[q]], [[r]])
    p = r * (a + math.sqrt(a**2 + b**2 * q / r)) / b**2
    np.testing.assert_allclose(design.P, [[p]], rtol=1e-9)
    np.testing.assert_allclose(design.K, [[b * p / r]], rtol=1e-9)
    np.testing.assert_allclose(design.closed_loop_eigenvalues, [-math.sqrt(a**2 + b**2 * q / r)], rtol=1e-9)


@pytest.mark.parametrize("name", ["utp-rectangular", "utp-tapered"])
def test_paper_lqr_setup(model_of, glide_of, name):
    """Q = I, R = 1, elevator input, longitudinal model at the -25 deg, 0.3 m/s glide."""
    lin = linearize(model_of(name), glide_of(name), "longitudinal", inputs=("elevator",))
    assert lin.state_names == ("u", "w", "q", "theta") and lin.input_names == ("elevator",)
    q, r = paper_weights(lin)
    np.testing.assert_array_equal(q, np.eye(4))
    np.testing.assert_array_equal(r, np.eye(1))
    design = design_lqr(lin, q, r)
    assert design.K.shape == (1, 4)
    check_lqr(design, q, r)
    print(
        f"\n{name}: K = {np.round(design.K.ravel(), 4).tolist()} (paper: {PAPER_GAINS[name]}); "
        f"closed-loop eigenvalues {np.round(design.closed_loop_eigenvalues, 4).tolist()}"
    )


def test_lqr_rejects_bad_weights_and_unstabilisable_pairs(model_of, glide_of):
    lin = linearize(model_of("utp-rectangular"), glide_of("utp-rectangular"), "longitudinal", inputs=("elevator",))
    with pytest.raises(LinearizationError, match="Q must be 4x4 and R 1x1"):
        design_lqr(lin, np.eye(3), np.eye(1))
    with pytest.raises(LinearizationError, match="Q must be symmetric positive semi-definite"):
        design_lqr(lin, -np.eye(4), np.eye(1))
    with pytest.raises(LinearizationError, match="R must be symmetric positive definite"):
        design_lqr(lin, np.eye(4), [[0.0]])
    # an unstable mode the input cannot reach: no stabilising gain exists
    scalar = LinearModel(
        np.array([[1.0]]), np.array([[0.0]]), ("w",), ("elevator",), "longitudinal", glide_of("utp-rectangular")
    )
    with pytest.raises(LinearizationError, match="stabilisable"):
        design_lqr(scalar, [[1.0]], [[1.0]])


def test_bryson_weights(model_of, glide_of):
    lin = linearize(model_of("utp-rectangular"), glide_of("utp-rectangular"), "longitudinal", inputs=("elevator",))
    q, r = bryson_weights(lin, max_state={"w": 0.01}, max_input={"elevator": DEG(5.0)})
    assert q.shape == (4, 4) and r.shape == (1, 1)
    np.testing.assert_allclose(q[1, 1], 1 / 0.01**2, rtol=1e-12)
    np.testing.assert_allclose(r[0, 0], 1 / DEG(5.0) ** 2, rtol=1e-12)
    np.testing.assert_array_equal(q, np.diag(np.diag(q)))
    assert np.all(np.diag(q) > 0)
    with pytest.raises(LinearizationError, match="max_state"):
        bryson_weights(lin, max_state={"theta": 0.0})
    with pytest.raises(LinearizationError, match="max_input"):
        bryson_weights(lin, max_input={"elevator": -1.0})


# ----------------------------------------------------------------------------- Routh-Hurwitz
def _expected_stable(coeffs):
    return bool(np.all(np.roots(coeffs).real < 0))


def _real_parts_clear(coeffs, margin=1e-6):
    return bool(np.all(np.abs(np.roots(coeffs).real) > margin))


roots_strategy = st.lists(
    st.tuples(st.floats(-3.0, 3.0).filter(lambda v: abs(v) > 1e-3), st.floats(0.0, 3.0)), min_size=1, max_size=3
)


@settings(max_examples=200, deadline=None)
@given(roots_strategy, st.booleans(), st.floats(0.1, 10.0), st.sampled_from([-1.0, 1.0]))
def test_routh_agrees_with_roots_from_root_sets(pairs, extra_real, lead, sign):
    roots = []
    for re_, im in pairs:
        roots += [complex(re_, im), complex(re_, -im)] if im > 1e-3 else [complex(re_, 0)]
    if extra_real:
        roots.append(complex(-0.5, 0))
    coeffs = sign * lead * np.real(np.poly(roots))  # the sign of the polynomial is irrelevant
    ok, first = routh_hurwitz(coeffs)
    assert ok == all(z.real < 0 for z in roots)
    if ok:  # a zero in the first column stops the array early (then the verdict is 'not stable')
        assert len(first) == len(coeffs) and all(v > 0 for v in first)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3))
def test_routh_cubic_criterion(c):
    a2, a1, a0 = c
    coeffs = [1.0, a2, a1, a0]
    assume(_real_parts_clear(coeffs) and abs(a2) > 1e-6)
    ok, first = routh_hurwitz(coeffs)
    assert ok == _expected_stable(coeffs)
    # physics.md §9: all a_i > 0 and a2 a1 > a0
    assert ok == (a2 > 0 and a1 > 0 and a0 > 0 and a2 * a1 > a0)
    np.testing.assert_allclose(first, [1.0, a2, (a2 * a1 - a0) / a2, a0], rtol=1e-9, atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0), min_size=4, max_size=4), st.floats(0.2, 5.0))
def test_routh_quartic_criterion(c, lead):
    a3, a2, a1, a0 = c
    coeffs = [lead, lead * a3, lead * a2, lead * a1, lead * a0]
    assume(_real_parts_clear(coeffs) and abs(a3) > 1e-6 and abs(a3 * a2 - a1) > 1e-6)
    ok, _ = routh_hurwitz(coeffs)
    assert ok == _expected_stable(coeffs)
    criterion = min(a3, a2, a1, a0) > 0 and a3 * a2 > a1 and a3 * a2 * a1 > a1**2 + a3**2 * a0
    assert ok == criterion


@pytest.mark.parametrize("seed", range(5))
def test_routh_on_random_higher_order_polynomials(seed):
    rng = np.random.default_rng(seed)
    for degree in (5, 6, 8):
        for _ in range(20):
            coeffs = np.concatenate([[1.0], rng.uniform(-1, 4, degree)])
            if not _real_parts_clear(coeffs, 1e-6):
                continue
            assert routh_hurwitz(coeffs)[0] == _expected_stable(coeffs)


def test_routh_fixed_examples():
    assert routh_hurwitz([1, 6, 11, 6])[0]  # (s+1)(s+2)(s+3)
    assert not routh_hurwitz([1, -6, 11, -6])[0]  # (s-1)(s-2)(s-3)
    assert not routh_hurwitz([1, 1, 1, 2])[0]  # a2 a1 = 1 < a0 = 2
    assert routh_hurwitz([1, 2, 2, 1])[0]  # a2 a1 = 4 > 1
    assert routh_hurwitz([2, 4])[0] and not routh_hurwitz([1, -1])[0]


# ----------------------------------------------------------------------------- margins
def _derivatives(model, trim):
    """Total (dF/dnu) and hydrodynamic-only (dtau_hyd/dnu) derivative matrices, 6 x 6."""
    x = ca.SX.sym("x", 12)
    total = ca.Function("t", [x], [ca.jacobian(model.F(x, trim.u, model.p), x[6:12])])
    hyd = ca.Function("h", [x], [ca.jacobian(model.terms(x, trim.u, model.p)[0], x[6:12])])
    return np.array(total(trim.x)), np.array(hyd(trim.x))


X, Y, Z, K, M, N = range(6)
U, V, W, P, Q, R = range(6)


@pytest.mark.parametrize("name", PRESETS + ("slocum-unstable",))
def test_stability_margins_recomputed(model_of, glide_of, name):
    model, trim = model_of(name), glide_of(name)
    sm = stability_margins(model, trim)
    d, h = _derivatives(model, trim)
    G_V = 1 - d[M, W] * d[Z, Q] / (d[M, Q] * d[Z, W])
    G_H = 1 - d[N, V] * d[Y, R] / (d[N, R] * d[Y, V])
    np.testing.assert_allclose(sm.G_V, G_V, rtol=1e-9)
    np.testing.assert_allclose(sm.G_H, G_H, rtol=1e-9)
    # the paper's printed form: (Z_q - m u) with hydrodynamic-only derivatives
    v = model.vehicle
    mass = v.mass.static_mass + v.mass.movable.mass + trim.control("net_buoyancy")  # pump ballast
    u0 = trim.x[6]
    G_V_paper = 1 - h[M, W] * (h[Z, Q] - mass * u0) / (h[M, Q] * h[Z, W])
    np.testing.assert_allclose(sm.G_V_paper, G_V_paper, rtol=1e-9)
    # z-down form: the total Z_q carries +(M nu)_x = +(m - X_udot) u0 (centripetal term), Y_r the opposite
    p1x = (model.mass_matrix(trim.u) @ trim.x[6:12])[0]
    np.testing.assert_allclose(d[Z, Q] - h[Z, Q], p1x, rtol=1e-9)
    np.testing.assert_allclose(d[Y, R] - h[Y, R], -p1x, rtol=1e-9)
    # sway-yaw Routh coefficients (physics.md §9)
    m2 = model.mass_matrix(trim.u)[np.ix_([1, 5], [1, 5])]
    a0 = d[Y, V] * d[N, R] - d[N, V] * d[Y, R]
    a1 = -(m2[0, 0] * d[N, R] + m2[1, 1] * d[Y, V] - m2[0, 1] * d[N, V] - m2[1, 0] * d[Y, R])
    np.testing.assert_allclose(sm.sway_yaw_routh["a0"], a0, rtol=1e-9)
    np.testing.assert_allclose(sm.sway_yaw_routh["a1"], a1, rtol=1e-9)
    np.testing.assert_allclose(a0, d[Y, V] * d[N, R] * G_H, rtol=1e-9)
    if d[Y, V] * d[N, R] > 0:
        assert sm.sway_yaw_routh["a0_positive"] == (sm.G_H > 0)
    # eigen verdict from the reduced 8-state model
    eig = linearize(model, trim, "reduced").eigenvalues()
    assert sm.eigen_stable == bool(np.all(eig.real < 0))
    lon = np.linalg.eigvals(linearize(model, trim, "longitudinal").A)
    lat = np.linalg.eigvals(linearize(model, trim, "lateral").A)
    assert sm.longitudinal_routh == bool(np.all(lon.real < 0))
    assert sm.lateral_routh == bool(np.all(lat.real < 0))


def test_slocum_munk_terms_in_total_derivatives(model_of, glide_of):
    """Diagonal added mass: M_w,tot - M_w = (X_udot - Z_wdot) u0, N_v,tot - N_v = (Y_vdot - X_udot) u0."""
    model, trim = model_of("slocum-like"), glide_of("slocum-like")
    d, h = _derivatives(model, trim)
    mf = np.diag(np.array(model.vehicle.coefficients.added_mass))
    u0 = trim.x[6]
    np.testing.assert_allclose(d[M, W] - h[M, W], (mf[2] - mf[0]) * u0, rtol=1e-9)
    np.testing.assert_allclose(d[N, V] - h[N, V], (mf[0] - mf[1]) * u0, rtol=1e-9)
    sm = stability_margins(model, trim)
    np.testing.assert_allclose(sm.derivatives["M_w_total"], d[M, W], rtol=1e-12)
    np.testing.assert_allclose(sm.derivatives["M_w_hydro"], h[M, W], rtol=1e-12)


def test_margins_distinguish_stable_and_unstable(model_of, glide_of):
    """A weathercock-unstable variant (K_MY < 0) fails G_H, a0 and the eigenvalue test; the preset passes."""
    stable = stability_margins(model_of("slocum-like"), glide_of("slocum-like"))
    unstable = stability_margins(model_of("slocum-unstable"), glide_of("slocum-unstable"))
    assert stable.G_H > 0 and stable.sway_yaw_routh["a0_positive"] and stable.eigen_stable
    assert unstable.G_H < 0 and not unstable.sway_yaw_routh["a0_positive"]
    assert not unstable.eigen_stable and not unstable.lateral_routh
    # the longitudinal dynamics do not see the yaw coefficient
    np.testing.assert_allclose(unstable.G_V, stable.G_V, rtol=1e-12)
    assert unstable.longitudinal_routh == stable.longitudinal_routh


def test_margins_need_a_glide(model_of, glide_of):
    model, g = model_of("slocum-like"), glide_of("slocum-like")
    spiral = solve_steady_spiral(
        model, net_buoyancy=g.control("net_buoyancy"), movable_mass_x=g.control("movable_mass_x"), roll_mass_angle=0.2
    )
    with pytest.raises(LinearizationError, match="wings-level glide"):
        stability_margins(model, spiral)


# ----------------------------------------------------------------------------- modes
@pytest.mark.parametrize("name", PRESETS + ("slocum-unstable",))
@pytest.mark.parametrize("reduce", ["reduced", "full", "longitudinal"])
def test_modes_are_consistent_with_eigenvalues(model_of, glide_of, name, reduce):
    lin = linearize(model_of(name), glide_of(name), reduce)
    ms = modes(lin)
    eig = np.linalg.eigvals(lin.A)
    assert len(ms) == len(eig)
    np.testing.assert_allclose(
        np.sort_complex(np.array([m.eigenvalue for m in ms])), np.sort_complex(eig), rtol=1e-9, atol=1e-12
    )
    reals = [m.eigenvalue.real for m in ms]
    assert reals == sorted(reals, reverse=True)
    for m in ms:
        lam = m.eigenvalue
        np.testing.assert_allclose(m.natural_frequency, abs(lam), rtol=1e-12)
        if abs(lam) > 1e-9:
            np.testing.assert_allclose(m.damping_ratio, -lam.real / abs(lam), rtol=1e-12, atol=1e-15)
            assert -1.0 - 1e-12 <= m.damping_ratio <= 1.0 + 1e-12
        if abs(lam.real) > 1e-9:
            np.testing.assert_allclose(m.time_constant, 1 / abs(lam.real), rtol=1e-12)
        assert m.stable == (lam.real < 0)
        assert m.name in MODE_NAMES
        assert 1 <= len(m.dominant_states) <= 3
        assert all(s in lin.state_names for s, _ in m.dominant_states)
        shares = [share for _, share in m.dominant_states]
        assert shares == sorted(shares, reverse=True) and sum(shares) <= 1 + 1e-12
    if reduce == "full":
        assert sum(m.name == "cyclic (position/heading)" for m in ms) == 4


def test_routh_zero_pivot_keeps_the_whole_first_column():
    """s^3 + s^2 - s - 1 = (s - 1)(s + 1)^2: a zero pivot; the verdict is unstable, the column complete."""
    ok, first = routh_hurwitz([1.0, 1.0, -1.0, -1.0])
    assert not ok and first == [1.0, 1.0, 0.0, -1.0]
