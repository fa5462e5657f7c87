"""Newton solves of square trim problems in CasADi calls of ROUND_ITER iterations, and the
optional compiled (C) path.

A Newton *kernel* is one CasADi Function ``solve(z0, fixed) -> (z, ||r(z)||_2, extra...)`` of a
square residual r (k equations, k unknowns): ROUND_ITER iterations of CasADi's ``fast_newton``
root-finder (exact Jacobian, code-generable) followed by any post-solve outputs (the trim
solvers' acceptance check), built once per model and problem size (the trim solvers wrap it to
take and return the whole steady motion w: ``solve(w0, fixed) -> (w, ...)``). A solve calls it
until converged (a warm start: once). Many trims are solved together by mapping it over
columns; each round re-runs only the columns still going. The inverse spiral's kernel, a cold
start far from the root, is built per selection of unknowns and uses
:func:`quasi_newton_solve_function` instead: up to QUASI_ITER steps in one call, most of them
costing a residual evaluation rather than a Jacobian.

With a C compiler present, kernels are compiled (:mod:`glider_casadi.trim.compiled`); the
interpreted Function is the fallback and gives the same numbers to rounding (1e-12).
"""

from __future__ import annotations

import math
import threading
import time

import casadi as ca
import numpy as np

from glider_casadi.errors import ModelError
from glider_casadi.trim.compile_cost import CompileBudget, compile_seconds
from glider_casadi.trim.compiled import BackgroundCompile

RESIDUAL_STOP = 1e-13  # ||r||_inf of the scaled equations at which Newton stops
STEP_STOP = 1e-15  # ||step||_inf at which Newton stops
CONVERGED = 1e-12  # ||r||_2 below which a solve counts as converged (trims are then verified)
ROUND_ITER = 3  # Newton iterations per kernel call: a warm start converges in one call, and no
# Jacobian is evaluated at the root only to find it converged
MAX_ROUNDS = 14  # kernel calls of one solve (42 iterations)


def newton_root(name: str, residual: ca.Function, max_iter: int = ROUND_ITER) -> ca.Function:
    """CasADi's ``fast_newton`` on ``residual(z, fixed) -> r`` (square): ``(z0, fixed) -> z`` after at
    most ``max_iter`` iterations (fewer once ||r||_inf <= RESIDUAL_STOP or the step is below
    STEP_STOP; the last iterate when it has not converged)."""
    return ca.rootfinder(
        name,
        "fast_newton",
        residual,
        {"abstol": RESIDUAL_STOP, "abstolStep": STEP_STOP, "max_iter": max_iter, "error_on_fail": False},
    )


def newton_solve_function(
    name: str, residual: ca.Function, extra: ca.Function | None = None, max_iter: int = ROUND_ITER
) -> ca.Function:
    """Newton on ``residual(z, fixed) -> r`` (square) from z0, in one Function:
    ``(z0, fixed) -> (z, ||r(z)||_2, *extra(z, fixed))``, ``max_iter`` iterations per call (the
    2-norm, not CasADi's norm_inf, which drops NaN: a NaN iterate never counts as converged).
    With SX ``residual`` and ``extra`` the residual norm and the extra outputs at the root are one
    SX function with their common subexpressions shared (``casadi.cse``: the model's forces are
    evaluated once for both; the same operations, so the same numbers, and about 15 % less C)."""
    z0 = ca.MX.sym("z0", residual.size1_in(0))
    fixed = ca.MX.sym("fixed", residual.size1_in(1))
    z = newton_root(f"{name}_root", residual, max_iter)(z0, fixed)
    names = ["z", "newton_residual"]
    if extra is None:
        return ca.Function(name, [z0, fixed], [z, ca.norm_2(residual(z, fixed))], ["z0", "fixed"], names)
    if residual.is_a("SXFunction") and extra.is_a("SXFunction") and hasattr(ca, "cse"):
        zs, fs = ca.SX.sym("z", residual.size1_in(0)), ca.SX.sym("fixed", residual.size1_in(1))
        post = ca.Function(f"{name}_post", [zs, fs], ca.cse([ca.norm_2(residual(zs, fs)), *extra.call([zs, fs])]))
        outputs = post.call([z, fixed])
    else:
        outputs = [ca.norm_2(residual(z, fixed)), *extra.call([z, fixed])]
    return ca.Function(name, [z0, fixed], [z, *outputs], ["z0", "fixed"], names + extra.name_out())


