"""The trim solvers of one model, built once: residual functions, IPOPT NLPs, Newton root-finders;
bounds, the acceptance test (``_finish``) and the helpers every trim shares.

A trim is returned only after its scaled residual ||F|| (forces / (1/2 rho V^2 vol^(2/3)),
moments / that times the hull length) is below ``RESIDUAL_TOL`` and its targets and limits hold.
"""

from __future__ import annotations

import functools
import math
import time

import casadi as ca
import numpy as np

from glider_casadi.dynamics import INPUT_UNITS, GliderModel, build_model, synchronized
from glider_casadi.errors import GliderError, ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.trim.check import (
    CHECK_BRANCH,
    CHECK_H_SPEED,
    CHECK_INSIDE,
    CHECK_LIFT,
    CHECK_MASS,
    CHECK_NORM,
    CHECK_RESIDUAL,
    CHECK_SIN_GAMMA,
    CHECK_SINK,
    CHECK_X,
    check_function,
    glide_path_angle,
    straight_flight_drag_lift,
)
from glider_casadi.trim.context import parameter_context, residual_scales, scale_expression
from glider_casadi.trim.newton import (
    ROUND_ITER,
    BackgroundCompile,
    BufferedFunction,
    NewtonKernel,
    compile_function,
    compiler,
    newton_solve_function,
    quasi_newton_solve_function,
)
from glider_casadi.trim.point import (
    ANGLE_MAX,
    BETA_MAX,
    LONGITUDINAL_ROWS,
    MIN_YAW_RATE,
    RESIDUAL_TOL,
    SPEC_TOL,
    SPEED_BOUNDS,
    STEADY_NAMES,
    YAW_RATE_MAX,
    TrimPoint,
    horizontal_speed_of,
    sink_rate_of,
    steady_state,
)
from glider_casadi.vehicle import Vehicle

# ----------------------------------------------------------------------------- solvers (built once)
# ||r||_inf at which the half-input test's spiral stops (a topological test: its scaled equations
# converged to the trims' bound, ||r||_2 <= RESIDUAL_TOL, not to rounding)
BRANCH_TEST_STOP = RESIDUAL_TOL / 3
FIXED_HEAD = 3  # entries after p in a square problem's ``fixed``: v_scale [m/s], turn radius [m], direction
# rows of the equations g(w): glide [surge, heave, pitch, sin gamma], spiral [6 force rows, sin gamma, radius]
SIN_GAMMA_ROW = {"glide": 3, "spiral": 6}
SPIRAL_GAMMA_ROWS = tuple(range(7))  # the spiral's force rows and its flight-path angle (no radius row)
RADIUS_ROW = 7


