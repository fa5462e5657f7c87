"""Step 1 of a trim, the request: the model and checked parameter vector, the given controls
checked against the actuator ranges of p (read once into the :class:`ParameterContext`), which
targets are held and which unknowns are free, the square (Newton) or NLP (IPOPT) decision, and
the targets the verification re-checks. Accepted requests are cached per model."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from glider_casadi.dynamics import INPUT_UNITS, GliderModel, build_model
from glider_casadi.errors import ModelError, TrimInfeasibleError
from glider_casadi.trim.context import parameter_context
from glider_casadi.trim.functions import RADIUS_ROW, SPIRAL_GAMMA_ROWS
from glider_casadi.trim.point import SPEED_BOUNDS, YAW_RATE_MAX, TrimPoint, pinned
from glider_casadi.vehicle import Vehicle


def as_model(vehicle_or_model: Vehicle | GliderModel) -> GliderModel:
    if isinstance(vehicle_or_model, GliderModel):
        return vehicle_or_model
    if isinstance(vehicle_or_model, Vehicle):
        return build_model(vehicle_or_model)
    raise ModelError(f"expected a Vehicle or GliderModel, got {type(vehicle_or_model).__name__}")


def checked_parameters(model: GliderModel, p) -> np.ndarray:
    """The parameter vector to solve with (default the model's), checked as a valid vehicle."""
    if p is None:
        return model.p
    p = model.check_p(p)
    model.vehicle_at(p)  # validates the vehicle (cached per p)
    return p


def check_arguments(numbers: dict[str, Any], free=None, warm_start=None) -> None:
    """The types of a trim request's arguments: each of ``numbers`` None or a real number (not a
    bool; NumPy scalars and 0-d arrays too), ``free`` None or names, ``warm_start`` None or a
    TrimPoint; ModelError otherwise."""
    for name, value in numbers.items():
        real = (isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)) or (
            isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"
        )
        if value is not None and not real:
            raise ModelError(f"{name} must be a number (real, or None), got {value!r:.40} ({type(value).__name__})")
    if free is not None and (
        isinstance(free, str) or not isinstance(free, (tuple, list)) or not all(isinstance(n, str) for n in free)
    ):
        raise ModelError(f"free must be a tuple of control names, got {free!r:.60}")
    if warm_start is not None and not isinstance(warm_start, TrimPoint):
        raise ModelError(f"warm_start must be a TrimPoint (or None), got {type(warm_start).__name__}")


def check_limit(model: GliderModel, name: str, value: float, what: str, p: np.ndarray) -> None:
    lo, hi = parameter_context(model, p).limits[name]
    if not lo - 1e-9 <= value <= hi + 1e-9:
        unit = "kg" if name == "net_buoyancy" else ("m" if name == "movable_mass_x" else "deg")
        conv = (lambda z: z) if unit != "deg" else math.degrees
        raise TrimInfeasibleError(
            f"{what} needs {name} = {conv(value):.4g} {unit}, outside the actuator range "
            f"[{conv(lo):.4g}, {conv(hi):.4g}] {unit}"
        )


def describe_controls(model: GliderModel, controls: dict[str, float]) -> str:
    """Human-readable controls (angles in degrees)."""
    parts = []
    for name, value in controls.items():
        if name in ("roll_mass_angle", "elevator", "rudder"):
            parts.append(f"{name} = {math.degrees(value):.3g} deg")
        else:
            parts.append(f"{name} = {value:.4g} {'kg' if name == 'net_buoyancy' else 'm'}")
    return ", ".join(parts)


def controls_dict(model: GliderModel, u: np.ndarray) -> dict[str, float]:
    return {name: float(u[i]) for i, name in enumerate(model.input_names)}


