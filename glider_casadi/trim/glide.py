"""Wings-level steady glides: the public entry point. Each request goes request -> start ->
solve -> verify (:mod:`request`, :mod:`start`, :mod:`solve`, :mod:`verify`): inverse (angle and
speed given), forward (controls given) and general target sets."""

from __future__ import annotations

import math
import time

import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.ocean import OceanProfile, trim_water
from glider_casadi.steady_vehicle import require_moment_model
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.functions import trim_functions
from glider_casadi.trim.point import SPEED_BOUNDS, STEADY_NAMES, TrimPoint, steady_variables
from glider_casadi.trim.request import (
    GeneralGlideRequest,
    as_model,
    check_arguments,
    check_controls,
    checked_parameters,
    describe_controls,
    general_glide_request,
    glide_request,
)
from glider_casadi.trim.solve import forward_newton, ipopt_trim, ipopt_trim_or_fail, square_newton
from glider_casadi.trim.start import (
    forward_glide_guess,
    forward_glide_scan_guess,
    general_glide_starts,
    inverse_glide_guess,
    naive_inverse_start,
)
from glider_casadi.trim.verify import on_small_alpha_branch, verified_trim
from glider_casadi.vehicle import Vehicle

# kernel calls of the cheap first try from a naive start (3 iterations each): an inverse glide
# it converges from needs one or two; one outside the envelope would run all MAX_ROUNDS
NAIVE_ROUNDS = 4


def _general_glide(model: GliderModel, p: np.ndarray, t0: float, req: GeneralGlideRequest) -> TrimPoint:
    """A glide from any consistent set of targets (:func:`general_glide_request`): Newton from the
    small-angle starts, IPOPT from the first if none converges inside the limits."""
    free_vars, rows, targets, unbalanced = req.free_vars, req.rows, req.targets, req.unbalanced
    u_held, sin_gamma, flight_path_angle = req.u_held, req.sin_gamma, req.flight_path_angle
    beyond, first = None, None
    for start in general_glide_starts(req):
        first = start if first is None else first
        w, ok, checked = square_newton(model, "glide", start, free_vars, rows, p, sin_gamma=sin_gamma)
        if ok and on_small_alpha_branch(model, w, p, checked):
            return verified_trim(
                model,
                "glide",
                w,
                p,
                "Newton_Converged",
                0,
                t0,
                "newton",
                targets=targets,
                extra={"branch": "small-alpha"},
                unbalanced_rows=unbalanced,
                checked=checked,
            )
        if ok and beyond is None:
            beyond = (w, checked)
    if beyond is not None and first is not None:  # IPOPT may still find the small-alpha root
        small = _small_alpha_by_ipopt(model, p, req, first)
        if small is not None:
            return verified_trim(
                model,
                "glide",
                small[0],
                p,
                small[1],
                small[2],
                t0,
                "ipopt",
                targets=targets,
                extra={"branch": "small-alpha"},
                unbalanced_rows=unbalanced,
            )
    if beyond is not None:
        return verified_trim(
            model,
            "glide",
            beyond[0],
            p,
            "Newton_Converged",
            0,
            t0,
            "newton",
            targets=targets,
            extra={"branch": "beyond the best L/D (no small-alpha root found)"},
            unbalanced_rows=unbalanced,
            checked=beyond[1],
        )
    assert first is not None  # (general_glide_starts gives four starts)
    fixed = {i: first[i] for i in range(6 + len(model.input_names)) if i not in free_vars}
    w, status, iters = ipopt_trim(
        model,
        "glide",
        first,
        fixed,
        p,
        flight_path_angle,
        None,
        1.0,
        u_held,
        np.zeros(len(u_held)),
        moment_balance=not unbalanced,
    )
    if status == "Infeasible_Problem_Detected":
        raise TrimInfeasibleError(
            f"no steady glide with {targets} and {describe_controls(model, req.given) or 'nominal controls'} "
            f"exists within the actuator and angle-of-attack limits (IPOPT: {status})"
        )
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        raise TrimFailedError(
            f"no glide found for {targets}: IPOPT status {status}",
            status=status,
            last_iterate=dict(zip(STEADY_NAMES + model.input_names, map(float, w), strict=True)),
        )
    checked = trim_functions(model).fast_check(w, p)[0]
    return verified_trim(
        model,
        "glide",
        w,
        p,
        status,
        iters,
        t0,
        "ipopt",
        targets=targets,
        checked=checked,
        extra={"branch": "small-alpha" if on_small_alpha_branch(model, w, p, checked) else "beyond the best L/D"},
        unbalanced_rows=unbalanced,
    )


