"""The CasADi functions of the trim solvers, built once per model: the steady equations of
glides and spirals, the IPOPT NLPs, the Newton and quasi-Newton kernels (with the acceptance
check fused in), the straight-flight polar and the forward-glide scan; compiled as the model's
``compiled`` mode says (see :mod:`glider_casadi.trim.newton`)."""

from __future__ import annotations

from typing import Any, cast

import casadi as ca
import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import GliderError
from glider_casadi.trim.check import check_function, glide_path_angle, straight_flight_drag_lift
from glider_casadi.trim.compile_cost import compile_seconds
from glider_casadi.trim.compiled import BackgroundCompile, compile_function, compiler, load_cached
from glider_casadi.trim.context import scale_expression
from glider_casadi.trim.newton import (
    ROUND_ITER,
    BufferedFunction,
    NewtonKernel,
    newton_solve_function,
    quasi_newton_solve_function,
)
from glider_casadi.trim.point import LONGITUDINAL_ROWS, RESIDUAL_TOL, horizontal_speed_of, sink_rate_of, steady_state

# ||r||_inf at which the half-input test's spiral stops (a topological test: its scaled equations
# converged to the trims' bound, ||r||_2 <= RESIDUAL_TOL, not to rounding)
BRANCH_TEST_STOP = RESIDUAL_TOL / 3

FIXED_HEAD = 3  # entries after p in a square problem's ``fixed``: v_scale [m/s], turn radius [m], direction

# rows of the equations g(w): glide [surge, heave, pitch, sin gamma], spiral [6 force rows, sin gamma, radius]
SIN_GAMMA_ROW = {"glide": 3, "spiral": 6}

SPIRAL_GAMMA_ROWS = tuple(range(7))  # the spiral's force rows and its flight-path angle (no radius row)

RADIUS_ROW = 7


class TrimFunctions:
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
        opts: dict[str, Any] = {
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
        self._functions: dict[tuple, Any] = {}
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

    def _compiled(self, function: ca.Function) -> tuple[ca.Function, object, object, float | None]:
        """(function to use now, starter of its background compilation or None, failure callback)
        by the model's ``compiled`` mode: True compiles now, "auto" takes a library already in
        the kernel cache at once and otherwise compiles in the background once the calls made
        would have repaid the compiler (:mod:`glider_casadi.trim.compile_cost`), False never;
        failures keep the interpreted function and say why in ``model.shared['compiled_fallback']``.
        The fourth item: the estimated compiler CPU time [s] (auto mode; None otherwise)."""

        def failed(exc: GliderError) -> None:
            self.model.shared["compiled_fallback"] = str(exc)

        def compile_later() -> BackgroundCompile:
            pending = BackgroundCompile(function)
            self._pending.append(pending)
            return pending

        mode = self.model.compiled
        auto = mode == "auto" and compiler() is not None
        serialized = function.serialize() if auto else None  # (once: the library name and the compile cost)
        try:
            if mode is True:
                return compile_function(function), None, failed, None
            if auto:
                cached = load_cached(function, serialized)
                if cached is not None:
                    return cached, None, failed, None
        except GliderError as exc:
            failed(exc)
        if not auto:
            return function, None, failed, None
        return function, compile_later, failed, compile_seconds(function, serialized)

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
    return cast(ca.MX, keep * w + place @ z)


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


def trim_functions(model: GliderModel) -> TrimFunctions:
    """The model's :class:`TrimFunctions` (shared by the models of its structure)."""
    if "trim" not in model.shared:
        model.shared["trim"] = TrimFunctions(model)
    return model.shared["trim"]


@synchronized
def wait_compiled(model: GliderModel, timeout: float | None = None) -> None:
    """Compile the model's trim kernels built so far (``compiled="auto"`` compiles a kernel by
    itself only once its calls would have repaid the compiler) and block until they are built
    (at most ``timeout`` s each), so that its trims use the compiled kernels from now on."""
    trim_functions(model).wait_compiled(timeout)
