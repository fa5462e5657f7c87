"""Nonlinear time responses with a CasADi integrator (CVODES), open and closed loop.

Constant inputs and open-loop schedules are integrated in one integrator call per constant
segment, with the output grid as the integrator's grid (no restart at every output). A feedback
law (e.g. LQR u = u_trim - K (x - x_trim)) is held over each step ``dt`` (zero-order hold at the
controller's rate: one call per hold interval) and saturated at the actuator limits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.arguments import float_array, instance_argument, model_argument
from glider_casadi.dynamics import STATE_NAMES, GliderModel, synchronized
from glider_casadi.errors import GliderError, SimulationError
from glider_casadi.names import state_symbol
from glider_casadi.ocean import Current, OceanProfile, water_ode
from glider_casadi.stability import LqrDesign
from glider_casadi.steady_vehicle import require_moment_model
from glider_casadi.trim import TrimPoint, parameters_of_trim
from glider_casadi.unsteady_lift import indicial_surfaces, unsteady_model_of


@dataclass(frozen=True)
class SimulationResult:
    """Time history: t [s] (N), x (N x n) states (the 12 of ``STATE_NAMES``, then the indicial
    lift states of ``unsteady_lift = "indicial"`` surfaces if any), u (N x m) inputs applied from
    t[i] to t[i+1]; p: the parameter vector simulated.

    state_names, input_names: the names of the columns of x and u.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    p: np.ndarray

    def __repr__(self) -> str:
        """One line: time span, sample count and the final depth (no arrays)."""
        return (
            f"SimulationResult({len(self.t)} samples over {self.t[0]:.4g}..{self.t[-1]:.4g} s, "
            f"{len(self.state_names)} states, inputs {list(self.input_names)}, final depth {self.x[-1, 2]:.4g} m)"
        )

    def state(self, name: str) -> np.ndarray:
        """Time history of one state by Fossen symbol (``'w'``) or descriptive name (``'heave_velocity'``)."""
        if isinstance(name, str) and name in self.state_names:  # (also the lift states, e.g. 'wing.z1')
            return self.x[:, self.state_names.index(name)]
        return self.x[:, self.state_names.index(state_symbol(name, SimulationError))]

    def wrapped(self, name: str) -> np.ndarray:
        """An Euler angle (phi, theta, psi) wrapped to (-pi, pi] [rad]; ``state`` keeps the
        unwrapped integration state (continuous heading of a spiral)."""
        if not isinstance(name, str) or name not in ("phi", "theta", "psi"):
            raise SimulationError(f"wrapped angles are phi, theta, psi, got {name!r}")
        return -((-self.state(name) + math.pi) % (2 * math.pi) - math.pi)

    def input(self, name: str) -> np.ndarray:
        """Time history of one input by name."""
        if not isinstance(name, str) or name not in self.input_names:
            raise SimulationError(f"input must be one of {self.input_names}, got {name!r:.40}")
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


def _integrator(
    model: GliderModel, grid: tuple[float, ...], rtol: float, atol: float, ocean=None, current=None
) -> ca.Function:
    """CVODES from t = 0 with outputs at the times ``grid`` [s] (one call integrates a whole
    segment of constant input), built once per (grid, tolerances, ocean profile, current); with
    an ``ocean`` profile or a ``current`` the water entries of p follow the depth state."""
    water = (None if ocean is None else ocean.key(), None if current is None else current.key())
    key = ("integrator", grid, rtol, atol, water)
    cache = model.shared.setdefault("integrators", {})
    if key not in cache:
        if len(cache) > 32:
            cache.clear()
        sym = getattr(ca, model.symbolic)  # f of an MX model holds a linear solve SX cannot call
        f = unsteady_model_of(model).f if indicial_surfaces(model.vehicle) else model.f  # (the lift states)
        x = sym.sym("x", f.size1_in(0))
        u = sym.sym("u", len(model.input_names))
        p = sym.sym("p", len(model.param_names))
        ode = f(x, u, p) if ocean is None and current is None else water_ode(model, x, u, p, ocean, current, f)
        dae = {"x": x, "p": ca.vertcat(u, p), "ode": ode}
        cache[key] = ca.integrator(
            "simulate", "cvodes", dae, 0.0, list(grid), {"reltol": rtol, "abstol": atol, "max_num_steps": 100000}
        )
    return cache[key]


@dataclass(frozen=True)
class FeedbackLaw:
    """u(t, x) = u_trim - K (x_s - x_trim,s) on the design's states and inputs; ``p`` is the
    trim's parameter vector, which :func:`simulate` uses unless told otherwise. ``reference``:
    the full state about which the law acts (the trim's, with the indicial lift states' steady
    values when the model has them; default ``trim.x``); a state x of only the 12 states is
    taken at the reference's lift states."""

    K: np.ndarray
    trim: TrimPoint
    state_index: tuple[int, ...]
    input_index: tuple[int, ...]
    reference: np.ndarray | None = None

    @property
    def p(self) -> np.ndarray:
        return self.trim.p

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        s_idx, u_idx = list(self.state_index), list(self.input_index)
        ref = self.trim.x if self.reference is None else self.reference
        x = np.asarray(x, float)
        if len(x) < len(ref):
            x = np.concatenate([x, ref[len(x) :]])
        u = self.trim.u.copy()
        u[u_idx] = self.trim.u[u_idx] - self.K @ (x[s_idx] - ref[s_idx])
        return u