def _small_alpha_by_ipopt(model: GliderModel, p: np.ndarray, req: GeneralGlideRequest, first: np.ndarray):
    """(w, status, iterations) of IPOPT's glide from the first start when it lies on the
    small-alpha branch, else None (a general glide whose Newton starts found only a root beyond
    the best L/D: near the minimum glide angle the two roots lie close together)."""
    fixed = {i: first[i] for i in range(6 + len(model.input_names)) if i not in req.free_vars}
    w, status, iters = ipopt_trim(
        model,
        "glide",
        first,
        fixed,
        p,
        req.flight_path_angle,
        None,
        1.0,
        req.u_held,
        np.zeros(len(req.u_held)),
        moment_balance=not req.unbalanced,
    )
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        return None
    checked = trim_functions(model).fast_check(w, p)[0]
    return (w, status, iters) if on_small_alpha_branch(model, w, p, checked) else None


@synchronized
def solve_steady_glide(
    vehicle_or_model: Vehicle | GliderModel,
    *,
    flight_path_angle: float | None = None,
    speed: float | None = None,
    pitch: float | None = None,
    net_buoyancy: float | None = None,
    movable_mass_x: float | None = None,
    elevator: float | None = None,
    free: tuple[str, ...] | None = None,
    p: np.ndarray | None = None,
    warm_start: TrimPoint | None = None,
    moment_balance: bool = True,
    buoyancy_drive: float | None = None,
    pressure: float | None = None,
    temperature: float | None = None,
    density: float | None = None,
    ocean: OceanProfile | None = None,
    depth: float | None = None,
) -> TrimPoint:
    """Wings-level steady glide of the full 6-DOF model (theory §6).

    Any consistent set of targets from {``flight_path_angle``, ``speed``, ``pitch`` [rad]} and
    the controls {``net_buoyancy``, ``movable_mass_x``, ``elevator``} is accepted (e.g. ``pitch``
    and ``net_buoyancy`` with the sliding mass free, or with ``moment_balance=False`` the
    steady-flight model of glider operators: surge and heave balance only); the free controls
    are chosen automatically (net buoyancy, sliding mass, elevator) or by ``free``; over- and
    under-specified requests say what to add or drop. Glides off the classic forms carry
    ``extra["branch"]`` (small-alpha, or beyond the best L/D).

    Inverse: give ``flight_path_angle`` [rad, negative descending] and ``speed`` [m/s]; the
    controls in ``free`` are solved for (default: net buoyancy and movable-mass position, or
    net buoyancy and elevator for a vehicle without a sliding mass); the other controls are held
    at the given or nominal values. With more free controls than needed, the solution closest to
    the nominal controls (scaled by their ranges) is returned.
    Forward: give ``net_buoyancy`` [kg] (and optionally ``movable_mass_x`` [m], ``elevator`` [rad])
    and no targets; returns the glide they produce.
    ``p``: parameter vector of another vehicle with the model's structure (sweeps);
    ``warm_start``: a nearby glide used as the initial guess instead of the polar.
    ``net_buoyancy`` [kg] is the ballast setting, stated at the vehicle's ``reference_density``
    (its local net buoyancy changes with the water: :func:`glider_casadi.ocean.local_net_buoyancy`).
    The water: that of ``p``, or at ``depth`` [m] of the ``ocean`` profile
    (:class:`glider_casadi.ocean.OceanProfile`), and/or the given ``density`` [kg/m^3], gauge
    ``pressure`` [Pa] and ``temperature`` [deg C] (these win); the trim's ``p`` holds it.
    ``buoyancy_drive`` [cm^3] instead of ``net_buoyancy``: the engine's volume, turned into the
    local net buoyancy by the vehicle's ``[buoyancy]`` model in that water (so the glide changes
    with the water density), and into the ballast setting that gives it.

    vehicle_or_model: a Vehicle or a built GliderModel (a Vehicle builds its model).

    Raises
    ------
    TrimInfeasibleError
        Outside the envelope (angle shallower than the minimum glide angle, speed beyond the
        ballast range, pitch trim beyond the movable-mass rail), with the admissible range.
    TrimFailedError
        Solver failure (status and last iterate attached) or residual above tolerance.
    """
    t0 = time.perf_counter()
    check_arguments(
        {
            "flight_path_angle": flight_path_angle,
            "speed": speed,
            "pitch": pitch,
            "net_buoyancy": net_buoyancy,
            "movable_mass_x": movable_mass_x,
            "elevator": elevator,
            "buoyancy_drive": buoyancy_drive,
            "pressure": pressure,
            "temperature": temperature,
        },
        free,
        warm_start,
    )
    if not isinstance(moment_balance, bool):
        raise ModelError(f"moment_balance must be True or False, got {moment_balance!r:.40}")
    checked: np.ndarray | None  # the check vector of a Newton root (None: evaluated by verified_trim)
    model = as_model(vehicle_or_model)
    if moment_balance:
        require_moment_model(model.vehicle, "a glide with moment_balance=True")
    p = checked_parameters(model, p)
    p, net_buoyancy = trim_water(
        model,
        p,
        net_buoyancy,
        buoyancy_drive,
        ocean=ocean,
        depth=depth,
        density=density,
        pressure=pressure,
        temperature=temperature,
    )
    classic = pitch is None and moment_balance and ((flight_path_angle is None) == (speed is None))
    if not classic:
        given = check_controls(
            model, {"net_buoyancy": net_buoyancy, "movable_mass_x": movable_mass_x, "elevator": elevator}, p
        )
        general = general_glide_request(
            model,
            p,
            flight_path_angle=flight_path_angle,
            speed=speed,
            pitch=pitch,
            given=given,
            free=free,
            moment_balance=moment_balance,
        )
        return _general_glide(model, p, t0, general)
    req = glide_request(
        model,
        p,
        flight_path_angle=flight_path_angle,
        speed=speed,
        net_buoyancy=net_buoyancy,
        movable_mass_x=movable_mass_x,
        elevator=elevator,
        free=free,
    )
    if req.inverse:
        assert flight_path_angle is not None and speed is not None  # (glide_request: an inverse glide has both)
        w0 = steady_variables(warm_start) if warm_start is not None else None
        if w0 is None and req.square:  # cheapest first: Newton from a naive small-angle start
            w, ok, checked = square_newton(
                model,
                "glide",
                naive_inverse_start(req, flight_path_angle),
                req.free_vars,
                req.rows,
                p,
                sin_gamma=req.sin_gamma,
                rounds=NAIVE_ROUNDS,  # (a start that needs more goes on to the polar guesses)
            )
            if ok and on_small_alpha_branch(model, w, p, checked):
                return verified_trim(
                    model, "glide", w, p, "Newton_Converged", 0, t0, "newton", targets=req.targets, checked=checked
                )
        if w0 is None and req.square:  # then a coarse polar guess and Newton
            try:
                w0 = inverse_glide_guess(model, flight_path_angle, speed, req.held, req.free_set, p, coarse=True)
            except TrimInfeasibleError:
                w0 = None  # decided again on the exact polar below
        if req.square:  # Newton from the warm start or the cheap guess, then from the exact-polar guess
            for exact in (False, True):
                if exact or w0 is None:
                    w0 = inverse_glide_guess(model, flight_path_angle, speed, req.held, req.free_set, p)
                w, ok, checked = square_newton(
                    model, "glide", req.start(w0), req.free_vars, req.rows, p, sin_gamma=req.sin_gamma
                )
                if ok:
                    return verified_trim(
                        model, "glide", w, p, "Newton_Converged", 0, t0, "newton", targets=req.targets, checked=checked
                    )
        elif w0 is None:
            w0 = inverse_glide_guess(model, flight_path_angle, speed, req.held, req.free_set, p)
        limits = parameter_context(model, p).limits
        weights = np.array([1.0 / max(limits[n][1] - limits[n][0], 1e-9) for n in model.input_names])
        fixed = {0: speed, **{6 + i: req.u_ref[i] for i, n in enumerate(model.input_names) if n not in req.free_set}}
        w, status, iters = ipopt_trim_or_fail(
            model, "glide", w0, fixed, p, flight_path_angle, None, 1.0, req.u_ref, weights
        )
        return verified_trim(model, "glide", w, p, status, iters, t0, "ipopt", targets=req.targets)
    u = req.u_ref
    w0 = np.concatenate([steady_variables(warm_start)[:6], u]) if warm_start is not None else None
    if w0 is None:  # cheap first: the scan of straight glides
        w0 = forward_glide_scan_guess(model, u, p)
    ok = False
    if w0 is not None:
        w, ok, checked = forward_newton(model, "glide", w0[[0, 1, 4]], u, p)
    if not ok:
        w0 = forward_glide_guess(model, u, p)
        w, ok, checked = forward_newton(model, "glide", w0[[0, 1, 4]], u, p)
    status, iters, solver = "Newton_Converged", 0, "newton"
    if not ok:
        assert w0 is not None  # (the exact-polar guess above)
        fixed = {6 + i: u[i] for i in range(len(u))}
        a_max = math.degrees(parameter_context(model, p).max_alpha)
        w, status, iters = ipopt_trim_or_fail(
            model,
            "glide",
            w0,
            fixed,
            p,
            None,
            None,
            1.0,
            u,
            np.zeros(len(u)),
            infeasible=f"no wings-level glide with {describe_controls(model, req.held)} inside the solvers' "
            f"limits (speed {SPEED_BOUNDS[0]}-{SPEED_BOUNDS[1]} m/s, |alpha| <= max_angle_of_attack = "
            f"{a_max:.3g} deg): the polar puts it near {w0[0]:.3g} m/s and alpha {math.degrees(w0[1]):.3g} deg",
        )
        solver, checked = "ipopt", None
    return verified_trim(model, "glide", w, p, status, iters, t0, solver, checked=checked)
