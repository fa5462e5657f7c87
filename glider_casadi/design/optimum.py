"""Design optimisation over a whole mission: one NLP with every mission point trimmed inside it.

Unknowns: the design parameters and, per mission point, its steady motion w = [V, alpha, beta,
phi, theta, Omega, u]. Equalities: the trim equations F = 0 of every point (scaled), and its
flight-path angle where given. Inequalities: the actuator ranges and the angle-of-attack limit
of the vehicle (always), and the user's constraints on registry metrics (smooth CasADi
expressions), stability (Routh-Hurwitz, :mod:`glider_casadi.design.mission`) and G_H, G_V.
IPOPT with exact derivatives; the optimum is re-verified point by point (trim residual, limits,
eigenvalues and margins by the ordinary linearisation) before it is returned.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeAlias

import casadi as ca
import numpy as np

from glider_casadi.design.metrics import get_metric, point_symbols, smooth_metric_function
from glider_casadi.design.mission import MissionPoint, margin_expressions, parse_mission, stability_conditions
from glider_casadi.dynamics import LIMIT_PARAMETERS, GliderModel, synchronized
from glider_casadi.errors import DesignInfeasibleError, GliderError, ModelError, TrimFailedError
from glider_casadi.io import json_ready
from glider_casadi.parameters import with_parameters
from glider_casadi.stability import stability_margins
from glider_casadi.trim import ANGLE_MAX, BETA_MAX, SPEED_BOUNDS, YAW_RATE_MAX, TrimPoint, sink_rate_of, steady_state
from glider_casadi.trim.glide import solve_steady_glide
from glider_casadi.trim.point import steady_variables
from glider_casadi.trim.spiral import solve_steady_spiral
from glider_casadi.trim.verify import verified_trim

SPECIAL = ("max_real_eigenvalue", "G_H", "G_V")
FEASIBILITY_TOL = 1e-6  # scaled constraint violation accepted as feasible
ACTIVE_TOL = 1e-6  # relative distance to a bound counted as active
# an objective: ("max" | "min", metric name or f), or f alone (minimised), with
# f(points) -> CasADi scalar where points[k][metric] is mission point k's expression
Objective: TypeAlias = tuple[str, str | Callable[..., Any]] | Callable[..., Any]
# a constraint: (metric, lower, upper) or (metric, lower, upper, point_index); a bound may be None
Constraint: TypeAlias = tuple[Any, ...]
IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "print_time": False,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-10,
    "ipopt.constr_viol_tol": 1e-10,
    "ipopt.max_iter": 1000,
}

# IPOPT iterations with the limited-memory Hessian before the exact one takes over (L-BFGS
# converges in 20-60 iterations on the missions here, or crawls)
LIMITED_MEMORY_ITERATIONS = 200


@dataclass(frozen=True)
class DesignResult:
    """Result of :func:`optimize_design`.

    design: optimal values by dotted name [SI]; p: the full parameter vector; objective: its
    description; objective_value and baseline_value (the starting design's, same mission and
    constraints); baseline_feasible; trims: the re-verified TrimPoints of every mission point;
    metrics: per point, every metric the objective and constraints use plus the verified
    max_real_eigenvalue [1/s] (and G_H, G_V at glides); active: bounds and constraints at their
    limit (name -> "lower"/"upper"); multipliers: IPOPT multipliers of the constraints and design
    bounds [objective units per constraint unit, scaled]; sensitivities: d objective_value /
    d parameter for every model parameter not designed [objective unit per SI unit]; phase1:
    what the feasibility phase did (None when the start was feasible); status, iterations,
    solve_time_s.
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
            "phase1": self.phase1,
            "status": self.status,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
        }
        return json.dumps(json_ready(out), indent=2, allow_nan=False)


@dataclass(frozen=True)
class _Row:
    """One block of NLP constraint rows: label, expression, bounds (scaled), point index."""

    label: str
    expr: Any
    lower: np.ndarray
    upper: np.ndarray
    point: int | None
    user: bool  # a user constraint (phase 1 may relax it)


