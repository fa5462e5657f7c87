"""Calibration in the record's water (review of issue 27): what ``net_buoyancy`` means on the
calibration side (local) and in the trim (the ballast setting at reference_density); the vertical
speed of Seaglider and OG1 records in their own density; vbd_bias started from sg_cal_vbdbias; the
reason of a pitch without a steady glide.

Independent truths: the hand formula m0_local = m0_setting + (rho_ref - rho) V_ref of a pumped
hull, the trim solver (moment balance off) at the same pitch, TEOS-10 ``gsw.z_from_p`` of the
pressure record, the secant -dP/dt / (rho g) with gsw's in-situ density, and steady glides just
either side of the pitch a reason names.
"""

from __future__ import annotations

import importlib
import math
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from flight_files import og1_record, seaglider_dive
from test_grouped_calibration import _record

import glider_casadi as gc
import glider_casadi.calibration as cal
from glider_casadi.errors import CalibrationWarning

gsw = pytest.importorskip("gsw")
ROOT = Path(__file__).resolve().parents[1]


def _g(lat):
    phi = math.radians(lat)
    return 9.780327 * (1 + 0.0053024 * math.sin(phi) ** 2 - 0.0000058 * math.sin(2 * phi) ** 2)


def test_calibration_net_buoyancy_is_local_and_the_trims_is_the_setting(model_of):
    model = model_of("utp-tapered")
    v = model.vehicle
    rho_ref, v_ref = v.reference_density, v.mass.neutral_mass / v.reference_density
    glide = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    setting, theta = glide.control("net_buoyancy"), glide.theta
    # at rho = rho_ref the two meanings agree: the same glide
    same = cal.steady_glides(model, pitch=[theta], net_buoyancy=[setting], density=[rho_ref])
    assert float(same.speed_through_water[0]) == pytest.approx(0.3, rel=1e-9)
    for rho in (1020.0, 1027.0):
        local = setting + (rho_ref - rho) * v_ref  # the hand formula
        assert gc.ocean.local_net_buoyancy(model, glide.u, gc.ocean.with_sea(model, density=rho)) == pytest.approx(
            local, rel=1e-10
        )
        trim = gc.solve_steady_glide(model, net_buoyancy=setting, pitch=theta, density=rho, moment_balance=False)
        glides = cal.steady_glides(model, pitch=[theta], net_buoyancy=[local], density=[rho])
        assert float(glides.speed_through_water[0]) == pytest.approx(trim.speed, rel=1e-7)
        assert float(glides.net_buoyancy[0]) == pytest.approx(local, rel=1e-12)  # reported local
        # the setting read as a local value is another glide: 0.3 vs 0.075 m/s at 1027 kg/m^3
        misread = cal.steady_glides(model, pitch=[theta], net_buoyancy=[setting], density=[rho])
        assert abs(float(misread.speed_through_water[0]) - trim.speed) > 0.05 * trim.speed
    for doc in (cal.steady_glides.__doc__, cal.calibrate.__doc__):
        assert "LOCAL net buoyancy" in doc and "m0_local = m0_setting + (rho_ref - rho) V_ref" in doc


