"""One registry of named quantities at a steady motion, shared by sweeps, the optimiser,
reports and the CLI.

A metric has a name, a unit and a description, and is either

* *smooth*: a CasADi expression of the steady-motion variables w = [V, alpha, beta, phi,
  theta, Omega, u] and the parameter vector p (one Function per set of names, built once per
  model and evaluated numerically from it; the optimiser uses the same expressions), or
* *linear*: evaluated numerically from a verified :class:`TrimPoint` through the exact
  linearisation (eigenvalues, stability margins, LQR gains); the built-in ones also evaluate a
  whole batch of trims at once (:mod:`glider_casadi.design.linear_metrics`).

Users add their own with :func:`register_metric`.
"""

from __future__ import annotations

import math
import re
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from glider_casadi import geometry
from glider_casadi.design import budget_metrics as budget
from glider_casadi.design import linear_metrics as lm
from glider_casadi.design.linear_metrics import TrimBatch
from glider_casadi.dynamics import INPUT_UNITS, GliderModel, synchronized
from glider_casadi.errors import GliderError, ModelError
from glider_casadi.frames import rot_zyx
from glider_casadi.io import udunits, unit_quotient
from glider_casadi.names import STATE_UNITS
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import TrimPoint, sink_rate_of, steady_state
from glider_casadi.vehicle import INPUT_ORDER

KINDS = ("glide", "spiral")
SURFACES = ("wing", "horizontal_tail", "vertical_tail")


@dataclass(frozen=True)
class PointSymbols:
    """Symbolic steady motion handed to smooth metric builders.

    model; w (6 + n_u) steady variables; x (12) state; u inputs; p parameters; vehicle: the
    model's vehicle with CasADi entries (geometry as expressions of p); sink [m/s] positive down.
    """

    model: GliderModel
    w: Any
    x: Any
    u: Any
    p: Any
    vehicle: Any
    sink: Any

    @property
    def speed(self) -> Any:
        return self.w[0]

    @property
    def horizontal_speed(self) -> Any:
        return ca.sqrt(ca.fmax(self.w[0] ** 2 - self.sink**2, 1e-12))

    def control(self, name: str) -> Any:
        """Input by name; 0 for actuators the vehicle does not have."""
        return self.u[self.model.input_names.index(name)] if name in self.model.input_names else 0.0


@dataclass(frozen=True)
class Metric:
    """A named quantity [unit]; exactly one of ``expression(PointSymbols) -> CasADi scalar`` and
    ``evaluate(model, trim) -> float`` is given; ``kinds`` lists the motions it is defined for;
    ``batch(TrimBatch) -> values (n,)``, optional beside ``evaluate``, computes the same values
    for many trims at once (NaN where ``evaluate`` is asked instead, for the value or the error).

    name: the registry name; description: one line for reports and ``glider-casadi metrics``.
    """

    name: str
    unit: str
    description: str
    expression: Callable[[PointSymbols], Any] | None = None
    evaluate: Callable[[GliderModel, TrimPoint], float] | None = None
    kinds: tuple[str, ...] = KINDS
    batch: Callable[[TrimBatch], np.ndarray] | None = None

    @property
    def smooth(self) -> bool:
        """A CasADi expression (usable by the optimiser), not a numeric evaluation."""
        return self.expression is not None


# names of a sweep's own Dataset variables and dimensions (a metric of that name would vanish)
RESERVED_NAMES = frozenset({"failure", "failure_message", "failure_kind", "chunk_done", "chunk"})

_REGISTRY: dict[str, Metric] = {}
_LOCK = threading.Lock()
_VERSION = [0]  # incremented when a metric is replaced: caches built from the registry key on it