def check_controls(model: GliderModel, controls: dict[str, float | None], p: np.ndarray) -> dict[str, float]:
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
                f"(inputs: {list(model.input_names)}), got {describe_controls(model, {name: value})}"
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
        w0 = np.asarray(w0, dtype=float)
        start = np.empty(6 + len(self.u_ref))
        start[0] = self.speed if self.inverse else w0[0]
        start[1:6] = w0[1:6]
        start[6:] = self.u_ref
        free = self.free_index
        start[free] = w0[free]
        return start

    @functools.cached_property
    def free_index(self) -> np.ndarray:
        """``free_vars`` as an index array (read-only)."""
        index = np.array(self.free_vars, dtype=np.intp)
        index.flags.writeable = False
        return index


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
    return _cached(
        model,
        "glide_requests",
        p,
        (flight_path_angle, speed, net_buoyancy, movable_mass_x, elevator),
        (free,),
        lambda: _resolve_glide_request(
            model, p, flight_path_angle, speed, net_buoyancy, movable_mass_x, elevator, free
        ),
    )


REQUEST_CACHE_SIZE = 1024  # accepted requests kept per model and kind (then the cache starts afresh)


def _cached(model: GliderModel, name: str, p: np.ndarray, numbers: tuple, extra: tuple, resolve: Callable[[], Any]):
    """``resolve()`` cached in ``model.cache[name]`` by the bytes of p, the ``numbers`` of the request
    (as floats; None kept) and the hashable ``extra``; not cached when the numbers are not
    numbers (``resolve``'s checks say what is wrong)."""
    try:
        key = (p.tobytes(), *(None if v is None else float(v) for v in numbers), *extra)
        hash(key)
    except (TypeError, ValueError):
        return resolve()
    cache = model.cache.setdefault(name, {})
    request = cache.get(key)
    if request is None:
        request = resolve()
        if len(cache) > REQUEST_CACHE_SIZE:
            cache.clear()
        cache[key] = request
    return request


