"""Tests of glider_casadi.simulate: nonlinear time responses, open and closed loop.

Independent references: the helix/straight-line kinematics of a steady motion (circle fitted by
least squares to the simulated track, depth rate, heading rate), the linear closed-loop
response expm((A - B K) t) for small perturbations, and the saturation limits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from glider_casadi.dynamics import STATE_NAMES, build_model
from glider_casadi.errors import SimulationError
from glider_casadi.linearize import linearize
from glider_casadi.simulate import SimulationResult, lqr_law, simulate
from glider_casadi.stability import bryson_weights, design_lqr
from glider_casadi.trim import solve_steady_glide, solve_steady_spiral
from glider_casadi.vehicles import load_vehicle

DEG = math.radians
IDX = {name: i for i, name in enumerate(STATE_NAMES)}
STEADY = ["phi", "theta", "u", "v", "w", "p", "q", "r"]


@pytest.fixture(scope="module")
def slocum():
    return build_model(load_vehicle("slocum-like"))


@pytest.fixture(scope="module")
def utp():
    return build_model(load_vehicle("utp-rectangular"))


@pytest.fixture(scope="module")
def utp_glide(utp):
    return solve_steady_glide(utp, flight_path_angle=DEG(-25.0), speed=0.3)


@pytest.fixture(scope="module")
def utp_lqr(utp, utp_glide):
    lin = linearize(utp, utp_glide, "longitudinal", inputs=("elevator",))
    return design_lqr(lin, *bryson_weights(lin))


def fit_circle(n, e):
    """Least-squares circle through the points (n, e): centre and radius (algebraic fit)."""
    a = np.column_stack([2 * n, 2 * e, np.ones_like(n)])
    (cn, ce, c), *_ = np.linalg.lstsq(a, n**2 + e**2, rcond=None)
    return (cn, ce), math.sqrt(c + cn**2 + ce**2)


# ----------------------------------------------------------------------------- steady motions
def test_spiral_stays_on_the_helix(slocum):
    trim = solve_steady_spiral(slocum, net_buoyancy=0.04732, movable_mass_x=0.01983, roll_mass_angle=DEG(10.0))
    period = 2 * math.pi / abs(trim.yaw_rate)
    res = simulate(slocum, trim.x, 2.05 * period, u=trim.u, dt=1.0)
    assert res.t[-1] >= 2 * period
    idx = [IDX[s] for s in STEADY]
    np.testing.assert_allclose(res.x[:, idx], np.tile(trim.x[idx], (len(res.t), 1)), rtol=0, atol=1e-9)
    # heading turns at the yaw rate
    np.testing.assert_allclose(res.state("psi"), trim.yaw_rate * res.t, rtol=1e-8, atol=1e-9)
    # horizontal track is a circle of the trim radius
    (cn, ce), radius = fit_circle(res.state("N"), res.state("E"))
    np.testing.assert_allclose(radius, trim.turn_radius, rtol=1e-4)
    dist = np.hypot(res.state("N") - cn, res.state("E") - ce)
    np.testing.assert_allclose(dist, trim.turn_radius, rtol=1e-4)
    # the centre lies abeam of the start, on the side of the turn
    assert np.sign(ce) == np.sign(trim.yaw_rate)
    # depth grows at the sink rate
    slope = np.polyfit(res.t, res.depth, 1)[0]
    np.testing.assert_allclose(slope, trim.sink_rate, rtol=1e-6)
    np.testing.assert_allclose(res.depth, trim.sink_rate * res.t, rtol=0, atol=1e-6)
    # path over ground per unit time is the horizontal speed
    np.testing.assert_allclose(res.horizontal_distance[-1], trim.horizontal_speed * res.t[-1], rtol=1e-4)
    # the analytic helix of the trim (integration error accumulates over ~2000 steps)
    np.testing.assert_allclose(res.x[:, 0:3], trim.track(res.t), rtol=0, atol=1e-3)
    np.testing.assert_allclose(res.speed, trim.speed, rtol=1e-10)


def test_glide_is_a_straight_line(utp, utp_glide):
    trim = utp_glide
    res = simulate(utp, trim.x, 200.0, u=trim.u, dt=1.0)
    idx = [IDX[s] for s in STEADY + ["psi"]]
    np.testing.assert_allclose(res.x[:, idx], np.tile(trim.x[idx], (len(res.t), 1)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.depth, trim.sink_rate * res.t, rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.state("N"), trim.horizontal_speed * res.t, rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.state("E"), 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.horizontal_distance, trim.horizontal_speed * res.t, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(
        -res.depth[-1] / res.horizontal_distance[-1], math.tan(trim.flight_path_angle), rtol=1e-6
    )


def test_open_loop_from_a_trim_stays_there(slocum):
    trim = solve_steady_glide(slocum, flight_path_angle=DEG(30.0), speed=0.25)
    res = simulate(slocum, trim.x, 60.0, control=lambda t, x: trim.u, dt=0.5)
    idx = [IDX[s] for s in STEADY + ["psi"]]
    np.testing.assert_allclose(res.x[:, idx], np.tile(trim.x[idx], (len(res.t), 1)), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(res.u, np.tile(trim.u, (len(res.t), 1)))
    assert isinstance(res, SimulationResult) and res.state_names == STATE_NAMES
    assert res.input_names == slocum.input_names
    np.testing.assert_allclose(res.t, np.arange(121) * 0.5, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(res.input("net_buoyancy"), trim.control("net_buoyancy"))


# ----------------------------------------------------------------------------- closed loop
def test_lqr_returns_a_perturbed_glide_to_trim(utp, utp_glide, utp_lqr):
    trim = utp_glide
    x0 = trim.x.copy()
    x0[IDX["w"]] += 0.02
    x0[IDX["theta"]] += DEG(3.0)
    law = lqr_law(utp_lqr, utp, trim)
    res = simulate(utp, x0, 150.0, control=law, dt=0.5)
    lon = [IDX[s] for s in ("u", "w", "q", "theta")]
    dev = np.abs(res.x[:, lon] - trim.x[lon])
    np.testing.assert_allclose(res.x[-1, lon], trim.x[lon], rtol=0, atol=1e-5)
    assert np.all(dev[-1] < 1e-3 * np.abs(x0[lon] - trim.x[lon]).max())
    # lateral states stay untouched (decoupled symmetric glide, elevator only)
    np.testing.assert_allclose(res.x[:, [IDX[s] for s in ("v", "p", "r", "phi")]], 0.0, rtol=0, atol=1e-12)
    # inputs: elevator from the law, every other actuator at its trim value, all within limits
    lo_hi = utp.input_limits()
    k_el = utp.input_names.index("elevator")
    for i, name in enumerate(utp.input_names):
        lo, hi = lo_hi[name]
        assert np.all((res.u[:, i] >= lo) & (res.u[:, i] <= hi))
        if i != k_el:
            np.testing.assert_array_equal(res.u[:, i], trim.u[i])
    expected = trim.u[k_el] - (res.x[:, lon] - trim.x[lon]) @ utp_lqr.K[0]
    np.testing.assert_allclose(res.u[:, k_el], np.clip(expected, *lo_hi["elevator"]), rtol=1e-12, atol=1e-15)


def test_small_perturbation_follows_the_linear_closed_loop(utp, utp_glide, utp_lqr):
    """For a small offset the nonlinear closed loop matches the sampled-data linear loop
    x[k+1] = (Ad - Bd K) x[k] (zero-order hold over dt, as simulate applies the law)."""
    trim = utp_glide
    dt = 0.5
    lon = [IDX[s] for s in ("u", "w", "q", "theta")]
    dx0 = np.array([0.0, 2e-5, 0.0, DEG(0.003)])
    x0 = trim.x.copy()
    x0[lon] += dx0
    res = simulate(utp, x0, 20.0, control=lqr_law(utp_lqr, utp, trim), dt=dt)
    import control  # (here, not at collection: importing python-control takes about 1 CPU-s)

    disc = control.c2d(utp_lqr.linear_model.to_statespace(), dt, method="zoh")
    phi = np.asarray(disc.A) - np.asarray(disc.B) @ utp_lqr.K
    dx = dx0.copy()
    for k in range(1, len(res.t)):
        dx = phi @ dx
        # O(dx^2) terms only: below 0.1 % of the offset
        np.testing.assert_allclose(res.x[k, lon] - trim.x[lon], dx, rtol=0, atol=1e-3 * np.abs(dx0).max())
    assert np.abs(dx).max() < 0.02 * np.abs(dx0).max()  # the loop did converge over the window


def test_saturation_is_respected(utp, utp_glide, utp_lqr):
    trim = utp_glide
    lin = utp_lqr.linear_model
    q, r = bryson_weights(lin)
    aggressive = design_lqr(lin, q, r * 1e-4)
    x0 = trim.x.copy()
    x0[IDX["w"]] += 0.02
    x0[IDX["theta"]] += DEG(3.0)
    law = lqr_law(aggressive, utp, trim)
    res = simulate(utp, x0, 20.0, control=law, dt=0.5)
    lo, hi = utp.input_limits()["elevator"]
    el = res.input("elevator")
    assert np.all((el >= lo) & (el <= hi))
    assert np.isclose(np.abs(el).max(), hi, rtol=0, atol=1e-15)  # the limit was reached
    raw = np.array([law(t, x)[utp.input_names.index("elevator")] for t, x in zip(res.t, res.x, strict=True)])
    assert np.abs(raw).max() > hi  # the law asked for more than the actuator gives
    np.testing.assert_allclose(el, np.clip(raw, lo, hi), rtol=0, atol=0)
    unsat = simulate(utp, x0, 1.0, control=law, dt=0.5, saturate=False)
    assert np.abs(unsat.input("elevator")[0]) > hi


# ----------------------------------------------------------------------------- bad arguments
@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"t_final": 10.0}, "exactly one of u"),
        ({"t_final": 10.0, "u": "trim", "control": "trim"}, "exactly one of u"),
        ({"t_final": 0.0, "u": "trim"}, "must be positive"),
        ({"t_final": -5.0, "u": "trim"}, "must be positive"),
        ({"t_final": 10.0, "u": "trim", "dt": 0.0}, "must be positive"),
        ({"t_final": 10.0, "u": "trim", "dt": -1.0}, "must be positive"),
        ({"t_final": math.nan, "u": "trim"}, "must be positive"),
    ],
)
def test_simulation_errors(utp, utp_glide, kwargs, match):
    kwargs = dict(kwargs)
    if kwargs.get("u") == "trim":
        kwargs["u"] = utp_glide.u
    if kwargs.get("control") == "trim":
        kwargs["control"] = lambda t, x: utp_glide.u
    t_final = kwargs.pop("t_final")
    with pytest.raises(SimulationError, match=match):
        simulate(utp, utp_glide.x, t_final, **kwargs)


def test_non_finite_initial_state_raises(utp, utp_glide):
    x0 = utp_glide.x.copy()
    x0[IDX["w"]] = math.nan
    with pytest.raises(SimulationError):
        simulate(utp, x0, 2.0, u=utp_glide.u, dt=1.0)
    assert issubclass(SimulationError, RuntimeError)


@pytest.mark.parametrize("which", ["x0", "u"])
def test_wrong_length_arguments_raise_simulation_error(utp, utp_glide, which):
    x0 = utp_glide.x[:5] if which == "x0" else utp_glide.x
    u = utp_glide.u if which == "x0" else utp_glide.u[:2]
    with pytest.raises(SimulationError, match=which):
        simulate(utp, x0, 2.0, u=u, dt=1.0)


def test_guards_exact_final_time_and_wrapped_angles(presets):
    import math as _math

    import glider_casadi as gc
    from glider_casadi.errors import SimulationError

    model = gc.build_model(presets["slocum-like"])
    trim = gc.solve_steady_spiral(model, net_buoyancy=0.1, movable_mass_x=0.0, roll_mass_angle=_math.radians(20))
    odd = gc.simulate(model, trim, 10.25, u=trim.u, dt=1.0)
    assert odd.t[-1] == 10.25 and odd.t[-2] == 10.0
    even = gc.simulate(model, trim, 10.25, u=trim.u, dt=0.25)
    np.testing.assert_allclose(odd.x[-1], even.x[-1], rtol=1e-7, atol=1e-8)  # same physics at the exact end
    for bad, match in (
        ({"t_final": _math.inf}, "positive and finite"),
        ({"t_final": 1e5, "dt": 1e-3}, "max_steps"),
        ({"dt": -1.0}, "positive and finite"),
        ({"rtol": _math.nan}, "positive and finite"),
    ):
        kwargs = {"t_final": 10.0, "dt": 1.0, **bad}
        with pytest.raises(SimulationError, match=match):
            gc.simulate(model, trim.x, kwargs.pop("t_final"), u=trim.u, **kwargs)
    with pytest.raises(SimulationError, match="finite"):
        gc.simulate(model, np.full(12, np.nan), 1.0, u=trim.u)
    period = 2 * _math.pi / abs(trim.yaw_rate)
    run = gc.simulate(model, trim, 1.6 * period, u=trim.u, dt=period / 40)
    assert abs(run.state("psi")[-1]) > 2 * _math.pi  # the state is continuous
    wrapped = run.wrapped("psi")
    assert np.all(wrapped > -_math.pi) and np.all(wrapped <= _math.pi)
    np.testing.assert_allclose(np.exp(1j * wrapped), np.exp(1j * run.state("psi")), atol=1e-12)