QUASI_ITER = 30  # iterations of a quasi-Newton solve (one residual evaluation each, a Jacobian when needed)
QUASI_PROGRESS = 0.5  # a step that does not reduce ||r||_2 by this factor refreshes the Jacobian


def hoist_parametric(residual: ca.Function) -> tuple[ca.Function, ca.Function]:
    """``residual(z, fixed)`` split into ``(z, [fixed; c]) -> r`` and ``fixed -> c``, c its parts that
    depend on ``fixed`` alone (geometry, held controls, scales), evaluated once per solve instead
    of once per iteration (the same expressions: the same numbers; c is empty where CasADi has
    no ``extract_parametric``)."""
    z, fixed = ca.SX.sym("z", residual.size1_in(0)), ca.SX.sym("fixed", residual.size1_in(1))
    split = getattr(ca, "extract_parametric", None)  # (CasADi >= 3.7; without it nothing is hoisted)
    parts = split(residual(z, fixed), fixed) if split is not None else None
    rows, symbols, parametric = parts if isinstance(parts, tuple) and len(parts) == 3 else (residual(z, fixed), [], [])
    c = ca.vertcat(ca.SX(0, 1), *symbols)
    return (
        ca.Function(f"{residual.name()}_hoisted", [z, ca.vertcat(fixed, c)], [rows]),
        ca.Function(f"{residual.name()}_parametric", [fixed], [ca.vertcat(ca.SX(0, 1), *parametric)]),
    )


def quasi_newton_solve_function(
    name: str, residual: ca.Function, max_iter: int = QUASI_ITER, stop: float = RESIDUAL_STOP
) -> ca.Function:
    """``(z0, fixed) -> (z, ||r(z)||_2)`` of ``residual(z, fixed) -> r`` (square) as
    :func:`newton_solve_function`, with Broyden's rank-one Jacobian update: each of at most
    ``max_iter`` iterations is a step z - J^-1 r and one residual evaluation; J starts exact
    (AD) at z0 and is evaluated afresh at the new iterate after a step that does not reduce
    ||r||_2 by QUASI_PROGRESS (so far from the root it is Newton's method, near it a residual
    evaluation per step instead of a Jacobian). Stops as :func:`newton_root` does (or at a
    non-finite residual; ``stop``: the ||r||_inf to stop at); the iterations left after that are
    skipped."""
    k = residual.size1_in(0)
    hoisted, parametric = hoist_parametric(residual)
    z, fixed = ca.SX.sym("z", k), ca.SX.sym("fixed", hoisted.size1_in(1))
    r = hoisted(z, fixed)
    # (reverse mode: for the spiral equations about a fifth cheaper than forward mode's k directions)
    jacobian = ca.Function(f"{name}_jacobian", [z, fixed], [ca.jtimes(r, z, ca.SX.eye(k), True).T, r])
    j, r_old = ca.SX.sym("J", k, k), ca.SX.sym("r", k)
    dz = -ca.solve(j, r_old)
    z_new = z + dz
    r_new = hoisted(z_new, fixed)
    r_inf = ca.norm_inf(r_new)
    done = ca.logic_or(
        ca.logic_or(r_inf <= stop, ca.norm_inf(dz) <= STEP_STOP), ca.logic_not(ca.norm_2(r_new) < np.inf)
    )  # (NaN or inf: stop)
    step = ca.Function(
        f"{name}_step",
        [z, r_old, j, fixed],
        [z_new, r_new, dz, ca.norm_2(r_new) <= QUASI_PROGRESS * ca.norm_2(r_old), done],
    )
    dz_s, r_s = ca.SX.sym("dz", k), ca.SX.sym("r_new", k)
    update = ca.Function(
        f"{name}_update", [z, r_s, dz_s, j, fixed], [j + r_s @ dz_s.T / ca.dot(dz_s, dz_s), r_s]
    )  # Broyden: J dz = -r, so y - J dz = r_new
    zm, rm, jm, fm = ca.MX.sym("z", k), ca.MX.sym("r", k), ca.MX.sym("J", k, k), ca.MX.sym("fixed", fixed.numel())
    dzm = ca.MX.sym("dz", k)
    refresh = ca.Function(f"{name}_refresh", [zm, rm, dzm, jm, fm], jacobian.call([zm, fm]))  # (a call: one copy of J)
    new_jacobian = ca.Function.conditional(f"{name}_new_jacobian", [refresh], update)  # case 0: refresh

    z1, r1, dz1, good, done1 = step(zm, rm, jm, fm)
    j1, r1 = new_jacobian(ca.logic_or(good, done1), z1, r1, dz1, jm, fm)  # (no Jacobian once done)
    iterate = ca.Function(f"{name}_iterate", [zm, rm, jm, fm], [z1, r1, j1, done1])
    same = ca.Function(f"{name}_same", [zm, rm, jm, fm], [zm, rm, jm, 1])
    iteration = ca.Function.conditional(f"{name}_iteration", [iterate], same)  # case 0: iterate

    z0 = ca.MX.sym("z0", k)
    given = ca.MX.sym("fixed", residual.size1_in(1))
    f_all = ca.vertcat(given, parametric(given))
    j_k, r_k = jacobian(z0, f_all)
    z_k = z0
    finished = ca.logic_or(ca.norm_inf(r_k) <= stop, ca.logic_not(ca.norm_2(r_k) < np.inf))
    for _ in range(max_iter):
        z_k, r_k, j_k, finished = iteration(finished, z_k, r_k, j_k, f_all)
    return ca.Function(name, [z0, given], [z_k, ca.norm_2(r_k)], ["z0", "fixed"], ["z", "newton_residual"])


