"""Optimal manoeuvres with the sliding mass as a moving body: ``optimal_manoeuvre(...,
moving_mass=True)`` (theory §13).

The model is :class:`glider_casadi.actuators.MovingMassModel` with the "position" drive: 14
states (the 12 and the mass's position x_p [m] and rate v_p [m/s]); the input
``movable_mass_x`` is the command of the servo that moves the mass (rate limit r = the sliding
mass's rate limit, position and velocity bandwidths), whose force reacts on the hull
(Leonard & Graver). The command is rate-limited between intervals as in the 12-state NLP. The
start and end are the trims with the mass at rest at their positions.

Not the "force" drive: a force held over an interval cannot follow the holding force
m_p g sin(theta), which changes with pitch during a manoeuvre (about 5 N between -25 and -30 deg
for a 6 kg mass), so the mass accelerates away within a fraction of an interval and a
rate-bounded mass has no feasible held-force schedule (IPOPT reported infeasibility for N = 12
over 20 s); moving a mass under a rate bound takes the fast feedback a servo gives.

Direct collocation (Radau, ``degree``, ``substeps`` elements per interval of held inputs) of the
explicit ODE x' = f(x, u) with IPOPT; the NLP is built in MX from the mapped model function and
expanded (SX) for exact derivatives, which suits the small N this model is meant for (it costs
seconds per build). The result is verified by integrating the 14-state model with the optimal
held inputs (CVODES) and refused unless it reproduces the collocation states within
``verify_tol`` (scaled by ``STATE_SCALE`` and ``MASS_SCALE``).
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from glider_casadi.actuators import MovingMassModel
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import ManoeuvreError, ModelError
from glider_casadi.interfaces.manoeuvre_result import (
    END_STATES,
    STATE_SCALE,
    ManoeuvreResult,
    pump_energy,
    radau_collocation,
)
from glider_casadi.simulate import SimulationResult
from glider_casadi.trim import TrimPoint

MASS_SCALE = np.array([0.05, 0.005])  # x_p [m], v_p [m/s]: scales of the two mass states
SMOOTHING = 1e-1  # weight of the input-step penalty against the scaled objective (as the 12-state NLP)
MAX_ITERATIONS = 300
MAX_SUBSTEPS = 16


def _integrator(mm: MovingMassModel, p: np.ndarray, grid: tuple[float, ...]) -> ca.Function:
    xs, us = ca.SX.sym("x", 14), ca.SX.sym("u", len(mm.input_names))
    dae = {"x": xs, "p": us, "ode": mm.f(xs, us, ca.DM(p))}
    return ca.integrator("moving_mass", "cvodes", dae, 0.0, list(grid), {"reltol": 1e-10, "abstol": 1e-12})


def _held(sim: ca.Function, x0: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """The states at each interval's grid points, integrating interval by interval with held inputs:
    (N * len(grid) + 1) x 14."""
    out = [np.asarray(x0, float)]
    for u in inputs:
        xf = np.array(sim(x0=out[-1], p=u)["xf"]).T
        if not np.all(np.isfinite(xf)):
            raise ManoeuvreError("non-finite state integrating the moving-mass model with the manoeuvre's inputs")
        out.extend(xf)
    return np.array(out)


def _pinned(mm: MovingMassModel, steady: list[tuple[np.ndarray, np.ndarray]], columns, p, differ) -> list[int]:
    """The end states fixed at the end trim: of ``END_STATES`` and the mass's two, those the free
    inputs reach (through the linearisations at both trims) or that differ between the trims (see
    ``manoeuvre._pinned_end_states``: pinning states the dynamics already hold makes the constraint
    Jacobian rank-deficient)."""
    xs, us = ca.SX.sym("x", 14), ca.SX.sym("u", len(mm.input_names))
    f = mm.f(xs, us, ca.DM(p))
    jac = ca.Function("moving_mass_jacobians", [xs, us], [ca.jacobian(f, xs), ca.jacobian(f, us)])
    scale = np.concatenate([STATE_SCALE, MASS_SCALE])
    reached = np.zeros(14, dtype=bool)
    for x, u in steady:
        a, b = (np.abs(np.array(m)) for m in jac(x, u))
        a = a * scale[None, :] / scale[:, None]
        b = b[:, columns] / scale[:, None]
        tol = 1e-12 * max(a.max(), b.max(initial=0.0))
        seen = b.max(axis=1, initial=0.0) > tol
        while True:
            grown = seen | (a[:, seen].max(axis=1, initial=0.0) > tol)
            if np.array_equal(grown, seen):
                break
            seen = grown
        reached |= seen
    return [i for i in (*END_STATES, 12, 13) if reached[i] or differ[i]]


def moving_mass_manoeuvre(
    model: GliderModel,
    start: TrimPoint,
    end: TrimPoint,
    *,
    objective: str,
    N: int,
    rates: dict[str, float],
    degree: int,
    substeps: int | None,
    refine: bool,
    duration: float | None,
    max_duration: float,
    start_depth: float,
    free: tuple[str, ...],
    verify_tol: float,
    p: np.ndarray,
    bandwidths: tuple[float, float] = (1.0, 10.0),
) -> ManoeuvreResult:
    """The optimal manoeuvre of the moving-mass model (arguments checked by ``optimal_manoeuvre``;
    ``free`` are model input names, ``movable_mass_x`` the servo's command; ``bandwidths`` the
    servo's position and velocity bandwidths [rad/s])."""
    rate = rates.get("movable_mass_x")
    if rate is None:
        raise ManoeuvreError(
            "moving_mass='position' needs the sliding mass's rate limit [m/s] (rate_limits={'movable_mass_x': ...} "
            "or the vehicle's rate_limits), got none"
        )
    try:
        mm = MovingMassModel(model, "position", rate, *bandwidths)
    except ModelError as exc:
        raise ManoeuvreError(str(exc)) from None
    if objective == "energy" and duration is None:
        fastest = moving_mass_manoeuvre(
            model,
            start,
            end,
            objective="time",
            N=N,
            rates=rates,
            degree=degree,
            substeps=substeps,
            refine=refine,
            duration=None,
            max_duration=max_duration,
            start_depth=start_depth,
            free=free,
            verify_tol=verify_tol,
            p=p,
            bandwidths=bandwidths,
        )
        duration = 2.0 * fastest.duration
    if duration is not None and not (isinstance(duration, (int, float)) and 0 < duration <= 1e5):
        raise ManoeuvreError(f"duration must be a positive time [s], got {duration!r}")
    began = time.process_time()
    if substeps is None:
        substeps = max(1, math.ceil((duration or 60.0) / N))
    while True:
        solution = _solve(
            mm, start, end, objective, N, rates, degree, substeps, duration, max_duration, start_depth, free, p
        )
        solution = _with_check(mm, start, end, p, solution)
        x, u, T, stats, deviation, end_deviation, sim = solution
        if (deviation <= verify_tol and end_deviation <= verify_tol) or not refine or substeps >= MAX_SUBSTEPS:
            break
        substeps = min(MAX_SUBSTEPS, 2 * substeps)
    if not (deviation <= verify_tol and end_deviation <= verify_tol):
        raise ManoeuvreError(
            f"the re-simulated moving-mass manoeuvre departs from the collocation by {deviation:.3g} "
            f"(end trim {end_deviation:.3g}, scaled) with {substeps} elements per interval, "
            f"expected <= {verify_tol:g}; raise N or substeps"
        )
    energy = pump_energy(model, x, u, start, start_depth, p)
    return ManoeuvreResult(
        np.linspace(0.0, T, N + 1),
        x,
        u,
        tuple(mm.input_names),
        float(T),
        objective,
        float(T if objective == "time" else energy),
        energy,
        sim,
        deviation,
        end_deviation,
        rates,
        substeps,
        start,
        end,
        p,
        stats["return_status"],
        int(stats.get("iter_count", -1)),
        time.process_time() - began,
    )


def _with_check(mm, start, end, p, solution):
    """The solution with its check: the 14-state model integrated with the held inputs from the
    start; the largest scaled deviations from the collocation states and from the end trim."""
    x, u, T, stats = solution
    N = len(u)
    h = T / N
    sim = _integrator(mm, p, tuple(h * np.arange(1, 5) / 4))
    x0, _ = mm.steady_state(start)
    xs = _held(sim, x0, u)
    scale = np.concatenate([STATE_SCALE, MASS_SCALE])
    deviation = float(np.max(np.abs(xs[::4] - x) / scale))
    x_end, _ = mm.steady_state(end)
    steady = [*END_STATES, 12, 13]
    end_deviation = float(np.max(np.abs(xs[-1, steady] - x_end[steady]) / scale[steady]))
    t = np.linspace(0.0, T, 4 * N + 1)
    u_hist = np.vstack([np.repeat(u, 4, axis=0), u[-1:]])
    result = SimulationResult(t, xs, u_hist, mm.state_names, tuple(mm.input_names), p)
    return x, u, T, stats, deviation, end_deviation, result


def _solve(
    mm: MovingMassModel,
    start,
    end,
    objective,
    N,
    rates,
    degree,
    substeps,
    duration,
    max_duration,
    depth0,
    free,
    p,
):
    """One collocation NLP solved: (x (N+1 x 14) at the interval boundaries, u (N x m), T [s], IPOPT stats)."""
    model = mm.model
    tau, c = radau_collocation(degree)
    n_u = len(mm.input_names)
    K = N * substeps
    M = K * degree
    lo, hi = model.input_bounds(p)
    u_scale = np.maximum(hi - lo, 1e-9) / 2
    x_scale = np.concatenate([STATE_SCALE, MASS_SCALE])
    # unknowns: scaled states at the points, scaled held inputs, T (, the pumped-lighter amounts)
    X = ca.MX.sym("X", 14, M + 1)
    U = ca.MX.sym("U", n_u, N)
    Tw = ca.MX.sym("T")
    lighter = ca.MX.sym("lighter", N) if objective == "energy" else ca.MX.sym("lighter", 0)
    Xs = X * ca.repmat(ca.DM(x_scale), 1, M + 1)
    Us = U * ca.repmat(ca.DM(u_scale), 1, N)
    columns = [e // substeps for e in range(K) for _ in range(degree)]
    points = [e * degree + j for e in range(K) for j in range(1, degree + 1)]
    rates_f = mm.f.map(M)(Xs[:, points], Us[:, columns], ca.DM(p))
    slopes = []
    for e in range(K):
        for j in range(1, degree + 1):
            slopes.append(sum(c[r, j] * X[:, e * degree + r] for r in range(degree + 1) if c[r, j] != 0.0))
    g_col = ca.vec(ca.horzcat(*slopes) - (Tw / K) * rates_f / ca.repmat(ca.DM(x_scale), 1, M))
    h = Tw / N
    slope = math.tan(model.value("max_angle_of_attack", p))
    rest = [Xs[8, 1:] - slope * Xs[6, 1:], Xs[8, 1:] + slope * Xs[6, 1:]]  # <= 0, >= 0
    x0, u0 = mm.steady_state(start)
    x_end, u_end = mm.steady_state(end)
    steps = Us - ca.horzcat(ca.DM(u0), Us[:, :-1])
    rated = sorted(rates)
    for name in rated:
        i = model.input_index(name)
        rest += [steps[i, :] - rates[name] * h, steps[i, :] + rates[name] * h]
    smooth = SMOOTHING * ca.sumsqr(steps / ca.repmat(ca.DM(u_scale), 1, N)) / N
    if objective == "time":
        f = Tw / 60.0 + smooth
    else:
        k = model.input_index("net_buoyancy")
        rest.append(lighter.T + steps[k, :] / u_scale[k])  # >= 0
        f = ca.sum2((depth0 + Xs[2, 0 : M : degree * substeps]) * lighter.T) / 50.0 + smooth
    g = ca.vertcat(g_col, *[ca.vec(r_) for r_ in rest])
    w = ca.vertcat(ca.vec(X), ca.vec(U), Tw, lighter)
    solver = ca.nlpsol(
        "moving_mass_manoeuvre",
        "ipopt",
        {"x": w, "f": f, "g": g},
        {
            "expand": True,
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": MAX_ITERATIONS,
            "ipopt.tol": 1e-9,
            "ipopt.bound_relax_factor": 0.0,
        },
    )
    n_col = g_col.shape[0]
    lbg, ubg = [np.zeros(n_col)], [np.zeros(n_col)]
    pairs = len(rest) - (1 if objective == "energy" else 0)
    for r_ in range(pairs):
        n = rest[r_].numel()
        lbg.append(np.full(n, -np.inf if r_ % 2 == 0 else 0.0))
        ubg.append(np.full(n, 0.0 if r_ % 2 == 0 else np.inf))
    if objective == "energy":
        lbg.append(np.zeros(N))
        ubg.append(np.full(N, np.inf))
    # bounds
    x_lo, x_hi = model.state_bounds()
    x_lo = np.concatenate([x_lo, [-np.inf, -np.inf]])  # (the servo keeps the mass on its rail and rate)
    x_hi = np.concatenate([x_hi, [np.inf, np.inf]])
    X_lo = np.tile((x_lo / x_scale)[:, None], (1, M + 1))
    X_hi = np.tile((x_hi / x_scale)[:, None], (1, M + 1))
    X_lo[2, 1:] = -depth0 / x_scale[2]
    X_lo[:, 0] = X_hi[:, 0] = x0 / x_scale
    free_cols = sorted(model.input_index(n) for n in free)
    differ = np.abs(x_end - x0) > 1e-12 * x_scale
    pinned = _pinned(mm, [(x0, u0), (x_end, u_end)], free_cols, p, differ)
    X_lo[pinned, -1] = X_hi[pinned, -1] = x_end[pinned] / x_scale[pinned]
    U_lo = np.tile((lo / u_scale)[:, None], (1, N))
    U_hi = np.tile((hi / u_scale)[:, None], (1, N))
    U_lo[:, -1] = U_hi[:, -1] = u_end / u_scale
    for i in range(n_u):
        if i not in free_cols:
            U_lo[i, :] = U_hi[i, :] = u0[i] / u_scale[i]
    ramp = max(
        [0.0]
        + [abs(end.u[model.input_index(n)] - start.u[model.input_index(n)]) / rates[n] for n in rates if n in free]
    )
    if duration is not None:
        T_lo = T_hi = T0 = float(duration)
    else:
        T_lo, T_hi = 1e-2, max_duration
        T0 = max(1e-2, min(2.0 * ramp if ramp > 0 else 60.0, max_duration))
    X0, U0 = _guess(mm, start, end, T0, ramp, N, K, tau, p)
    n_l = N if objective == "energy" else 0
    lbx = np.concatenate([X_lo.T.ravel(), U_lo.T.ravel(), [T_lo], np.zeros(n_l)])
    ubx = np.concatenate([X_hi.T.ravel(), U_hi.T.ravel(), [T_hi], np.full(n_l, np.inf)])
    guess_l = np.zeros(0)
    if n_l:
        k = model.input_index("net_buoyancy")
        guess_l = np.maximum(0.0, -np.diff(np.append(u0[k], U0[:, k]))) / u_scale[k]
    w0 = np.concatenate([(X0 / x_scale[:, None]).T.ravel(), (U0 / u_scale).ravel(), [T0], guess_l])
    sol = solver(x0=np.clip(w0, lbx, ubx), lbx=lbx, ubx=ubx, lbg=np.concatenate(lbg), ubg=np.concatenate(ubg))
    stats = solver.stats()
    if not stats["success"]:
        raise ManoeuvreError(
            f"no optimal moving-mass manoeuvre found: IPOPT returned {stats.get('return_status')!r} after "
            f"{stats.get('iter_count')} iterations (objective {objective!r}, N={N}, {substeps} elements per interval)"
        )
    wv = np.array(sol["x"]).ravel()
    n_x = 14 * (M + 1)
    Xv = wv[:n_x].reshape(M + 1, 14).T * x_scale[:, None]
    Uv = wv[n_x : n_x + n_u * N].reshape(N, n_u) * u_scale[None, :]
    return Xv[:, :: degree * substeps].T, Uv, float(wv[n_x + n_u * N]), stats


def _guess(mm, start, end, T, ramp, N, K, tau, p):
    """States (14 x M+1) and held inputs (N x m) to start IPOPT from: the model simulated with
    the inputs ramped from the start trim's to the end trim's as fast as the rate limits allow."""
    h = T / N
    s = np.clip(np.arange(1, N + 1) * h / max(ramp, h), 0.0, 1.0)
    commands = (1 - s)[:, None] * start.u[None, :] + s[:, None] * end.u[None, :]
    substeps = K // N
    grid = tuple(((np.arange(substeps)[:, None] + tau[None, 1:]).ravel()) * (h / substeps))
    x0, _ = mm.steady_state(start)
    return _held(_integrator(mm, p, grid), x0, commands).T, commands


__all__ = ["MASS_SCALE", "moving_mass_manoeuvre"]
