"""Linear metrics of many trims at once: one mapped CasADi call gives every trim's reduced
state matrix and force Jacobian, then NumPy evaluates eigenvalues and margins on the stack.

The per-trim definitions are those of :func:`glider_casadi.linearize.linearize` (``reduce=
"reduced"``) and :func:`glider_casadi.stability.stability_margins`: the same matrices, from the
same expressions (:func:`glider_casadi.linearize.jacobian_expressions` and the Jacobian of the
force vector F with respect to nu), evaluated by one ``Function.map`` over the batch instead of
one linearisation per trim and metric (a sweep's default metrics took 6.5 ms a point that way).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import casadi as ca
import numpy as np

from glider_casadi.dynamics import STATE_NAMES, GliderModel
from glider_casadi.errors import LinearizationError
from glider_casadi.linearize import REDUCTIONS, jacobian_expressions
from glider_casadi.steady_vehicle import require_moment_model
from glider_casadi.trim import TrimPoint

REDUCED = [STATE_NAMES.index(s) for s in REDUCTIONS["reduced"]]
ZERO_EIG = 1e-9  # eigenvalues smaller than this [1/s] are the cyclic (neutral) ones
_U, _V, _W, _P, _Q, _R = range(6)  # columns of dF/dnu


def linear_kernel(model: GliderModel) -> ca.Function:
    """``(x, u, p) -> (A, dF)``: the reduced 8-state A (states ``REDUCTIONS["reduced"]``) and
    the Jacobian dF/dnu (6 x 6) of the force vector F of M nu_dot = F; built once per model
    structure. A steady-flight vehicle (no moment model) has none: ModelError, as ``linearize``."""
    require_moment_model(model.vehicle, "a linear (eigenvalue or stability-margin) metric")
    kernel = model.shared.get("linear_metric_kernel")
    if kernel is None:
        sym = getattr(ca, model.symbolic)
        x = sym.sym("x", 12)
        u = sym.sym("u", len(model.input_names))
        p = sym.sym("p", len(model.param_names))
        a, _, _ = jacobian_expressions(model, x, u, p)
        eta, nu = sym.sym("eta", 6), sym.sym("nu", 6)  # (MX differentiates by whole symbols only)
        force = ca.Function("force_jacobian", [eta, nu, u, p], [ca.jacobian(model.F(ca.vertcat(eta, nu), u, p), nu)])
        d_force = force(x[0:6], x[6:12], u, p)
        kernel = ca.Function(
            "linear_metric_kernel", [x, u, p], [a[REDUCED, REDUCED], d_force], ["x", "u", "p"], ["A", "dF"]
        )
        model.shared["linear_metric_kernel"] = kernel
    return kernel


def _stack(matrix: np.ndarray, n: int) -> np.ndarray:
    """(rows, n * cols) of a mapped output -> (n, rows, cols)."""
    rows, width = matrix.shape
    return matrix.reshape(rows, n, width // n).transpose(1, 0, 2)


class TrimBatch:
    """The linearisations of a list of verified trims, computed once on first use and shared by
    every batched metric of one evaluation (NaN rows where a trim's matrices are not finite)."""

    def __init__(self, model: GliderModel, trims: Sequence[TrimPoint]) -> None:
        self.model = model
        self.trims = list(trims)

    @cached_property
    def _matrices(self) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.trims)
        if n == 0:
            return np.zeros((0, 8, 8)), np.zeros((0, 6, 6))
        x = np.array([t.x for t in self.trims]).T
        u = np.array([t.u for t in self.trims]).T
        p = np.array([t.p for t in self.trims]).T
        a, d_force = linear_kernel(self.model).map(n)(x, u, p)
        return _stack(np.array(a), n), _stack(np.array(d_force), n)

    @property
    def A(self) -> np.ndarray:
        """Reduced state matrices (n, 8, 8) [SI]."""
        return self._matrices[0]

    @property
    def force_jacobian(self) -> np.ndarray:
        """dF/dnu (n, 6, 6) [SI]: the total derivatives of the stability margins."""
        return self._matrices[1]

    @cached_property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of each reduced A (n, 8) [1/s]; NaN rows where A is not finite."""
        a = self.A
        out = np.full(a.shape[:2], np.nan, dtype=complex)
        finite = np.isfinite(a).all(axis=(1, 2))
        if finite.any():
            out[finite] = np.linalg.eigvals(a[finite])
        return out


def max_real_eigenvalue(batch: TrimBatch) -> np.ndarray:
    """Largest real part of the reduced model's eigenvalues [1/s]."""
    return batch.eigenvalues.real.max(axis=1)


def _slowest_eigenvalue(batch: TrimBatch) -> np.ndarray:
    """Per trim the non-zero eigenvalue with the largest real part (NaN where there is none)."""
    eig = batch.eigenvalues
    moving = np.abs(eig) > ZERO_EIG  # (False for NaN)
    real = np.where(moving, eig.real, -np.inf)
    pick = eig[np.arange(eig.shape[0]), np.argmax(real, axis=1)]
    return np.where(moving.any(axis=1), pick, np.nan)


def slowest_mode_damping_ratio(batch: TrimBatch) -> np.ndarray:
    """Damping ratio -Re/|lambda| of the slowest mode [-]."""
    lam = _slowest_eigenvalue(batch)
    return -lam.real / np.abs(lam)


def slowest_mode_time_constant(batch: TrimBatch) -> np.ndarray:
    """Time constant 1/|Re| of the slowest mode [s] (inf for a neutral one)."""
    real = np.abs(_slowest_eigenvalue(batch).real)
    with np.errstate(divide="ignore"):
        return np.where(real == 0, np.inf, 1 / real)


def _glides_only(batch: TrimBatch) -> None:
    kinds = {t.kind for t in batch.trims}
    if kinds - {"glide"}:
        raise LinearizationError("straight-line margins are defined at a wings-level glide, got a spiral")


def horizontal_margin(batch: TrimBatch) -> np.ndarray:
    """G_H = 1 - N_v Y_r / (N_r Y_v) from total derivatives [-]."""
    _glides_only(batch)
    d = batch.force_jacobian
    return 1 - d[:, 5, _V] * d[:, 1, _R] / (d[:, 5, _R] * d[:, 1, _V])


def vertical_margin(batch: TrimBatch) -> np.ndarray:
    """G_V = 1 - M_w Z_q / (M_q Z_w) from total derivatives [-]."""
    _glides_only(batch)
    d = batch.force_jacobian
    return 1 - d[:, 4, _W] * d[:, 2, _Q] / (d[:, 4, _Q] * d[:, 2, _W])


def residual_norms(batch: TrimBatch) -> np.ndarray:
    """The verified trims' scaled residual norms [-]."""
    return np.array([t.residual_norm for t in batch.trims], float)


__all__ = [
    "TrimBatch",
    "linear_kernel",
    "max_real_eigenvalue",
    "slowest_mode_damping_ratio",
    "slowest_mode_time_constant",
    "horizontal_margin",
    "vertical_margin",
    "residual_norms",
]
