"""Problems shared by the cases: presets, reference trims, the trim accuracy metric, and the
baselines' formulation of steady motions.

Units: angles [rad], speeds [m/s], yaw rate [rad/s], net buoyancy [kg], positions [m], time [s].
Steady-motion variables (the baselines' unknowns) are w = [V, alpha, beta, phi, theta, yaw_rate,
u...] with the inputs in ``model.input_names`` order; the 12-state vector of w is
``glider_casadi.trim.steady_state``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import control
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

import glider_casadi as gc
from benchmarks.harness import Accuracy
from glider_casadi.trim import RESIDUAL_TOL, TrimPoint, steady_state
from glider_casadi.trim.context import residual_scales, scale_expression

PRESETS = ("slocum-like", "utp-tapered")
SPEED = {"slocum-like": 0.3, "utp-tapered": 0.3}  # [m/s] of the reference glide
FLIGHT_PATH_ANGLE = math.radians(-25.0)
NEIGHBOUR_FLIGHT_PATH_ANGLE = math.radians(-26.0)  # warm start of the -25 deg trims
NAIVE_ALPHA = math.radians(2.0)  # angle of attack of the naive (cold) initial guess
PITCH_CONTROLS = ("net_buoyancy", "movable_mass_x")  # the glide's free controls
STEADY_NAMES = ("speed", "alpha", "beta", "phi", "theta", "yaw_rate")
# scipy root-finders' relative step tolerance (xtol): meets RESIDUAL_TOL with margin
ROOT_XTOL = 1e-10
# integrator tolerances of simulations (glider_casadi.simulate's defaults)
SIM_RTOL, SIM_ATOL = 1e-9, 1e-11
# state perturbation from the trim for simulations: theta [rad], u [m/s]
PERTURBATION = {"theta": math.radians(3.0), "u": 0.03}

TRIM_ACCURACY = Accuracy("scaled residual", RESIDUAL_TOL)
_KINEMATIC_ROWS = [0, 1, 2, 5]  # N_dot, E_dot, D_dot, psi_dot of xdot


class Preset:
    """One vehicle preset: its models (interpreted and compiled trim kernels, built once), its
    reference glides and the CasADi function
    ``raw(x, u) = [F(x, u, p); N_dot, E_dot, D_dot, psi_dot]`` the baselines and the accuracy
    metric use."""

    def __init__(self, name: str):
        self.name = name
        self.model = gc.build_model(gc.load_vehicle(name), compiled=False)
        m = self.model
        self.speed = SPEED[name]
        x = ca.SX.sym("x", 12)
        u = ca.SX.sym("u", len(m.input_names))
        w = ca.SX.sym("w", 6 + len(m.input_names))
        raw = ca.vertcat(m.F(x, u, m.p), m.f(x, u, m.p)[_KINEMATIC_ROWS])
        self.raw = ca.Function("raw", [x, u], [raw])
        self.raw_w = ca.Function("raw_w", [w], [self.raw(steady_state(*ca.vertsplit(w[:6])), w[6:])])
        self.glide = gc.solve_steady_glide(m, flight_path_angle=FLIGHT_PATH_ANGLE, speed=self.speed)
        self.neighbour_glide = gc.solve_steady_glide(m, flight_path_angle=NEIGHBOUR_FLIGHT_PATH_ANGLE, speed=self.speed)
        self.pitch_controls = {n: self.glide.control(n) for n in PITCH_CONTROLS}

    def indices(self, names: Sequence[str]) -> tuple[int, ...]:
        """Positions of steady variables and inputs (by name) in w."""
        return tuple(STEADY_NAMES.index(n) if n in STEADY_NAMES else 6 + self.model.input_index(n) for n in names)

    def accuracy(
        self, x: np.ndarray, u: np.ndarray, flight_path_angle: float | None = None, turn_radius: float | None = None
    ) -> float:
        """Scaled residual of a steady motion at state x and input u: the norm of
        F / ``residual_scales`` at the speed |nu1| with the target errors of :func:`equations` appended."""
        speed = float(np.linalg.norm(np.asarray(x, float)[6:9]))
        raw = np.array(self.raw(x, u)).ravel()
        return float(
            np.linalg.norm(
                equations(
                    raw,
                    speed,
                    residual_scales(self.model, speed, self.model.p),
                    range(6),
                    flight_path_angle,
                    turn_radius,
                )
            )
        )

    def trim_accuracy(
        self, trim: TrimPoint, flight_path_angle: float | None = None, turn_radius: float | None = None
    ) -> float:
        """:meth:`accuracy` of a TrimPoint."""
        return self.accuracy(trim.x, trim.u, flight_path_angle, turn_radius)

    def naive_w(
        self, flight_path_angle: float, turn_radius: float | None = None, controls: dict[str, float] | None = None
    ) -> np.ndarray:
        """Naive initial guess: reference speed, alpha = 2 deg, theta = gamma + alpha, wings level,
        yaw rate V cos(gamma) / R of the requested turn (0 for a glide), nominal controls
        overridden by ``controls``."""
        yaw_rate = 0.0 if turn_radius is None else self.speed * math.cos(flight_path_angle) / turn_radius
        steady = [self.speed, NAIVE_ALPHA, 0.0, 0.0, flight_path_angle + NAIVE_ALPHA, yaw_rate]
        return np.concatenate([steady, self.model.input_vector(**(controls or {}))])

    @functools.cached_property
    def compiled_model(self) -> gc.GliderModel:
        """The same vehicle with compiled trim kernels (``compiled=True``: compiled on first use
        and cached on disk), which the default ``compiled="auto"`` uses once they are built;
        the interpreted ones when there is no compiler."""
        return gc.build_model(gc.load_vehicle(self.name), compiled=True)

    def variants(self) -> tuple[tuple[str, gc.GliderModel], ...]:
        """(label prefix, model) of the default path (compiled kernels) and the interpreted one."""
        return (("", self.compiled_model), ("interpreted, ", self.model))

    @functools.cached_property
    def iosys(self) -> control.NonlinearIOSystem:
        """python-control system xdot = model.f(x, u, p) (12 states, the model's inputs, no outputs)."""
        return control.nlsys(
            lambda t, x, u, params: self.model.xdot(x, u),
            None,
            states=12,
            inputs=len(self.model.input_names),
            outputs=0,
            name=self.name,
        )


@functools.cache
def preset(name: str) -> Preset:
    """The :class:`Preset` of a name, built once per process."""
    return Preset(name)


def equations(
    raw: np.ndarray,
    speed: float,
    scale: np.ndarray,
    rows: Sequence[int],
    flight_path_angle: float | None,
    turn_radius: float | None,
) -> np.ndarray:
    """Steady-motion equations from ``raw`` = [F; N_dot, E_dot, D_dot, psi_dot]: the force rows
    ``rows`` of F / ``scale``, then sin(gamma) - sin(gamma_target) with sin(gamma) = -D_dot / V if
    a flight-path angle is given, then 1 - R psi_dot / V_h (a starboard turn of radius R,
    V_h = |[N_dot, E_dot]|) if a turn radius is given; all dimensionless."""
    out = [raw[:6][list(rows)] / scale[list(rows)]]
    n_dot, e_dot, d_dot, psi_dot = raw[6:]
    if flight_path_angle is not None:
        out.append([-d_dot / speed - math.sin(flight_path_angle)])
    if turn_radius is not None:
        out.append([1.0 - turn_radius * psi_dot / math.hypot(n_dot, e_dot)])
    return np.concatenate(out)


def steady_equations_function(
    model: gc.GliderModel, free: Sequence[int], rows: Sequence[int], flight_path_angle: bool, turn_radius: bool
) -> ca.Function:
    """:func:`equations` as a CasADi Function, written from the model's public ``F`` and ``f``:
    ``(z, q) -> g`` of the unknowns z (the entries ``free`` of w) with q = [p, w_base,
    sin(gamma_target), R [m]]; w is w_base with its entries ``free`` replaced by z, F is scaled by
    ``residual_scales`` at w_base's speed (the start's, as :class:`SteadyProblem` scales); the
    flight-path row if ``flight_path_angle``, the turn-radius row if ``turn_radius``."""
    free = list(free)
    n_w, n_p = 6 + len(model.input_names), len(model.param_names)
    z, p, base, target = (
        ca.SX.sym("z", len(free)),
        ca.SX.sym("p", n_p),
        ca.SX.sym("w_base", n_w),
        ca.SX.sym("target", 2),
    )
    w = ca.vertcat(*[z[free.index(i)] if i in free else base[i] for i in range(n_w)])
    x, u = steady_state(*ca.vertsplit(w[:6])), w[6:]
    force, xdot = model.F(x, u, p), model.f(x, u, p)
    g = [force[list(rows)] / scale_expression(model, base[0], p)[list(rows)]]
    if flight_path_angle:
        g.append(-xdot[2] / w[0] - target[0])
    if turn_radius:
        g.append(1.0 - target[1] * xdot[5] / ca.sqrt(xdot[0] ** 2 + xdot[1] ** 2))
    return ca.Function("steady_equations", [z, ca.vertcat(p, base, target)], [ca.vertcat(*g)], ["z", "q"], ["g"])


def w_of(trim: TrimPoint) -> np.ndarray:
    """Steady variables w of a TrimPoint."""
    return np.concatenate([[getattr(trim, n) for n in STEADY_NAMES], trim.u])


def x_of(w: np.ndarray) -> np.ndarray:
    """12-state vector of steady variables w."""
    return np.array(steady_state(*w[:6])).ravel()


@dataclass(frozen=True)
class SteadyProblem:
    """A square steady-motion problem for scipy root-finders.

    The entries ``free`` of w are unknown, the others held at ``held``; the equations are the
    force rows ``rows`` and the targets (see :func:`equations`), with F scaled by ``residual_scales`` at
    the speed of the initial guess.
    """

    preset: Preset
    held: np.ndarray
    free: tuple[int, ...]
    rows: tuple[int, ...]
    flight_path_angle: float | None = None
    turn_radius: float | None = None

    def w(self, z: np.ndarray) -> np.ndarray:
        """Steady variables with the unknowns set to z."""
        w = self.held.copy()
        w[list(self.free)] = z
        return w

    def residual(self, z: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """The problem's equations at unknowns z."""
        w = self.w(z)
        raw = np.array(self.preset.raw_w(w)).ravel()
        return equations(raw, w[0], scale, self.rows, self.flight_path_angle, self.turn_radius)

    def fsolve(self, z0: np.ndarray) -> np.ndarray:
        """w solved by ``scipy.optimize.fsolve`` (MINPACK hybrd, finite-difference Jacobian) from z0."""
        model = self.preset.model
        scale = residual_scales(model, self.w(z0)[0], model.p)
        return self.w(fsolve(self.residual, z0, args=(scale,), xtol=ROOT_XTOL))

    def peer_inputs(self, w0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(z0, q) of :func:`steady_equations_function` for this problem from the start w0: the
        unknowns of w0 and q = [p, w(z0), sin(gamma_target), R] (0 for a target not given)."""
        z0 = np.asarray(w0, float)[list(self.free)]
        sin_gamma = 0.0 if self.flight_path_angle is None else math.sin(self.flight_path_angle)
        q = np.concatenate([self.preset.model.p, self.w(z0), [sin_gamma, self.turn_radius or 0.0]])
        return z0, q

    def accuracy(self, w: np.ndarray) -> float:
        """:meth:`Preset.accuracy` of a solution w (all six force rows and the targets)."""
        return self.preset.accuracy(x_of(w), w[6:], self.flight_path_angle, self.turn_radius)


def perturbed(model: gc.GliderModel, trim: TrimPoint) -> np.ndarray:
    """The trim's state with ``PERTURBATION`` added."""
    x = trim.x.copy()
    for name, delta in PERTURBATION.items():
        x[model.state_index(name)] += delta
    return x


def solve_ivp_model(
    model: gc.GliderModel,
    x0: np.ndarray,
    u: np.ndarray,
    t_final: float,
    method: str,
    rtol: float = SIM_RTOL,
    atol: float = SIM_ATOL,
    **kwargs: Any,
) -> Any:
    """``scipy.integrate.solve_ivp`` of xdot = model.f(x, u, p) from x0 over [0, t_final] [s]
    (no Jacobian supplied); ``kwargs`` go to solve_ivp."""
    return solve_ivp(lambda t, x: model.xdot(x, u), (0.0, t_final), x0, method=method, rtol=rtol, atol=atol, **kwargs)
