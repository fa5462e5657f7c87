"""Steady glides and steady spirals of the full 6-DOF model (theory §6, §7).

A steady motion is parametrised by w = [V, alpha, beta, phi, theta, Omega, u], with
nu1 = V [ca cb, sb, sa cb] and nu2 = Omega R^T e3 (rotation about the inertial vertical),
and imposes the force residual F = 0 (M drops out). Wings-level glides are the special case
beta = phi = Omega = 0 with the longitudinal rows of F.

Every trim goes one way through one module per step:

1. ``request``: the model and checked p, the given controls against the actuator ranges of p
   (read once into the ``context``), which targets are held and which unknowns are free, the
   square (Newton) or NLP (IPOPT) decision, the targets to re-check; cached per model.
2. ``start``: initial guesses from the straight-flight ``polar``, the forward-glide scan or a
   small-angle glide.
3. ``solve``: Newton kernels for square problems (CasADi ``fast_newton``; for the inverse spiral
   a quasi-Newton solve with its branch test; the acceptance check fused in, compiled to C in
   the background once it pays, see ``compile_cost``), IPOPT where bounds or free choices make it an
   optimisation or the root leaves the admissible box.
4. ``verify``: the acceptance test (scaled residual below ``RESIDUAL_TOL``, targets to
   ``SPEC_TOL``, limits) and the :class:`TrimPoint` (``point``).

``functions`` holds the CasADi functions built once per model (``check``: the acceptance check
as one function). ``glide`` and ``spiral`` are the public entry points that build requests and
walk these steps (spirals by continuation where one solve does not reach); ``envelope``,
``branches`` (every root of an inverse glide) and ``batch`` (mapped Newton rounds) sit on top.
"""

from glider_casadi.trim.branches import glide_branches
from glider_casadi.trim.envelope import GlideEnvelope, glide_envelope, max_glide_speed
from glider_casadi.trim.functions import wait_compiled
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
from glider_casadi.trim.polar import GlidePolar, best_glide, glide_polar
from glider_casadi.trim.spiral import solve_steady_spiral
from glider_casadi.trim.verify import parameters_of_trim, trim_residual_norm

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