def register_metric(
    name: str,
    unit: str,
    description: str,
    *,
    expression: Callable[[PointSymbols], Any] | None = None,
    evaluate: Callable[[GliderModel, TrimPoint], float] | None = None,
    kinds: tuple[str, ...] = KINDS,
    replace: bool = False,
    batch: Callable[[TrimBatch], np.ndarray] | None = None,
) -> Metric:
    """Add a metric to the registry (``expression`` for smooth CasADi metrics, ``evaluate`` for
    numeric ones); ``replace=True`` overrides an existing name, and every function cached from
    the registry (sweeps' metric functions, the optimiser's problems through
    :func:`registry_cache`) is rebuilt with the new definition on its next use.

    ``unit``: SI, written as products with at most one '/' and powers as ``^`` (``"m/s"``,
    ``"kg m^2"``, ``"1/s"``, ``"-"`` for dimensionless), so that sweep files carry it in
    UDUNITS-2 spelling. ``description``: one line for reports and ``glider-casadi metrics``;
    ``kinds``: the motions it is defined for (``'glide'``, ``'spiral'``).

    ``batch``: optional with ``evaluate``, the same quantity for a :class:`TrimBatch` of trims
    at once (an array of one value per trim; NaN entries are evaluated one by one)."""
    if not isinstance(name, str) or not name or name in RESERVED_NAMES or not name.isprintable() or "," in name:
        raise ModelError(
            f"metric name must be a printable string without commas and not one of the names a sweep's Dataset "
            f"uses itself {sorted(RESERVED_NAMES)}, got {name!r}"
        )
    if (expression is None) == (evaluate is None):
        raise ModelError(f"metric {name!r} needs exactly one of expression= or evaluate=")
    if batch is not None and evaluate is None:
        raise ModelError(f"metric {name!r}: batch= goes with evaluate= (the one-trim definition it speeds up)")
    if not kinds or any(k not in KINDS for k in kinds):
        raise ModelError(f"metric {name!r}: kinds must be among {KINDS}, got {kinds}")
    _check_unit(name, unit)
    metric = Metric(name, unit, description, expression, evaluate, tuple(kinds), batch)
    with _LOCK:
        if name in _REGISTRY:
            if not replace:
                raise ModelError(f"metric {name!r} is already registered (pass replace=True to override)")
            _VERSION[0] += 1  # (a new name changes no function built before: they name existing metrics)
        _REGISTRY[name] = metric
    return metric


def _check_unit(name: str, unit: str) -> None:
    try:
        udunits(unit)
    except (ValueError, AttributeError):
        raise ModelError(
            f"metric {name!r}: unit must be SI products with at most one '/' and powers as '^' "
            f"(e.g. 'm/s', 'kg m^2', '1/s', '-' for dimensionless), got {unit!r}"
        ) from None


def registry_state() -> tuple[tuple[str, int], ...]:
    """The registered metrics by name and identity (changes whenever a metric is (re)registered),
    so forked sweep workers can tell whether they inherited the current registry."""
    with _LOCK:
        return tuple((name, id(metric)) for name, metric in _REGISTRY.items())


def registry_version() -> int:
    """A number that changes whenever a registered metric is replaced."""
    with _LOCK:
        return _VERSION[0]


CacheT = TypeVar("CacheT", bound=dict)


def registry_cache(model: GliderModel, name: str, factory: Callable[[], CacheT] = dict) -> CacheT:  # type: ignore[assignment]
    """``model.cache[name]`` for functions built from the metric registry: a fresh
    ``factory()`` (a dict or OrderedDict) whenever the registry changed since the cache was filled,
    so a replaced metric is never evaluated from a stale function (sweeps' metric functions, the
    optimiser's design problems)."""
    version = registry_version()
    versions = model.cache.setdefault("registry_versions", {})
    cache = model.cache.get(name)
    if cache is None or versions.get(name) != version:
        cache = model.cache[name] = factory()
        versions[name] = version
    return cache


# ----------------------------------------------------------------------------- smooth metrics
def _flow_force(s: PointSymbols):
    """Hydrodynamic force (tau_hyd + Munk/Coriolis force) resolved along and across the velocity
    [N]: (drag, lift magnitude)."""
    tau, coriolis, _, _ = s.model.terms(s.x, s.u, s.p)
    force = tau[0:3] + coriolis[0:3]
    v_hat = s.x[6:9] / s.speed
    along = ca.dot(force, v_hat)
    lift = ca.sqrt(ca.fmax(ca.sumsqr(force - along * v_hat), 1e-30))
    return -along, lift


def _ground_speed(s: PointSymbols):
    """|R nu_1 + v_c| in the horizontal plane [m/s] (the current of p, a glide heading north)."""
    velocity = rot_zyx(s.x[3], s.x[4], s.x[5]) @ s.x[6:9]
    sea = s.vehicle.sea
    return ca.sqrt((velocity[0] + sea.current_north) ** 2 + (velocity[1] + sea.current_east) ** 2 + 1e-24)