def test_seaglider_and_og1_vertical_speed_in_the_records_density(tmp_path):
    lat = 47.5
    seaglider_dive(tmp_path / "p1230001.nc", 1, 1.7e9, n=60, rate_dbar_s=0.12, latitude=lat)
    ds = gc.load_flight_data(tmp_path / "p1230001.nc")
    g = _g(lat)
    rho = ds.density.values
    assert np.isnan(rho[0]) and np.isfinite(rho[1:]).all()  # the first sample is before the CTD's
    filled = np.where(np.isfinite(rho), rho, np.median(rho[1:]))
    dpdt = np.gradient(ds.pressure.values[:30]) / np.gradient(ds.time.values[:30])
    np.testing.assert_allclose(ds.vertical_speed.values[:30], -dpdt / (filled[:30] * g), rtol=1e-12)
    # against TEOS-10's depth of the pressure record: 0.12 % (was +2.4 % with rho = 1004)
    dbar = ds.pressure.values[:30] / 1e4
    z = gsw.z_from_p(dbar, lat)
    w_teos = np.gradient(z) / np.gradient(ds.time.values[:30])
    np.testing.assert_allclose(ds.vertical_speed.values[5:25], w_teos[5:25], rtol=2e-3)
    assert "in-situ density" in ds.vertical_speed.attrs["filter"]
    explicit = gc.load_flight_data(tmp_path / "p1230001.nc", reference_density=1004.0)  # still honoured
    np.testing.assert_allclose(explicit.vertical_speed.values[5:25] / w_teos[5:25], 1.024, atol=2e-3)
    t, dbar = og1_record(tmp_path / "og1.nc")
    og1 = gc.load_flight_data(tmp_path / "og1.nc")
    sa = gsw.SA_from_SP(35.0, dbar, 0.0, 60.0)
    rho = gsw.rho(sa, gsw.CT_from_t(sa, 10.0, dbar), dbar)
    np.testing.assert_allclose(og1.vertical_speed.values, -0.1e4 / (rho * _g(60.0)), rtol=1e-9)
    with pytest.raises(gc.errors.CalibrationError, match="reference_density must be in"):
        gc.load_flight_data(tmp_path / "og1.nc", reference_density="abc")


def test_vbd_bias_starts_at_sg_cal_vbdbias():
    data, _ = _record(per_leg=20, biases=[12.0, -8.0])
    model = gc.build_model(gc.load_vehicle("seaglider-basestation"))
    plain = gc.calibrate(model, data, fit=("coefficients.C_L", "coefficients.C_D0", "vbd_bias"))
    assert plain.initial["vbd_bias"] == 0.0
    data.attrs["vbd_bias"] = 5.0  # as load_flight_data sets it from a Seaglider's sg_cal_vbdbias
    started = gc.calibrate(model, data, fit=("coefficients.C_L", "coefficients.C_D0", "vbd_bias"))
    assert started.initial["vbd_bias"] == 5.0
    for name in started.values:  # the same least-squares minimum from either start
        assert started.values[name] == pytest.approx(plain.values[name], rel=1e-5, abs=1e-6)
    with warnings.catch_warnings():  # one iteration: only the start is looked at
        warnings.simplefilter("ignore", CalibrationWarning)
        grouped = gc.calibrate(model, data, fit=("coefficients.C_L",), per={"vbd_bias": "dive"}, max_iterations=1)
    assert [grouped.initial[c] for c in grouped.columns if c.startswith("vbd_bias")] == [5.0, 5.0]
    sys.path.insert(0, str(ROOT))
    try:
        study = importlib.import_module("studies.calibrate_record")
    finally:
        sys.path.remove(str(ROOT))
    assert study.SOURCE_NAMES["vbd_bias"] == "sg_cal vbdbias"


def test_reason_of_a_pitch_without_a_steady_glide_says_what_is_needed(model_of):
    model = model_of("utp-tapered")
    for m0, pitch_deg in ((0.2, 34.0), (-0.2, -34.0), (0.2, 10.0)):
        ds = cal.steady_glides(model, pitch=[math.radians(pitch_deg)], net_buoyancy=[m0])
        reason = str(ds.reason.values[0])
        kind = "heavy" if m0 > 0 else "light"
        match = re.search(r"only at pitch ([+-][\d.]+) deg or (below|above)", reason)
        assert match and kind in reason and f"got pitch {pitch_deg:+.3g} deg" in reason, reason
        limit = float(match.group(1))
        assert match.group(2) == ("below" if m0 > 0 else "above")
        # the limit is where steady glides end: none just beyond it, one well within it
        sign = 1.0 if m0 > 0 else -1.0
        beyond = cal.steady_glides(model, pitch=[math.radians(limit + sign * 0.2)], net_buoyancy=[m0])
        assert not bool(beyond.feasible[0]) and "only at pitch" in str(beyond.reason.values[0])
        within = cal.steady_glides(model, pitch=[math.radians(limit - sign * 8.0)], net_buoyancy=[m0])
        assert bool(within.feasible[0])
        assert (m0 > 0) == (float(within.flight_path_angle[0]) < 0)  # heavy descends, light climbs
