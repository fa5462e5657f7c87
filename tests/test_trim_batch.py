"""Batched trims (vectorised Newton with per-point masks) and the compiled C path."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.dynamics import build_model
from glider_casadi.errors import GliderError
from glider_casadi.trim.batch import solve_glide_batch
from glider_casadi.trim.compiled import compile_function, compiler
from glider_casadi.trim.newton import NewtonKernel, newton_solve_function
from glider_casadi.trim.point import RESIDUAL_TOL
from glider_casadi.trim.request import glide_request

GAMMA = math.radians(-25.0)


def test_kernel_solves_closed_form_roots_with_masks():
    """x^2 = c, y = x^3 from x = y = 1: x = sqrt(c); a column with no real root (c < 0) fails alone."""
    x, c = ca.SX.sym("x", 2), ca.SX.sym("c")
    kernel = NewtonKernel(
        newton_solve_function("toy", ca.Function("r", [x, c], [ca.vertcat(x[0] ** 2 - c, x[1] - x[0] ** 3)]))
    )
    cs = np.array([[1.0, 2.0, 9.0, -1.0]])
    z, ok, extra = kernel.solve(np.ones((2, 4)), cs)
    assert ok.tolist() == [True, True, True, False] and extra == []
    np.testing.assert_allclose(z[0, :3], np.sqrt(cs[0, :3]), rtol=1e-14)
    np.testing.assert_allclose(z[1, :3], np.sqrt(cs[0, :3]) ** 3, rtol=1e-13)
    z1, ok1, _ = kernel.solve_one(np.ones(2), np.array([2.0]))  # a single column: the same root
    assert ok1 and np.allclose(z1, z[:, 1], rtol=1e-15)


def _broyden_toy():
    """x^2 = c0, y = x^3, both rows times exp(c1) (a fixed-only factor, hoisted): root
    (sqrt(c0), c0^1.5); from x = 10 Newton needs several steps, so Broyden updates run."""
    z, c = ca.SX.sym("z", 2), ca.SX.sym("c", 2)
    return ca.Function("toy", [z, c], [ca.vertcat(z[0] ** 2 - c[0], z[1] - z[0] ** 3) * ca.exp(c[1])])


def test_quasi_newton_kernel_reaches_the_root_and_refuses_nan():
    """The quasi-Newton solve reaches the closed-form root from far away to rounding, with the
    fixed-only factor hoisted (the same residual); a NaN start is not converged (NaN norm), and
    too few iterations return the true residual norm, not a fake root."""
    from glider_casadi.trim.newton import hoist_parametric, quasi_newton_solve_function

    residual = _broyden_toy()
    hoisted, parametric = hoist_parametric(residual)
    fixed = np.array([2.0, 0.5])
    c = np.array(parametric(fixed)).ravel()
    assert c.size >= 1 or not hasattr(ca, "extract_parametric")  # exp(c1) is hoisted (CasADi >= 3.7)
    for z in (np.array([10.0, 0.0]), np.array([0.3, -2.0])):  # hoisting changes nothing
        np.testing.assert_allclose(
            np.array(hoisted(z, np.concatenate([fixed, c]))), np.array(residual(z, fixed)), rtol=1e-15, atol=0
        )
    kernel = NewtonKernel(quasi_newton_solve_function("toy_qn", residual))
    z, converged, _ = kernel.solve_one(np.array([10.0, 0.0]), fixed, rounds=1)
    assert converged
    np.testing.assert_allclose(z, [math.sqrt(2.0), 2.0**1.5], rtol=1e-13)
    z, converged, _ = kernel.solve_one(np.array([math.nan, 1.0]), fixed, rounds=1)
    assert not converged and not np.isfinite(z).all()
    short = quasi_newton_solve_function("toy_qn_short", residual, max_iter=2)
    z, norm = (np.array(v).ravel() for v in short(np.array([10.0, 0.0]), fixed))
    assert norm[0] > 1.0 and norm[0] == pytest.approx(np.linalg.norm(np.array(residual(z, fixed))), rel=1e-12)


def test_trim_point_of_fields_equals_the_constructor(model_of):
    """TrimPoint.of_fields (the solvers' fast path) gives what the dataclass constructor gives:
    equal, the same repr, pickles and replaces alike, stays frozen; a missing or unknown field
    raises."""
    import dataclasses
    import pickle

    trim = gc.solve_steady_glide(model_of("slocum-like"), flight_path_angle=GAMMA, speed=0.3)
    values = {f.name: getattr(trim, f.name) for f in dataclasses.fields(trim)}
    built = gc.TrimPoint(**values)
    assert repr(built) == repr(trim) and dataclasses.asdict(built).keys() == dataclasses.asdict(trim).keys()
    assert pickle.loads(pickle.dumps(trim)).speed == trim.speed
    assert dataclasses.replace(trim, speed=1.0).speed == 1.0 and trim.speed == built.speed
    with pytest.raises(dataclasses.FrozenInstanceError):
        trim.speed = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError, match="exactly the fields"):
        gc.TrimPoint.of_fields(**{k: v for k, v in values.items() if k != "extra"})
    with pytest.raises(TypeError, match="exactly the fields"):
        gc.TrimPoint.of_fields(**values, bogus=1)


def _points(model, rng, n=12):
    ps, args = [], []
    for k in range(n):
        p = model.p.copy()
        p[model.param_index("wing.root_chord")] *= 1 + rng.uniform(-0.3, 0.3)
        p[model.param_index("wing.taper")] = rng.uniform(0.3, 1.0)
        ps.append(p)
        gamma = math.radians(-3.0) if k == 5 else GAMMA + rng.uniform(-0.2, 0.2)  # k = 5: too shallow
        args.append({"flight_path_angle": gamma, "speed": 0.3 + rng.uniform(-0.05, 0.05)})
    args.append({"net_buoyancy": 0.1, "movable_mass_x": 0.02})  # a forward glide in the same batch
    ps.append(model.p.copy())
    return np.array(ps), args


def test_batch_equals_single_solves_including_failures(model_of, rng):
    model = model_of("utp-tapered")
    ps, args = _points(model, rng)
    requests = [glide_request(model, p, **a) for p, a in zip(ps, args, strict=True)]
    results = solve_glide_batch(model, requests, ps, args)
    solvers = {r.solver for r in results if isinstance(r, gc.TrimPoint)}
    assert "newton-batch" in solvers  # the vectorised path did the work
    for result, p, a in zip(results, ps, args, strict=True):
        try:
            single = gc.solve_steady_glide(model, p=p, **a)
        except GliderError as exc:
            assert isinstance(result, type(exc)) and str(result) == str(exc)
            continue
        assert isinstance(result, gc.TrimPoint), result
        np.testing.assert_allclose(result.u, single.u, rtol=1e-9, atol=1e-13)
        np.testing.assert_allclose(result.x, single.x, rtol=1e-9, atol=1e-13)
        np.testing.assert_array_equal(result.p, p)
        assert result.residual_norm <= gc.trim.RESIDUAL_TOL
    assert isinstance(results[5], gc.errors.TrimInfeasibleError)


@pytest.mark.slow
@pytest.mark.skipif(compiler() is None, reason="no C compiler on this machine: the compiled path is not available")
@pytest.mark.parametrize("kind", ["inverse", "forward"])  # (their kernels compile in parallel tests)
def test_compiled_kernel_equals_interpreted(models, presets, tmp_path, monkeypatch, rng, kind):
    monkeypatch.setenv("GLIDER_CASADI_CACHE", str(tmp_path))
    interpreted = models["utp-tapered"]  # the session's (interpreted: GLIDER_CASADI_COMPILE=0 in the tests)
    assert interpreted.compiled is False, interpreted.compiled
    compiled = build_model(presets["utp-tapered"], compiled=True, reuse=False)
    ps, args = _points(interpreted, rng, n=6)
    keep = [k for k, a in enumerate(args) if ("flight_path_angle" in a) == (kind == "inverse")]
    ps, args = ps[keep], [args[k] for k in keep]
    requests = [glide_request(interpreted, p, **a) for p, a in zip(ps, args, strict=True)]
    a = solve_glide_batch(interpreted, requests, ps, args)
    b = solve_glide_batch(compiled, requests, ps, args)
    assert "compiled_fallback" not in compiled.shared
    assert any(p.suffix == ".so" for p in tmp_path.iterdir())  # cached on disk
    for x, y in zip(a, b, strict=True):
        if isinstance(x, gc.TrimPoint):
            np.testing.assert_allclose(y.u, x.u, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(y.x, x.x, rtol=1e-12, atol=1e-15)
        else:
            assert type(x) is type(y)
    step = compiled.shared["trim"].square_residual("glide", 4)
    kernel = newton_solve_function("check", step)
    ext = compile_function(kernel)  # cached: no second compilation
    z, fixed = np.full(4, 0.1), np.random.default_rng(3).uniform(0.1, 1.0, step.size1_in(1))
    np.testing.assert_allclose(np.array(ext(z, fixed)[0]), np.array(kernel(z, fixed)[0]), rtol=1e-12, atol=1e-14)


@pytest.mark.skipif(compiler() is None, reason="no C compiler on this machine: the compiled path is not available")
def test_auto_mode_compiles_in_the_background_then_switches(presets, tmp_path, monkeypatch):
    """compiled="auto": a kernel is compiled in the background once its interpreted calls would
    have repaid the compiler (the cost model, here with a compile cost made small), the trims
    use the interpreted kernel meanwhile; after wait_compiled they use the compiled library
    (cached on disk), same trims to 1e-12; a new model takes the cached library at its first
    call; GLIDER_CASADI_COMPILE=0 turns auto off."""
    from glider_casadi.trim import compile_cost, wait_compiled

    monkeypatch.setenv("GLIDER_CASADI_CACHE", str(tmp_path))
    monkeypatch.setenv("GLIDER_CASADI_COMPILE", "auto")
    model = build_model(presets["slocum-like"], reuse=False)
    assert model.compiled == "auto"
    first = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3)
    kernel = model.shared["trim"].kernel("glide", 4)
    budget = kernel.single.budget
    assert budget.compile_cost == pytest.approx(
        compile_cost.COMPILE_SECONDS_PER_BYTE * len(kernel.function.serialize()), rel=1e-12
    )
    assert not kernel.function.is_a("External") and kernel.single.pending is None  # one trim: not worth it
    assert budget.calls >= 1 and 0 < budget.spent < budget.compile_cost
    # the break-even count by hand: C / (t_i (1 - 1/speedup)) with t_i the mean call so far
    t_i = budget.spent / budget.calls
    assert budget.break_even_calls == pytest.approx(
        budget.compile_cost / (t_i * (1 - 1 / compile_cost.COMPILED_SPEEDUP)), rel=1e-12
    )
    budget.compile_cost = budget.savings + 1.5 * t_i  # two more calls repay it (at the mean time)
    for _ in range(50):
        gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3, warm_start=first)
        if kernel.single.pending is not None or kernel.function.is_a("External"):
            break
    assert kernel.single.pending is not None or kernel.function.is_a("External")  # repaid: compiling
    wait_compiled(model, timeout=120)
    assert kernel.function.is_a("External") and "compiled_fallback" not in model.shared
    assert any(p.suffix == ".so" for p in tmp_path.iterdir())
    again = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3)
    np.testing.assert_allclose(again.u, first.u, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(again.x, first.x, rtol=1e-12, atol=1e-15)
    reused = build_model(presets["slocum-like"], reuse=False)  # the cached library at once
    gc.solve_steady_glide(reused, flight_path_angle=GAMMA, speed=0.3)
    assert reused.shared["trim"].kernel("glide", 4).function.is_a("External")
    monkeypatch.setenv("GLIDER_CASADI_COMPILE", "0")
    assert build_model(presets["slocum-like"]).compiled is False


def test_the_compile_budget_pays_after_the_break_even_calls():
    """The rule by hand: compile cost 1 s, speedup 2, calls of 2^-10 s save 2^-11 s each (exact in
    binary): compiling pays from the 2048th call on, not before."""
    from glider_casadi.trim.compile_cost import CompileBudget

    budget = CompileBudget(compile_cost=1.0, speedup=2.0)
    assert budget.break_even_calls is None and not budget.pays
    paid = [budget.record(2.0**-10) for _ in range(2100)]
    assert paid.index(True) == 2047 and all(paid[2047:])
    assert budget.break_even_calls == pytest.approx(2048.0, rel=1e-12)
    batch = CompileBudget(compile_cost=1.0, speedup=5.0)
    assert not batch.record(0.5, calls=500) and batch.record(0.75, calls=750)  # a batch counts its time


def test_failed_background_compilation_falls_back_to_the_interpreted_kernel(presets, tmp_path, monkeypatch):
    """A compiler that fails leaves the interpreted kernel in use and says why."""
    monkeypatch.setenv("GLIDER_CASADI_CACHE", str(tmp_path))
    monkeypatch.setenv("GLIDER_CASADI_COMPILE", "auto")
    monkeypatch.setenv("CC", "false")  # a "compiler" that always fails
    model = build_model(presets["slocum-like"], reuse=False)
    first = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3)
    gc.trim.wait_compiled(model, timeout=60)
    again = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3)
    assert "compiling" in model.shared["compiled_fallback"] and "failed" in model.shared["compiled_fallback"]
    assert not model.shared["trim"].kernel("glide", 4).function.is_a("External")
    np.testing.assert_array_equal(again.u, first.u)
    assert not any(p.suffix == ".so" for p in tmp_path.iterdir())


def test_numpy_scalar_targets_and_a_reused_parameter_array(model_of):
    """0-d arrays as targets solve as floats; a p array changed in place after a trim is read anew."""
    model = model_of("slocum-like")
    trim = gc.solve_steady_glide(model, flight_path_angle=np.array(GAMMA), speed=np.float64(0.3))
    assert trim.flight_path_angle == pytest.approx(GAMMA, abs=1e-12)
    p = model.p.copy()
    i = model.param_index("hull.length")
    p[i] = 1.8
    first = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3, p=p)
    p[i] = 1.95
    second = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3, p=p)
    assert "hull.length=1.8" in first.vehicle_name and "hull.length=1.95" in second.vehicle_name
    assert second.p[i] == 1.95


def test_box_flag_of_the_check_is_the_solvers_box(model_of):
    """The check's inside flag is 1 exactly when speed, angles and actuators lie in the box
    (speed bounds, |alpha| <= max_angle_of_attack, |beta| <= BETA_MAX, |phi|, |theta| <= ANGLE_MAX,
    actuator limits of p to 1e-12), and 0 for NaN; written out here from the limits by hand."""
    from glider_casadi.trim import point
    from glider_casadi.trim.check import CHECK_INSIDE
    from glider_casadi.trim.functions import trim_functions

    model = model_of("utp-tapered")
    check = trim_functions(model).fast_check
    limits = list(model.input_limits().values())
    a_max = model.value("max_angle_of_attack")
    centre = np.concatenate([[0.3, 0.01, 0.0, 0.0, -0.3, 0.0], [0.5 * (lo + hi) for lo, hi in limits]])
    bounds = {
        0: point.SPEED_BOUNDS,
        1: (-a_max, a_max),
        2: (-point.BETA_MAX, point.BETA_MAX),
        3: (-point.ANGLE_MAX, point.ANGLE_MAX),
        4: (-point.ANGLE_MAX, point.ANGLE_MAX),
        **{6 + k: limit for k, limit in enumerate(limits)},
    }  # (the yaw rate, 5, is not bounded)
    assert check(centre, model.p)[0][CHECK_INSIDE] == 1.0
    for i, (lo, hi) in bounds.items():
        for value, inside in ((lo, True), (hi, True), (lo - 1e-6, False), (hi + 1e-6, False), (math.nan, False)):
            w = centre.copy()
            w[i] = value
            assert check(w, model.p)[0][CHECK_INSIDE] == (1.0 if inside else 0.0), (i, value)


def test_native_code_is_keyed_by_the_cpu(monkeypatch):
    """-march=native only on x86-64 Linux with a compiler that accepts it, with the CPU (its
    cpuinfo model and flags, and what the compiler expands -march=native to) in the library hash,
    so a cache shared by several machines never loads another CPU's code; elsewhere, or when the
    compiler refuses, generic -O1 code."""
    from types import SimpleNamespace

    from glider_casadi.trim import compiled

    function = ca.Function("f", [ca.SX.sym("x")], [ca.SX.sym("x") * 0 + 1])
    cpu = {"info": "model name : CPU A\nflags : fpu sse2\n", "probe": (0, 'cc1 "-march=znver3" -mavx2 -mno-sgx')}
    monkeypatch.setattr(compiled, "compiler", lambda: "/usr/bin/cc")
    monkeypatch.setattr(compiled.platform, "system", lambda: "Linux")
    monkeypatch.setattr(compiled.Path, "read_text", lambda self: cpu["info"])
    monkeypatch.setattr(
        compiled.subprocess, "run", lambda *a, **k: SimpleNamespace(returncode=cpu["probe"][0], stderr=cpu["probe"][1])
    )

    def flags(machine: str):
        monkeypatch.setattr(compiled.platform, "machine", lambda: machine)
        compiled.compile_flags.cache_clear()
        return compiled.compile_flags(), compiled._library_name(function)

    try:
        generic, arm = flags("aarch64")
        assert generic == ("-O1 -fno-semantic-interposition", "aarch64")  # (the probe accepts every flag)
        (native, target), a = flags("x86_64")
        assert native == "-O2 -march=native -fno-semantic-interposition"
        assert "CPU A" in target and "-march=znver3 -mavx2 -mno-sgx" in target
        cpu["info"] = "model name : CPU B\nflags : fpu sse2 avx2\n"
        _, b = flags("x86_64")
        cpu["probe"] = (0, 'cc1 "-march=znver4" -mavx2 -mno-sgx')
        _, c = flags("x86_64")
        assert len({arm, a, b, c}) == 4
        cpu["probe"] = (1, "error: unknown -march=native")  # a compiler that refuses: generic code
        assert flags("x86_64")[0] == ("-O1", "x86_64")  # (and refuses -fno-semantic-interposition too)
        # refusing -march=native only: generic code, still without PLT calls
        monkeypatch.setattr(
            compiled.subprocess,
            "run",
            lambda args, **k: SimpleNamespace(returncode=1 if "-march=native" in args else 0, stderr=""),
        )
        assert flags("x86_64")[0] == ("-O1 -fno-semantic-interposition", "x86_64")
    finally:
        compiled.compile_flags.cache_clear()


@pytest.mark.parametrize("target", [{"turn_radius": 25.0}, {"yaw_rate": -0.008}])
def test_inverse_spiral_kernel_equals_its_two_separate_solves(model_of, target, monkeypatch):
    """The one-call inverse spiral (root and half-input step problem) gives what the two square
    Newton solves give separately from the same small-angle start (the reference speed,
    alpha = 2 deg towards the glide, theta = gamma + alpha, the held net buoyancy, the yaw rate
    V cos(gamma) / R or the one given), and the trim is that root, from the direct path."""
    import glider_casadi.trim.spiral as spiral_mod
    from glider_casadi.trim.check import CHECK_H_SPEED
    from glider_casadi.trim.functions import trim_functions
    from glider_casadi.trim.request import inverse_spiral_request
    from glider_casadi.trim.solve import square_newton

    model = model_of("slocum-like")
    net_buoyancy = gc.solve_steady_glide(model, flight_path_angle=GAMMA, speed=0.3).control("net_buoyancy")
    accepted = []
    real = spiral_mod.direct_inverse_spiral
    monkeypatch.setattr(spiral_mod, "direct_inverse_spiral", lambda *a: accepted.append(real(*a)) or accepted[-1])
    spiral = gc.solve_steady_spiral(model, flight_path_angle=GAMMA, net_buoyancy=net_buoyancy, **target)
    assert len(accepted) == 1 and accepted[0] is not None  # the first direct solve gave the trim
    direction = -1 if target.get("yaw_rate", 1.0) < 0 else 1
    speed, alpha = model.value("reference_speed"), math.radians(2.0)
    rate = target.get("yaw_rate", direction * speed * math.cos(GAMMA) / target.get("turn_radius", 1.0))
    start = np.concatenate(
        [[speed, alpha, 0.0, 0.0, GAMMA + alpha, rate], model.input_vector(net_buoyancy=net_buoyancy)]
    )
    turn, pitch = 6 + model.input_index("roll_mass_angle"), 6 + model.input_index("movable_mass_x")
    held = [i for i in range(6, len(start)) if i not in (turn, pitch)]
    radius = target.get("turn_radius")
    free = [i for i in range(len(start)) if i not in held and (radius is not None or i != 5)]
    w, ok, checked = square_newton(
        model,
        "spiral",
        start,
        free,
        list(range(7)) + ([7] if radius else []),
        model.p,
        math.sin(GAMMA),
        radius or 0.0,
        float(direction),
    )
    assert ok
    # (the same root to the solves' tolerance: the kernel's quasi-Newton steps stop at ||r||_inf <= 1e-13,
    # Newton's last step lands at rounding level)
    np.testing.assert_allclose(spiral.u, w[6:], rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose([spiral.speed, spiral.phi, spiral.yaw_rate], w[[0, 3, 5]], rtol=1e-10)
    half = 0.5 * (start + w)
    half[turn] = 0.5 * w[turn]
    half[held] = start[held]
    step_free = [i for i in range(len(start)) if i not in held and i != turn]
    step, ok, step_checked = square_newton(model, "spiral", half, step_free, list(range(7)), model.p, math.sin(GAMMA))
    assert ok and np.sign(step[5]) == direction
    assert abs(step[5]) / step_checked[CHECK_H_SPEED] < abs(w[5]) / checked[CHECK_H_SPEED]
    inputs = inverse_spiral_request(
        model, model.p, {"net_buoyancy": net_buoyancy}, GAMMA, radius, target.get("yaw_rate"), None, direction
    ).direct
    np.testing.assert_array_equal(inputs.w0, start)
    kernel_w, converged, (_, kernel_step, step_norm, _) = (
        trim_functions(model)
        .inverse_spiral_kernel(*inputs.plan, inputs.k_turn)
        .solve_one(inputs.w0, inputs.fixed, rounds=1)
    )
    assert converged and step_norm[0] <= RESIDUAL_TOL
    np.testing.assert_allclose(kernel_w, w, rtol=1e-10, atol=1e-13)
    # (the half-input test's spiral stops at the trims' bound: the same root, to that accuracy)
    np.testing.assert_allclose(kernel_step, step, rtol=1e-6, atol=1e-9)


def test_a_nan_start_never_counts_as_converged(model_of):
    """CasADi's norm_inf drops NaN; the kernels' 2-norm does not: a NaN start is not converged."""
    from glider_casadi.trim.functions import trim_functions
    from glider_casadi.trim.solve import newton_fixed

    model = model_of("slocum-like")
    spiral = gc.solve_steady_spiral(model, net_buoyancy=-0.2, roll_mass_angle=0.3)
    w = np.concatenate([[spiral.speed, spiral.alpha, spiral.beta, spiral.phi, spiral.theta, math.nan], spiral.u])
    w0, fixed = newton_fixed(model, "spiral", w, range(6), range(6), model.p)
    z, converged, _ = trim_functions(model).kernel("spiral", 6).solve_one(w0, fixed)
    assert not converged and not np.isfinite(z).all()


def test_the_nearest_solved_point_by_bisection_is_the_nearest_by_scan():
    """The batch's start choice (bisection in the sorted solved points) equals the scan of them
    all, ties to the earlier point, on random sets."""
    import random

    from glider_casadi.trim import batch

    rng = random.Random(7)
    for _ in range(3000):
        solved = dict.fromkeys(rng.sample(range(200), rng.randint(1, 120)))
        i = rng.choice([j for j in range(200) if j not in solved])
        assert batch._nearest_in(i, sorted(solved)) == min(solved, key=lambda j: (abs(j - i), j > i))
    assert batch._nearest_in(5, []) is None
    assert batch._nearest_in(5, [3, 7]) == 3 and batch._nearest_in(5, [4, 6]) == 4  # ties: the earlier
