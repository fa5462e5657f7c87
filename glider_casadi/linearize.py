"""Exact linearisation at trim by CasADi Jacobians (theory §8).

A = df/dx and B = df/du of the full model xdot = f(x, u, p), evaluated at a TrimPoint, then
reduced to the requested state set. Never finite differences.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.arguments import names_argument
from glider_casadi.dynamics import OUTPUT_NAMES, STATE_NAMES, GliderModel, flight_outputs, synchronized
from glider_casadi.errors import LinearizationError
from glider_casadi.names import SYMBOL_OF_LABEL as LABELS_TO_SYMBOLS
from glider_casadi.names import state_symbol
from glider_casadi.steady_vehicle import require_moment_model
from glider_casadi.trim import RESIDUAL_TOL, TrimPoint, parameters_of_trim

if TYPE_CHECKING:
    import control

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


@dataclass(frozen=True)
class LinearModel:
    """xdot = A x + B u about a trim, in deviation variables.

    A (n x n), B (n x m) [SI]; state_names, input_names label rows/columns; reduction is one of
    ``REDUCTIONS``; trim is the equilibrium it was taken at.
    """

    A: np.ndarray
    B: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    reduction: str
    trim: TrimPoint

    def __repr__(self) -> str:
        """One line: size, names and the trim it was taken at (no matrices)."""
        return (
            f"LinearModel({self.reduction}, {len(self.state_names)} states {list(self.state_names)}, "
            f"inputs {list(self.input_names)}, at {self.name}; max Re(eig) {self.eigenvalues().real.max():.4g} 1/s)"
        )

    @property
    def name(self) -> str:
        """The vehicle and trim, e.g. 'utp-tapered glide gamma=-25.00deg V=0.3000m/s'."""
        t = self.trim
        turn = f" R={t.turn_radius:.4g}m" if t.turn_radius is not None else ""
        return f"{t.vehicle_name} {t.kind} gamma={math.degrees(t.flight_path_angle):.2f}deg V={t.speed:.4f}m/s{turn}"

    @property
    def system_name(self) -> str:
        """:attr:`name` without '.' (python-control reserves it for subsystem signals): the
        flight-path angle in degrees and arc minutes, the speed in mm/s and the turn radius in
        mm, e.g. 'utp-tapered glide gamma=-25deg V=300mm/s' or 'gamma=-25deg30min'."""
        t = self.trim
        minutes = round(abs(math.degrees(t.flight_path_angle)) * 60)
        sign = "-" if t.flight_path_angle < 0 and minutes else ""
        angle = f"{sign}{minutes // 60}deg" + (f"{minutes % 60:02d}min" if minutes % 60 else "")
        turn = f" R={round(1000 * t.turn_radius)}mm" if t.turn_radius is not None else ""
        return f"{t.vehicle_name} {t.kind} gamma={angle} V={round(1000 * t.speed)}mm/s{turn}".replace(".", "_")

    def to_statespace(self, outputs: Sequence[str] | None = None) -> control.StateSpace:
        """python-control StateSpace in deviation variables: x - x_trim, u - u_trim and
        y - y_trim, named :attr:`system_name` (python-control names take no '.'), with states and inputs
        named. ``outputs``: names among the states and the flight outputs ``OUTPUT_NAMES``
        (default: the states). The trim is kept as ``sys.operating_point``
        (``control.OperatingPoint`` of absolute x, u, y) and ``sys.trim``."""
        import control  # imported on use: python-control takes about a second to import

        # states may be named by either label (Fossen symbol or descriptive name)
        if outputs is not None:
            outputs = names_argument(outputs, "outputs", LinearizationError)
        outputs = list(self.state_names) if outputs is None else [LABELS_TO_SYMBOLS.get(o, o) for o in outputs]
        known = list(self.state_names) + list(OUTPUT_NAMES)
        bad = [o for o in outputs if o not in known]
        if bad or not outputs or len(set(outputs)) != len(outputs):
            raise LinearizationError(f"outputs must be distinct names among {known}, got {outputs}")
        idx = [STATE_NAMES.index(s) for s in self.state_names]
        y_full, jac = (np.array(v) for v in _output_jacobian()(self.trim.x))
        rows, values = [], []
        for name in outputs:
            if name in self.state_names:
                rows.append(np.eye(len(idx))[self.state_names.index(name)])
                values.append(self.trim.x[STATE_NAMES.index(name)])
            else:
                k = OUTPUT_NAMES.index(name)
                missing = [STATE_NAMES[j] for j in np.nonzero(jac[k])[0] if j not in idx]
                if missing:
                    raise LinearizationError(
                        f"output {name!r} depends on {missing}, which the {self.reduction} "
                        f"model does not have; use reduce='full' or 'reduced'"
                    )
                rows.append(jac[k, idx])
                values.append(y_full[k, 0])
        sys = control.ss(
            self.A,
            self.B,
            np.array(rows),
            np.zeros((len(outputs), len(self.input_names))),
            states=list(self.state_names),
            inputs=list(self.input_names),
            outputs=outputs,
            name=self.system_name,
        )
        sys.operating_point = control.OperatingPoint(
            self.trim.x[idx], self.trim.u[[self.trim.input_names.index(n) for n in self.input_names]], np.array(values)
        )
        sys.trim = self.trim
        return sys

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        return np.linalg.eigvals(self.A)

    def state_index(self, name: str) -> int:
        """Row of a state named by Fossen symbol (``'q'``) or descriptive name (``'pitch_rate'``)."""
        symbol = state_symbol(name, LinearizationError)
        if symbol not in self.state_names:
            raise LinearizationError(f"state must be one of {self.state_names}, got {name!r}")
        return self.state_names.index(symbol)


@functools.cache
def _output_jacobian() -> ca.Function:
    """x -> (y, dy/dx) of the flight outputs (they depend on the state only)."""
    x = ca.SX.sym("x", 12)
    y = flight_outputs(x)
    return ca.Function("output_jacobian", [x], [y, ca.jacobian(y, x)])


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
    a, b = full_jacobians(model, trim.x, trim.u, p)
    if reduce in ("longitudinal", "lateral"):
        if trim.kind != "glide":
            raise LinearizationError(f"the {reduce} block exists only at a wings-level glide, got a {trim.kind}")
        lon = [STATE_NAMES.index(s) for s in LONGITUDINAL]
        lat = [STATE_NAMES.index(s) for s in LATERAL]
        coupling = max(np.abs(a[np.ix_(lon, lat)]).max(), np.abs(a[np.ix_(lat, lon)]).max())
        if coupling > DECOUPLING_TOL * max(1.0, np.abs(a).max()):
            raise LinearizationError(
                f"longitudinal and lateral dynamics are coupled at this trim (largest coupling {coupling:.3g}); "
                "use reduce='reduced' or 'full'"
            )
    idx = [STATE_NAMES.index(s) for s in REDUCTIONS[reduce]]
    cols = [model.input_names.index(n) for n in inputs]
    inert = [n for n, c in zip(inputs, cols, strict=True) if not np.any(b[np.ix_(idx, [c])])]
    if inert:
        raise LinearizationError(
            f"input(s) {inert} do not act on the {reduce} states at this trim; "
            f"use inputs from {default_inputs(model, reduce)}"
        )
    return LinearModel(a[np.ix_(idx, idx)], b[np.ix_(idx, cols)], REDUCTIONS[reduce], inputs, reduce, trim)
