"""The mission design NLP (what is solved; :mod:`glider_casadi.design.optimum` solves it).

Unknowns z: the design parameters and, per mission point, its steady motion w = [V, alpha,
beta, phi, theta, Omega, u]. Equalities: the trim equations F = 0 of every point (scaled), and
its flight-path angle where given. Inequalities: the actuator ranges and the angle-of-attack
limit of the vehicle (always), and the user's constraints on registry metrics (smooth CasADi
expressions), stability (Routh-Hurwitz, :mod:`glider_casadi.design.mission`) and G_H, G_V.

Only the structure of a request is built in: its values enter at solve time, so requests that
differ only in them share one built problem. The design bounds, speed targets and held controls
are bounds of z (lbx/ubx); flight-path angles and constraint bounds are bounds of the rows
(lbg/ubg); the constraints' row scales and stability decay rates are NLP parameters
(``q = [p, constraint values]``, :meth:`DesignProblem.constraint_values`).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import casadi as ca
import numpy as np

from glider_casadi.design.metrics import get_metric, point_symbols, registry_cache
from glider_casadi.design.mission import MissionPoint, margin_expressions, stability_conditions
from glider_casadi.dynamics import LIMIT_PARAMETERS, GliderModel
from glider_casadi.errors import ModelError
from glider_casadi.trim import ANGLE_MAX, BETA_MAX, SPEED_BOUNDS, YAW_RATE_MAX, sink_rate_of, steady_state

SPECIAL = ("max_real_eigenvalue", "G_H", "G_V")
# names of the steady variables w[:6] in reports (their internal limits are bounds of z)
STEADY_LABELS = ("speed", "angle_of_attack", "sideslip", "roll", "pitch", "yaw_rate")
LATERAL_ROWS = (1, 3, 5)  # sway, roll, yaw rows of F: not imposed at a wings-level glide
CACHE_SIZE = 16  # built problems kept per model (least recently used dropped first)
# an objective: ("max" | "min", metric name or f), or f alone (minimised), with
# f(points) -> CasADi scalar where points[k][metric] is mission point k's expression
Objective: TypeAlias = tuple[str, str | Callable[..., Any]] | Callable[..., Any]
# a constraint: (metric, lower, upper) or (metric, lower, upper, point_index); a bound may be None
Constraint: TypeAlias = tuple[Any, ...]
# a checked constraint: (metric, lower, upper, point index or None), bounds +-inf when absent
ParsedConstraint: TypeAlias = tuple[str, float, float, int | None]


@dataclass(frozen=True)
class _Row:
    """One block of NLP constraint rows: label, expression, point index, whether a user
    constraint (phase 1 may relax it), and where its bounds come from: ``source`` "fixed"
    (``lower``/``upper``), "trim" (zero), "flight_path_angle" (point ``ref``'s target),
    "constraint" (user constraint ``ref``) or "secondary" (a Pareto level)."""

    label: str
    expr: Any
    point: int | None
    user: bool
    source: str
    ref: int = 0
    lower: float = 0.0
    upper: float = 0.0

    @property
    def size(self) -> int:
        return int(self.expr.shape[0])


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


def parse_constraints(constraints: Sequence[Constraint], n_points: int) -> tuple[ParsedConstraint, ...]:
    """Checked constraints as (metric, lower, upper, point index or None), absent bounds +-inf."""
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
    return tuple(out)


def _constraint_scale(lo: float, hi: float) -> float:
    """Scale of a constraint row: its largest finite nonzero bound, else 1."""
    finite = [abs(v) for v in (lo, hi) if math.isfinite(v) and v != 0]
    return max(finite) if finite else 1.0


def _limit_expressions(model: GliderModel, p_expr, name: str):
    idx = [model.param_index(k) for k in LIMIT_PARAMETERS[name]]
    return (-p_expr[idx[0]], p_expr[idx[0]]) if len(idx) == 1 else (p_expr[idx[0]], p_expr[idx[1]])


def residual_scale(model: GliderModel) -> ca.DM:
    """Scales of the six rows of F in the NLP: forces by 1/2 rho V_ref^2 vol^(2/3), moments by
    that times the hull length."""
    vehicle = model.vehicle
    volume = vehicle.mass.neutral_mass / vehicle.water_density
    force = 0.5 * vehicle.water_density * vehicle.reference_speed**2 * volume ** (2 / 3)
    return ca.DM([force] * 3 + [force * vehicle.hull.length] * 3)


class DesignProblem:
    """The symbolic NLP of one request structure: (design names, mission structure, objective,
    constraint names and points, secondary objective)."""

    def __init__(
        self,
        model: GliderModel,
        design: Sequence[str],
        points: tuple[MissionPoint, ...],
        objective: Objective,
        constraints: Sequence[ParsedConstraint],
        secondary: Objective | None = None,
    ):
        self.model, self.points = model, points  # (points: their structure only, never their values)
        self.names = list(design)
        self.index = [model.param_index(n) for n in self.names]
        nw = 6 + len(model.input_names)
        self.nw = nw
        nd = len(self.index)
        z = ca.SX.sym("z", nd + nw * len(points))
        par = ca.SX.sym("p", len(model.param_names))
        cpar = ca.SX.sym("constraint_values", len(constraints))
        p_expr = ca.SX(par)
        for k, i in enumerate(self.index):
            p_expr[i] = z[k]
        self.z, self.par, self.cpar, self.p_expr = z, par, cpar, p_expr
        self.q = ca.vertcat(par, cpar)
        self.ws = [z[nd + k * nw : nd + (k + 1) * nw] for k in range(len(points))]
        self.scale = residual_scale(model)
        rows: list[_Row] = []
        a_max = p_expr[model.param_index("max_angle_of_attack")]
        for k, (pt, w) in enumerate(zip(points, self.ws, strict=True)):
            x = steady_state(*[w[i] for i in range(6)])
            residual = model.F(x, w[6:], p_expr) / self.scale
            eq = residual[[0, 2, 4]] if pt.kind == "glide" else residual
            rows.append(_Row(f"trim[{k}]", eq, k, False, "trim"))
            if "flight_path_angle" in pt.targets:
                rows.append(_Row(f"flight_path_angle[{k}]", -sink_rate_of(x) / w[0], k, False, "flight_path_angle", k))
            alpha_limit = ca.vertcat(w[1] - a_max, -w[1] - a_max)
            rows.append(_Row(f"angle_of_attack_limit[{k}]", alpha_limit, k, False, "fixed", lower=-math.inf))
            for name in pt.free:
                lo, hi = _limit_expressions(model, p_expr, name)
                u = w[6 + model.input_index(name)]
                span = max(abs(v) for v in model.input_limits()[name]) or 1.0
                limit = ca.vertcat(u - hi, lo - u) / span
                rows.append(_Row(f"{name}_limit[{k}]", limit, k, False, "fixed", lower=-math.inf))
        self.sense, self.metric, self.callable, self.description = parse_objective(objective)
        self.constraints = tuple((c[0], c[3]) for c in constraints)  # (name, point index): no values
        self.point_metrics = [PointMetrics(model, pt, w, p_expr) for pt, w in zip(points, self.ws, strict=True)]
        self.objective_expr = self._objective_expression(self.metric, self.callable)
        for j, (name, index) in enumerate(self.constraints):
            rows += self._constraint_rows(j, name, index)
        self.secondary_row = None
        if secondary is not None:  # a second objective as a constraint row (Pareto fronts)
            sense, metric, function, _ = parse_objective(secondary)
            expr = self._objective_expression(metric, function)
            self.secondary_fn = ca.Function("secondary_objective", [z, par], [expr])
            self.secondary_row = sum(r.size for r in rows)
            rows.append(_Row("secondary objective", expr, None, False, "secondary"))
        self.rows = rows
        self.g = ca.vertcat(*[r.expr for r in rows])
        self.labels = [r.label for r in rows for _ in range(r.size)]
        self.user = np.concatenate([np.full(r.size, r.user) for r in rows])
        # the equalities every point must meet (trim, flight-path angle): the polish solves them
        self.equalities = np.concatenate(
            [np.full(r.size, r.source in ("trim", "flight_path_angle")) for r in rows]
        ).nonzero()[0]
        self.metric_fn = ca.Function("design_objective", [z, par], [self.objective_expr])
        self.g_fn = ca.Function("design_constraints", [z, self.q], [self.g])
        self._functions: dict[str, ca.Function] = {}
        self._solvers: dict[Any, Any] = {}  # built and cached by glider_casadi.design.optimum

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

    def _constraint_rows(self, j: int, name: str, index: int | None) -> list[_Row]:
        """Rows of user constraint ``j``: metric / scale (the scale is the NLP parameter
        ``cpar[j]``), or the Routh conditions with the decay rate ``cpar[j]``."""
        out = []
        targets = [index] if index is not None else range(len(self.points))
        for k in targets:
            pt, w = self.points[k], self.ws[k]
            label = f"{name}[{k}]"
            if name == "max_real_eigenvalue":
                cond = stability_conditions(self.model, pt.kind, w, self.p_expr, self.cpar[j])
                out.append(_Row(label, cond, k, True, "constraint", j))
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
            out.append(_Row(label, value / self.cpar[j], k, True, "constraint", j))
        if not out:
            raise ModelError(f"constraint {name!r} applies to no mission point")
        return out

    # ------------------------------------------------------------------ request values
    def constraint_values(self, constraints: Sequence[ParsedConstraint]) -> np.ndarray:
        """The NLP parameters of the constraints: each row scale, or sigma = -upper of
        max_real_eigenvalue."""
        return np.array(
            [-hi if name == "max_real_eigenvalue" else _constraint_scale(lo, hi) for name, lo, hi, _ in constraints],
            float,
        )

    def row_bounds(
        self,
        points: Sequence[MissionPoint],
        constraints: Sequence[ParsedConstraint],
        secondary: tuple[float, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) of a request with this structure."""
        lbg, ubg = [], []
        for row in self.rows:
            lo, hi = row.lower, row.upper
            if row.source == "flight_path_angle":
                lo = hi = math.sin(points[row.ref].targets["flight_path_angle"])
            elif row.source == "constraint":
                name, c_lo, c_hi, _ = constraints[row.ref]
                if name == "max_real_eigenvalue":
                    lo, hi = 0.0, math.inf
                else:
                    scale = _constraint_scale(c_lo, c_hi)
                    lo, hi = c_lo / scale, c_hi / scale
            elif row.source == "secondary":
                lo, hi = secondary if secondary is not None else (-math.inf, math.inf)
            lbg.append(np.full(row.size, lo))
            ubg.append(np.full(row.size, hi))
        return np.concatenate(lbg), np.concatenate(ubg)

    def box_bounds(
        self, points: Sequence[MissionPoint], design: dict
    ) -> tuple[np.ndarray, np.ndarray, list[tuple[int, str]]]:
        """(lbz, ubz, internal): the design bounds, then per point its fixed and bounded steady
        variables; ``internal`` lists (index in z, label) of the solver's internal limits
        (speed, angles, yaw rate) that bound a free steady variable."""
        model = self.model
        lbz = [float(design[name][0]) for name in self.names]
        ubz = [float(design[name][1]) for name in self.names]
        internal = []
        u_nom = model.nominal_inputs()
        for k, pt in enumerate(points):
            lo = [SPEED_BOUNDS[0], -math.pi / 2, -BETA_MAX, -ANGLE_MAX, -ANGLE_MAX, -YAW_RATE_MAX]
            hi = [SPEED_BOUNDS[1], math.pi / 2, BETA_MAX, ANGLE_MAX, ANGLE_MAX, YAW_RATE_MAX]
            if pt.kind == "glide":
                for i in (2, 3, 5):
                    lo[i] = hi[i] = 0.0
            if "speed" in pt.targets:
                lo[0] = hi[0] = pt.targets["speed"]
            start = len(lbz)
            internal += [(start + i, f"{STEADY_LABELS[i]}[{k}] (internal limit)") for i in range(6) if lo[i] < hi[i]]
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
        return np.array(lbz, float), np.array(ubz, float), internal

    # ------------------------------------------------------------------ derived functions
    def function(self, name: str) -> ca.Function:
        """Functions built on first use: "equalities" ``(z, q) -> (g_eq, d g_eq / dz)`` (the
        trim and flight-path rows), "lateral"
        ``(z, p) -> d (lateral rows of F, scaled) / dp`` stacked over the glides, and
        "sensitivity" ``(z, [q, objective_scale], lam_g) -> d(Lagrangian)/dp`` (the optimum's
        sensitivities, objective scaled and signed as in the NLP)."""
        if name not in self._functions:
            if name == "equalities":
                g_eq = self.g[list(map(int, self.equalities))]
                outputs = [g_eq, ca.jacobian(g_eq, self.z)]
                self._functions[name] = ca.Function("design_equalities", [self.z, self.q], outputs)
            elif name == "lateral":
                rows = []
                for pt, w in zip(self.points, self.ws, strict=True):
                    if pt.kind == "glide":
                        x = steady_state(*[w[i] for i in range(6)])
                        residual = self.model.F(x, w[6:], self.par) / self.scale
                        rows.append(residual[list(LATERAL_ROWS)])
                lateral = ca.vertcat(*rows) if rows else ca.SX(0, 1)
                outputs = [ca.jacobian(lateral, self.par)]
                self._functions[name] = ca.Function("design_lateral", [self.z, self.par], outputs)
            elif name == "sensitivity":
                obj_scale = ca.SX.sym("objective_scale")
                sign = -1.0 if self.sense == "max" else 1.0
                lam = ca.SX.sym("lam_g", self.g.shape[0])
                lagrangian = sign * self.objective_expr / obj_scale + ca.dot(lam, self.g)
                arguments = [self.z, ca.vertcat(self.q, obj_scale), lam]
                outputs = [ca.gradient(lagrangian, self.par)]
                self._functions[name] = ca.Function("design_sensitivity", arguments, outputs)
            else:
                raise ModelError(f"unknown design-problem function {name!r}")
        return self._functions[name]


def design_problem(
    model: GliderModel,
    design: dict,
    points: tuple[MissionPoint, ...],
    objective: Objective,
    constraints: Sequence[Constraint],
    secondary: Objective | None = None,
) -> DesignProblem:
    """The NLP of a request, cached on the model by the request's structure (design names; per
    point its kind, weight, which targets are given, which controls are held and free; the
    objective; each constraint's metric and point; the secondary objective): bound values,
    targets and held controls are solve-time values. Callables are part of the key themselves,
    so the cache keeps them alive and an id is never reused; the CACHE_SIZE least recently used
    problems are kept."""

    def tag(obj):
        try:
            hash(obj)
            return obj
        except TypeError:
            return repr(obj)

    parsed = parse_constraints(constraints, len(points))
    # (rebuilt when a metric is replaced)
    cache: OrderedDict[Any, DesignProblem] = registry_cache(model, "design_problems", OrderedDict)
    key = (
        tuple(design),
        tuple((pt.kind, pt.weight, tuple(sorted(pt.targets)), tuple(sorted(pt.held)), tuple(pt.free)) for pt in points),
        tag(objective),
        tuple((c[0], c[3]) for c in parsed),
        tag(secondary),
    )
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    problem = DesignProblem(model, list(design), points, objective, parsed, secondary)
    cache[key] = problem
    while len(cache) > CACHE_SIZE:
        cache.popitem(last=False)
    return problem