class PointMetrics:
    """Smooth metric expressions of one mission point, by name (for objective callables)."""

    def __init__(self, model: GliderModel, point: MissionPoint, w, p):
        self._symbols = point_symbols(model, w, p)
        self.point = point

    def __getitem__(self, name: str):
        metric = get_metric(name)
        expression = metric.expression
        if expression is None:
            raise ModelError(f"metric {name!r} is not a smooth expression; smooth ones can enter an optimisation")
        if self.point.kind not in metric.kinds:
            raise ModelError(
                f"metric {name!r} is defined for {metric.kinds}, not at the {self.point.kind} {self.point.name}"
            )
        return expression(self._symbols)


def parse_objective(objective: Objective) -> tuple[str, str | None, Callable[..., Any] | None, str]:
    """(sense, metric name or None, callable or None, description)."""
    if callable(objective):
        return "min", None, objective, getattr(objective, "__name__", "callable")
    if isinstance(objective, (tuple, list)) and len(objective) == 2 and objective[0] in ("max", "min"):
        target = objective[1]
        if callable(target):
            return objective[0], None, target, f"{objective[0]} {getattr(target, '__name__', 'callable')}"
        if isinstance(target, str):
            get_metric(target)  # known name
            return objective[0], target, None, f"{objective[0]} weighted mission mean of {target}"
    raise ModelError(f"objective must be ('max' | 'min', metric name or callable) or a callable, got {objective!r}")


def _parse_constraints(constraints, n_points: int):
    out = []
    for c in constraints:
        if not isinstance(c, (tuple, list)) or len(c) not in (3, 4) or not isinstance(c[0], str):
            raise ModelError(
                f"a constraint is (metric, lower, upper) or (metric, lower, upper, point_index), got {c!r}"
            )
        name, lo, hi = c[0], c[1], c[2]
        lo = -math.inf if lo is None else float(lo)
        hi = math.inf if hi is None else float(hi)
        if not lo <= hi or (math.isinf(lo) and math.isinf(hi)):
            raise ModelError(f"constraint {name}: need lower <= upper with at least one finite, got ({c[1]}, {c[2]})")
        index = None
        if len(c) == 4:
            index = int(c[3])
            if not 0 <= index < n_points:
                raise ModelError(f"constraint {name}: point index must be in [0, {n_points}), got {c[3]}")
        if name == "max_real_eigenvalue" and (math.isfinite(lo) or not math.isfinite(hi)):
            raise ModelError('max_real_eigenvalue takes an upper bound only: ("max_real_eigenvalue", None, -sigma)')
        if name not in SPECIAL:
            get_metric(name)
        out.append((name, lo, hi, index))
    return out


def _limit_expressions(model: GliderModel, p_expr, name: str):
    idx = [model.param_index(k) for k in LIMIT_PARAMETERS[name]]
    return (-p_expr[idx[0]], p_expr[idx[0]]) if len(idx) == 1 else (p_expr[idx[0]], p_expr[idx[1]])


