"""Step 3 of a trim, the solve: square problems by the Newton kernels (and the inverse spiral
with its branch test by the quasi-Newton kernel), problems with bounds or free choices by IPOPT
(fixed variables through their bounds, so one NLP per model serves every combination)."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.trim.check import CHECK_H_SPEED, CHECK_INSIDE
from glider_casadi.trim.context import parameter_context, residual_scales
from glider_casadi.trim.functions import SIN_GAMMA_ROW, trim_functions
from glider_casadi.trim.newton import MAX_ROUNDS
from glider_casadi.trim.point import ANGLE_MAX, BETA_MAX, RESIDUAL_TOL, SPEED_BOUNDS, STEADY_NAMES, YAW_RATE_MAX
from glider_casadi.trim.request import DirectInputs


def _bounds(model: GliderModel, fixed: dict[int, float], kind: str, p: np.ndarray):
    """Variable bounds: fixed entries pinned, controls within actuator limits."""
    c = parameter_context(model, p)
    lbw = [SPEED_BOUNDS[0], -c.max_alpha, -BETA_MAX, -ANGLE_MAX, -ANGLE_MAX, -YAW_RATE_MAX, *c.lower_list]
    ubw = [SPEED_BOUNDS[1], c.max_alpha, BETA_MAX, ANGLE_MAX, ANGLE_MAX, YAW_RATE_MAX, *c.upper_list]
    if kind == "glide":
        for i in (2, 3, 5):
            fixed.setdefault(i, 0.0)
    for i, value in fixed.items():
        lbw[i] = ubw[i] = value
    return np.array(lbw), np.array(ubw)


def ipopt_trim(
    model: GliderModel,
    kind: str,
    w0: np.ndarray,
    fixed: dict[int, float],
    p: np.ndarray,
    gamma: float | None,
    radius: float | None,
    direction: float,
    u_ref: np.ndarray,
    weights: np.ndarray,
    moment_balance: bool = True,
):
    """IPOPT trim from w0 with the entries ``fixed`` pinned (targets: sin gamma, radius); without
    the ``moment_balance`` the pitch-moment row of a glide is left free."""
    s = trim_functions(model)
    lbw, ubw = _bounds(model, dict(fixed), kind, p)
    w0 = np.clip(w0, lbw, ubw)
    scale = residual_scales(model, w0[0], p)
    params = np.concatenate([p, scale, [radius or 0.0, direction], u_ref, weights])
    n_f = 3 if kind == "glide" else 6
    lbg = np.zeros(n_f + 1 + (kind == "spiral"))
    ubg = lbg.copy()
    if gamma is None:
        lbg[n_f], ubg[n_f] = -np.inf, np.inf
    else:
        lbg[n_f] = ubg[n_f] = math.sin(gamma)
    if kind == "spiral" and radius is None:
        lbg[-1], ubg[-1] = -np.inf, np.inf
    if kind == "glide" and not moment_balance:
        lbg[2], ubg[2] = -np.inf, np.inf
    nlp = s.nlp(kind)
    sol = nlp(x0=w0, p=params, lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg)
    stats = nlp.stats()
    return np.array(sol["x"]).ravel(), stats.get("return_status", "unknown"), int(stats.get("iter_count", 0))


def ipopt_trim_or_fail(model, kind, *args, infeasible: str | None = None, **kwargs):
    """:func:`ipopt_trim`, raising TrimFailedError unless it converged; ``infeasible``: the message
    of the TrimInfeasibleError raised instead when IPOPT proves the problem infeasible."""
    w, status, iters = ipopt_trim(model, kind, *args, **kwargs)
    if infeasible is not None and status == "Infeasible_Problem_Detected":
        raise TrimInfeasibleError(f"{infeasible} (IPOPT: {status})")
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        raise TrimFailedError(
            f"IPOPT did not find the {kind} trim: status {status} after {iters} iterations",
            status=status,
            last_iterate=dict(zip(STEADY_NAMES + model.input_names, map(float, w), strict=True)),
        )
    return w, status, iters


def square_newton(
    model: GliderModel,
    kind: str,
    w0: np.ndarray,
    free: Sequence[int],
    rows: Sequence[int],
    p: np.ndarray,
    sin_gamma: float = 0.0,
    radius: float = 0.0,
    direction: float = 1.0,
    rounds: int = MAX_ROUNDS,
) -> tuple[np.ndarray, bool, np.ndarray]:
    """Solve the rows ``rows`` of the ``kind`` equations (glide: 3 longitudinal force rows, sin gamma;
    spiral: 6 force rows, sin gamma, radius) for the entries ``free`` of w, the others held at w0's
    values; targets sin_gamma and radius [m] with turn ``direction``. Returns (w, ok, checked): ok
    only for a converged root inside the speed, angle and actuator box; checked the check vector
    at w (for :func:`verified_trim`); ``rounds``: at most that many kernel calls (a cheap first
    try gives up early)."""
    if len(free) != len(rows):
        raise ModelError(f"a square Newton solve needs as many unknowns as equations, got {len(free)} and {len(rows)}")
    w0, fixed = newton_fixed(model, kind, w0, free, rows, p, sin_gamma, radius, direction)
    w, converged, (checked,) = trim_functions(model).kernel(kind, len(free)).solve_one(w0, fixed, rounds)
    return w, converged and checked[CHECK_INSIDE] == 1.0, checked


def newton_fixed(
    model: GliderModel,
    kind: str,
    w0: np.ndarray,
    free,
    rows,
    p: np.ndarray,
    sin_gamma: float = 0.0,
    radius: float = 0.0,
    direction: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The start w0 (as floats) and the ``fixed`` vector of :meth:`TrimFunctions.kernel` of a square
    problem: the ``rows`` of the ``kind`` equations solved for the entries ``free`` of w, scaled at
    w0's speed."""
    w0 = np.asarray(w0, float)
    selection, goal = _selection(kind, len(w0), tuple(free), tuple(rows))
    n_p, n_s = len(p), len(selection)
    fixed = np.empty(n_p + 3 + n_s + len(goal))  # [p, (v_scale, radius, direction), selection, goal]
    fixed[:n_p] = p
    fixed[n_p : n_p + 3] = (w0[0], radius, direction)
    fixed[n_p + 3 : n_p + 3 + n_s] = selection
    fixed[n_p + 3 + n_s :] = goal
    if sin_gamma:
        fixed[n_p + 3 + n_s + SIN_GAMMA_ROW[kind]] = sin_gamma
    return w0, fixed


