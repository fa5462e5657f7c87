"""Peer cases: the project against the strongest alternative a CasADi user would write, CasADi's
own ``rootfinder("fast_newton")`` on the same square problem, generated as C, compiled and called
through its evaluation buffer.

``casadi-rootfinder-compiled``: for each trim, the unknowns and equations of the project's square
Newton problem (:class:`problems.SteadyProblem`, written from the model's public ``F`` and ``f`` by
:func:`problems.steady_equations_function`, F scaled by ``residual_scales`` at the start's speed),
``casadi.rootfinder(..., "fast_newton", ...)`` with the project's stopping tolerances and iteration
budget (PEER_OPTIONS), wrapped as ``(z0, q) -> (w, ||g(w)||_2)``; C from ``casadi.CodeGenerator``,
compiled with the project's compiler and flags (``-fPIC -shared``) once, outside the timed region,
cached on disk (PEER_FOLDER), loaded by ``casadi.external``; every call copies the case's start
and parameters into the ``Function.buffer()`` arrays and evaluates it (the inputs are built once
per case). Cold peers start from the project's small-angle start (``Preset.naive_w``; the
forward glide, which has no small-angle start in the project, from the naive guess of the other
cold baselines), warm ones from the trim the project is warm-started with.

``casadi-map-rootfinder-compiled``: the same rootfinder (with the smooth metrics of the sweep
appended as outputs) mapped over a batch by ``Function.map(N)``, compiled and buffered, every
point cold from the small-angle start, against the project's sweep of the same points.

Rows carry the peer's start, build, compile time, convergence and whether it found the project's
root in ``note`` (and the compile time in ``baseline_compile_s``); a peer that does not converge
misses the accuracy bound in its row. Skipped with a message when there is no C compiler.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import platform
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import casadi as ca
import numpy as np

import glider_casadi as gc
from benchmarks.cases_trim import ALL_ROWS, GLIDE_ROWS, TURN_RADIUS
from benchmarks.harness import Candidate, Settings, case, compare
from benchmarks.problems import (
    FLIGHT_PATH_ANGLE,
    PRESETS,
    STEADY_NAMES,
    TRIM_ACCURACY,
    SteadyProblem,
    preset,
    steady_equations_function,
    w_of,
)
from glider_casadi.design.metrics import smooth_metric_function
from glider_casadi.trim import RESIDUAL_TOL, steady_state
from glider_casadi.trim.compiled import compile_flags, compiler, private_cache_dir
from glider_casadi.trim.context import scale_expression
from glider_casadi.trim.newton import MAX_ROUNDS, RESIDUAL_STOP, ROUND_ITER, STEP_STOP

PEER = "casadi-rootfinder-compiled"
MAP_PEER = "casadi-map-rootfinder-compiled"
# the project's Newton stopping rule (||g||_inf, step) and its iteration budget (MAX_ROUNDS calls of ROUND_ITER)
PEER_OPTIONS = {"abstol": RESIDUAL_STOP, "abstolStep": STEP_STOP, "max_iter": MAX_ROUNDS * ROUND_ITER}
PEER_FOLDER = "benchmark-peers"  # subfolder of the project's kernel cache holding the peers' libraries
SWEEP_PRESET = "utp-tapered"
SWEEP_SPEED = 0.3  # [m/s]
SWEEP_CHORDS = (0.08, 0.16)  # [m] wing root chord range
SWEEP_GAMMAS_DEG = (-15.0, -45.0)  # [deg] flight-path angle range
SWEEP_METRICS = ("net_buoyancy", "movable_mass_x", "lift_to_drag", "glide_ratio")  # smooth registry metrics


@dataclass(frozen=True)
class PeerLibrary:
    """A peer's compiled Function, the wall time [s] its C generation and compilation took (in
    this run or, when ``cached``, in the run that built the library) and the compiler command."""

    function: ca.Function
    compile_s: float
    cached: bool
    command: str

    def describe(self) -> str:
        """How the library was built, for a row's note."""
        when = "when it was compiled; loaded from the disk cache" if self.cached else "compiling now, then cached"
        return (
            f"C from casadi.CodeGenerator, compiled once outside the timed region ({self.command}; "
            f"{self.compile_s:.2f} s wall {when}), loaded by casadi.external, called through Function.buffer()"
        )


