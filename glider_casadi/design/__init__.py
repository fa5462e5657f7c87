"""Design loop: one metric registry, sweeps over parameters and operating points, optimisation."""

from glider_casadi.design import builtin_metrics  # noqa: F401  (registers the built-in metrics)
from glider_casadi.design.metrics import Metric, default_metrics, get_metric, metric_names, register_metric
from glider_casadi.design.optimize import GlideDesign, optimize_glide_design
from glider_casadi.design.optimum import DesignResult, optimize_design
from glider_casadi.design.pareto import pareto
from glider_casadi.design.robust import RobustDesignResult, paper_band
from glider_casadi.design.sampling import SobolIndices, global_sensitivity, sample, sobol_indices
from glider_casadi.design.sweep import open_sweep, sweep
from glider_casadi.design.sweep_spec import PointList

__all__ = [
    "DesignResult",
    "optimize_design",
    "pareto",
    "paper_band",
    "RobustDesignResult",
    "GlideDesign",
    "Metric",
    "default_metrics",
    "get_metric",
    "metric_names",
    "open_sweep",
    "optimize_glide_design",
    "register_metric",
    "sweep",
    "PointList",
    "SobolIndices",
    "global_sensitivity",
    "sample",
    "sobol_indices",
]
