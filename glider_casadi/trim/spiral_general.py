"""General steady spirals: any consistent set of targets other than the classic forward and
inverse forms (see :func:`~glider_casadi.trim.spiral.solve_steady_spiral`), solved by Newton
continuation in the turning targets from a wings-level glide, past folds by a jump or a
bank-angle scan; each result verified."""

from __future__ import annotations

import math
import time

import numpy as np

from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import GliderError, TrimFailedError, TrimInfeasibleError
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.glide import solve_steady_glide
from glider_casadi.trim.point import TrimPoint, pinned, steady_variables
from glider_casadi.trim.relaxed import relaxed_glide_start, relaxed_newton
from glider_casadi.trim.request import PITCH_CONTROLS, controls_dict, describe_controls
from glider_casadi.trim.solve import square_newton
from glider_casadi.trim.verify import verified_trim

SPIRAL_CONTROL_ORDER = ("net_buoyancy", "movable_mass_x", "roll_mass_angle", "rudder", "elevator")

# (one pitch input before the turn inputs; the elevator last, a second pitch input is nearly redundant)
TURN_INPUTS = ("roll_mass_angle", "rudder")

CONTINUATION_STEPS = 12

BRANCH_JUMP_RATE = 4.0  # a continuation step whose unknowns change this many times faster than the last fails


def general_spiral(
    model: GliderModel,
    p: np.ndarray,
    t0: float,
    *,
    given: dict[str, float],
    flight_path_angle,
    speed,
    bank_angle,
    yaw_rate,
    free,
) -> TrimPoint:
    """A spiral from any consistent target set (see :func:`~glider_casadi.trim.spiral.solve_steady_spiral`): Newton
    continuation in the turning targets (turn inputs, bank angle, yaw rate scaled from 0) from the
    glide at the longitudinal targets, the free controls found at every step. Where the branch
    folds back before the targets, a jump (:func:`_jump_fold`) and then a bank-angle scan
    (:func:`_bank_scan`) look for another branch; such a spiral says so in ``extra["branch"]``."""
    fixed_states = {i: v for i, v in ((0, speed), (3, bank_angle), (5, yaw_rate)) if v is not None}
    rows = list(range(6)) + ([6] if flight_path_angle is not None else [])
    unknown_states = [i for i in range(6) if i not in fixed_states]
    needed = len(rows) - len(unknown_states)
    available = [n for n in SPIRAL_CONTROL_ORDER if n in model.input_names and n not in given]
    named = [
        n
        for n, v in (
            ("flight_path_angle", flight_path_angle),
            ("speed", speed),
            ("bank_angle", bank_angle),
            ("yaw_rate", yaw_rate),
        )
        if v is not None
    ] + sorted(given)
    if needed < 0 or needed > len(available):
        raise TrimInfeasibleError(
            f"this spiral is over-specified: {len(rows)} equations, {len(unknown_states)} unknown "
            f"states and the free controls {available} after fixing {named}; drop one of {named}"
        )
    if free is None:  # the turn input first when the turn itself is a target, then buoyancy and pitch
        lateral_target = bank_angle is not None or yaw_rate is not None
        turn = (
            [n for n in TURN_INPUTS if n in available][:1]
            if lateral_target and not (set(given) & set(TURN_INPUTS))
            else []
        )
        pitch = [n for n in ("movable_mass_x", "elevator") if n in available][:1]
        ballast = ["net_buoyancy"] if "net_buoyancy" in available else []
        order = turn + ballast + pitch + [n for n in available if n not in turn + ballast + pitch]
        free = tuple(order[:needed])
    free = tuple(free)
    if [n for n in free if n not in available] or len(free) != needed:
        raise TrimInfeasibleError(
            f"fixing {named} leaves {len(unknown_states)} unknown states for {len(rows)} "
            f"equations: free exactly {needed} of {available}, got {list(free)}"
        )
    turning = {
        **{6 + model.input_index(n): v for n, v in given.items() if n in TURN_INPUTS},
        **{i: v for i, v in fixed_states.items() if i in (3, 5)},
    }
    if not any(turning.values()):
        raise TrimInfeasibleError(
            f"these targets {named} give no turn: give a roll-mass angle or rudder, a bank "
            "angle or a yaw rate (or use a glide trim)"
        )
    free_vars = unknown_states + [6 + model.input_index(n) for n in free]
    sin_gamma = 0.0 if flight_path_angle is None else math.sin(flight_path_angle)
    base = {i: v for i, v in fixed_states.items() if i not in turning}
    error: TrimInfeasibleError | None = None
    for w, origin in _general_starts(model, p, given, free, flight_path_angle, speed):
        try:
            w, steps, fold = _general_continuation(
                model, p, w, base, turning, origin, free_vars, rows, sin_gamma, given, flight_path_angle, speed, named
            )
            break
        except TrimInfeasibleError as exc:
            error = error or exc
    else:
        assert error is not None  # (_general_starts gives a start or raises)
        raise error
    targets = {
        k: v
        for k, v in (("flight_path_angle", flight_path_angle), ("speed", speed), ("yaw_rate", yaw_rate))
        if v is not None
    }
    extra = {}
    if fold is not None:
        extra["branch"] = (
            f"beyond a fold: the branch from the glide turns back at {100 * fold:.1f} % of the "
            "turning targets; this spiral lies on another branch (several spirals may exist)"
        )
    trim = verified_trim(
        model, "spiral", w, p, "Newton_Converged", steps, t0, "newton-continuation", extra=extra, targets=targets
    )
    if bank_angle is not None and not abs(trim.phi - bank_angle) <= 1e-9:
        raise TrimFailedError(f"spiral rejected: bank angle target {bank_angle:.6g} missed (got {trim.phi:.6g})")
    return trim