def lqr_law(design: LqrDesign, model: GliderModel, trim: TrimPoint | None = None) -> FeedbackLaw:
    """Closed-loop LQR law about ``trim`` (default the trim the design was linearised at).

    model: the GliderModel the law drives."""
    instance_argument(design, LqrDesign, "design", "gc.design_lqr(...)", SimulationError)
    lin = design.linear_model
    trim = lin.trim if trim is None else trim
    parameters_of_trim(model, trim, None, SimulationError)
    if trim is not lin.trim:
        parameters_of_trim(model, trim, lin.trim.p, SimulationError)  # same vehicle as the design
    return FeedbackLaw(
        np.asarray(design.K, float),
        trim,
        tuple(lin.operating_state[0].index(s) for s in lin.state_names),
        tuple(model.input_names.index(n) for n in lin.input_names),
        unsteady_model_of(model).steady_states(trim) if indicial_surfaces(model.vehicle) else None,
    )


@dataclass(frozen=True)
class InputSchedule:
    """Open-loop piecewise-constant inputs: ``base`` until the first change time, then each
    change's inputs from its time on. :func:`simulate` integrates each constant segment in one
    integrator call (changes take effect at the first output time at or after them)."""

    base: np.ndarray
    times: tuple[float, ...]
    inputs: tuple[np.ndarray, ...]

    def __call__(self, t: float, x: np.ndarray | None = None) -> np.ndarray:
        u = self.base
        for t_step, u_step in zip(self.times, self.inputs, strict=True):
            if t >= t_step - 1e-12:
                u = u_step
        return u.copy()


MAX_OUTPUT_STEPS = 1_000_000  # default guard on t_final / dt


def input_schedule(
    model: GliderModel, base_u: ArrayLike, changes: list[tuple[float, dict[str, float]]]
) -> InputSchedule:
    """Open-loop schedule: ``base_u`` until the first change; each ``(t, {name: value})`` sets the
    named inputs from time t [s] on (steps). Use as ``simulate(..., control=input_schedule(...))``.

    model: the GliderModel; changes: ``{time [s]: {input name: value [SI]}}``, each change held
    until the next."""
    model_argument(model, error=SimulationError)
    u = float_array(base_u, "base_u", SimulationError).copy()
    if u.shape != (len(model.input_names),) or not np.all(np.isfinite(u)):
        raise SimulationError(f"base_u must be {len(model.input_names)} finite inputs {model.input_names}, got {u}")
    try:
        changes = [(float(t), {str(k): float(v) for k, v in dict(values).items()}) for t, values in changes]
    except (TypeError, ValueError):
        raise SimulationError(f"changes must be (time [s], {{input: value}}) pairs, got {changes!r:.80}") from None
    times, inputs = [], []
    for t_step, values in sorted(changes, key=lambda c: c[0]):
        u = u.copy()
        for name, value in values.items():
            u[model.input_index(name)] = value
        times.append(float(t_step))
        inputs.append(u)
    return InputSchedule(np.asarray(base_u, float).copy(), tuple(times), tuple(inputs))