class _TrimSolvers:
    """CasADi functions and solvers of one model, built on first use."""

    def __init__(self, model: GliderModel):
        self.model = model
        nu = len(model.input_names)
        self.n_u = nu
        w = ca.SX.sym("w", 6 + nu)
        p = ca.SX.sym("p", len(model.param_names))
        scale = ca.SX.sym("scale", 6)
        target = ca.SX.sym("target", 2)  # [turn radius, direction]
        u_ref = ca.SX.sym("u_ref", nu)
        weight = ca.SX.sym("weight", nu)
        x = steady_state(*[w[i] for i in range(6)])
        u = w[6:]
        residual = model.F(x, u, p) / scale
        sink = sink_rate_of(x)
        speed = w[0]
        h_speed = horizontal_speed_of(speed, sink)
        self.check = check_function(model)
        objective = ca.sumsqr(weight * (u - u_ref))
        params = ca.vertcat(p, scale, target, u_ref, weight)
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.tol": 1e-12,
            "ipopt.constr_viol_tol": 1e-12,
            "ipopt.max_iter": 300,
            "ipopt.fixed_variable_treatment": "make_parameter",
            "ipopt.sb": "yes",
        }
        glide_g = ca.vertcat(residual[list(LONGITUDINAL_ROWS)], -sink / speed)
        radius_row = h_speed - target[0] * target[1] * w[5]
        spiral_g = ca.vertcat(residual, -sink / speed, radius_row)
        # IPOPT problems, built on first use (most trims are square and never need them)
        self._nlp_specs = {
            "glide": {"x": w, "p": params, "f": objective, "g": glide_g},
            "spiral": {"x": w, "p": params, "f": objective, "g": spiral_g},
        }
        self._nlp_options = opts
        # the equations g(w) of each kind, for the square Newton solves (rows chosen per problem)
        self.equations = {
            "glide": ca.Function("glide_equations", [w, p, scale, target], [glide_g]),
            "spiral": ca.Function("spiral_equations", [w, p, scale, target], [spiral_g]),
        }
        self._functions: dict[tuple, object] = {}
        self._pending: list[BackgroundCompile] = []
        # straight flight per V^2 at speed V: drag, lift, pitch moment incl. Munk; its glide's angle
        alpha = ca.SX.sym("alpha")
        v_polar = ca.SX.sym("v_polar")
        u_sym = ca.SX.sym("u_polar", nu)
        tau, cor, _, _ = model.terms(steady_state(v_polar, alpha, 0, 0, 0, 0), u_sym, p)
        drag, lift = straight_flight_drag_lift(model, v_polar, alpha, u_sym, p)
        self.polar = ca.Function(
            "polar",
            [alpha, u_sym, p, v_polar],
            [ca.cse(ca.vertcat(drag, lift, tau[4] + cor[4]) / v_polar**2), glide_path_angle(drag, lift)],
        )
        self.residual_raw = ca.Function("steady_residual_raw", [w, p], [model.F(x, u, p)])
        self._maps: dict[tuple[str, int], ca.Function] = {}

    def nlp(self, kind: str) -> ca.Function:
        """The IPOPT trim NLP of a glide or spiral (fixed variables through their bounds)."""
        key = ("nlp", kind)
        if key not in self._functions:
            self._functions[key] = ca.nlpsol(f"{kind}_trim", "ipopt", self._nlp_specs[kind], self._nlp_options)
        return self._functions[key]

    def square_residual(self, kind: str, k: int) -> ca.Function:
        """``(z, fixed) -> rows``: the rows ``select_rows`` (k x m) of g(w_base + select_vars z) - goal
        (g the glide or spiral equations, scaled at the speed v_scale) for k unknowns z, with fixed =
        [p, v_scale, target, w_base, vec(select_vars), vec(select_rows), goal]; built once per (kind, k)."""
        return self._square(kind, k)[0]

    def _square(self, kind: str, k: int) -> tuple[ca.Function, ca.Function]:
        """The square residual of (kind, k) and its acceptance check ``(z, fixed) -> checked`` (the
        kind's :func:`check_function` at w = w_base + select_vars z)."""
        key = ("square", kind, k)
        if key not in self._functions:
            equations = self.equations[kind]
            n_w, m = equations.size1_in(0), equations.size1_out(0)
            z = ca.SX.sym("z", k)
            p = ca.SX.sym("p", equations.size1_in(1))
            v_scale, target = ca.SX.sym("v_scale"), ca.SX.sym("target", 2)
            w_base, goal = ca.SX.sym("w_base", n_w), ca.SX.sym("goal", m)
            select_vars, select_rows = ca.SX.sym("select_vars", n_w, k), ca.SX.sym("select_rows", k, m)
            w = w_base + select_vars @ z
            rows = select_rows @ (equations(w, p, scale_expression(self.model, v_scale, p), target) - goal)
            fixed = ca.vertcat(p, v_scale, target, w_base, ca.vec(select_vars), ca.vec(select_rows), goal)
            residual = ca.Function(f"{kind}_square_residual_{k}", [z, fixed], [rows])
            check = ca.Function(
                f"{kind}_square_check_{k}",
                [z, fixed],
                self.kind_check(kind).call([w, p]),
                ["z", "fixed"],
                self.check.name_out(),
            )
            self._functions[key] = (residual, check)
        return self._functions[key]

    def kind_check(self, kind: str) -> ca.Function:
        """:func:`check_function` of ``kind`` (the Newton kernels' check), built on first use."""
        key = ("check", kind)
        if key not in self._functions:
            self._functions[key] = check_function(self.model, kind)
        return self._functions[key]

    def _w_form(self, name: str, k: int, residual: ca.Function, extra: ca.Function) -> ca.Function:
        """The Newton solve (ROUND_ITER iterations) of a square problem in k entries of w (z-form
        ``residual`` and ``extra`` of :meth:`_square`'s layout) as a function of the whole w:
        ``(w0, fixed) -> (w, ||r||_2, *extra)``, with ``fixed`` that layout without w_base (the
        entries of w0 not selected are held)."""
        n_w, head = 6 + self.n_u, len(self.model.param_names) + FIXED_HEAD
        w0, fixed = ca.MX.sym("w0", n_w), ca.MX.sym("fixed", residual.size1_in(1) - n_w)
        select_vars = ca.reshape(fixed[head : head + n_w * k], n_w, k)
        z0 = select_vars.T @ w0
        base = w0 - select_vars @ z0
        z, norm, *out = newton_solve_function(f"{name}_z", residual, extra, ROUND_ITER)(
            z0, ca.vertcat(fixed[:head], base, fixed[head:])
        )
        return ca.Function(
            name,
            [w0, fixed],
            [base + select_vars @ z, norm, *out],
            ["w0", "fixed"],
            ["w", "newton_residual", *extra.name_out()],
        )

    def kernel(self, kind: str, k: int) -> NewtonKernel:
        """Newton kernel ``(w0, fixed) -> (w, ||r||_2, checked)`` of :meth:`square_residual` (fixed
        without w_base: see :func:`newton_fixed`) with the acceptance check of its solution (single
        solves and batches), compiled to C as the model's ``compiled`` mode says."""
        key = ("kernel", kind, k)
        if key not in self._functions:
            residual, check = self._square(kind, k)
            self._functions[key] = NewtonKernel(*self._compiled(self._w_form(f"{kind}_newton_{k}", k, residual, check)))
        return self._functions[key]

    def inverse_spiral_kernel(
        self, free: tuple[int, ...], rows: tuple[int, ...], step_free: tuple[int, ...], k_turn: int
    ) -> NewtonKernel:
        """The inverse spiral with its branch test in one call, ``(w0, fixed) -> (w, ||r||_2, checked,
        step_w, step ||r||_2, step_checked)``: the spiral equations ``rows`` solved for the entries
        ``free`` of w (the others held at w0's), then the half-input test's step problem: the rows
        of the force balance and sin(gamma) solved for ``step_free`` from half-way between w_start
        and the root, the turn input (index k_turn of u) pinned at half the root's, the other
        entries held at the root's (to BRANCH_TEST_STOP). Both by :func:`quasi_newton_solve_function`;
        ``fixed`` = [p, v_scale [m/s], turn radius [m], direction, sin(gamma), w_start]. One kernel
        per selection (a handful: which controls are held, radius or yaw rate), so the Jacobians
        see only the unknowns."""
        key = ("inverse_kernel", free, rows, step_free, k_turn)
        if key not in self._functions:
            n_w, n_p = 6 + self.n_u, len(self.model.param_names)
            turn = 6 + k_turn
            w0, fixed = ca.MX.sym("w0", n_w), ca.MX.sym("fixed", n_p + 4 + n_w)
            p, head, sin_gamma, w_start = ca.vertsplit(fixed, [0, n_p, n_p + 3, n_p + 4, n_p + 4 + n_w])
            direct = self._selected_spiral(f"spiral_inverse_{n_w}_{len(free)}", free, rows)
            z, norm = quasi_newton_solve_function(direct.name(), direct)(
                w0[list(free)], ca.vertcat(p, head, sin_gamma, w0)
            )
            w = _placed(w0, z, free)
            step = self._selected_spiral(f"spiral_step_{n_w}_{len(step_free)}", step_free, SPIRAL_GAMMA_ROWS)
            half_pin = np.array([0.0 if i in step_free else 0.5 if i == turn else 1.0 for i in range(n_w)])
            w_mid, step_base = 0.5 * (w_start + w), half_pin * w
            z_step, step_norm = quasi_newton_solve_function(step.name(), step, stop=BRANCH_TEST_STOP)(
                w_mid[list(step_free)], ca.vertcat(p, w_mid[0], 0, 1, sin_gamma, step_base)
            )
            step_w = _placed(step_base, z_step, step_free)
            check = self.kind_check("spiral")
            name = f"spiral_inverse_{'_'.join(map(str, free))}_r{len(rows)}_s{'_'.join(map(str, step_free))}"
            solve = ca.Function(
                name,
                [w0, fixed],
                [w, norm, *check.call([w, p]), step_w, step_norm, *check.call([step_w, p])],
                ["w0", "fixed"],
                ["w", "newton_residual", "checked", "step_w", "step_residual", "step_checked"],
            )
            self._functions[key] = NewtonKernel(*self._compiled(solve))
        return self._functions[key]

    def _selected_spiral(self, name: str, free: tuple[int, ...], rows: tuple[int, ...]) -> ca.Function:
        """``(z, [p, v_scale, radius, direction, sin_gamma, w_base]) -> rows``: the spiral equations
        (scaled at v_scale) at w_base with the entries ``free`` replaced by z, minus the goal (sin
        gamma in its row)."""
        n_w, n_p = 6 + self.n_u, len(self.model.param_names)
        z, p, head, sin_gamma, base = (
            ca.SX.sym("z", len(free)),
            ca.SX.sym("p", n_p),
            ca.SX.sym("head", 3),
            ca.SX.sym("sin_gamma"),
            ca.SX.sym("w_base", n_w),
        )
        w = ca.vertcat(*[z[free.index(i)] if i in free else base[i] for i in range(n_w)])
        g = self.equations["spiral"](w, p, scale_expression(self.model, head[0], p), head[1:])
        goal = ca.SX.zeros(g.numel())
        goal[SIN_GAMMA_ROW["spiral"]] = sin_gamma
        return ca.Function(name, [z, ca.vertcat(p, head, sin_gamma, base)], [(g - goal)[list(rows)]])

    def _compiled(self, function: ca.Function) -> tuple[ca.Function, object, object]:
        """(function to use now, starter of its background compilation or None, failure callback)
        by the model's ``compiled`` mode: True compiles now, "auto" in the background once the
        function is hot (HOT_CALLS evaluations), False never; failures keep the interpreted
        function and say why in ``model.cache['compiled_fallback']``."""

        def failed(exc: GliderError) -> None:
            self.model.cache["compiled_fallback"] = str(exc)

        def compile_later() -> BackgroundCompile:
            pending = BackgroundCompile(function)
            self._pending.append(pending)
            return pending

        mode = self.model.compiled
        try:
            if mode is True:
                return compile_function(function), None, failed
        except GliderError as exc:
            failed(exc)
        return function, (compile_later if mode == "auto" and compiler() is not None else None), failed

    def wait_compiled(self, timeout: float | None = None) -> None:
        """Start the background compilation of every kernel built so far (hot or not), block
        until they have finished, and use them."""
        holders = [
            h.single if isinstance(h, NewtonKernel) else h
            for h in self._functions.values()
            if isinstance(h, (NewtonKernel, BufferedFunction))
        ]
        for holder in holders:
            holder.start_compile()
        for pending in self._pending:
            pending.wait(timeout)
        self._pending.clear()
        for holder in holders:
            holder.refresh()

    @property
    def fast_check(self) -> BufferedFunction:
        """The check function through its buffer (compiled as the model's mode says)."""
        key = ("fast_check",)
        if key not in self._functions:
            self._functions[key] = BufferedFunction(*self._compiled(self.check))
        return self._functions[key]

    @property
    def forward_scan(self) -> BufferedFunction:
        """``(u, p) -> (4 x len(FORWARD_SCAN_FRACTIONS))``: the straight glides of controls u at angles of
        attack from 0 to max_angle_of_attack on the side of the net buoyancy (rows: speed [m/s],
        pitch [rad], pitch moment [N m], L/D), for the cheap first guess of forward glides."""
        key = ("forward_scan",)
        if key not in self._functions:
            u, p = ca.MX.sym("u", self.n_u), ca.MX.sym("p", len(self.model.param_names))
            fractions = ca.DM(FORWARD_SCAN_FRACTIONS).T
            m0 = u[self.model.input_index("net_buoyancy")]
            alphas = ca.if_else(m0 >= 0, 1, -1) * p[self.model.param_index("max_angle_of_attack")] * fractions
            point = _forward_scan_point(
                self.model, ca.SX.sym("u", self.n_u), ca.SX.sym("p", p.numel()), ca.SX.sym("alpha")
            )
            scan = point.map(len(FORWARD_SCAN_FRACTIONS))(alphas, u, p)
            self._functions[key] = BufferedFunction(*self._compiled(ca.Function("forward_scan", [u, p], [scan])))
        return self._functions[key]

    def mapped(self, name: str, n: int) -> ca.Function:
        """``getattr(self, name).map(n)``, built once per size."""
        key = (name, n)
        if key not in self._maps:
            self._maps[key] = getattr(self, name).map(n)
        return self._maps[key]


