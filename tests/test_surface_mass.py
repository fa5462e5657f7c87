"""Lifting-surface mass budget and energy model (issue 23 item 1): section constants against the
closed-form integrals of the NACA 4-digit thickness form, a surface's mass, volume, CG and
inertia against hand formulas (rectangular) and fine independent integration (tapered, swept,
shell), a wing change in a sweep against the hand formulas, trims that re-ballast, vehicles
without structure unchanged, and range/endurance with hotel load and pump efficiency."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad

import glider_casadi as gc
from glider_casadi.dynamics import mass_properties
from glider_casadi.errors import ModelError, VehicleValidationError
from glider_casadi.surface_mass import section_constants, surface_mass
from glider_casadi.vehicle import section_thickness
from glider_casadi.vehicle_parts import EnergyModel, SurfaceStructure
from glider_casadi.vehicles import dumps_vehicle, loads_vehicle

RHO_M = 1200.0  # [kg/m^3] a syntactic-foam-like material (heavier than water: the rule adds buoyancy trim)
NACA = (0.2969, -0.1260, -0.3516, 0.2843, -0.1015)  # coefficients of sqrt(x), x, x^2, x^3, x^4


def _half_thickness(x, t):
    a0, a1, a2, a3, a4 = NACA
    return 5 * t * (a0 * np.sqrt(x) + a1 * x + a2 * x**2 + a3 * x**3 + a4 * x**4)


def _structured(vehicle, surface="wing", **structure):
    surf = getattr(vehicle, surface)
    return dataclasses.replace(
        vehicle, **{surface: dataclasses.replace(surf, structure=SurfaceStructure(**{"density": RHO_M, **structure}))}
    )


# ----------------------------------------------------------------------------- section constants
@pytest.mark.parametrize("t", [0.12, 0.16])
def test_section_constants_equal_the_closed_form_integrals(t):
    k = section_constants(t)
    a0, a1, a2, a3, a4 = NACA
    area = 10 * t * (a0 * 2 / 3 + a1 / 2 + a2 / 3 + a3 / 4 + a4 / 5)  # int 2 y_t dx
    moment = 10 * t * (a0 * 2 / 5 + a1 / 3 + a2 / 4 + a3 / 5 + a4 / 6)  # int 2 y_t x dx
    assert area == pytest.approx(0.68508 * t, rel=1e-4)  # the family's known 0.685 t c^2
    assert k.area == pytest.approx(area, rel=1e-6)
    assert k.area_centroid == pytest.approx(moment / area, rel=1e-6)
    var_z = quad(lambda x: 2 * _half_thickness(x, t) ** 3 / 3, 0, 1)[0] / area
    assert k.area_var_z == pytest.approx(var_z, rel=1e-5)
    var_x = quad(lambda x: 2 * _half_thickness(x, t) * (x - moment / area) ** 2, 0, 1)[0] / area
    assert k.area_var_x == pytest.approx(var_x, rel=1e-6)

    # perimeter by arc length in the cosine parameter (smooth at the nose)
    def dl(theta):
        x = (1 - math.cos(theta)) / 2
        dx = math.sin(theta) / 2
        h = 1e-7
        dy = (_half_thickness(min(1.0, x + h), t) - _half_thickness(max(0.0, x - h), t)) / (2 * h) * dx
        return math.hypot(dx, dy)

    assert k.perimeter == pytest.approx(2 * quad(dl, 1e-6, math.pi, limit=200)[0], rel=1e-4)


# ----------------------------------------------------------------------------- one surface
def test_rectangular_solid_wing_matches_the_hand_formulas(presets):
    vehicle = _structured(presets["utp-rectangular"])
    wing = vehicle.wing
    assert wing.taper == 1.0 and wing.sweep == 0.0
    k = section_constants(0.16)
    c, s0, tip = wing.root_chord, wing.exposed_root_offset, wing.span / 2
    length = 2 * (tip - s0)  # both exposed halves
    mass = RHO_M * k.area * c**2 * length
    x_cg = wing.x + (0.25 - k.area_centroid) * c
    mean_s2 = (tip**3 - s0**3) / (3 * (tip - s0))
    z = wing.z
    sm = surface_mass(wing, vertical=False)
    inertia = np.array(sm.inertia)
    assert float(sm.mass) == pytest.approx(mass, rel=1e-12)
    assert float(sm.volume) == pytest.approx(k.area * c**2 * length, rel=1e-12)
    np.testing.assert_allclose(np.array(sm.cg).ravel(), [x_cg, 0.0, z], atol=1e-15)
    var_x, var_z = k.area_var_x * c**2, k.area_var_z * c**2
    np.testing.assert_allclose(
        np.diag(inertia),
        [mass * (mean_s2 + z**2 + var_z), mass * (x_cg**2 + z**2 + var_x + var_z), mass * (x_cg**2 + mean_s2 + var_x)],
        rtol=1e-12,
    )
    assert inertia[0, 2] == pytest.approx(-mass * x_cg * z, abs=1e-15)


@pytest.mark.parametrize("kind", ["solid", "shell"])
@pytest.mark.parametrize("vertical", [False, True])
def test_tapered_swept_surface_matches_fine_integration(presets, kind, vertical):
    vehicle = presets["utp-tapered"]
    name = "vertical_tail" if vertical else "wing"
    surf = dataclasses.replace(
        getattr(vehicle, name),
        sweep=math.radians(20),
        structure=SurfaceStructure(density=RHO_M, kind=kind, shell_thickness=1e-3 if kind == "shell" else 0.0),
    )
    k = section_constants(section_thickness(surf.section))
    tip = surf.span if vertical else surf.span / 2
    s = np.linspace(surf.exposed_root_offset, tip, 200001)
    c = surf.root_chord * (1 - (1 - surf.taper) * s / tip)
    shell = kind == "shell"
    mu = RHO_M * (1e-3 * k.perimeter * c if shell else k.area * c**2)
    xc = k.perimeter_centroid if shell else k.area_centroid
    x = surf.x - s * math.tan(surf.sweep) + (0.25 - xc) * c
    y2 = 0 * s if vertical else s**2
    z = surf.z - s if vertical else surf.z + 0 * s
    vx = (k.perimeter_var_x if shell else k.area_var_x) * c**2
    vt = (k.perimeter_var_z if shell else k.area_var_z) * c**2
    sides = 1 if vertical else 2
    mass = sides * np.trapezoid(mu, s)
    ixx = sides * np.trapezoid(mu * (y2 + z**2 + vt), s)
    iyy = sides * np.trapezoid(mu * (x**2 + z**2 + vx + (0 if vertical else vt)), s)
    izz = sides * np.trapezoid(mu * (x**2 + y2 + vx + (vt if vertical else 0)), s)
    sm = surface_mass(surf, vertical)
    assert float(sm.mass) == pytest.approx(mass, rel=1e-8)
    assert float(np.array(sm.cg)[0, 0]) == pytest.approx(sides * np.trapezoid(mu * x, s) / mass, rel=1e-8)
    np.testing.assert_allclose(np.diag(np.array(sm.inertia)), [ixx, iyy, izz], rtol=1e-8)


# ----------------------------------------------------------------------------- the vehicle
def test_the_mass_budget_rule_keeps_the_vehicle_neutral(presets):
    base = presets["utp-rectangular"]
    vehicle = _structured(base)
    sm = surface_mass(vehicle.wing, False)
    before, after = mass_properties(base, 0.0), mass_properties(vehicle, 0.0)
    rho = base.water_density
    volume = float(sm.volume)
    assert float(after.displaced_volume) == pytest.approx(float(before.displaced_volume) + volume, rel=1e-12)
    assert float(after.mass) == pytest.approx(float(before.mass) + rho * volume, rel=1e-12)  # neutral
    ballast = rho * volume - float(sm.mass)  # at the static CG
    r_s = np.array(base.mass.static_cg)
    first = float(before.mass) * np.array(before.cg).ravel() + np.array(sm.first_moment).ravel() + ballast * r_s
    np.testing.assert_allclose(np.array(after.cg).ravel() * float(after.mass), first, rtol=1e-12, atol=1e-15)


def test_a_wing_change_in_a_sweep_changes_mass_volume_and_inertia_as_the_hand_formulas_say(presets):
    vehicle = _structured(presets["utp-rectangular"])
    model = gc.build_model(vehicle, compiled=False)
    base = gc.build_model(presets["utp-rectangular"], compiled=False)
    spans = np.array([0.8, 0.98, 1.2])
    names = ("vehicle_mass", "displaced_volume", "inertia_xx", "net_buoyancy", "movable_mass_x")
    ds = gc.sweep(
        model,
        {"wing.span": spans},
        operating_point={"kind": "glide", "flight_path_angle": math.radians(-25), "speed": 0.3},
        metrics=names,
        progress=False,
    )
    assert int(ds.attrs["n_failed"]) == 0
    k = section_constants(0.16)
    wing = vehicle.wing
    c, s0, rho = wing.root_chord, wing.exposed_root_offset, vehicle.water_density
    r_s = np.array(vehicle.mass.static_cg)
    for j, b in enumerate(spans):
        length = b - 2 * s0
        volume = k.area * c**2 * length
        mass = RHO_M * volume
        m0 = float(ds["net_buoyancy"][j])
        neutral = base.vehicle.mass.neutral_mass
        assert float(ds["vehicle_mass"][j]) == pytest.approx(neutral + rho * volume + m0, rel=1e-12)
        assert float(ds["displaced_volume"][j]) == pytest.approx(neutral / rho + volume, rel=1e-12)
        mean_s2 = ((b / 2) ** 3 - s0**3) / (3 * (b / 2 - s0))
        wing_ixx = mass * (mean_s2 + wing.z**2 + k.area_var_z * c**2)
        ballast_ixx = (rho * volume - mass) * (r_s[1] ** 2 + r_s[2] ** 2)
        rest = float(mass_properties(base.vehicle, m0, float(ds["movable_mass_x"][j])).inertia[0, 0])
        assert float(ds["inertia_xx"][j]) == pytest.approx(rest + wing_ixx + ballast_ixx, rel=1e-10)
    # the trims re-ballast: the sliding mass moves as the wing grows (its CG and CB move)
    assert np.ptp(ds["movable_mass_x"].values) > 1e-4


def test_vehicles_without_structure_are_unchanged(presets, model_of):
    model = model_of("utp-tapered")
    assert not any("structure" in n or n.startswith("energy.") for n in model.param_names)
    structured = gc.build_model(_structured(presets["utp-tapered"]), compiled=False)
    assert len(structured.p) == len(model.p) + 2  # density, shell_thickness
    a = gc.solve_steady_glide(model, flight_path_angle=-0.44, speed=0.3)
    b = gc.solve_steady_glide(structured, flight_path_angle=-0.44, speed=0.3)
    assert b.residual_norm <= 1e-9 and abs(b.control("movable_mass_x") - a.control("movable_mass_x")) > 1e-5


def test_structure_round_trips_through_toml_and_is_validated(presets):
    vehicle = _structured(presets["utp-rectangular"], kind="shell", shell_thickness=2e-3)
    vehicle = dataclasses.replace(vehicle, energy=EnergyModel(pump_efficiency=0.5, hotel_power=1.5))
    text = dumps_vehicle(vehicle)
    assert "[wing.structure]" in text and "[energy]" in text
    assert loads_vehicle(text) == vehicle
    with pytest.raises(VehicleValidationError, match="structure.kind"):
        SurfaceStructure(density=1000.0, kind="foam")
    with pytest.raises(VehicleValidationError, match="structure.shell_thickness"):
        SurfaceStructure(density=1000.0, kind="shell")
    with pytest.raises(VehicleValidationError, match="energy.pump_efficiency"):
        EnergyModel(pump_efficiency=1.5)


# ----------------------------------------------------------------------------- energy
def test_range_per_energy_with_hotel_load_and_pump_efficiency(presets, model_of):
    model = model_of("utp-rectangular")
    ideal = dataclasses.replace(presets["utp-rectangular"], energy=EnergyModel())
    real = dataclasses.replace(
        presets["utp-rectangular"], energy=EnergyModel(pump_efficiency=0.4, hotel_power=0.8, battery_energy=2e6)
    )
    op = {"kind": "glide", "speed": 0.3}
    grid = {"flight_path_angle": np.radians([-20.0, -35.0])}
    names = ("range_per_energy", "horizontal_speed", "sink_rate", "net_buoyancy")
    today = gc.sweep(model, grid, operating_point=op, metrics=names, progress=False)
    same = gc.sweep(gc.build_model(ideal, compiled=False), grid, operating_point=op, metrics=names, progress=False)
    np.testing.assert_allclose(same["range_per_energy"], today["range_per_energy"], rtol=1e-12)
    out = gc.sweep(
        gc.build_model(real, compiled=False),
        grid,
        operating_point=op,
        metrics=(*names, "mean_power", "endurance", "mission_range"),
        progress=False,
    )
    g = real.gravity
    power = np.abs(out["net_buoyancy"]) * g * np.abs(out["sink_rate"]) / 0.4 + 0.8
    np.testing.assert_allclose(out["mean_power"], power, rtol=1e-12)
    np.testing.assert_allclose(out["range_per_energy"], out["horizontal_speed"] / power, rtol=1e-12)
    np.testing.assert_allclose(out["endurance"], 2e6 / power, rtol=1e-12)
    np.testing.assert_allclose(out["mission_range"], 2e6 / power * out["horizontal_speed"], rtol=1e-12)
    with pytest.raises(ModelError, match="needs the vehicle's energy model"):
        gc.sweep(model, grid, operating_point=op, metrics=("endurance",), progress=False)
