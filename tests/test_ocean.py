"""Buoyancy from the sea for every vehicle, ocean profiles, trims at depth and simulation
through depth (issue 25 item 1).

Independent truths: hand formulas for the local net buoyancy (m0 + (rho_ref - rho) V_ref, the
compressed hull), read off the model's restoring force; closed-form and quadrature integrals of
the hydrostatic pressure; gsw called directly; a simulation in uniform water equals one with p
set to that water; the pycnocline study's simulated speeds against its trims.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import ModelError, OceanProfileError
from glider_casadi.ocean import OceanProfile, ballast_for, local_net_buoyancy, with_sea
from glider_casadi.vehicle import Ballast, Buoyancy

G = 9.81


def _heave_force_at_rest(model, u, p):
    """Net weight (W - B) [N] from the model's generalised force at rest, level: F_z = W - B."""
    x = np.zeros(12)
    return float(np.array(model.F(x, u, p)).ravel()[2])


def test_density_changes_a_geometry_vehicles_net_buoyancy(model_of):
    model = model_of("utp-tapered")
    v = model.vehicle
    assert v.reference_density == 1025.0
    m0 = 0.12
    u = model.input_vector(net_buoyancy=m0)
    volume = v.mass.neutral_mass / v.reference_density  # pump: the displaced volume stays at neutral
    for rho in (1020.0, 1025.0, 1026.0, 1027.5):
        p = with_sea(model, density=rho)
        expected = m0 + (v.reference_density - rho) * volume
        assert local_net_buoyancy(model, u, p) == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert _heave_force_at_rest(model, u, p) == pytest.approx(expected * G, rel=1e-10, abs=1e-10)
        assert ballast_for(model, expected, p) == pytest.approx(m0, rel=1e-10)
    # +1 kg/m^3 costs rho_ref-independent V_ref = 39 g: about a third of a 0.12 kg ballast
    assert local_net_buoyancy(model, u, with_sea(model, density=1026.0)) == pytest.approx(m0 - volume, rel=1e-12)


def test_bladder_and_compressible_hull_follow_the_hand_formula(presets):
    base = presets["utp-tapered"]
    kappa, a_t, t_ref = 3e-10, 7e-5, 12.0
    hull = 0.9 * base.mass.neutral_mass / 1025.0  # the compressible part of the displaced volume
    table = Buoyancy(hull, kappa, a_t, t_ref, compression="linear", compress_pumped_volume=True)
    mass = dataclasses.replace(base.mass, ballast=Ballast((-0.3, 0.3), (0.05, 0.0, 0.0), "bladder"))
    model = gc.build_model(dataclasses.replace(base, mass=mass, buoyancy=table, sea=None))
    assert model.vehicle.sea.temperature == t_ref  # the default water is the reference state
    m0, rho, pressure, temp = -0.08, 1026.3, 2.5e6, 4.0
    p = with_sea(model, density=rho, pressure=pressure, temperature=temp)
    u = model.input_vector(net_buoyancy=m0)
    v_ref = base.mass.neutral_mass / 1025.0 - m0 / 1025.0  # bladder: the setting is a volume at rho_ref
    f = 1 - kappa * pressure + a_t * (temp - t_ref)
    volume = hull * f + (v_ref - hull) * f  # the rest (pumped) compressed with the hull
    expected = base.mass.neutral_mass - rho * volume
    assert local_net_buoyancy(model, u, p) == pytest.approx(expected, rel=1e-12)
    assert _heave_force_at_rest(model, u, p) == pytest.approx(expected * G, rel=1e-10)
    at_ref = with_sea(model, density=1025.0, pressure=0.0, temperature=t_ref)
    assert local_net_buoyancy(model, u, at_ref) == pytest.approx(m0, rel=1e-12)


def test_default_water_gives_todays_trims(model_of):
    """At the reference state the ballast setting is the net buoyancy: the trim in the default
    water equals the trim with the water given explicitly at the reference values."""
    model = model_of("utp-tapered")
    glide = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    again = gc.solve_steady_glide(
        model, flight_path_angle=math.radians(-25), speed=0.3, density=1025.0, pressure=0.0, temperature=10.0
    )
    assert again.control("net_buoyancy") == pytest.approx(glide.control("net_buoyancy"), rel=1e-12)
    assert local_net_buoyancy(model, glide) == pytest.approx(glide.control("net_buoyancy"), rel=1e-12)


def test_trims_take_a_depth_of_a_profile(model_of):
    model = model_of("utp-tapered")
    ocean = OceanProfile.pycnocline(1024.0, 1026.0, 40.0, 5.0, temperature_top=15.0, temperature_bottom=6.0)
    controls = {"net_buoyancy": 0.1, "movable_mass_x": 0.03}
    shallow = gc.solve_steady_glide(model, **controls, ocean=ocean, depth=0.0)
    deep = gc.solve_steady_glide(model, **controls, ocean=ocean, depth=100.0)
    water = ocean.at(100.0)
    by_hand = gc.solve_steady_glide(model, **controls, density=float(water["density"]))
    assert deep.speed == pytest.approx(by_hand.speed, rel=1e-10)
    assert model.value("water_density", deep.p) == pytest.approx(1026.0, rel=1e-9)
    # denser water below: lighter, slower (net buoyancy 0.1 + 1 g/kg V vs 0.1 - 1 g/kg V)
    v_ref = model.vehicle.mass.neutral_mass / 1025.0
    assert local_net_buoyancy(model, shallow) == pytest.approx(0.1 + v_ref, rel=1e-6)
    assert local_net_buoyancy(model, deep) == pytest.approx(0.1 - v_ref, rel=1e-6)
    assert deep.speed < 0.8 * shallow.speed
    with pytest.raises(ModelError, match="ocean .* and depth"):
        gc.solve_steady_glide(model, **controls, depth=10.0)
    with pytest.raises(ModelError, match="water_density must be in"):
        gc.solve_steady_glide(model, **controls, density=1500.0)