# angles of attack of the cheap first guess of a forward glide, as fractions of the maximum: from
# just off zero lift (where the flight-path angle of a straight glide is +-90 deg) outwards
FORWARD_SCAN_FRACTIONS = np.concatenate([[1e-3], np.arange(1, 25) / 24])


def _placed(w: ca.MX, z: ca.MX, free: tuple[int, ...]) -> ca.MX:
    """w with its entries ``free`` replaced by z."""
    n_w = w.numel()
    keep = np.ones(n_w)
    keep[list(free)] = 0.0
    place = ca.DM(ca.Sparsity.triplet(n_w, len(free), list(free), list(range(len(free)))), 1.0)
    return keep * w + place @ z


def _forward_scan_point(model: GliderModel, u: ca.SX, p: ca.SX, alpha: ca.SX) -> ca.Function:
    """``(alpha, u, p) -> [V, theta, pitch moment, L/D]`` of the straight glide of controls u at
    angle of attack alpha: the speed where the hydrodynamic force balances the net buoyancy (the
    force per V^2 taken at the reference speed, then once more at that speed for the Reynolds
    numbers), the pitch theta = alpha + gamma of the polar (as :func:`glide_polar`) and the
    pitch moment left there (zero at the trim)."""
    weight = ca.fabs(u[model.input_index("net_buoyancy")]) * p[model.param_index("gravity")]

    def polar(speed):
        drag, lift = straight_flight_drag_lift(model, speed, alpha, u, p)
        return drag / speed**2, lift / speed**2

    drag, lift = polar(p[model.param_index("reference_speed")])
    speed = ca.sqrt(weight / ca.sqrt(drag**2 + lift**2))
    drag, lift = polar(speed)
    gamma = glide_path_angle(drag, lift)
    speed = ca.sqrt(weight / ca.sqrt(drag**2 + lift**2))
    theta = alpha + gamma
    pitch = model.F(steady_state(speed, alpha, 0, 0, theta, 0), u, p)[4]
    return ca.Function(
        "forward_scan_point", [alpha, u, p], [ca.vertcat(speed, theta, pitch, ca.fabs(lift) / ca.fmax(drag, 1e-300))]
    )


