"""Calibration of a glider's steady-flight model on flight data by weighted least squares with
exact derivatives.

The steady glide of every sample (pitch imposed, surge and heave balanced, see
:mod:`glider_casadi.calibration.steady`) is G(y; q) = 0 with y = (V, alpha); implicit
differentiation gives dy/dq = -G_y^-1 G_q exactly, and a Levenberg-Marquardt iteration
on the weighted residuals of the targets (vertical speed, speed through water) uses it.
The covariance is s^2 (J^T J)^-1 with s^2 the residual variance (independent residuals assumed:
1 Hz records filtered over two steps are autocorrelated, so these standard errors are lower
bounds); a near-singular J^T J (scaled
condition number above ``MAX_CONDITION``), a correlation near +-1 or a parameter the targets do
not depend on is reported as not identifiable (``IdentifiabilityWarning``), never returned silently.
"""

from __future__ import annotations

import math
import time as clock
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.calibration.steady import OUTPUTS, sample_environment, solve_samples
from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import CalibrationError, CalibrationWarning, GliderError, IdentifiabilityWarning

# an xarray Dataset or a pandas DataFrame with the named series (pandas is optional, so not named here)
FlightData: TypeAlias = Any

TARGETS = ("vertical_speed", "speed_through_water")
MAX_CONDITION = 1e8  # of J^T J with the parameters scaled by their magnitude
MAX_CORRELATION = 0.995
STEP_TOL = 1e-9  # relative parameter step at convergence


@dataclass(frozen=True)
class CalibrationResult:
    """A calibrated steady-flight model.

    values / initial: fitted and starting parameter values by dotted name [SI]; standard_errors;
    covariance and correlation (in ``fit`` order); condition_number of the scaled information
    matrix; identifiable and warnings; rms per target [m/s] over the samples used; n_samples used
    (mask and feasible); modelled: ``steady_glides``-like Dataset at the fitted values over the
    whole record (``feasible``, ``reason``, ``speed_through_water``, ``vertical_speed``,
    ``angle_of_attack`` ..., in the mask or not) with ``residual_<target>`` (modelled - measured on
    the samples used, NaN elsewhere) and ``used``; p: the fitted parameter vector; status, iterations and time_s (CPU).

    targets: the fitted series and their weights.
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

    def __repr__(self) -> str:
        """One line: the fitted values with standard errors, the RMS and the verdict (no arrays)."""
        values = ", ".join(f"{name}={self.values[name]:.6g}+-{self.standard_errors[name]:.2g}" for name in self.fit)
        rms = ", ".join(f"{name} {value:.4g}" for name, value in self.rms.items())
        return (
            f"CalibrationResult({values}; RMS {rms} over {self.n_samples} samples; identifiable={self.identifiable}; "
            f"{self.status}, {self.iterations} iterations)"
        )

    def to_json(self) -> dict[str, Any]:
        """JSON-ready summary (no per-sample series)."""
        return {
            "fit": list(self.fit),
            "values": self.values,
            "initial": self.initial,
            "standard_errors": self.standard_errors,
            "covariance": self.covariance.tolist(),
            "correlation": self.correlation.tolist(),
            "condition_number": self.condition_number,
            "identifiable": self.identifiable,
            "warnings": list(self.warnings),
            "targets": self.targets,
            "rms": self.rms,
            "n_samples": self.n_samples,
            "status": self.status,
            "iterations": self.iterations,
            "time_s": self.time_s,
        }


def _series(data, name: str):
    """A named series of an xarray Dataset or pandas DataFrame as floats, None when absent."""
    if hasattr(data, "data_vars"):
        if name in data.data_vars or name in data.coords:
            return np.asarray(data[name].values, float)
        return None
    if hasattr(data, "columns"):
        return np.asarray(data[name].to_numpy(), float) if name in data.columns else None
    raise CalibrationError(f"data must be an xarray.Dataset or a pandas.DataFrame, got {type(data).__name__}")


def _bounds(bounds, fit, start) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds in ``fit`` order; every key must be fitted, lo < hi, start inside."""
    bounds = dict(bounds or {})
    unknown = [k for k in bounds if k not in fit]
    if unknown:
        raise CalibrationError(f"bounds name parameters that are not fitted: {unknown} (fit: {list(fit)})")
    lo = np.full(len(fit), -np.inf)
    hi = np.full(len(fit), np.inf)
    for i, name in enumerate(fit):
        if name in bounds:
            try:
                lo[i], hi[i] = (float(v) for v in bounds[name])
            except (TypeError, ValueError):
                raise CalibrationError(f"bounds[{name!r}] must be (lo, hi), got {bounds[name]!r}") from None
            if not lo[i] < hi[i]:
                raise CalibrationError(f"bounds[{name!r}] must have lo < hi, got {bounds[name]!r}")
            if not lo[i] <= start[i] <= hi[i]:
                raise CalibrationError(
                    f"the starting {name} = {start[i]:.6g} is outside its bounds "
                    f"{bounds[name]!r}: start inside them (p=...)"
                )
    return lo, hi


