"""Names, order and SI units of the model's states, inputs, outputs and actuator limits: the one
layout every module indexes by (states by Fossen's symbols ``N, E, D, phi, theta, psi, u, v, w,
p, q, r``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from glider_casadi.errors import ModelError
from glider_casadi.vehicle import INPUT_ORDER, Vehicle

STATE_NAMES = ("N", "E", "D", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")

# descriptive state names for other tools (Fossen's u, p clash with the usual input/parameter names)
STATE_LABELS = (
    "north",
    "east",
    "down",
    "roll",
    "pitch",
    "yaw",
    "surge_velocity",
    "sway_velocity",
    "heave_velocity",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
)

SYMBOL_OF_LABEL = dict(zip(STATE_LABELS, STATE_NAMES, strict=True))
LABEL_OF_SYMBOL = dict(zip(STATE_NAMES, STATE_LABELS, strict=True))


def state_symbol(name: str, error: type[Exception] = ModelError) -> str:
    """Fossen's symbol of a state given by either of its two labels: the symbol itself (``'u'``)
    or the descriptive name the exporters use (``'surge_velocity'``); ``error`` is raised for
    anything else, listing both vocabularies."""
    if not isinstance(name, str):
        raise error(f"state must be named by a string, got {type(name).__name__} {name!r:.40}")
    if name in LABEL_OF_SYMBOL:
        return name
    if name in SYMBOL_OF_LABEL:
        return SYMBOL_OF_LABEL[name]
    raise error(
        f"state must be one of the Fossen symbols {list(STATE_NAMES)} or their descriptive names "
        f"{list(STATE_LABELS)}, got {name!r}"
    )


STATE_UNITS = dict(
    zip(STATE_NAMES, ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"), strict=True)
)

OUTPUT_UNITS = {
    "speed": "m/s",
    "angle_of_attack": "rad",
    "sideslip": "rad",
    "flight_path_angle": "rad",
    "sink_rate": "m/s",
    "horizontal_speed": "m/s",
    "depth": "m",
    "turn_rate": "rad/s",
}

OUTPUT_NAMES = tuple(OUTPUT_UNITS)

# Euler angles stay inside the zyx chart (theta = +-90 deg is its singularity); surge forward
EULER_LIMIT = math.radians(85.0)

INPUT_UNITS = {
    "net_buoyancy": "kg",
    "movable_mass_x": "m",
    "roll_mass_angle": "rad",
    "elevator": "rad",
    "rudder": "rad",
}


def input_names(vehicle: Vehicle) -> tuple[str, ...]:
    """Inputs of the actuators this vehicle has, in the fixed order of ``INPUT_ORDER``.

    Flaps are inputs only with the geometry build-up: the K-coefficient model has no control
    derivatives, so an elevator or rudder there would have no effect.
    """
    movable = vehicle.mass.movable
    geometric = vehicle.coefficients is None
    present = {
        "net_buoyancy": True,
        "movable_mass_x": movable is not None and movable.can_slide,
        "roll_mass_angle": movable is not None and movable.can_roll,
        "elevator": geometric and vehicle.horizontal_tail is not None and vehicle.horizontal_tail.has_control,
        "rudder": geometric and vehicle.vertical_tail is not None and vehicle.vertical_tail.has_control,
    }
    return tuple(name for name in INPUT_ORDER if present[name])


LIMIT_PARAMETERS = {
    "net_buoyancy": ("mass.ballast.net_buoyancy_range[0]", "mass.ballast.net_buoyancy_range[1]"),
    "movable_mass_x": ("mass.movable.x_range[0]", "mass.movable.x_range[1]"),
    "roll_mass_angle": ("mass.movable.roll_angle_range[0]", "mass.movable.roll_angle_range[1]"),
    "elevator": ("horizontal_tail.control_max_deflection",),
    "rudder": ("vertical_tail.control_max_deflection",),
}


def input_limits(vehicle: Vehicle) -> dict[str, tuple[float, float]]:
    """Actuator ranges by input name [SI units, rad]."""
    mass = vehicle.mass
    lo, hi = mass.ballast.net_buoyancy_range
    limits = {"net_buoyancy": (lo, hi)}
    if mass.movable is not None:
        limits["movable_mass_x"] = (mass.movable.x_range[0], mass.movable.x_range[1])
        limits["roll_mass_angle"] = (mass.movable.roll_angle_range[0], mass.movable.roll_angle_range[1])
    for name, surf in (("elevator", vehicle.horizontal_tail), ("rudder", vehicle.vertical_tail)):
        if surf is not None:
            limits[name] = (-surf.control_max_deflection, surf.control_max_deflection)
    return {k: v for k, v in limits.items() if k in input_names(vehicle)}


@dataclass(frozen=True)
class ModelUnits:
    """SI units by name: ``state`` (Fossen symbols), ``input``, ``output`` and ``parameter``
    (dotted names); ``units[name]`` looks a name up in all four."""

    state: dict[str, str]
    input: dict[str, str]
    output: dict[str, str]
    parameter: dict[str, str]

    def __getitem__(self, name: str) -> str:
        for table in (self.state, self.input, self.output, self.parameter):
            if name in table:
                return table[name]
        raise ModelError(f"no unit for {name!r}: not a state, input, output or parameter of this model")


PARAMETER_ROLES = ("dynamics", "limit", "metadata")