def test_profiles_pressure_density_and_files(tmp_path):
    ocean = OceanProfile.pycnocline(1023.0, 1027.0, 50.0, 8.0, temperature_top=20.0, temperature_bottom=5.0)
    from scipy.integrate import quad

    for d in (0.0, 10.0, 50.0, 73.0, 400.0):
        w = ocean.at(d)
        integral, _ = quad(lambda z: float(ocean.at(z)["density"]), 0.0, d, limit=200) if d > 0 else (0.0, 0)
        assert float(w["pressure"]) == pytest.approx(G * integral, rel=1e-9, abs=1e-6)
    assert float(ocean.at(50.0)["density"]) == pytest.approx(1025.0, rel=1e-14)
    assert float(ocean.at(50.0)["temperature"]) == pytest.approx(12.5, rel=1e-14)
    uniform = OceanProfile.uniform(1025.0)
    assert float(uniform.at(1000.0)["pressure"]) == pytest.approx(1025.0 * G * 1000.0, rel=1e-12)
    depth = np.array([0.0, 20.0, 50.0, 200.0])
    rho = np.array([1024.0, 1024.5, 1026.0, 1027.0])
    csv = tmp_path / "profile.csv"
    csv.write_text(
        "depth,density,temperature\n"
        + "\n".join(f"{a},{b},{c}" for a, b, c in zip(depth, rho, [15, 12, 8, 5], strict=True))
    )
    table = OceanProfile.from_file(csv)
    assert float(table.at(35.0)["density"]) == pytest.approx(1025.25, rel=1e-14)
    assert float(table.at(35.0)["temperature"]) == pytest.approx(10.0, rel=1e-14)
    assert float(table.at(20.0)["pressure"]) == pytest.approx(G * 20 * 1024.25, rel=1e-12)
    assert float(table.at(50.0)["pressure"]) == pytest.approx(G * (20 * 1024.25 + 30 * 1025.25), rel=1e-12)
    import xarray as xr

    nc = tmp_path / "profile.nc"
    xr.Dataset({"sigma": ("z", rho), "temperature": ("z", [15.0, 12, 8, 5])}, coords={"z": depth}).to_netcdf(nc)
    from_nc = OceanProfile.from_file(nc, depth="z", density="sigma")
    assert from_nc.at(35.0)["density"] == pytest.approx(1025.25, rel=1e-14)
    with pytest.raises(OceanProfileError, match="strictly increasing"):
        OceanProfile.from_table([0.0, 0.0], [1025.0, 1025.0])
    with pytest.raises(OceanProfileError, match="density must be finite"):
        OceanProfile.from_table([0.0, 10.0], [1025.0, np.nan])
    with pytest.raises(OceanProfileError, match="does not exist"):
        OceanProfile.from_file(tmp_path / "missing.csv")


def test_teos10_profile_equals_gsw():
    gsw = pytest.importorskip("gsw")
    depth, sp, t = np.array([0.0, 100.0, 1000.0]), np.array([35.0, 35.2, 34.8]), np.array([18.0, 12.0, 4.0])
    ocean = OceanProfile.from_teos10(depth, sp, t, latitude=45.0, longitude=-20.0)
    p = gsw.p_from_z(-depth, 45.0)
    sa = gsw.SA_from_SP(sp, p, -20.0, 45.0)
    rho = gsw.rho(sa, gsw.CT_from_t(sa, t, p), p)
    assert ocean.at(depth)["density"] == pytest.approx(rho, rel=1e-14)
    assert ocean.at(1000.0)["pressure"] == pytest.approx(p[2] * 1e4, rel=1e-14)
    assert 1020 < rho[0] < 1030 and rho[2] > rho[0]


def test_simulation_through_uniform_water_equals_p_in_that_water(model_of):
    model = model_of("utp-tapered")
    glide = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    ocean = OceanProfile.uniform(1026.0, temperature=10.0)
    through = gc.simulate(model, glide, 20.0, u=glide.u, dt=1.0, ocean=ocean)
    p = with_sea(model, glide.p, density=1026.0, pressure=None)
    plain = gc.simulate(model, glide.x, 20.0, u=glide.u, dt=1.0, p=p)
    assert np.allclose(through.x, plain.x, rtol=1e-7, atol=1e-9)
    assert through.speed[-1] < 0.99 * glide.speed  # lighter in denser water: slowing down


@pytest.mark.xdist_group("pycnocline-quick")
def test_pycnocline_study_simulated_speeds_agree_with_trims(tmp_path):
    from studies import pycnocline

    results = pycnocline.main(tmp_path, quick=True)
    assert results["max_settled_speed_deviation"] < pycnocline.TOLERANCE
    assert sum(results["settled"]) >= 8
    speeds = np.array(results["trim_speed_m_s"])
    assert speeds[-1] < 0.9 * speeds[0]  # the denser water below the pycnocline slows the glide
    assert (tmp_path / "report.md").exists() and (tmp_path / "pycnocline.png").exists()
