"""The acceptance check of a steady motion as one CasADi function: the scaled residual, the
state, the derived speeds and angle, the seed paper's lift and mass, the glide branch test and
the solvers' box, in one flat vector (the CHECK_* layout) for the trim solvers and their
Newton kernels."""

from __future__ import annotations

import casadi as ca

from glider_casadi.dynamics import GliderModel, mass_properties
from glider_casadi.parameters import with_parameters
from glider_casadi.trim.context import scale_expression
from glider_casadi.trim.point import ANGLE_MAX, BETA_MAX, SPEED_BOUNDS, horizontal_speed_of, sink_rate_of, steady_state

# layout of the check vector ``checked`` (the output of :func:`check_function`): the scaled
# residual F at the trim's own speed, the 12-state x, sink rate [m/s], horizontal speed [m/s],
# sin(gamma), the seed paper's lift [N] and mass [kg], the glide branch test, 1.0 inside the
# solvers' box (:func:`_inside_expression`), the residual's 2-norm
CHECK_RESIDUAL, CHECK_X = slice(0, 6), slice(6, 18)
(CHECK_SINK, CHECK_H_SPEED, CHECK_SIN_GAMMA, CHECK_LIFT, CHECK_MASS, CHECK_BRANCH, CHECK_INSIDE, CHECK_NORM) = range(
    18, 26
)
BOX_TOL = 1e-12  # slack of the actuator bounds in the solvers' box


def _inside_expression(model: GliderModel, w: ca.SX, p: ca.SX) -> ca.SX:
    """1 when steady variables w lie in the solvers' box: speed in SPEED_BOUNDS, |alpha| within
    the maximum angle of attack of p, |beta| <= BETA_MAX, |phi|, |theta| <= ANGLE_MAX, the
    actuators within the limits of p (BOX_TOL); else 0 (also for NaN)."""
    inside = ca.logic_and(w[0] >= SPEED_BOUNDS[0], w[0] <= SPEED_BOUNDS[1])
    for value, bound in (
        (w[1], p[model.param_index("max_angle_of_attack")]),
        (w[2], BETA_MAX),
        (w[3], ANGLE_MAX),
        (w[4], ANGLE_MAX),
    ):
        inside = ca.logic_and(inside, ca.fabs(value) <= bound)
    for value, (lo, hi) in zip(ca.vertsplit(w[6:]), model.input_limit_entries(p), strict=True):
        inside = ca.logic_and(inside, ca.logic_and(value >= lo - BOX_TOL, value <= hi + BOX_TOL))
    return inside


def straight_flight_drag_lift(model: GliderModel, speed, alpha, u, p) -> tuple[ca.SX, ca.SX]:
    """Drag and lift [N] (flow axes, as :func:`glide_polar`) of straight flight at speed [m/s] and
    angle of attack alpha [rad]: the hydrodynamic and added-mass (Munk) force."""
    tau, coriolis, _, _ = model.terms(steady_state(speed, alpha, 0, 0, 0, 0), u, p)
    force_x, force_z = tau[0] + coriolis[0], tau[2] + coriolis[2]
    return -(force_x * ca.cos(alpha) + force_z * ca.sin(alpha)), force_x * ca.sin(alpha) - force_z * ca.cos(alpha)


def glide_path_angle(drag, lift):
    """Flight-path angle [rad] of the straight glide with this drag and lift (any common scale):
    atan2(-D, |L|) times the sign of the lift (+1 at zero lift)."""
    return ca.atan2(-drag, ca.fabs(lift)) * ca.if_else(lift >= 0, 1, -1)


def check_function(model: GliderModel, kind: str | None = None) -> ca.Function:
    """``(w, p) -> checked``: everything the acceptance test needs at steady variables w =
    [V, alpha, beta, phi, theta, Omega, u...] under p, in the CHECK_* layout (the residual scaled
    at w's own speed). ``kind`` "glide" leaves out the seed paper's spiral lift and mass,
    "spiral" the glide branch test (NaN in their places): the checks of the Newton kernels."""
    w, p = ca.SX.sym("w", 6 + len(model.input_names)), ca.SX.sym("p", len(model.param_names))
    x, u, speed, alpha = steady_state(*[w[i] for i in range(6)]), w[6:], w[0], w[1]
    sink = sink_rate_of(x)
    h_speed = horizontal_speed_of(speed, sink)
    paper, branch = ca.SX.nan(2), ca.SX.nan()
    if kind != "glide":  # the seed paper's turn-radius estimate m V^2 / L (lift of tau_hyd, rigid-body mass)
        tau = model.terms(x, u, p)[0]
        controls = dict(zip(model.input_names, ca.vertsplit(u), strict=True))
        props = mass_properties(
            with_parameters(model.vehicle, p),
            controls["net_buoyancy"],
            controls.get("movable_mass_x"),
            controls.get("roll_mass_angle", 0.0),
        )
        paper = ca.vertcat(tau[0] * ca.sin(alpha) - tau[2] * ca.cos(alpha), props.mass)
    if kind != "spiral":
        # the branch of a glide: d|gamma|/d(alpha) away from zero lift (times the sign of the lift)
        # on the straight-flight polar at its speed and controls: negative on the small-alpha
        # branch, between zero lift and the best L/D (see glide_polar)
        drag, lift = straight_flight_drag_lift(model, speed, alpha, u, p)
        branch = ca.jacobian(ca.atan2(drag, ca.fabs(lift)), alpha) * ca.if_else(lift >= 0, 1, -1)
    residual = model.F(x, u, p) / scale_expression(model, speed, p)
    return ca.Function(
        f"steady_check{'_' + kind if kind else ''}",
        [w, p],
        [
            ca.cse(
                ca.vertcat(
                    residual,
                    x,
                    sink,
                    h_speed,
                    -sink / speed,
                    paper,
                    branch,
                    _inside_expression(model, w, p),
                    ca.norm_2(residual),
                )
            )
        ],
        ["w", "p"],
        ["checked"],
    )