class _DesignProblem:
    """The symbolic NLP of one (design, mission, objective, constraints) request."""

    def __init__(
        self, model: GliderModel, design: dict, points: tuple[MissionPoint, ...], objective, constraints, secondary=None
    ):
        self.model, self.points = model, points
        self.names = list(design)
        self.index = [model.param_index(n) for n in self.names]
        nw = 6 + len(model.input_names)
        self.nw = nw
        nd = len(self.index)
        z = ca.SX.sym("z", nd + nw * len(points))
        par = ca.SX.sym("p", len(model.param_names))
        p_expr = ca.SX(par)
        for k, i in enumerate(self.index):
            p_expr[i] = z[k]
        self.z, self.par, self.p_expr = z, par, p_expr
        self.ws = [z[nd + k * nw : nd + (k + 1) * nw] for k in range(len(points))]
        vehicle = model.vehicle
        volume = vehicle.mass.neutral_mass / vehicle.water_density
        force = 0.5 * vehicle.water_density * vehicle.reference_speed**2 * volume ** (2 / 3)
        scale = ca.DM([force] * 3 + [force * vehicle.hull.length] * 3)
        rows: list[_Row] = []
        a_max = p_expr[model.param_index("max_angle_of_attack")]
        for k, (pt, w) in enumerate(zip(points, self.ws, strict=True)):
            x = steady_state(*[w[i] for i in range(6)])
            residual = model.F(x, w[6:], p_expr) / scale
            eq = residual[[0, 2, 4]] if pt.kind == "glide" else residual
            rows.append(_Row(f"trim[{k}]", eq, np.zeros(eq.shape[0]), np.zeros(eq.shape[0]), k, False))
            if "flight_path_angle" in pt.targets:
                g = -sink_rate_of(x) / w[0] - math.sin(pt.targets["flight_path_angle"])
                rows.append(_Row(f"flight_path_angle[{k}]", g, np.zeros(1), np.zeros(1), k, False))
            rows.append(
                _Row(
                    f"angle_of_attack_limit[{k}]",
                    ca.vertcat(w[1] - a_max, -w[1] - a_max),
                    np.full(2, -np.inf),
                    np.zeros(2),
                    k,
                    False,
                )
            )
            for name in pt.free:
                lo, hi = _limit_expressions(model, p_expr, name)
                u = w[6 + model.input_index(name)]
                span = max(abs(v) for v in model.input_limits()[name]) or 1.0
                rows.append(
                    _Row(
                        f"{name}_limit[{k}]",
                        ca.vertcat(u - hi, lo - u) / span,
                        np.full(2, -np.inf),
                        np.zeros(2),
                        k,
                        False,
                    )
                )
        self.sense, self.metric, self.callable, self.description = parse_objective(objective)
        self.constraints = _parse_constraints(constraints, len(points))
        self.point_metrics = [PointMetrics(model, pt, w, p_expr) for pt, w in zip(points, self.ws, strict=True)]
        self.objective_expr = self._objective_expression(self.metric, self.callable)
        for name, lo, hi, index in self.constraints:
            rows += self._constraint_rows(name, lo, hi, index)
        self.secondary_row = None
        if secondary is not None:  # a second objective as a constraint row (Pareto fronts)
            sense, metric, function, _ = parse_objective(secondary)
            expr = self._objective_expression(metric, function)
            self.secondary_fn = ca.Function("secondary_objective", [z, par], [expr])
            self.secondary_row = sum(r.lower.size for r in rows)
            rows.append(_Row("secondary objective", expr, np.full(1, -np.inf), np.full(1, np.inf), None, False))
        self.rows = rows
        self.g = ca.vertcat(*[r.expr for r in rows])
        self.lbg = np.concatenate([r.lower for r in rows])
        self.ubg = np.concatenate([r.upper for r in rows])
        self.labels = [r.label for r in rows for _ in range(r.lower.size)]
        self.user = np.concatenate([np.full(r.lower.size, r.user) for r in rows])
        self.metric_fn = ca.Function("design_objective", [z, par], [self.objective_expr])
        self.g_fn = ca.Function("design_constraints", [z, par], [self.g])
        self._solvers: dict[str | tuple[str, tuple[int, ...], str], Any] = {}

    def _objective_expression(self, name, function):
        """Weighted mission mean of metric ``name``, or ``function(points)``."""
        if function is not None:
            return ca.SX(function(self.point_metrics))
        weights = np.array([pt.weight for pt in self.points], float)
        total, weight = 0, 0.0
        metric = get_metric(name)
        if not metric.smooth:
            raise ModelError(f"objective metric {name!r} is not a smooth expression")
        for k, pt in enumerate(self.points):
            if pt.kind in metric.kinds and weights[k] > 0:
                total = total + weights[k] * self.point_metrics[k][name]
                weight += weights[k]
        if weight == 0:
            raise ModelError(f"objective metric {name!r} is defined at no weighted mission point")
        return total / weight

    def _constraint_rows(self, name, lo, hi, index) -> list[_Row]:
        out = []
        targets = [index] if index is not None else range(len(self.points))
        finite = [abs(v) for v in (lo, hi) if math.isfinite(v) and v != 0]
        scale = max(finite) if finite else 1.0
        for k in targets:
            pt, w = self.points[k], self.ws[k]
            label = f"{name}[{k}]"
            if name == "max_real_eigenvalue":
                cond = stability_conditions(self.model, pt.kind, w, self.p_expr, -hi)
                out.append(_Row(label, cond, np.zeros(cond.shape[0]), np.full(cond.shape[0], np.inf), k, True))
                continue
            if name in ("G_H", "G_V"):
                if pt.kind != "glide":
                    if index is not None:
                        raise ModelError(f"{name} is a margin of wings-level glides; point {k} is a spiral")
                    continue
                value = margin_expressions(self.model, w, self.p_expr)[0 if name == "G_H" else 1]
            else:
                metric = get_metric(name)
                if not metric.smooth:
                    raise ModelError(
                        f"constraint metric {name!r} is not smooth; smooth metrics or "
                        f"{list(SPECIAL)} can constrain an optimisation"
                    )
                if pt.kind not in metric.kinds:
                    if index is not None:
                        raise ModelError(f"metric {name!r} is defined for {metric.kinds}, point {k} is a {pt.kind}")
                    continue
                value = self.point_metrics[k][name]
            out.append(_Row(label, value / scale, np.array([lo / scale]), np.array([hi / scale]), k, True))
        if not out:
            raise ModelError(f"constraint {name!r} applies to no mission point")
        return out

    # ------------------------------------------------------------------ solvers
    def solver(self, kind: str, relaxed: tuple[int, ...] = (), hessian: str = "exact"):
        """'optimal' (objective, hard constraints) or 'phase1' (minimise the relaxation of the
        constraint rows ``relaxed``, every other row hard); ``hessian`` "exact" (the Lagrangian's
        Hessian, built with the solver: most of a spiral mission's build time and memory) or
        "limited-memory" (IPOPT's L-BFGS, no second derivatives)."""
        key = (kind, relaxed, hessian)
        if key in self._solvers:
            return self._solvers[key]
        obj_scale = ca.SX.sym("objective_scale")
        par = ca.vertcat(self.par, obj_scale)
        sign = -1.0 if self.sense == "max" else 1.0
        if kind == "optimal":
            nlp = {"x": self.z, "p": par, "f": sign * self.objective_expr / obj_scale, "g": self.g}
        else:
            s = ca.SX.sym("s", len(relaxed))
            g = ca.SX(self.g)
            relax = ca.SX.zeros(self.g.shape[0])
            relax[list(relaxed)] = s
            nlp = {"x": ca.vertcat(self.z, s), "p": par, "f": ca.sum1(s), "g": ca.vertcat(g + relax, g - relax)}
        options = {**IPOPT_OPTIONS, "ipopt.hessian_approximation": hessian}
        if hessian == "limited-memory":
            options["ipopt.max_iter"] = LIMITED_MEMORY_ITERATIONS
        self._solvers[key] = ca.nlpsol(f"design_{kind}", "ipopt", nlp, options)
        return self._solvers[key]

    def sensitivity(self) -> ca.Function:
        """``(z, [p, objective_scale], lam_g) -> d(Lagrangian)/dp``: the optimum's sensitivities."""
        if "sensitivity" not in self._solvers:
            obj_scale = ca.SX.sym("objective_scale")
            sign = -1.0 if self.sense == "max" else 1.0
            lam = ca.SX.sym("lam_g", self.g.shape[0])
            lagrangian = sign * self.objective_expr / obj_scale + ca.dot(lam, self.g)
            arguments = [self.z, ca.vertcat(self.par, obj_scale), lam]
            self._solvers["sensitivity"] = ca.Function(
                "design_sensitivity", arguments, [ca.gradient(lagrangian, self.par)]
            )
        return self._solvers["sensitivity"]

    def solve(self, kind: str, relaxed: tuple[int, ...] = (), **arguments) -> tuple[dict, dict]:
        """(solution, IPOPT stats) of the problem ``kind``: first with the limited-memory Hessian
        (cheap to build and to iterate); if that does not converge to IPOPT's full tolerance within
        LIMITED_MEMORY_ITERATIONS, from its last iterate with the exact Hessian (built then), which
        then answers."""
        solver = self.solver(kind, relaxed, "limited-memory")
        sol = solver(**arguments)
        stats = solver.stats()
        if stats.get("return_status") == "Solve_Succeeded":
            return sol, stats
        solver = self.solver(kind, relaxed, "exact")
        sol = solver(**{**arguments, "x0": sol["x"]})
        return sol, {**solver.stats(), "iter_count": solver.stats().get("iter_count", 0) + stats.get("iter_count", 0)}


