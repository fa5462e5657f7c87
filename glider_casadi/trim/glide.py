"""Wings-level steady glides: inverse (angle and speed given) and forward (controls given)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from glider_casadi.buoyancy import given_net_buoyancy
from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.trim.envelope import (
    _check_elevator_can_trim,
    _pitch_trim_x,
    _small_alpha_branch,
    best_glide,
    glide_polar,
)
from glider_casadi.trim.point import SPEED_BOUNDS, STEADY_NAMES, TrimPoint, steady_state
from glider_casadi.trim.solvers import (
    FORWARD_SCAN_FRACTIONS,
    _as_model,
    _check_controls,
    _check_limit,
    _controls_dict,
    _describe,
    _finish,
    _ipopt,
    _ipopt_or_fail,
    _newton,
    _parameters,
    _solvers,
    _w_of,
    on_small_alpha_branch,
    square_newton,
)
from glider_casadi.vehicle import Vehicle

COARSE_POLAR_POINTS = 25  # angle-of-attack points of the cheap first guess


def _glide_guess_inverse(
    model: GliderModel,
    gamma: float,
    speed: float,
    controls: dict[str, float],
    free: set[str],
    p: np.ndarray,
    coarse: bool = False,
) -> np.ndarray:
    """Polar-based initial guess for an inverse glide; raises TrimInfeasibleError outside the envelope.

    ``coarse``: a cheap guess from a 25-point polar without refinement (its infeasibility verdicts
    are provisional: the caller re-decides them on the exact polar)."""
    a_max = model.value("max_angle_of_attack", p)
    alphas = np.linspace(-a_max, a_max, COARSE_POLAR_POINTS) if coarse else None
    polar = glide_polar(model, controls, alphas, p=p, speed=speed)
    dive = gamma < 0
    idx = _small_alpha_branch(polar, dive)
    g_branch = polar.flight_path_angle[idx]
    gmin = float(np.min(np.abs(polar.flight_path_angle[idx])))
    if abs(gamma) < gmin and not coarse:  # decided on the exact best glide (as glide_envelope does)
        gmin = best_glide(model, controls, p, speed, dive=dive, polar=polar)[1]
    if abs(gamma) < gmin:
        raise TrimInfeasibleError(
            f"flight-path angle {math.degrees(gamma):.3f} deg is shallower than the minimum glide angle "
            f"{math.degrees(gmin):.3f} deg for this vehicle (hydrodynamically admissible: "
            f"|gamma| in [{math.degrees(gmin):.3f}, 85) deg; the ballast range and the "
            f"sliding-mass rail may restrict this further, see glide_envelope)"
        )
    order = np.argsort(g_branch)
    alpha = float(np.interp(gamma, g_branch[order], polar.alpha[idx][order]))
    if not coarse:  # bisection on the exact polar: |gamma| falls monotonically along the branch
        alpha = _branch_alpha(model, controls, p, speed, gamma, polar.alpha[idx], g_branch)
    return _inverse_guess_at_alpha(model, gamma, speed, alpha, controls, free, p)


def _inverse_guess_at_alpha(
    model: GliderModel,
    gamma: float,
    speed: float,
    alpha: float,
    controls: dict[str, float],
    free: set[str],
    p: np.ndarray,
) -> np.ndarray:
    """Guess w of an inverse glide at a given angle of attack [rad] on the polar: net buoyancy from
    the force balance, sliding mass from the pitch moment; TrimInfeasibleError beyond the limits."""
    exact = glide_polar(model, controls, np.array([alpha]), p=p, speed=speed)
    force = math.hypot(exact.lift[0], exact.drag[0])
    g = model.value("gravity", p)
    m0 = math.copysign(speed**2 * force / g, -gamma)
    theta = gamma + alpha
    guess_u = model.input_vector(**controls)
    if "net_buoyancy" in free:
        lo, hi = model.input_limits(p)["net_buoyancy"]
        if not lo <= m0 <= hi:
            cap = hi if m0 > 0 else -lo
            vmax = math.sqrt(max(cap, 0) * g / force)
            raise TrimInfeasibleError(
                f"speed {speed:.4g} m/s at flight-path angle {math.degrees(gamma):.3f} deg needs net buoyancy "
                f"{m0:.4g} kg, outside the ballast range [{lo:.4g}, {hi:.4g}] kg; admissible speed at "
                f"this angle is at most {vmax:.4g} m/s"
            )
        guess_u[model.input_index("net_buoyancy")] = m0
    x = np.array(steady_state(speed, alpha, 0, 0, theta, 0)).ravel()
    if "movable_mass_x" in free and "elevator" not in free:
        xp = _pitch_trim_x(model, x, _controls_dict(model, guess_u), p)
        if xp is not None:
            _check_limit(
                model, "movable_mass_x", xp, f"pitch trim at {math.degrees(gamma):.3f} deg and {speed:.4g} m/s", p
            )
            guess_u[model.input_index("movable_mass_x")] = xp
    if "elevator" in free and "movable_mass_x" not in free:
        _check_elevator_can_trim(model, x, _controls_dict(model, guess_u), p, gamma, speed)
    return np.concatenate([[speed, alpha, 0, 0, theta, 0], guess_u])


def _branch_alpha(
    model: GliderModel,
    controls: dict[str, float],
    p: np.ndarray,
    speed: float,
    gamma: float,
    alphas: np.ndarray,
    gammas: np.ndarray,
) -> float:
    """Angle of attack [rad] of the small-alpha branch where the straight-flight polar at ``speed``
    glides at ``gamma``: bisection between the branch samples (from alpha = 0 to the best L/D)
    that bracket it, or between the last sample and the exact best glide, to 1e-13 rad."""

    def gamma_at(a: float) -> float:
        return float(glide_polar(model, controls, np.array([a]), p=p, speed=speed).flight_path_angle[0])

    above = np.where(np.abs(gammas) >= abs(gamma))[0]  # samples steeper than the target
    below = np.where(np.abs(gammas) < abs(gamma))[0]
    if above.size == 0:
        return float(alphas[0])
    lo = float(alphas[above[-1]])
    hi = float(alphas[below[0]]) if below.size else best_glide(model, controls, p, speed, dive=gamma < 0)[0]
    for _ in range(80):
        if abs(hi - lo) <= 1e-13:
            break
        mid = 0.5 * (lo + hi)
        if abs(gamma_at(mid)) >= abs(gamma):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _glide_guess_forward(model: GliderModel, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Initial guess of a forward glide: the polar point whose pitch moment balances; raises
    TrimInfeasibleError when none does."""
    controls = _controls_dict(model, u)
    m0 = controls["net_buoyancy"]
    if m0 == 0:
        raise TrimInfeasibleError(
            "net buoyancy 0 kg gives no steady glide (a buoyancy glider needs m0 != 0; positive dives, negative climbs)"
        )
    polar = glide_polar(model, controls, p=p)
    idx = _small_alpha_branch(polar, dive=m0 > 0)
    speed = np.sqrt(abs(m0) * model.value("gravity", p) / np.hypot(polar.lift[idx], polar.drag[idx]))
    for _ in range(2):  # the force per V^2 depends weakly on V through the Reynolds numbers
        at_speed = glide_polar(model, controls, polar.alpha[idx], p=p, speed=speed)
        speed = np.sqrt(abs(m0) * model.value("gravity", p) / np.hypot(at_speed.lift, at_speed.drag))
    theta = polar.alpha[idx] + at_speed.flight_path_angle
    zeros = np.zeros_like(speed)
    w = np.vstack([speed, polar.alpha[idx], zeros, zeros, theta, zeros, np.tile(u[:, None], (1, len(idx)))])
    pitch = np.array(_solvers(model).mapped("residual_raw", len(idx))(w, p))[4]
    crossing = np.where(np.sign(pitch[1:]) != np.sign(pitch[:-1]))[0]
    if not crossing.size:
        a_max = math.degrees(model.value("max_angle_of_attack", p))
        raise TrimInfeasibleError(
            f"no wings-level glide with {_describe(model, controls)}: the pitch moment does not balance at "
            f"any angle of attack up to the best L/D ({math.degrees(polar.alpha[idx[-1]]):.3g} deg, limit "
            f"max_angle_of_attack = {a_max:.3g} deg); move the sliding mass towards the glide direction "
            f"(it ranges {model.input_limits(p).get('movable_mass_x', 'fixed')})"
        )
    return w[:, int(crossing[0])]