def compile_peer(function: ca.Function) -> PeerLibrary:
    """``function`` generated as C, compiled with the project's compiler and flags into a shared
    library (cached in PEER_FOLDER of the project's cache by a hash of the function, CasADi, the
    machine, the compiler and its flags, with the compile time beside it) and loaded."""
    cc = compiler()
    if cc is None:
        raise RuntimeError("the compiled CasADi peer needs a C compiler (set CC, or install cc/gcc/clang)")
    flags, target = compile_flags()
    version = ca.__version__  # type: ignore[attr-defined]  # (missing from CasADi's stubs)
    key = "\n".join([version, platform.machine(), target, cc, flags, function.serialize()])
    name = function.name()
    folder = private_cache_dir() / PEER_FOLDER
    stem = f"{name}_{hashlib.sha256(key.encode()).hexdigest()[:24]}"
    library, record = folder / f"{stem}.so", folder / f"{stem}.json"
    command = f"{Path(cc).name} {flags} -fPIC -shared"
    cached = library.exists() and record.exists()
    if cached:
        compile_s = float(json.loads(record.read_text())["compile_s"])
    else:
        folder.mkdir(parents=True, exist_ok=True)
        start = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="build-", dir=folder) as tmp:
            generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
            generator.add(function)
            generator.generate(f"{tmp}/")
            built = Path(tmp) / f"{name}.so"
            out = subprocess.run(
                [cc, *flags.split(), "-fPIC", "-shared", str(Path(tmp) / f"{name}.c"), "-o", str(built), "-lm"],
                capture_output=True,
                text=True,
            )
            if out.returncode != 0:
                raise RuntimeError(f"compiling the peer {name} failed: {out.stderr.strip()[:300]}")
            os.replace(built, library)  # (atomic: a concurrent run sees the whole library or none)
        compile_s = time.perf_counter() - start
        record.write_text(json.dumps({"compile_s": compile_s, "command": command}) + "\n")
    return PeerLibrary(ca.external(name, str(library)), compile_s, cached, command)


class Buffered:
    """A dense CasADi Function called through its evaluation buffer: the input and output arrays
    are handed to ``Function.buffer()`` once (as memoryviews); a call copies the inputs (flat,
    column-major) in, evaluates and returns copies of the outputs (flat)."""

    def __init__(self, function: ca.Function):
        self.function = function
        self._buffer: Any  # (CasADi's stubs miss the one-argument set_arg/set_res of memoryviews)
        self._buffer, self._evaluate = function.buffer()
        self._args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._res = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        for i, arg in enumerate(self._args):
            self._buffer.set_arg(i, arg.data)  # (a memoryview of the array)
        for i, res in enumerate(self._res):
            self._buffer.set_res(i, res.data)

    def __call__(self, *inputs: np.ndarray) -> list[np.ndarray]:
        for arg, value in zip(self._args, inputs, strict=True):
            arg[:] = value
        self._evaluate()
        return [res.copy() for res in self._res]


def rootfinder_function(
    name: str, equations: ca.Function, free: Sequence[int], n_p: int, metrics: ca.Function | None = None
) -> ca.Function:
    """``(z0, q) -> (w, ||g(w)||_2[, metrics(w, p)])``: ``casadi.rootfinder`` fast_newton (PEER_OPTIONS,
    the last iterate when it does not converge) on ``equations(z, q) -> g`` of
    :func:`problems.steady_equations_function` (q = [p (n_p), w_base, targets]), w the root placed
    into w_base."""
    root = ca.rootfinder(f"{name}_root", "fast_newton", equations, {**PEER_OPTIONS, "error_on_fail": False})
    z0, q = ca.MX.sym("z0", equations.size1_in(0)), ca.MX.sym("q", equations.size1_in(1))
    z = root(z0, q)
    base = q[n_p : q.numel() - 2]
    n_w = base.numel()
    keep = np.ones(n_w)
    keep[list(free)] = 0.0
    place = ca.DM(ca.Sparsity.triplet(n_w, len(free), list(free), list(range(len(free)))), 1.0)
    w = cast(ca.MX, keep * base + place @ z)
    outputs: list[ca.MX] = [w, ca.norm_2(equations(z, q))]
    if metrics is not None:
        outputs.append(metrics(w, q[:n_p]))
    return ca.Function(name, [z0, q], outputs, ["z0", "q"], ["w", "g_norm", "metrics"][: len(outputs)])


