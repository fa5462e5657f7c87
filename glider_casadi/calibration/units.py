"""Units of flight-data series: the unit strings files use (NetCDF ``units`` attributes, CSV column
suffixes, Slocum sensor units) and their conversion to the loader's SI, or a refusal naming the
unit when it is not known (never a silent guess)."""

from __future__ import annotations

import math
import re

import numpy as np

from glider_casadi.errors import CalibrationError

# quantity -> {normalised unit: (factor, offset)} with SI = factor * value + offset
UNITS: dict[str, dict[str, tuple[float, float]]] = {
    "pressure": {"pa": (1.0, 0.0), "kpa": (1e3, 0.0), "bar": (1e5, 0.0), "dbar": (1e4, 0.0), "decibar": (1e4, 0.0)},
    "angle": {
        "rad": (1.0, 0.0),
        "radian": (1.0, 0.0),
        "radians": (1.0, 0.0),
        "deg": (math.pi / 180, 0.0),
        "degree": (math.pi / 180, 0.0),
        "degrees": (math.pi / 180, 0.0),
    },
    "volume_cc": {
        "cc": (1.0, 0.0),
        "cm3": (1.0, 0.0),
        "cm^3": (1.0, 0.0),
        "ml": (1.0, 0.0),
        "m3": (1e6, 0.0),
        "m^3": (1e6, 0.0),
        "l": (1e3, 0.0),
    },
    "density": {
        "kg/m3": (1.0, 0.0),
        "kg/m^3": (1.0, 0.0),
        "kgm-3": (1.0, 0.0),
        "g/cm3": (1e3, 0.0),
        "g/cm^3": (1e3, 0.0),
    },
    "temperature": {
        "degc": (1.0, 0.0),
        "celsius": (1.0, 0.0),
        "degree_celsius": (1.0, 0.0),
        "degrees_celsius": (1.0, 0.0),
        "c": (1.0, 0.0),
        "k": (1.0, -273.15),
        "kelvin": (1.0, -273.15),
    },
    "speed": {"m/s": (1.0, 0.0), "ms-1": (1.0, 0.0), "cm/s": (0.01, 0.0), "cms-1": (0.01, 0.0)},
    "length": {"m": (1.0, 0.0), "meter": (1.0, 0.0), "meters": (1.0, 0.0), "metre": (1.0, 0.0), "cm": (0.01, 0.0)},
    "mass": {"kg": (1.0, 0.0), "g": (1e-3, 0.0)},
    "time": {"s": (1.0, 0.0), "sec": (1.0, 0.0), "seconds": (1.0, 0.0), "timestamp": (1.0, 0.0)},
    "salinity": {"psu": (1.0, 0.0), "1": (1.0, 0.0), "pss-78": (1.0, 0.0), "1e-3": (1.0, 0.0), "0001": (1.0, 0.0)},
    "conductivity": {"s/m": (1.0, 0.0), "sm-1": (1.0, 0.0), "ms/cm": (0.1, 0.0), "mscm-1": (0.1, 0.0)},
    "latitude": {
        "degrees_north": (1.0, 0.0),
        "degree_north": (1.0, 0.0),
        "deg": (1.0, 0.0),
        "degrees": (1.0, 0.0),
        "lat": (1.0, 0.0),
    },
}
# the loader's series and their quantity
QUANTITY = {
    "pressure": "pressure",
    "pitch": "angle",
    "roll": "angle",
    "buoyancy_drive": "volume_cc",
    "net_buoyancy": "mass",
    "density": "density",
    "temperature": "temperature",
    "salinity": "salinity",
    "conductivity": "conductivity",
    "vertical_speed": "speed",
    "speed_through_water": "speed",
    "depth": "length",
    "time": "time",
    "latitude": "latitude",
}
SI_UNITS = {
    "pressure": "Pa",
    "angle": "rad",
    "volume_cc": "cm^3",
    "density": "kg/m^3",
    "temperature": "degC",
    "speed": "m/s",
    "length": "m",
    "mass": "kg",
    "time": "s",
    "salinity": "PSU",
    "conductivity": "S/m",
    "latitude": "degrees_north",
}


def _normalise(unit: str) -> str:
    u = unit.strip().lower().replace("°", "deg").replace(" ", "").replace("**", "^").replace(".", "")
    return {"degreesc": "degc", "deg_c": "degc", "degreec": "degc"}.get(u, u)


def to_si(values, unit: str | None, series: str, where: str) -> np.ndarray:
    """``values`` of ``series`` in ``unit`` converted to the loader's SI (see SI_UNITS), or a
    CalibrationError naming the unit and the accepted ones."""
    quantity = QUANTITY[series]
    table = UNITS[quantity]
    if unit is None:
        raise CalibrationError(
            f"{where}: the series {series!r} has no units attribute; give one of {sorted(table)} "
            f"({SI_UNITS[quantity]} is the loader's unit)"
        )
    key = _normalise(unit)
    if key not in table and quantity == "time" and re.match(r"^s(ec(ond)?s?)?since", key):
        key = "s"
    if key not in table:
        raise CalibrationError(f"{where}: unknown unit {unit!r} of {series!r} (a {quantity}); known: {sorted(table)}")
    factor, offset = table[key]
    return np.asarray(values, float) * factor + offset


def epoch_seconds(values, unit: str | None, where: str) -> np.ndarray:
    """Times in '<unit> since <date>' (CF) or plain seconds, as seconds since 1970-01-01."""
    values = np.asarray(values)
    if np.issubdtype(values.dtype, np.datetime64):
        return (values - np.datetime64("1970-01-01T00:00:00")) / np.timedelta64(1, "s")
    if unit is None:
        raise CalibrationError(f"{where}: the time series has no units attribute (e.g. 'seconds since 1970-01-01')")
    match = re.match(r"^\s*(seconds?|s|minutes?|hours?|days?)\s+since\s+(.+?)\s*$", unit, re.IGNORECASE)
    if not match:
        return to_si(values, unit, "time", where)
    scale = {
        "s": 1.0,
        "second": 1.0,
        "seconds": 1.0,
        "minute": 60.0,
        "minutes": 60.0,
        "hour": 3600.0,
        "hours": 3600.0,
        "day": 86400.0,
        "days": 86400.0,
    }[match.group(1).lower()]
    text = match.group(2).replace(" ", "T", 1).rstrip("Z").split("+")[0]
    parts = re.match(r"^(\d{1,4})-(\d{1,2})-(\d{1,2})(?:T(\d{1,2}):(\d{1,2}):?(\d{1,2}(?:\.\d*)?)?)?", text)
    if not parts:
        raise CalibrationError(f"{where}: cannot read the time reference of {unit!r}")
    y, mo, d, h, mi, s = parts.groups()
    iso = f"{int(y):04d}-{int(mo):02d}-{int(d):02d}T{int(h or 0):02d}:{int(mi or 0):02d}:00"
    base = (np.datetime64(iso) - np.datetime64("1970-01-01T00:00:00")) / np.timedelta64(1, "s") + float(s or 0)
    return np.asarray(values, float) * scale + base


def gravity_from_latitude(latitude_deg) -> float:
    """Normal gravity [m/s^2] at the sea surface at a latitude [deg] (the 1980 international
    gravity formula, Moritz 1980): 9.780327 (1 + 0.0053024 sin^2 phi - 0.0000058 sin^2 2 phi)."""
    phi = math.radians(float(latitude_deg))
    return 9.780327 * (1 + 0.0053024 * math.sin(phi) ** 2 - 0.0000058 * math.sin(2 * phi) ** 2)