def _surface_area(name: str):
    def area(s: PointSymbols):
        surf = getattr(s.vehicle, name)
        return geometry.reference_area(surf, name == "vertical_tail")

    return area


def _surface_aspect(name: str):
    def aspect(s: PointSymbols):
        surf = getattr(s.vehicle, name)
        return geometry.effective_aspect_ratio(surf, name == "vertical_tail")

    return aspect


def _tip_reynolds(name: str):
    def reynolds(s: PointSymbols):
        surf = getattr(s.vehicle, name)
        return s.speed * surf.root_chord * surf.taper / s.vehicle.kinematic_viscosity

    return reynolds


def _min_chord_reynolds(s: PointSymbols):
    surfaces = [getattr(s.vehicle, n) for n in SURFACES if getattr(s.model.vehicle, n) is not None]
    if not surfaces:
        return ca.SX(np.nan)
    tip = surfaces[0].root_chord * surfaces[0].taper
    for surf in surfaces[1:]:
        tip = ca.fmin(tip, surf.root_chord * surf.taper)
    return s.speed * tip / s.vehicle.kinematic_viscosity


def _min_chord(s: PointSymbols):
    surfaces = [getattr(s.vehicle, n) for n in SURFACES if getattr(s.model.vehicle, n) is not None]
    chord = surfaces[0].root_chord * surfaces[0].taper
    for surf in surfaces[1:]:
        chord = ca.fmin(chord, surf.root_chord * surf.taper)
    return chord


