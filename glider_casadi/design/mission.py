"""Mission points of a design optimisation and their smooth (CasADi) constraint expressions.

A mission point is a steady motion (``"glide"`` or ``"spiral"``) given by targets (flight-path
angle [rad], speed [m/s]) and held controls (by input name, SI units); its free controls (net
buoyancy and a pitch input unless given, plus ``"free"``) are unknowns of the design NLP, and
its trim equations F = 0 are equality constraints there.

Stability is smooth through the Routh-Hurwitz conditions: max Re(eig A) <= -sigma holds iff
every entry of the first column of the Routh array of det(s I - (A + sigma I)) is positive
(A the reduced 8-state Jacobian; for a glide its longitudinal and lateral 4x4 blocks, which
decouple exactly). G_H and G_V are the margins of :func:`glider_casadi.stability_margins` as
expressions of the total derivatives dF/dnu.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca

from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import ModelError
from glider_casadi.trim import SPEED_BOUNDS, steady_state

POINT_KEYS = ("kind", "weight", "free", "flight_path_angle", "speed", "name")
TARGETS = ("flight_path_angle", "speed")
LONGITUDINAL_STATES = (6, 8, 10, 4)  # u, w, q, theta in the 12-state vector
LATERAL_STATES = (7, 9, 11, 3)  # v, p, r, phi
REDUCED_STATES = (6, 7, 8, 9, 10, 11, 3, 4)
ANGLE_KEYS = ("flight_path_angle", "roll_mass_angle", "elevator", "rudder")  # [rad]; *_deg in files


@dataclass(frozen=True)
class MissionPoint:
    """One operating point of a mission: kind, weight [-], targets and held controls [SI],
    free controls (unknowns of the NLP), and a name for reports."""

    kind: str
    weight: float
    targets: dict[str, float]
    held: dict[str, float]
    free: tuple[str, ...]
    name: str = ""
    raw: dict = field(default_factory=dict)

    def describe(self) -> str:
        parts = [
            f"{k} {math.degrees(v):.4g} deg" if k in ANGLE_KEYS else f"{k} {v:.4g}"
            for k, v in {**self.targets, **self.held}.items()
        ]
        return f"{self.kind} ({', '.join(parts)})"


def parse_mission(model: GliderModel, mission: Sequence[Mapping[str, Any]]) -> tuple[MissionPoint, ...]:
    """Checked mission points from a list of dicts (see :func:`glider_casadi.optimize_design`)."""
    if not isinstance(mission, (list, tuple)) or not mission:
        raise ModelError(f"mission must be a non-empty list of operating points (dicts), got {mission!r}")
    points = []
    for k, spec in enumerate(mission):
        if not isinstance(spec, dict):
            raise ModelError(
                f"mission point {k} must be a dict such as {{'kind': 'glide', 'flight_path_angle': "
                f"-0.44, 'net_buoyancy': 0.1}}, got {spec!r}"
            )
        unknown = [key for key in spec if key not in POINT_KEYS and key not in model.input_names]
        if unknown:
            raise ModelError(
                f"mission point {k}: unknown keys {unknown}; allowed: {list(POINT_KEYS)} and the "
                f"vehicle's inputs {list(model.input_names)}"
            )
        kind = spec.get("kind", "glide")
        if kind not in ("glide", "spiral"):
            raise ModelError(f"mission point {k}: kind must be 'glide' or 'spiral', got {kind!r}")
        weight = float(spec.get("weight", 1.0))
        if not (math.isfinite(weight) and weight >= 0):
            raise ModelError(f"mission point {k}: weight must be finite and >= 0, got {spec.get('weight')!r}")
        values = {}
        for key in TARGETS + model.input_names:
            if key in spec:
                value = float(spec[key])
                if not math.isfinite(value):
                    raise ModelError(f"mission point {k}: {key} must be finite, got {spec[key]!r}")
                values[key] = value
        targets = {n: values[n] for n in TARGETS if n in values}
        held = {n: values[n] for n in model.input_names if n in values}
        if "speed" in targets and not SPEED_BOUNDS[0] <= targets["speed"] <= SPEED_BOUNDS[1]:
            raise ModelError(f"mission point {k}: speed must be in {SPEED_BOUNDS} m/s, got {targets['speed']}")
        if kind == "glide":
            turning = [n for n in ("roll_mass_angle", "rudder") if held.get(n)]
            if turning:
                raise ModelError(
                    f"mission point {k}: a glide is wings-level, but {turning} are nonzero; use kind 'spiral'"
                )
        else:
            if not any(held.get(n) for n in ("roll_mass_angle", "rudder")):
                raise ModelError(f"mission point {k}: a spiral needs a nonzero roll_mass_angle or rudder")
        pitch = next((n for n in ("movable_mass_x", "elevator") if n in model.input_names), None)
        default_free = [n for n in ("net_buoyancy", pitch) if n is not None and n not in held]
        extra = [str(n) for n in spec.get("free", ())]
        bad = [n for n in extra if n not in model.input_names or n in held]
        if bad:
            raise ModelError(
                f"mission point {k}: free controls must be inputs of the vehicle that are not held, got {bad}"
            )
        free = tuple(dict.fromkeys(default_free + extra))
        unknowns = (0 if "speed" in targets else 1) + 2 + len(free) + (3 if kind == "spiral" else 0)
        equations = (6 if kind == "spiral" else 3) + ("flight_path_angle" in targets)
        if unknowns < equations:
            raise ModelError(
                f"mission point {k} is over-specified: {equations} trim equations, {unknowns} unknowns "
                f"(free controls {list(free)}); drop a target or hold fewer controls"
            )
        if "flight_path_angle" not in targets and "net_buoyancy" not in held and "speed" not in targets:
            raise ModelError(f"mission point {k}: give flight_path_angle, speed or net_buoyancy (the glide's size)")
        points.append(MissionPoint(kind, weight, targets, held, free, str(spec.get("name", f"point {k}")), dict(spec)))
    if sum(pt.weight for pt in points) <= 0:
        raise ModelError("mission weights must not all be zero")
    return tuple(points)


def _jacobian_functions(model: GliderModel):
    """(x, u, p) -> (df/dx, dF/dnu), built once per model."""
    key = "design_jacobians"
    if key not in model.cache:
        x = ca.SX.sym("x", 12)
        u = ca.SX.sym("u", len(model.input_names))
        p = ca.SX.sym("p", len(model.param_names))
        model.cache[key] = ca.Function(
            "design_jacobians", [x, u, p], [ca.jacobian(model.f(x, u, p), x), ca.jacobian(model.F(x, u, p), x[6:12])]
        )
    return model.cache[key]


def characteristic_polynomial(a: Any) -> list[Any]:
    """Coefficients [1, c1, ..., cn] of det(s I - A) (Faddeev-LeVerrier; symbolic or numeric)."""
    n = a.shape[0]
    coeffs: list[Any] = [1]
    m = ca.SX.zeros(n, n) if isinstance(a, ca.SX) else ca.MX.zeros(n, n) if isinstance(a, ca.MX) else ca.DM.zeros(n, n)
    for k in range(1, n + 1):
        m = a @ m + coeffs[-1] * ca.DM.eye(n)
        coeffs.append(-ca.trace(a @ m) / k)
    return coeffs


def routh_first_column(coeffs: Sequence[Any]) -> list[Any]:
    """First column of the Routh array of a polynomial (leading coefficient first); all entries
    positive iff every root has a negative real part (no zero pivots on the way)."""
    n = len(coeffs) - 1
    row0 = list(coeffs[0::2])
    row1 = list(coeffs[1::2])
    width = len(row0)
    row1 += [0] * (width - len(row1))
    column = [row0[0], row1[0]]
    prev, cur = row0, row1
    for _ in range(n - 1):
        nxt = [(cur[0] * prev[j + 1] - prev[0] * cur[j + 1]) / cur[0] for j in range(width - 1)] + [0]
        column.append(nxt[0])
        prev, cur = cur, nxt
    return column


def stability_conditions(model: GliderModel, kind: str, w: Any, p: Any, sigma: Any) -> Any:
    """Routh first-column entries [units of s^-k, normalised] that are all positive iff the
    reduced model's eigenvalues have real parts below -sigma [1/s] (a number, or a symbol: an
    NLP parameter)."""
    x = steady_state(*[w[i] for i in range(6)])
    a_full, _ = _jacobian_functions(model)(x, w[6:], p)
    blocks = (LONGITUDINAL_STATES, LATERAL_STATES) if kind == "glide" else (REDUCED_STATES,)
    out = []
    for states in blocks:
        a = a_full[list(states), list(states)] + sigma * ca.DM.eye(len(states))
        column = routh_first_column(characteristic_polynomial(a))
        # Routh entries have the units of polynomial coefficients; make them O(1) by the s-scale
        # of the block (|trace| per state), keeping their signs
        scale = ca.fabs(ca.trace(a)) / len(states) + 1e-9
        out += [entry / scale ** (k) for k, entry in enumerate(column)]
    return ca.vertcat(*out[1:])  # the leading 1 is not a condition


def margin_expressions(model: GliderModel, w: Any, p: Any) -> tuple[Any, Any]:
    """(G_H, G_V) [-] of a glide as expressions of the total derivatives dF/dnu (as in
    :func:`glider_casadi.stability_margins`)."""
    x = steady_state(*[w[i] for i in range(6)])
    _, d = _jacobian_functions(model)(x, w[6:], p)
    yv, yr, nv, nr = d[1, 1], d[1, 5], d[5, 1], d[5, 5]
    zw, zq, mw, mq = d[2, 2], d[2, 4], d[4, 2], d[4, 4]
    return 1 - nv * yr / (nr * yv), 1 - mw * zq / (mq * zw)


def load_mission(path: str | Path) -> list[dict]:
    """Mission points from a TOML file of ``[[point]]`` tables (kind, weight, free, targets and
    controls in SI; angles as ``<name>_deg`` in degrees or ``<name>`` in rad)."""
    import tomllib

    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ModelError(f"mission file {path}: {exc}") from None
    points = data.get("point")
    if not isinstance(points, list) or not points:
        raise ModelError(
            f'mission file {path} must hold [[point]] tables, e.g. kind = "glide", '
            f"flight_path_angle_deg = -25, net_buoyancy = 0.1"
        )
    out = []
    for table in points:
        point = {}
        for key, value in table.items():
            if key.endswith("_deg") and key[:-4] in ANGLE_KEYS:
                point[key[:-4]] = math.radians(float(value))
            else:
                point[key] = value
        out.append(point)
    return out


def parse_constraint(text: str) -> tuple:
    """``METRIC<=VALUE``, ``METRIC>=VALUE`` or either with ``@POINT`` (a mission index) as a
    constraint tuple of :func:`glider_casadi.optimize_design` (SI values)."""
    body, _, at = text.partition("@")
    for op in ("<=", ">="):
        if op in body:
            name, value = (s.strip() for s in body.split(op, 1))
            try:
                bound = float(value)
                index = int(at) if at else None
            except ValueError:
                break
            bounds = (None, bound) if op == "<=" else (bound, None)
            return (name, *bounds) if index is None else (name, *bounds, index)
    raise ModelError(
        f"--constraint takes METRIC<=VALUE or METRIC>=VALUE, optionally @POINT "
        f"(e.g. max_real_eigenvalue<=-0.01, turn_radius_magnitude<=25@2), got {text!r}"
    )