class BufferedFunction:
    """Low-overhead calls of a dense CasADi Function through its evaluation buffer (a few
    microseconds instead of tens per call); one buffer per thread, so it is safe to share.
    ``compile_later``: starts a :class:`BackgroundCompile` of the same function, called once the
    interpreted calls so far would have repaid the compilation (``budget``, a
    :class:`~glider_casadi.trim.compile_cost.CompileBudget` fed with the measured CPU time of each
    call) or by :meth:`start_compile`; the compiled function is used from the first call after
    it is built (``on_error(exc)`` is told when the compilation fails)."""

    def __init__(self, function: ca.Function, compile_later=None, on_error=None, compile_cost: float | None = None):
        self.function = function
        self.version = 0
        self.pending: BackgroundCompile | None = None
        self._compile_later = compile_later
        self.budget = None  # (compile_cost: the estimated compiler CPU [s] when the caller has it)
        if compile_later is not None:
            self.budget = CompileBudget(compile_seconds(function) if compile_cost is None else compile_cost)
        self._on_error = on_error
        self._local = threading.local()

    def spend(self, seconds: float, n: int = 1) -> None:
        """Account n interpreted evaluations that took ``seconds`` [CPU s]; start the background
        compilation once they would have repaid it."""
        budget = self.budget
        if self._compile_later is not None and budget is not None and budget.record(seconds, n):
            self.start_compile()

    def start_compile(self) -> None:
        """Start the background compilation now (if there is one and it has not started)."""
        later, self._compile_later = self._compile_later, None
        if later is None:
            return
        try:
            self.pending = later()
        except ModelError as exc:
            if self._on_error is not None:
                self._on_error(exc)

    def refresh(self) -> None:
        """Switch to the compiled function if its background compilation has finished."""
        pending = self.pending
        if pending is None:
            return
        try:
            compiled = pending.poll()
        except ModelError as exc:
            self.pending = None
            if self._on_error is not None:
                self._on_error(exc)
            return
        if compiled is not None:
            self.function, self.pending = compiled, None
            self.version += 1

    def _state(self):
        state = getattr(self._local, "state", None)
        if state is None or state[4] != self.version:
            version, f = self.version, self.function
            buffer, evaluate = f.buffer()
            args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
            ends = np.cumsum([f.nnz_out(i) for i in range(f.n_out())]).tolist()
            flat = np.zeros(ends[-1] if ends else 0)  # all outputs in one array: one copy per call
            for i, a in enumerate(args):
                buffer.set_arg(i, memoryview(a))
            for i, (start, end) in enumerate(zip([0, *ends], ends, strict=False)):
                buffer.set_res(i, memoryview(flat[start:end]))
            state = self._local.state = (
                buffer,
                evaluate,
                args,
                (flat, list(zip([0, *ends], ends, strict=False))),
                version,
            )
        return state

    def __call__(self, *inputs) -> list[np.ndarray]:
        """Outputs (flattened column-major; fresh arrays, views of one copy of the buffer) for
        dense column inputs (1-D, any sequence)."""
        if self.pending is not None:
            self.refresh()
        timed = self._compile_later is not None  # (interpreted calls are timed until compiling pays)
        began = time.thread_time() if timed else 0.0
        _, evaluate, args, (flat, bounds), _ = self._state()
        for arg, value in zip(args, inputs, strict=True):
            arg[:] = value  # dense column inputs
        evaluate()
        out = flat.copy()
        if timed:
            self.spend(time.thread_time() - began)
        return [out[start:end] for start, end in bounds]


