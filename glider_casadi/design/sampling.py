"""Space-filling samples of a design box for sweeps (Latin hypercube, Sobol', Halton through
``scipy.stats.qmc``) and global (variance-based) sensitivity indices.

:func:`sample` gives a :class:`~glider_casadi.design.sweep_spec.PointList` that
:func:`glider_casadi.sweep` solves point by point. :func:`sobol_indices` estimates Sobol'
first-order and total indices from the Saltelli design of :func:`saltelli_points`
(Saltelli et al. 2010, "Variance based sensitivity analysis of model output", Comput. Phys.
Commun. 181: 259-270, table 2): with f_A, f_B the values at two independent samples A, B of N
points and f_ABi those at A with column i taken from B,

    V = Var([f_A, f_B]),   S_i = mean(f_B (f_ABi - f_A)) / V   (Saltelli 2010, eq. b),
    ST_i = mean((f_A - f_ABi)^2) / (2 V)                      (Jansen 1999, eq. f);

:func:`global_sensitivity` runs that design through a sweep and returns the indices of every
metric. Inputs are uniform on their bounds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from glider_casadi.arguments import choice_argument, seed_argument
from glider_casadi.design.sweep import sweep
from glider_casadi.design.sweep_spec import PointList
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import ModelError

if TYPE_CHECKING:
    import xarray as xr

METHODS = ("sobol", "latin-hypercube", "halton")
BOOTSTRAP = 200  # resamples for the confidence intervals of the indices
CONFIDENCE = 0.95


def _bounds(bounds: Mapping[str, Sequence[float]]) -> tuple[list[str], np.ndarray, np.ndarray]:
    if not isinstance(bounds, Mapping) or not bounds:
        raise ModelError(f"bounds must map names to (lower, upper), got {bounds!r}")
    names, lo, hi = [], [], []
    for name, pair in bounds.items():
        try:
            a, b = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise ModelError(f"bounds of {name!r} must be (lower, upper), got {pair!r}") from None
        if not (math.isfinite(a) and math.isfinite(b) and a < b):
            raise ModelError(f"bounds of {name!r} must be finite with lower < upper, got {pair!r}")
        names.append(str(name))
        lo.append(a)
        hi.append(b)
    return names, np.array(lo), np.array(hi)


def unit_sample(n: int, dimension: int, method: str = "sobol", seed: int | None = 0) -> np.ndarray:
    """``n`` points (n x dimension) in the unit cube by ``method``: "sobol" (scrambled Sobol';
    n a power of 2, which keeps its balance properties), "latin-hypercube" (one point in each of
    the n equal slices of every axis) or "halton" (scrambled); ``seed`` fixes the scrambling."""
    from scipy.stats import qmc

    if isinstance(n, (bool, np.bool_)) or not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ModelError(f"n must be a positive integer, got {n!r:.40}")
    choice_argument(method, METHODS, "method")
    seed = seed_argument(seed)
    if method == "sobol":
        if n & (n - 1):
            lower = 1 << (int(n).bit_length() - 1)
            raise ModelError(
                f"a Sobol' sample needs n a power of 2 (its balance properties), got {n}; use {lower} or "
                f"{2 * lower}, or method='latin-hypercube'"
            )
        return qmc.Sobol(dimension, scramble=True, seed=seed).random_base2(int(n).bit_length() - 1)
    if method == "latin-hypercube":
        return qmc.LatinHypercube(dimension, seed=seed).random(n)
    return qmc.Halton(dimension, scramble=True, seed=seed).random(n)


def sample(bounds: Mapping[str, Sequence[float]], n: int, method: str = "sobol", seed: int | None = 0) -> PointList:
    """``n`` points spread over the box ``bounds`` {name: (lower, upper)} (vehicle parameters and
    operating-point quantities as in a sweep grid, SI, radians) by ``method`` ("sobol",
    "latin-hypercube", "halton"; see :func:`unit_sample`), as a PointList for
    :func:`glider_casadi.sweep`; ``seed`` fixes the scrambling (None: fresh)."""
    names, lo, hi = _bounds(bounds)
    unit = unit_sample(n, len(names), method, seed)
    return PointList({name: lo[j] + unit[:, j] * (hi[j] - lo[j]) for j, name in enumerate(names)})


def saltelli_points(bounds: Mapping[str, Sequence[float]], n: int, seed: int | None = 0) -> PointList:
    """The Saltelli design of ``n`` base points (a power of 2) for d inputs: A (n), B (n), then
    AB_1 ... AB_d (n each, A with column i from B), n (d + 2) points in that order; A and B are
    the two halves of one scrambled Sobol' sample in 2d dimensions."""
    names, lo, hi = _bounds(bounds)
    d = len(names)
    both = unit_sample(n, 2 * d, "sobol", seed)
    a, b = both[:, :d], both[:, d:]
    blocks = [a, b]
    for i in range(d):
        ab = a.copy()
        ab[:, i] = b[:, i]
        blocks.append(ab)
    unit = np.vstack(blocks)
    return PointList({name: lo[j] + unit[:, j] * (hi[j] - lo[j]) for j, name in enumerate(names)})


