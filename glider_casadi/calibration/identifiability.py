"""Covariance and identifiability of a least-squares fit, judged from the correlation matrix and the
relative standard errors (not from the raw information matrix, whose condition number mixes the
parameters' units: a 0.052 m^3 hull volume beside a 53 kg mass made a well-posed fit look
singular).

With J the Jacobian of the weighted residuals in scaled parameters and s^2 the residual variance,
the covariance is s^2 (J^T J)^-1 (independent residuals assumed: filtered 1 Hz records are
autocorrelated, so the standard errors are lower bounds). A parameter is reported as not
identifiable when

* the targets do not depend on it (its column of J is zero to 1e-12 of the largest: ineffective);
* its correlation with another fitted parameter exceeds ``MAX_CORRELATION`` in magnitude
  (the data fix only a combination of the two);
* the correlation matrix has a condition number above ``MAX_CORRELATION_CONDITION`` (a
  combination of three or more is nearly collinear, although no pair is);
* its relative standard error se/|value| exceeds ``MAX_RELATIVE_ERROR`` (the data do not fix
  even its size), for parameters whose starting value is not zero (an offset that starts at zero,
  such as a VBD bias, has no relative scale and is judged by the correlations only).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

MAX_CORRELATION = 0.995
MAX_CORRELATION_CONDITION = 1e3
MAX_RELATIVE_ERROR = 1.0
DEAD_COLUMN = 1e-12


def fit_statistics(
    J: Any, r: np.ndarray, scale: np.ndarray, names: Sequence[str], values: np.ndarray, initial: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, list[str]]:
    """Covariance (in the parameters' own units), standard errors, correlation, the correlation
    matrix's condition number and the identifiability notes (empty: identifiable) of a fit with
    residuals ``r`` and Jacobian ``J`` with respect to the parameters divided by ``scale``."""
    k = len(names)
    A = J.T @ J
    A = A.toarray() if hasattr(A, "toarray") else np.asarray(A)  # a sparse Jacobian's information matrix
    dof = max(r.size - k, 1)
    sigma2 = float(r @ r) / dof
    notes = []
    column = np.sqrt(np.diag(A))
    dead = [names[int(i)] for i in np.nonzero(column <= DEAD_COLUMN * max(column.max(initial=0.0), 1e-300))[0]]
    if dead:
        notes.append(f"the targets do not depend on {dead}: not identifiable from these data")
        cov_scaled = np.full(A.shape, np.nan)
    else:
        d = 1.0 / column  # equilibrate before inverting (the scaled units still differ)
        try:
            cov_scaled = sigma2 * (d[:, None] * np.linalg.inv(d[:, None] * A * d[None, :]) * d[None, :])
        except np.linalg.LinAlgError:
            cov_scaled = np.full(A.shape, np.nan)
    cov = cov_scaled * np.outer(scale, scale)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    condition = math.inf
    if np.all(np.isfinite(corr)):
        condition = float(np.linalg.cond(corr))
    elif not dead:
        notes.append(f"the information matrix is singular: {list(names)} are not separately identifiable")
    pairs = False
    for i in range(k):
        for j in range(i + 1, k):
            if abs(corr[i, j]) > MAX_CORRELATION:
                pairs = True
                notes.append(
                    f"{names[i]} and {names[j]} are correlated by {corr[i, j]:+.4f} (|r| > {MAX_CORRELATION}): the "
                    "data fix only a combination of them"
                )
    if not pairs and not dead and math.isfinite(condition) and condition > MAX_CORRELATION_CONDITION:
        notes.append(
            f"the correlation matrix is near-singular (condition number {condition:.3g} > "
            f"{MAX_CORRELATION_CONDITION:g}): a combination of {list(names)} is not identifiable"
        )
    for i in range(k):
        if initial[i] != 0 and values[i] != 0 and se[i] > MAX_RELATIVE_ERROR * abs(values[i]):
            notes.append(
                f"{names[i]} = {values[i]:.6g} has a standard error of {se[i]:.3g} (more than "
                f"{MAX_RELATIVE_ERROR:g} x its value): the data do not fix it"
            )
    return cov, se, corr, condition, notes