def _resolve_glide_request(
    model: GliderModel, p: np.ndarray, flight_path_angle, speed, net_buoyancy, movable_mass_x, elevator, free
) -> GlideRequest:
    """:func:`glide_request` without the cache."""
    given = check_controls(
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
    clash = sorted(free_set & set(given))
    if clash:
        raise ModelError(
            f"{clash} both given and listed in free: an inverse glide solves for its free controls, so give "
            "each control either as a value (held) or in free"
        )
    if len(free_set) < 2:
        open_controls = [n for n in pitch_controls if n not in given]
        raise TrimInfeasibleError(
            f"an inverse glide with flight path and speed given needs two free controls of {pitch_controls}, "
            f"got {sorted(free_set)} with {sorted(given)} held: hold fewer controls"
            + (f", or free two others (free={tuple(open_controls[:2])})" if len(open_controls) >= 2 else "")
        )
    held = dict(given)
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


PITCH_CONTROLS = ("net_buoyancy", "movable_mass_x", "elevator")

GLIDE_QUANTITIES = ("flight_path_angle", "speed", "pitch")


NAIVE_ALPHA = math.radians(2.0)  # [rad] angle of attack of the small-angle starts of inverse trims


@dataclass(frozen=True)
class InverseSpiralRequest:
    """A checked inverse spiral request: the held controls by name, the free ones, the turn input
    and its index, the targets the acceptance test re-checks, and the kernel inputs of the direct
    solve from a small-angle glide at the held controls (None unless the net buoyancy is held)."""

    held: Mapping[str, float]
    free: frozenset[str]
    turn_input: str
    k_turn: int
    targets: Mapping[str, float]
    direct: DirectInputs | None


def inverse_spiral_request(
    model: GliderModel,
    p: np.ndarray,
    given: dict[str, float],
    flight_path_angle,
    turn_radius,
    yaw_rate,
    speed,
    direction: int,
) -> InverseSpiralRequest:
    """Check an inverse spiral request (arguments as :func:`solve_steady_spiral`, the controls
    checked) and prepare it; accepted requests are cached per model (repeated trims skip this)."""
    return _cached(
        model,
        "inverse_spiral_requests",
        p,
        (flight_path_angle, turn_radius, yaw_rate, speed),
        (direction, *sorted(given.items())),
        lambda: _resolve_inverse_request(model, p, given, flight_path_angle, turn_radius, yaw_rate, speed, direction),
    )


def _resolve_inverse_request(
    model: GliderModel,
    p: np.ndarray,
    given: dict[str, float],
    flight_path_angle,
    turn_radius,
    yaw_rate,
    speed,
    direction: int,
) -> InverseSpiralRequest:
    """:func:`inverse_spiral_request` without the cache."""
    if flight_path_angle is None:
        raise TrimInfeasibleError("an inverse spiral needs flight_path_angle with turn_radius/yaw_rate")
    if not 0 < abs(flight_path_angle) < math.radians(85):  # (also NaN)
        raise TrimInfeasibleError(
            f"flight-path angle must be nonzero but below 85 deg in magnitude (a buoyancy glider has no level "
            f"steady flight), got {math.degrees(flight_path_angle):.3g} deg"
        )
    if turn_radius is not None and not (turn_radius > 0 and math.isfinite(turn_radius)):
        raise TrimInfeasibleError(f"turn_radius must be positive and finite [m], got {turn_radius}")
    if yaw_rate is not None and not 0 < abs(yaw_rate) <= YAW_RATE_MAX:
        raise TrimInfeasibleError(f"yaw_rate magnitude must be in (0, {YAW_RATE_MAX}] rad/s, got {yaw_rate}")
    turn_input = next((n for n in ("roll_mass_angle", "rudder") if n in model.input_names), None)
    if turn_input is None:
        raise TrimInfeasibleError(f"vehicle '{model.vehicle.name}' has no roll mass or rudder to turn with")
    pitch_input = next(n for n in ("movable_mass_x", "elevator", "net_buoyancy") if n in model.input_names)
    free = frozenset({turn_input, pitch_input} | ({"net_buoyancy"} if speed is not None else set()))
    clash = sorted(set(given) & free)
    if clash:
        raise TrimInfeasibleError(
            f"an inverse spiral solves for {sorted(free)}; do not also give {clash} (hold other controls, "
            "or give speed to free the net buoyancy)"
        )
    held = {k: v for k, v in given.items() if k not in free}
    k_turn = model.input_index(turn_input)
    targets = {"flight_path_angle": flight_path_angle}
    targets.update(
        {
            k: v
            for k, v in (
                ("turn_radius", turn_radius),
                ("speed", speed),
                ("yaw_rate", None if yaw_rate is None else direction * abs(yaw_rate)),
            )
            if v is not None
        }
    )
    direct = None
    if "net_buoyancy" in held:
        u_held = model.input_vector(**held)
        alpha = math.copysign(NAIVE_ALPHA, -flight_path_angle)
        start = np.concatenate(
            [[parameter_context(model, p).reference_speed, alpha, 0, 0, flight_path_angle + alpha, 0], u_held]
        )
        direct = direct_inputs(
            model,
            start,
            {6 + i: u_held[i] for i, n in enumerate(model.input_names) if n not in free},
            k_turn,
            flight_path_angle,
            turn_radius,
            yaw_rate,
            direction,
            p,
        )
    return InverseSpiralRequest(MappingProxyType(held), free, turn_input, k_turn, MappingProxyType(targets), direct)


@dataclass(frozen=True)
class DirectInputs:
    """The kernel call of a direct inverse spiral (:func:`direct_inputs`): start w0, ``fixed``,
    the kernel's selection (:func:`inverse_plan`), the turn input's index and the turn direction."""

    w0: np.ndarray
    fixed: np.ndarray
    plan: tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...]]
    k_turn: int
    direction: int


