"""Design optimisation over a whole mission: one NLP with every mission point trimmed inside it.

The problem (unknowns, trim equalities, limits, constraint rows) is
:mod:`glider_casadi.design.problem`; its start (a design that flies the mission, and its trims)
:mod:`glider_casadi.design.start`. Here it is solved: IPOPT with exact derivatives (first its
limited-memory Hessian), phase 1 for an infeasible start; the design entries of the optimum are
projected into their box and every mission point's trim equations re-solved there (Newton), and
the result re-verified point by point (trim residual, limits, eigenvalues and margins by the
ordinary linearisation) before it is returned, with the active bounds (the solver's internal
limits included) and the sensitivities that are meaningful.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from glider_casadi.design.mission import MissionPoint, parse_mission
from glider_casadi.design.nlp import polish_trims as _polish
from glider_casadi.design.nlp import solve, solver
from glider_casadi.design.nlp import verify_points as _verify
from glider_casadi.design.problem import (
    CACHE_SIZE,
    LATERAL_ROWS,
    Constraint,
    DesignProblem,
    Objective,
    PointMetrics,
    design_problem,
    parse_constraints,
    parse_objective,
)
from glider_casadi.design.robust import RobustDesignResult, optimize_robust
from glider_casadi.design.start import Start, check_design_bounds, find_start, start_trims
from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import DesignInfeasibleError, GliderError, ModelError, TrimFailedError
from glider_casadi.io import json_ready
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import TrimPoint
from glider_casadi.trim.point import steady_variables

__all__ = [
    "Constraint",
    "DesignResult",
    "Objective",
    "PointMetrics",
    "check_design_bounds",
    "design_problem",
    "optimize_design",
    "optimize_problem",
    "parse_mission",
    "parse_objective",
    "start_trims",
]

FEASIBILITY_TOL = 1e-6  # scaled constraint violation accepted as feasible
ACTIVE_TOL = 1e-6  # relative distance to a bound counted as active
EFFECT_TOL = 1e-12  # |d [f; g] / d design| [scaled rows per SI unit] below which a design variable has no effect
LATERAL_TOL = 1e-9  # |d lateral rows / dp| [scaled rows per SI unit] above which a glide's structure changes
# IPOPT ends an unbounded problem so: steps that blow up, or iterates that run away
UNBOUNDED_STATUSES = ("Error_In_Step_Computation", "Diverging_Iterates")


@dataclass(frozen=True)
class DesignResult:
    """Result of :func:`optimize_design`.

    design: optimal values by dotted name [SI], each within its bounds; p: the full parameter
    vector; objective: its description; objective_value and baseline_value (the starting
    design's, same mission and constraints: the baseline p, or the design the start search
    found when the baseline cannot fly the mission, see start_search); baseline_feasible (the
    starting design meets the constraints); trims: the re-verified TrimPoints of every mission
    point at exactly ``p``; metrics: per point, every metric the objective and constraints use
    plus the verified max_real_eigenvalue [1/s] (and G_H, G_V at glides); active: bounds and
    constraints at their limit (name -> "lower"/"upper"), the solver's internal limits on the
    steady variables as e.g. "sideslip[2] (internal limit)"; multipliers: IPOPT multipliers of the
    constraints and bounds [objective units per constraint unit, scaled]; sensitivities:
    d objective_value / d parameter for every model parameter not designed whose perturbation
    keeps the problem's structure [objective unit per SI unit]; invalid_sensitivities: the other
    parameters, each with the reason no number is given; phase1: what the feasibility phase did
    (None when the start was feasible); status, iterations, solve_time_s; mission; start_search:
    what the start search did (None when the baseline flies the mission).
    """

    design: dict[str, float]
    p: np.ndarray
    objective: str
    objective_value: float
    baseline_value: float
    baseline_feasible: bool
    trims: tuple[TrimPoint, ...]
    metrics: tuple[dict[str, float], ...]
    active: dict[str, str]
    multipliers: dict[str, float]
    sensitivities: dict[str, float]
    phase1: dict[str, Any] | None
    status: str
    iterations: int
    solve_time_s: float
    mission: tuple[MissionPoint, ...] = field(default=(), repr=False)
    invalid_sensitivities: dict[str, str] = field(default_factory=dict)
    start_search: dict[str, Any] | None = None

    def __repr__(self) -> str:
        """One line: the optimal design, objective and active limits (no parameter vector)."""
        values = ", ".join(f"{name}={value:.4g}" for name, value in self.design.items())
        return (
            f"DesignResult({self.objective}: {self.objective_value:.6g} (baseline {self.baseline_value:.6g}); "
            f"{values}; {len(self.trims)} mission points; active {self.active}; IPOPT {self.status}, "
            f"{self.iterations} iterations)"
        )

    def to_json(self) -> str:
        """The result as JSON text (trims as :meth:`TrimPoint.to_json`)."""
        out = {
            "design": self.design,
            "objective": self.objective,
            "objective_value": self.objective_value,
            "baseline_value": self.baseline_value,
            "baseline_feasible": self.baseline_feasible,
            "mission": [pt.describe() for pt in self.mission],
            "trims": [t.to_json() for t in self.trims],
            "metrics": list(self.metrics),
            "active": self.active,
            "multipliers": self.multipliers,
            "sensitivities": self.sensitivities,
            "invalid_sensitivities": self.invalid_sensitivities,
            "phase1": self.phase1,
            "start_search": self.start_search,
            "status": self.status,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
        }
        return json.dumps(json_ready(out), indent=2, allow_nan=False)


# ---------------------------------------------------------------------- entry points
@synchronized
def optimize_design(
    model: GliderModel,
    *,
    design: dict[str, tuple[float, float]],
    mission: list[dict],
    objective: Objective,
    constraints: Sequence[Constraint] = (),
    p: np.ndarray | None = None,
    scenarios: Sequence[Any] | Mapping[str, Any] | None = None,
    scenario_objective: str = "mean",
) -> DesignResult | RobustDesignResult:
    """Optimise design parameters over a mission of glides and spirals (one NLP, exact derivatives).

    ``design``: {dotted parameter: (lower, upper)} [SI]. ``mission``: list of operating points
    ``{"kind": "glide" | "spiral", "flight_path_angle": rad, "speed": m/s, <input>: value,
    "free": [inputs], "weight": w}``; each point's free controls (net buoyancy and a pitch input
    unless held, plus ``free``) are trimmed inside the NLP. ``objective``: ("max" | "min", metric)
    for the weighted mission mean of a smooth registry metric, or ("max" | "min", f) / f with
    ``f(points) -> CasADi scalar`` where ``points[k][metric]`` is point k's expression.
    ``constraints``: (metric, lower, upper) at every point where the metric is defined, or
    (metric, lower, upper, point_index); ``lower``/``upper`` may be None. Besides smooth metrics:
    ``("max_real_eigenvalue", None, -sigma)`` (Routh-Hurwitz of the shifted reduced model) and
    ``G_H``, ``G_V`` (glides). Actuator ranges and max_angle_of_attack always hold.
    The optimisation starts from the baseline ``p``, or when that cannot fly every mission point,
    from the first of the box centre and a few space-filling designs that can. An infeasible
    start is first made feasible (phase 1: least total relaxation of the user constraints); if
    none exists, :class:`DesignInfeasibleError` names the blocking constraint. The optimum's
    design lies within its bounds exactly; its trims are re-solved and verified there.

    ``scenarios``: robust design over model variants (a list, or a dict label -> scenario, each
    ``{dotted parameter: value}`` changing ``p`` or a full parameter vector; e.g.
    :func:`glider_casadi.design.robust.paper_band`): one NLP with the mission trimmed and every
    constraint imposed in every scenario, the design shared; ``scenario_objective`` "mean" (of
    the scenarios' mission objectives) or "worst-case" (the least favourable scenario's, by its
    epigraph). Returns a :class:`~glider_casadi.design.robust.RobustDesignResult`, every
    scenario's trims re-verified at the optimum; no start search, phase 1 or sensitivities (the
    starting design must fly the mission in every scenario).

    Raises ModelError (malformed request, a design variable without effect),
    DesignInfeasibleError (no starting design flies the mission, or none meets the
    constraints), TrimFailedError (IPOPT failed, e.g. on an unbounded objective, or the optimum
    failed re-verification).
    """
    p0 = model.check_p(p)
    check_design_bounds(model, design, p0)
    points = parse_mission(model, mission)
    log.info("optimize_design: %d design variables over %d mission points (one NLP, IPOPT)", len(design), len(points))
    if scenarios is not None:
        return optimize_robust(model, design, points, objective, constraints, scenarios, scenario_objective, p0)
    problem = design_problem(model, design, points, objective, constraints)
    return optimize_problem(problem, design, points, constraints, find_start(model, design, points, p0))


log = logging.getLogger("glider_casadi")


def optimize_problem(
    problem: DesignProblem,
    design: dict,
    points: tuple[MissionPoint, ...],
    constraints: Sequence[Constraint],
    start: Start,
    secondary_bounds: tuple[float, float] | None = None,
    warm: np.ndarray | None = None,
) -> DesignResult:
    """Solve a built problem for a request of its structure (design bounds, mission points and
    constraints with their values) from ``start`` (a design flying the mission, and its trims),
    or from ``warm``, a previous optimum."""
    t0 = time.perf_counter()
    model, nd = problem.model, len(problem.index)
    parsed = parse_constraints(constraints, len(points))
    p0 = start.p
    lbz, ubz, internal = problem.box_bounds(points, design)
    z_start = np.clip(np.concatenate([p0[problem.index]] + [steady_variables(t) for t in start.trims]), lbz, ubz)
    q = np.concatenate([p0, problem.constraint_values(parsed)])
    baseline = float(problem.metric_fn(z_start, p0))
    obj_scale = max(abs(baseline), 1e-9)
    par = np.concatenate([q, [obj_scale]])
    lbg, ubg = problem.row_bounds(points, parsed, secondary_bounds)
    violation = _violation(problem, z_start, q, lbg, ubg)
    baseline_feasible = bool(violation.max(initial=0) <= FEASIBILITY_TOL)
    phase1 = None
    z0 = z_start if warm is None else np.clip(warm, lbz, ubz)
    if warm is None:
        _check_effects(problem, z_start, par, lbz, ubz)
        if not baseline_feasible:
            z0, phase1 = _phase1(problem, z0, lbz, ubz, lbg, ubg, par, violation)
    sol, stats = solve(problem, "optimal", x0=z0, lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg, p=par)
    status = stats.get("return_status", "unknown")
    z_ipopt = np.array(sol["x"]).ravel()
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        message = (
            f"IPOPT did not solve the design problem: status {status} after {stats.get('iter_count', 0)} iterations"
        )
        if status == "Infeasible_Problem_Detected":
            raise DesignInfeasibleError(message)
        if status in UNBOUNDED_STATUSES:
            message += _unbounded_hint(problem, z_ipopt, p0, baseline, design)
        last = {n: float(z_ipopt[k]) for k, n in enumerate(problem.names)}
        raise TrimFailedError(message, status=status, last_iterate=last)
    lam_g = np.array(sol["lam_g"]).ravel()
    lam_x = np.array(sol["lam_x"]).ravel()
    z = _polish(problem, z_ipopt, lbz, ubz, lbg, q)  # the design projected into its box, the trims re-solved
    p_opt = p0.copy()
    p_opt[problem.index] = z[:nd]
    value = float(problem.metric_fn(z, p0))
    trims, metrics = _verify(problem, points, parsed, z, p_opt, t0)
    grad = np.array(problem.function("sensitivity")(z, par, lam_g)).ravel()
    sign = -1.0 if problem.sense == "max" else 1.0
    invalid = invalid_sensitivities(problem, z, p_opt, p0)
    sensitivities = {
        n: float(grad[i] * obj_scale / sign)
        for i, n in enumerate(model.param_names)
        if i not in problem.index and n not in invalid
    }
    active, multipliers = _active(problem, design, internal, z, lam_g, lam_x, lbz, ubz, lbg, ubg, q)
    return DesignResult(
        {n: float(z[k]) for k, n in enumerate(problem.names)},
        p_opt,
        problem.description,
        value,
        baseline,
        baseline_feasible,
        tuple(trims),
        tuple(metrics),
        active,
        multipliers,
        sensitivities,
        phase1,
        status,
        int(stats.get("iter_count", 0)),
        time.perf_counter() - t0,
        points,
        invalid_sensitivities=invalid,
        start_search=start.search,
    )


# ---------------------------------------------------------------------- steps
def _violation(problem: DesignProblem, z: np.ndarray, q: np.ndarray, lbg, ubg) -> np.ndarray:
    g = np.array(problem.g_fn(z, q)).ravel()
    return np.maximum(lbg - g, 0) + np.maximum(g - ubg, 0)


def _check_effects(problem: DesignProblem, z_start, par, lbz, ubz) -> None:
    """Refuse a design variable whose column of d [objective; rows] / d design vanishes at the
    start and at two more designs of the box (the start's steady motions): it has no effect
    there (e.g. a lateral parameter at wings-level glides), so its optimum would be arbitrary.
    (The derivatives are those of the NLP's own solver, built with it.)"""
    nd = len(problem.index)
    nlp = solver(problem, "optimal", (), "limited-memory")
    grad_f, jac_g = nlp.get_function("nlp_grad_f"), nlp.get_function("nlp_jac_g")
    used = np.zeros(nd, bool)
    for u in (None, 0.25, 0.75):
        z = z_start.copy()
        if u is not None:
            z[:nd] = lbz[:nd] + u * (ubz[:nd] - lbz[:nd])
        jac = np.vstack([np.array(grad_f(z, par)[1]).ravel()[:nd], np.array(jac_g(z, par)[1].full())[:, :nd]])
        used |= np.any(np.isfinite(jac) & (np.abs(jac) > EFFECT_TOL), axis=0)
    for k, name in enumerate(problem.names):
        if not used[k]:
            raise ModelError(
                f"design variable {name} has no effect on this problem: the objective, the constraints and the "
                f"trim equations of the mission do not change with it (zero derivatives across the box at the "
                f"start's steady motions); drop it from the design"
            )


def _phase1(problem: DesignProblem, z0, lbz, ubz, lbg, ubg, par, violation):
    """Least total relaxation of the user constraints violated at the start (the others stay
    hard: they hold at the start, and relaxing them only makes the problem degenerate); the
    relaxed point starts the optimisation."""
    user = np.where(problem.user & (violation > FEASIBILITY_TOL))[0]
    s0 = violation[user] + 1e-3
    n = len(lbg)
    lo = np.concatenate([lbg, np.full(n, -np.inf)])  # g + s >= lbg and g - s <= ubg
    hi = np.concatenate([np.full(n, np.inf), ubg])
    sol, stats = solve(
        problem,
        "phase1",
        tuple(int(i) for i in user),
        x0=np.concatenate([z0, s0]),
        lbx=np.concatenate([lbz, np.zeros(len(user))]),
        ubx=np.concatenate([ubz, np.full(len(user), np.inf)]),
        lbg=lo,
        ubg=hi,
        p=par,
    )
    status = stats.get("return_status", "unknown")
    x = np.array(sol["x"]).ravel()
    z, s = x[: len(z0)], x[len(z0) :]
    worst = int(np.argmax(s)) if s.size else 0
    info = {
        "status": status,
        "total_relaxation": float(s.sum()),
        "start_violation": {problem.labels[i]: float(violation[i]) for i in user if violation[i] > FEASIBILITY_TOL},
    }
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level") or s.sum() > FEASIBILITY_TOL * max(1, len(s)):
        blocking = problem.labels[user[worst]] if s.size else "the trims"
        raise DesignInfeasibleError(
            f"no design within the bounds meets the constraints: phase 1 ({status}) leaves a total relaxation of "
            f"{s.sum():.3g} (scaled), the largest on {blocking} ({s[worst] if s.size else 0:.3g}); relax that "
            f"constraint or widen the design bounds"
        )
    return z, info


def _unbounded_hint(problem: DesignProblem, z, p0, baseline: float, design: dict) -> str:
    """Why IPOPT's steps blew up when the objective grows without bound, and what to bound."""
    try:
        value = f"{float(problem.metric_fn(z, p0)):.6g}"
    except RuntimeError:
        value = "not evaluable"
    at_bound = [
        n
        for k, n in enumerate(problem.names)
        if min(abs(z[k] - design[n][0]), abs(z[k] - design[n][1])) <= ACTIVE_TOL * (design[n][1] - design[n][0])
    ]
    if problem.metric is not None:
        bound = "None, UPPER" if problem.sense == "max" else "LOWER, None"
        what = f"a constraint ({problem.metric!r}, {bound})"
    else:
        what = "constraints on the metrics the objective combines"
    box = f" (the last iterate sits on the bounds of {', '.join(at_bound)})" if at_bound else ""
    return (
        f": the objective ({problem.description}) may be unbounded within the design box and the constraints "
        f"(from {baseline:.6g} at the start to {value} at the last iterate, design "
        f"{ {n: float(z[k]) for k, n in enumerate(problem.names)} }); bound it with {what}, narrow the design "
        f"bounds{box}, or hold the free controls that let it run away"
    )


def invalid_sensitivities(
    problem: DesignProblem, z: np.ndarray, p_opt: np.ndarray, p_start: np.ndarray
) -> dict[str, str]:
    """Undesigned parameters whose perturbation changes the problem's structure, so that no
    derivative of the optimum exists: those that unbalance the lateral rows of F (sway, roll,
    yaw) at a wings-level glide of the optimum (the NLP imposes only its longitudinal rows; the
    perturbed vehicle has no wings-level glide), and those a small perturbation of which alone
    makes the vehicle invalid either way (one off-diagonal entry of a symmetric inertia; checked
    at the starting design ``p_start``). Parameter name -> reason."""
    model = problem.model
    out: dict[str, str] = {}
    glides = [k for k, pt in enumerate(problem.points) if pt.kind == "glide"]
    undesigned = [i for i in range(len(model.param_names)) if i not in problem.index]
    if glides:
        jac = np.abs(np.array(problem.function("lateral")(z, p_opt).full()))
        for i in undesigned:
            rows = np.nonzero(jac[:, i] > LATERAL_TOL)[0]
            if rows.size:
                k = glides[int(rows[0]) // len(LATERAL_ROWS)]
                out[model.param_names[i]] = (
                    f"perturbing it unbalances the lateral force rows (sway, roll, yaw) of the wings-level glide at "
                    f"mission point {k}, which the optimisation does not impose: the perturbed vehicle flies no "
                    f"wings-level glide there"
                )
    for name, reason in _unperturbable(model, p_start).items():
        if model.param_index(name) in undesigned:
            out.setdefault(name, reason)
    return out


def _unperturbable(model: GliderModel, p: np.ndarray) -> dict[str, str]:
    """Parameters a small perturbation of which alone gives an invalid vehicle either way
    (cached on the model per p: about 90 vehicle validations)."""
    cache = model.cache.setdefault("design_unperturbable", OrderedDict())
    key = p.tobytes()
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    out = {}
    for i, name in enumerate(model.param_names):
        step = 1e-6 * max(abs(p[i]), 1e-3)
        errors = []
        for sign in (1.0, -1.0):
            perturbed = p.copy()
            perturbed[i] += sign * step
            try:
                with_parameters(model.vehicle, perturbed)
            except GliderError as exc:
                errors.append(str(exc))
            if not errors:
                break  # (valid one way: the derivative holds that way, as at taper 1)
        if len(errors) == 2:
            out[name] = f"perturbing it alone (by +-{step:.3g}) gives an invalid vehicle either way: {errors[0]}"
    cache[key] = out
    while len(cache) > CACHE_SIZE:
        cache.popitem(last=False)
    return out


def _active(problem: DesignProblem, design, internal, z, lam_g, lam_x, lbz, ubz, lbg, ubg, q):
    """Bounds and constraints at their limits (the internal limits of the steady variables
    included), and the multipliers by label."""
    active, multipliers = {}, {}
    for k, name in enumerate(problem.names):
        lo, hi = design[name]
        tol = ACTIVE_TOL * (hi - lo)
        if z[k] - lo <= tol:
            active[name] = "lower"
        elif hi - z[k] <= tol:
            active[name] = "upper"
        multipliers[name] = float(lam_x[k])
    for i, label in internal:
        tol = ACTIVE_TOL * (ubz[i] - lbz[i])
        side = "lower" if z[i] - lbz[i] <= tol else "upper" if ubz[i] - z[i] <= tol else None
        if side is not None:
            active[label] = side
            multipliers[label] = float(lam_x[i])
    g = np.array(problem.g_fn(z, q)).ravel()
    for i, label in enumerate(problem.labels):
        if lbg[i] == ubg[i] and not problem.user[i]:
            continue  # trim equalities
        multipliers[label] = multipliers.get(label, 0.0) + float(lam_g[i])
        scale = max(1.0, abs(g[i]))
        if math.isfinite(lbg[i]) and g[i] - lbg[i] <= 1e-6 * scale and lam_g[i] < 0:
            # a stability constraint max_real_eigenvalue <= -sigma enters as Routh conditions >= 0:
            # a condition at its lower bound is the user's upper bound on the eigenvalue reached
            active[label] = "upper" if label.startswith("max_real_eigenvalue") else "lower"
        elif math.isfinite(ubg[i]) and ubg[i] - g[i] <= 1e-6 * scale and lam_g[i] > 0:
            active[label] = "upper"
    return active, multipliers
