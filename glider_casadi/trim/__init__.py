"""Steady glides and steady spirals of the full 6-DOF model (physics.md §6, §7).

A steady motion is parametrised by w = [V, alpha, beta, phi, theta, Omega, u], with
nu1 = V [ca cb, sb, sa cb] and nu2 = Omega R^T e3 (rotation about the inertial vertical),
and imposes the force residual F = 0 (M drops out). Wings-level glides are the special case
beta = phi = Omega = 0 with the longitudinal rows of F.

* Square problems (forward glides and spirals, inverse glides with two free controls, inverse
  spirals with their branch test, the steps of inverse-spiral continuation) are solved by
  Newton kernels (CasADi ``fast_newton``, or for the inverse spiral a quasi-Newton solve, and
  the acceptance check in one call; compiled to C in the background once hot when a compiler
  exists, see ``newton``), with IPOPT as the fallback when the root leaves the admissible box.
* Inverse problems with more free controls than equations use IPOPT; held variables are
  fixed through their bounds, so one NLP per model serves every combination.

Modules: ``point`` (TrimPoint, kinematics), ``context`` (numbers read from p, residual
scales), ``check`` (the acceptance check as one function), ``newton`` (kernels, compiled
path), ``batch`` (batched glides), ``solvers``
(functions and solvers built once per model, bounds, the acceptance test), ``envelope`` (polar,
admissible glides), ``glide``, ``spiral``, ``branches`` (every root of an inverse glide). A trim
is returned only after its scaled residual is below ``RESIDUAL_TOL``.
"""

from glider_casadi.trim.branches import glide_branches
from glider_casadi.trim.envelope import (
    GlideEnvelope,
    GlidePolar,
    best_glide,
    glide_envelope,
    glide_polar,
    max_glide_speed,
)
from glider_casadi.trim.glide import solve_steady_glide
from glider_casadi.trim.point import (
    ANGLE_MAX,
    BETA_MAX,
    MIN_YAW_RATE,
    RESIDUAL_TOL,
    SPEC_TOL,
    SPEED_BOUNDS,
    STEADY_NAMES,
    YAW_RATE_MAX,
    TrimPoint,
    sink_rate_of,
    steady_state,
)
from glider_casadi.trim.solvers import parameters_of_trim, trim_residual_norm, wait_compiled
from glider_casadi.trim.spiral import solve_steady_spiral

__all__ = [
    "ANGLE_MAX",
    "BETA_MAX",
    "MIN_YAW_RATE",
    "RESIDUAL_TOL",
    "SPEC_TOL",
    "SPEED_BOUNDS",
    "STEADY_NAMES",
    "YAW_RATE_MAX",
    "GlideEnvelope",
    "GlidePolar",
    "TrimPoint",
    "best_glide",
    "glide_branches",
    "glide_envelope",
    "glide_polar",
    "max_glide_speed",
    "parameters_of_trim",
    "sink_rate_of",
    "solve_steady_glide",
    "solve_steady_spiral",
    "steady_state",
    "trim_residual_norm",
    "wait_compiled",
]