def _unknowns(problem: SteadyProblem) -> str:
    names = (*STEADY_NAMES, *problem.preset.model.input_names)
    return ", ".join(names[i] for i in problem.free)


def _equations_text(problem: SteadyProblem) -> str:
    rows = ["surge", "sway", "heave", "roll", "pitch", "yaw"]
    text = ", ".join(rows[i] for i in problem.rows) + " rows"
    if problem.flight_path_angle is not None:
        text += ", sin(gamma)"
    if problem.turn_radius is not None:
        text += ", turn radius"
    return text


def _peer_rows(
    name: str,
    settings: Settings,
    problem: SteadyProblem,
    w0: np.ndarray,
    start: str,
    project: Candidate,
    kernel: str,
) -> list[dict[str, Any]]:
    """The row of ``project`` against the compiled rootfinder on ``problem`` from w0 (described by
    ``start``; its root checked against the project's); ``kernel``: the name of the peer's Function."""
    model = problem.preset.model
    equations = steady_equations_function(
        model, problem.free, problem.rows, problem.flight_path_angle is not None, problem.turn_radius is not None
    )
    library = compile_peer(rootfinder_function(kernel, equations, problem.free, len(model.param_names)))
    peer = Buffered(library.function)
    z0, q = problem.peer_inputs(w0)
    w, g_norm = peer(z0, q)
    reference = w_of(project.run())
    converged = bool(np.isfinite(w).all() and g_norm[0] <= RESIDUAL_TOL)
    difference = float(np.max(np.abs(w - reference)))
    rows = compare(
        name,
        settings,
        project,
        [Candidate(PEER, lambda: peer(z0, q)[0], lambda w, _: problem.accuracy(w))],
        TRIM_ACCURACY,
    )
    verdict = (
        f"converged (||g||_2 = {g_norm[0]:.2g})"
        if converged
        else f"did NOT converge from this start in {PEER_OPTIONS['max_iter']} iterations (||g||_2 = {g_norm[0]:.3g})"
    )
    root = (
        f"the project's root (max |w - w_project| = {difference:.2g})"
        if difference <= 1e-8
        else f"a DIFFERENT root from the project's (max |w - w_project| = {difference:.3g})"
    )
    rows[-1]["note"] = (
        f"peer: casadi.rootfinder fast_newton (abstol {RESIDUAL_STOP:g} on ||g||_inf, abstolStep {STEP_STOP:g}, "
        f"max_iter {PEER_OPTIONS['max_iter']}) for {_unknowns(problem)} from the {_equations_text(problem)}; "
        f"start: {start}; {library.describe()}; {verdict}, {root}"
    )
    rows[-1]["baseline_compile_s"] = library.compile_s
    print(f"    note: {rows[-1]['note']}")
    return rows


def _no_compiler(name: str) -> bool:
    """True (and says so) when there is no C compiler for the peers."""
    if compiler() is None:
        print(f"  {name}: skipped (no C compiler for the compiled CasADi peer: set CC, or install cc/gcc/clang)")
        return True
    return False


SMALL_ANGLE_START = "the project's small-angle start (reference speed, alpha 2 deg, theta = gamma + alpha, "


@case
def peer_glide_inverse(settings: Settings) -> list[dict]:
    """Inverse glide (-25 deg, reference speed) of the default (compiled) path vs the compiled
    rootfinder, cold from the project's small-angle start and warm from the -26 deg glide."""
    if _no_compiler("peer_glide_inverse"):
        return []
    rows = []
    for name in PRESETS:
        p = preset(name)
        model = p.compiled_model
        problem = SteadyProblem(
            p,
            p.naive_w(FLIGHT_PATH_ANGLE),
            p.indices(("alpha", "theta", *p.pitch_controls)),
            GLIDE_ROWS,
            flight_path_angle=FLIGHT_PATH_ANGLE,
        )
        for label, warm, w0, start in (
            ("cold", None, problem.held, SMALL_ANGLE_START + "nominal controls), the project's first start"),
            ("warm", p.neighbour_glide, w_of(p.neighbour_glide), "the -26 deg glide the project is warm-started with"),
        ):
            project = Candidate(
                "project",
                lambda: gc.solve_steady_glide(
                    model, flight_path_angle=FLIGHT_PATH_ANGLE, speed=p.speed, warm_start=warm
                ),
                lambda t, _: p.trim_accuracy(t, FLIGHT_PATH_ANGLE),
            )
            rows += _peer_rows(
                f"glide-inverse-{label} [{name}]", settings, problem, w0, start, project, "peer_glide_inverse"
            )
    return rows


