"""Solving a design NLP and checking its answer, shared by the mission optimiser
(:mod:`glider_casadi.design.optimum`) and the robust one over model scenarios
(:mod:`glider_casadi.design.robust`).

:func:`solver` / :func:`solve`: IPOPT with exact derivatives, first its limited-memory Hessian,
then the exact one from that iterate; :func:`polish_trims`: the design projected into its box and
the trim equations re-solved there; :func:`verify_points`: every mission point re-verified by the
ordinary acceptance test and linearisation, and every constraint checked.

A problem handed to :func:`solver` provides ``z`` (unknowns), ``q`` (NLP parameters before the
objective scale), ``objective_expr``, ``sense`` ("max" | "min"), ``g`` (rows) and a dict
``_solvers`` where the built solvers are kept.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.design.metrics import get_metric, smooth_metric_function
from glider_casadi.design.problem import SPECIAL, DesignProblem, ParsedConstraint
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import GliderError, ModelError, TrimFailedError
from glider_casadi.parameters import with_parameters
from glider_casadi.stability import stability_margins
from glider_casadi.trim.verify import verified_trim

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

POLISH_TOL = 1e-13  # scaled residual of the trim equations after the polish at the projected design
POLISH_ITERATIONS = 5


def solver(problem: Any, kind: str, relaxed: tuple[int, ...] = (), hessian: str = "exact"):
    """IPOPT of ``problem`` (built once, cached on it): 'optimal' (objective, hard constraints)
    or 'phase1' (minimise the relaxation of the constraint rows ``relaxed``, every other row
    hard); ``hessian`` "exact" (the Lagrangian's Hessian, built with the solver: most of a spiral
    mission's build time and memory) or "limited-memory" (IPOPT's L-BFGS, no second
    derivatives). NLP parameters: [q, objective scale]."""
    key = (kind, relaxed, hessian)
    if key in problem._solvers:
        return problem._solvers[key]
    obj_scale = ca.SX.sym("objective_scale")
    par = ca.vertcat(problem.q, obj_scale)
    sign = -1.0 if problem.sense == "max" else 1.0
    if kind == "optimal":
        nlp = {"x": problem.z, "p": par, "f": sign * problem.objective_expr / obj_scale, "g": problem.g}
    else:
        s = ca.SX.sym("s", len(relaxed))
        g = ca.SX(problem.g)
        relax = ca.SX.zeros(problem.g.shape[0])
        relax[list(relaxed)] = s
        nlp = {"x": ca.vertcat(problem.z, s), "p": par, "f": ca.sum1(s), "g": ca.vertcat(g + relax, g - relax)}
    options = {**IPOPT_OPTIONS, "ipopt.hessian_approximation": hessian}
    if hessian == "limited-memory":
        options["ipopt.max_iter"] = LIMITED_MEMORY_ITERATIONS
    problem._solvers[key] = ca.nlpsol(f"design_{kind}", "ipopt", nlp, options)
    return problem._solvers[key]


def solve(problem: Any, kind: str, relaxed: tuple[int, ...] = (), **arguments) -> tuple[dict, dict]:
    """(solution, IPOPT stats) of the problem ``kind``: first with the limited-memory Hessian
    (cheap to build and to iterate); if that does not converge to IPOPT's full tolerance within
    LIMITED_MEMORY_ITERATIONS, from its last iterate with the exact Hessian (built then), which
    then answers."""
    first = solver(problem, kind, relaxed, "limited-memory")
    sol = first(**arguments)
    stats = first.stats()
    if stats.get("return_status") == "Solve_Succeeded":
        return sol, stats
    exact = solver(problem, kind, relaxed, "exact")
    sol = exact(**{**arguments, "x0": sol["x"]})
    return sol, {**exact.stats(), "iter_count": exact.stats().get("iter_count", 0) + stats.get("iter_count", 0)}


def polish_trims(problem: DesignProblem, z: np.ndarray, lbz, ubz, lbg, q) -> np.ndarray:
    """The optimum with its design entries projected into their box (IPOPT may end a bound
    1e-10 outside) and the trim and flight-path equations of every point re-solved there by
    Gauss-Newton in the free steady variables (least-change steps), from IPOPT's values."""
    nd = len(problem.index)
    z = np.array(z, float)
    z[:nd] = np.clip(z[:nd], lbz[:nd], ubz[:nd])
    free = nd + np.nonzero(lbz[nd:] < ubz[nd:])[0]
    equalities = problem.function("equalities")
    best, best_norm = z.copy(), math.inf
    for _ in range(POLISH_ITERATIONS):
        residual, jac = equalities(z, q)
        r = np.array(residual).ravel() - lbg[problem.equalities]
        norm = float(np.max(np.abs(r), initial=0.0))
        if not norm < best_norm:  # (also NaN)
            break
        best, best_norm = z.copy(), norm
        if norm <= POLISH_TOL:
            break
        step = np.linalg.lstsq(np.array(jac.full())[:, free], -r, rcond=None)[0]
        z[free] += step
    return best


def verify_points(problem: DesignProblem, points, constraints: tuple[ParsedConstraint, ...], z, p_opt, t0):
    """Re-verify every mission point at the optimum: trim residual and limits by the ordinary
    acceptance test, eigenvalues and margins by the ordinary linearisation, every constraint."""
    model = problem.model
    trims, metrics = [], []
    nd = len(problem.index)
    try:
        with_parameters(model.vehicle, p_opt)
    except GliderError as exc:
        raise TrimFailedError(f"the optimum is not a valid vehicle: {exc}", status="verification") from None
    names = {c[0] for c in constraints if c[0] not in SPECIAL}
    if problem.metric:
        names.add(problem.metric)
    for k, pt in enumerate(points):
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
        for name in sorted(names):
            if pt.kind in get_metric(name).kinds:
                values[name] = numeric_metric(model, name, w, p_opt)
        trims.append(trim)
        metrics.append(values)
    for name, lo, hi, index in constraints:
        for k in [index] if index is not None else range(len(points)):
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


def numeric_metric(model: GliderModel, name: str, w: np.ndarray, p: np.ndarray) -> float:
    return float(smooth_metric_function(model, (name,))(w, p))