def _glide_guess_forward_scan(model: GliderModel, u: np.ndarray, p: np.ndarray) -> np.ndarray | None:
    """Cheap first guess of a forward glide from one call of the solvers' ``forward_scan``
    (straight glides at FORWARD_SCAN_FRACTIONS of the maximum angle of attack): the first sign change of the
    pitch moment before the best L/D, interpolated; None when there is none (the caller decides
    on the full polar, :func:`_glide_guess_forward`)."""
    m0 = float(u[model.input_index("net_buoyancy")])
    if m0 == 0:
        return None
    speed, theta, pitch, ratio = _solvers(model).forward_scan(u, p)[0].reshape(-1, 4).T
    branch = int(np.argmax(ratio)) + 1  # from alpha = 0 to the best L/D
    crossing = np.where(np.sign(pitch[1:branch]) != np.sign(pitch[: branch - 1]))[0]
    if not crossing.size or not np.isfinite(pitch[:branch]).all():
        return None
    k = int(crossing[0])
    share = pitch[k] / (pitch[k] - pitch[k + 1])
    a_max = model.value("max_angle_of_attack", p)
    fraction = FORWARD_SCAN_FRACTIONS[k] + share * (FORWARD_SCAN_FRACTIONS[k + 1] - FORWARD_SCAN_FRACTIONS[k])
    alpha = math.copysign(a_max * fraction, m0)
    return np.concatenate(
        [
            [
                speed[k] + share * (speed[k + 1] - speed[k]),
                alpha,
                0,
                0,
                theta[k] + share * (theta[k + 1] - theta[k]),
                0,
            ],
            u,
        ]
    )