def _register_builtin() -> None:
    smooth = [
        ("speed", "m/s", "speed through the water |nu1|", lambda s: s.w[0]),
        ("alpha", "rad", "angle of attack", lambda s: s.w[1]),
        ("beta", "rad", "sideslip angle", lambda s: s.w[2]),
        ("phi", "rad", "roll angle", lambda s: s.w[3]),
        ("theta", "rad", "pitch angle", lambda s: s.w[4]),
        ("yaw_rate", "rad/s", "yaw rate about the vertical, positive turning to starboard", lambda s: s.w[5]),
        ("flight_path_angle", "rad", "flight-path angle, negative descending", lambda s: ca.asin(-s.sink / s.w[0])),
        ("sink_rate", "m/s", "depth rate, positive down", lambda s: s.sink),
        ("horizontal_speed", "m/s", "speed through the water in the horizontal plane", lambda s: s.horizontal_speed),
        (
            "lift_to_drag",
            "-",
            "hydrodynamic lift over drag (forces across/along the velocity, incl. Munk)",
            lambda s: (lambda d, lift: lift / d)(*_flow_force(s)),
        ),
        (
            "glide_ratio",
            "-",
            "horizontal distance per depth change, horizontal_speed / |sink_rate|",
            lambda s: s.horizontal_speed / ca.fabs(s.sink),
        ),
        (
            "min_chord_reynolds",
            "-",
            "smallest chord Reynolds number of the lifting surfaces (tip chord at the trim speed)",
            _min_chord_reynolds,
        ),
    ]
    for name, unit, desc, expr in smooth:
        register_metric(name, unit, desc, expression=expr)
    register_metric(
        "turn_radius",
        "m",
        "turn radius of the helix, signed: positive turning to starboard",
        expression=lambda s: s.horizontal_speed / s.w[5],
        kinds=("spiral",),
    )
    register_metric(
        "turn_radius_magnitude",
        "m",
        "turn radius of the helix |R|, either direction",
        expression=lambda s: s.horizontal_speed / ca.fabs(s.w[5]),
        kinds=("spiral",),
    )
    register_metric(
        "range_per_energy",
        "m/J",
        "horizontal distance per unit energy: horizontal_speed / mean_power, pumping |m0|/rho of "
        "volume against the pressure rho g z at the bottom of each dive of depth z (|m0| g z per half "
        "cycle, i.e. |m0| g |sink_rate| on average) at the pump efficiency, plus the hotel load "
        "(vehicle.energy; without it an ideal pump and no hotel load: glide_ratio / (|m0| g)); m0 the "
        "local net buoyancy m - rho V in the trim's water",
        expression=budget.range_per_energy,
    )
    register_metric(
        "mean_power",
        "W",
        "mean electric power: |m0| g |sink_rate| / pump_efficiency + hotel_power (vehicle.energy), m0 local",
        expression=budget.mean_power,
    )
    register_metric(
        "endurance",
        "s",
        "battery_energy / mean_power: time until the usable battery energy is spent (vehicle.energy)",
        expression=lambda s: budget.energy_model(s, "endurance").battery_energy / budget.mean_power(s),
    )
    register_metric(
        "mission_range",
        "m",
        "horizontal distance flown on the battery: endurance x horizontal_speed (vehicle.energy)",
        expression=lambda s: (
            budget.energy_model(s, "mission_range").battery_energy / budget.mean_power(s) * s.horizontal_speed
        ),
    )
    register_metric("min_chord", "m", "smallest chord of the lifting surfaces (a tip chord)", expression=_min_chord)
    for name, unit, desc, part in budget.MASS_METRICS:  # at the trim's ballast and internal-mass positions
        register_metric(name, unit, desc, expression=(lambda f: lambda s: f(budget.mass_properties_at(s)))(part))
    for name, unit, desc, expr in budget.LAYOUT_METRICS:
        register_metric(name, unit, desc, expression=expr)
    register_metric(
        "depth_per_turn",
        "m",
        "depth change per full turn, positive descending",
        expression=lambda s: 2 * math.pi * s.sink / ca.fabs(s.w[5]),
        kinds=("spiral",),
    )
    # --- currents (issue 25): the trim flies in the water of p, heading north (psi = 0), in the
    # uniform current sea.current_north/east of p; over ground its velocity adds the current
    register_metric(
        "ground_speed",
        "m/s",
        "horizontal speed over ground in the current of p (sea.current_north/east), the glide heading north",
        expression=lambda s: _ground_speed(s),
        kinds=("glide",),
    )
    register_metric(
        "range_over_ground",
        "-",
        "horizontal distance over ground per depth change in the current of p, ground_speed / |sink_rate| "
        "(times a dive's depth: its range over ground), the glide heading north",
        expression=lambda s: _ground_speed(s) / ca.fabs(s.sink),
        kinds=("glide",),
    )
    for name in INPUT_ORDER:
        register_metric(
            name, INPUT_UNITS[name], f"control input {name}", expression=(lambda n: lambda s: s.control(n))(name)
        )
    for surf in SURFACES:
        register_metric(f"{surf}.area", "m^2", f"{surf} reference planform area", expression=_surface_area(surf))
        register_metric(f"{surf}.aspect_ratio", "-", f"{surf} effective aspect ratio", expression=_surface_aspect(surf))
        register_metric(
            f"{surf}.tip_chord_reynolds",
            "-",
            f"{surf} tip-chord Reynolds number at the trim speed",
            expression=_tip_reynolds(surf),
        )
    linear = [
        (
            "max_real_eigenvalue",
            "1/s",
            "largest real part of the eigenvalues of the reduced 8-state model (negative: stable)",
            _max_real_eigenvalue,
            KINDS,
            lm.max_real_eigenvalue,
        ),
        (
            "slowest_mode_damping_ratio",
            "-",
            "damping ratio of the slowest mode (reduced model)",
            lambda m, t: _slowest(m, t)[0],
            KINDS,
            lm.slowest_mode_damping_ratio,
        ),
        (
            "slowest_mode_time_constant",
            "s",
            "time constant 1/|Re| of the slowest mode (reduced model)",
            lambda m, t: _slowest(m, t)[1],
            KINDS,
            lm.slowest_mode_time_constant,
        ),
        (
            "G_H",
            "-",
            "horizontal-plane (sway-yaw) stability margin 1 - N_v Y_r/(N_r Y_v)",
            lambda m, t: _margins(m, t).G_H,
            ("glide",),
            lm.horizontal_margin,
        ),
        (
            "G_V",
            "-",
            "vertical-plane (heave-pitch) stability margin 1 - M_w Z_q/(M_q Z_w)",
            lambda m, t: _margins(m, t).G_V,
            ("glide",),
            lm.vertical_margin,
        ),
        (
            "residual_norm",
            "-",
            "scaled force residual of the verified trim",
            lambda m, t: t.residual_norm,
            KINDS,
            lm.residual_norms,
        ),
    ]
    for name, unit, desc, fun, kinds, batch in linear:
        register_metric(name, unit, desc, evaluate=fun, kinds=kinds, batch=batch)


