"""Buoyancy forms of the ``[buoyancy]`` model (issue 27 item 2) and buoyancy from the sea for
every vehicle (issue 25 item 1).

Independent truths: the hand formulas of each form (linear / exponential compression, pumped
volume compressed or not), written out here term by term; the steady-glide solver through the
calibration path (buoyancy_drive) against the kg given by the hand formula.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import VehicleValidationError
from glider_casadi.vehicle import Buoyancy
from glider_casadi.vehicles import dumps_vehicle, loads_vehicle

KAPPA, ALPHA_T, T_REF = 3e-10, 8e-5, 10.0


def _model(slocum_vehicle, compression, compress_pumped):
    buoyancy = dataclasses.replace(
        slocum_vehicle.buoyancy,
        compressibility=KAPPA,
        thermal_expansion=ALPHA_T,
        reference_temperature=T_REF,
        compression=compression,
        compress_pumped_volume=compress_pumped,
    )
    return gc.build_model(dataclasses.replace(slocum_vehicle, buoyancy=buoyancy))


@pytest.fixture(scope="module")
def slocum_vehicle():
    return gc.load_vehicle("slocum-gliderflight", strict=True)


DRIVE = np.array([-250.0, 0.0, 180.0])  # cm^3
RHO = np.array([1004.0, 1021.0, 1027.5])
PRESSURE = np.array([0.0, 3e5, 9.8e6])  # Pa gauge (0, 30, 980 dbar)
TEMP = np.array([12.0, 4.0, 2.5])


@pytest.mark.parametrize("compression", ["linear", "exponential"])
@pytest.mark.parametrize("compress_pumped", [False, True])
def test_net_buoyancy_forms_follow_the_hand_formulas(slocum_vehicle, compression, compress_pumped):
    model = _model(slocum_vehicle, compression, compress_pumped)
    m0 = gc.net_buoyancy(model, DRIVE, RHO, PRESSURE, TEMP)
    mass = 61.0 + 9.0
    v_h = slocum_vehicle.buoyancy.hull_volume
    expected = []
    for drive, rho, pressure, temp in zip(DRIVE, RHO, PRESSURE, TEMP, strict=True):
        x = -KAPPA * pressure + ALPHA_T * (temp - T_REF)
        f = math.exp(x) if compression == "exponential" else 1.0 + x
        pumped = drive * 1e-6 * (f if compress_pumped else 1.0)
        expected.append(mass - rho * (v_h * f + pumped))
    assert m0 == pytest.approx(expected, rel=1e-13, abs=1e-12)
    # the forms differ where they should: at 980 dbar x = -3.0e-3, so exponential vs linear by
    # rho V_h x^2/2 = 3e-4 kg, the compressed pumped volume by rho V_bp x = -5.6e-4 kg
    x = -KAPPA * PRESSURE[2] + ALPHA_T * (TEMP[2] - T_REF)
    default = mass - RHO[2] * (v_h * (1 + x) + DRIVE[2] * 1e-6)
    f = math.exp(x) if compression == "exponential" else 1 + x
    shift = RHO[2] * (v_h * (f - 1 - x) + (DRIVE[2] * 1e-6 * (f - 1) if compress_pumped else 0.0))
    assert default - m0[2] == pytest.approx(shift, rel=1e-8, abs=1e-13)


def test_buoyancy_forms_default_and_reach_the_steady_glides(slocum_vehicle):
    b = slocum_vehicle.buoyancy
    assert (b.compression, b.compress_pumped_volume) == ("linear", False)
    model = _model(slocum_vehicle, "exponential", True)
    pitch = np.radians([-25.0, 22.0])
    drive, pressure, temp = np.array([-200.0, 220.0]), np.array([4e6, 1e6]), np.array([5.0, 15.0])
    by_drive = gc.steady_glides(
        model, pitch=pitch, buoyancy_drive=drive, density=1004.0, pressure=pressure, temperature=temp
    )
    m0 = gc.net_buoyancy(model, drive, 1004.0, pressure, temp)
    by_kg = gc.steady_glides(model, pitch=pitch, net_buoyancy=m0, density=1004.0)
    assert by_drive.speed_through_water.values == pytest.approx(by_kg.speed_through_water.values, rel=1e-10)
    assert np.all(np.isfinite(by_drive.speed_through_water.values))


def test_buoyancy_forms_refuse_unknown_values():
    with pytest.raises(VehicleValidationError, match="compression must be 'linear' or 'exponential'"):
        Buoyancy(hull_volume=0.05, compression="cubic")
    with pytest.raises(VehicleValidationError, match="compress_pumped_volume must be true or false"):
        Buoyancy(hull_volume=0.05, compress_pumped_volume=1)  # type: ignore[arg-type]
    vehicle = gc.load_vehicle("slocum-gliderflight")
    vehicle = dataclasses.replace(
        vehicle, buoyancy=Buoyancy(0.0697, compression="exponential", compress_pumped_volume=True)
    )
    again = loads_vehicle(dumps_vehicle(vehicle))
    assert (again.buoyancy.compression, again.buoyancy.compress_pumped_volume) == ("exponential", True)