def _solvers(model: GliderModel) -> _TrimSolvers:
    if "trim" not in model.cache:
        model.cache["trim"] = _TrimSolvers(model)
    return model.cache["trim"]


@synchronized
def wait_compiled(model: GliderModel, timeout: float | None = None) -> None:
    """Compile the model's trim kernels built so far (``compiled="auto"`` compiles a kernel by
    itself only once it is hot) and block until they are built (at most ``timeout`` s each), so
    that its trims use the compiled kernels from now on."""
    _solvers(model).wait_compiled(timeout)


def _parameters(model: GliderModel, p) -> np.ndarray:
    """The parameter vector to solve with (default the model's), checked as a valid vehicle."""
    if p is None:
        return model.p
    p = model.check_p(p)
    model.vehicle_at(p)  # validates the vehicle (cached per p)
    return p


def trim_residual_norm(model: GliderModel, trim: TrimPoint, p=None) -> float:
    """Scaled force residual of ``trim`` under parameter vector ``p`` (default ``trim.p``) [-]."""
    p = trim.p if p is None else model.check_p(p)
    scale = residual_scales(model, trim.speed, p)
    return float(np.linalg.norm(model.residual(trim.x, trim.u, p) / scale))


def parameters_of_trim(model: GliderModel, trim: TrimPoint, p=None, error=ModelError) -> np.ndarray:
    """The parameter vector to use at ``trim``: ``trim.p``, or ``p`` if it makes the trim's residual
    vanish too (scaled residual <= 10 RESIDUAL_TOL); otherwise raise ``error``."""
    if not isinstance(trim, TrimPoint):
        raise error(f"expected a TrimPoint, got {type(trim).__name__}")
    if tuple(trim.input_names) != tuple(model.input_names) or trim.p.shape != model.p.shape:
        raise error(
            f"the trim's inputs and parameters do not match this model: trim of '{trim.vehicle_name}' has "
            f"inputs {trim.input_names} and {trim.p.size} parameters, the model of '{model.vehicle.name}' "
            f"{model.input_names} and {model.p.size}"
        )
    if p is None:
        return trim.p
    p = model.check_p(p)
    norm = trim_residual_norm(model, trim, p)
    if not norm <= 10 * RESIDUAL_TOL:
        raise error(
            f"p does not describe the vehicle this trim was solved for: its scaled residual under p is "
            f"{norm:.3g} (expected <= {10 * RESIDUAL_TOL:g}); omit p to use trim.p "
            f"({model.describe_vehicle(trim.p)})"
        )
    return p