def _bounds(problem: _DesignProblem, design: dict, p0: np.ndarray):
    """Box bounds of z: design bounds, then per point its fixed and bounded steady variables."""
    model = problem.model
    lbz, ubz = [], []
    for name in problem.names:
        lbz.append(design[name][0])
        ubz.append(design[name][1])
    for pt in problem.points:
        lo = [SPEED_BOUNDS[0], -math.pi / 2, -BETA_MAX, -ANGLE_MAX, -ANGLE_MAX, -YAW_RATE_MAX]
        hi = [SPEED_BOUNDS[1], math.pi / 2, BETA_MAX, ANGLE_MAX, ANGLE_MAX, YAW_RATE_MAX]
        if pt.kind == "glide":
            for i in (2, 3, 5):
                lo[i] = hi[i] = 0.0
        if "speed" in pt.targets:
            lo[0] = hi[0] = pt.targets["speed"]
        u_nom = model.nominal_inputs()
        for name in model.input_names:
            if name in pt.free:
                lo.append(-np.inf)
                hi.append(np.inf)
            else:
                value = pt.held.get(name, u_nom[name])
                lo.append(value)
                hi.append(value)
        lbz += lo
        ubz += hi
    return np.array(lbz, float), np.array(ubz, float)


def start_trims(model: GliderModel, points: Sequence[MissionPoint], p0: np.ndarray) -> list[TrimPoint]:
    """Trims of the mission at the starting design by the ordinary solvers (the initial guess)."""
    trims = []
    for k, pt in enumerate(points):
        kwargs = {**pt.targets, **pt.held}
        try:
            trims.append((solve_steady_glide if pt.kind == "glide" else solve_steady_spiral)(model, p=p0, **kwargs))
        except GliderError as exc:
            raise DesignInfeasibleError(
                f"mission point {k} ({pt.describe()}) has no trim at the starting design, so the optimisation "
                f"has no start: {exc}"
            ) from None
    return trims


