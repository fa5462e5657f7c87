"""A trim in water other than its reference state reports the net buoyancy it has there (the
``net_buoyancy`` input is the ballast setting at ``reference_density``), checked against the hand
formula m0_local = m - rho V of the pump and bladder ballast laws."""

from __future__ import annotations

import math

import pytest

import glider_casadi as gc


def _hand_local(vehicle, setting: float, rho: float) -> float:
    """m - rho V with V = V_ref (+ the bladder's -m0/rho_ref); free-flooding water cancels."""
    neutral, rho_ref = vehicle.mass.neutral_mass, vehicle.reference_density
    if vehicle.mass.ballast.kind == "pump":
        return neutral + setting - rho * neutral / rho_ref
    return neutral - rho * (neutral - setting) / rho_ref


@pytest.mark.parametrize("name", ["utp-tapered", "slocum-like"])
def test_a_trim_reports_its_local_net_buoyancy(model_of, name):
    model = model_of(name)
    gamma = math.radians(-25)
    at_reference = gc.solve_steady_glide(model, flight_path_angle=gamma, speed=0.3)
    assert "local_net_buoyancy_kg" not in at_reference.extra  # the reference water: the setting is local
    assert at_reference.local_net_buoyancy == at_reference.control("net_buoyancy")
    rho = model.vehicle.reference_density + 2.0
    other = gc.solve_steady_glide(model, flight_path_angle=gamma, speed=0.3, density=rho)
    setting = other.control("net_buoyancy")
    assert other.local_net_buoyancy == pytest.approx(_hand_local(model.vehicle, setting, rho), rel=1e-9, abs=1e-12)
    # the same glide needs (nearly) the same local net buoyancy, but another ballast setting
    assert other.local_net_buoyancy == pytest.approx(at_reference.local_net_buoyancy, rel=0.02)
    assert abs(setting - at_reference.control("net_buoyancy")) > 0.05
    data = other.to_json()
    assert data["local_net_buoyancy_kg"] == other.local_net_buoyancy and data["water_density_kg_m3"] == rho
