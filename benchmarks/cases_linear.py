"""Linearisation and LQR cases at the -25 deg reference glide.

* linearize: glider_casadi.linearize (exact CasADi Jacobians, 12 states, all inputs) vs central
  finite differences of model.f and vs python-control's ``linearize`` (forward differences,
  step 1e-6) of the same system; accuracy: error relative to the exact Jacobian (reported only,
  differences cannot reach the exact value).
* LQR: glider_casadi.design_lqr on the longitudinal model (Bryson weights) vs
  ``scipy.linalg.solve_continuous_are`` and K = R^-1 B^T P; accuracy: relative Riccati residual.
"""

from __future__ import annotations

import numpy as np
from control import linearize as control_linearize
from scipy.linalg import solve_continuous_are

import glider_casadi as gc
from benchmarks.harness import Accuracy, Candidate, Settings, case, compare
from benchmarks.problems import PRESETS, preset
from glider_casadi.trim import RESIDUAL_TOL

# central-difference step relative to max(1, |z|): the cube root of machine epsilon
FD_STEP = np.finfo(float).eps ** (1 / 3)
JACOBIAN_ACCURACY = Accuracy("max abs error of [A B] / max abs exact entry", None)
RICCATI_ACCURACY = Accuracy("relative Riccati residual", RESIDUAL_TOL)


def central_differences(model: gc.GliderModel, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A = df/dx and B = df/du [SI] by central differences of model.f (step FD_STEP max(1, |z_i|))."""
    z = np.concatenate([x, u])
    columns = []
    for i in range(z.size):
        step = FD_STEP * max(1.0, abs(z[i]))
        plus, minus = z.copy(), z.copy()
        plus[i] += step
        minus[i] -= step
        columns.append((model.xdot(plus[:12], plus[12:]) - model.xdot(minus[:12], minus[12:])) / (2 * step))
    jacobian = np.column_stack(columns)
    return jacobian[:, :12], jacobian[:, 12:]


def _jacobian_error(ab: tuple[np.ndarray, np.ndarray], exact: gc.LinearModel) -> float:
    """Largest entry error of [A B] relative to the largest entry of the exact [A B]."""
    reference = np.hstack([exact.A, exact.B])
    return float(np.abs(np.hstack(ab) - reference).max() / np.abs(reference).max())


@case
def linearize(settings: Settings) -> list[dict]:
    """Full 12-state linearisation at the reference glide."""
    rows = []
    for name in PRESETS:
        p = preset(name)
        glide = p.glide
        project = Candidate(
            "project", lambda: gc.linearize(p.model, glide), lambda lin, exact: _jacobian_error((lin.A, lin.B), exact)
        )
        differences = Candidate(
            "finite-differences", lambda: central_differences(p.model, glide.x, glide.u), _jacobian_error
        )
        python_control = Candidate(
            "python-control-linearize",
            lambda: control_linearize(p.iosys, glide.x, glide.u),
            lambda ss, exact: _jacobian_error((ss.A, ss.B), exact),
        )
        rows += compare(f"linearize-full [{name}]", settings, project, [differences, python_control], JACOBIAN_ACCURACY)
    return rows


def riccati_residual(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, gain_p: np.ndarray) -> float:
    """||A^T P + P A - P B R^-1 B^T P + Q|| / max(1, ||Q||, ||P||) (Frobenius norms)."""
    res = a.T @ gain_p + gain_p @ a - gain_p @ b @ np.linalg.solve(r, b.T @ gain_p) + q
    return float(np.linalg.norm(res) / max(1.0, float(np.linalg.norm(q)), float(np.linalg.norm(gain_p))))


def care_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """LQR gain K = R^-1 B^T P and Riccati solution P from scipy's CARE solver."""
    solution = solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ solution), solution


@case
def lqr(settings: Settings) -> list[dict]:
    """LQR on the longitudinal model (default longitudinal inputs, Bryson weights)."""
    rows = []
    for name in PRESETS:
        p = preset(name)
        lin = gc.linearize(p.model, p.glide, "longitudinal")
        q, r = gc.bryson_weights(lin)
        project = Candidate(
            "project", lambda: gc.design_lqr(lin, q, r), lambda d, _: riccati_residual(lin.A, lin.B, q, r, d.P)
        )
        baseline = Candidate(
            "scipy-care",
            lambda: care_gain(lin.A, lin.B, q, r),
            lambda kp, _: riccati_residual(lin.A, lin.B, q, r, kp[1]),
        )
        rows += compare(f"lqr-longitudinal [{name}]", settings, project, [baseline], RICCATI_ACCURACY)
    return rows
