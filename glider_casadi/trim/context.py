"""What the trim solvers read from one parameter vector: the cached :class:`ParameterContext`
(actuator ranges, limits, density, mass, hull length, the vehicle's description) and the
residual scale factors, numeric and symbolic."""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import casadi as ca
import numpy as np

from glider_casadi.dynamics import GliderModel


def scale_factors(speed, rho, mass, length) -> list:
    """Residual scale factors (floats or CasADi expressions): forces by 1/2 rho V^2 vol^(2/3)
    [N], moments by that times the hull length L [N m]; V floored at 0.05 m/s."""
    force = 0.5 * rho * ca.fmax(speed, 0.05) ** 2 * (mass / rho) ** (2 / 3)
    return [force] * 3 + [force * length] * 3


@dataclass(frozen=True)
class ParameterContext:
    """What the trim solvers read from one parameter vector on every call (cached per p):
    actuator ranges by name (``input_names`` order), max angle of attack [rad], density
    [kg/m^3], total mass [kg], hull length [m], reference speed [m/s], gravity [m/s^2]; the
    vehicle's description on first use."""

    model: GliderModel
    p: np.ndarray
    limits: Mapping[str, tuple[float, float]]
    max_alpha: float
    density: float
    mass: float
    length: float
    reference_speed: float
    gravity: float

    @functools.cached_property
    def lower_list(self) -> list[float]:
        """Lower actuator bounds in ``input_names`` order."""
        return [lo for lo, _ in self.limits.values()]

    @functools.cached_property
    def upper_list(self) -> list[float]:
        """Upper actuator bounds in ``input_names`` order."""
        return [hi for _, hi in self.limits.values()]

    @functools.cached_property
    def local_water(self) -> bool:
        """Whether the water of p is not the reference state its ballast setting is stated at
        (another density, or pressure/temperature that compress a ``[buoyancy]`` hull): the
        trim's local net buoyancy then differs from its ``net_buoyancy`` input."""
        names, values = self.model.param_names, self.p
        if self.density != values[names.index("reference_density")]:
            return True
        if "buoyancy.hull_volume" not in names:
            return False
        return bool(
            values[names.index("sea.pressure")] != 0.0
            or values[names.index("sea.temperature")] != values[names.index("buoyancy.reference_temperature")]
        )

    @functools.cached_property
    def vehicle_name(self) -> str:
        """``model.describe_vehicle(p)``."""
        return self.model.describe_vehicle(self.p)


def parameter_context(model: GliderModel, p: np.ndarray) -> ParameterContext:
    """The :class:`ParameterContext` of ``p`` (a checked parameter vector), cached per value."""
    cache = model.cache.setdefault("trim_context", {})
    key = p.tobytes()
    context = cache.get(key)
    if context is None:
        values = p.tolist()
        mass = values[model.param_index("mass.static_mass")]
        if "mass.movable.mass" in model.param_names:
            mass += values[model.param_index("mass.movable.mass")]
        context = ParameterContext(
            model,
            p.copy(),
            MappingProxyType(model.input_limits(p)),
            values[model.param_index("max_angle_of_attack")],
            values[model.param_index("water_density")],
            mass,
            values[model.param_index("hull.length")],
            values[model.param_index("reference_speed")],
            values[model.param_index("gravity")],
        )
        if len(cache) > 256:
            cache.clear()
        cache[key] = context
    return context


def residual_scales(model: GliderModel, speed: float, p: np.ndarray) -> np.ndarray:
    """Residual scale factors of :func:`scale_factors` at speed [m/s] under ``p``."""
    c = parameter_context(model, p)
    return np.array(scale_factors(float(speed), c.density, c.mass, c.length), dtype=float)


def scale_expression(model: GliderModel, speed, p) -> ca.SX:
    """:func:`residual_scales` as a CasADi expression of the speed and the symbolic p."""
    mass = p[model.param_index("mass.static_mass")]
    if "mass.movable.mass" in model.param_names:
        mass += p[model.param_index("mass.movable.mass")]
    return ca.vertcat(
        *scale_factors(speed, p[model.param_index("water_density")], mass, p[model.param_index("hull.length")])
    )
