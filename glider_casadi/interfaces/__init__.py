"""The model for other tools: named symbols, exporters (do-mpc, python-control, acados, C) and
trajectory optimisation between trims."""

from glider_casadi.interfaces.exporters import (
    AcadosModelFields,
    CExport,
    export_c,
    nlsys_operating_point,
    to_acados_model,
    to_do_mpc,
    to_nlsys,
)
from glider_casadi.interfaces.manoeuvre import ManoeuvreResult, optimal_manoeuvre
from glider_casadi.interfaces.symbols import ModelSymbols, model_symbols

__all__ = [
    "AcadosModelFields",
    "CExport",
    "ManoeuvreResult",
    "ModelSymbols",
    "optimal_manoeuvre",
    "export_c",
    "model_symbols",
    "nlsys_operating_point",
    "to_acados_model",
    "to_do_mpc",
    "to_nlsys",
]