@case
def peer_glide_forward_cold(settings: Settings) -> list[dict]:
    """Forward glide (pitch controls of the -25 deg glide) from scratch vs the compiled rootfinder
    on V, alpha, theta from the naive guess of the other cold baselines."""
    if _no_compiler("peer_glide_forward_cold"):
        return []
    rows = []
    for name in PRESETS:
        p = preset(name)
        model = p.compiled_model
        u = p.model.input_vector(**p.pitch_controls)
        problem = SteadyProblem(p, np.concatenate([np.zeros(6), u]), p.indices(("speed", "alpha", "theta")), GLIDE_ROWS)
        start = (
            "the naive guess of the other cold baselines (reference speed, alpha 2 deg, theta = -25 deg + alpha, "
            "the given controls); the project starts from its own scan of straight glides"
        )
        project = Candidate(
            "project", lambda: gc.solve_steady_glide(model, **p.pitch_controls), lambda t, _: p.trim_accuracy(t)
        )
        rows += _peer_rows(
            f"glide-forward-cold [{name}]",
            settings,
            problem,
            p.naive_w(FLIGHT_PATH_ANGLE, controls=p.pitch_controls),
            start,
            project,
            "peer_glide_forward",
        )
    return rows


@case
def peer_spiral_inverse(settings: Settings) -> list[dict]:
    """Inverse spiral (TURN_RADIUS to starboard at -25 deg, net buoyancy of the -25 deg glide held)
    vs the compiled rootfinder on its 8 equations from the project's small-angle start."""
    if _no_compiler("peer_spiral_inverse"):
        return []
    rows = []
    for name in PRESETS:
        p = preset(name)
        model = p.compiled_model
        held = {"net_buoyancy": p.pitch_controls["net_buoyancy"]}
        problem = SteadyProblem(
            p,
            p.naive_w(FLIGHT_PATH_ANGLE, TURN_RADIUS, held),
            tuple(range(6)) + p.indices(("movable_mass_x", "roll_mass_angle")),
            ALL_ROWS,
            flight_path_angle=FLIGHT_PATH_ANGLE,
            turn_radius=TURN_RADIUS,
        )
        project = Candidate(
            "project",
            lambda: gc.solve_steady_spiral(model, turn_radius=TURN_RADIUS, flight_path_angle=FLIGHT_PATH_ANGLE, **held),
            lambda t, _: p.trim_accuracy(t, FLIGHT_PATH_ANGLE, TURN_RADIUS),
        )
        start = (
            SMALL_ANGLE_START + "yaw rate V cos(gamma) / R, the held net buoyancy, nominal controls), "
            "the start of the project's direct solve"
        )
        rows += _peer_rows(
            f"spiral-inverse [{name}]", settings, problem, problem.held, start, project, "peer_spiral_inverse"
        )
    return rows


def _scaled_residual_function(model: gc.GliderModel) -> ca.Function:
    """``(w, p, sin_gamma) -> ||[F / residual_scales(V); sin(gamma) - sin_gamma]||_2`` under the
    parameters p: :meth:`problems.Preset.accuracy` of a glide at a given flight-path angle."""
    w, p, sin_gamma = ca.SX.sym("w", 6 + len(model.input_names)), ca.SX.sym("p", len(model.param_names)), ca.SX.sym("s")
    x, u = steady_state(*ca.vertsplit(w[:6])), w[6:]
    force = model.F(x, u, p) / scale_expression(model, w[0], p)
    gamma_error = -model.f(x, u, p)[2] / w[0] - sin_gamma
    return ca.Function("scaled_residual", [w, p, sin_gamma], [ca.norm_2(ca.vertcat(force, gamma_error))])


