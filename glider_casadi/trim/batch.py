"""Batched glides: many square glide problems solved together by mapped Newton kernel calls.

Each point is a :class:`GlideRequest` with its own parameter vector. Points are solved in
rounds: a point whose nearest solved neighbour (in the given order) is known starts from that
neighbour's solution; all such points of a round share one mapped Newton solve (each point
iterating to its own convergence), and are accepted only by the same verification as a single trim.
Points that do not converge in the batch are solved one by one (warm-started, then cold, so
their failures carry the single solver's reason). The result depends only on the points and
their order, never on how many processes run them.
"""

from __future__ import annotations

import bisect
import time

import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import GliderError, TrimFailedError
from glider_casadi.trim.check import CHECK_INSIDE
from glider_casadi.trim.functions import trim_functions
from glider_casadi.trim.glide import solve_steady_glide
from glider_casadi.trim.point import TrimPoint, steady_variables
from glider_casadi.trim.request import GlideRequest
from glider_casadi.trim.solve import newton_fixed
from glider_casadi.trim.verify import verified_trim


@synchronized
def solve_glide_batch(
    model: GliderModel, requests: list[GlideRequest | None], ps: np.ndarray, arguments: list[dict]
) -> list[TrimPoint | GliderError | None]:
    """Trims of the glide ``requests`` (None: skipped) under the rows of ``ps``; ``arguments``
    are each point's keyword arguments of :func:`solve_steady_glide` (for the one-by-one
    fallback). Returns per point a verified TrimPoint, the GliderError that refused it, or None
    for a skipped point."""
    n = len(requests)
    results: list[TrimPoint | GliderError | None] = [None] * n
    pending = [i for i in range(n) if requests[i] is not None]
    if not pending:
        return results
    solved: dict[int, np.ndarray] = {}

    def single(i: int, warm: TrimPoint | None) -> None:
        try:
            trim = solve_steady_glide(model, p=ps[i], warm_start=warm, **arguments[i])
        except GliderError as exc:
            if warm is None or not isinstance(exc, TrimFailedError):  # a verdict does not depend on the start
                results[i] = exc
                return
            return single(i, None)
        results[i] = trim
        solved[i] = steady_variables(trim)

    single(pending.pop(0), None)  # the seed: one ordinary cold solve
    while pending:
        ordered = sorted(solved)
        starts = {i: _nearest_in(i, ordered) for i in pending}
        batch = [i for i in pending if starts[i] is not None]
        if not batch:
            break
        converged = _newton_round(model, requests, ps, batch, starts, solved)
        for i in batch:
            trim = converged.get(i)
            if isinstance(trim, TrimPoint):
                results[i] = trim
                solved[i] = steady_variables(trim)
        remaining = [i for i in pending if i not in converged]
        if len(remaining) == len(pending):
            break
        pending = remaining
    for i in pending:  # one by one: warm from the nearest solved point, then cold
        nearest = _nearest(i, solved)
        warm = results[nearest] if nearest is not None else None
        single(i, warm if isinstance(warm, TrimPoint) else None)
    return results


def _nearest(i: int, solved: dict[int, np.ndarray]) -> int | None:
    """The solved point closest to i in order (earlier first on ties)."""
    if not solved:
        return None
    return min(solved, key=lambda j: (abs(j - i), j > i))


def _nearest_in(i: int, ordered: list[int]) -> int | None:
    """:func:`_nearest` of i among the sorted solved points ``ordered`` (a bisection instead of a
    scan of them all)."""
    if not ordered:
        return None
    at = bisect.bisect_left(ordered, i)
    below = ordered[at - 1] if at > 0 else None
    above = ordered[at] if at < len(ordered) else None
    if above is None or (below is not None and i - below <= above - i):
        return below
    return above


def _newton_round(model: GliderModel, requests, ps, batch, starts, solved) -> dict[int, TrimPoint]:
    """One mapped Newton solve over ``batch`` (grouped by problem size); the verified trims by point."""
    t0 = time.perf_counter()
    out: dict[int, TrimPoint] = {}
    groups: dict[int, list[int]] = {}
    for i in batch:
        groups.setdefault(len(requests[i].free_vars), []).append(i)
    s = trim_functions(model)
    for k, members in groups.items():
        w0, fixed = [], []
        for i in members:
            req = requests[i]
            start, f = newton_fixed(
                model, "glide", req.start(solved[starts[i]]), req.free_vars, req.rows, ps[i], sin_gamma=req.sin_gamma
            )
            w0.append(start)
            fixed.append(f)
        w, ok, (checked,) = s.kernel("glide", k).solve(np.array(w0).T, np.array(fixed).T)
        elapsed = (time.perf_counter() - t0) / max(len(batch), 1)
        for col, i in enumerate(members):
            if not (ok[col] and checked[CHECK_INSIDE, col] == 1.0):
                continue
            try:
                out[i] = verified_trim(
                    model,
                    "glide",
                    w[:, col].copy(),
                    ps[i],
                    "Newton_Converged",
                    0,
                    time.perf_counter() - elapsed,
                    "newton-batch",
                    targets=requests[i].targets,
                    checked=checked[:, col].copy(),
                )
            except GliderError:
                continue  # left to the one-by-one solve, which classifies it
    return out


__all__ = ["solve_glide_batch"]
