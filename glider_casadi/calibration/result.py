"""The result of :func:`glider_casadi.calibrate`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class CalibrationResult:
    """A calibrated steady-flight model.

    fit: the parameter names asked for; columns: the fitted quantities in covariance order (a
    global parameter by its name, a grouped one as ``name[kind label]``, e.g. ``vbd_bias[dive 3]``);
    values / initial / standard_errors by column name [SI; vbd_bias in cm^3]; groups and
    group_standard_errors: {name: {label: value}} of the grouped parameters;
    covariance and correlation (in ``columns`` order); condition_number of the correlation
    matrix; identifiable and warnings (see :mod:`glider_casadi.calibration.identifiability`); rms
    per target [m/s] over the samples used, rms_by_dive {target: {dive: rms}}; n_samples used
    (mask and feasible); modelled: ``steady_glides``-like Dataset at the fitted values over the
    whole record (``feasible``, ``reason``, ``speed_through_water``, ``vertical_speed``,
    ``angle_of_attack`` ..., in the mask or not) with ``residual_<target>`` (modelled - measured on
    the samples used, NaN elsewhere), ``used`` and ``dive``; p: the fitted parameter vector (a
    grouped p entry at the mean of its groups); status, iterations and time_s (CPU); form: the
    model form (drag, lift, density and buoyancy laws); targets: the fitted series and their weights.
    """

    fit: tuple[str, ...]
    values: dict[str, float]
    initial: dict[str, float]
    standard_errors: dict[str, float]
    covariance: np.ndarray
    correlation: np.ndarray
    condition_number: float
    identifiable: bool
    warnings: tuple[str, ...]
    targets: dict[str, float]
    rms: dict[str, float]
    n_samples: int
    modelled: Any
    p: np.ndarray
    status: str
    iterations: int
    time_s: float
    columns: tuple[str, ...] = ()
    groups: dict[str, dict[int, float]] = field(default_factory=dict)
    group_standard_errors: dict[str, dict[int, float]] = field(default_factory=dict)
    per: dict[str, str] = field(default_factory=dict)
    rms_by_dive: dict[str, dict[int, float]] = field(default_factory=dict)
    form: str = ""

    def __repr__(self) -> str:
        """One line: the fitted values with standard errors, the RMS and the verdict (no arrays)."""
        values = ", ".join(
            f"{name}={self.values[name]:.6g}+-{self.standard_errors.get(name, float('nan')):.2g}" for name in self.fit
        )
        rms = ", ".join(f"{name} {value:.4g}" for name, value in self.rms.items())
        groups = f"; per {self.per}" if self.per else ""
        return (
            f"CalibrationResult({values}{groups}; RMS {rms} over {self.n_samples} samples; "
            f"identifiable={self.identifiable}; {self.status}, {self.iterations} iterations)"
        )

    def to_json(self) -> dict[str, Any]:
        """JSON-ready summary (no per-sample series)."""
        return {
            "fit": list(self.fit),
            "columns": list(self.columns),
            "per": self.per,
            "values": self.values,
            "initial": self.initial,
            "standard_errors": self.standard_errors,
            "groups": {k: {str(g): v for g, v in d.items()} for k, d in self.groups.items()},
            "group_standard_errors": {
                k: {str(g): v for g, v in d.items()} for k, d in self.group_standard_errors.items()
            },
            "covariance": self.covariance.tolist(),
            "correlation": self.correlation.tolist(),
            "condition_number": self.condition_number,
            "identifiable": self.identifiable,
            "warnings": list(self.warnings),
            "targets": self.targets,
            "rms": self.rms,
            "rms_by_dive": {k: {str(g): v for g, v in d.items()} for k, d in self.rms_by_dive.items()},
            "n_samples": self.n_samples,
            "status": self.status,
            "iterations": self.iterations,
            "time_s": self.time_s,
            "form": self.form,
        }