@dataclass(frozen=True)
class GlideRequest:
    """A checked glide request: inverse (flight path and speed given) or forward (controls given).

    free_set: controls solved for (inverse); held: the held controls by name; u_ref: input vector
    of the held/given controls (nominal elsewhere); free_vars: entries of w the solve finds;
    rows: the glide equations imposed (3 force rows, plus sin gamma when inverse); square: as many
    unknowns as equations (Newton); targets: re-checked by the acceptance test.
    """

    inverse: bool
    speed: float | None
    sin_gamma: float
    free_set: frozenset[str]
    held: dict[str, float]
    u_ref: np.ndarray
    free_vars: tuple[int, ...]
    rows: tuple[int, ...]
    square: bool
    targets: dict[str, float]

    def start(self, w0: np.ndarray) -> np.ndarray:
        """Newton start from guess w0: its free entries with the request's speed and controls."""
        start = np.concatenate([[self.speed if self.inverse else w0[0]], w0[1:6], self.u_ref])
        start[list(self.free_vars)] = np.asarray(w0)[list(self.free_vars)]
        return start


def glide_request(
    model: GliderModel,
    p: np.ndarray,
    *,
    flight_path_angle: float | None = None,
    speed: float | None = None,
    net_buoyancy: float | None = None,
    movable_mass_x: float | None = None,
    elevator: float | None = None,
    free: tuple[str, ...] | None = None,
) -> GlideRequest:
    """Check a glide request against the vehicle of ``p`` and resolve its free and held controls
    (arguments as :func:`solve_steady_glide`); raises a GliderError naming what is wrong.
    Accepted requests are cached per model (repeated trims skip the checks)."""
    free = None if free is None else tuple(free)
    try:
        key = (
            p.tobytes(),
            *(
                None if v is None else float(v)
                for v in (flight_path_angle, speed, net_buoyancy, movable_mass_x, elevator)
            ),
            free,
        )
        hash(key)
    except (TypeError, ValueError):  # not numbers: the checks below say what is wrong
        return _resolve_glide_request(model, p, flight_path_angle, speed, net_buoyancy, movable_mass_x, elevator, free)
    cache = model.cache.setdefault("glide_requests", {})
    request = cache.get(key)
    if request is None:
        request = _resolve_glide_request(
            model, p, flight_path_angle, speed, net_buoyancy, movable_mass_x, elevator, free
        )
        if len(cache) > 1024:
            cache.clear()
        cache[key] = request
    return request