def _as_model(vehicle_or_model: Vehicle | GliderModel) -> GliderModel:
    if isinstance(vehicle_or_model, GliderModel):
        return vehicle_or_model
    if isinstance(vehicle_or_model, Vehicle):
        return build_model(vehicle_or_model)
    raise ModelError(f"expected a Vehicle or GliderModel, got {type(vehicle_or_model).__name__}")


# ----------------------------------------------------------------------------- helpers
def _check_limit(model: GliderModel, name: str, value: float, what: str, p: np.ndarray) -> None:
    lo, hi = parameter_context(model, p).limits[name]
    if not lo - 1e-9 <= value <= hi + 1e-9:
        unit = "kg" if name == "net_buoyancy" else ("m" if name == "movable_mass_x" else "deg")
        conv = (lambda z: z) if unit != "deg" else math.degrees
        raise TrimInfeasibleError(
            f"{what} needs {name} = {conv(value):.4g} {unit}, outside the actuator range "
            f"[{conv(lo):.4g}, {conv(hi):.4g}] {unit}"
        )


def _describe(model: GliderModel, controls: dict[str, float]) -> str:
    """Human-readable controls (angles in degrees)."""
    parts = []
    for name, value in controls.items():
        if name in ("roll_mass_angle", "elevator", "rudder"):
            parts.append(f"{name} = {math.degrees(value):.3g} deg")
        else:
            parts.append(f"{name} = {value:.4g} {'kg' if name == 'net_buoyancy' else 'm'}")
    return ", ".join(parts)