def _reduced(model: GliderModel, trim: TrimPoint):
    from glider_casadi.linearize import linearize

    return linearize(model, trim, "reduced", inputs=())


def _max_real_eigenvalue(model: GliderModel, trim: TrimPoint) -> float:
    return float(np.max(np.linalg.eigvals(_reduced(model, trim).A).real))


def _slowest(model: GliderModel, trim: TrimPoint) -> tuple[float, float]:
    eig = np.linalg.eigvals(_reduced(model, trim).A)
    eig = eig[np.abs(eig) > 1e-9]
    if eig.size == 0:
        raise ModelError("every eigenvalue of the reduced model is zero: no slowest mode")
    lam = eig[np.argmax(eig.real)]
    return float(-lam.real / abs(lam)), float(1 / abs(lam.real)) if lam.real != 0 else math.inf


def _margins(model: GliderModel, trim: TrimPoint):
    from glider_casadi.stability import stability_margins

    return stability_margins(model, trim)


_LQR_PATTERN = re.compile(r"^lqr_gain\[(\w+),(\w+)\]$")


def _lqr_metric(name: str) -> Metric | None:
    """``lqr_gain[INPUT,STATE]``: entry of the LQR gain (paper weights Q = I, R = I) of the
    longitudinal model with that input, at a glide [input unit per state unit]."""
    match = _LQR_PATTERN.match(name)
    if match is None:
        return None
    input_name, state = match.groups()

    def evaluate(model: GliderModel, trim: TrimPoint) -> float:
        from glider_casadi.linearize import linearize
        from glider_casadi.stability import design_lqr, paper_weights

        lin = linearize(model, trim, "longitudinal", inputs=(input_name,))
        design = design_lqr(lin, *paper_weights(lin))
        return float(design.K[0, lin.state_index(state)])

    if input_name not in INPUT_UNITS or state not in STATE_UNITS:
        raise ModelError(
            f"metric {name!r}: lqr_gain[INPUT,STATE] takes an input among {sorted(INPUT_UNITS)} and a state "
            f"among {list(STATE_UNITS)}"
        )
    return Metric(
        name,
        unit_quotient(INPUT_UNITS[input_name], STATE_UNITS[state]),
        f"LQR gain from {state} to {input_name} (longitudinal model, Q = I, R = 1)",
        evaluate=evaluate,
        kinds=("glide",),
    )


def get_metric(name: str) -> Metric:
    """The registered metric ``name`` (or a pattern metric ``lqr_gain[INPUT,STATE]``)."""
    with _LOCK:
        metric = _REGISTRY.get(name)
    if metric is None:
        metric = _lqr_metric(name)
    if metric is None:
        raise ModelError(f"unknown metric {name!r}; known: {', '.join(metric_names())} and lqr_gain[INPUT,STATE]")
    return metric


def metric_names() -> list[str]:
    """Names of every registered metric."""
    with _LOCK:
        return list(_REGISTRY)


def default_metrics(model: GliderModel, kind: str) -> tuple[str, ...]:
    """The metrics a sweep records unless told otherwise: every trim quantity and control of the
    vehicle, glide performance, surface sizes, the slowest mode and (glides) G_H, G_V."""
    out = [
        "speed",
        "alpha",
        "beta",
        "phi",
        "theta",
        "flight_path_angle",
        "yaw_rate",
        "sink_rate",
        "horizontal_speed",
        "lift_to_drag",
        "glide_ratio",
    ]
    if kind == "spiral":
        out += ["turn_radius", "depth_per_turn"]
    out += list(model.input_names)
    out += [f"{s}.{q}" for s in SURFACES if getattr(model.vehicle, s) is not None for q in ("area", "aspect_ratio")]
    out += [
        "min_chord_reynolds",
        "max_real_eigenvalue",
        "slowest_mode_damping_ratio",
        "slowest_mode_time_constant",
        "residual_norm",
    ]
    if kind == "glide":
        out += ["G_H", "G_V"]
    return tuple(out)


