"""Flight-data series: loading CSV, NetCDF (generic, Seaglider basestation per-dive, OceanGliders
OG1) and Slocum dbd/ebd records with named series into SI, and the vertical speed from the
pressure record (never across a dive boundary or a time gap)."""

from __future__ import annotations

import glob
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.arguments import choice_argument, float_array, path_argument, real_number
from glider_casadi.calibration.groups import time_gaps
from glider_casadi.calibration.readers import read_og1, read_seaglider, read_slocum
from glider_casadi.calibration.units import QUANTITY, SI_UNITS, gravity_from_latitude, to_si
from glider_casadi.errors import CalibrationError

if TYPE_CHECKING:
    import xarray as xr

GRAVITY = 9.81  # [m/s^2] for pressure -> depth when neither gravity nor a latitude is known (gliderflight's)
GRAVITY_RANGE = (0.1, 100.0)  # [m/s^2] accepted for a gravity argument
SERIES = (
    "time",
    "pressure",
    "pitch",
    "roll",
    "buoyancy_drive",
    "net_buoyancy",
    "density",
    "temperature",
    "salinity",
    "vertical_speed",
    "speed_through_water",
    "depth",
)
FORMATS = ("csv", "netcdf", "seaglider", "og1", "slocum")
SLOCUM_SUFFIXES = (".dbd", ".ebd", ".dcd", ".ecd", ".sbd", ".tbd", ".scd", ".tcd")
CSV_UNIT = {"kg_m3": "kg/m3", "m_s": "m/s", "cm_s": "cm/s", "s_m": "s/m", "ms_cm": "ms/cm", "g_cm3": "g/cm3"}


def vertical_speed_from_pressure(
    time: ArrayLike,
    pressure: ArrayLike,
    density: ArrayLike = 1004.0,
    gravity: float = GRAVITY,
    segments: ArrayLike | None = None,
) -> np.ndarray:
    """Vertical speed [m/s, positive up] = -dP/dt / (rho g), dP/dt by the central secant
    (P[i+1] - P[i-1]) / (t[i+1] - t[i-1]) (one-sided at the ends; no further smoothing; the
    filter gliderflight uses), with P gauge pressure [Pa], time [s], rho [kg/m^3] a constant or
    per sample and g [m/s^2]. ``segments``: a label per sample (dives); the secant never spans
    two segments nor a time gap (a step over 10 x the median), each piece is differenced on its
    own (a piece of fewer than 2 samples gets NaN).

    density: water density rho0 [kg/m^3] (default 1004); gravity: g [m/s^2] (default 9.81)."""
    time, pressure = float_array(time, "time", CalibrationError), float_array(pressure, "pressure", CalibrationError)
    if time.shape != pressure.shape or time.ndim != 1 or time.size < 3:
        raise CalibrationError(
            f"time and pressure must be series of the same length >= 3, got {time.shape} and {pressure.shape}"
        )
    if np.any(np.diff(time) <= 0):
        raise CalibrationError("time must increase strictly (remove duplicate time stamps first)")
    g = real_number(gravity, "gravity", CalibrationError, lower=GRAVITY_RANGE[0], upper=GRAVITY_RANGE[1], unit="m/s^2")
    rho = float_array(density, "density", CalibrationError)
    if not np.all(np.isfinite(rho) & (rho > 0) & (rho < 1e5)):
        raise CalibrationError(f"density must be positive and finite [kg/m^3], got {rho!r:.60}")
    if rho.shape not in ((), (1,), time.shape):
        raise CalibrationError(
            f"density must be a constant or one value per sample {time.shape}, got shape {rho.shape}"
        )
    start = time_gaps(time)
    if segments is not None:
        labels = np.asarray(segments)
        if labels.shape != time.shape:
            raise CalibrationError(f"segments must label the {time.size} samples, got shape {labels.shape}")
        start[1:] |= labels[1:] != labels[:-1]
    edges = [*np.nonzero(start)[0].tolist(), time.size]
    dpdt = np.full(time.size, np.nan)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b - a >= 2:
            dpdt[a:b] = np.gradient(pressure[a:b]) / np.gradient(time[a:b])  # the secant
    return -dpdt / (rho * g)