@dataclass(frozen=True)
class SobolIndices:
    """First-order (``first``) and total (``total``) Sobol' indices by input name [-], their
    bootstrap confidence intervals (``first_interval``, ``total_interval``: (low, high) at
    ``CONFIDENCE``), the output variance and the number of base points used (rows with a NaN,
    e.g. a failed trim, are left out: ``n_dropped``)."""

    names: tuple[str, ...]
    first: dict[str, float]
    total: dict[str, float]
    first_interval: dict[str, tuple[float, float]]
    total_interval: dict[str, tuple[float, float]]
    variance: float
    n_used: int
    n_dropped: int


def _estimates(fa: np.ndarray, fb: np.ndarray, fab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    variance = np.var(np.concatenate([fa, fb]))
    first = np.mean(fb[:, None] * (fab - fa[:, None]), axis=0) / variance
    total = 0.5 * np.mean((fa[:, None] - fab) ** 2, axis=0) / variance
    return first, total


def sobol_indices(values: Any, n: int, names: Sequence[str], seed: int | None = 0) -> SobolIndices:
    """Sobol' indices from the outputs ``values`` (n (d + 2)) at :func:`saltelli_points` (same
    order) for the inputs ``names`` (see the module text for the estimators)."""
    f = np.asarray(values, float).ravel()
    d = len(names)
    if f.size != n * (d + 2):
        raise ModelError(f"values must hold n (d + 2) = {n * (d + 2)} outputs for n = {n}, d = {d}; got {f.size}")
    blocks = f.reshape(d + 2, n)
    fa, fb, fab = blocks[0], blocks[1], blocks[2:].T
    keep = np.isfinite(fa) & np.isfinite(fb) & np.all(np.isfinite(fab), axis=1)
    if keep.sum() < 2:
        raise ModelError(f"sobol_indices needs at least two complete rows (A, B, every AB_i finite), got {keep.sum()}")
    fa, fb, fab = fa[keep], fb[keep], fab[keep]
    if not np.var(np.concatenate([fa, fb])) > 0:
        raise ModelError("the output does not vary over the sample: its Sobol' indices are undefined")
    first, total = _estimates(fa, fb, fab)
    rng = np.random.default_rng(seed)
    m = fa.size
    boot = [_estimates(fa[r], fb[r], fab[r]) for r in (rng.integers(0, m, m) for _ in range(BOOTSTRAP))]
    q = [(1 - CONFIDENCE) / 2 * 100, (1 + CONFIDENCE) / 2 * 100]
    first_ci = np.percentile([b[0] for b in boot], q, axis=0)
    total_ci = np.percentile([b[1] for b in boot], q, axis=0)
    return SobolIndices(
        tuple(names),
        {name: float(first[i]) for i, name in enumerate(names)},
        {name: float(total[i]) for i, name in enumerate(names)},
        {name: (float(first_ci[0, i]), float(first_ci[1, i])) for i, name in enumerate(names)},
        {name: (float(total_ci[0, i]), float(total_ci[1, i])) for i, name in enumerate(names)},
        float(np.var(np.concatenate([fa, fb]))),
        int(m),
        int(n - m),
    )


def sobol_indices_of(
    function: Callable[[np.ndarray], np.ndarray], bounds: Mapping[str, Sequence[float]], n: int, seed: int | None = 0
) -> SobolIndices:
    """Sobol' indices of a vectorised ``function(X) -> values`` (X: points x inputs, columns in
    the order of ``bounds``) with ``n`` base points."""
    points = saltelli_points(bounds, n, seed)
    x = np.column_stack(list(points.columns.values()))
    return sobol_indices(function(x), n, list(points.columns), seed)


def global_sensitivity(
    model: GliderModel,
    bounds: Mapping[str, Sequence[float]],
    n: int = 256,
    *,
    operating_point: Mapping[str, Any],
    metrics: Sequence[str],
    seed: int | None = 0,
    **sweep_options: Any,
) -> tuple[dict[str, SobolIndices], xr.Dataset]:
    """Sobol' indices of sweep ``metrics`` with respect to the inputs in ``bounds`` (vehicle
    parameters and operating-point quantities, uniform on their bounds): the Saltelli design of
    ``n`` base points (n (d + 2) trims) swept with ``operating_point`` (and ``sweep_options``
    such as ``workers``) on ``model`` (a GliderModel); failed points leave their rows out
    (``n_dropped``); ``seed`` fixes the Sobol' scrambling. Returns ({metric: SobolIndices}, the
    sweep Dataset)."""
    points = saltelli_points(bounds, n, seed)
    ds = sweep(model, points, operating_point=operating_point, metrics=metrics, **sweep_options)
    names = list(points.columns)
    return {m: sobol_indices(ds[m].values, n, names, seed) for m in metrics}, ds


__all__ = [
    "METHODS",
    "SobolIndices",
    "global_sensitivity",
    "sample",
    "saltelli_points",
    "sobol_indices",
    "sobol_indices_of",
    "unit_sample",
]
