"""Ocean profiles beyond their tables, profile-file units, bad water arguments of a trim and the
centre of buoyancy of a compressed hull (review of issue 25).

Independent truths: the hydrostatic integral by hand (trapezoids inside the table, the held end
density outside), the file's values converted by hand (1 bar = 1e5 Pa), and the hand formula of
the centre of buoyancy of the compressed displaced volume.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.dynamics import mass_properties
from glider_casadi.errors import GliderError, OceanProfileError
from glider_casadi.ocean import OceanProfile
from glider_casadi.sea import SeaState
from glider_casadi.vehicle import Ballast, Buoyancy

G = 9.81


def test_table_pressure_continues_hydrostatically_beyond_the_ends():
    ocean = OceanProfile.from_table([0.0, 50.0, 100.0], [1024.0, 1025.0, 1026.0])
    at_end = G * (50 * 1024.5 + 50 * 1025.5)
    for d in (100.0, 200.0, 1000.0):
        w = ocean.at(d)
        assert float(w["pressure"]) == pytest.approx(at_end + G * 1026.0 * (d - 100.0), rel=1e-12)
        assert float(w["density"]) == 1026.0 and float(w["temperature"]) == 10.0
    # was held at the end: 1.006e6 Pa at 1000 m instead of 1.006e7
    assert float(ocean.at(1000.0)["pressure"]) == pytest.approx(1.0064e7, rel=1e-4)
    shallow = OceanProfile.from_table([5.0, 50.0], [1024.0, 1025.0])  # starts at 5 m
    assert float(shallow.at(0.0)["pressure"]) == pytest.approx(0.0, abs=1e-9)  # was 50 kPa
    assert float(shallow.at(2.0)["pressure"]) == pytest.approx(G * 1024.0 * 2.0, rel=1e-12)
    assert float(shallow.at(5.0)["pressure"]) == pytest.approx(G * 1024.0 * 5.0, rel=1e-12)
    given = OceanProfile.from_table([10.0, 20.0], [1025.0, 1025.0], pressure=[1e5, 2e5], gravity=9.8)
    assert float(given.at(30.0)["pressure"]) == pytest.approx(2e5 + 9.8 * 1025.0 * 10.0, rel=1e-12)
    assert float(given.at(4.0)["pressure"]) == pytest.approx(1e5 - 9.8 * 1025.0 * 6.0, rel=1e-12)


def test_the_symbolic_profile_extends_like_the_numeric_one(model_of):
    import casadi as ca

    model = model_of("utp-tapered")
    ocean = OceanProfile.from_table([5.0, 50.0, 100.0], [1024.0, 1025.0, 1026.0], [15.0, 10.0, 6.0])
    depth = ca.SX.sym("D")
    p = ca.SX.sym("p", len(model.param_names))
    local = ca.Function("local", [depth, p], [ocean.local_parameters(model, p, depth)])
    i = model.param_index("sea.pressure")
    for d in (0.0, 3.0, 30.0, 100.0, 700.0):
        value = float(np.array(local(d, model.check_p(None))).ravel()[i])
        assert value == pytest.approx(float(ocean.at(d)["pressure"]), rel=1e-12, abs=1e-9)


def test_teos10_profile_extends_with_gsw_pressure():
    gsw = pytest.importorskip("gsw")
    ocean = OceanProfile.from_teos10([0.0, 100.0, 500.0], [35.0, 35.0, 35.0], [15.0, 10.0, 6.0], latitude=45.0)
    p_end = float(gsw.p_from_z(-500.0, 45.0)) * 1e4
    expected = p_end + float(gsw.grav(45.0, 0.0)) * ocean.density[-1] * 1500.0
    assert float(ocean.at(2000.0)["pressure"]) == pytest.approx(expected, rel=1e-12)
    # the gsw pressure at 2000 m, for scale: the extension in held density is within 0.5 %
    assert float(ocean.at(2000.0)["pressure"]) == pytest.approx(float(gsw.p_from_z(-2000.0, 45.0)) * 1e4, rel=5e-3)


def test_profile_files_honour_netcdf_units(tmp_path):
    import xarray as xr

    nc = tmp_path / "bar.nc"
    pressure_bar = np.array([0.0, 10.0, 50.0])
    xr.Dataset(
        {
            "pressure": ("z", pressure_bar, {"units": "bar"}),
            "density": ("z", [1.025, 1.026, 1.027], {"units": "g/cm^3"}),
            "temperature": ("z", [288.15, 283.15, 279.15], {"units": "K"}),
        }
    ).to_netcdf(nc)
    ocean = OceanProfile.from_file(nc)
    assert np.array(ocean.pressure) == pytest.approx(pressure_bar * 1e5, rel=1e-12)  # was read as dbar: 1e4
    assert np.array(ocean.depth) == pytest.approx(pressure_bar * 1e5 / (1025.0 * G), rel=1e-12)
    assert np.array(ocean.density) == pytest.approx([1025.0, 1026.0, 1027.0], rel=1e-12)
    assert np.array(ocean.temperature) == pytest.approx([15.0, 10.0, 6.0], abs=1e-9)
    plain = tmp_path / "plain.nc"  # no units attribute: the documented units (dbar)
    xr.Dataset({"pressure": ("z", [0.0, 100.0]), "density": ("z", [1025.0, 1026.0])}).to_netcdf(plain)
    assert OceanProfile.from_file(plain).pressure[-1] == pytest.approx(1e6, rel=1e-12)
    bad = tmp_path / "bad.nc"
    xr.Dataset({"depth": ("z", [0.0, 100.0], {"units": "fathom"}), "density": ("z", [1025.0, 1026.0])}).to_netcdf(bad)
    with pytest.raises(OceanProfileError, match="unknown unit 'fathom'"):
        OceanProfile.from_file(bad)


@pytest.mark.parametrize("name", ["density", "pressure", "temperature", "depth"])
def test_bad_water_arguments_of_a_trim_raise_a_glider_error(model_of, name):
    model = model_of("utp-tapered")
    kwargs = {name: "abc"}
    if name == "depth":
        kwargs["ocean"] = OceanProfile.uniform(1025.0)
    with pytest.raises(GliderError, match=f"{name} must be a (real )?number .*got (str )?'abc'"):
        gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3, **kwargs)
    with pytest.raises(GliderError, match=f"{name} must be a (real )?number"):
        gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3, **{**kwargs, name: [1.0, 2.0]})


def test_the_centre_of_buoyancy_moves_with_the_compressed_volumes(presets):
    """r_b = (V_ref r_b0 + V_h (f - 1) r_b0 + V_p (f - 1) r_ballast) / V: the hull part shrinks at the
    neutral centre of buoyancy, the pumped part at the ballast (sea.py)."""
    base = presets["utp-tapered"]
    kappa, pressure = 3e-10, 1e7
    hull = 0.9 * base.mass.neutral_mass / 1025.0
    table = Buoyancy(hull, kappa, 7e-5, 10.0, compression="linear", compress_pumped_volume=True)
    ballast = (0.25, 0.0, 0.05)
    mass = dataclasses.replace(base.mass, ballast=Ballast((-0.3, 0.3), ballast, "pump"))
    vehicle = dataclasses.replace(base, mass=mass, buoyancy=table, sea=SeaState(pressure=pressure, temperature=10.0))
    props = mass_properties(vehicle, 0.1)
    v_ref = base.mass.neutral_mass / 1025.0
    df = -kappa * pressure  # f - 1 at the reference temperature
    v_h, v_p = hull, v_ref - hull
    volume = v_ref + (v_h + v_p) * df
    rb0, rbal = np.array(base.mass.buoyancy_center), np.array(ballast)
    expected = (v_ref * rb0 + v_h * df * rb0 + v_p * df * rbal) / volume
    assert float(props.displaced_volume) == pytest.approx(volume, rel=1e-12)
    got = np.array(props.buoyancy_center, float).ravel()
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-15)
    # the shift is resolvable: the pumped volume's share moves r_b towards the ballast
    assert abs(got[0] - rb0[0]) > 1e-5 and abs(got[2] - rb0[2]) > 1e-6