def direct_inputs(
    model: GliderModel,
    w_start: np.ndarray,
    fixed_base: dict[int, float],
    k_turn: int,
    flight_path_angle: float,
    turn_radius: float | None,
    yaw_rate: float | None,
    direction: int,
    p: np.ndarray,
) -> DirectInputs:
    """The inverse spiral's kernel inputs from w_start (the glide, or a small-angle glide at the
    held controls ``fixed_base``) with the requested turn rate (see :func:`direct_inverse_spiral`)."""
    w_start = np.asarray(w_start, float)
    rate = (
        direction * abs(yaw_rate)
        if yaw_rate is not None
        else direction * w_start[0] * math.cos(flight_path_angle) / turn_radius
    )
    fixed = {**fixed_base, **({5: rate} if yaw_rate is not None else {})}
    plan = inverse_plan(len(w_start), tuple(sorted(fixed)), k_turn, turn_radius is not None)
    w0 = pinned(w_start, {**fixed, 5: rate})
    fixed_vector = np.concatenate(
        [p, (w0[0], turn_radius or 0.0, float(direction), math.sin(flight_path_angle)), w_start]
    )
    w0.flags.writeable = fixed_vector.flags.writeable = False  # (shared by the cached request)
    return DirectInputs(w0, fixed_vector, plan, k_turn, direction)


@functools.lru_cache(maxsize=64)
def inverse_plan(n_w: int, fixed: tuple[int, ...], k_turn: int, radius: bool):
    """The selection of a direct inverse spiral's kernel: the unknowns (the entries of w not
    ``fixed``) and rows of the spiral (the radius row with a radius), and the step problem's
    unknowns (it holds the held controls and speed, not the rate, and pins the turn input)."""
    held = [i for i in fixed if i != 5]
    free = tuple(i for i in range(n_w) if i not in fixed)
    step_free = tuple(i for i in range(n_w) if i not in held and i != 6 + k_turn)
    return free, SPIRAL_GAMMA_ROWS + ((RADIUS_ROW,) if radius else ()), step_free


@dataclass(frozen=True)
class GeneralGlideRequest:
    """A checked glide request off the classic forms: the glide equations ``rows`` (the force rows,
    all three or surge and heave without the moment balance, and sin gamma when given) solved for
    ``free_vars`` (alpha, speed and pitch unless given, then the free controls); ``unbalanced``:
    rows of F not imposed; the held input vector, the targets, the glide's sign (+1 dives), the
    start speed [m/s] and the given angle of the small-angle starts."""

    given: dict[str, float]
    rows: tuple[int, ...]
    unbalanced: tuple[int, ...]
    free_vars: tuple[int, ...]
    u_held: np.ndarray
    targets: dict[str, float]
    sign: float
    start_speed: float
    sin_gamma: float
    flight_path_angle: float | None
    pitch: float | None


def general_glide_request(
    model: GliderModel, p: np.ndarray, *, flight_path_angle, speed, pitch, given, free, moment_balance: bool
) -> GeneralGlideRequest:
    """Check a glide from any consistent set of targets (see :func:`solve_steady_glide`): unknown
    alpha, and speed and pitch unless given; the remaining unknowns are free controls (chosen in
    the order net buoyancy, sliding mass, elevator unless ``free`` names them); over- and
    under-specified requests say what to add or drop."""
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
    return GeneralGlideRequest(
        given,
        tuple(rows),
        unbalanced,
        tuple(free_vars),
        u_held,
        targets,
        sign,
        speed if speed is not None else parameter_context(model, p).reference_speed,
        0.0 if flight_path_angle is None else math.sin(flight_path_angle),
        flight_path_angle,
        pitch,
    )


def turn_direction(direction: int | None, yaw_rate: float | None) -> int:
    """The turn direction (+1 starboard, -1 port) of a spiral request: ``direction`` when given,
    else the sign of ``yaw_rate``, else +1; TrimInfeasibleError for any other value or when the two
    contradict each other (a yaw rate is never silently turned round)."""
    if direction is not None and direction not in (1, -1):
        raise TrimInfeasibleError(f"direction must be +1 (starboard) or -1 (port), got {direction}")
    if yaw_rate is None or not np.isfinite(yaw_rate) or yaw_rate == 0:
        return 1 if direction is None else direction
    sign = 1 if yaw_rate > 0 else -1
    if direction is not None and direction != sign:
        side = {1: "starboard", -1: "port"}
        raise TrimInfeasibleError(
            f"yaw_rate {yaw_rate:.6g} rad/s turns to {side[sign]} but direction={direction:+d} asks for "
            f"{side[direction]}: give one of them, or both with the same sign"
        )
    return sign
