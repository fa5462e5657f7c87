"""Robust design over model scenarios: one NLP whose unknowns are the design and, per scenario
(a variant of the undesigned parameters, e.g. a member of the model-uncertainty band) and
mission point, its steady motion; the trim equations and every constraint hold in every scenario.

Objective ``"mean"``: the mean over the scenarios of the mission objective f_s;
``"worst-case"``: max t subject to f_s >= t for every s (``("max", ...)``), or min t subject to
f_s <= t (``("min", ...)``), the epigraph form of max_d min_s f_s (min_d max_s f_s).

The NLP stacks the single-scenario problem of :mod:`glider_casadi.design.problem` (built once,
its functions called with each scenario's parameters), so every scenario's rows are exactly those
of :func:`glider_casadi.optimize_design`; the answer is projected into the design box, every
scenario's trims are re-solved there and each mission point is re-verified in every scenario.
"""

from __future__ import annotations

import json
import math
import time
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.design.metrics import registry_cache
from glider_casadi.design.mission import MissionPoint
from glider_casadi.design.nlp import polish_trims, solve, verify_points
from glider_casadi.design.problem import (
    CACHE_SIZE,
    Constraint,
    DesignProblem,
    Objective,
    design_problem,
    parse_constraints,
)
from glider_casadi.design.start import start_trims
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import DesignInfeasibleError, GliderError, ModelError, TrimFailedError
from glider_casadi.io import json_ready
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import TrimPoint
from glider_casadi.trim.point import steady_variables

SCENARIO_OBJECTIVES = ("mean", "worst-case")
FEASIBILITY_TOL = 1e-6
ACTIVE_TOL = 1e-6
# the members of the paper study's model-uncertainty band that are parameter variants (factors
# of the baseline values; the others change the model's structure: section polars, downwash model,
# hull skin-friction law, downwash lag)
BAND_FACTORS = {
    "fin size x0.7": ("vertical_tail.span", 0.7),
    "fin size x1.3": ("vertical_tail.span", 1.3),
    "section lift slope x0.7": ("section_lift_slope_factor", 0.7),
    "section lift slope x1.3": ("section_lift_slope_factor", 1.3),
}
SECTION_SLOPE_MAX = 1.2  # the vehicle's upper bound of section_lift_slope_factor


@dataclass(frozen=True)
class RobustDesignResult:
    """Result of :func:`glider_casadi.optimize_design` with ``scenarios``.

    design: optimal values by dotted name [SI] (shared by every scenario, within its bounds);
    scenario_names; scenario_p: each scenario's full parameter vector at the optimum;
    objective (description), scenario_objective ("mean" | "worst-case"); objective_value: the
    mean or worst scenario value; scenario_values: the mission objective in each scenario;
    baseline_value (the same at the starting design); trims and metrics: per scenario, the
    re-verified TrimPoints and metrics of every mission point (as in DesignResult); active:
    design bounds and constraint rows at their limit, rows labelled ``"<row>@<scenario>"``;
    status, iterations, solve_time_s; mission. No sensitivities are reported (they would be
    those of the active scenarios' Lagrangian, not defined at a worst-case kink)."""

    design: dict[str, float]
    scenario_names: tuple[str, ...]
    scenario_p: tuple[np.ndarray, ...]
    objective: str
    scenario_objective: str
    objective_value: float
    scenario_values: tuple[float, ...]
    baseline_value: float
    trims: tuple[tuple[TrimPoint, ...], ...]
    metrics: tuple[tuple[dict[str, float], ...], ...]
    active: dict[str, str]
    status: str
    iterations: int
    solve_time_s: float
    mission: tuple[MissionPoint, ...] = field(default=(), repr=False)

    def to_json(self) -> str:
        """The result as JSON text (trims as :meth:`TrimPoint.to_json`, per scenario)."""
        out = {
            "design": self.design,
            "scenario_names": list(self.scenario_names),
            "objective": self.objective,
            "scenario_objective": self.scenario_objective,
            "objective_value": self.objective_value,
            "scenario_values": list(self.scenario_values),
            "baseline_value": self.baseline_value,
            "mission": [pt.describe() for pt in self.mission],
            "trims": {n: [t.to_json() for t in ts] for n, ts in zip(self.scenario_names, self.trims, strict=True)},
            "metrics": {n: list(ms) for n, ms in zip(self.scenario_names, self.metrics, strict=True)},
            "active": self.active,
            "status": self.status,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
        }
        return json.dumps(json_ready(out), indent=2, allow_nan=False)


