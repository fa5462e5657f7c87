"""Unsteady circulatory lift of the lifting surfaces: R.T. Jones' two-state indicial model
(``unsteady_lift = "indicial"`` per surface; theory §13).

Theodorsen's lift of a surface oscillating at reduced frequency k = omega c / (2 V) is the
non-circulatory (added-mass) part, already in M_A, plus C(k) times the quasi-steady circulatory
lift of the three-quarter-chord angle of attack alpha_3/4. R.T. Jones' approximation
C(k) ~ 1 - A1 ik/(ik + b1) - A2 ik/(ik + b2) is realised by two states per surface,

    z_i' = alpha_3/4 - b_i (2V/c) z_i,     alpha_eff = (1 - A1 - A2) alpha_3/4 + sum A_i b_i (2V/c) z_i,

and the surface's strips see the flow rotation alpha_eff - alpha_3/4 (zero at a steady motion:
the trims are unchanged). alpha_3/4 is taken at the mean-aerodynamic-chord station, V and c are
the local speed there and the MAC. R.T. Jones' 1940 constants (A1, b1, A2, b2) = (0.165,
0.0455, 0.335, 0.3) miss Theodorsen's phase by 1.27 deg at k = 0.5, so the constants here are
those of the same two-state form fitted to Theodorsen's function (least squares on |C| / 2 % and
phase / 1 deg over k = 0.02-1): |C| within 1.1 % and the phase within 0.6 deg at
k = 0.05, 0.1, 0.2, 0.5.

The augmented model (12 + 2 n states) is :class:`UnsteadyModel`: its ``f``, linearisation and
simulation. The wing's unsteady lift does not change the downwash the tail sees (quasi-steady
downwash, with its lag).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi import geometry
from glider_casadi.added_mass import surface_frames
from glider_casadi.dynamics import STATE_NAMES, GliderModel, synchronized
from glider_casadi.errors import LinearizationError, ModelError, SimulationError
from glider_casadi.hydro import GeometryHydrodynamics, hydrodynamics_for
from glider_casadi.linear_model import LinearModel
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import TrimPoint

# the two-state form fitted to Theodorsen's C(k) (see the module docstring); C(inf) = 1 - A1 - A2
JONES_FITTED = (0.17585, 0.052489, 0.31049, 0.29129)
JONES_1940 = (0.165, 0.0455, 0.335, 0.3)  # R.T. Jones, NACA Report 681 (1940)
SURFACES = ("wing", "horizontal_tail", "vertical_tail")
SPEED_FLOOR = 1e-3  # [m/s] in 2V/c (the states are meant for flight, not for rest)


def theodorsen(k: Any) -> np.ndarray:
    """Theodorsen's function C(k) = H1(k) / (H1(k) + i H0(k)) (Hankel functions of the second
    kind), k > 0 the reduced frequency omega c / (2 V)."""
    from scipy.special import hankel2

    k = np.asarray(k, float)
    return hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))


def jones_approximation(k: Any, constants: tuple[float, float, float, float] = JONES_FITTED) -> np.ndarray:
    """The two-state approximation 1 - A1 ik/(ik + b1) - A2 ik/(ik + b2) of C(k)."""
    a1, b1, a2, b2 = constants
    s = 1j * np.asarray(k, float)
    return 1 - a1 * s / (s + b1) - a2 * s / (s + b2)


def indicial_surfaces(vehicle) -> tuple[str, ...]:
    """The lifting surfaces of ``vehicle`` with ``unsteady_lift = "indicial"``."""
    return tuple(
        n for n in SURFACES if getattr(vehicle, n) is not None and getattr(vehicle, n).unsteady_lift == "indicial"
    )


def _three_quarter_chord(surface, vertical: bool):
    """Position [m] of the MAC station's three-quarter-chord point, its plate normal and the MAC [m].

    A horizontal surface's point is the mean of its two MAC stations (y = 0): the velocity is
    linear in position, so the state filters the symmetric part of the angle (plunge, pitch),
    and roll rate, whose angles are antisymmetric, does not drive it (it stays quasi-steady; the
    longitudinal and lateral dynamics of a symmetric glide stay decoupled)."""
    s_mac = geometry.mac_spanwise_position(surface.span, surface.taper)
    r, n, _ = surface_frames(surface, vertical, s_mac, 1.0)
    if not vertical:
        r = ca.vertcat(r[0], 0, r[2])
    mac = geometry.mean_aerodynamic_chord(surface.root_chord, surface.taper)
    return r - ca.vertcat(mac / 2, 0, 0), n, mac


@dataclass(frozen=True)
class IndicialTerms:
    """Per surface: the quasi-steady angle alpha_3/4 [rad], 2V/c [1/s], the state rates and the
    flow rotation the surface's strips see."""

    alpha: dict[str, Any]
    rate_scale: dict[str, Any]
    z_dot: Any
    shift: dict[str, Any]


