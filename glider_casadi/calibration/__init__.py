"""Flight data: buoyancy model, steady glides over measured samples, calibration."""

from glider_casadi.buoyancy import net_buoyancy
from glider_casadi.calibration.data import load_flight_data, vertical_speed_from_pressure
from glider_casadi.calibration.fit import calibrate
from glider_casadi.calibration.result import CalibrationResult
from glider_casadi.calibration.steady import steady_glides

__all__ = [
    "CalibrationResult",
    "calibrate",
    "load_flight_data",
    "net_buoyancy",
    "steady_glides",
    "vertical_speed_from_pressure",
]