def combine(values: np.ndarray, scenario_objective: str, sense: str) -> float:
    """The robust objective of the scenarios' values: their mean, or the worst (the least for
    "max", the largest for "min")."""
    if scenario_objective == "mean":
        return float(np.mean(values))
    return float(np.min(values) if sense == "max" else np.max(values))


def paper_band(model: GliderModel, p: np.ndarray | None = None) -> dict[str, dict[str, float]]:
    """The parametric members of the paper study's model-uncertainty band as scenarios for
    :func:`glider_casadi.optimize_design`: label -> {dotted parameter: value}, the factors of
    ``BAND_FACTORS`` applied to ``p`` (default ``model.p``): the fin span x0.7 and x1.3 and the
    section lift-slope factor of every lifting surface x0.7 and x1.3 (capped at 1.2). Members
    the vehicle lacks (no fin) are left out. The band's structural members (NeuralFoil section
    polars, far-wake downwash, laminar hull friction, no downwash lag) change the model's
    structure and are separate models, not parameter variants."""
    p = model.p if p is None else model.check_p(p)
    out: dict[str, dict[str, float]] = {}
    for label, (name, factor) in BAND_FACTORS.items():
        if name == "section_lift_slope_factor":
            names = [n for n in model.param_names if n.endswith(".section_lift_slope_factor")]
            out[label] = {n: min(SECTION_SLOPE_MAX, factor * p[model.param_index(n)]) for n in names}
        elif name in model.param_names:
            out[label] = {name: factor * p[model.param_index(name)]}
    return out


def scenario_parameters(
    model: GliderModel, scenarios: Any, p0: np.ndarray, design: Mapping[str, Any]
) -> tuple[tuple[str, ...], tuple[np.ndarray, ...]]:
    """(names, parameter vectors) of the scenarios: a list, or a dict label -> scenario, each
    {dotted parameter: value} (changes of ``p0``) or a full parameter vector. A scenario may not
    change a designed parameter (the design is shared); each must describe a valid vehicle."""
    if isinstance(scenarios, Mapping):
        items = [(str(k), v) for k, v in scenarios.items()]
    elif isinstance(scenarios, (list, tuple)):
        items = [(f"scenario {k}", v) for k, v in enumerate(scenarios)]
    else:
        raise ModelError(
            f"scenarios must be a list or a dict of scenarios ({{parameter: value}} or parameter vectors), "
            f"got {type(scenarios).__name__}"
        )
    if not items:
        raise ModelError("scenarios must hold at least one scenario")
    designed = {model.param_index(n) for n in design}
    vectors = []
    for label, scenario in items:
        if isinstance(scenario, Mapping):
            p = p0.copy()
            for name, value in scenario.items():
                i = model.param_index(name)
                if i in designed:
                    raise ModelError(f"scenario {label!r} changes {name}, a design variable (shared by every scenario)")
                p[i] = float(value)
        else:
            p = model.check_p(np.asarray(scenario, float))
            changed = [model.param_names[i] for i in sorted(designed) if p[i] != p0[i]]
            if changed:
                raise ModelError(
                    f"scenario {label!r} gives design variables {changed} values other than the starting design's; "
                    "the design is shared by every scenario"
                )
        try:
            with_parameters(model.vehicle, p)
        except GliderError as exc:
            raise ModelError(f"scenario {label!r} is not a valid vehicle: {exc}") from None
        vectors.append(p)
    return tuple(label for label, _ in items), tuple(vectors)