def _targets(targets) -> dict[str, float]:
    weights = (
        dict(targets)
        if isinstance(targets, Mapping)
        else {name: 1.0 for name in ((targets,) if isinstance(targets, str) else targets)}
    )
    if not weights:
        raise CalibrationError(f"targets must name at least one of {TARGETS}")
    for name, weight in weights.items():
        if name not in TARGETS:
            extra = (
                " (a pitch target needs the moment model, which this steady fit does not solve)"
                if name == "pitch"
                else ""
            )
            raise CalibrationError(f"targets must be among {TARGETS}, got {name!r}{extra}")
        if not (isinstance(weight, (int, float)) and math.isfinite(weight) and weight > 0):
            raise CalibrationError(f"target weight of {name!r} must be positive, got {weight!r}")
    return {k: float(v) for k, v in weights.items()}


@synchronized
def calibrate(
    model: GliderModel,
    data: FlightData,
    *,
    fit: Sequence[str],
    targets: str | Sequence[str] | Mapping[str, float] = ("vertical_speed",),
    mask: ArrayLike | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    p: ArrayLike | None = None,
    max_iterations: int = 100,
) -> CalibrationResult:
    """Fit the parameters ``fit`` (dotted names, e.g. 'coefficients.C_D0', 'mass.static_mass',
    'buoyancy.hull_volume') to the measured ``targets`` ({name: weight} or names:
    'vertical_speed' [m/s, up], 'speed_through_water') of ``data`` (xarray Dataset or pandas
    DataFrame with series pitch [rad], buoyancy_drive [cm^3] or net_buoyancy [kg], density
    [kg/m^3], pressure [Pa gauge], optionally temperature [deg C]; see ``load_flight_data``).
    ``mask``: boolean series of the samples to use (default all); samples without a steady glide
    are left out and counted. ``bounds`` {name: (lo, hi)} [SI] keep the iteration inside; ``p``
    the starting parameter vector (default the model's). Returns a :class:`CalibrationResult`.

    max_iterations: Levenberg-Marquardt iteration budget."""
    began = clock.process_time()
    import xarray as xr

    p0 = model.check_p(p).copy()
    fit = tuple(fit)
    if not fit or len(set(fit)) != len(fit):
        raise CalibrationError(f"fit must name distinct parameters, got {list(fit)}")
    try:
        index = [model.param_index(name) for name in fit]
    except GliderError as exc:
        raise CalibrationError(str(exc)) from None
    weights = _targets(targets)
    pitch = _series(data, "pitch")
    if pitch is None:
        raise CalibrationError("data must have a 'pitch' series [rad]")
    n = pitch.size
    inputs = {
        name: _series(data, name) for name in ("buoyancy_drive", "net_buoyancy", "density", "pressure", "temperature")
    }
    measured = {}
    for name in weights:
        series = _series(data, name)
        if series is None:
            raise CalibrationError(
                f"target {name!r} has no series in the data (have pitch, "
                f"{', '.join(k for k, v in inputs.items() if v is not None)})"
            )
        measured[name] = series
    use = np.ones(n, bool) if mask is None else np.asarray(mask, bool)
    if use.shape != (n,):
        raise CalibrationError(f"mask must be a boolean series of {n} samples, got shape {use.shape}")
    finite = np.isfinite(pitch) & np.all([np.isfinite(v) for v in measured.values()], axis=0)
    for v in inputs.values():
        if v is not None:
            finite &= np.isfinite(v)
    use &= finite
    if use.sum() <= len(fit):
        raise CalibrationError(f"{int(use.sum())} usable samples for {len(fit)} parameters: widen the mask")
    sel = np.nonzero(use)[0]
    kwargs = {k: (v[sel] if v is not None else None) for k, v in inputs.items()}
    pressure = kwargs["pressure"]
    env = sample_environment(
        model,
        sel.size,
        pitch=pitch[sel],
        net_buoyancy=kwargs["net_buoyancy"],
        buoyancy_drive=kwargs["buoyancy_drive"],
        density=kwargs["density"],
        pressure=0.0 if pressure is None else pressure,
        temperature=kwargs["temperature"],
        p=p0,
    )
    lo, hi = _bounds(bounds, fit, p0[index])
    target_rows = [OUTPUTS.index(name) for name in weights]
    sqrt_w = np.sqrt(np.array(list(weights.values())))
    meas = np.array([measured[name][sel] for name in weights])

    def evaluate(q, y0=None):
        p = p0.copy()
        p[index] = q
        try:
            model.vehicle_at(p)  # the fitted vehicle must stay valid
        except GliderError as exc:
            return None, str(exc)
        y, h, feasible, reason, d = solve_samples(model, env, p, y0, tuple(index))
        # a sample without a steady glide counts as modelled 0 (no steady flight, as gliderflight
        # does), so losing samples costs and the cost compares across iterates
        modelled = np.where(feasible, h[target_rows], 0.0)
        r = sqrt_w[:, None] * (modelled - meas)  # targets x samples
        J = np.zeros((len(target_rows), env.shape[1], len(index)))
        dy = -np.linalg.solve(d["G_y"][feasible], d["G_p"][feasible])  # m x 2 x k
        J[:, feasible] = np.einsum("mtj,mjk->tmk", d["h_y"][feasible][:, target_rows, :], dy) * sqrt_w[:, None, None]
        return {"p": p, "y": y, "h": h, "feasible": feasible, "reason": reason, "r": r, "J": J}, ""

    q = p0[index].copy()
    state, why = evaluate(q)
    if state is None:
        raise CalibrationError(f"the starting parameters are not a valid vehicle: {why}")
    if not state["feasible"].any():
        raise CalibrationError(
            f"no sample has a steady glide at the starting parameters: {state['reason'][0] or 'see steady_glides'}"
        )
    scale = np.maximum(np.abs(q), 1e-12)
    lam, status, iterations = 1e-6, "maximum iterations", 0

    def cost(st):
        return float(np.sum(st["r"] ** 2))

    for _ in range(max_iterations):
        r = state["r"].ravel()
        J = (state["J"] * scale).reshape(-1, len(fit))
        A, g = J.T @ J, J.T @ r
        accepted = negligible = False
        while lam < 1e12:
            step = -np.linalg.solve(A + lam * np.diag(np.maximum(np.diag(A), 1e-30)), g)
            predicted = -(g @ step)  # decrease of the cost's linear model
            if np.abs(step).max() <= STEP_TOL or predicted <= 1e-12 * float(r @ r):
                negligible = True  # the step or its predicted gain is negligible: converged
                break
            q_new = np.clip(q + step * scale, lo, hi)
            trial, _ = evaluate(q_new, state["y"])
            if trial is not None and cost(trial) <= cost(state):
                accepted = True
                break
            lam *= 10.0
        if not accepted:
            # no step lowers the cost although its linear model predicts a gain: not a minimum
            status = "converged" if negligible else "stalled (no descent step found)"
            break
        previous = cost(state)
        q, state, lam = q_new, trial, max(lam / 10.0, 1e-12)
        if previous - cost(state) <= 1e-14 * previous:
            status = "converged"
            break
    if not status.startswith("converged"):
        warnings.warn(
            f"calibrate: the fit did not converge ({status} after {iterations} iterations); the values "
            "are the last iterate",
            CalibrationWarning,
            stacklevel=2,
        )
    # statistics at the optimum, over the samples with a steady glide
    f = state["feasible"]
    if int(f.sum()) <= len(fit):
        reasons = sorted(set(state["reason"][~f]))[:3]
        raise CalibrationError(
            f"the fit ended where only {int(f.sum())} of {f.size} samples have a steady glide, no more than the "
            f"{len(fit)} fitted parameters {list(fit)}: no fit is returned (reasons: {reasons}); start closer "
            "(p=...), bound the parameters (bounds=...) or check the data"
        )
    J = (state["J"][:, f] * scale).reshape(-1, len(fit))
    r = state["r"][:, f].ravel()
    A = J.T @ J
    dof = max(r.size - len(fit), 1)
    sigma2 = float(r @ r) / dof
    notes = []
    lost = int((~f).sum())
    if lost > 0.1 * f.size:
        common = max(set(state["reason"][~f]), key=list(state["reason"][~f]).count)
        status += f"; {lost} of {f.size} masked samples have no steady glide at the fit ({common})"
        warnings.warn(
            f"calibrate: {lost} of {f.size} masked samples have no steady glide at the fitted values "
            f"({common}); the fit describes only the rest",
            CalibrationWarning,
            stacklevel=2,
        )
    column = np.sqrt(np.diag(A))
    dead = [fit[i] for i in np.nonzero(column <= 1e-12 * max(column.max(), 1e-300))[0]]
    if dead:
        notes.append(f"the targets do not depend on {dead}: not identifiable from these data")
    condition = float(np.linalg.cond(A)) if not dead else math.inf
    if condition > MAX_CONDITION:
        notes.append(
            f"the information matrix is near-singular (scaled condition number {condition:.3g} > "
            f"{MAX_CONDITION:g}): {list(fit)} are not separately identifiable"
        )
    try:
        cov_scaled = sigma2 * np.linalg.inv(A) if not dead else np.full(A.shape, np.nan)
    except np.linalg.LinAlgError:
        cov_scaled = np.full(A.shape, np.nan)
    cov = cov_scaled * np.outer(scale, scale)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    for i in range(len(fit)):
        for j in range(i + 1, len(fit)):
            if abs(corr[i, j]) > MAX_CORRELATION:
                notes.append(
                    f"{fit[i]} and {fit[j]} are correlated by {corr[i, j]:+.4f}: the data fix only a "
                    "combination of them"
                )
    identifiable = not notes
    if not identifiable:
        warnings.warn("; ".join(notes), IdentifiabilityWarning, stacklevel=2)
    # per-sample series on the whole record (every finite sample, in the mask or not)
    density_all = inputs["density"] if inputs["density"] is not None else np.full(n, model.value("water_density", p0))
    valid = finite & (np.abs(pitch) < math.pi / 2) & (density_all >= 900) & (density_all <= 1100)
    every = np.nonzero(valid)[0]
    kw_all = {k: (v[every] if v is not None else None) for k, v in inputs.items()}
    env_all = sample_environment(
        model,
        every.size,
        pitch=pitch[every],
        net_buoyancy=kw_all["net_buoyancy"],
        buoyancy_drive=kw_all["buoyancy_drive"],
        density=kw_all["density"],
        pressure=0.0 if kw_all["pressure"] is None else kw_all["pressure"],
        temperature=kw_all["temperature"],
        p=state["p"],
    )
    y_start = np.full((2, every.size), np.nan)
    y_start[:, np.searchsorted(every, sel)] = state["y"]  # warm where the fit has solved
    # the fit's kernel (built once: only the fitted entries are symbolic), not a new one for the fitted p
    _, h_all, feasible_all, reason_all, _ = solve_samples(model, env_all, state["p"], y_start, symbolic=tuple(index))
    full_used = np.zeros(n, bool)
    full_used[sel[f]] = True
    coords = {"time": _series(data, "time")} if _series(data, "time") is not None else {"sample": np.arange(n)}
    dim = next(iter(coords))
    out = {}
    for i, name in enumerate(OUTPUTS):
        values = np.full(n, np.nan)
        values[every[feasible_all]] = h_all[i, feasible_all]
        out[name] = (dim, values)
    feasible_full = np.zeros(n, bool)
    feasible_full[every] = feasible_all
    reason_full = np.where(finite, "pitch or density out of range", "non-finite data").astype(object)
    reason_full[every] = reason_all
    out["feasible"] = (dim, feasible_full)
    out["reason"] = (dim, reason_full)
    out["used"] = (dim, full_used)
    rms = {}
    for k, name in enumerate(weights):
        res = np.full(n, np.nan)
        res[sel[f]] = state["h"][target_rows[k], f] - meas[k, f]
        out[f"residual_{name}"] = (dim, res)
        rms[name] = float(np.sqrt(np.nanmean(res[full_used] ** 2)))
    modelled = xr.Dataset(out, coords=coords)
    fitted = {name: float(v) for name, v in zip(fit, q, strict=True)}
    return CalibrationResult(
        fit,
        fitted,
        {name: float(v) for name, v in zip(fit, p0[index], strict=True)},
        {name: float(v) for name, v in zip(fit, se, strict=True)},
        cov,
        corr,
        condition,
        identifiable,
        tuple(notes),
        weights,
        rms,
        int(full_used.sum()),
        modelled,
        state["p"],
        status,
        iterations,
        clock.process_time() - began,
    )