def _general_starts(model: GliderModel, p: np.ndarray, given, free, flight_path_angle, speed):
    """Starts (steady variables) of a general spiral's continuation, in the order tried: the glide at
    the longitudinal targets (:func:`_glide_targets`), then the wings-level glide with the spiral's own
    held and free longitudinal controls, its actuators allowed beyond their limits (a steep or climbing
    spiral whose wings-level glide is refused or lies on another branch). The glide's error is raised
    when neither exists."""
    lateral = {n: v for n, v in given.items() if n not in TURN_INPUTS}
    error = None
    try:
        glide = solve_steady_glide(model, p=p, **_glide_targets(model, p, given, flight_path_angle, speed))
        yield (
            np.concatenate(
                [[glide.speed, glide.alpha, 0, 0, glide.theta, 0], model.input_vector(**{**glide.controls, **lateral})]
            ),
            {},
        )
    except (TrimInfeasibleError, TrimFailedError) as exc:
        error = exc
    longitudinal = {n: v for n, v in lateral.items() if n in PITCH_CONTROLS}
    w = relaxed_glide_start(
        model,
        p,
        flight_path_angle=flight_path_angle,
        speed=speed,
        given=longitudinal,
        free=tuple(n for n in free if n in PITCH_CONTROLS),
    )
    if w is not None:
        yield pinned(w, {6 + model.input_index(n): v for n, v in lateral.items()}), {}
    if flight_path_angle is not None:  # the inverse glide, its pitch controls moved to the given ones on the way
        pitch = [n for n in PITCH_CONTROLS if n in model.input_names]
        moved = [n for n in pitch if n in longitudinal][: 2 - len([n for n in free if n in pitch])]
        open_ = [n for n in free if n in pitch] + moved
        w_inverse = relaxed_glide_start(
            model,
            p,
            flight_path_angle=flight_path_angle,
            speed=speed if speed is not None else parameter_context(model, p).reference_speed,
            given={n: v for n, v in longitudinal.items() if n not in open_},
            free=tuple(n for n in PITCH_CONTROLS if n in open_),
        )
        if w_inverse is not None and moved:
            origin = {6 + model.input_index(n): float(w_inverse[6 + model.input_index(n)]) for n in moved}
            yield pinned(w_inverse, {6 + model.input_index(n): v for n, v in lateral.items() if n not in moved}), origin
            w = w if w is not None else w_inverse
    if w is None and error is not None:
        raise error


def _general_continuation(
    model: GliderModel,
    p: np.ndarray,
    w: np.ndarray,
    base: dict[int, float],
    turning: dict[int, float],
    origin: dict[int, float],
    free_vars,
    rows,
    sin_gamma: float,
    given: dict[str, float],
    flight_path_angle,
    speed,
    named,
) -> tuple[np.ndarray, int, float | None]:
    """Newton continuation of a general spiral from the start w to the turning targets (see
    :func:`general_spiral`): (w, steps, fold fraction or None); TrimInfeasibleError where the
    branch ends or its end lies beyond the actuator limits. The turning targets are scaled from
    0, held controls in ``origin`` moved from their value there to the given one."""
    turning = {**turning, **{i: given[model.input_names[i - 6]] for i in origin}}
    w_inside = False
    fraction, step, steps, fold, rate = 0.0, 1.0 / CONTINUATION_STEPS, 0, None, None
    while fraction < 1.0 - 1e-12:
        target = min(1.0, fraction + step)
        start = pinned(
            w, {**base, **{i: origin.get(i, 0.0) + target * (v - origin.get(i, 0.0)) for i, v in turning.items()}}
        )
        w_new, ok, inside, _ = relaxed_newton(model, "spiral", start, free_vars, rows, p, sin_gamma=sin_gamma)
        steps += 1
        # a step whose unknowns change much faster than the last one's has left the branch
        # (jumped past a fold to another branch): taken as a failed step
        step_rate = float(np.abs(w_new - w)[free_vars].max()) / (target - fraction)
        if ok and rate is not None and step_rate > BRANCH_JUMP_RATE * rate:
            ok = False
        if ok:
            w, fraction, rate, w_inside = w_new, target, step_rate, inside
            step = min(2 * step, 0.25)
        elif step > 1e-3:
            step /= 2
        else:
            jumped = _jump_fold(model, w, {**base, **turning}, free_vars, rows, p, sin_gamma)
            if jumped is None:
                jumped = _bank_scan(
                    model, p, w, {**base, **turning}, free_vars, rows, sin_gamma, given, flight_path_angle, speed
                )
            if jumped is not None:  # past a fold: another branch reaches the targets
                fold = fraction
                w, fraction, w_inside = jumped, 1.0, True
                break
            raise TrimInfeasibleError(
                f"no steady spiral with {named}: the branch from the glide ends at {100 * fraction:.0f} % of the "
                f"turning targets ({describe_controls(model, controls_dict(model, w[6:]))}, bank "
                f"{math.degrees(w[3]):.3g} deg, yaw rate {w[5]:.3g} rad/s)"
            )
    if not w_inside:
        raise TrimInfeasibleError(
            f"no steady spiral with {named} within the actuator limits: the branch from the glide reaches the "
            f"targets at {describe_controls(model, controls_dict(model, w[6:]))}"
        )
    return w, steps, fold


