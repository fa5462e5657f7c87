"""Steady spirals: the public entry point. Forward spirals by Newton continuation from the glide,
inverse spirals by one direct kernel solve (with its branch test) or continuation in the turn
input, general target sets by continuation in the turning targets; each result verified."""

from __future__ import annotations

import math
import time

import numpy as np

from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.ocean import OceanProfile, trim_water
from glider_casadi.steady_vehicle import require_moment_model
from glider_casadi.trim.check import CHECK_H_SPEED
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.functions import RADIUS_ROW, SPIRAL_GAMMA_ROWS, trim_functions
from glider_casadi.trim.glide import solve_steady_glide
from glider_casadi.trim.point import STEADY_NAMES, TrimPoint, pinned, steady_variables
from glider_casadi.trim.relaxed import relaxed_glide_start, relaxed_newton
from glider_casadi.trim.request import (
    PITCH_CONTROLS,
    as_model,
    check_arguments,
    check_controls,
    checked_parameters,
    controls_dict,
    describe_controls,
    direct_inputs,
    inverse_spiral_request,
    turn_direction,
)
from glider_casadi.trim.solve import (
    direct_inverse_spiral,
    forward_newton,
    ipopt_trim,
    ipopt_trim_or_fail,
    square_newton,
)
from glider_casadi.trim.spiral_general import general_spiral
from glider_casadi.trim.verify import verified_trim
from glider_casadi.vehicle import Vehicle

SUBSTEPS = 4  # Newton steps a missed continuation step is split into


def _continue_spiral(
    model: GliderModel, w_start: np.ndarray, u_target: np.ndarray, p: np.ndarray, steps: int = 12
) -> tuple[np.ndarray, int]:
    """Newton continuation from a steady motion at w_start's controls to u_target; a step Newton
    misses is retried in SUBSTEPS smaller steps before IPOPT decides whether the branch ends."""
    w = w_start.copy()
    u0 = w_start[6:].copy()
    total = 0
    for k in range(1, steps + 1):
        u = u0 + (u_target - u0) * k / steps
        w_new, ok, _ = forward_newton(model, "spiral", w[:6], u, p)
        total += 1
        if not ok:  # smaller steps from the last spiral
            w_sub, u_prev = w, u0 + (u_target - u0) * (k - 1) / steps
            for j in range(1, SUBSTEPS + 1):
                w_sub, ok, _ = forward_newton(model, "spiral", w_sub[:6], u_prev + (u - u_prev) * j / SUBSTEPS, p)
                total += 1
                if not ok:
                    break
            w_new = w_sub if ok else w_new
        if not ok:
            fixed = {6 + i: u[i] for i in range(len(u))}
            w_new, status, _ = ipopt_trim(
                model, "spiral", np.concatenate([w[:6], u]), fixed, p, None, None, 1.0, u, np.zeros(len(u))
            )
            if status == "Infeasible_Problem_Detected":
                last = controls_dict(model, u0 + (u_target - u0) * (k - 1) / steps)
                raise TrimInfeasibleError(
                    f"no steady spiral exists for {describe_controls(model, controls_dict(model, u))}: the spiral "
                    f"branch ends (speed falls, alpha rises towards stall) between "
                    f"{describe_controls(model, last)} and that; admissible inputs stop near the former"
                )
            if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
                raise TrimFailedError(
                    f"spiral continuation failed at step {k}/{steps} towards "
                    f"{controls_dict(model, u_target)}: IPOPT status {status}",
                    status=status,
                    last_iterate=dict(zip(STEADY_NAMES + model.input_names, map(float, w_new), strict=True)),
                )
        w = w_new
    return w, total