def _resolve_glide_request(
    model: GliderModel, p: np.ndarray, flight_path_angle, speed, net_buoyancy, movable_mass_x, elevator, free
) -> GlideRequest:
    """:func:`glide_request` without the cache."""
    given = _check_controls(
        model, {"net_buoyancy": net_buoyancy, "movable_mass_x": movable_mass_x, "elevator": elevator}, p
    )
    if flight_path_angle is None and speed is None:
        if "net_buoyancy" not in given:
            raise TrimInfeasibleError("a glide needs either (flight_path_angle, speed) or net_buoyancy, got neither")
        return GlideRequest(
            False, None, 0.0, frozenset(), given, model.input_vector(**given), (0, 1, 4), (0, 1, 2), True, {}
        )
    if flight_path_angle is None or speed is None:
        shown = None if flight_path_angle is None else f"{math.degrees(flight_path_angle):.4g} deg"
        raise TrimInfeasibleError(
            f"an inverse glide needs both flight_path_angle and speed, got flight_path_angle={shown}, speed={speed}"
        )
    if not SPEED_BOUNDS[0] <= speed <= SPEED_BOUNDS[1]:
        raise TrimInfeasibleError(f"speed must be in [{SPEED_BOUNDS[0]}, {SPEED_BOUNDS[1]}] m/s, got {speed}")
    if not 0 < abs(flight_path_angle) < math.radians(85):
        raise TrimInfeasibleError(
            f"flight-path angle must be nonzero and steeper than 0 but below 85 deg in magnitude "
            f"(a buoyancy glider has no level steady flight), got {math.degrees(flight_path_angle):.3g} deg"
        )
    pitch_controls = [n for n in ("net_buoyancy", "movable_mass_x", "elevator") if n in model.input_names]
    if free is None:
        second = "movable_mass_x" if "movable_mass_x" in model.input_names else "elevator"
        free = tuple(n for n in ("net_buoyancy", second) if n in model.input_names and n not in given)
    free_set = frozenset(free)
    for name in free_set:
        if name not in pitch_controls:
            raise ModelError(f"free controls of a glide must be among the vehicle's {pitch_controls}, got {name!r}")
    if len(free_set) < 2:
        raise TrimInfeasibleError(
            f"an inverse glide with flight path and speed given needs two free controls, got {sorted(free_set)}: "
            "do not hold both the sliding mass and the elevator (free=('net_buoyancy', 'elevator') or "
            "CLI --free net_buoyancy,elevator)"
        )
    held = {k: v for k, v in given.items() if k not in free_set}
    free_vars = (1, 4) + tuple(6 + model.input_index(n) for n in sorted(free_set))
    return GlideRequest(
        True,
        float(speed),
        math.sin(flight_path_angle),
        free_set,
        held,
        model.input_vector(**held),
        free_vars,
        (0, 1, 2, 3),
        len(free_set) == 2,
        {"flight_path_angle": flight_path_angle, "speed": speed},
    )


NAIVE_ALPHA = math.radians(2.0)  # [rad] angle of attack of the naive start of inverse glides


def _naive_inverse_start(req: GlideRequest, gamma: float) -> np.ndarray:
    """Small-angle start: alpha = 2 deg towards the glide, theta = gamma + alpha, held controls."""
    alpha = math.copysign(NAIVE_ALPHA, -gamma)
    return np.concatenate([[req.speed, alpha, 0, 0, gamma + alpha, 0], req.u_ref])


PITCH_CONTROLS = ("net_buoyancy", "movable_mass_x", "elevator")
GLIDE_QUANTITIES = ("flight_path_angle", "speed", "pitch")


