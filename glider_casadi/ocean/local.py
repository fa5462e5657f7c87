"""The vehicle in local water: the parameter vector at a density, pressure and temperature, the
local net buoyancy of a ballast setting, and the ballast that gives a local net buoyancy."""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.buoyancy import given_net_buoyancy
from glider_casadi.dynamics import GliderModel, mass_properties
from glider_casadi.errors import ModelError
from glider_casadi.parameters import with_parameters

SEA_PARAMETERS = ("water_density", "sea.pressure", "sea.temperature")


def with_sea(
    model: GliderModel,
    p: np.ndarray | None = None,
    *,
    density: float | None = None,
    pressure: float | None = None,
    temperature: float | None = None,
) -> np.ndarray:
    """Copy of ``p`` (default the model's) in other water: ``density`` [kg/m^3] (the
    ``water_density`` entry: forces, added mass, buoyancy), gauge ``pressure`` [Pa] and
    ``temperature`` [deg C] (``sea.*``: the hull's compression and expansion); None keeps the
    entry. The ballast stays stated at ``reference_density``."""
    p = np.array(model.check_p(p), float)
    for name, value, lo, hi, unit in (
        ("water_density", density, 900.0, 1100.0, "kg/m^3"),
        ("sea.pressure", pressure, -1e5, 1.2e8, "Pa"),
        ("sea.temperature", temperature, -5.0, 40.0, "deg C"),
    ):
        if value is None:
            continue
        value = float(value)
        if not (math.isfinite(value) and lo <= value <= hi):
            raise ModelError(f"{name} must be in [{lo:g}, {hi:g}] [{unit}], got {value!r}")
        p[model.param_index(name)] = value
    return p


def _local_function(model: GliderModel) -> ca.Function:
    """(m0, u, p) -> local net buoyancy m - rho V [kg] of ballast setting m0 (other inputs u)."""
    key = "local_net_buoyancy"
    if key not in model.shared:
        p = ca.SX.sym("p", len(model.param_names))
        u = ca.SX.sym("u", len(model.input_names))
        vsym = with_parameters(model.vehicle, p)
        names = model.input_names
        get = {n: u[i] for i, n in enumerate(names)}
        props = mass_properties(vsym, get["net_buoyancy"], get.get("movable_mass_x"), get.get("roll_mass_angle", 0.0))
        local = props.mass - vsym.water_density * props.displaced_volume
        model.shared[key] = ca.Function(key, [u, p], [local], ["u", "p"], ["m0_local"])
    return model.shared[key]


def local_net_buoyancy(model: GliderModel, u: Any = None, p: Any = None) -> float:
    """Net buoyancy [kg, heavy positive] in the water of ``p`` (density, pressure, temperature)
    of the inputs ``u`` (default nominal; or a TrimPoint, with its p): m - rho V, where the input
    ``net_buoyancy`` is the ballast setting at the reference state."""
    if hasattr(u, "u") and hasattr(u, "p"):
        u, p = u.u, (u.p if p is None else p)
    u = model.input_vector() if u is None else np.asarray(u, float)
    return float(_local_function(model)(u, model.check_p(p)))


def ballast_for(model: GliderModel, net_buoyancy: float, p: Any = None, u: Any = None) -> float:
    """The ballast setting (the ``net_buoyancy`` input, at the reference state) whose local net
    buoyancy in the water of ``p`` is ``net_buoyancy`` [kg] (the local net buoyancy is affine in
    the setting: solved exactly from two evaluations)."""
    p = model.check_p(p)
    u = model.input_vector() if u is None else np.array(u, float)
    i = model.input_index("net_buoyancy")
    f = _local_function(model)
    u0, u1 = u.copy(), u.copy()
    u0[i], u1[i] = 0.0, 1.0
    a, b = float(f(u0, p)), float(f(u1, p))
    return (float(net_buoyancy) - a) / (b - a)


def _water_number(name: str, value: Any, unit: str) -> float | None:
    """A water argument of a trim as a float (None stays None), or a ModelError naming it."""
    if value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not math.isfinite(number) or isinstance(value, (bool, str)):
        raise ModelError(f"{name} must be a number (finite) [{unit}], got {value!r}")
    return number


def trim_water(
    model: GliderModel,
    p: np.ndarray,
    net_buoyancy: float | None,
    buoyancy_drive: float | None,
    *,
    ocean: Any = None,
    depth: float | None = None,
    density: float | None = None,
    pressure: float | None = None,
    temperature: float | None = None,
) -> tuple[np.ndarray, float | None]:
    """The water of a trim request and its ballast: ``p`` at ``depth`` [m] of the ``ocean``
    profile and/or at the given density, pressure, temperature (explicit values win), and the
    ``net_buoyancy`` input: the given ballast setting [kg], or that of the engine volume
    ``buoyancy_drive`` [cm^3], whose local net buoyancy is the ``[buoyancy]`` model's in that
    water."""
    depth, density, pressure, temperature = (
        _water_number(name, value, unit)
        for name, value, unit in (
            ("depth", depth, "m"),
            ("density", density, "kg/m^3"),
            ("pressure", pressure, "Pa"),
            ("temperature", temperature, "deg C"),
        )
    )
    if (ocean is None) != (depth is None):
        raise ModelError(
            f"give ocean (a profile) and depth [m] together, got ocean={type(ocean).__name__} and depth={depth!r}"
        )
    if ocean is not None:
        p = ocean.parameters(model, depth, p)
    p = with_sea(model, p, density=density, pressure=pressure, temperature=temperature)
    if buoyancy_drive is None:
        given_net_buoyancy(model, p, net_buoyancy, None, 0.0, None)
        return p, net_buoyancy
    local = given_net_buoyancy(
        model, p, net_buoyancy, buoyancy_drive, model.value("sea.pressure", p), model.value("sea.temperature", p)
    )
    assert local is not None
    return p, ballast_for(model, local, p)


__all__ = ["SEA_PARAMETERS", "ballast_for", "local_net_buoyancy", "trim_water", "with_sea"]