@functools.lru_cache(maxsize=256)
def _selection(kind: str, n_w: int, free: tuple[int, ...], rows: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """[vec(select_vars), vec(select_rows)] of a square problem, and a zero goal vector."""
    m = 4 if kind == "glide" else 8
    select_vars = np.zeros((n_w, len(free)))
    select_vars[list(free), range(len(free))] = 1.0
    select_rows = np.zeros((len(rows), m))
    select_rows[range(len(rows)), list(rows)] = 1.0
    selection, goal = np.concatenate([select_vars.ravel(order="F"), select_rows.ravel(order="F")]), np.zeros(m)
    selection.flags.writeable = goal.flags.writeable = False  # (cached: shared by every caller)
    return selection, goal


GLIDE_STATE_VARS = [0, 1, 4]  # V, alpha, theta of a wings-level glide

SPIRAL_STATE_VARS = [0, 1, 2, 3, 4, 5]  # V, alpha, beta, phi, theta, Omega


def forward_newton(model: GliderModel, kind: str, guess: np.ndarray, u: np.ndarray, p: np.ndarray):
    """Forward problem (controls u given) by Newton from the guessed steady states; (w, ok)."""
    if kind == "glide":
        w0 = np.concatenate([[guess[0], guess[1], 0, 0, guess[2], 0], u])
        return square_newton(model, "glide", w0, GLIDE_STATE_VARS, [0, 1, 2], p)
    return square_newton(model, "spiral", np.concatenate([guess, u]), SPIRAL_STATE_VARS, list(range(6)), p)


def direct_inverse_spiral(model: GliderModel, inputs: DirectInputs) -> tuple[np.ndarray, np.ndarray] | None:
    """The inverse spiral by one solve from the start of ``inputs`` with the requested turn rate,
    or None.

    Accepted only on the branch from the glide: turning in the requested direction, and at half
    its turn input (the continuation's step problem, from half-way) a converged spiral turning
    the same way, less tightly; both solves are one call of the inverse-spiral kernel. Where the
    curvature is not monotonic in the turn input (near the tightest turn) this can be the root
    with the smaller input where the continuation, stepping past the tightest turn, returns the
    other. (w, checked) when accepted."""
    direction = inputs.direction
    w, converged, (checked, step_w, step_residual, step_checked) = (
        trim_functions(model)
        .inverse_spiral_kernel(*inputs.plan, inputs.k_turn)
        .solve_one(inputs.w0, inputs.fixed, rounds=1)
    )  # (QUASI_ITER iterations)
    rate, step_rate = float(w[5]) * direction, float(step_w[5]) * direction  # (> 0: turning as requested)
    if not (converged and checked[CHECK_INSIDE] == 1.0 and rate > 0 and w[6 + inputs.k_turn] != 0):
        return None
    if not (step_residual[0] <= RESIDUAL_TOL and step_checked[CHECK_INSIDE] == 1.0 and step_rate > 0):
        return None
    return (w, checked) if step_rate / step_checked[CHECK_H_SPEED] < rate / checked[CHECK_H_SPEED] else None
