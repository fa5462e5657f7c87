"""Flight-data series: loading CSV/NetCDF with named columns into SI, and the vertical speed
from the pressure record."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.arguments import float_array, path_argument
from glider_casadi.errors import CalibrationError

if TYPE_CHECKING:
    import xarray as xr

GRAVITY = 9.81  # [m/s^2] for pressure -> depth, as gliderflight
# CSV column suffixes and their factor to SI (pressure to Pa gauge, angles to rad)
UNIT_SUFFIXES = {
    "_s": 1.0,
    "_bar": 1e5,
    "_dbar": 1e4,
    "_pa": 1.0,
    "_rad": 1.0,
    "_deg": np.pi / 180,
    "_cc": 1.0,
    "_cm3": 1.0,
    "_kg_m3": 1.0,
    "_kg": 1.0,
    "_c": 1.0,
    "_degc": 1.0,
    "_m_s": 1.0,
}
SERIES = (
    "time",
    "pressure",
    "pitch",
    "buoyancy_drive",
    "net_buoyancy",
    "density",
    "temperature",
    "vertical_speed",
    "speed_through_water",
)


def vertical_speed_from_pressure(time: ArrayLike, pressure: ArrayLike, density: ArrayLike = 1004.0) -> np.ndarray:
    """Vertical speed [m/s, positive up] = -dP/dt / (rho g), dP/dt by the central secant
    (P[i+1] - P[i-1]) / (t[i+1] - t[i-1]) (one-sided at the ends; no further smoothing; the
    filter gliderflight uses), with P gauge pressure [Pa],
    time [s] and rho [kg/m^3] a constant (gliderflight uses its rho0) or per sample."""
    time, pressure = float_array(time, "time", CalibrationError), float_array(pressure, "pressure", CalibrationError)
    if time.shape != pressure.shape or time.ndim != 1 or time.size < 3:
        raise CalibrationError(
            f"time and pressure must be series of the same length >= 3, got {time.shape} and {pressure.shape}"
        )
    if np.any(np.diff(time) <= 0):
        raise CalibrationError("time must increase strictly (remove duplicate time stamps first)")
    rho = float_array(density, "density", CalibrationError)
    if not np.all(np.isfinite(rho) & (rho > 0) & (rho < 1e5)):
        raise CalibrationError(f"density must be positive and finite [kg/m^3], got {rho!r:.60}")
    if rho.shape not in ((), (1,), time.shape):
        raise CalibrationError(
            f"density must be a constant or one value per sample {time.shape}, got shape {rho.shape}"
        )
    return -np.gradient(pressure) / np.gradient(time) / (rho * GRAVITY)


def load_flight_data(path: str | Path, *, reference_density: float = 1004.0) -> xr.Dataset:
    """A flight record as an ``xarray.Dataset`` over ``time`` [s] in SI: ``pressure`` [Pa gauge],
    ``pitch`` [rad], ``buoyancy_drive`` [cm^3] or ``net_buoyancy`` [kg], ``density`` [kg/m^3],
    optionally ``temperature`` [deg C] and ``speed_through_water`` [m/s], and ``vertical_speed``
    [m/s, up] from the pressure (:func:`vertical_speed_from_pressure` with ``reference_density``)
    unless the file has it. CSV columns are named ``<series>_<unit>`` (e.g. ``pressure_bar``,
    ``pitch_rad``, ``buoyancy_drive_cc``, ``density_kg_m3``, ``time_s``); NetCDF variables are the
    series names in SI."""
    import xarray as xr

    path = path_argument(path, "flight data path", CalibrationError)
    if not path.exists():
        raise CalibrationError(f"flight data file {str(path)!r} does not exist")
    if path.suffix.lower() in (".nc", ".netcdf", ".h5"):
        try:
            ds = xr.load_dataset(path)
        except (OSError, ValueError) as exc:
            raise CalibrationError(f"{path.name} cannot be read as NetCDF: {exc}") from None
        if "time" not in ds.coords and "time" in ds:
            ds = ds.set_coords("time")
    elif path.suffix.lower() == ".csv":
        try:
            table = np.genfromtxt(path, delimiter=",", names=True)
        except (OSError, ValueError, IndexError, UnicodeDecodeError) as exc:  # (IndexError: an empty file)
            raise CalibrationError(
                f"{path.name} cannot be read as a CSV flight record: {exc or 'empty file'}"
            ) from None
        columns = table.dtype.names
        if columns is None:
            raise CalibrationError(f"{path.name}: no header row with column names")
        series = {}
        for column in columns:
            for suffix, factor in sorted(UNIT_SUFFIXES.items(), key=lambda kv: -len(kv[0])):
                name = column[: -len(suffix)]
                if column.lower().endswith(suffix) and name in SERIES:
                    series[name] = table[column] * factor
                    break
        if "time" not in series:
            raise CalibrationError(f"{path.name}: no time column (expected 'time_s'); columns {table.dtype.names}")
        time = series.pop("time")
        ds = xr.Dataset({k: ("time", v) for k, v in series.items()}, coords={"time": time})
    else:
        raise CalibrationError(f"flight data must be .csv or .nc, got {path.suffix!r}")
    missing = [n for n in ("pressure", "pitch", "density") if n not in ds]
    if missing:
        raise CalibrationError(f"{path.name}: missing series {missing} (have {list(ds.data_vars)})")
    if "vertical_speed" not in ds:
        ds["vertical_speed"] = (
            "time",
            vertical_speed_from_pressure(ds["time"].values, ds["pressure"].values, reference_density),
        )
        ds["vertical_speed"].attrs["filter"] = (
            f"-dP/dt / (rho g), central secant over two steps, rho = {reference_density} kg/m^3, g = {GRAVITY} m/s^2"
        )
    ds.attrs["source"] = str(path)
    return ds
