"""Optimal manoeuvres between steady motions: direct collocation (Radau) of the implicit form
with IPOPT, verified by re-simulating the optimal inputs with ``simulate``.

The NLP is a CasADi ``nlpsol`` with exact derivatives assembled point by point (see
:class:`_Collocation`) rather than an ``Opti`` problem: differentiating the whole Opti graph
took 14 s to build (expanded) or 0.4 s per Hessian (MX) for 50 intervals; the block form builds
in 0.1 s and evaluates a Hessian in about 30 ms, with the same optimum.

Inputs are piecewise constant over the N intervals (as a digital controller holds them), so the
re-simulation is exact up to the integrator's tolerance; actuator rate limits bound the change
between intervals, |u_{k+1} - u_k| <= rate h (also from the start trim's input). The state at
the collocation points satisfies ``model.f_impl`` (x, xdot, u, p) = 0 with xdot the derivative
of the interval's Lagrange polynomial. Bounds: the vehicle's actuator ranges (from ``p``),
``model.state_bounds()``, |angle of attack| <= max_angle_of_attack along the path, and the
surface (depth >= 0 with the start at ``start_depth``).

IPOPT starts from a dynamically consistent guess: ``simulate`` of the free inputs ramped from the
start trim's settings to the end trim's as fast as the rate limits allow. At the end, the NLP fixes
only the steady states the free inputs can move (:func:`_pinned_end_states`): pinning states the
dynamics already hold (the lateral states of a symmetric glider in a longitudinal manoeuvre) makes
the constraint Jacobian rank-deficient, so the KKT matrix is singular and IPOPT's path, and its
iteration count, depend on rounding in the factorisation (on the BLAS thread count). Every solve
has an iteration budget, ``MAX_ITERATIONS``.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import ManoeuvreError, SimulationError
from glider_casadi.interfaces.manoeuvre_result import END_STATES, STATE_SCALE, ManoeuvreResult, pump_energy
from glider_casadi.interfaces.manoeuvre_result import radau_collocation as _radau
from glider_casadi.interfaces.moving_mass_manoeuvre import moving_mass_manoeuvre
from glider_casadi.interfaces.symbols import sx_model
from glider_casadi.linearize import full_jacobians
from glider_casadi.ocean import Current
from glider_casadi.simulate import input_schedule, simulate
from glider_casadi.trim import TrimPoint, parameters_of_trim

OBJECTIVES = ("time", "energy")
SMOOTHING = 1e-1  # weight of the input-step penalty against the scaled objective
ELEMENT_S = 1.0  # [s] default collocation element length
MAX_SUBSTEPS = 16
VERIFY_TOL_MIN = (
    1e-6  # smallest verify_tol: the re-simulation is CVODES at rtol 1e-9 (scaled deviations of 1e-7 and less)
)

# IPOPT iterations per solve: the inflection study converges in 28-40 (N = 20 and 60, any BLAS thread count),
# other presets' inflections and a glide-to-spiral entry in up to about 100; a failing solve stops within tens
# of seconds instead of grinding on
MAX_ITERATIONS = 200


def _rates(model: GliderModel, rate_limits: dict[str, float] | None) -> dict[str, float]:
    rates = dict(model.rate_limits)
    for name, rate in (rate_limits or {}).items():
        model.input_index(name)
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            raise ManoeuvreError(f"rate_limits[{name!r}] must be a positive rate [SI/s], got {rate!r}")
        rates[name] = float(rate)
    return rates


@synchronized
def optimal_manoeuvre(
    model: GliderModel,
    start: TrimPoint,
    end: TrimPoint,
    *,
    objective: str = "time",
    N: int = 50,
    rate_limits: dict[str, float] | None = None,
    degree: int = 3,
    substeps: int | None = None,
    refine: bool = True,
    duration: float | None = None,
    max_duration: float = 600.0,
    start_depth: float = 50.0,
    inputs: tuple[str, ...] | None = None,
    verify_tol: float = 5e-3,
    p=None,
    current: Current | None = None,
    moving_mass: bool = False,
) -> ManoeuvreResult:
    """Optimal inputs taking the glider from the steady motion ``start`` to ``end``.

    objective 'time' minimises the duration (<= ``max_duration`` s); 'energy' minimises the
    buoyancy pump's hydraulic work over a fixed ``duration`` [s] (default: twice the minimum
    time, solved first), with the start at ``start_depth`` [m]. ``rate_limits`` {input: SI/s}
    add to or override the vehicle file's. ``inputs``: the actuators the optimiser moves
    (default: those whose start and end settings differ, and the buoyancy engine and sliding mass);
    the others stay at their (common) setting. N intervals of held inputs, each of ``substeps`` Radau collocation
    elements of
    ``degree`` (default: elements of about ``ELEMENT_S`` s; with ``refine``, doubled while the
    re-simulation check fails, up to ``MAX_SUBSTEPS``).
    The result is returned only when re-simulating its inputs with ``simulate`` reproduces the
    collocation states within ``verify_tol`` [-] (scaled, see ``STATE_SCALE``: 5e-3 is 2.5e-4 rad/s
    of pitch rate), and ends at the end trim as closely; else ManoeuvreError. So does a solve that
    needs more than ``MAX_ITERATIONS`` IPOPT iterations. IPOPT finds a local optimum of a non-convex
    problem: another N may find another one.
    ``current``: a uniform :class:`glider_casadi.ocean.Current` (the trims are in the water
    frame, unchanged by it; the positions N, E move over ground with it); a current that varies
    with depth is refused (simulate it with ``simulate(..., current=...)``).
    ``moving_mass``: the sliding mass as a moving body (:class:`glider_casadi.actuators.MovingMassModel`,
    states x_p, v_p, its reaction on the hull): ``movable_mass_x`` is then the command of a servo
    with the mass's rate limit (needed), the command rate-limited as usual. The result's x has 14
    columns; verified against that model's integration
    (:mod:`glider_casadi.interfaces.moving_mass_manoeuvre`).

    model: the GliderModel; p: parameter vector [SI] (default the start trim's).
    """
    if objective not in OBJECTIVES:
        raise ManoeuvreError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if (
        not (isinstance(N, int) and 2 <= N <= 2000)
        or not (isinstance(degree, int) and 1 <= degree <= 9)
        or not (substeps is None or isinstance(substeps, int) and 1 <= substeps <= MAX_SUBSTEPS)
    ):
        raise ManoeuvreError(
            f"N must be an integer in [2, 2000], degree in [1, 9] and substeps in [1, {MAX_SUBSTEPS}], got "
            f"N={N!r}, degree={degree!r}, substeps={substeps!r}"
        )
    for name, value in (("max_duration", max_duration), ("start_depth", start_depth), ("verify_tol", verify_tol)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ManoeuvreError(f"{name} must be a non-negative number, got {value!r}")
    if verify_tol < VERIFY_TOL_MIN:
        raise ManoeuvreError(
            f"verify_tol must be at least {VERIFY_TOL_MIN:g} (the re-simulation's own integration error; a "
            f"smaller bound cannot be met by refining), got {verify_tol!r}"
        )
    p = parameters_of_trim(model, start, p, ManoeuvreError)
    parameters_of_trim(model, end, p, ManoeuvreError)
    if current is not None:
        if not current.is_uniform:
            raise ManoeuvreError(
                "optimal_manoeuvre takes a uniform current (Current.uniform), got one that varies with depth "
                f"over {current.depth[0]:g}-{current.depth[-1]:g} m"
            )
        p = current.parameters(model, p)
    rates = _rates(model, rate_limits)
    free = _free_inputs(model, start, end, inputs)
    if not isinstance(moving_mass, bool):
        raise ManoeuvreError(f"moving_mass must be True or False, got {moving_mass!r}")
    if moving_mass:
        if "movable_mass_x" not in model.input_names:
            raise ManoeuvreError(
                f"moving_mass=True needs a sliding mass (input movable_mass_x), got inputs {model.input_names}"
            )
        return moving_mass_manoeuvre(
            model,
            start,
            end,
            objective=objective,
            N=N,
            rates=rates,
            degree=degree,
            substeps=substeps,
            refine=refine,
            duration=duration,
            max_duration=max_duration,
            start_depth=start_depth,
            free=free,
            verify_tol=verify_tol,
            p=p,
        )
    if objective == "energy" and duration is None:
        fastest = optimal_manoeuvre(
            model,
            start,
            end,
            objective="time",
            N=N,
            rate_limits=rates,
            degree=degree,
            substeps=substeps,
            refine=refine,
            max_duration=max_duration,
            inputs=free,
            verify_tol=verify_tol,
            p=p,
        )
        duration = 2.0 * fastest.duration
    if duration is not None and not (isinstance(duration, (int, float)) and 0 < duration <= 1e5):
        raise ManoeuvreError(f"duration must be a positive time [s], got {duration!r}")
    began = time.process_time()
    if substeps is None:  # elements of about ELEMENT_S seconds, refined while the check fails
        substeps = max(1, math.ceil((duration or 60.0) / N / ELEMENT_S))
    while True:
        x, u, T, stats = _solve(
            model, start, end, objective, N, rates, degree, substeps, duration, max_duration, start_depth, free, p
        )
        sim, deviation, end_deviation = _resimulate(model, start, end, x, u, T, p)
        if (deviation <= verify_tol and end_deviation <= verify_tol) or not refine or substeps >= MAX_SUBSTEPS:
            break
        substeps = min(MAX_SUBSTEPS, 2 * substeps)
    solve_time = time.process_time() - began
    if not (deviation <= verify_tol and end_deviation <= verify_tol):
        raise ManoeuvreError(
            f"the re-simulated manoeuvre departs from the collocation by {deviation:.3g} "
            f"(end trim {end_deviation:.3g}, scaled) with {substeps} elements per interval, "
            f"expected <= {verify_tol:g}; raise N or substeps"
        )
    t = np.linspace(0.0, T, N + 1)
    energy = pump_energy(model, x, u, start, start_depth, p)
    value = T if objective == "time" else energy
    return ManoeuvreResult(
        t,
        x,
        u,
        tuple(model.input_names),
        float(T),
        objective,
        float(value),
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
        solve_time,
    )


def _resimulate(model, start, end, x, u, T, p):
    """``simulate`` of the held inputs from start.x; the largest scaled deviation from the
    collocation states at the interval boundaries, and from the end trim's steady states."""
    N = len(u)
    h = T / N
    schedule = input_schedule(
        model, u[0], [(k * h, dict(zip(model.input_names, u[k], strict=True))) for k in range(1, N)]
    )
    sim = simulate(model, start.x, T, control=schedule, dt=h / 4, p=p, saturate=False)
    deviation = float(np.max(np.abs(sim.x[::4][: N + 1] - x) / STATE_SCALE))
    steady = list(END_STATES)
    end_deviation = float(np.max(np.abs(sim.x[-1, steady] - end.x[steady]) / STATE_SCALE[steady]))
    return sim, deviation, end_deviation


def _free_inputs(model: GliderModel, start: TrimPoint, end: TrimPoint, inputs) -> tuple[str, ...]:
    if inputs is None:  # what differs, and the pitch and buoyancy actuators (needed to hold the path)
        return tuple(
            n
            for n, a, b in zip(model.input_names, start.u, end.u, strict=True)
            if abs(a - b) > 1e-12 or n in ("net_buoyancy", "movable_mass_x")
        )
    inputs = tuple(inputs)
    for name in inputs:
        model.input_index(name)
    held = [
        n
        for n in model.input_names
        if n not in inputs and abs(start.u[model.input_index(n)] - end.u[model.input_index(n)]) > 1e-12
    ]
    if held:
        raise ManoeuvreError(
            f"inputs {held} differ between the start and end trims, so they must be among the "
            f"free inputs, got inputs={list(inputs)}"
        )
    return inputs


def _pinned_end_states(model: GliderModel, start: TrimPoint, end: TrimPoint, free, p) -> list[int]:
    """The steady states (of ``END_STATES``) that the NLP fixes at the end trim's values: those the free
    inputs can move, and those that differ between the trims.

    Reach is structural, through the linearisations at both trims (scaled by ``STATE_SCALE`` and the input
    ranges): a state no free input reaches and that is equal at both trims stays at that value all along,
    as the lateral states of a symmetric glider do in a longitudinal manoeuvre. Fixing such a state at the
    end too would repeat what the collocation equations already imply and make their Jacobian
    rank-deficient (a singular KKT matrix for IPOPT). The re-simulation still checks every steady state.
    """
    lo, hi = model.input_bounds(p)
    columns = [model.input_index(name) for name in free]
    reached = np.zeros(12, dtype=bool)
    for trim in (start, end):
        A, B = full_jacobians(model, trim.x, trim.u, p)
        A = np.abs(A) * STATE_SCALE[None, :] / STATE_SCALE[:, None]
        B = np.abs(B[:, columns]) * ((hi - lo)[columns] / 2)[None, :] / STATE_SCALE[:, None]
        tol = 1e-12 * max(A.max(), B.max(initial=0.0))
        seen = B.max(axis=1, initial=0.0) > tol
        while True:  # close under x_i' depends on x_j
            grown = seen | (A[:, seen].max(axis=1, initial=0.0) > tol)
            if np.array_equal(grown, seen):
                break
            seen = grown
        reached |= seen
    differ = np.abs(end.x - start.x) > 1e-12 * STATE_SCALE
    return [i for i in END_STATES if reached[i] or differ[i]]


class _Collocation:
    """The collocation NLP of one (model, p, N, degree, substeps, objective, free inputs,
    rate-limited inputs), built once and re-solved for new trims, rates and durations.

    Unknowns w = [X (scaled states at the collocation points), U (scaled held inputs), T,
    (energy: the pumped-lighter amounts)]. In element time tau in [0, 1] the implicit form is
    linear in the state derivative, so each point's residual is
    q(z) = [x'_kin ; M_acc x'_nu] + (T/K) f_impl(x, 0, u) with z = (x, x', u, T) linear in w.
    Its Jacobian and Lagrangian Hessian are those of one point, mapped over all points and placed
    block by block (exact, and orders of magnitude cheaper to build and evaluate than
    differentiating the whole graph); the few remaining constraints are linear.
    """

    def __init__(self, model: GliderModel, p, N, degree, substeps, objective, free, rated):
        tau, c = _radau(degree)
        n_u = len(model.input_names)
        K = N * substeps  # collocation elements
        M = K * degree  # collocation points
        self.model, self.N, self.degree, self.substeps, self.objective = model, N, degree, substeps, objective
        self.free, self.rated, self.p, self.tau = free, rated, p, tau
        lo, hi = model.input_bounds(p)
        self.u_lo, self.u_hi = lo, hi
        self.u_scale = u_scale = np.maximum(hi - lo, 1e-9) / 2
        n_x, n_uu = 12 * (M + 1), n_u * N
        n_w = n_x + n_uu + 1 + (N if objective == "energy" else 0)
        self.n_w, self.n_x, self.n_uu = n_w, n_x, n_uu
        i_x = lambda col, row: col * 12 + row  # noqa: E731  (index of X[row, col] in w)
        i_u = lambda k, row: n_x + k * n_u + row  # noqa: E731
        i_T = n_x + n_uu
        # z_i = P_i w for every point, stacked: z = [x (12), x' (12), u (n_u), T]
        n_z = 24 + n_u + 1
        rows: list[int] = []
        cols: list[int] = []
        vals: list[float] = []

        def add(entries: list[tuple[int, int, float]]) -> None:
            for row, col, value in entries:
                rows.append(row)
                cols.append(col)
                vals.append(value)

        for e in range(K):
            for j in range(1, degree + 1):
                base = (e * degree + j - 1) * n_z
                for r in range(12):
                    entries = [(base + r, i_x(e * degree + j, r), STATE_SCALE[r])]
                    entries += [
                        (base + 12 + r, i_x(e * degree + q_, r), c[q_, j] * STATE_SCALE[r])
                        for q_ in range(degree + 1)
                        if c[q_, j] != 0.0
                    ]
                    add(entries)
                add([(base + 24 + r, i_u(e // substeps, r), u_scale[r]) for r in range(n_u)])
                add([(base + n_z - 1, i_T, 1.0)])
        P = ca.DM.triplet(rows, cols, ca.DM(vals), M * n_z, n_w)
        z = ca.SX.sym("z", n_z)
        x, xs, u, T = z[0:12], z[12:24], z[24 : 24 + n_u], z[-1]
        base_model = sx_model(model)
        acc = base_model.M_acc(x, u, ca.DM(p))
        q = ca.vertcat(xs[0:6], acc @ xs[6:12]) + (T / K) * base_model.f_impl(x, ca.DM.zeros(12), u, ca.DM(p))
        lam = ca.SX.sym("lam", 12)
        point = ca.Function("point", [z], [q])
        point_jac = ca.Function("point_jac", [z], [ca.jacobian(q, z)])
        point_hess = ca.Function("point_hess", [z, lam], [ca.hessian(ca.dot(lam, q), z)[0]])
        # the NLP in MX: collocation through the mapped point functions, the rest linear
        w = ca.MX.sym("w", n_w)
        par = ca.MX.sym("par", len(rated) + 1)  # rates [SI/s], start depth [m]
        self.u_start = ca.MX.sym("u_start", n_u)
        Zs = ca.reshape(P @ w, n_z, M)
        g_col = ca.vec(point.map(M)(Zs))
        X = ca.reshape(w[0:n_x], 12, M + 1) * ca.repmat(ca.DM(STATE_SCALE), 1, M + 1)
        U = ca.reshape(w[n_x : n_x + n_uu], n_u, N) * ca.repmat(ca.DM(u_scale), 1, N)
        Tw = w[i_T]
        h = Tw / N
        slope = math.tan(model.value("max_angle_of_attack", p))
        rest = [X[8, 1:] - slope * X[6, 1:], X[8, 1:] + slope * X[6, 1:]]  # <= 0, >= 0
        steps = U - ca.horzcat(self.u_start, U[:, :-1])
        for r_, name in enumerate(rated):
            i = model.input_index(name)
            rest += [steps[i, :] - par[r_] * h, steps[i, :] + par[r_] * h]  # <= 0, >= 0
        smooth = SMOOTHING * ca.sumsqr(steps / ca.repmat(ca.DM(u_scale), 1, N)) / N
        if objective == "time":
            f = Tw / 60.0 + smooth
        else:
            k = model.input_index("net_buoyancy")
            lighter = w[i_T + 1 :].T
            rest.append(lighter + steps[k, :] / u_scale[k])  # >= 0
            depth = par[-1] + X[2, 0 : M : degree * substeps]
            f = ca.sum2(depth * lighter) / 50.0 + smooth  # pump work over half the range at 50 m
        g_rest = ca.vertcat(*[ca.vec(r_) for r_ in rest])
        self.n_col, self.n_rest = g_col.shape[0], g_rest.shape[0]
        g = ca.vertcat(g_col, g_rest)
        params = ca.vertcat(par, self.u_start)
        # exact derivatives, block by block
        J_blocks = ca.horzsplit(point_jac.map(M)(Zs), n_z)
        J_col = ca.diagcat(*J_blocks) @ P
        J = ca.vertcat(J_col, ca.jacobian(g_rest, w))
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.shape[0])
        H_blocks = ca.horzsplit(point_hess.map(M)(Zs, ca.reshape(lam_g[0 : self.n_col], 12, M)), n_z)
        H_col = P.T @ ca.diagcat(*H_blocks) @ P
        H_rest = ca.hessian(lam_f * f + ca.dot(lam_g[self.n_col :], g_rest), w)[0]
        hess = ca.Function(
            "hess_lag",
            [w, params, lam_f, lam_g],
            [ca.triu(H_col + H_rest)],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        )
        jac = ca.Function("jac_g", [w, params], [g, J], ["x", "p"], ["g", "jac_g_x"])
        self.solver = ca.nlpsol(
            "manoeuvre",
            "ipopt",
            {"x": w, "p": params, "f": f, "g": g},
            {
                "print_time": False,
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "ipopt.max_iter": MAX_ITERATIONS,
                "ipopt.tol": 1e-9,
                "hess_lag": hess,
                "jac_g": jac,
                "ipopt.mumps_pivot_order": 5,
                "ipopt.mumps_permuting_scaling": 0,
                "ipopt.bound_relax_factor": 0.0,
            },
        )
        # METIS ordering: 2-4x faster here than AMF. No maximum-transversal permutation and scaling (MUMPS's
        # automatic default): with it the factorisation misjudged the inertia of these KKT matrices (a few
        # negative eigenvalues too many, solves with residual ratios of 1e20) from some initial guesses, and
        # IPOPT's inertia correction went astray (MUMPS still scales each matrix, and the unknowns are scaled by
        # STATE_SCALE and u_scale). Bounds and inequalities hold exactly, not relaxed by IPOPT's default 1e-8
        # (1e-6 of a sliding-mass step, in metres).
        # constraint bounds: collocation = 0, then the pairs (<= 0, >= 0) and the energy slack (>= 0)
        lbg, ubg = [np.zeros(self.n_col)], [np.zeros(self.n_col)]
        pairs = len(rest) - (1 if objective == "energy" else 0)
        for r_ in range(pairs):
            n = rest[r_].numel()
            lbg.append(np.full(n, -np.inf if r_ % 2 == 0 else 0.0))
            ubg.append(np.full(n, 0.0 if r_ % 2 == 0 else np.inf))
        if objective == "energy":
            lbg.append(np.zeros(N))
            ubg.append(np.full(N, np.inf))
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.M, self.K, self.i_T = M, K, i_T

    def solve(self, start: TrimPoint, end: TrimPoint, rates: list[float], duration, max_duration, depth0):
        model, N, degree, substeps, M = self.model, self.N, self.degree, self.substeps, self.M
        n_u = len(model.input_names)
        x_lo, x_hi = model.state_bounds()
        lbx, ubx = np.full(self.n_w, -np.inf), np.full(self.n_w, np.inf)
        X_lo = np.tile((x_lo / STATE_SCALE)[:, None], (1, M + 1))
        X_hi = np.tile((x_hi / STATE_SCALE)[:, None], (1, M + 1))
        X_lo[2, 1:] = -depth0 / STATE_SCALE[2]  # never above the surface
        X_lo[:, 0] = X_hi[:, 0] = start.x / STATE_SCALE
        steady = _pinned_end_states(model, start, end, self.free, self.p)
        X_lo[steady, -1] = X_hi[steady, -1] = end.x[steady] / STATE_SCALE[steady]
        U_lo = np.tile((self.u_lo / self.u_scale)[:, None], (1, N))
        U_hi = np.tile((self.u_hi / self.u_scale)[:, None], (1, N))
        U_lo[:, -1] = U_hi[:, -1] = end.u / self.u_scale
        for i, name in enumerate(model.input_names):
            if name not in self.free:
                U_lo[i, :] = U_hi[i, :] = start.u[i] / self.u_scale[i]
        lbx[: self.n_x], ubx[: self.n_x] = X_lo.T.ravel(), X_hi.T.ravel()
        lbx[self.n_x : self.i_T], ubx[self.n_x : self.i_T] = U_lo.T.ravel(), U_hi.T.ravel()
        # the shortest ramp [s] of the rate-limited free inputs from their start settings to their end ones
        ramp = max(
            [0.0]
            + [
                abs(end.u[model.input_index(name)] - start.u[model.input_index(name)]) / rate
                for name, rate in zip(self.rated, rates, strict=True)
                if name in self.free
            ]
        )
        if duration is not None:
            lbx[self.i_T] = ubx[self.i_T] = T0 = duration
        else:
            lbx[self.i_T], ubx[self.i_T] = 1e-2, max_duration
            T0 = max(1e-2, min(2.0 * ramp if ramp > 0 else 60.0, max_duration))  # the ramp, as long again to settle
        X0, U0 = self._guess(start, end, T0, ramp)
        w0 = np.zeros(self.n_w)
        w0[: self.n_x] = (X0 / STATE_SCALE[:, None]).T.ravel()
        w0[self.n_x : self.i_T] = (U0 / self.u_scale).ravel()
        w0[self.i_T] = T0
        if self.objective == "energy":
            lbx[self.i_T + 1 :] = 0.0
            k = model.input_index("net_buoyancy")
            w0[self.i_T + 1 :] = np.maximum(0.0, -np.diff(np.append(start.u[k], U0[:, k]))) / self.u_scale[k]
        w0 = np.clip(w0, lbx, ubx)
        params = np.concatenate([rates, [depth0], start.u])
        sol = self.solver(x0=w0, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg, p=params)
        stats = self.solver.stats()
        if not stats["success"]:
            status, iterations = stats.get("return_status"), stats.get("iter_count")
            if status == "Maximum_Iterations_Exceeded":
                raise ManoeuvreError(
                    f"no optimal manoeuvre found within the iteration budget: expected IPOPT to converge in at most "
                    f"{MAX_ITERATIONS} iterations, got {status!r} after {iterations} (objective {self.objective!r}, "
                    f"N={N}, {substeps} elements per interval)"
                )
            limit = max_duration if duration is None else duration
            raise ManoeuvreError(
                f"no optimal manoeuvre found: IPOPT returned {status!r} after {iterations} iterations (is the end "
                f"motion reachable within {limit:g} s under the rate limits?)"
            )
        w = np.array(sol["x"]).ravel()
        X = w[: self.n_x].reshape(M + 1, 12).T * STATE_SCALE[:, None]
        U = w[self.n_x : self.i_T].reshape(N, n_u).T * self.u_scale[:, None]
        return X[:, :: degree * substeps].T, U.T, float(w[self.i_T]), stats

    def _guess(self, start: TrimPoint, end: TrimPoint, T: float, ramp: float) -> tuple[np.ndarray, np.ndarray]:
        """First guess of the states at the collocation points (12 x M+1) [SI] and of the held inputs (N x m).

        The inputs ramp together from the start trim's settings to the end trim's over ``ramp`` [s] (at least
        one interval), so no faster than the rate limits allow, then hold; the states are ``simulate`` of those
        inputs from start.x, so the guess nearly satisfies the collocation equations and lies close to the end
        trim. A blend of the two motions only when the simulation fails.
        """
        model, N, K = self.model, self.N, self.K
        h = T / N
        s = np.clip(np.arange(1, N + 1) * h / max(ramp, h), 0.0, 1.0)
        U = (1 - s)[:, None] * start.u[None, :] + s[:, None] * end.u[None, :]
        t = np.append(0.0, (np.arange(K)[:, None] + self.tau[None, 1:]).ravel() * (T / K))
        try:
            schedule = input_schedule(
                model, U[0], [(k * h, dict(zip(model.input_names, U[k], strict=True))) for k in range(1, N)]
            )
            sim = simulate(model, start.x, T, control=schedule, dt=h / (4 * self.substeps), p=self.p, saturate=False)
            X = np.array([np.interp(t, sim.t, sim.x[:, r]) for r in range(12)])
        except SimulationError:
            blend = t / T
            X = (1 - blend)[None, :] * start.x[:, None] + blend[None, :] * end.x[:, None]
            X[0:3] = 0.0
        return X, U


def _solve(model, start, end, objective, N, rates, degree, substeps, duration, max_duration, start_depth, free, p):
    rated = tuple(sorted(rates))
    key = ("manoeuvre", p.tobytes(), N, degree, substeps, objective, tuple(free), rated, MAX_ITERATIONS)
    cache = model.cache.setdefault("manoeuvres", {})
    if key not in cache:
        if len(cache) > 8:
            cache.clear()
        cache[key] = _Collocation(model, p, N, degree, substeps, objective, free, rated)
    return cache[key].solve(start, end, [rates[n] for n in rated], duration, max_duration, start_depth)
