"""Readers of the gliders' native flight records into the loader's series (SI, see
:func:`glider_casadi.calibration.data.load_flight_data`):

* Seaglider basestation per-dive NetCDF (``p<glider><dive>.nc``): ``eng_pitchAng``,
  ``eng_rollAng`` [deg], ``eng_vbdCC`` [cc] (plus the neutral offset (log_C_VBD - log_VBD_MIN)
  log_VBD_CNV, so that buoyancy_drive is the volume above volmax, the basestation's
  displaced volume = volmax + vbd_neutral + eng_vbdCC), ``pressure`` [dbar] (or ``depth`` [m]) on the
  engineering time base; ``temperature``, ``salinity`` or ``density_insitu`` on the CTD time base,
  interpolated onto it; the dive number; ``avg_latitude``; and the ``sg_cal_*`` constants, whose
  flight-model ones map onto p (:data:`SG_CAL_TO_P`, :func:`record_parameters`).
* OceanGliders OG1 NetCDF: ``TIME``, ``PRES``, ``PITCH``, ``ROLL``, ``TEMP``, ``PSAL`` or
  ``DENSITY``, ``LATITUDE``, a dive or profile number when present.
* Slocum ``dbd``/``ebd`` (and compressed ``dcd``/``ecd``) files through ``dbdreader`` (the
  ``readers`` extra): ``m_pitch``, ``m_roll``, ``m_ballast_pumped`` or ``m_de_oil_vol``,
  ``sci_water_pressure`` (or ``m_pressure``), ``sci_water_temp``, ``sci_water_cond``, ``m_lat``.

Every value is converted by its file's unit (:mod:`glider_casadi.calibration.units`), refused when
the unit is unknown; a Seaglider or OG1 variable without a units attribute takes the unit its format
defines (SG_UNITS, OG1_UNITS). In-situ density from salinity or conductivity uses TEOS-10 (``gsw``, in the
``readers`` extra).
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi.calibration.units import epoch_seconds, to_si
from glider_casadi.errors import CalibrationError

# sg_cal_<name> -> (dotted p name, factor to p's unit)
SG_CAL_TO_P = {
    "hd_a": ("coefficients.C_L", 1.0),
    "hd_b": ("coefficients.C_D0", 1.0),
    "hd_c": ("coefficients.C_D", 1.0),
    "hd_s": ("coefficients.drag_exponent", 1.0),
    "rho0": ("coefficients.reference_density", 1.0),
    "volmax": ("buoyancy.hull_volume", 1e-6),
    "mass": ("mass.static_mass", 1.0),
    "abs_compress": ("buoyancy.compressibility", 1e-4),
    "therm_expan": ("buoyancy.thermal_expansion", 1.0),
    "temp_ref": ("buoyancy.reference_temperature", 1.0),
    "glider_length": ("coefficients.reference_length", 1.0),
}
P_PREFIX = "p."
# the units the formats define, used where a file's variable has no units attribute
SG_UNITS = {
    "eng_pitchAng": "degrees",
    "eng_rollAng": "degrees",
    "eng_vbdCC": "cc",
    "pressure": "dbar",
    "depth": "m",
    "temperature": "degC",
    "salinity": "psu",
    "density_insitu": "kg/m^3",
}
OG1_UNITS = {
    "PRES": "dbar",
    "DEPTH": "m",
    "PITCH": "degrees",
    "ROLL": "degrees",
    "TEMP": "degC",
    "PSAL": "psu",
    "DENSITY": "kg/m^3",
}  # attributes of a loaded record holding values of p by dotted name


def _attr_units(var) -> str | None:
    units = var.attrs.get("units")
    return None if units is None else str(units)


def _value(ds, name: str, series: str, where: str, default_unit: str | None = None) -> np.ndarray:
    var = ds[name]
    return to_si(var.values, _attr_units(var) or default_unit, series, f"{where}: {name}")


def insitu_density(salinity_psu, temperature_c, pressure_dbar, latitude=None, longitude=None) -> np.ndarray:
    """In-situ density [kg/m^3] by TEOS-10 (gsw) from practical salinity, in-situ temperature
    and sea pressure."""
    try:
        import gsw
    except ImportError:
        raise CalibrationError(
            "density from salinity needs TEOS-10: pip install gsw (the 'readers' extra), or give a density series"
        ) from None
    lat = 0.0 if latitude is None or not np.isfinite(latitude) else latitude
    lon = 0.0 if longitude is None or not np.isfinite(longitude) else longitude
    sa = gsw.SA_from_SP(salinity_psu, pressure_dbar, lon, lat)
    ct = gsw.CT_from_t(sa, temperature_c, pressure_dbar)
    return np.asarray(gsw.rho(sa, ct, pressure_dbar), float)


def _interp(t_out, t_in, v_in) -> np.ndarray:
    ok = np.isfinite(t_in) & np.isfinite(v_in)
    if ok.sum() < 2:
        return np.full(np.shape(t_out), np.nan)
    order = np.argsort(t_in[ok])
    ti, vi = t_in[ok][order], v_in[ok][order]
    return np.interp(t_out, ti, vi, left=np.nan, right=np.nan)


def read_seaglider(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Series and attributes of one Seaglider basestation per-dive NetCDF file."""
    import xarray as xr

    where = path.name
    with xr.open_dataset(path, decode_times=False) as ds:
        if "eng_pitchAng" not in ds:
            raise CalibrationError(f"{where}: not a Seaglider basestation file (no eng_pitchAng)")
        t = epoch_seconds(ds["time"].values, _attr_units(ds["time"]), where)
        out: dict[str, np.ndarray] = {"time": t}
        out["pitch"] = _value(ds, "eng_pitchAng", "pitch", where, SG_UNITS["eng_pitchAng"])
        if "eng_rollAng" in ds:
            out["roll"] = _value(ds, "eng_rollAng", "roll", where, SG_UNITS["eng_rollAng"])
        attrs: dict[str, Any] = {"format": "seaglider-basestation"}
        if "eng_vbdCC" in ds:
            # eng_vbdCC counts from the centre C_VBD; the volume above volmax is eng_vbdCC plus the
            # neutral offset (C_VBD - VBD_MIN) * VBD_CNV [cc] (VBD_CNV [cc/count] < 0), as the
            # basestation's FlightModel: displaced volume = volmax + vbd_neutral + eng_vbdCC
            drive = _value(ds, "eng_vbdCC", "buoyancy_drive", where, SG_UNITS["eng_vbdCC"])
            logs = ("log_C_VBD", "log_VBD_MIN", "log_VBD_CNV")
            if all(name in ds for name in logs):
                c_vbd, vbd_min, cnv = (float(np.asarray(ds[name].values).ravel()[0]) for name in logs)
                attrs["vbd_neutral_cc"] = (c_vbd - vbd_min) * cnv
                drive = drive + attrs["vbd_neutral_cc"]
            else:
                attrs["vbd_neutral_cc"] = "not applied: the file has no log_C_VBD, log_VBD_MIN, log_VBD_CNV"
            out["buoyancy_drive"] = drive
        if "pressure" in ds:
            out["pressure"] = _value(ds, "pressure", "pressure", where, SG_UNITS["pressure"])
        elif "depth" in ds:
            out["depth"] = _value(ds, "depth", "depth", where, SG_UNITS["depth"])
        ctd_t = epoch_seconds(ds["ctd_time"].values, _attr_units(ds["ctd_time"]), where) if "ctd_time" in ds else t
        for name, series in (("temperature", "temperature"), ("salinity", "salinity")):
            if name in ds:
                v = _value(ds, name, series, where, SG_UNITS[name])
                out[series] = v if v.shape == t.shape and ctd_t is t else _interp(t, ctd_t, v)
        for name in ("density_insitu", "density"):
            if name in ds and name == "density_insitu":
                v = _value(ds, name, "density", where, SG_UNITS[name])
                out["density"] = v if v.shape == t.shape and ctd_t is t else _interp(t, ctd_t, v)
                break
        dive = ds.attrs.get("dive_number")
        if dive is None:
            match = re.match(r"p\d{3}(\d{4})", path.stem)
            dive = int(match.group(1)) if match else None
        if dive is None:
            raise CalibrationError(f"{where}: no dive_number attribute and the name is not p<glider><dive>.nc")
        out["dive"] = np.full(t.size, int(dive), float)
        for name in ("avg_latitude", "latitude", "start_latitude"):
            if name in ds:
                lat = np.asarray(ds[name].values, float)
                attrs["latitude"] = float(np.nanmean(lat))
                break
        for variable in ds.variables:
            if str(variable).startswith("sg_cal_"):
                key = str(variable)[7:]
                value = np.asarray(ds[variable].values).ravel()
                if value.size == 1 and np.issubdtype(value.dtype, np.number):
                    attrs[f"sg_cal_{key}"] = float(value[0])
                    if key in SG_CAL_TO_P:
                        target, factor = SG_CAL_TO_P[key]
                        attrs[P_PREFIX + target] = float(value[0]) * factor
                        if key == "glider_length":
                            attrs[P_PREFIX + "coefficients.reference_area"] = float(value[0]) ** 2
                    if key == "vbdbias":
                        attrs["vbd_bias"] = float(value[0])
    if "density" not in out and "salinity" in out and "temperature" in out:
        dbar = out["pressure"] / 1e4 if "pressure" in out else out["depth"]
        out["density"] = insitu_density(out["salinity"], out["temperature"], dbar, attrs.get("latitude"))
    return out, attrs