def _controls_dict(model: GliderModel, u: np.ndarray) -> dict[str, float]:
    return {name: float(u[i]) for i, name in enumerate(model.input_names)}


def _check_controls(model: GliderModel, controls: dict[str, float | None], p: np.ndarray) -> dict[str, float]:
    """Drop None entries; reject inputs the vehicle does not have and values out of range."""
    out = {}
    limits = parameter_context(model, p).limits
    for name, value in controls.items():
        if value is None:
            continue
        if name not in model.input_names:
            if value == 0.0:
                continue
            raise ModelError(
                f"vehicle '{model.vehicle.name}' has no actuator '{name}' "
                f"(inputs: {list(model.input_names)}), got {_describe(model, {name: value})}"
            )
        if not math.isfinite(value):
            raise TrimInfeasibleError(f"{name} must be finite, got {value}")
        lo, hi = limits[name]
        if not lo - 1e-9 <= value <= hi + 1e-9:
            angle = name in ("roll_mass_angle", "elevator", "rudder")
            conv, unit = (math.degrees, "deg") if angle else ((lambda z: z), INPUT_UNITS[name])
            raise TrimInfeasibleError(
                f"{name} = {conv(value):.4g} {unit} is outside the actuator range "
                f"[{conv(lo):.4g}, {conv(hi):.4g}] {unit}"
            )
        out[name] = float(value)
    return out