def _paths(source: Any) -> list[Path]:
    """One file, a list of files, or a glob pattern, as existing paths (sorted for a pattern)."""
    if isinstance(source, (str, Path)):
        text = str(source)
        if any(ch in text for ch in "*?[") and not Path(text).exists():
            found = sorted(glob.glob(text))
            if not found:
                raise CalibrationError(f"no flight data file matches {text!r}")
            return [Path(f) for f in found]
        items: Sequence[Any] = [source]
    elif isinstance(source, Sequence) and source:
        items = source
    else:
        raise CalibrationError(f"flight data must be a path, a list of paths or a glob pattern, got {source!r}")
    paths = [path_argument(p, "flight data path", CalibrationError) for p in items]
    for path in paths:
        if not path.exists():
            raise CalibrationError(f"flight data file {str(path)!r} does not exist")
    return paths


def _netcdf_names(path: Path) -> set[str]:
    """The variable names of a NetCDF file, or a CalibrationError when it is none."""
    import xarray as xr

    try:
        with xr.open_dataset(path, decode_times=False) as ds:
            return set(map(str, ds.variables))
    except (OSError, ValueError) as exc:
        raise CalibrationError(f"{path.name} cannot be read as NetCDF: {exc}") from None


def _detect(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in SLOCUM_SUFFIXES:
        return "slocum"
    if suffix in (".nc", ".netcdf", ".h5", ".cdf"):
        names = _netcdf_names(path)
        if "eng_pitchAng" in names:
            return "seaglider"
        if {"TIME", "PITCH"} <= names:
            return "og1"
        return "netcdf"
    raise CalibrationError(
        f"flight data must be .csv, .nc (generic, Seaglider basestation or OG1) or Slocum "
        f"{'/'.join(SLOCUM_SUFFIXES)}, got {path.suffix!r}"
    )


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    try:
        with warnings.catch_warnings():  # an empty file: numpy warns, then fails (the error says it)
            warnings.simplefilter("ignore", UserWarning)
            table = np.genfromtxt(path, delimiter=",", names=True)
    except (OSError, ValueError, IndexError, UnicodeDecodeError) as exc:  # (IndexError: an empty file)
        raise CalibrationError(f"{path.name} cannot be read as a CSV flight record: {exc or 'empty file'}") from None
    columns = table.dtype.names
    if columns is None:
        raise CalibrationError(f"{path.name}: no header row with column names")
    series: dict[str, np.ndarray] = {}
    for column in columns:
        if column == "dive":
            series["dive"] = np.asarray(table[column], float)
            continue
        name = max((s for s in SERIES if column.startswith(s + "_")), key=len, default=None)
        if name is None:
            continue  # not a series of the loader
        suffix = column[len(name) + 1 :].lower()
        series[name] = to_si(table[column], CSV_UNIT.get(suffix, suffix), name, f"{path.name}: column {column!r}")
    if "time" not in series:
        raise CalibrationError(f"{path.name}: no time column (expected 'time_s'); columns {columns}")
    return series


def _read_netcdf(path: Path) -> dict[str, np.ndarray]:
    """A generic NetCDF file: variables named as the series, each with a ``units`` attribute."""
    import xarray as xr

    from glider_casadi.calibration.units import epoch_seconds

    out: dict[str, np.ndarray] = {}
    with xr.open_dataset(path, decode_times=False) as ds:
        if "time" not in ds.variables:
            raise CalibrationError(f"{path.name}: no 'time' variable")
        out["time"] = epoch_seconds(ds["time"].values, ds["time"].attrs.get("units"), path.name)
        for name in SERIES:
            if name != "time" and name in ds.variables:
                units = ds[name].attrs.get("units")
                out[name] = to_si(ds[name].values, None if units is None else str(units), name, path.name)
        if "dive" in ds.variables:
            out["dive"] = np.asarray(ds["dive"].values, float)
    return out


RECORD_DENSITY_FORMATS = ("seaglider", "og1")  # the vertical speed in the record's own density by default
DEFAULT_REFERENCE_DENSITY = 1004.0  # [kg/m^3] of the other formats (gliderflight's rho0)


def _pressure_density(reference_density: float | None, kind: str, density: np.ndarray, where: str):
    """The rho of dP = rho g dz (a number or a series per sample) and its description."""
    if reference_density is not None:
        try:
            value = float(reference_density)
        except (TypeError, ValueError):
            value = float("nan")
        if not (np.isfinite(value) and 900.0 <= value <= 1100.0):
            raise CalibrationError(f"reference_density must be in [900, 1100] [kg/m^3], got {reference_density!r}")
        return value, f"rho = {value:g} kg/m^3"
    if kind not in RECORD_DENSITY_FORMATS:
        return DEFAULT_REFERENCE_DENSITY, f"rho = {DEFAULT_REFERENCE_DENSITY:g} kg/m^3"
    rho = np.asarray(density, float)
    ok = np.isfinite(rho) & (rho >= 900.0) & (rho <= 1100.0)
    if not ok.any():
        raise CalibrationError(
            f"{where}: no in-situ density in [900, 1100] kg/m^3 for the vertical speed; give reference_density"
        )
    return np.where(ok, rho, np.median(rho[ok])), "rho = the record's in-situ density per sample"


def load_flight_data(
    source: str | Path | Sequence[str | Path],
    *,
    reference_density: float | None = None,
    format: str | None = None,
    gravity: float | None = None,
    latitude: float | None = None,
    cache_dir: str | Path | None = None,
) -> xr.Dataset:
    """A flight record as an ``xarray.Dataset`` over ``time`` [s] in SI: ``pressure`` [Pa gauge],
    ``pitch`` [rad], ``buoyancy_drive`` [cm^3] or ``net_buoyancy`` [kg], ``density`` [kg/m^3],
    optionally ``temperature`` [deg C], ``salinity``, ``roll`` [rad], ``dive``,
    ``speed_through_water`` [m/s], and ``vertical_speed`` [m/s, up] from the pressure
    (:func:`vertical_speed_from_pressure`, per dive and time-gap piece) unless the file has it.

    ``reference_density`` [kg/m^3]: the rho of -dP/dt / (rho g) (and of depth -> pressure for a
    record with depth only). Default (None): for the ocean formats that carry the water
    ("seaglider", "og1") the record's own in-situ ``density`` series, sample by sample (where a
    sample's density is missing, the record's median), so the vertical speed is that of the
    hydrostatic dz = -dP / (rho g) in the water measured (within 0.2 % of TEOS-10's
    ``gsw.z_from_p``); for the others ("csv", "netcdf", "slocum") 1004 kg/m^3, gliderflight's
    rho0. A number is used as given for every format. A record with depth only converts it with
    one density (the given one, or the record's median) so the vertical speed is -dD/dt exactly.

    ``source``: a file, a list of files or a glob pattern (files concatenated in time). ``format``
    (default from the suffix and content): "csv" (columns ``<series>_<unit>``, e.g.
    ``pressure_dbar``, ``pitch_deg``, ``buoyancy_drive_cc``, ``density_kg_m3``, ``time_s``, and
    ``dive``), "netcdf" (variables named as the series, each with a ``units`` attribute),
    "seaglider" (basestation per-dive files), "og1" (OceanGliders OG1) or "slocum" (dbd/ebd via
    dbdreader; ``cache_dir`` for its sensor-list cache). Units are converted from the file's or
    refused when unknown. ``gravity`` [m/s^2] for pressure <-> depth: given, else from
    ``latitude`` [deg] or the file's latitude (1980 gravity formula), else 9.81. The Seaglider
    sg_cal_* constants that map onto p are attributes ``p.<dotted name>``
    (:func:`glider_casadi.calibration.readers.record_parameters`)."""
    import xarray as xr

    paths = _paths(source)
    if format is not None:
        choice_argument(format, FORMATS, "format", CalibrationError)
    if reference_density is not None:  # (the range of sea water, as the samples' density)
        reference_density = real_number(
            reference_density, "reference_density", CalibrationError, lower=900.0, upper=1100.0, unit="kg/m^3"
        )
    if gravity is not None:
        gravity = real_number(
            gravity, "gravity", CalibrationError, lower=GRAVITY_RANGE[0], upper=GRAVITY_RANGE[1], unit="m/s^2"
        )
    if latitude is not None:
        latitude = real_number(latitude, "latitude", CalibrationError, lower=-90.0, upper=90.0, unit="deg")
    if cache_dir is not None:
        cache_dir = path_argument(cache_dir, "cache_dir", CalibrationError)
    kinds = {path: format or _detect(path) for path in paths}
    if len(set(kinds.values())) > 1:
        raise CalibrationError(f"the files are of different formats: {sorted(set(kinds.values()))}")
    kind = next(iter(kinds.values()))
    if format in ("netcdf", "seaglider", "og1"):  # a forced NetCDF format: files that are none refused
        for path in paths:
            _netcdf_names(path)
    pieces: list[dict[str, np.ndarray]] = []
    attrs: dict[str, Any] = {}
    if kind == "slocum":
        series, attrs = read_slocum(paths, cache_dir)
        pieces.append(series)
    else:
        for path in paths:
            extra: dict[str, Any]
            if kind == "csv":
                series, extra = _read_csv(path), {}
            elif kind == "netcdf":
                series, extra = _read_netcdf(path), {}
            elif kind == "seaglider":
                series, extra = read_seaglider(path)
            else:
                series, extra = read_og1(path)
            pieces.append(series)
            for key, value in extra.items():
                attrs.setdefault(key, value)
    names = sorted(set().union(*pieces))
    for name in names:
        missing = [i for i, s in enumerate(pieces) if name not in s]
        if missing and name not in ("dive",):
            raise CalibrationError(
                f"series {name!r} is in some files but not in {[paths[i].name for i in missing][:3]}"
            )
    columns = {name: np.concatenate([s[name] for s in pieces if name in s]) for name in names}
    order = np.argsort(columns["time"], kind="stable")
    columns = {k: v[order] for k, v in columns.items()}
    keep = np.concatenate([[True], np.diff(columns["time"]) > 0])  # repeated time stamps: the first
    columns = {k: v[keep] for k, v in columns.items()}
    where = paths[0].name if len(paths) == 1 else f"{len(paths)} files ({paths[0].name} ...)"
    lat = latitude if latitude is not None else attrs.get("latitude")
    g = float(gravity) if gravity is not None else (gravity_from_latitude(lat) if lat is not None else GRAVITY)
    absent = [n for n in ("pitch", "density") if n not in columns]
    if "pressure" not in columns and "depth" not in columns:
        absent.insert(0, "pressure")
    if absent:
        raise CalibrationError(f"{where}: missing series {absent} (have {sorted(columns)})")
    rho, rho_text = _pressure_density(reference_density, kind, columns["density"], where)
    if "pressure" not in columns:  # depth only: one density, so that the vertical speed is -dD/dt
        rho = rho if np.ndim(rho) == 0 else float(np.median(rho))
        rho_text = f"rho = {rho:.6g} kg/m^3 (depth -> pressure and back)"
        columns["pressure"] = columns["depth"] * rho * g  # hydrostatic
    time = columns.pop("time")
    data = {k: ("time", v, {"units": SI_UNITS[QUANTITY[k]]} if k in QUANTITY else {}) for k, v in columns.items()}
    ds = xr.Dataset(data, coords={"time": ("time", time, {"units": "s"})})
    if "vertical_speed" not in ds:
        dive = columns.get("dive")
        ds["vertical_speed"] = (
            "time",
            vertical_speed_from_pressure(time, columns["pressure"], rho, g, segments=dive),
            {"units": "m/s"},
        )
        ds["vertical_speed"].attrs["filter"] = (
            f"-dP/dt / (rho g), central secant over two steps within each dive and time-gap piece, "
            f"{rho_text}, g = {g:.6g} m/s^2"
        )
    ds.attrs.update({k: v for k, v in attrs.items() if isinstance(v, (int, float, str))})
    ds.attrs["gravity"] = g
    ds.attrs["format"] = kind
    ds.attrs["source"] = str(paths[0]) if len(paths) == 1 else ", ".join(str(p) for p in paths)
    return ds