OG1_NAMES = {
    "TIME": "time",
    "PRES": "pressure",
    "DEPTH": "depth",
    "PITCH": "pitch",
    "ROLL": "roll",
    "TEMP": "temperature",
    "PSAL": "salinity",
    "DENSITY": "density",
    "LATITUDE": "latitude",
    "VBD": "buoyancy_drive",
    "GLIDER_VERT_VELO_MODEL": None,
}


def read_og1(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Series of an OceanGliders OG1 NetCDF file (one or several dives)."""
    import xarray as xr

    where = path.name
    with xr.open_dataset(path, decode_times=False) as ds:
        if "TIME" not in ds.variables or "PITCH" not in ds.variables:
            raise CalibrationError(f"{where}: not an OG1 file (needs TIME and PITCH)")
        out: dict[str, np.ndarray] = {"time": epoch_seconds(ds["TIME"].values, _attr_units(ds["TIME"]), where)}
        for name, series in OG1_NAMES.items():
            if series is None or name == "TIME" or name not in ds.variables:
                continue
            if series == "latitude":
                out["latitude"] = np.asarray(ds[name].values, float)
                continue
            out[series] = _value(ds, name, series, where, OG1_UNITS.get(name))
        for name in ("DIVE_NUM", "DIVE_NUMBER", "dive_num", "PROFILE_NUMBER"):
            if name in ds.variables:
                number = np.asarray(ds[name].values, float)
                out["dive" if "DIVE" in name.upper() else "profile"] = number
                break
    attrs: dict[str, Any] = {"format": "og1"}
    if "latitude" in out:
        attrs["latitude"] = float(np.nanmean(out.pop("latitude")))
    if "density" not in out and "salinity" in out and "temperature" in out:
        dbar = out["pressure"] / 1e4 if "pressure" in out else out["depth"]
        out["density"] = insitu_density(out["salinity"], out["temperature"], dbar, attrs.get("latitude"))
    return out, attrs


SLOCUM_SENSORS = {
    "pressure": ("sci_water_pressure", "m_pressure"),
    "pitch": ("m_pitch",),
    "roll": ("m_roll",),
    "buoyancy_drive": ("m_ballast_pumped", "m_de_oil_vol"),
    "temperature": ("sci_water_temp",),
    "conductivity": ("sci_water_cond",),
    "depth": ("m_depth",),
}


def read_slocum(paths: list[Path], cache_dir: str | Path | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Series of Slocum dbd/ebd files (dbdreader), on the time base of the pressure sensor."""
    try:
        import dbdreader
    except ImportError:
        raise CalibrationError(
            "Slocum dbd/ebd files need dbdreader: pip install dbdreader (the 'readers' extra)"
        ) from None
    names = [str(p) for p in paths]
    with tempfile.TemporaryDirectory() as tmp:
        cache = str(cache_dir) if cache_dir is not None else tmp
        try:
            md = dbdreader.MultiDBD(filenames=names, cacheDir=cache, complement_files=False)
        except TypeError:  # older dbdreader without complement_files
            md = dbdreader.MultiDBD(filenames=names, cacheDir=cache)
        except dbdreader.DbdError as exc:
            raise CalibrationError(f"dbdreader cannot read {[p.name for p in paths]}: {exc}") from None
        chosen = {}
        for series, candidates in SLOCUM_SENSORS.items():
            for sensor in candidates:
                if md.has_parameter(sensor):
                    chosen[series] = sensor
                    break
        base = chosen.get("pressure") or chosen.get("depth")
        if base is None or "pitch" not in chosen:
            md.close()
            raise CalibrationError(
                f"Slocum files {[p.name for p in paths]} lack a pressure (sci_water_pressure, m_pressure) or "
                "pitch (m_pitch) sensor"
            )
        others = [s for s in chosen if chosen[s] != base]
        try:
            synced = md.get_sync(base, *[chosen[s] for s in others])
        except dbdreader.DbdError as exc:
            md.close()
            raise CalibrationError(f"dbdreader: {exc}") from None
        units: dict[str, str] = {}
        for dbd in [*getattr(md, "dbds", {}).get("eng", []), *getattr(md, "dbds", {}).get("sci", [])]:
            units.update(getattr(dbd, "parameterUnits", {}))
        latitude = None
        if md.has_parameter("m_lat"):
            _, lat = md.get("m_lat")  # dbdreader gives decimal degrees
            lat = np.asarray(lat, float)
            lat = lat[np.isfinite(lat) & (np.abs(lat) <= 90)]
            if lat.size:
                latitude = float(np.mean(lat))
        md.close()
    where = ", ".join(p.name for p in paths[:3])
    out: dict[str, np.ndarray] = {"time": np.asarray(synced[0], float)}
    base_series = "pressure" if "pressure" in chosen else "depth"
    for series, values in zip([base_series, *others], synced[1:], strict=True):
        sensor = chosen[series]
        out[series] = to_si(values, units.get(sensor), series, f"{where}: {sensor}")
    attrs: dict[str, Any] = {"format": "slocum-dbd", "sensors": str(chosen)}
    if latitude is not None:
        attrs["latitude"] = latitude
    if "density" not in out and "conductivity" in out and "temperature" in out and "pressure" in out:
        try:
            import gsw
        except ImportError:
            raise CalibrationError(
                "density from conductivity needs TEOS-10: pip install gsw (the 'readers' extra)"
            ) from None
        dbar = out["pressure"] / 1e4
        salinity = gsw.SP_from_C(out["conductivity"] * 10.0, out["temperature"], dbar)  # S/m -> mS/cm
        out["salinity"] = np.asarray(salinity, float)
        out["density"] = insitu_density(salinity, out["temperature"], dbar, latitude)
    return out, attrs


def record_parameters(model, data, p=None) -> np.ndarray:
    """The parameter vector ``p`` (default the model's) with the values a record carries (the
    ``p.<dotted name>`` attributes the Seaglider reader takes from the sg_cal_* constants) set
    where the model has them; the others are left. Returns a new vector."""
    p = model.check_p(p).copy()
    attrs = getattr(data, "attrs", {})
    for key, value in attrs.items():
        if not str(key).startswith(P_PREFIX):
            continue
        name = str(key)[len(P_PREFIX) :]
        if name in model.param_names:
            if name == "mass.static_mass" and model.vehicle.mass.movable is not None:
                value = float(value) - model.value("mass.movable.mass", p)
            p[model.param_index(name)] = float(value)
    model.vehicle_at(p)  # a valid vehicle
    return p