def _finish(
    model: GliderModel,
    kind: str,
    w: np.ndarray,
    p: np.ndarray,
    status: str,
    iterations: int,
    t0: float,
    solver: str,
    extra: dict | None = None,
    targets: dict[str, float] | None = None,
    checked: np.ndarray | None = None,
    unbalanced_rows: tuple[int, ...] = (),
) -> TrimPoint:
    """Verify a steady motion and wrap it as a TrimPoint.

    Raises TrimFailedError if the scaled force residual exceeds RESIDUAL_TOL or a requested
    target (``flight_path_angle`` [rad], ``turn_radius`` [m], ``yaw_rate`` [rad/s], ``speed``
    [m/s], ``pitch`` [rad]) is missed by more than SPEC_TOL (relative), TrimInfeasibleError outside the limits.
    ``checked``: the check vector (CHECK_* layout) at (w, p) when already evaluated (Newton
    kernels). ``unbalanced_rows``: rows of F not imposed (the pitch moment, row 4, of a glide
    without moment balance); they are left out of the residual norm and reported in ``extra``."""
    if checked is None:
        checked = _solvers(model).fast_check(w, p)[0]
    check = checked.tolist()
    values = w.tolist()
    extra = dict(extra) if extra else {}
    if kind == "spiral":  # the seed paper's R = m V^2 / L beside the true radius (physics.md §7; not valid)
        lift, mass = check[CHECK_LIFT], check[CHECK_MASS]
        extra = {"paper_turn_radius_m": mass * values[0] ** 2 / lift if lift != 0 else None, "lift_n": lift, **extra}
    norm = check[CHECK_NORM]
    if unbalanced_rows:
        res = check[CHECK_RESIDUAL]
        extra["unbalanced_residual"] = {int(i): res[i] for i in unbalanced_rows}
        norm = math.sqrt(sum(r * r for i, r in enumerate(res) if i not in unbalanced_rows))
    if not norm <= RESIDUAL_TOL:  # also NaN
        raise TrimFailedError(
            f"{kind} trim rejected: scaled residual {norm:.3g} exceeds {RESIDUAL_TOL:g} "
            f"(solver {solver}, status {status})",
            status=status,
            last_iterate=dict(zip(STEADY_NAMES + model.input_names, values, strict=True)),
        )
    sink, h_speed, sin_gamma = check[CHECK_SINK], check[CHECK_H_SPEED], check[CHECK_SIN_GAMMA]
    speed, alpha, beta, phi, theta, yaw = values[:6]
    if kind == "spiral" and abs(yaw) < MIN_YAW_RATE:
        raise TrimInfeasibleError(
            f"these controls give no turn (yaw rate {yaw:.3g} rad/s): with the roll mass centred and the rudder "
            "neutral the steady motion is a straight glide; use a glide trim, or give a roll-mass angle or rudder"
        )
    radius = None if kind == "glide" else h_speed / abs(yaw)
    c = parameter_context(model, p)
    controls = dict(zip(model.input_names, values[6:], strict=True))
    if check[CHECK_INSIDE] != 1.0:  # outside the solvers' box: within the limits (1e-9) all the same?
        outside = [
            n
            for n, v, a, b in zip(model.input_names, values[6:], c.lower_list, c.upper_list, strict=True)
            if not a - 1e-9 <= v <= b + 1e-9
        ]
        if outside or abs(alpha) > c.max_alpha + 1e-9:
            raise TrimInfeasibleError(
                f"{kind} trim rejected: it needs {_describe(model, controls)} at angle of attack "
                f"{math.degrees(alpha):.3g} deg, beyond the limits of this vehicle "
                f"({', '.join(outside) or 'max_angle_of_attack'} out of range)"
            )
    achieved = (
        {"flight_path_angle": sin_gamma, "turn_radius": radius, "yaw_rate": yaw, "speed": speed, "pitch": theta}
        if targets
        else None
    )
    for name, target in targets.items() if targets else ():
        value = achieved[name]
        goal = math.sin(target) if name == "flight_path_angle" else target
        if value is None or not abs(value - goal) <= SPEC_TOL * max(1.0, abs(goal)):
            raise TrimFailedError(
                f"{kind} trim rejected: {name} target {target:.6g} missed (got {value}) with solver {solver}, "
                f"status {status}",
                status=status,
                last_iterate=dict(zip(STEADY_NAMES + model.input_names, values, strict=True)),
            )
    return TrimPoint.of_fields(
        kind=kind,
        vehicle_name=c.vehicle_name,
        x=checked[CHECK_X].copy(),
        u=w[6:].copy(),
        input_names=model.input_names,
        p=p,
        speed=speed,
        alpha=alpha,
        beta=beta,
        phi=phi,
        theta=theta,
        flight_path_angle=math.asin(max(-1.0, min(1.0, sin_gamma))),
        yaw_rate=yaw,
        turn_radius=radius,
        horizontal_speed=h_speed,
        sink_rate=sink,
        controls=controls,
        residual_norm=norm,
        status=status,
        iterations=iterations,
        solve_time_s=time.perf_counter() - t0,
        solver=solver,
        extra=extra,
    )