def indicial_terms(vehicle, nu, z, constants=JONES_FITTED, base_shift=None) -> IndicialTerms:
    """The indicial states' rates and flow rotations at body velocity nu (relative to the water);
    ``base_shift`` {surface: the flow rotation it already sees [rad]} (the wing's downwash and the
    flap at a tail): the filtered angle is the surface's whole effective angle."""
    a1, b1, a2, b2 = constants
    alpha, scale, shift, rates = {}, {}, {}, []
    for i, name in enumerate(indicial_surfaces(vehicle)):
        surf = getattr(vehicle, name)
        r, n, mac = _three_quarter_chord(surf, name == "vertical_tail")
        vel = nu[0:3] + ca.cross(nu[3:6], r)
        a = ca.atan2(ca.dot(vel, n), vel[0]) + (0.0 if base_shift is None else base_shift[name])
        omega0 = 2 * ca.sqrt(vel[0] ** 2 + ca.dot(vel, n) ** 2 + SPEED_FLOOR**2) / mac
        z1, z2 = z[2 * i], z[2 * i + 1]
        alpha[name], scale[name] = a, omega0
        shift[name] = -(a1 + a2) * a + omega0 * (a1 * b1 * z1 + a2 * b2 * z2)
        rates += [a - b1 * omega0 * z1, a - b2 * omega0 * z2]
    return IndicialTerms(alpha, scale, ca.vertcat(*rates) if rates else ca.DM.zeros(0, 1), shift)


