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

import re
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from glider_casadi.design.linear_metrics import TrimBatch
from glider_casadi.dynamics import INPUT_UNITS, GliderModel, synchronized
from glider_casadi.errors import GliderError, ModelError
from glider_casadi.io import udunits, unit_quotient
from glider_casadi.names import STATE_UNITS
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import TrimPoint, sink_rate_of, steady_state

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
