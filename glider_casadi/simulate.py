"""Nonlinear time responses with a CasADi integrator (CVODES), open and closed loop.

Inputs are held constant over each output step (zero-order hold, step ``dt``); a closed-loop
LQR law u = u_trim - K (x - x_trim) on the design's states is evaluated at every step and
saturated at the actuator limits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from glider_casadi.dynamics import STATE_NAMES, GliderModel
from glider_casadi.errors import GliderError, SimulationError
from glider_casadi.stability import LqrDesign
from glider_casadi.trim import TrimPoint, parameters_of_trim


@dataclass(frozen=True)
class SimulationResult:
    """Time history: t [s] (N), x (N x 12) states, u (N x m) inputs applied from t[i] to t[i+1];
    p: the parameter vector simulated."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    p: np.ndarray

    def state(self, name: str) -> np.ndarray:
        """Time history of one state by name."""
        return self.x[:, self.state_names.index(name)]

    def input(self, name: str) -> np.ndarray:
        """Time history of one input by name."""
        return self.u[:, self.input_names.index(name)]

    @property
    def depth(self) -> np.ndarray:
        """Depth D [m], positive down."""
        return self.state("D")

    @property
    def horizontal_distance(self) -> np.ndarray:
        """Path length over ground in the horizontal plane [m]."""
        d = np.hypot(np.diff(self.state("N")), np.diff(self.state("E")))
        return np.concatenate([[0.0], np.cumsum(d)])

    @property
    def speed(self) -> np.ndarray:
        """Speed through the water |nu1| [m/s]."""
        return np.linalg.norm(self.x[:, 6:9], axis=1)


def _integrator(model: GliderModel, dt: float, rtol: float, atol: float) -> ca.Function:
    key = ("integrator", dt, rtol, atol)
    if key not in model.cache:
        x = ca.SX.sym("x", 12)
        u = ca.SX.sym("u", len(model.input_names))
        p = ca.SX.sym("p", len(model.param_names))
        dae = {"x": x, "p": ca.vertcat(u, p), "ode": model.f(x, u, p)}
        model.cache[key] = ca.integrator("simulate", "cvodes", dae, 0.0, dt,
                                         {"reltol": rtol, "abstol": atol, "max_num_steps": 100000})
    return model.cache[key]


@dataclass(frozen=True)
class FeedbackLaw:
    """u(t, x) = u_trim - K (x_s - x_trim,s) on the design's states and inputs; ``p`` is the
    trim's parameter vector, which :func:`simulate` uses unless told otherwise."""

    K: np.ndarray
    trim: TrimPoint
    state_index: tuple[int, ...]
    input_index: tuple[int, ...]

    @property
    def p(self) -> np.ndarray:
        return self.trim.p

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        s_idx, u_idx = list(self.state_index), list(self.input_index)
        u = self.trim.u.copy()
        u[u_idx] = self.trim.u[u_idx] - self.K @ (x[s_idx] - self.trim.x[s_idx])
        return u


def lqr_law(design: LqrDesign, model: GliderModel, trim: TrimPoint | None = None) -> FeedbackLaw:
    """Closed-loop LQR law about ``trim`` (default the trim the design was linearised at)."""
    lin = design.linear_model
    trim = lin.trim if trim is None else trim
    parameters_of_trim(model, trim, None, SimulationError)
    if trim is not lin.trim:
        parameters_of_trim(model, trim, lin.trim.p, SimulationError)  # same vehicle as the design
    return FeedbackLaw(np.asarray(design.K, float), trim, tuple(STATE_NAMES.index(s) for s in lin.state_names),
                       tuple(model.input_names.index(n) for n in lin.input_names))


def input_schedule(model: GliderModel, base_u, changes: list[tuple[float, dict[str, float]]]
                   ) -> Callable[[float, np.ndarray], np.ndarray]:
    """Open-loop schedule: ``base_u`` until the first change; each ``(t, {name: value})`` sets the
    named inputs from time t [s] on (steps). Use as ``simulate(..., control=input_schedule(...))``."""
    base = np.asarray(base_u, float).copy()
    steps = sorted(changes, key=lambda c: c[0])
    for _, values in steps:
        for name in values:
            model.input_index(name)

    def law(t: float, x: np.ndarray) -> np.ndarray:
        u = base.copy()
        for t_step, values in steps:
            if t >= t_step - 1e-12:
                for name, value in values.items():
                    u[model.input_index(name)] = value
        return u

    return law


def simulate(model: GliderModel, x0: np.ndarray | TrimPoint, t_final: float, *, u=None,
             control: Callable[[float, np.ndarray], np.ndarray] | None = None,
             dt: float = 0.1, saturate: bool = True, p=None,
             rtol: float = 1e-9, atol: float = 1e-11) -> SimulationResult:
    """Integrate the nonlinear model from ``x0`` for ``t_final`` seconds.

    ``u``: constant input vector; or ``control(t, x) -> u`` for schedules (open loop, see
    :func:`input_schedule`) and feedback (closed loop, see :func:`lqr_law`). Inputs are saturated at the actuator
    limits when ``saturate``. ``x0`` may be a TrimPoint (its state and ``p``); ``p`` defaults to
    the trim's (of ``x0`` or of the control law), else the model's. Raises SimulationError on
    integrator failure or non-finite states.
    """
    if (u is None) == (control is None):
        raise SimulationError("give exactly one of u (constant input) or control(t, x)")
    if not (t_final > 0 and dt > 0):
        raise SimulationError(f"t_final and dt must be positive, got t_final={t_final}, dt={dt}")
    if t_final < dt:
        raise SimulationError(f"t_final must be at least one step dt = {dt} s, got {t_final}")
    if p is None:
        source = x0 if isinstance(x0, TrimPoint) else control
        p = getattr(source, "p", None)
    if isinstance(x0, TrimPoint):
        x0 = x0.x
    x0 = np.asarray(x0, float)
    if x0.shape != (12,):
        raise SimulationError(f"x0 must have the 12 states {STATE_NAMES}, got shape {x0.shape}")
    n_u = len(model.input_names)
    try:
        p = model.check_p(p)
    except GliderError as exc:
        raise SimulationError(str(exc)) from None
    steps = int(round(t_final / dt))
    sim = _integrator(model, dt, rtol, atol)
    lo, hi = model.input_bounds(p)
    xs = np.zeros((steps + 1, 12))
    us = np.zeros((steps + 1, len(model.input_names)))
    xs[0] = x0
    for k in range(steps + 1):
        uk = np.asarray(control(k * dt, xs[k]) if control is not None else u, float)
        if uk.shape != (n_u,):
            raise SimulationError(f"inputs must have {n_u} entries {model.input_names}, got shape {uk.shape}")
        us[k] = np.clip(uk, lo, hi) if saturate else uk
        if k == steps:
            break
        try:
            xs[k + 1] = np.array(sim(x0=xs[k], p=np.concatenate([us[k], p]))["xf"]).ravel()
        except RuntimeError as exc:
            raise SimulationError(f"integration failed at t = {k * dt:.3g} s: {str(exc).splitlines()[0]}") from None
        if not np.all(np.isfinite(xs[k + 1])):
            raise SimulationError(f"non-finite state at t = {(k + 1) * dt:.3g} s")
    return SimulationResult(np.arange(steps + 1) * dt, xs, us, STATE_NAMES, tuple(model.input_names), p)