def _general_glide(
    model: GliderModel, p: np.ndarray, t0: float, *, flight_path_angle, speed, pitch, given, free, moment_balance: bool
) -> TrimPoint:
    """A glide from any consistent set of targets: unknown alpha, and speed and pitch unless given;
    the force rows (all three, or surge and heave without the moment balance) and sin(gamma) if
    given; the remaining unknowns are free controls (chosen in the order net buoyancy, sliding
    mass, elevator unless ``free`` names them). Newton from small-angle starts, IPOPT if none
    converges inside the limits."""
    if speed is not None and not SPEED_BOUNDS[0] <= speed <= SPEED_BOUNDS[1]:
        raise TrimInfeasibleError(f"speed must be in [{SPEED_BOUNDS[0]}, {SPEED_BOUNDS[1]}] m/s, got {speed}")
    for name, value in (("flight_path_angle", flight_path_angle), ("pitch", pitch)):
        if value is not None and not (math.isfinite(value) and abs(value) < math.radians(85)):
            raise TrimInfeasibleError(f"{name} must be finite and below 85 deg in magnitude, got {value}")
    if flight_path_angle is not None and pitch is not None:
        raise TrimInfeasibleError(
            "flight_path_angle and pitch together are inconsistent targets: both fix the angle of attack "
            "(gamma = theta - alpha, and cot|gamma| = L/D(alpha)) and neither fixes the speed; give speed or "
            "net_buoyancy instead of one of them"
        )
    rows = [0, 1, 2] if moment_balance else [0, 1]
    unbalanced = () if moment_balance else (4,)  # the pitch-moment row of F
    if flight_path_angle is not None:
        rows.append(3)
    states = [1] + ([0] if speed is None else []) + ([4] if pitch is None else [])
    needed = len(rows) - len(states)
    available = [n for n in PITCH_CONTROLS if n in model.input_names and n not in given]
    fixed_names = [
        n for n, v in (("flight_path_angle", flight_path_angle), ("speed", speed), ("pitch", pitch)) if v is not None
    ] + sorted(given)
    if len(fixed_names) < 2:
        missing = [
            n
            for n in GLIDE_QUANTITIES + PITCH_CONTROLS
            if n not in fixed_names and (n in GLIDE_QUANTITIES or n in model.input_names)
        ]
        raise TrimInfeasibleError(
            f"a glide needs two targets, got {fixed_names or 'none'}: an inverse glide needs both flight_path_angle "
            f"and speed, a forward glide net_buoyancy; other pairs such as pitch and net_buoyancy work too "
            f"(give one more of {missing})"
        )
    if needed < 0 or needed > len(available):
        raise TrimInfeasibleError(
            f"this glide is over-specified: {len(rows)} equations "
            f"({'three force rows' if moment_balance else 'surge and heave rows'}"
            f"{' and the flight-path angle' if flight_path_angle is not None else ''}) but fixing {fixed_names} "
            f"leaves {len(states)} unknown states and {len(available)} free controls {available}; drop one of "
            f"{fixed_names}"
        )
    free = tuple(available[:needed]) if free is None else tuple(free)
    bad = [n for n in free if n not in available]
    if bad:
        raise ModelError(
            f"free controls must be among the vehicle's pitch controls that are not given {available}, got {bad}"
        )
    if len(free) != needed:
        raise TrimInfeasibleError(
            f"fixing {fixed_names} leaves {len(states)} unknown states for {len(rows)} equations: free exactly "
            f"{needed} of {available}, got {list(free)}"
        )
    free_vars = states + [6 + model.input_index(n) for n in free]
    u_held = model.input_vector(**given)
    targets = {
        k: v for k, v in (("flight_path_angle", flight_path_angle), ("speed", speed), ("pitch", pitch)) if v is not None
    }
    sign = (
        -math.copysign(1.0, flight_path_angle)
        if flight_path_angle is not None
        else math.copysign(1.0, given["net_buoyancy"])
        if given.get("net_buoyancy")
        else -math.copysign(1.0, pitch)
        if pitch
        else 1.0
    )
    v0 = speed if speed is not None else model.value("reference_speed", p)
    sin_gamma = 0.0 if flight_path_angle is None else math.sin(flight_path_angle)
    beyond, first = None, None
    for alpha_deg in (2.0, 5.0, 0.5, 9.0):
        alpha0 = sign * math.radians(alpha_deg)
        theta0 = (
            pitch
            if pitch is not None
            else (flight_path_angle + alpha0 if flight_path_angle is not None else alpha0 - sign * math.radians(25))
        )
        start = np.concatenate([[v0, alpha0, 0, 0, theta0, 0], u_held])
        first = start if first is None else first
        w, ok, checked = square_newton(model, "glide", start, free_vars, rows, p, sin_gamma=sin_gamma)
        if ok and on_small_alpha_branch(model, w, p, checked):
            return _finish(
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
    if beyond is not None:
        return _finish(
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
    fixed = {i: first[i] for i in range(6 + len(model.input_names)) if i not in free_vars}
    w, status, iters = _ipopt(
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
        moment_balance=moment_balance,
    )
    if status == "Infeasible_Problem_Detected":
        raise TrimInfeasibleError(
            f"no steady glide with {targets} and {_describe(model, given) or 'nominal controls'} "
            f"exists within the actuator and angle-of-attack limits (IPOPT: {status})"
        )
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        raise TrimFailedError(
            f"no glide found for {targets}: IPOPT status {status}",
            status=status,
            last_iterate=dict(zip(STEADY_NAMES + model.input_names, map(float, w), strict=True)),
        )
    checked = _solvers(model).fast_check(w, p)[0]
    return _finish(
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
    pressure: float = 0.0,
    temperature: float | None = None,
) -> TrimPoint:
    """Wings-level steady glide of the full 6-DOF model (physics.md §6).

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
    ``buoyancy_drive`` [cm^3] instead of ``net_buoyancy``: the engine's volume, turned into net
    buoyancy by the vehicle's ``[buoyancy]`` model at the density of ``p``, gauge ``pressure``
    [Pa] and ``temperature`` [deg C] (so the glide changes with the water density).

    Raises
    ------
    TrimInfeasibleError
        Outside the envelope (angle shallower than the minimum glide angle, speed beyond the
        ballast range, pitch trim beyond the movable-mass rail), with the admissible range.
    TrimFailedError
        Solver failure (status and last iterate attached) or residual above tolerance.
    """
    t0 = time.perf_counter()
    model = _as_model(vehicle_or_model)
    p = _parameters(model, p)
    net_buoyancy = given_net_buoyancy(model, p, net_buoyancy, buoyancy_drive, pressure, temperature)
    classic = pitch is None and moment_balance and ((flight_path_angle is None) == (speed is None))
    if not classic:
        given = _check_controls(
            model, {"net_buoyancy": net_buoyancy, "movable_mass_x": movable_mass_x, "elevator": elevator}, p
        )
        return _general_glide(
            model,
            p,
            t0,
            flight_path_angle=flight_path_angle,
            speed=speed,
            pitch=pitch,
            given=given,
            free=free,
            moment_balance=moment_balance,
        )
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
        w0 = _w_of(warm_start) if warm_start is not None else None
        if w0 is None and req.square:  # cheapest first: Newton from a naive small-angle start
            w, ok, checked = square_newton(
                model,
                "glide",
                _naive_inverse_start(req, flight_path_angle),
                req.free_vars,
                req.rows,
                p,
                sin_gamma=req.sin_gamma,
            )
            if ok and on_small_alpha_branch(model, w, p, checked):
                return _finish(
                    model, "glide", w, p, "Newton_Converged", 0, t0, "newton", targets=req.targets, checked=checked
                )
        if w0 is None and req.square:  # then a coarse polar guess and Newton
            try:
                w0 = _glide_guess_inverse(model, flight_path_angle, speed, req.held, req.free_set, p, coarse=True)
            except TrimInfeasibleError:
                w0 = None  # decided again on the exact polar below
        if req.square:  # Newton from the warm start or the cheap guess, then from the exact-polar guess
            for exact in (False, True):
                if exact or w0 is None:
                    w0 = _glide_guess_inverse(model, flight_path_angle, speed, req.held, req.free_set, p)
                w, ok, checked = square_newton(
                    model, "glide", req.start(w0), req.free_vars, req.rows, p, sin_gamma=req.sin_gamma
                )
                if ok:
                    return _finish(
                        model, "glide", w, p, "Newton_Converged", 0, t0, "newton", targets=req.targets, checked=checked
                    )
        elif w0 is None:
            w0 = _glide_guess_inverse(model, flight_path_angle, speed, req.held, req.free_set, p)
        limits = model.input_limits(p)
        weights = np.array([1.0 / max(limits[n][1] - limits[n][0], 1e-9) for n in model.input_names])
        fixed = {0: speed, **{6 + i: req.u_ref[i] for i, n in enumerate(model.input_names) if n not in req.free_set}}
        w, status, iters = _ipopt_or_fail(
            model, "glide", w0, fixed, p, flight_path_angle, None, 1.0, req.u_ref, weights
        )
        return _finish(model, "glide", w, p, status, iters, t0, "ipopt", targets=req.targets)
    u = req.u_ref
    w0 = np.concatenate([_w_of(warm_start)[:6], u]) if warm_start is not None else None
    if w0 is None:  # cheap first: the scan of straight glides
        w0 = _glide_guess_forward_scan(model, u, p)
    ok = False
    if w0 is not None:
        w, ok, checked = _newton(model, "glide", w0[[0, 1, 4]], u, p)
    if not ok:
        w0 = _glide_guess_forward(model, u, p)
        w, ok, checked = _newton(model, "glide", w0[[0, 1, 4]], u, p)
    status, iters, solver = "Newton_Converged", 0, "newton"
    if not ok:
        fixed = {6 + i: u[i] for i in range(len(u))}
        a_max = math.degrees(model.value("max_angle_of_attack", p))
        w, status, iters = _ipopt_or_fail(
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
            infeasible=f"no wings-level glide with {_describe(model, req.held)} inside the solvers' limits (speed "
            f"{SPEED_BOUNDS[0]}-{SPEED_BOUNDS[1]} m/s, |alpha| <= max_angle_of_attack = {a_max:.3g} deg): "
            f"the polar puts it near {w0[0]:.3g} m/s and alpha {math.degrees(w0[1]):.3g} deg",
        )
        solver, checked = "ipopt", None
    return _finish(model, "glide", w, p, status, iters, t0, solver, checked=checked)