class StackedProblem:
    """The scenarios' copies of one single-scenario problem in one NLP (see the module text).

    z = [design, w of scenario 0 (every point), ..., w of scenario S-1, (t: worst case)];
    q = [p_0, ..., p_{S-1}, constraint values]; g = [rows of scenario 0, ..., (f_s - t) rows]."""

    def __init__(self, single: DesignProblem, n_scenarios: int, scenario_objective: str):
        self.single, self.n, self.mode = single, n_scenarios, scenario_objective
        nd, nw_all = len(single.index), single.z.shape[0] - len(single.index)
        self.nd, self.nw_all = nd, nw_all
        n_p, n_c = single.par.shape[0], single.cpar.shape[0]
        worst = scenario_objective == "worst-case"
        z = ca.SX.sym("z", nd + n_scenarios * nw_all + (1 if worst else 0))
        ps = [ca.SX.sym(f"p{s}", n_p) for s in range(n_scenarios)]
        cpar = ca.SX.sym("constraint_values", n_c)
        values, rows = [], []
        for s in range(n_scenarios):
            z_s = self.scenario_z(z, s)
            values.append(single.metric_fn(z_s, ps[s]))
            rows.append(single.g_fn(z_s, ca.vertcat(ps[s], cpar)))
        self.sense = single.sense
        self.z, self.q = z, ca.vertcat(*ps, cpar)
        self.values = ca.vertcat(*values)
        if worst:
            t = z[-1]
            self.objective_expr = t
            gap = self.values - t if single.sense == "max" else t - self.values  # >= 0
            rows.append(gap)
        else:
            self.objective_expr = ca.sum1(self.values) / n_scenarios
        self.g = ca.vertcat(*rows)
        self.values_fn = ca.Function("scenario_objectives", [z, self.q], [self.values])
        self.g_fn = ca.Function("scenario_constraints", [z, self.q], [self.g])
        self._solvers: dict[Any, Any] = {}

    def scenario_z(self, z, s: int):
        """The single-scenario unknowns [design, w of every point] of scenario ``s``."""
        start = self.nd + s * self.nw_all
        return ca.vertcat(z[: self.nd], z[start : start + self.nw_all]) if self.nd else z[start : start + self.nw_all]


def stacked_problem(single: DesignProblem, n_scenarios: int, scenario_objective: str) -> StackedProblem:
    """The stacked NLP, cached on the model with its single-scenario problem (CACHE_SIZE kept)."""
    model = single.model
    cache: OrderedDict[Any, StackedProblem] = registry_cache(model, "robust_problems", OrderedDict)
    key = (id(single), n_scenarios, scenario_objective)
    problem = cache.get(key)
    if problem is None or problem.single is not single:
        problem = StackedProblem(single, n_scenarios, scenario_objective)
        cache[key] = problem
        while len(cache) > CACHE_SIZE:
            cache.popitem(last=False)
    cache.move_to_end(key)
    return problem