@case
def peer_sweep(settings: Settings) -> list[dict]:
    """Glide sweep of utp-tapered, wing root chord x flight-path angle (100 x 100; quick: 8 x 8) at
    SWEEP_SPEED with the smooth SWEEP_METRICS: the project's sweep (default, compiled kernels) vs
    the compiled rootfinder mapped over all points, each cold from the small-angle start."""
    if _no_compiler("peer_sweep"):
        return []
    n = 8 if settings.quick else 100
    p = preset(SWEEP_PRESET)
    model = p.compiled_model
    chords = np.linspace(*SWEEP_CHORDS, n)
    gammas = np.radians(np.linspace(*SWEEP_GAMMAS_DEG, n))
    grid = {"wing.root_chord": chords, "flight_path_angle": gammas}
    operating_point = {"kind": "glide", "speed": SWEEP_SPEED}
    project = Candidate(
        "project",
        lambda: gc.sweep(
            model, grid, operating_point=operating_point, metrics=(*SWEEP_METRICS, "residual_norm"), progress=False
        ),
        lambda ds, _: float(ds["residual_norm"].max()) if (ds["failure"].values == 0).all() else math.inf,
    )
    # the peer: points in the sweep's order (last name fastest), p per point, cold small-angle starts
    points = n * n
    chord, gamma = np.repeat(chords, n), np.tile(gammas, n)
    free = list(p.indices(("alpha", "theta", *p.pitch_controls)))
    n_p = len(p.model.param_names)
    i_chord = p.model.param_index("wing.root_chord")
    w_start = p.naive_w(FLIGHT_PATH_ANGLE)
    w_start[0] = SWEEP_SPEED
    equations = steady_equations_function(p.model, free, GLIDE_ROWS, True, False)
    metrics = smooth_metric_function(p.model, SWEEP_METRICS)
    library = compile_peer(rootfinder_function("peer_sweep", equations, free, n_p, metrics).map(points))
    mapped = Buffered(library.function)

    def inputs() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, w_start, q) per point (rows): the case's inputs, built in every timed call."""
        params = np.tile(p.model.p, (points, 1))
        params[:, i_chord] = chord
        base = np.tile(w_start, (points, 1))
        base[:, 4] = gamma + w_start[1]
        return params, base, np.hstack([params, base, np.sin(gamma)[:, None], np.zeros((points, 1))])

    def run_peer() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, base, q = inputs()
        w, g_norm, values = mapped(base[:, free].ravel(), q.ravel())  # (row-major N x k: column-major k x N)
        return w.reshape(points, -1), g_norm, values.reshape(points, -1)

    scaled_residual = _scaled_residual_function(p.model).map(points)
    params, _, _ = inputs()

    def peer_accuracy(result: tuple[np.ndarray, np.ndarray, np.ndarray], _: Any) -> float:
        values = np.array(scaled_residual(result[0].T, params.T, np.sin(gamma)[None, :])).ravel()
        return float(values.max()) if np.isfinite(values).all() else math.inf

    _, g_norm, values = run_peer()
    ds = project.run()
    unconverged = int(np.sum(~(g_norm <= RESIDUAL_TOL)))
    project_values = np.column_stack([ds[m].values.ravel() for m in SWEEP_METRICS])
    difference = float(np.nanmax(np.abs(values - project_values) / np.maximum(np.abs(project_values), 1e-12)))
    rows = compare(
        f"sweep-{points}-glides chord x gamma [{SWEEP_PRESET}]",
        settings,
        project,
        [Candidate(MAP_PEER, run_peer, peer_accuracy)],
        TRIM_ACCURACY,
    )
    verdict = (
        "every point converged"
        if unconverged == 0
        else f"{unconverged} of {points} points did NOT converge from the small-angle start"
    )
    rows[-1]["note"] = (
        f"peer: casadi.rootfinder fast_newton (abstol {RESIDUAL_STOP:g}, abstolStep {STEP_STOP:g}, max_iter "
        f"{PEER_OPTIONS['max_iter']}) for alpha, theta, net_buoyancy, movable_mass_x with the metrics "
        f"{', '.join(SWEEP_METRICS)} as outputs, Function.map({points}) (serial), every point cold from the "
        f"small-angle start; {library.describe()}; inputs (p, starts) built in every call; {verdict}; "
        f"metrics vs the project's: max relative difference {difference:.2g}; project: gc.sweep, chunks of 64 "
        f"warm-started points, {int(ds.attrs['n_failed'])} failed; root chord {SWEEP_CHORDS[0]}-{SWEEP_CHORDS[1]} m "
        f"x flight-path angle {SWEEP_GAMMAS_DEG[0]:g} to {SWEEP_GAMMAS_DEG[1]:g} deg at {SWEEP_SPEED} m/s"
    )
    rows[-1]["baseline_compile_s"] = library.compile_s
    print(f"    note: {rows[-1]['note']}")
    return rows