@synchronized
def solve_steady_spiral(
    vehicle_or_model: Vehicle | GliderModel,
    *,
    net_buoyancy: float | None = None,
    movable_mass_x: float | None = None,
    roll_mass_angle: float | None = None,
    rudder: float | None = None,
    elevator: float | None = None,
    turn_radius: float | None = None,
    yaw_rate: float | None = None,
    flight_path_angle: float | None = None,
    speed: float | None = None,
    bank_angle: float | None = None,
    direction: int | None = None,
    free: tuple[str, ...] | None = None,
    p: np.ndarray | None = None,
    warm_start: TrimPoint | None = None,
    buoyancy_drive: float | None = None,
    pressure: float | None = None,
    temperature: float | None = None,
    density: float | None = None,
    ocean: OceanProfile | None = None,
    depth: float | None = None,
) -> TrimPoint:
    """Steady spiral (helix about the vertical) of the full 6-DOF model (theory §7).

    Forward: give ``net_buoyancy`` and the turn inputs (``roll_mass_angle`` [rad] and/or
    ``rudder`` [rad]; optionally ``movable_mass_x`` [m], ``elevator``); solved by Newton
    continuation from the glide with the same buoyancy.
    Inverse: give ``turn_radius`` [m] (or ``yaw_rate`` [rad/s]) and ``flight_path_angle`` [rad];
    ``direction`` +1 turns to starboard (yaw rate > 0), -1 to port (default: the sign of a given
    ``yaw_rate``, else +1; a direction that contradicts the yaw rate's sign is refused). The turn actuator (roll
    mass, else rudder) and the pitch actuator (movable mass, else elevator) are solved for;
    net buoyancy is held (given, or that of the glide at the same angle and the reference
    speed), or freed too when ``speed`` is given. The trivial Omega = 0 glide is excluded by
    the radius constraint. ``warm_start``: a nearby forward spiral to continue from.
    ``buoyancy_drive`` [cm^3] instead of ``net_buoyancy``: through the ``[buoyancy]`` model in
    the water; the water (``p``, ``ocean`` and ``depth`` [m], ``density`` [kg/m^3],
    ``pressure`` [Pa gauge], ``temperature`` [deg C]) as in :func:`solve_steady_glide`.
    General targets: any other consistent set of {``flight_path_angle``, ``speed``,
    ``bank_angle`` (roll angle phi [rad], positive starboard-down), ``yaw_rate``} and the
    controls, e.g. a flight-path angle and a roll-mass angle with the ballast free (the free
    controls: net buoyancy, the pitch input, the turn input, in that order, or ``free``); solved
    by Newton continuation from the glide at the same longitudinal targets.

    vehicle_or_model: a Vehicle or a built GliderModel (a Vehicle builds its model).
    """
    t0 = time.perf_counter()
    check_arguments(
        {
            "net_buoyancy": net_buoyancy,
            "movable_mass_x": movable_mass_x,
            "roll_mass_angle": roll_mass_angle,
            "rudder": rudder,
            "elevator": elevator,
            "turn_radius": turn_radius,
            "yaw_rate": yaw_rate,
            "flight_path_angle": flight_path_angle,
            "speed": speed,
            "bank_angle": bank_angle,
            "direction": direction,
            "buoyancy_drive": buoyancy_drive,
            "pressure": pressure,
            "temperature": temperature,
        },
        free,
        warm_start,
    )
    model = as_model(vehicle_or_model)
    require_moment_model(model.vehicle, "a steady spiral")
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
    given = check_controls(
        model,
        {
            "net_buoyancy": net_buoyancy,
            "movable_mass_x": movable_mass_x,
            "roll_mass_angle": roll_mass_angle,
            "rudder": rudder,
            "elevator": elevator,
        },
        p,
    )
    direction = turn_direction(direction, yaw_rate)
    if (
        free is not None
        and (turn_radius is not None or yaw_rate is not None)
        and flight_path_angle is not None
        and bank_angle is None
        and speed is None
    ):
        raise ModelError(
            "free= does not apply to the inverse spiral (turn_radius or yaw_rate with flight_path_angle): "
            "it solves for the turn and pitch inputs itself (give speed to free the net buoyancy too)"
        )
    classic_forward = (
        turn_radius is None
        and yaw_rate is None
        and flight_path_angle is None
        and speed is None
        and bank_angle is None
        and free is None
    )
    classic_inverse = (
        (turn_radius is not None or yaw_rate is not None)
        and flight_path_angle is not None
        and bank_angle is None
        and free is None
    )
    if not (classic_forward or classic_inverse):
        if turn_radius is not None or (
            yaw_rate is not None and flight_path_angle is None and speed is None and "net_buoyancy" not in given
        ):
            raise TrimInfeasibleError(
                "an inverse spiral needs flight_path_angle with turn_radius/yaw_rate (optionally speed); a yaw rate "
                "also goes with net_buoyancy or speed, and other target sets take yaw_rate or bank_angle"
            )
        return general_spiral(
            model,
            p,
            t0,
            given=given,
            flight_path_angle=flight_path_angle,
            speed=speed,
            bank_angle=bank_angle,
            yaw_rate=None if yaw_rate is None else direction * abs(yaw_rate),
            free=free,
        )
    if turn_radius is None and yaw_rate is None:
        if "net_buoyancy" not in given:
            raise TrimInfeasibleError(
                "a forward spiral needs net_buoyancy (and a roll-mass angle or rudder); "
                "an inverse spiral needs turn_radius or yaw_rate and flight_path_angle"
            )
        u = model.input_vector(**given)
        if warm_start is not None and warm_start.kind == "spiral":
            w, ok, checked = forward_newton(
                model, "spiral", steady_variables(warm_start)[:6], u, p
            )  # straight from the neighbour
            if ok:
                return verified_trim(model, "spiral", w, p, "Newton_Converged", 0, t0, "newton", checked=checked)
            try:
                w, steps = _continue_spiral(model, steady_variables(warm_start), u, p, steps=2)
                return verified_trim(model, "spiral", w, p, "Newton_Converged", steps, t0, "newton-continuation")
            except (TrimFailedError, TrimInfeasibleError):
                pass  # fall back to continuation from the glide
        lateral = {k: v for k, v in given.items() if k in ("roll_mass_angle", "rudder")}
        glide = solve_steady_glide(model, **{k: v for k, v in given.items() if k not in lateral}, p=p)
        w, steps = _continue_spiral(model, steady_variables(glide), u, p)
        return verified_trim(model, "spiral", w, p, "Newton_Converged", steps, t0, "newton-continuation")
    # inverse
    assert flight_path_angle is not None  # (classic_inverse)
    req = inverse_spiral_request(model, p, given, flight_path_angle, turn_radius, yaw_rate, speed, direction)
    held, free_inputs, turn_input, k_turn, targets = req.held, req.free, req.turn_input, req.k_turn, req.targets
    if req.direct is not None:  # the glide is only a start: first from a small-angle glide at the held controls
        direct = direct_inverse_spiral(model, req.direct)
        if direct is not None:
            return verified_trim(
                model, "spiral", direct[0], p, "Newton_Converged", 0, t0, "newton", targets=targets, checked=direct[1]
            )
    w_start = _inverse_start_glide(model, p, held, free_inputs - {turn_input}, flight_path_angle, speed)
    u_base = model.input_vector(**{**controls_dict(model, w_start[6:]), **held})
    lo, hi = parameter_context(model, p).limits[turn_input]
    fixed_base = {0: speed} if speed is not None else {}
    for i, name in enumerate(model.input_names):
        if name not in free_inputs:
            fixed_base[6 + i] = u_base[i]
    direct = direct_inverse_spiral(
        model,
        direct_inputs(model, w_start, fixed_base, k_turn, flight_path_angle, turn_radius, yaw_rate, direction, p),
    )
    if direct is not None:
        return verified_trim(
            model, "spiral", direct[0], p, "Newton_Converged", 0, t0, "newton", targets=targets, checked=direct[1]
        )
    # probe which sign of the turn input turns in the requested direction
    u_probe = u_base.copy()
    u_probe[k_turn] = 0.05 * (hi if hi > 0 else lo)
    w_probe, _ = _continue_spiral(model, w_start, u_probe, p, steps=2)
    first = hi if np.sign(w_probe[5]) * np.sign(u_probe[k_turn]) * direction > 0 else lo
    # continuation in the turn input at the requested flight-path angle (pitch input free) until
    # the turn is at least as tight as requested and in the requested direction; both signs of
    # the turn input are tried (climbing spirals reverse their turn direction at large inputs)
    best_radius, best_rate, best_input, ended, outside = math.inf, 0.0, 0.0, "", None
    step_free = [i for i in range(6 + len(u_base)) if i not in fixed_base and i != 6 + k_turn]
    gamma_rows = list(SPIRAL_GAMMA_ROWS)
    reached = False
    step_checked: np.ndarray | None  # the check vector of a Newton step (None after IPOPT)
    for limit in (first, lo if first == hi else hi):
        w_prev, path = w_start, [(0.0, w_start, 0.0)]  # (fraction of the limit, steady motion, curvature)
        frac, predict = 0.0, True
        while frac < 1.0 - 1e-12:
            frac_next = min(1.0, frac + 1.0 / 24)
            if predict and turn_radius is not None and len(path) >= 2 and path[-1][2] > path[-2][2] > 0.0:
                # predictor: the fraction where the curvature 1/R reaches the target, by the secant
                # of the last two steps (at most 4 grid steps ahead, at least one)
                (f_a, _, k_a), (f_b, _, k_b) = path[-2], path[-1]
                target = f_b + (1.0 / turn_radius - k_b) * (f_b - f_a) / (k_b - k_a)
                frac_next = min(1.0, frac + 4.0 / 24, max(frac + 1.0 / 24, 1.02 * target))
            start = pinned(w_prev, {**fixed_base, 6 + k_turn: frac_next * limit})
            if len(path) >= 2:  # secant predictor of the whole steady motion
                (f_a, w_a, _), (f_b, w_b, _) = path[-2], path[-1]
                start = pinned(
                    w_b + (w_b - w_a) * (frac_next - f_b) / (f_b - f_a), {**fixed_base, 6 + k_turn: frac_next * limit}
                )
            w_step, ok, inside, step_checked = relaxed_newton(
                model, "spiral", start, step_free, gamma_rows, p, sin_gamma=math.sin(flight_path_angle)
            )
            if not ok and frac_next > frac + 1.0 / 24 + 1e-12:
                predict = False  # the long step failed: the plain grid from here
                continue
            frac = frac_next
            fixed_step = {**fixed_base, 6 + k_turn: frac * limit}
            status = "Newton_Converged"
            if not ok:  # IPOPT with the box as bounds decides whether the branch ends here
                w_step, status, _ = ipopt_trim(
                    model,
                    "spiral",
                    w_prev,
                    fixed_step,
                    p,
                    flight_path_angle,
                    None,
                    float(direction),
                    u_base,
                    np.zeros(len(u_base)),
                )
                step_checked, inside = None, True
            if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Newton_Converged"):
                ended = (
                    f" (no steady spiral at this flight-path angle beyond {turn_input} = "
                    f"{math.degrees(frac * limit):.3g} deg: IPOPT {status})"
                )
                break
            w_prev = w_step
            if np.sign(w_prev[5]) != direction:
                path.append((frac, w_prev, 0.0))
                continue  # turning the other way at this input
            h_speed = (step_checked if step_checked is not None else trim_functions(model).fast_check(w_prev, p)[0])[
                CHECK_H_SPEED
            ]
            radius_now = h_speed / abs(w_prev[5]) if abs(w_prev[5]) > 1e-12 else math.inf
            path.append((frac, w_prev, 1.0 / radius_now))
            if not inside:  # a step beyond an actuator's range (a start only): on to the next, unless
                outside = w_prev
                # it passes the target, whose root may lie on the limits (then one Newton solve there)
                if (turn_radius is not None and radius_now <= turn_radius) or (
                    yaw_rate is not None and abs(w_prev[5]) >= abs(yaw_rate)
                ):
                    edge = _final_inverse_solve(
                        model, p, w_prev, fixed_base, flight_path_angle, turn_radius, yaw_rate, direction
                    )
                    if edge is not None:
                        return verified_trim(
                            model,
                            "spiral",
                            edge[0],
                            p,
                            "Newton_Converged",
                            0,
                            t0,
                            "newton",
                            targets=targets,
                            checked=edge[1],
                        )
                continue
            if radius_now < best_radius:
                best_radius, best_input = radius_now, frac * limit
            best_rate = max(best_rate, abs(w_prev[5]))
            if (turn_radius is not None and radius_now <= turn_radius) or (
                yaw_rate is not None and abs(w_prev[5]) >= abs(yaw_rate)
            ):
                reached = True
                break
        if reached:
            break
    if not reached:
        if best_radius == math.inf and outside is not None:  # every turning step beyond an actuator limit
            limits = parameter_context(model, p).limits
            beyond = ", ".join(
                f"{n} = {outside[6 + i]:.4g} (range [{limits[n][0]:.4g}, {limits[n][1]:.4g}])"
                for i, n in enumerate(model.input_names)
                if not limits[n][0] - 1e-12 <= outside[6 + i] <= limits[n][1] + 1e-12
            )
            raise TrimInfeasibleError(
                f"no steady spiral at flight-path angle {math.degrees(flight_path_angle):.4g} deg within the actuator "
                f"limits with {describe_controls(model, dict(held)) or 'nominal controls'}: every turning step needs "
                f"controls beyond their limits, e.g. {beyond} (SI units, angles in rad)"
            )
        if turn_radius is not None:
            raise TrimInfeasibleError(
                f"turn radius {turn_radius:.4g} m is tighter than the {turn_input} range allows: the tightest "
                f"turn at this flight-path angle is {best_radius:.4g} m, at {turn_input} = "
                f"{math.degrees(best_input):.3g} deg{ended} (admissible radius >= {best_radius:.4g} m)"
            )
        assert yaw_rate is not None  # (no radius: a yaw-rate target)
        raise TrimInfeasibleError(
            f"yaw rate {abs(yaw_rate):.4g} rad/s is beyond the {turn_input} range: the fastest turn at this "
            f"flight-path angle is {best_rate:.4g} rad/s{ended}"
        )
    fixed = {**fixed_base, **({5: direction * abs(yaw_rate)} if yaw_rate is not None else {})}
    final = _final_inverse_solve(model, p, w_prev, fixed_base, flight_path_angle, turn_radius, yaw_rate, direction)
    solver, status, iters = "newton", "Newton_Converged", 0
    if final is not None:
        w, checked = final
    else:
        w, status, iters = ipopt_trim_or_fail(
            model,
            "spiral",
            w_prev,
            fixed,
            p,
            flight_path_angle,
            turn_radius,
            float(direction),
            u_base,
            np.zeros(len(u_base)),
        )
        solver, checked = "ipopt", None
    if np.sign(w[5]) != direction:
        raise TrimFailedError(
            f"spiral solve converged to a turn in the wrong direction (yaw rate {w[5]:.4g} rad/s)", status=status
        )
    return verified_trim(model, "spiral", w, p, status, iters, t0, solver, targets=targets, checked=checked)