def _violation(problem: _DesignProblem, z: np.ndarray, p: np.ndarray) -> np.ndarray:
    g = np.array(problem.g_fn(z, p)).ravel()
    return np.maximum(problem.lbg - g, 0) + np.maximum(g - problem.ubg, 0)


def check_design_bounds(model: GliderModel, design: dict, p0: np.ndarray) -> None:
    if not isinstance(design, dict) or not design:
        raise ModelError(f"design must map dotted parameter names to (lower, upper), got {design!r}")
    limit_names = {k for v in LIMIT_PARAMETERS.values() for k in v}
    for name, bounds in design.items():
        i = model.param_index(name)
        if name in limit_names:
            raise ModelError(f"{name} is an actuator limit; designing it is not supported (it bounds the trims)")
        try:
            lo, hi = (float(v) for v in bounds)
        except (TypeError, ValueError):
            raise ModelError(f"design bounds of {name} must be (lower, upper), got {bounds!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ModelError(f"design bounds of {name} must be finite with lower < upper, got {bounds}")
        if not lo <= p0[i] <= hi:
            raise ModelError(f"the starting value of {name} ({p0[i]:.6g}) is outside its design bounds {bounds}")
        for value in (lo, hi):  # both bounds must describe valid vehicles
            p = p0.copy()
            p[i] = value
            with_parameters(model.vehicle, p)


@synchronized
def optimize_design(
    model: GliderModel,
    *,
    design: dict[str, tuple[float, float]],
    mission: list[dict],
    objective: Objective,
    constraints: Sequence[Constraint] = (),
    p: np.ndarray | None = None,
) -> DesignResult:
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
    An infeasible start is first made feasible (phase 1: least total relaxation of the user
    constraints); if none exists, :class:`DesignInfeasibleError` names the blocking constraint.

    Raises ModelError (malformed request), DesignInfeasibleError, TrimFailedError (IPOPT failed
    or the optimum failed re-verification).
    """
    p0 = model.check_p(p)
    check_design_bounds(model, design, p0)
    points = parse_mission(model, mission)
    problem = design_problem(model, design, points, objective, constraints)
    return optimize_problem(problem, design, p0, start_trims(model, points, p0))


def optimize_problem(
    problem: _DesignProblem,
    design: dict,
    p0: np.ndarray,
    start: list[TrimPoint],
    secondary_bounds: tuple[float, float] | None = None,
    warm: np.ndarray | None = None,
) -> DesignResult:
    """Solve a built problem from the starting design's trims ``start`` (the baseline), or from
    ``warm``, a previous optimum."""
    t0 = time.perf_counter()
    model, points = problem.model, problem.points
    lbz, ubz = _bounds(problem, design, p0)
    z_start = np.clip(np.concatenate([p0[problem.index]] + [steady_variables(t) for t in start]), lbz, ubz)
    baseline = float(problem.metric_fn(z_start, p0))
    obj_scale = max(abs(baseline), 1e-9)
    par = np.concatenate([p0, [obj_scale]])
    lbg, ubg = problem.lbg.copy(), problem.ubg.copy()
    if secondary_bounds is not None:
        lbg[problem.secondary_row], ubg[problem.secondary_row] = secondary_bounds
    violation = _violation(problem, z_start, p0)
    baseline_feasible = bool(violation.max(initial=0) <= FEASIBILITY_TOL)
    phase1 = None
    z0 = z_start if warm is None else np.clip(warm, lbz, ubz)
    if warm is None and not baseline_feasible:
        z0, phase1 = _phase1(problem, z0, lbz, ubz, par, violation)
    sol, stats = problem.solve("optimal", x0=z0, lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg, p=par)
    status = stats.get("return_status", "unknown")
    z = np.array(sol["x"]).ravel()
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        message = (
            f"IPOPT did not solve the design problem: status {status} after {stats.get('iter_count', 0)} iterations"
        )
        if status == "Infeasible_Problem_Detected":
            raise DesignInfeasibleError(message)
        raise TrimFailedError(message, status=status)
    lam_g = np.array(sol["lam_g"]).ravel()
    lam_x = np.array(sol["lam_x"]).ravel()
    p_opt = p0.copy()
    p_opt[problem.index] = z[: len(problem.index)]
    value = float(problem.metric_fn(z, p0))
    trims, metrics = _verify(problem, z, p_opt, lbg, ubg, t0)
    grad = np.array(problem.sensitivity()(z, par, lam_g)).ravel()
    sign = -1.0 if problem.sense == "max" else 1.0
    sensitivities = {
        n: float(grad[i] * obj_scale / sign) for i, n in enumerate(model.param_names) if i not in problem.index
    }
    active, multipliers = _active(problem, design, z, lam_g, lam_x, lbg, ubg, p0)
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
    )


def design_problem(
    model: GliderModel,
    design: dict,
    points: tuple[MissionPoint, ...],
    objective: Objective,
    constraints: Sequence[Constraint],
    secondary: Objective | None = None,
) -> _DesignProblem:
    """The NLP of a request, cached on the model (keyed by the request's structure; callables
    are part of the key themselves, so the cache keeps them alive and an id is never reused)."""

    def tag(obj):
        try:
            hash(obj)
            return obj
        except TypeError:
            return repr(obj)

    cache = model.cache.setdefault("design_problems", {})
    key = (
        tuple(design),
        tuple(repr(pt.raw) for pt in points),
        tag(objective),
        repr(tuple(map(tuple, constraints))),
        tag(secondary),
    )
    if key not in cache:
        cache[key] = _DesignProblem(model, design, points, objective, constraints, secondary)
    return cache[key]


def _phase1(problem: _DesignProblem, z0, lbz, ubz, par, violation):
    """Least total relaxation of the user constraints violated at the start (the others stay
    hard: they hold at the start, and relaxing them only makes the problem degenerate); the
    relaxed point starts the optimisation."""
    user = np.where(problem.user & (violation > FEASIBILITY_TOL))[0]
    s0 = violation[user] + 1e-3
    n = len(problem.lbg)
    lo = np.concatenate([problem.lbg, np.full(n, -np.inf)])  # g + s >= lbg and g - s <= ubg
    hi = np.concatenate([np.full(n, np.inf), problem.ubg])
    sol, stats = problem.solve(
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


def _verify(problem: _DesignProblem, z, p_opt, lbg, ubg, t0):
    """Re-verify every mission point at the optimum: trim residual and limits by the ordinary
    acceptance test, eigenvalues and margins by the ordinary linearisation, every constraint."""
    model = problem.model
    trims, metrics = [], []
    nd = len(problem.index)
    for k, pt in enumerate(problem.points):
        w = z[nd + k * problem.nw : nd + (k + 1) * problem.nw]
        try:
            trim = verified_trim(model, pt.kind, w, p_opt, "Solve_Succeeded", 0, t0, "design-nlp", targets=pt.targets)
        except GliderError as exc:
            raise TrimFailedError(
                f"the optimum fails re-verification at mission point {k}: {exc}", status="verification"
            ) from None
        max_real_eigenvalue = get_metric("max_real_eigenvalue").evaluate
        if max_real_eigenvalue is None:
            raise ModelError("metric 'max_real_eigenvalue' must be a numeric (evaluate=) metric")
        values = {"max_real_eigenvalue": max_real_eigenvalue(model, trim)}  # ordinary linearisation
        if pt.kind == "glide":
            margins = stability_margins(model, trim, p=p_opt)
            values.update(G_H=margins.G_H, G_V=margins.G_V)
        names = {c[0] for c in problem.constraints if c[0] not in SPECIAL}
        if problem.metric:
            names.add(problem.metric)
        for name in sorted(names):
            if pt.kind in get_metric(name).kinds:
                values[name] = _numeric_metric(model, name, w, p_opt)
        trims.append(trim)
        metrics.append(values)
    for name, lo, hi, index in problem.constraints:
        for k in [index] if index is not None else range(len(problem.points)):
            if name not in metrics[k]:
                continue
            value = metrics[k][name]
            tol = 1e-6 * max(1.0, abs(lo) if math.isfinite(lo) else 0, abs(hi) if math.isfinite(hi) else 0)
            if not lo - tol <= value <= hi + tol:
                raise TrimFailedError(
                    f"the optimum violates {name} at mission point {k} on re-verification: "
                    f"{value:.6g} outside [{lo:.6g}, {hi:.6g}]",
                    status="verification",
                )
    return trims, metrics


def _numeric_metric(model: GliderModel, name: str, w: np.ndarray, p: np.ndarray) -> float:
    return float(smooth_metric_function(model, (name,))(w, p))


def _active(problem: _DesignProblem, design, z, lam_g, lam_x, lbg, ubg, p0):
    """Bounds and constraints at their limits, and the multipliers by label."""
    active, multipliers = {}, {}
    for k, name in enumerate(problem.names):
        lo, hi = design[name]
        tol = ACTIVE_TOL * (hi - lo)
        if z[k] - lo <= tol:
            active[name] = "lower"
        elif hi - z[k] <= tol:
            active[name] = "upper"
        multipliers[name] = float(lam_x[k])
    g = np.array(problem.g_fn(z, p0)).ravel()
    for i, label in enumerate(problem.labels):
        if lbg[i] == ubg[i] and not problem.user[i]:
            continue  # trim equalities
        multipliers[label] = multipliers.get(label, 0.0) + float(lam_g[i])
        scale = max(1.0, abs(g[i]))
        if math.isfinite(lbg[i]) and g[i] - lbg[i] <= 1e-6 * scale and lam_g[i] < 0:
            active[label] = "lower"
        elif math.isfinite(ubg[i]) and ubg[i] - g[i] <= 1e-6 * scale and lam_g[i] > 0:
            active[label] = "upper"
    return active, multipliers
