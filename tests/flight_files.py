"""Writers of small flight records in the gliders' native formats, for the reader tests (the
tests write every file they read; no downloaded data): Seaglider basestation per-dive NetCDF,
OceanGliders OG1 NetCDF and a Slocum DBD file (the dinkum binary format: an ASCII header with the
sensor list, the known-bytes cycle that fixes the byte order, then per cycle a 'd', two state
bits per sensor (2 = new value) and the new values, big-endian)."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import xarray as xr

EPOCH = "seconds since 1970-01-01 00:00:00"


def seaglider_dive(path: Path, dive: int, t0: float, *, n=60, rate_dbar_s=0.12, latitude=47.5, sg_cal=None):
    """A dive of ``n`` 10-s samples: down at ``rate_dbar_s`` to the turn, then up at the same
    rate; pitch -/+ 20 deg, VBD -/+ 200 cc; CTD samples on their own time base (5 s offset)."""
    t = t0 + 10.0 * np.arange(n)
    half = n // 2
    dbar = np.where(np.arange(n) < half, rate_dbar_s * (t - t0), rate_dbar_s * (t0 + 2 * 10.0 * half - t))
    pitch = np.where(np.arange(n) < half, -20.0, 20.0)
    vbd = np.where(np.arange(n) < half, -200.0, 200.0)
    ctd_t = t + 5.0
    ctd_dbar = np.interp(ctd_t, t, dbar)
    temperature = 12.0 - 0.01 * ctd_dbar
    salinity = 35.0 + 0.001 * ctd_dbar
    ds = xr.Dataset(
        {
            "time": ("sg_data_point", t, {"units": EPOCH}),
            "eng_pitchAng": ("sg_data_point", pitch, {"units": "degrees"}),
            "eng_rollAng": ("sg_data_point", np.zeros(n), {"units": "degrees"}),
            "eng_vbdCC": ("sg_data_point", vbd, {"units": "cc"}),
            "pressure": ("sg_data_point", dbar, {"units": "dbar"}),
            "depth": ("sg_data_point", dbar * 0.99, {"units": "meters"}),
            "ctd_time": ("ctd_data_point", ctd_t, {"units": EPOCH}),
            "temperature": ("ctd_data_point", temperature, {"units": "degrees_Celsius"}),
            "salinity": ("ctd_data_point", salinity, {"units": "1e-3"}),
            "avg_latitude": ((), latitude, {"units": "degrees_north"}),
        },
        attrs={"dive_number": dive, "platform_id": "SG123"},
    )
    ds["log_C_VBD"] = ((), 2900.0)
    ds["log_VBD_MIN"] = ((), 500.0)
    ds["log_VBD_CNV"] = ((), -0.245)  # cc per count: the neutral offset is -588 cc
    for key, value in (sg_cal or {}).items():
        ds[f"sg_cal_{key}"] = ((), float(value))
    ds.to_netcdf(path)
    return {"t": t, "dbar": dbar, "pitch": pitch, "vbd": vbd, "ctd_t": ctd_t, "T": temperature, "S": salinity}


def og1_record(path: Path, n=50, t0=1.7e9):
    t = t0 + 5.0 * np.arange(n)
    dbar = 0.1 * (t - t0)
    ds = xr.Dataset(
        {
            "PRES": ("N_MEASUREMENTS", dbar, {"units": "dbar"}),
            "PITCH": ("N_MEASUREMENTS", np.full(n, -25.0), {"units": "degrees"}),
            "ROLL": ("N_MEASUREMENTS", np.zeros(n), {"units": "degrees"}),
            "TEMP": ("N_MEASUREMENTS", np.full(n, 10.0), {"units": "Celsius"}),
            "PSAL": ("N_MEASUREMENTS", np.full(n, 35.0), {"units": "1"}),
            "LATITUDE": ("N_MEASUREMENTS", np.full(n, 60.0), {"units": "degrees_north"}),
            "DIVE_NUM": ("N_MEASUREMENTS", np.full(n, 7.0)),
        },
        coords={"TIME": ("N_MEASUREMENTS", t, {"units": "seconds since 1970-01-01T00:00:00Z"})},
        attrs={"format_version": "1.0", "Conventions": "CF-1.10, OG-1.0"},
    )
    ds.to_netcdf(path)
    return t, dbar


SLOCUM_SENSORS = (  # name, bytes, unit
    ("m_present_time", 8, "timestamp"),
    ("m_pitch", 4, "rad"),
    ("m_roll", 4, "rad"),
    ("m_ballast_pumped", 4, "cc"),
    ("sci_water_pressure", 4, "bar"),
    ("sci_water_temp", 4, "degC"),
    ("sci_water_cond", 4, "S/m"),
    ("m_lat", 8, "lat"),
)


def slocum_dbd(path: Path, rows: dict[str, np.ndarray]):
    """A DBD file with the SLOCUM_SENSORS, every value new in every cycle (one throwaway first
    cycle: dbdreader skips the initial line)."""
    n_sensors = len(SLOCUM_SENSORS)
    state_bytes = math.ceil(n_sensors / 4)
    header = [
        ("dbd_label", "DBD(dinkum_binary_data)file"),
        ("encoding_ver", "5"),
        ("num_ascii_tags", "14"),
        ("all_sensors", "T"),
        ("the8x3_filename", "01230000"),
        ("full_filename", "test-2024-001-0-0"),
        ("filename_extension", "dbd"),
        ("mission_name", "TEST.MI"),
        ("fileopen_time", "Mon_Jan__1_00:00:00_2024"),
        ("total_num_sensors", str(n_sensors)),
        ("sensors_per_cycle", str(n_sensors)),
        ("state_bytes_per_cycle", str(state_bytes)),
        ("sensor_list_crc", "0badc0de"),
        ("sensor_list_factored", "0"),
    ]
    out = bytearray()
    for key, value in header:
        out += f"{key}:    {value}\n".encode("ascii")
    for i, (name, size, unit) in enumerate(SLOCUM_SENSORS):
        out += f"s: T {i:4d} {i:4d} {size} {name} {unit}\n".encode("ascii")
    out += b"sa" + struct.pack(">h", 0x1234) + struct.pack(">f", 123.456) + struct.pack(">d", 123456789.12345)
    n = len(next(iter(rows.values())))
    states = bytes([0xAA] * (n_sensors // 4) + ([(0xAA << (8 - 2 * (n_sensors % 4))) & 0xFF] if n_sensors % 4 else []))
    for k in [0, *range(n)]:  # the first cycle repeated: dbdreader drops the initial line
        out += b"d" + states
        for name, size, _ in SLOCUM_SENSORS:
            out += struct.pack(">d" if size == 8 else ">f", float(rows[name][k]))
    out += b"X"
    path.write_bytes(bytes(out))