def _final_inverse_solve(
    model: GliderModel,
    p: np.ndarray,
    w_prev: np.ndarray,
    fixed_base: dict[int, float],
    flight_path_angle: float,
    turn_radius: float | None,
    yaw_rate: float | None,
    direction: int,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Newton from a continuation step at the inverse spiral's targets (radius, or yaw rate, and
    flight-path angle) with the turn input free: (w, checked) of a root inside the limits turning
    in the requested direction, else None."""
    fixed = {**fixed_base, **({5: direction * abs(yaw_rate)} if yaw_rate is not None else {})}
    w, ok, checked = square_newton(
        model,
        "spiral",
        pinned(w_prev, fixed),
        [i for i in range(len(w_prev)) if i not in fixed],
        list(SPIRAL_GAMMA_ROWS) + ([RADIUS_ROW] if turn_radius is not None else []),
        p,
        sin_gamma=math.sin(flight_path_angle),
        radius=turn_radius or 0.0,
        direction=float(direction),
    )
    return (w, checked) if ok and np.sign(w[5]) == direction else None


def _inverse_start_glide(
    model: GliderModel, p: np.ndarray, held, free_pitch, flight_path_angle: float, speed: float | None
) -> np.ndarray:
    """Steady variables of the wings-level glide an inverse spiral's continuation starts from: at
    the flight-path angle and the held net buoyancy (else the given speed, else the reference
    speed) with the other held pitch controls. That glide is only a start, so where it is refused
    (steep spirals whose wings-level glide needs the pitch actuator beyond its rail, speeds the
    ballast cannot reach) the same glide with the actuators allowed beyond their limits is used;
    the error of the glide is raised only when neither exists."""
    longitudinal = {n: v for n, v in held.items() if n in PITCH_CONTROLS}
    if "net_buoyancy" in longitudinal or speed is not None:
        targets = {"speed": speed} if speed is not None else {}
        start_speed = speed
    else:
        start_speed = parameter_context(model, p).reference_speed
        targets = {"speed": start_speed}
    try:
        glide = solve_steady_glide(model, flight_path_angle=flight_path_angle, p=p, **targets, **longitudinal)
        return steady_variables(glide)
    except (TrimInfeasibleError, TrimFailedError) as exc:
        w = relaxed_glide_start(
            model,
            p,
            flight_path_angle=flight_path_angle,
            speed=start_speed,
            given=longitudinal,
            free=tuple(n for n in PITCH_CONTROLS if n in free_pitch or n == "net_buoyancy" and n not in longitudinal),
        )
        if w is None:
            raise exc
        return w
