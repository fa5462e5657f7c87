"""Model forms of the operators' flight models and steady-flight vehicle files.

Independent truths: a fixed-point implementation of the Seaglider basestation's steady-flight
equations written from Eriksen et al. (2001) (tests/basestation_reference.py, no package code);
hand formulas for the drag factors; the per-degree table equal to the per-radian one scaled by
(180/pi)^n.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from basestation_reference import BASESTATION, buoyancy_grams, steady_flight

import glider_casadi as gc
from glider_casadi.errors import ModelError, VehicleValidationError
from glider_casadi.vehicle_checks import vehicle_warnings
from glider_casadi.vehicles import dumps_vehicle, loads_vehicle


@pytest.fixture(scope="module")
def seaglider():
    return gc.build_model(gc.load_vehicle("seaglider-basestation", strict=True))


def _samples(n=40, seed=3):
    rng = np.random.default_rng(seed)
    dive = rng.random(n) < 0.5
    pitch = np.where(dive, -1, 1) * rng.uniform(12.0, 40.0, n)
    vbd = np.where(dive, -1, 1) * rng.uniform(80.0, 400.0, n)
    density = rng.uniform(1022.0, 1028.0, n)
    pressure_dbar = rng.uniform(0.0, 900.0, n)
    temperature = rng.uniform(2.0, 25.0, n)
    b = buoyancy_grams(BASESTATION, vbd, density, pressure_dbar, temperature)
    # the sign of pitch must match the buoyancy's (the in-situ density shifts it for small vbd)
    pitch = np.where(np.sign(b) == np.sign(pitch), pitch, -pitch)
    return pitch, vbd, density, pressure_dbar, temperature, b


def test_preset_equals_an_independent_basestation_solver(seaglider):
    pitch, vbd, density, pressure_dbar, temperature, b = _samples()
    speed, glide = steady_flight(b, pitch)
    assert np.isfinite(speed).all()
    ds = gc.steady_glides(
        seaglider,
        pitch=np.radians(pitch),
        buoyancy_drive=vbd,
        density=density,
        pressure=pressure_dbar * 1e4,
        temperature=temperature,
    )
    assert ds.feasible.values.all()
    m0 = ds.net_buoyancy.values
    assert m0 == pytest.approx(-b / 1000.0, rel=1e-12, abs=1e-12)
    assert ds.speed_through_water.values == pytest.approx(speed, rel=1e-6)
    assert np.degrees(ds.flight_path_angle.values) == pytest.approx(glide, rel=1e-6)
    # forces at rho0: the same net buoyancy in lighter water flies at the same speed
    same = gc.steady_glides(seaglider, pitch=np.radians(pitch), net_buoyancy=m0, density=1000.0)
    assert same.speed_through_water.values == pytest.approx(speed, rel=1e-6)


def test_forces_at_the_sample_density(seaglider):
    """force_density = "sample": q = rho U^2 / 2 at the sample's density (the reference solver
    given that density for its forces)."""
    pitch, vbd, density, pressure_dbar, temperature, b = _samples(12, seed=5)
    v = seaglider.vehicle
    sample = gc.build_model(
        dataclasses.replace(v, coefficients=dataclasses.replace(v.coefficients, force_density="sample"))
    )
    ds = gc.steady_glides(sample, pitch=np.radians(pitch), net_buoyancy=-b / 1000, density=density)
    for i in range(pitch.size):
        speed, glide = steady_flight(b[i : i + 1], pitch[i : i + 1], force_density=density[i])
        assert ds.speed_through_water.values[i] == pytest.approx(speed[0], rel=1e-6)
        assert math.degrees(ds.flight_path_angle.values[i]) == pytest.approx(glide[0], rel=1e-6)


def test_per_degree_table_equals_the_per_radian_one(seaglider):
    c = seaglider.vehicle.coefficients
    k = 180.0 / math.pi
    radian = dataclasses.replace(c, angle_unit="rad", C_L=c.C_L * k, C_D=c.C_D * k * k)
    model = gc.build_model(dataclasses.replace(seaglider.vehicle, coefficients=radian))
    kwargs = {"pitch": np.radians([-25.0, 18.0]), "net_buoyancy": [0.15, -0.2], "density": 1025.0}
    a, b = gc.steady_glides(seaglider, **kwargs), gc.steady_glides(model, **kwargs)
    assert a.speed_through_water.values == pytest.approx(b.speed_through_water.values, rel=1e-10)
    assert a.angle_of_attack.values == pytest.approx(b.angle_of_attack.values, rel=1e-10)


def test_reynolds_drag_form_hand_formula(seaglider):
    """C_D0 (Re/Re_ref)^s: at a steady glide the drag equals -W sin(gamma) by the hand formula
    with the solved speed and angle of attack (and s = 0 is the constant form)."""
    v = seaglider.vehicle
    c = dataclasses.replace(v.coefficients, drag_scaling="reynolds", drag_exponent=-0.2, drag_reference=1e6, C_D0=0.02)
    model = gc.build_model(dataclasses.replace(v, coefficients=c))
    ds = gc.steady_glides(model, pitch=np.radians([-30.0, 35.0]), net_buoyancy=[0.2, -0.15], density=1025.0)
    assert ds.feasible.values.all(), ds.reason.values
    speed, alpha, gamma = (ds[n].values for n in ("speed_through_water", "angle_of_attack", "flight_path_angle"))
    a = np.degrees(alpha)
    re = speed * c.reference_length / v.kinematic_viscosity
    q = 0.5 * c.reference_density * speed**2
    drag = q * c.reference_area * (c.C_D0 * (re / 1e6) ** -0.2 + c.C_D * a**2)
    lift = q * c.reference_area * c.C_L * a
    weight = np.array([0.2, -0.15]) * v.gravity
    assert drag == pytest.approx(-weight * np.sin(gamma), rel=1e-9)
    assert lift == pytest.approx(weight * np.cos(gamma), rel=1e-9)
    flat = gc.build_model(dataclasses.replace(v, coefficients=dataclasses.replace(c, drag_exponent=0.0)))
    const = gc.build_model(dataclasses.replace(v, coefficients=dataclasses.replace(c, drag_scaling="constant")))
    kw = {"pitch": [-0.5], "net_buoyancy": [0.2]}
    assert gc.steady_glides(flat, **kw).speed_through_water.values == pytest.approx(
        gc.steady_glides(const, **kw).speed_through_water.values, rel=1e-12
    )


def test_form_options_are_validated(seaglider):
    c = seaglider.vehicle.coefficients
    for change, match in (
        ({"drag_scaling": "quadratic"}, "drag_scaling"),
        ({"angle_unit": "grad"}, "angle_unit"),
        ({"force_density": "mean"}, "force_density"),
        ({"drag_exponent": -1.5}, "drag_exponent"),
        ({"drag_reference": 0.0}, "drag_reference"),
        ({"reference_density": 10.0}, "reference_density"),
    ):
        with pytest.raises(VehicleValidationError, match=match):
            dataclasses.replace(c, **change)


def test_steady_flight_vehicle_file(tmp_path, seaglider):
    """A file with only mass, buoyancy and force coefficients loads (strict), round-trips without
    the placeholders, fits, and every computation needing the moment model says what is missing."""
    v = seaglider.vehicle
    assert "hull" in v.undeclared and "coefficients.added_mass" in v.undeclared
    text = dumps_vehicle(v)
    assert "[hull]" not in text and "added_mass" not in text and "static_inertia" not in text
    again = loads_vehicle(text)
    assert again == v
    path = tmp_path / "sg.toml"
    path.write_text(text)
    assert gc.load_vehicle(path, strict=True) == v
    with pytest.raises(ModelError, match=r"moment model.*hull"):
        gc.solve_steady_glide(seaglider, pitch=-0.3, net_buoyancy=0.2)
    with pytest.raises(ModelError, match="steady-flight model"):
        gc.solve_steady_spiral(seaglider, net_buoyancy=0.2, roll_mass_angle=0.3)
    glide = gc.solve_steady_glide(seaglider, pitch=-0.3, net_buoyancy=0.2, moment_balance=False)
    assert glide.speed > 0
    with pytest.raises(VehicleValidationError, match="undeclared is set by the loader"):
        loads_vehicle('undeclared = ["hull"]\n' + text)
    # a full 6-DOF coefficient file is not steady-only
    assert gc.load_vehicle("slocum-gliderflight").undeclared == ()


def test_envelope_displacement_only_warns_for_a_coefficient_vehicle():
    """A realistic Slocum hull (0.22 m) displaces less than the 70 kg budget: a warning, not a
    strict failure, for a vehicle whose forces come from [coefficients]."""
    v = gc.load_vehicle("slocum-gliderflight", strict=True)
    assert v.hull.diameter == 0.22
    assert any("hull envelope displaces" in w for w in vehicle_warnings(v))


def test_a_minimal_hand_written_steady_file_loads_and_calibrates(tmp_path):
    """Mass, volume model and force coefficients only (no hull, inertia, CG, ballast, added mass):
    the file loads strictly, glides and calibrates (synthetic data from its own steady glides)."""
    path = tmp_path / "minimal.toml"
    path.write_text(
        'name = "minimal"\nwater_density = 1025.0\n[mass]\nstatic_mass = 60.0\n'
        "[buoyancy]\nhull_volume = 0.058536585365853655\ncompressibility = 4e-10\n"
        "[coefficients]\nreference_area = 0.12\nC_D0 = 0.2\nC_D = 9.0\nC_L = 7.0\n"
    )
    model = gc.build_model(gc.load_vehicle(path, strict=True))
    assert "hull" in model.vehicle.undeclared
    rng = np.random.default_rng(1)
    n = 200
    sign = np.where(rng.random(n) < 0.5, -1.0, 1.0)
    pitch, drive = sign * np.radians(rng.uniform(15, 35, n)), sign * rng.uniform(100, 300, n)
    true_p = model.p.copy()
    true_p[model.param_index("coefficients.C_D0")] = 0.23
    truth = gc.steady_glides(model, pitch=pitch, buoyancy_drive=drive, density=1025.0, pressure=2e5, p=true_p)
    import xarray as xr

    data = xr.Dataset(
        {
            "pitch": ("time", pitch),
            "buoyancy_drive": ("time", drive),
            "density": ("time", np.full(n, 1025.0)),
            "pressure": ("time", np.full(n, 2e5)),
            "vertical_speed": ("time", truth.vertical_speed.values + rng.normal(0, 0.002, n)),
        },
        coords={"time": np.arange(n, dtype=float)},
    )
    fit = gc.calibrate(model, data, fit=("coefficients.C_D0",))
    se = fit.standard_errors["coefficients.C_D0"]
    assert fit.identifiable and fit.values["coefficients.C_D0"] == pytest.approx(0.23, abs=3 * se)