def _glide_targets(model: GliderModel, p: np.ndarray, given: dict[str, float], flight_path_angle, speed) -> dict:
    """Targets of the glide a general spiral starts from (only a starting point): its
    longitudinal targets, at most two of them, completed with the reference speed of ``p`` when
    they alone do not make a glide."""
    longitudinal = {n: v for n, v in given.items() if n not in TURN_INPUTS}
    targets = {
        **({"flight_path_angle": flight_path_angle} if flight_path_angle is not None else {}),
        **({"speed": speed} if speed is not None else {}),
        **longitudinal,
    }
    targets = dict(list(targets.items())[:2])  # the first two: angle and speed before the controls
    if len(targets) < 2 and "speed" not in targets:
        targets["speed"] = parameter_context(model, p).reference_speed
    if len(targets) < 2:
        targets["flight_path_angle"] = math.radians(-25.0)
    return targets


FOLD_JUMP_SCALES = (1.0, 1.5, 2.0, 3.0, 0.5)


def _jump_fold(
    model: GliderModel, w: np.ndarray, fixed: dict[int, float], free_vars, rows, p: np.ndarray, sin_gamma: float
) -> np.ndarray | None:
    """Newton at the full targets from the last point of a branch that folded, with its bank
    angle and turn rate scaled (unless pinned) by FOLD_JUMP_SCALES; None when none converges."""
    for scale in FOLD_JUMP_SCALES:
        start = np.array(w, float)
        for i in (3, 5):
            if i not in fixed:
                start[i] *= scale
        w_new, ok, _ = square_newton(model, "spiral", pinned(start, fixed), free_vars, rows, p, sin_gamma=sin_gamma)
        if ok:
            return w_new
    return None


BANK_STEP = math.radians(1.0)  # [rad] bank-angle step of the scan past a fold

BANK_MAX = math.radians(80.0)


def _bank_scan(
    model: GliderModel,
    p: np.ndarray,
    w: np.ndarray,
    fixed: dict[int, float],
    free_vars,
    rows,
    sin_gamma: float,
    given: dict[str, float],
    flight_path_angle,
    speed,
) -> np.ndarray | None:
    """Past a fold in one turn input: spirals at bank angles stepping outward from the fold, each
    with that input free (the bank angle parametrises the branch where the input does not); where
    the input crosses its target, Newton at the full targets from the bracketing pair."""
    inputs = [i for i in fixed if i >= 6 and model.input_names[i - 6] in TURN_INPUTS]
    if len(inputs) != 1 or 3 in fixed:
        return None
    k = inputs[0]
    target = fixed[k]
    held = {n: v for n, v in given.items() if 6 + model.input_index(n) != k}
    side = math.copysign(1.0, w[3]) if w[3] != 0 else -math.copysign(1.0, target)
    previous = np.array(w, float)
    phi = abs(w[3])
    while phi + BANK_STEP < BANK_MAX:
        phi += BANK_STEP
        try:
            trim = general_spiral(
                model,
                p,
                time.perf_counter(),
                given=held,
                flight_path_angle=flight_path_angle,
                speed=speed,
                bank_angle=side * phi,
                yaw_rate=None,
                free=None,
            )
        except GliderError:
            continue
        current = steady_variables(trim)
        if (current[k] - target) * (previous[k] - target) <= 0:
            share = (target - previous[k]) / (current[k] - previous[k]) if current[k] != previous[k] else 1.0
            start = pinned(previous + share * (current - previous), fixed)
            w_end, ok, _ = square_newton(model, "spiral", start, free_vars, rows, p, sin_gamma=sin_gamma)
            return w_end if ok else None
        previous = current
    return None