class UnsteadyModel:
    """The 6-DOF model with the indicial lift states of its ``"indicial"`` surfaces appended:
    x = [12 states (``STATE_NAMES``), <surface>.z1, <surface>.z2, ...]; ``f(x, u, p) -> xdot``."""

    def __init__(self, model: GliderModel, constants: tuple[float, float, float, float] = JONES_FITTED):
        self.model = model
        self.constants = constants
        self.surfaces = indicial_surfaces(model.vehicle)
        if not self.surfaces:
            raise ModelError(
                f"vehicle '{model.vehicle.name}' has no lifting surface with unsteady_lift = 'indicial' "
                f"(surfaces: {[n for n in SURFACES if getattr(model.vehicle, n) is not None]})"
            )
        self.state_names = STATE_NAMES + tuple(f"{s}.z{i}" for s in self.surfaces for i in (1, 2))
        self.input_names = model.input_names
        n = len(self.state_names)
        x, u = ca.SX.sym("x", n), ca.SX.sym("u", len(model.input_names))
        p = ca.SX.sym("p", len(model.param_names))
        vsym = with_parameters(model.vehicle, p)
        hydro = hydrodynamics_for(vsym, model.vehicle)
        assert isinstance(hydro, GeometryHydrodynamics)  # (lifting surfaces: the geometry build-up)
        nu, z = x[6:12], x[12:]
        inputs = {name: u[i] for i, name in enumerate(model.input_names)}
        elevator, rudder = inputs.get("elevator", 0.0), inputs.get("rudder", 0.0)
        base = {name: hydro.surface_shift(name, nu, elevator, rudder) for name in self.surfaces}
        terms = indicial_terms(model.vehicle, nu, z, constants, base)
        per_surface = []
        for name in self.surfaces:
            f_u, m_u = hydro.surface_force(name, nu, elevator, rudder, terms.shift[name])
            f_q, m_q = hydro.surface_force(name, nu, elevator, rudder, 0.0)
            per_surface.append(ca.vertcat(f_u - f_q, m_u - m_q))
        extra = sum(per_surface[1:], per_surface[0])
        rigid = model.f(x[0:12], u, p)
        nu_dot = ca.solve(model.M_acc(x[0:12], u, p), model.F(x[0:12], u, p) + extra)
        xdot = ca.vertcat(rigid[0:6], nu_dot, terms.z_dot)
        self.f = ca.Function("f_indicial", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
        self.lift_shift = ca.Function(
            "indicial_shift", [x, u, p], [ca.vertcat(*terms.shift.values())], ["x", "u", "p"], ["shift"]
        )
        self.surface_forces = ca.Function(
            "indicial_surface_forces", [x, u, p], [ca.vertcat(*per_surface)], ["x", "u", "p"], ["delta_tau"]
        )  # per indicial surface: the change of its force and moment [N, N m] from the lift states
        jac_x, jac_u = ca.jacobian(xdot, x), ca.jacobian(xdot, u)
        self._jacobians = ca.Function("indicial_jacobians", [x, u, p], [jac_x, jac_u, xdot])
        self._alpha = ca.Function("alpha34", [x, u, p], [ca.vertcat(*terms.alpha.values(), *terms.rate_scale.values())])
        self._n = n

    def steady_states(self, x12: Any, u: Any = None, p: Any = None) -> np.ndarray:
        """The full state at a steady motion x12 (inputs u, parameters p; or a TrimPoint): the
        lift states at rest, z_i = alpha_eff / (b_i 2V/c)."""
        if isinstance(x12, TrimPoint):
            x12, u, p = x12.x, x12.u, x12.p
        x12 = np.asarray(x12, float)
        u = self.model.input_vector() if u is None else np.asarray(u, float)
        full = np.concatenate([x12, np.zeros(self._n - 12)])
        values = np.array(self._alpha(full, u, self.model.check_p(p))).ravel()
        k = len(self.surfaces)
        alpha, omega0 = values[:k], values[k:]
        _, b1, _, b2 = self.constants
        z = np.ravel(np.column_stack([alpha / (b1 * omega0), alpha / (b2 * omega0)]))
        return np.concatenate([x12, z])

    def jacobians_at(self, trim: TrimPoint, p: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, x) of the augmented model at a trim: the Jacobians (n x n, n x m) at the full
        state x with the lift states at their steady values (refused if that is no equilibrium)."""
        if not isinstance(trim, TrimPoint) or trim.p.shape != self.model.p.shape:
            raise LinearizationError(f"expected a TrimPoint of '{self.model.vehicle.name}', got {type(trim).__name__}")
        p = trim.p if p is None else self.model.check_p(p)
        x0 = self.steady_states(trim.x, trim.u, p)
        a, b, xdot = (np.array(m) for m in self._jacobians(x0, trim.u, p))
        residual = np.abs(xdot.ravel()[6:]).max()
        if not residual < 1e-8:
            raise LinearizationError(f"the trim is not an equilibrium of the indicial model: |xdot| = {residual:.3g}")
        return a, b, x0

    def linearize(self, trim: TrimPoint, p: Any = None) -> LinearModel:
        """xdot = A x + B u about a trim (deviation variables) with the lift states (all states
        and inputs; ``gc.linearize`` gives the same with its reductions and input selection)."""
        a, b, x0 = self.jacobians_at(trim, p)
        extra = tuple((n, float(v)) for n, v in zip(self.state_names[12:], x0[12:], strict=True))
        return LinearModel(a, b, self.state_names, tuple(self.input_names), "indicial", trim, extra)

    @synchronized
    def simulate(
        self, x0: Any, t_final: float, u: Any, dt: float = 0.1, p: Any = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate from ``x0`` (the full state, or a TrimPoint: its steady lift states) with a
        constant input; returns (t [s], x (N x n))."""
        if isinstance(x0, TrimPoint):
            p = x0.p if p is None else p
            x0 = self.steady_states(x0)
        x0 = np.asarray(x0, float)
        if x0.shape != (self._n,) or not np.all(np.isfinite(x0)):
            raise SimulationError(f"x0 must be {self._n} finite states {self.state_names}, got shape {x0.shape}")
        if not (math.isfinite(t_final) and t_final >= dt > 0):
            raise SimulationError(f"t_final must be at least dt > 0, got t_final={t_final!r}, dt={dt!r}")
        p = self.model.check_p(p)
        times = np.arange(int(math.floor(t_final / dt + 1e-9)) + 1) * dt
        xs, us = ca.SX.sym("x", self._n), ca.SX.sym("u", len(self.input_names))
        dae = {"x": xs, "p": us, "ode": self.f(xs, us, p)}
        sim = ca.integrator("indicial", "cvodes", dae, 0.0, list(times[1:]), {"reltol": 1e-9, "abstol": 1e-11})
        out = np.array(sim(x0=x0, p=np.asarray(u, float))["xf"]).T
        result = np.vstack([x0, out])
        if not np.all(np.isfinite(result)):
            raise SimulationError("non-finite state in the indicial simulation")
        return times, result

    # the model's lock (simulate is synchronized like the package's solvers)
    @property
    def lock(self):
        return self.model.lock


def build_unsteady_model(
    model: GliderModel, constants: tuple[float, float, float, float] = JONES_FITTED
) -> UnsteadyModel:
    """The model with the indicial lift states of its ``unsteady_lift = "indicial"`` surfaces."""
    return UnsteadyModel(model, constants)


def unsteady_model_of(model: GliderModel) -> UnsteadyModel:
    """The model's :class:`UnsteadyModel` (built once per model; what ``gc.linearize`` and
    ``gc.simulate`` use when a surface has ``unsteady_lift = "indicial"``)."""
    if "unsteady_model" not in model.cache:
        model.cache["unsteady_model"] = UnsteadyModel(model)
    return model.cache["unsteady_model"]


def lift_deficiency(
    unsteady: UnsteadyModel, trim: TrimPoint, surface: str, k: Any, linear_model: LinearModel | None = None
) -> np.ndarray:
    """C(k) of ``surface`` from the linearised model: the frequency response of the surface's
    normal force to a plunge (heave velocity w, the vehicle held: Theodorsen's captive
    oscillation) over its quasi-steady value, at reduced frequencies k = omega c / (2 V).
    ``linear_model``: a linearisation at ``trim`` holding the surface's lift states and the
    plunge velocity (e.g. ``gc.linearize(model, trim)``); the lift states' dynamics are then
    taken from its A (else from the model's own Jacobian)."""
    if surface not in unsteady.surfaces:
        raise ModelError(f"surface must be one of the indicial surfaces {unsteady.surfaces}, got {surface!r}")
    model = unsteady.model
    x0 = unsteady.steady_states(trim)
    n = len(x0)
    xs = ca.SX.sym("x", n)
    i = unsteady.surfaces.index(surface)
    surf = getattr(model.vehicle, surface)
    _, normal, mac = _three_quarter_chord(surf, surface == "vertical_tail")
    delta = unsteady.surface_forces(xs, trim.u, trim.p)[6 * i : 6 * i + 3]
    hydro = hydrodynamics_for(with_parameters(model.vehicle, np.asarray(trim.p, float)), model.vehicle)
    assert isinstance(hydro, GeometryHydrodynamics)
    f_q, _ = hydro.surface_force(
        surface,
        xs[6:12],
        trim.control("elevator") if "elevator" in model.input_names else 0.0,
        trim.control("rudder") if "rudder" in model.input_names else 0.0,
    )
    force = ca.dot(f_q + delta, ca.DM(normal))  # the surface's normal force (circulatory + steady)
    w_index = STATE_NAMES.index("w") if surface != "vertical_tail" else STATE_NAMES.index("v")
    zi = [12 + 2 * i, 13 + 2 * i]
    zdot = unsteady.f(xs, trim.u, trim.p)[zi]
    fun = ca.Function(
        "plunge",
        [xs],
        [
            ca.jacobian(force, xs[w_index]),
            ca.jacobian(force, xs[zi]),
            ca.jacobian(zdot, xs[zi]),
            ca.jacobian(zdot, xs[w_index]),
        ],
    )
    d, c, a, b = (np.array(m, float) for m in fun(x0))
    if linear_model is not None:
        names = [f"{surface}.z1", f"{surface}.z2"]
        plunge = STATE_NAMES[w_index]
        if linear_model.trim is not trim or not set(names + [plunge]) <= set(linear_model.state_names):
            raise ModelError(
                f"linear_model must be a linearisation at this trim with the states {names + [plunge]}, got "
                f"{list(linear_model.state_names)}"
            )
        rows = [linear_model.state_names.index(n) for n in names]
        a = linear_model.A[np.ix_(rows, rows)]
        b = linear_model.A[np.ix_(rows, [linear_model.state_names.index(plunge)])]
    speed = float(np.linalg.norm(trim.x[6:9]))
    omega = 2 * speed / float(mac) * np.asarray(k, float)
    response = np.array([(d + c @ np.linalg.solve(1j * w * np.eye(2) - a, b)).item() for w in np.ravel(omega)])
    steady = (d + c @ np.linalg.solve(-a, b)).item()
    return response.reshape(np.shape(k)) / steady


__all__ = [
    "JONES_1940",
    "JONES_FITTED",
    "IndicialTerms",
    "UnsteadyModel",
    "build_unsteady_model",
    "indicial_surfaces",
    "indicial_terms",
    "jones_approximation",
    "lift_deficiency",
    "theodorsen",
    "unsteady_model_of",
]