class NewtonKernel:
    """A Newton solve Function ``(z0, fixed) -> (z, ||r||_2, extra...)`` (:func:`newton_solve_function`
    or :func:`quasi_newton_solve_function`, or the trim solvers' form of it in the whole steady
    motion w; interpreted or compiled): single
    columns through its evaluation buffer, batches through maps cached per batch size;
    ``compile_later``/``on_error``/``compile_cost`` as for :class:`BufferedFunction` (a batch
    counts its columns and its CPU time)."""

    def __init__(self, solve: ca.Function, compile_later=None, on_error=None, compile_cost: float | None = None):
        self.single = BufferedFunction(solve, compile_later, on_error, compile_cost)
        self._maps: dict[tuple[int, int], BufferedFunction] = {}
        self._lock = threading.Lock()

    @property
    def function(self) -> ca.Function:
        """The solve Function in use (the compiled one once it is ready)."""
        return self.single.function

    def _mapped(self, n: int) -> BufferedFunction:
        """The solve mapped over n columns, called through its evaluation buffer (no DM
        conversions of the inputs and outputs)."""
        self.single.refresh()
        key = (n, self.single.version)
        with self._lock:
            if key not in self._maps:
                if len(self._maps) > 16:
                    self._maps.clear()
                self._maps[key] = BufferedFunction(self.function.map(n))
            return self._maps[key]

    def solve_one(
        self, z0: np.ndarray, fixed: np.ndarray, rounds: int = MAX_ROUNDS
    ) -> tuple[np.ndarray, bool, list[np.ndarray]]:
        """Newton from one start z0 with parameters ``fixed``: (z, converged, extra outputs), in
        calls (rounds of the kernel's iterations) until converged, non-finite or ``rounds``."""
        z, norm, extra = z0, math.inf, []
        for _ in range(rounds):
            z, norms, *extra = self.single(z, fixed)
            norm = float(norms[0])
            if norm <= CONVERGED or not math.isfinite(norm):
                break
        return z, norm <= CONVERGED, extra  # (NaN or inf in z: a NaN or inf 2-norm, not converged)

    def solve(self, z0: np.ndarray, fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """Newton from the columns of z0 (k x N) with parameters ``fixed`` (n_f x N), each column
        to its own convergence (rounds as :meth:`solve_one`, on the columns still going):
        (z, converged mask, extra outputs (rows x N))."""
        z = np.array(z0, dtype=float, ndmin=2, copy=True)
        fixed = np.asarray(fixed, dtype=float)
        n = z.shape[1]
        ok = np.zeros(n, dtype=bool)
        extra: list[np.ndarray] | None = None
        active = np.arange(n)
        for _ in range(MAX_ROUNDS):
            mapped, start = self._mapped(active.size), time.thread_time()
            values = mapped(z[:, active].ravel(order="F"), fixed[:, active].ravel(order="F"))
            self.single.spend(time.thread_time() - start, active.size)  # (until compiling pays)
            out = [v.reshape((-1, active.size), order="F") for v in values]  # (column-major k x n)
            if extra is None:
                extra = [np.full((v.shape[0], n), np.nan) for v in out[2:]]
            z[:, active] = out[0]
            for full, part in zip(extra, out[2:], strict=True):
                full[:, active] = part
            finite = np.all(np.isfinite(out[0]), axis=0)
            done = out[1][0] <= CONVERGED
            ok[active[done & finite]] = True
            active = active[~done & finite]
            if active.size == 0:
                break
        return z, ok, extra or []