def on_small_alpha_branch(model: GliderModel, w: np.ndarray, p: np.ndarray, checked: np.ndarray | None = None) -> bool:
    """Whether a glide lies on the branch from zero lift to the best L/D (|gamma| falls as alpha
    moves away from the zero-lift angle on the straight-flight polar at its speed and controls),
    the branch the polar-based solves select; the other root of the same gamma is beyond the
    best L/D. ``checked``: the check vector at (w, p) when already evaluated."""
    if checked is None:
        checked = _solvers(model).fast_check(w, p)[0]
    return bool(checked[CHECK_BRANCH] < 0.0)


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


def _ipopt(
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
    s = _solvers(model)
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


def _ipopt_or_fail(model, kind, *args, infeasible: str | None = None, **kwargs):
    """:func:`_ipopt`, raising TrimFailedError unless it converged; ``infeasible``: the message
    of the TrimInfeasibleError raised instead when IPOPT proves the problem infeasible."""
    w, status, iters = _ipopt(model, kind, *args, **kwargs)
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
    free: list[int],
    rows: list[int],
    p: np.ndarray,
    sin_gamma: float = 0.0,
    radius: float = 0.0,
    direction: float = 1.0,
) -> tuple[np.ndarray, bool, np.ndarray]:
    """Solve the rows ``rows`` of the ``kind`` equations (glide: 3 longitudinal force rows, sin gamma;
    spiral: 6 force rows, sin gamma, radius) for the entries ``free`` of w, the others held at w0's
    values; targets sin_gamma and radius [m] with turn ``direction``. Returns (w, ok, checked): ok
    only for a converged root inside the speed, angle and actuator box; checked the check vector
    at w (for :func:`_finish`)."""
    if len(free) != len(rows):
        raise ModelError(f"a square Newton solve needs as many unknowns as equations, got {len(free)} and {len(rows)}")
    w0, fixed = newton_fixed(model, kind, w0, free, rows, p, sin_gamma, radius, direction)
    w, converged, (checked,) = _solvers(model).kernel(kind, len(free)).solve_one(w0, fixed)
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
    """The start w0 (as floats) and the ``fixed`` vector of :meth:`_TrimSolvers.kernel` of a square
    problem: the ``rows`` of the ``kind`` equations solved for the entries ``free`` of w, scaled at
    w0's speed."""
    w0 = np.asarray(w0, float)
    selection, goal = _selection(kind, len(w0), tuple(free), tuple(rows))
    if sin_gamma:
        goal = goal.copy()
        goal[SIN_GAMMA_ROW[kind]] = sin_gamma
    return w0, np.concatenate([p, (w0[0], radius, direction), selection, goal])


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


def _newton(model: GliderModel, kind: str, guess: np.ndarray, u: np.ndarray, p: np.ndarray):
    """Forward problem (controls u given) by Newton from the guessed steady states; (w, ok)."""
    if kind == "glide":
        w0 = np.concatenate([[guess[0], guess[1], 0, 0, guess[2], 0], u])
        return square_newton(model, "glide", w0, GLIDE_STATE_VARS, [0, 1, 2], p)
    return square_newton(model, "spiral", np.concatenate([guess, u]), SPIRAL_STATE_VARS, list(range(6)), p)


# ----------------------------------------------------------------------------- glide
def _w_of(trim: TrimPoint) -> np.ndarray:
    """Steady-motion variables [V, alpha, beta, phi, theta, Omega, u] of a trim."""
    return np.concatenate([[trim.speed, trim.alpha, trim.beta, trim.phi, trim.theta, trim.yaw_rate], trim.u])
