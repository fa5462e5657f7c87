"""Flight-data readers on small files the tests write (tests/flight_files.py): Seaglider basestation
per-dive NetCDF, OG1 NetCDF, Slocum DBD (dbdreader), generic NetCDF and CSV with units; the
vertical-speed filter across two dives with a gap; NaN handling shared by steady_glides and
calibrate.

Truths: the values written (in their units) converted by hand; TEOS-10 (gsw) called directly for
the density; the 1980 gravity formula; the secant of a piecewise-linear pressure record.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest
import xarray as xr
from flight_files import og1_record, seaglider_dive, slocum_dbd

import glider_casadi as gc
from glider_casadi.calibration.readers import record_parameters
from glider_casadi.errors import CalibrationError

gsw = pytest.importorskip("gsw")
SG_CAL = {
    "hd_a": 0.0041,
    "hd_b": 0.0098,
    "hd_c": 6e-6,
    "hd_s": -0.25,
    "volmax": 51500.0,
    "mass": 52.9,
    "rho0": 1027.0,
    "abs_compress": 4.3e-6,
    "therm_expan": 7.0e-5,
    "temp_ref": 14.0,
    "vbdbias": 3.0,
}


def _g(lat):
    phi = math.radians(lat)
    return 9.780327 * (1 + 0.0053024 * math.sin(phi) ** 2 - 0.0000058 * math.sin(2 * phi) ** 2)


def test_seaglider_dives_with_a_gap(tmp_path):
    """Two per-dive files (a glob), 1000 s apart: concatenated with their dive numbers; units
    converted; density by TEOS-10 at the CTD values interpolated onto the engineering time; the
    vertical speed is the secant within each dive (at the dive edges one-sided, never across)."""
    first = seaglider_dive(tmp_path / "p1230001.nc", 1, 1.7e9, sg_cal=SG_CAL)
    t1 = first["t"][-1] + 1000.0
    seaglider_dive(tmp_path / "p1230002.nc", 2, t1, rate_dbar_s=0.08, sg_cal=SG_CAL)
    ds = gc.load_flight_data(str(tmp_path / "p123*.nc"), reference_density=1027.0)
    assert ds.attrs["format"] == "seaglider" and ds.sizes["time"] == 120
    assert np.unique(ds.dive.values).tolist() == [1, 2]
    assert ds.pitch.values[:30] == pytest.approx(np.radians(-20.0))
    assert ds.pressure.values[:60] == pytest.approx(first["dbar"] * 1e4)
    assert ds.buoyancy_drive.values[-1] == pytest.approx(200.0 + (2900.0 - 500.0) * -0.245)  # above volmax
    assert ds.attrs["vbd_neutral_cc"] == pytest.approx(-588.0)
    g = _g(47.5)
    assert ds.attrs["gravity"] == pytest.approx(g, rel=1e-12)
    # density: gsw at the CTD series interpolated onto the engineering time base
    t = ds.time.values[:60]
    temperature = np.interp(t, first["ctd_t"], first["T"], left=np.nan)
    salinity = np.interp(t, first["ctd_t"], first["S"], left=np.nan)
    sa = gsw.SA_from_SP(salinity[1:], first["dbar"][1:], 0.0, 47.5)
    rho = gsw.rho(sa, gsw.CT_from_t(sa, temperature[1:], first["dbar"][1:]), first["dbar"][1:])
    assert ds.density.values[1:60] == pytest.approx(rho, rel=1e-12)
    assert np.isnan(ds.density.values[0])  # before the first CTD sample: missing, not extrapolated
    # vertical speed: descent and ascent rates, one-sided at the edges of each dive
    w = ds.vertical_speed.values
    rate1, rate2 = 0.12e4 / (1027.0 * g), 0.08e4 / (1027.0 * g)
    assert w[:29] == pytest.approx(np.full(29, -rate1), rel=1e-9)
    assert w[31:60] == pytest.approx(np.full(29, rate1), rel=1e-9)
    assert w[59] == pytest.approx(rate1, rel=1e-9) and w[60] == pytest.approx(-rate2, rel=1e-9)
    crossing = -(ds.pressure.values[60] - ds.pressure.values[58]) / (t1 - t[58]) / (1027.0 * g)
    assert abs(crossing - w[59]) > 1e-3  # what a filter across the boundary would have given
    # the sg_cal constants onto p
    model = gc.build_model(gc.load_vehicle("seaglider-basestation"))
    p = record_parameters(model, ds)
    assert model.value("coefficients.C_L", p) == 0.0041 and model.value("buoyancy.hull_volume", p) == 0.0515
    assert model.value("buoyancy.compressibility", p) == pytest.approx(4.3e-10)
    assert model.value("mass.static_mass", p) == 52.9 and ds.attrs["vbd_bias"] == 3.0
    # a list of files gives the same record
    again = gc.load_flight_data([tmp_path / "p1230002.nc", tmp_path / "p1230001.nc"], reference_density=1027.0)
    assert again.vertical_speed.values == pytest.approx(w, nan_ok=True)


def test_og1(tmp_path):
    t, dbar = og1_record(tmp_path / "og1.nc")
    ds = gc.load_flight_data(tmp_path / "og1.nc")
    assert ds.attrs["format"] == "og1"
    assert ds.time.values == pytest.approx(t) and ds.pressure.values == pytest.approx(dbar * 1e4)
    assert ds.pitch.values == pytest.approx(np.radians(-25.0)) and (ds.dive.values == 7).all()
    sa = gsw.SA_from_SP(35.0, dbar, 0.0, 60.0)
    assert ds.density.values == pytest.approx(gsw.rho(sa, gsw.CT_from_t(sa, 10.0, dbar), dbar), rel=1e-12)
    rho = gsw.rho(sa, gsw.CT_from_t(sa, 10.0, dbar), dbar)  # the record's own density (default of OG1)
    assert ds.vertical_speed.values == pytest.approx(-0.1e4 / (rho * _g(60.0)), rel=1e-9)


@pytest.mark.skipif(importlib.util.find_spec("dbdreader") is None, reason="dbdreader (the readers extra) absent")
def test_slocum_dbd(tmp_path):
    n = 40
    t = 1.7e9 + 4.0 * np.arange(n)
    bar = np.linspace(0.5, 3.0, n)
    rows = {
        "m_present_time": t,
        "m_pitch": np.full(n, -0.45),
        "m_roll": np.full(n, 0.01),
        "m_ballast_pumped": np.full(n, -180.0),
        "sci_water_pressure": bar,
        "sci_water_temp": np.full(n, 9.0),
        "sci_water_cond": np.full(n, 3.4),
        "m_lat": np.full(n, 5430.0),  # NMEA ddmm.mm: 54.5 deg
    }
    path = tmp_path / "comet-2024-001-0-0.dbd"
    slocum_dbd(path, rows)
    ds = gc.load_flight_data(path, cache_dir=tmp_path)
    assert ds.attrs["format"] == "slocum" and ds.sizes["time"] == n
    assert ds.pressure.values == pytest.approx(bar * 1e5, rel=1e-6)  # float32 in the file
    assert ds.pitch.values == pytest.approx(-0.45, rel=1e-6) and ds.buoyancy_drive.values[0] == -180.0
    sp = gsw.SP_from_C(34.0, 9.0, bar * 10)
    sa = gsw.SA_from_SP(sp, bar * 10, 0.0, 54.5)
    assert ds.density.values == pytest.approx(gsw.rho(sa, gsw.CT_from_t(sa, 9.0, bar * 10), bar * 10), rel=1e-6)
    assert ds.attrs["gravity"] == pytest.approx(_g(54.5), rel=1e-9)


def test_units_are_read_converted_or_refused(tmp_path):
    """A NetCDF record with pressure in dbar and pitch in degrees: converted (vertical speed of
    -0.126 m/s for 1.26 dbar/s ... here 0.1263 dbar/s), not read as Pa and rad."""
    n = 30
    t = np.arange(n, dtype=float)
    rate = 0.126 * 1004.0 * 9.81 / 1e4  # dbar/s for -0.126 m/s
    base = {
        "time": ("time", t, {"units": "s"}),
        "pressure": ("time", rate * t, {"units": "dbar"}),
        "pitch": ("time", np.full(n, -22.0), {"units": "degree"}),
        "net_buoyancy": ("time", np.full(n, 150.0), {"units": "g"}),
        "density": ("time", np.full(n, 1.0255), {"units": "g/cm3"}),
        "temperature": ("time", np.full(n, 283.15), {"units": "K"}),
    }
    xr.Dataset({k: v for k, v in base.items() if k != "time"}, coords={"time": base["time"]}).to_netcdf(
        tmp_path / "r.nc"
    )
    ds = gc.load_flight_data(tmp_path / "r.nc", gravity=9.81)
    assert ds.vertical_speed.values == pytest.approx(np.full(n, -0.126), rel=1e-9)
    assert ds.pitch.values == pytest.approx(np.radians(-22.0)) and ds.net_buoyancy.values[0] == pytest.approx(0.15)
    assert ds.density.values[0] == pytest.approx(1025.5) and ds.temperature.values[0] == pytest.approx(10.0)
    for change, match in (({"units": "furlongs"}, "unknown unit 'furlongs'"), ({}, "no units attribute")):
        bad = dict(base)
        bad["pressure"] = ("time", rate * t, change)
        xr.Dataset({k: v for k, v in bad.items() if k != "time"}, coords={"time": base["time"]}).to_netcdf(
            tmp_path / "bad.nc"
        )
        with pytest.raises(CalibrationError, match=match):
            gc.load_flight_data(tmp_path / "bad.nc")
    csv = tmp_path / "r.csv"
    csv.write_text("time_s,pressure_psi,pitch_deg,net_buoyancy_kg,density_kg_m3\n0,0,-20,0.1,1004\n1,1,-20,0.1,1004\n")
    with pytest.raises(CalibrationError, match="unknown unit 'psi'"):
        gc.load_flight_data(csv)
    with pytest.raises(CalibrationError, match="no flight data file matches"):
        gc.load_flight_data(str(tmp_path / "none*.nc"))


def test_filter_never_crosses_a_gap_or_a_dive():
    t = np.concatenate([np.arange(10.0), 500 + np.arange(10.0)])
    p = np.concatenate([1e4 * np.arange(10.0), 5e3 * np.arange(10.0)])
    w = gc.vertical_speed_from_pressure(t, p, 1000.0, 10.0)
    assert w[:10] == pytest.approx(np.full(10, -1.0)) and w[10:] == pytest.approx(np.full(10, -0.5))
    same_time = np.arange(20.0)  # no gap, but two dives
    w = gc.vertical_speed_from_pressure(same_time, p, 1000.0, 10.0, segments=[1] * 10 + [2] * 10)
    assert w[9] == pytest.approx(-1.0) and w[10] == pytest.approx(-0.5)


def test_samples_without_inputs_are_reported_alike():
    model = gc.build_model(gc.load_vehicle("slocum-gliderflight"))
    pitch = np.radians([-25.0, -25.0, 25.0, -30.0])
    density = np.array([1005.0, np.nan, 1005.0, 1005.0])
    drive = np.array([-200.0, -200.0, np.nan, -150.0])
    ds = gc.steady_glides(model, pitch=pitch, buoyancy_drive=drive, density=density)
    assert ds.feasible.values.tolist() == [True, False, False, True]
    assert ds.reason.values[1] == "missing input: density" and ds.reason.values[2] == "missing input: buoyancy_drive"
    odd = gc.steady_glides(model, pitch=[-0.4, -2.0, -0.4], net_buoyancy=0.1, density=[1005.0, 1005.0, 1.005])
    assert odd.feasible.values.tolist() == [True, False, False]
    assert "pitch beyond" in odd.reason.values[1] and "density outside" in odd.reason.values[2]
    data = xr.Dataset(
        {
            "pitch": ("time", pitch),
            "buoyancy_drive": ("time", drive),
            "density": ("time", density),
            "vertical_speed": ("time", np.where(ds.feasible, ds.vertical_speed, -0.1) + [0.001, 0, 0, -0.001]),
        },
        coords={"time": np.arange(4.0)},
    )
    fit = gc.calibrate(model, data, fit=("coefficients.C_D0",))
    assert fit.n_samples == 2
    assert fit.modelled.reason.values[1] == "missing input: density"
    assert fit.modelled.reason.values[2] == "missing input: buoyancy_drive"
