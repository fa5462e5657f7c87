"""Exact linearisation at trim by CasADi Jacobians (theory §8).

A = df/dx and B = df/du of the full model xdot = f(x, u, p), evaluated at a TrimPoint, then
reduced to the requested state set. Never finite differences.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.dynamics import STATE_NAMES, GliderModel, synchronized
from glider_casadi.errors import LinearizationError
from glider_casadi.linear_model import LinearModel
from glider_casadi.steady_vehicle import require_moment_model
from glider_casadi.trim import RESIDUAL_TOL, TrimPoint, parameters_of_trim
from glider_casadi.unsteady_lift import indicial_surfaces, unsteady_model_of

REDUCTIONS = {
    "full": STATE_NAMES,
    "reduced": ("u", "v", "w", "p", "q", "r", "phi", "theta"),
    "longitudinal": ("u", "w", "q", "theta"),
    "lateral": ("v", "p", "r", "phi"),
}
LONGITUDINAL = REDUCTIONS["longitudinal"]
LATERAL = REDUCTIONS["lateral"]
# relative size of the longitudinal/lateral coupling below which a glide counts as decoupled
DECOUPLING_TOL = 1e-9


def jacobian_expressions(model: GliderModel, x, u, p) -> tuple:
    """(A, B, xdot) = (df/dx, df/du, f) as expressions of the symbols x, u, p (SX; MX for an
    MX-built model, differentiated through f), from the implicit form M_acc nu_dot = F: with
    r = M_acc nd - F, d(nu_dot)/d(x, u) = -M_acc^-1 dr/d(x, u) at nd = nu_dot, one
    factorisation of M_acc for all columns (differentiating through f's linear solve makes a
    50 % larger graph: the C export's Jacobians compiled in 17 s instead of 6 s)."""
    sym = type(x)
    if sym is ca.MX:  # (MX: CasADi's Jacobian through f, whose MX solve node it differentiates whole)
        xdot = model.f(x, u, p)
        return ca.jacobian(xdot, x), ca.jacobian(xdot, u), xdot
    nd = sym.sym("nu_dot", 6)
    implicit = model.f_impl(x, ca.vertcat(sym.zeros(6), nd), u, p)  # [-J(eta) nu ; M_acc nd - F]
    kinematics, r = -implicit[0:6], implicit[6:12]
    # r is linear in nd (f_impl is M_acc xdot - F), but the Jacobian of a section-polar graph
    # still names nd (in terms that vanish): M_acc and F are taken at nd = 0
    m_acc, minus_f = ca.substitute([ca.jacobian(r, nd), r], [nd], [sym.zeros(6)])
    nu_dot = ca.solve(m_acc, -minus_f)
    xu = ca.vertcat(x, u)
    dr = ca.substitute(ca.jacobian(r, xu), nd, nu_dot)
    jacobian = ca.vertcat(ca.jacobian(kinematics, xu), -ca.solve(m_acc, dr))
    return jacobian[:, 0:12], jacobian[:, 12:], ca.vertcat(kinematics, nu_dot)


def _jacobians(model: GliderModel) -> ca.Function:
    if "jacobians" not in model.shared:
        sym = getattr(ca, model.symbolic)  # f of an MX model holds a linear solve SX cannot call
        x = sym.sym("x", 12)
        u = sym.sym("u", len(model.input_names))
        p = sym.sym("p", len(model.param_names))
        model.shared["jacobians"] = ca.Function(
            "jacobians", [x, u, p], list(jacobian_expressions(model, x, u, p)), ["x", "u", "p"], ["A", "B", "xdot"]
        )
    return model.shared["jacobians"]


@synchronized
def full_jacobians(
    model: GliderModel, x: np.ndarray, u: np.ndarray, p: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """A = df/dx (12 x 12) and B = df/du of the model at any (x, u) [SI]."""
    a, b, _ = _jacobians(model)(x, u, model.p if p is None else p)
    return np.array(a), np.array(b)


LONGITUDINAL_INPUTS = ("net_buoyancy", "movable_mass_x", "elevator")
LATERAL_INPUTS = ("roll_mass_angle", "rudder")


def default_inputs(model: GliderModel, reduce: str) -> tuple[str, ...]:
    """Inputs that act on a reduction: longitudinal or lateral actuators, or all."""
    wanted = {"longitudinal": LONGITUDINAL_INPUTS, "lateral": LATERAL_INPUTS}.get(reduce, model.input_names)
    return tuple(n for n in model.input_names if n in wanted)


@synchronized
def linearize(
    model: GliderModel,
    trim: TrimPoint,
    reduce: str = "full",
    inputs: tuple[str, ...] | None = None,
    p: ArrayLike | None = None,
) -> LinearModel:
    """Linear model at ``trim``: ``reduce`` 'full' (12 states), 'reduced' (8: nu, phi, theta;
    use for spirals, whose heading and position are cyclic), 'longitudinal' [u, w, q, theta] or
    'lateral' [v, p, r, phi] (wings-level glides of a symmetric vehicle only). ``inputs`` selects
    input columns by name (default: the actuators acting on the reduction, see
    :func:`default_inputs`). ``p`` defaults to ``trim.p``; another ``p`` is refused unless the
    trim is an equilibrium under it too.
    """
    if not isinstance(reduce, str) or reduce not in REDUCTIONS:
        raise LinearizationError(f"reduce must be one of {sorted(REDUCTIONS)}, got {reduce!r}")
    require_moment_model(model.vehicle, "a linearisation")
    p = parameters_of_trim(model, trim, p, LinearizationError)
    unbalanced = trim.extra.get("unbalanced_residual") or {}
    worst = max((abs(float(v)) for v in unbalanced.values()), default=0.0)
    if not worst <= RESIDUAL_TOL:  # (also NaN)
        raise LinearizationError(
            f"this glide balances surge and heave only (moment_balance=False): its scaled pitch-moment residual "
            f"{worst:.3g} exceeds {RESIDUAL_TOL:g}, so it is no equilibrium and a linear model about it would "
            "drift; linearize a trim with moment_balance=True"
        )
    if inputs is not None and (isinstance(inputs, str) or not isinstance(inputs, (tuple, list))):
        raise LinearizationError(f"inputs must be a tuple of input names, got {inputs!r:.40}")
    inputs = default_inputs(model, reduce) if inputs is None else tuple(inputs)
    unknown = [n for n in inputs if n not in model.input_names]
    if unknown:
        raise LinearizationError(f"inputs must be among {model.input_names}, got {unknown}")
    if len(set(inputs)) != len(inputs):
        raise LinearizationError(f"inputs must not repeat, got {list(inputs)}")
    a, b, extra = _system_jacobians(model, trim, p)
    names = STATE_NAMES + tuple(n for n, _ in extra)
    # the indicial lift states of the surfaces acting in a reduction's plane
    planar = {"longitudinal": ("wing", "horizontal_tail"), "lateral": ("vertical_tail",)}
    lift = {r: tuple(n for n, _ in extra if n.split(".")[0] in planar.get(r, SURFACE_ALL)) for r in REDUCTIONS}
    states = REDUCTIONS[reduce] + lift[reduce]
    if reduce in ("longitudinal", "lateral"):
        if trim.kind != "glide":
            raise LinearizationError(f"the {reduce} block exists only at a wings-level glide, got a {trim.kind}")
        lon = [names.index(s) for s in LONGITUDINAL + lift["longitudinal"]]
        lat = [names.index(s) for s in LATERAL + lift["lateral"]]
        coupling = max(np.abs(a[np.ix_(lon, lat)]).max(), np.abs(a[np.ix_(lat, lon)]).max())
        if coupling > DECOUPLING_TOL * max(1.0, np.abs(a).max()):
            raise LinearizationError(
                f"longitudinal and lateral dynamics are coupled at this trim (largest coupling {coupling:.3g}); "
                "use reduce='reduced' or 'full'"
            )
    idx = [names.index(s) for s in states]
    cols = [model.input_names.index(n) for n in inputs]
    inert = [n for n, c in zip(inputs, cols, strict=True) if not np.any(b[np.ix_(idx, [c])])]
    if inert:
        raise LinearizationError(
            f"input(s) {inert} do not act on the {reduce} states at this trim; "
            f"use inputs from {default_inputs(model, reduce)}"
        )
    return LinearModel(a[np.ix_(idx, idx)], b[np.ix_(idx, cols)], states, inputs, reduce, trim, extra)


SURFACE_ALL = ("wing", "horizontal_tail", "vertical_tail")


def _system_jacobians(model: GliderModel, trim: TrimPoint, p) -> tuple[np.ndarray, np.ndarray, tuple]:
    """(A, B, extra states) of the model :func:`linearize` linearises: the 12-state model, or,
    when a surface has ``unsteady_lift = "indicial"``, the model with its lift states appended
    (:class:`glider_casadi.unsteady_lift.UnsteadyModel`, at their steady values)."""
    if not indicial_surfaces(model.vehicle):
        a, b = full_jacobians(model, trim.x, trim.u, p)
        return a, b, ()
    unsteady = unsteady_model_of(model)
    a, b, x_full = unsteady.jacobians_at(trim, p)
    extra = tuple((n, float(v)) for n, v in zip(unsteady.state_names[12:], x_full[12:], strict=True))
    return a, b, extra
