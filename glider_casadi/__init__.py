"""glider_casadi: 6-DOF flight mechanics of underwater gliders in CasADi.

Docstrings cite the documentation's theory pages as "theory §N" (docs/theory/, the section
numbers of its index: §0 conventions ... §12 uncertainties); units are SI with angles in radians.
"""

import logging as _logging
from importlib import metadata as _metadata

from glider_casadi import ocean as ocean
from glider_casadi.buoyancy import net_buoyancy
from glider_casadi.design import (
    DesignResult,
    GlideDesign,
    Metric,
    PointList,
    RobustDesignResult,
    global_sensitivity,
    metric_names,
    open_sweep,
    optimize_design,
    optimize_glide_design,
    pareto,
    register_metric,
    sample,
    sweep,
)
from glider_casadi.dynamics import GliderModel, build_model
from glider_casadi.errors import (
    CalibrationError,
    CalibrationWarning,
    ControlDesignError,
    DesignInfeasibleError,
    ExportError,
    GliderError,
    IdentifiabilityWarning,
    LinearizationError,
    ManoeuvreError,
    ModelError,
    OceanProfileError,
    SimulationError,
    TrimFailedError,
    TrimInfeasibleError,
    UnknownVehicleError,
    VehicleValidationError,
)
from glider_casadi.linearize import LinearModel, linearize
from glider_casadi.ocean import OceanProfile
from glider_casadi.simulate import SimulationResult, input_schedule, lqr_law, simulate
from glider_casadi.stability import LqrDesign, bryson_weights, design_lqr, modes, paper_weights, stability_margins
from glider_casadi.trim import TrimPoint, glide_branches, glide_envelope, solve_steady_glide, solve_steady_spiral
from glider_casadi.vehicle import Vehicle
from glider_casadi.vehicles import load_vehicle, preset_names, save_vehicle

__all__ = [
    "CalibrationResult",
    "calibrate",
    "load_flight_data",
    "net_buoyancy",
    "OceanProfile",
    "steady_glides",
    "vertical_speed_from_pressure",
    "AcadosModelFields",
    "CExport",
    "ManoeuvreResult",
    "ModelSymbols",
    "export_c",
    "nlsys_operating_point",
    "optimal_manoeuvre",
    "to_acados_model",
    "to_do_mpc",
    "to_nlsys",
    "DesignResult",
    "GlideDesign",
    "GliderModel",
    "optimize_design",
    "pareto",
    "PointList",
    "RobustDesignResult",
    "global_sensitivity",
    "sample",
    "LinearModel",
    "LqrDesign",
    "SimulationResult",
    "TrimPoint",
    "Vehicle",
    "optimize_glide_design",
    "sweep",
    "Metric",
    "metric_names",
    "open_sweep",
    "register_metric",
    "build_model",
    "bryson_weights",
    "design_lqr",
    "glide_branches",
    "glide_envelope",
    "input_schedule",
    "linearize",
    "load_vehicle",
    "lqr_law",
    "modes",
    "paper_weights",
    "preset_names",
    "save_vehicle",
    "simulate",
    "solve_steady_glide",
    "solve_steady_spiral",
    "stability_margins",
    # every public exception and warning (also in glider_casadi.errors)
    "CalibrationError",
    "CalibrationWarning",
    "ControlDesignError",
    "DesignInfeasibleError",
    "ExportError",
    "GliderError",
    "IdentifiabilityWarning",
    "LinearizationError",
    "ManoeuvreError",
    "ModelError",
    "OceanProfileError",
    "SimulationError",
    "TrimFailedError",
    "TrimInfeasibleError",
    "UnknownVehicleError",
    "VehicleValidationError",
]
# library code logs through the "glider_casadi" logger; applications choose what to show
_logging.getLogger("glider_casadi").addHandler(_logging.NullHandler())

try:  # single-sourced: the installed distribution's version (pyproject.toml)
    __version__ = _metadata.version("glider_casadi")
except _metadata.PackageNotFoundError:  # (a source tree that is not installed)
    __version__ = "0+unknown"

# loaded on first use (they add about 40 ms to the import)
_LAZY = {
    **{
        name: "glider_casadi.calibration"
        for name in (
            "CalibrationResult",
            "calibrate",
            "load_flight_data",
            "steady_glides",
            "vertical_speed_from_pressure",
        )
    },
    **{
        name: "glider_casadi.interfaces"
        for name in (
            "AcadosModelFields",
            "CExport",
            "ManoeuvreResult",
            "ModelSymbols",
            "export_c",
            "nlsys_operating_point",
            "optimal_manoeuvre",
            "to_acados_model",
            "to_do_mpc",
            "to_nlsys",
        )
    },
}


def __dir__() -> list[str]:
    """The module's names including the lazily loaded ones (``to_nlsys``, ``calibrate``, ...)."""
    return sorted(set(globals()) | set(_LAZY))


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'glider_casadi' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
