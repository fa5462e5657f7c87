"""Pareto fronts of two mission objectives by the epsilon-constraint method."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from glider_casadi.design.mission import parse_mission
from glider_casadi.design.optimum import optimize_problem
from glider_casadi.design.problem import Constraint, design_problem, parse_objective
from glider_casadi.design.start import check_design_bounds, find_start
from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import GliderError, ModelError
from glider_casadi.trim.point import steady_variables

if TYPE_CHECKING:
    import xarray


def _decision_vector(names, result) -> np.ndarray:
    """The NLP's unknowns at a result: design values, then every point's steady motion w."""
    return np.concatenate([[result.design[k] for k in names]] + [steady_variables(t) for t in result.trims])


@synchronized
def pareto(
    model: GliderModel,
    *,
    design: dict[str, tuple[float, float]],
    mission: list[dict],
    objectives: tuple,
    n: int = 11,
    constraints: Sequence[Constraint] = (),
    p: np.ndarray | None = None,
) -> xarray.Dataset:
    """Pareto front of ``objectives = (a, b)`` (each as ``objective`` of
    :func:`glider_casadi.optimize_design`) by the epsilon-constraint method: the two single
    optima fix the range of b; at ``n`` levels of b from a's optimum to b's, a is optimised with
    b held at least as good as the level, warm-started from the previous point. Every point is a
    re-verified optimum; a level without one is NaN with its reason in ``failure``.

    Returns an xarray.Dataset over ``point`` with ``objective_a``, ``objective_b``, each design
    parameter (by dotted name), ``status`` and ``failure``; attrs name the objectives.

    model: the GliderModel; design: ``{dotted parameter name: (lower, upper)}`` [SI]; mission:
    mission points as for :func:`optimize_design`; constraints: as for :func:`optimize_design`; p:
    parameter vector [SI] (default the model's).
    """
    import xarray as xr  # lazily, like the sweep: keeps `import glider_casadi` fast

    if not isinstance(objectives, (tuple, list)) or len(objectives) != 2:
        raise ModelError(f"objectives must be a pair (a, b), got {objectives!r}")
    if not isinstance(n, int) or n < 2:
        raise ModelError(f"n must be an integer >= 2, got {n!r}")
    obj_a, obj_b = objectives
    sense_b, _, _, description_b = parse_objective(obj_b)
    _, _, _, description_a = parse_objective(obj_a)
    p0 = model.check_p(p)
    check_design_bounds(model, design, p0)
    points = parse_mission(model, mission)
    along_a = design_problem(model, design, points, obj_a, constraints, secondary=obj_b)
    start = find_start(model, design, points, p0)  # a design flying the mission, and its trims: solved once
    best_a = optimize_problem(along_a, design, points, constraints, start)
    along_b = design_problem(model, design, points, obj_b, constraints)
    best_b = optimize_problem(along_b, design, points, constraints, start)
    z_a = _decision_vector(along_a.names, best_a)
    b_at_a = float(along_a.secondary_fn(z_a, p0))
    levels = np.linspace(b_at_a, best_b.objective_value, n)
    a_vals, b_vals = np.full(n, np.nan), np.full(n, np.nan)
    designs = {k: np.full(n, np.nan) for k in along_a.names}
    status, failure = [""] * n, [""] * n
    warm = z_a
    for i, level in enumerate(levels):
        logging.getLogger("glider_casadi").info("pareto: point %d of %d", i + 1, len(levels))
        bounds = (level, np.inf) if sense_b == "max" else (-np.inf, level)
        try:
            result = optimize_problem(along_a, design, points, constraints, start, secondary_bounds=bounds, warm=warm)
        except GliderError as exc:
            status[i], failure[i] = "failed", f"{type(exc).__name__}: {exc}"
            continue
        warm = _decision_vector(along_a.names, result)
        a_vals[i] = result.objective_value
        b_vals[i] = float(along_a.secondary_fn(warm, p0))
        for k in along_a.names:
            designs[k][i] = result.design[k]
        status[i] = result.status
    data = {
        "objective_a": ("point", a_vals),
        "objective_b": ("point", b_vals),
        "epsilon": ("point", levels),
        "status": ("point", np.array(status, dtype=object).astype(str)),
        "failure": ("point", np.array(failure, dtype=object).astype(str)),
    }
    data.update({k: ("point", v) for k, v in designs.items()})
    return xr.Dataset(
        data,
        coords={"point": np.arange(n)},
        attrs={
            "objective_a": description_a,
            "objective_b": description_b,
            "method": "epsilon-constraint, warm-started along the front",
        },
    )