@synchronized
def simulate(
    model: GliderModel,
    x0: np.ndarray | TrimPoint,
    t_final: float,
    *,
    u: ArrayLike | None = None,
    control: Callable[[float, np.ndarray], np.ndarray] | None = None,
    dt: float = 0.1,
    saturate: bool = True,
    p: ArrayLike | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    max_steps: int = MAX_OUTPUT_STEPS,
    ocean: OceanProfile | None = None,
    current: Current | None = None,
) -> SimulationResult:
    """Integrate the nonlinear model from ``x0`` for ``t_final`` seconds.

    ``u``: constant input vector; or ``control(t, x) -> u`` for schedules (open loop, see
    :func:`input_schedule`) and feedback (closed loop, see :func:`lqr_law`). Inputs are saturated at the actuator
    limits when ``saturate``. ``x0`` may be a TrimPoint (its state and ``p``); ``p`` defaults to
    the trim's (of ``x0`` or of the control law), else the model's. The output grid is 0, dt,
    2 dt, ... and ends exactly at ``t_final``; at most ``max_steps`` output steps (a guard against
    runaway requests). ``ocean``: an :class:`glider_casadi.ocean.OceanProfile`; the water
    (density, gauge pressure, temperature entries of p) then follows the depth D along the path,
    so net buoyancy, forces and added mass change through a pycnocline (p's own water entries
    are replaced; ``result.p`` is the p given). ``current``: a
    :class:`glider_casadi.ocean.Current` (uniform or against depth) replacing p's
    ``sea.current_*``: the velocity states are relative to the water, N and E over ground.
    Raises SimulationError on bad inputs, integrator failure or non-finite states.

    t_final [s]: end time; dt [s]: output step; control(t [s], x [SI]) -> u [SI]; rtol, atol:
    relative and absolute integrator tolerances [-, SI].
    """
    require_moment_model(model.vehicle, "a simulation")
    if (u is None) == (control is None):
        raise SimulationError("give exactly one of u (constant input) or control(t, x)")
    if control is not None and not callable(control):
        raise SimulationError(f"control must be a function control(t, x) -> u, got {type(control).__name__}")
    if u is not None:
        u = float_array(u, "u", SimulationError)
    for name, value in (("t_final", t_final), ("dt", dt), ("rtol", rtol), ("atol", atol)):
        if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
            raise SimulationError(f"{name} must be positive and finite, got {value!r}")
    if isinstance(max_steps, bool) or not (
        isinstance(max_steps, (int, float, np.number)) and math.isfinite(max_steps) and max_steps >= 1
    ):
        raise SimulationError(f"max_steps must be a finite number of output steps >= 1, got {max_steps!r}")
    if t_final < dt:
        raise SimulationError(f"t_final must be at least one step dt = {dt} s, got {t_final}")
    if t_final / dt > max_steps:
        raise SimulationError(
            f"t_final / dt = {t_final / dt:.3g} output steps exceeds max_steps = {max_steps}; "
            "use a larger dt or raise max_steps"
        )
    if p is None:
        source = x0 if isinstance(x0, TrimPoint) else control
        p = getattr(source, "p", None)
    # with indicial lift the state has the lift states appended; x0 of 12 states (or a trim) starts
    # them at their steady values for its flow
    names = unsteady_model_of(model).state_names if indicial_surfaces(model.vehicle) else STATE_NAMES
    u_start = x0.u if isinstance(x0, TrimPoint) else u
    if isinstance(x0, TrimPoint):
        x0 = x0.x
    x0 = np.asarray(x0, float)
    if x0.shape not in ((12,), (len(names),)):
        raise SimulationError(f"x0 must have the {len(names)} states {names}, got shape {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise SimulationError(f"x0 must be finite, got {x0.tolist()}")
    n_u = len(model.input_names)
    try:
        p = model.check_p(p)
        model.vehicle_at(p)  # the vehicle of p must be valid (e.g. a positive hull length)
    except GliderError as exc:
        raise SimulationError(str(exc)) from None
    if x0.shape != (len(names),):
        if u_start is None:
            u_start = np.asarray(control(0.0, x0), float)  # type: ignore[misc]
        x0 = unsteady_model_of(model).steady_states(x0, u_start, p)
    full = int(math.floor(t_final / dt + 1e-9))
    times = np.arange(full + 1) * dt
    if t_final - times[-1] > 1e-9 * dt:
        times = np.append(times, t_final)  # a last, shorter step ends exactly at t_final
    steps = len(times) - 1
    lo, hi = model.input_bounds(p)
    xs = np.zeros((steps + 1, len(names)))
    us = np.zeros((steps + 1, len(model.input_names)))
    xs[0] = x0

    def inputs_at(k: int) -> np.ndarray:
        uk = np.asarray(control(times[k], xs[k]) if control is not None else u, float)
        if uk.shape != (n_u,):
            raise SimulationError(f"inputs must have {n_u} entries {model.input_names}, got shape {uk.shape}")
        return np.clip(uk, lo, hi) if saturate else uk

    def schedule_inputs(schedule: InputSchedule, k: int) -> np.ndarray:
        """The schedule's input from output k on, by the same rule as the segment boundaries."""
        uk = schedule.base
        for t_step, u_step in zip(schedule.times, schedule.inputs, strict=True):
            if np.searchsorted(times, t_step - 1e-9 * dt) <= k:
                uk = u_step
        uk = np.asarray(uk, float)
        return np.clip(uk, lo, hi) if saturate else uk

    # segments of constant input: the whole run, the schedule's pieces, or each dt (feedback)
    if control is None:
        bounds = [0, steps]
    elif isinstance(control, InputSchedule):
        changes = sorted({min(steps, int(np.searchsorted(times, t - 1e-9 * dt))) for t in control.times})
        bounds = sorted({0, steps, *changes})
    else:
        bounds = list(range(steps + 1))
    for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
        us[start:stop] = schedule_inputs(control, start) if isinstance(control, InputSchedule) else inputs_at(start)
        grid = tuple(np.round(times[start + 1 : stop + 1] - times[start], 12))
        sim = _integrator(model, grid, rtol, atol, ocean, current)
        try:
            out = np.array(sim(x0=xs[start], p=np.concatenate([us[start], p]))["xf"]).T
        except RuntimeError as exc:
            raise SimulationError(
                f"integration failed after t = {times[start]:.3g} s: {str(exc).splitlines()[0]}"
            ) from None
        xs[start + 1 : stop + 1] = out
        if not np.all(np.isfinite(out)):
            bad = start + 1 + int(np.argmax(~np.all(np.isfinite(out), axis=1)))
            raise SimulationError(f"non-finite state at t = {times[bad]:.3g} s")
    us[steps] = schedule_inputs(control, steps) if isinstance(control, InputSchedule) else inputs_at(steps)
    return SimulationResult(times, xs, us, names, tuple(model.input_names), p)