def resolve_metrics(model: GliderModel, kind: str, names: Sequence[str] | None) -> tuple[Metric, ...]:
    """Metrics by name, checked against the motion kind and the vehicle's surfaces and inputs."""
    names = default_metrics(model, kind) if names is None else tuple(names)
    if len(set(names)) != len(names):
        raise ModelError(f"metrics must not repeat, got {list(names)}")
    out = []
    for name in names:
        metric = get_metric(name)
        if kind not in metric.kinds:
            raise ModelError(f"metric {name!r} is defined for {metric.kinds} only, not for a {kind}")
        surface = name.split(".")[0]
        if surface in SURFACES and getattr(model.vehicle, surface) is None:
            raise ModelError(f"metric {name!r}: vehicle '{model.vehicle.name}' has no {surface}")
        out.append(metric)
    return tuple(out)


def _expression_of(name: str) -> Callable[[PointSymbols], Any]:
    """CasADi expression builder of the smooth metric ``name``."""
    expression = get_metric(name).expression
    if expression is None:
        raise ModelError(f"metric {name!r} is not smooth (it has no CasADi expression)")
    return expression


def smooth_metric_function(model: GliderModel, names: tuple[str, ...]) -> ca.Function:
    """``(w, p) -> values`` of the smooth metrics ``names``, built once per model, name set and
    version of the registry."""
    cache: dict[Any, Any] = registry_cache(model, "metric_functions")
    function = cache.get(names)
    if function is None:
        w = ca.SX.sym("w", 6 + len(model.input_names))
        p = ca.SX.sym("p", len(model.param_names))
        symbols = point_symbols(model, w, p)
        values = [ca.SX(_expression_of(n)(symbols)) for n in names]
        function = ca.Function("metrics", [w, p], [ca.vertcat(*values) if values else ca.SX(0, 1)])
        cache[names] = function
    return function


def point_symbols(model: GliderModel, w: Any, p: Any) -> PointSymbols:
    """Symbols of a steady motion w under parameters p (SX or MX), for metric expressions."""
    x = steady_state(*[w[i] for i in range(6)])
    vehicle = with_parameters(model.vehicle, p)
    return PointSymbols(model, w, x, w[6:], p, vehicle, sink_rate_of(x))


@synchronized
def evaluate_metrics(
    model: GliderModel, trims: list[TrimPoint], metrics: tuple[Metric, ...]
) -> tuple[np.ndarray, list[str]]:
    """Values (n_trims x n_metrics) of ``metrics`` at verified trims, and per trim the errors of
    metrics that could not be evaluated there (their values are NaN)."""
    out = np.full((len(trims), len(metrics)), np.nan)
    errors = [""] * len(trims)
    if not trims:
        return out, errors
    smooth = [i for i, m in enumerate(metrics) if m.smooth]
    if smooth:
        function = smooth_metric_function(model, tuple(metrics[i].name for i in smooth))
        w = np.array([np.concatenate([[t.speed, t.alpha, t.beta, t.phi, t.theta, t.yaw_rate], t.u]) for t in trims])
        p = np.array([t.p for t in trims])
        out[:, smooth] = np.array(function.map(len(trims))(w.T, p.T)).T
    batch = TrimBatch(model, trims)  # linearisations shared by the batched metrics
    caught = (GliderError, ValueError, ArithmeticError, np.linalg.LinAlgError)
    for i, metric in enumerate(metrics):
        if metric.smooth:
            continue
        evaluate = metric.evaluate
        if evaluate is None:
            raise ModelError(f"metric {metric.name!r} has neither an expression nor an evaluate function")
        one_by_one = list(range(len(trims)))
        if metric.batch is not None:
            try:
                with np.errstate(divide="ignore", invalid="ignore"):
                    column = np.asarray(metric.batch(batch), float).reshape(len(trims))
            except caught:
                column = np.full(len(trims), np.nan)
            out[:, i] = column
            one_by_one = np.flatnonzero(np.isnan(column)).tolist()  # the value or the reason, per trim
        for k in one_by_one:
            try:
                out[k, i] = evaluate(model, trims[k])
            except caught as exc:
                errors[k] += f"metric {metric.name}: {type(exc).__name__}: {exc}; "
    return out, errors


_register_builtin()