def optimize_robust(
    model: GliderModel,
    design: dict[str, tuple[float, float]],
    points: tuple[MissionPoint, ...],
    objective: Objective,
    constraints: Sequence[Constraint],
    scenarios: Any,
    scenario_objective: str,
    p0: np.ndarray,
) -> RobustDesignResult:
    """The robust optimum (see :func:`glider_casadi.optimize_design`, ``scenarios=``)."""
    t0 = time.perf_counter()
    if scenario_objective not in SCENARIO_OBJECTIVES:
        raise ModelError(f"scenario_objective must be one of {SCENARIO_OBJECTIVES}, got {scenario_objective!r}")
    names, vectors = scenario_parameters(model, scenarios, p0, design)
    parsed = parse_constraints(constraints, len(points))
    single = design_problem(model, design, points, objective, constraints)
    problem = stacked_problem(single, len(vectors), scenario_objective)
    worst = scenario_objective == "worst-case"
    # start: the starting design's trims in every scenario
    start = []
    for label, p in zip(names, vectors, strict=True):
        try:
            start.append(np.concatenate([steady_variables(t) for t in start_trims(model, points, p)]))
        except DesignInfeasibleError as exc:
            raise DesignInfeasibleError(f"in scenario {label!r}: {exc}") from exc
    lbz1, ubz1, _ = single.box_bounds(points, design)
    nd = len(single.index)
    lbz = np.concatenate([lbz1[:nd]] + [lbz1[nd:]] * len(vectors) + ([[-np.inf]] if worst else []))
    ubz = np.concatenate([ubz1[:nd]] + [ubz1[nd:]] * len(vectors) + ([[np.inf]] if worst else []))
    cvals = single.constraint_values(parsed)
    q = np.concatenate([*vectors, cvals])
    z0 = np.concatenate([p0[single.index], *start])
    values0 = np.array(problem.values_fn(np.concatenate([z0, [0.0]]) if worst else z0, q)).ravel()
    baseline = combine(values0, scenario_objective, single.sense)
    if worst:
        z0 = np.concatenate([z0, [baseline]])
    z0 = np.clip(z0, lbz, ubz)
    obj_scale = max(abs(baseline), 1e-9)
    lbg1, ubg1 = single.row_bounds(points, parsed)
    lbg = np.concatenate([lbg1] * len(vectors) + ([np.zeros(len(vectors))] if worst else []))
    ubg = np.concatenate([ubg1] * len(vectors) + ([np.full(len(vectors), np.inf)] if worst else []))
    sol, stats = solve(
        problem, "optimal", x0=z0, lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg, p=np.concatenate([q, [obj_scale]])
    )
    status = stats.get("return_status", "unknown")
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        message = (
            f"IPOPT did not solve the robust design problem over {len(vectors)} scenarios: status {status} after "
            f"{stats.get('iter_count', 0)} iterations"
        )
        if status == "Infeasible_Problem_Detected":
            raise DesignInfeasibleError(
                f"{message}: no design within the bounds meets the constraints in every scenario at once; "
                f"optimize_design(..., p=<a scenario's p>) names the blocking constraint of each scenario alone"
            )
        raise TrimFailedError(message, status=status)
    z_opt = np.array(sol["x"]).ravel()
    d_opt = np.clip(z_opt[:nd], lbz[:nd], ubz[:nd])
    trims, metrics, p_scen, scenario_values = [], [], [], []
    for s, (label, p) in enumerate(zip(names, vectors, strict=True)):
        w = z_opt[nd + s * problem.nw_all : nd + (s + 1) * problem.nw_all]
        q_s = np.concatenate([p, cvals])
        z_s = polish_trims(single, np.concatenate([d_opt, w]), lbz1, ubz1, lbg1, q_s)
        p_opt = p.copy()
        p_opt[single.index] = z_s[:nd]
        try:
            t_s, m_s = verify_points(single, points, parsed, z_s, p_opt, t0)
        except TrimFailedError as exc:
            raise TrimFailedError(f"scenario {label!r}: {exc}", status="verification") from None
        trims.append(tuple(t_s))
        metrics.append(tuple(m_s))
        p_scen.append(p_opt)
        scenario_values.append(float(single.metric_fn(z_s, p)))
    value = combine(np.array(scenario_values), scenario_objective, single.sense)
    active = _active(single, design, d_opt, names, p_scen, metrics, parsed, problem, z_opt, q, lbg, ubg)
    return RobustDesignResult(
        {n: float(d_opt[k]) for k, n in enumerate(single.names)},
        names,
        tuple(p_scen),
        single.description,
        scenario_objective,
        value,
        tuple(scenario_values),
        baseline,
        tuple(trims),
        tuple(metrics),
        active,
        status,
        int(stats.get("iter_count", 0)),
        time.perf_counter() - t0,
        points,
    )


def _active(single, design, d_opt, names, p_scen, metrics, parsed, problem, z_opt, q, lbg, ubg) -> dict[str, str]:
    """Design bounds and user constraint rows (per scenario) at their limits."""
    active = {}
    for k, name in enumerate(single.names):
        lo, hi = design[name]
        tol = ACTIVE_TOL * (hi - lo)
        if d_opt[k] - lo <= tol:
            active[name] = "lower"
        elif hi - d_opt[k] <= tol:
            active[name] = "upper"
    g = np.array(problem.g_fn(z_opt, q)).ravel()
    n_rows = len(single.labels)
    for s, label in enumerate(names):
        for i in np.nonzero(single.user)[0]:
            j = s * n_rows + i
            scale = max(1.0, abs(g[j]))
            if math.isfinite(lbg[j]) and g[j] - lbg[j] <= 1e-6 * scale:
                active[f"{single.labels[i]}@{label}"] = "lower"
            elif math.isfinite(ubg[j]) and ubg[j] - g[j] <= 1e-6 * scale:
                active[f"{single.labels[i]}@{label}"] = "upper"
    return active


__all__ = [
    "RobustDesignResult",
    "SCENARIO_OBJECTIVES",
    "StackedProblem",
    "combine",
    "optimize_robust",
    "paper_band",
    "scenario_parameters",
    "stacked_problem",
]
