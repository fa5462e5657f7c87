"""The start of a mission design optimisation: a design of the box that flies every mission
point, and those trims by the ordinary solvers (the NLP's initial guess).

The baseline design is tried first; when it cannot fly the mission, the box centre and then
START_DESIGNS deterministic space-filling designs (a Halton sequence) are tried in turn, and the
first design where every mission point trims starts the optimisation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from glider_casadi.design.mission import MissionPoint
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import DesignInfeasibleError, GliderError, ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import TrimPoint
from glider_casadi.trim.glide import solve_steady_glide
from glider_casadi.trim.spiral import solve_steady_spiral

START_DESIGNS = 8  # designs tried after the baseline and the box centre
PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53)


@dataclass(frozen=True)
class Start:
    """The start of an optimisation: the parameter vector (the baseline's undesigned entries),
    the trims of every mission point there, and what the start search did (None when the
    baseline flies the mission)."""

    p: np.ndarray
    trims: tuple[TrimPoint, ...]
    search: dict[str, Any] | None = None


def check_design_bounds(model: GliderModel, design: dict, p0: np.ndarray) -> None:
    """Refuse malformed design bounds, a baseline outside the box and bounds that describe
    invalid vehicles. (Actuator limits, e.g. the sliding-mass rail ``mass.movable.x_range[1]`` or
    the pump capacity ``mass.ballast.net_buoyancy_range[1]``, may be designed: the NLP's limit
    rows are expressions of the design.)"""
    if not isinstance(design, dict) or not design:
        raise ModelError(f"design must map dotted parameter names to (lower, upper), got {design!r}")
    for name, bounds in design.items():
        i = model.param_index(name)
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


def _trim(model: GliderModel, point: MissionPoint, p: np.ndarray) -> TrimPoint:
    """The ordinary trim of one mission point under p."""
    kwargs = {**point.targets, **point.held}
    return (solve_steady_glide if point.kind == "glide" else solve_steady_spiral)(model, p=p, **kwargs)


def start_trims(model: GliderModel, points: Sequence[MissionPoint], p0: np.ndarray) -> list[TrimPoint]:
    """Trims of the mission at the design ``p0`` by the ordinary solvers (the initial guess);
    DesignInfeasibleError names the first point without one (the trim's error as its cause)."""
    trims = []
    for k, pt in enumerate(points):
        try:
            trims.append(_trim(model, pt, p0))
        except GliderError as exc:
            raise DesignInfeasibleError(
                f"mission point {k} ({pt.describe()}) has no trim at the starting design, so the optimisation "
                f"has no start: {exc}"
            ) from exc
    return trims


def halton(n: int, dimension: int) -> np.ndarray:
    """``n`` points (n x dimension, in (0, 1)) of the Halton sequence from its second (its first,
    1/2 in base 2, would repeat the box centre of a one-variable design, tried on its own)."""
    if dimension > len(PRIMES):
        raise ModelError(f"a start search over more than {len(PRIMES)} design variables is not supported")
    out = np.empty((n, dimension))
    for j in range(dimension):
        base = PRIMES[j]
        for i in range(n):
            k, f, value = i + 2, 1.0, 0.0
            while k > 0:
                f /= base
                value += f * (k % base)
                k //= base
            out[i, j] = value
    return out


def find_start(model: GliderModel, design: dict, points: Sequence[MissionPoint], p0: np.ndarray) -> Start:
    """The baseline's trims, or when it cannot fly the mission (no trim, or none within the
    limits) those of the first of the box centre and START_DESIGNS Halton designs that can.

    Raises DesignInfeasibleError when none can (saying how many were tried) and the baseline's
    error unchanged when it is not about the flight (a malformed mission point)."""
    try:
        return Start(p0.copy(), tuple(start_trims(model, points, p0)))
    except DesignInfeasibleError as exc:
        if not isinstance(exc.__cause__, (TrimInfeasibleError, TrimFailedError)):
            raise
        baseline_failure = str(exc)
    names = list(design)
    index = [model.param_index(n) for n in names]
    lo = np.array([design[n][0] for n in names], float)
    hi = np.array([design[n][1] for n in names], float)
    unit = np.vstack([np.full(len(names), 0.5), halton(START_DESIGNS, len(names))])
    failures = []
    for tried, u in enumerate(unit, start=1):
        p = p0.copy()
        p[index] = lo + u * (hi - lo)
        values = {n: float(v) for n, v in zip(names, p[index], strict=True)}
        trims = []
        try:
            with_parameters(model.vehicle, p)
            for pt in points:
                trims.append(_trim(model, pt, p))
        except GliderError as exc:
            failures.append(f"at {values}, mission point {len(trims)}: {exc}")
            continue
        search = {"baseline_failure": baseline_failure, "designs_tried": tried, "design": values}
        return Start(p, tuple(trims), search)
    raise DesignInfeasibleError(
        f"{baseline_failure}; none of {len(unit)} further starting designs in the box (its centre and "
        f"{START_DESIGNS} space-filling designs) flies every mission point either ({failures[0]}); widen the "
        f"design bounds or change the mission"
    )
