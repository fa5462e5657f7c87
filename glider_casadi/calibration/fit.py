"""Calibration of a glider's steady-flight model on flight data by weighted least squares with
exact derivatives.

The steady glide of every sample (pitch imposed, surge and heave balanced, see
:mod:`glider_casadi.calibration.steady`) is G(y; q) = 0 with y = (V, alpha); implicit
differentiation gives dy/dq = -G_y^-1 G_q exactly, and a Levenberg-Marquardt iteration
on the weighted residuals of the targets (vertical speed, speed through water) uses it.

Parameters are entries of p by dotted name, or ``vbd_bias`` [cm^3]: an offset of the buoyancy
engine's volume (the samples' ``buoyancy_drive`` minus the bias, as the Seaglider basestation's
vbdbias), which is not a vehicle parameter. ``per={name: "dive" | "profile" | "segment"}`` fits
a parameter once per group (:mod:`glider_casadi.calibration.groups`) and the others once for the
whole record, with the covariance of all of them. The statistics and the identifiability
judgement are in :mod:`glider_casadi.calibration.identifiability`.
"""

from __future__ import annotations

import math
import time as clock
import warnings
from collections.abc import Mapping, Sequence
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike
from scipy import sparse

from glider_casadi.calibration.groups import KINDS, segment_labels
from glider_casadi.calibration.identifiability import fit_statistics
from glider_casadi.calibration.result import CalibrationResult
from glider_casadi.calibration.steady import OUTPUTS, input_mask, model_form, sample_environment, solve_samples
from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import CalibrationError, CalibrationWarning, GliderError, IdentifiabilityWarning

# an xarray Dataset or a pandas DataFrame with the named series (pandas is optional, so not named here)
FlightData: TypeAlias = Any

TARGETS = ("vertical_speed", "speed_through_water")
DATA_PARAMETERS = {"vbd_bias": "cm^3"}  # fitted quantities that are not entries of p
STEP_TOL = 1e-9  # relative parameter step at convergence
INPUTS = ("buoyancy_drive", "net_buoyancy", "density", "pressure", "temperature")

__all__ = ["CalibrationResult", "calibrate"]


def _series(data, name: str):
    """A named series of an xarray Dataset or pandas DataFrame as floats, None when absent."""
    if hasattr(data, "data_vars"):
        if name in data.data_vars or name in data.coords:
            return np.asarray(data[name].values, float)
        return None
    if hasattr(data, "columns"):
        return np.asarray(data[name].to_numpy(), float) if name in data.columns else None
    raise CalibrationError(f"data must be an xarray.Dataset or a pandas.DataFrame, got {type(data).__name__}")


def _bias_start(data) -> float:
    """The start of vbd_bias [cm^3]: the data's ``vbd_bias`` attribute (sg_cal_vbdbias of a
    Seaglider record, see load_flight_data), else 0."""
    value = getattr(data, "attrs", {}).get("vbd_bias", 0.0)
    try:
        bias = float(value)
    except (TypeError, ValueError):
        raise CalibrationError(f"the data's vbd_bias attribute must be a number [cm^3], got {value!r}") from None
    if not math.isfinite(bias):
        raise CalibrationError(f"the data's vbd_bias attribute must be finite [cm^3], got {value!r}")
    return bias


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


def _column_bounds(bounds, fit, columns, start) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds per column (a grouped parameter's bounds apply to every group)."""
    bounds = dict(bounds or {})
    unknown = [k for k in bounds if k not in fit]
    if unknown:
        raise CalibrationError(f"bounds name parameters that are not fitted: {unknown} (fit: {list(fit)})")
    lo = np.full(len(columns), -np.inf)
    hi = np.full(len(columns), np.inf)
    for i, (name, _) in enumerate(columns):
        if name not in bounds:
            continue
        try:
            lo[i], hi[i] = (float(v) for v in bounds[name])
        except (TypeError, ValueError):
            raise CalibrationError(f"bounds[{name!r}] must be (lo, hi), got {bounds[name]!r}") from None
        if not lo[i] < hi[i]:
            raise CalibrationError(f"bounds[{name!r}] must have lo < hi, got {bounds[name]!r}")
        if not lo[i] <= start[i] <= hi[i]:
            raise CalibrationError(
                f"the starting {name} = {start[i]:.6g} is outside its bounds {bounds[name]!r}: "
                "start inside them (p=...)"
            )
    return lo, hi


def _labels(data, kind: str, n: int) -> np.ndarray:
    """Group labels of every sample (see :mod:`glider_casadi.calibration.groups`)."""
    return segment_labels(
        kind,
        time=_series(data, "time") if _series(data, "time") is not None else np.arange(n, dtype=float),
        pressure=_series(data, "pressure"),
        dive=_series(data, "dive"),
    )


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
    per: Mapping[str, str] | None = None,
) -> CalibrationResult:
    """Fit the parameters ``fit`` (dotted names, e.g. 'coefficients.C_D0', 'mass.static_mass',
    'buoyancy.hull_volume', or 'vbd_bias' [cm^3], an offset of the engine's volume) to the
    measured ``targets`` ({name: weight} or names: 'vertical_speed' [m/s, up],
    'speed_through_water') of ``data`` (xarray Dataset or pandas DataFrame with series pitch
    [rad], buoyancy_drive [cm^3] or net_buoyancy [kg], density [kg/m^3], pressure [Pa gauge],
    optionally temperature [deg C], time [s] and dive; see ``load_flight_data``). A
    ``net_buoyancy`` series is the LOCAL net buoyancy m - rho V of each sample in its own water
    (as in :func:`steady_glides`), not the model's ballast setting at ``reference_density``
    (m0_local = m0_setting + (rho_ref - rho) V_ref for a pumped hull without compression).
    ``per`` {name: "dive" | "profile" | "segment"}: parameters fitted once per group (names not
    in ``fit`` are added), the rest once for the record. ``mask``: boolean series of the samples
    to use (default all); samples without inputs or without a steady glide are left out and
    counted. ``bounds`` {name: (lo, hi)} keep the iteration inside; ``p`` the starting parameter
    vector (default the model's; vbd_bias starts at the data's ``vbd_bias`` attribute, a Seaglider
    record's sg_cal_vbdbias [cm^3], else 0). Returns a :class:`CalibrationResult`.

    max_iterations: Levenberg-Marquardt iteration budget."""
    began = clock.process_time()
    import xarray as xr

    p0 = model.check_p(p).copy()
    per = dict(per or {})
    fit = tuple(fit) + tuple(name for name in per if name not in tuple(fit))
    if not fit or len(set(fit)) != len(fit):
        raise CalibrationError(f"fit must name distinct parameters, got {list(fit)}")
    for name, kind in per.items():
        if kind not in KINDS:
            raise CalibrationError(f"per[{name!r}] must be one of {KINDS}, got {kind!r}")
    kernel_names = [name for name in fit if name not in DATA_PARAMETERS]
    try:
        index = [model.param_index(name) for name in kernel_names]
    except GliderError as exc:
        raise CalibrationError(f"{exc} (or a data parameter: {sorted(DATA_PARAMETERS)})") from None
    weights = _targets(targets)
    pitch = _series(data, "pitch")
    if pitch is None:
        raise CalibrationError("data must have a 'pitch' series [rad]")
    n = pitch.size
    inputs = {name: _series(data, name) for name in INPUTS}
    if "vbd_bias" in fit and inputs["buoyancy_drive"] is None:
        raise CalibrationError("vbd_bias offsets the engine's volume: the data need a 'buoyancy_drive' series [cm^3]")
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
    finite, missing_reason = input_mask(pitch, inputs)
    finite &= np.all([np.isfinite(v) for v in measured.values()], axis=0)
    use &= finite
    if use.sum() <= len(fit):
        raise CalibrationError(f"{int(use.sum())} usable samples for {len(fit)} parameters: widen the mask")
    sel = np.nonzero(use)[0]
    m = sel.size
    kwargs = {k: (v[sel] if v is not None else None) for k, v in inputs.items()}
    env = sample_environment(
        model,
        m,
        pitch=pitch[sel],
        net_buoyancy=kwargs["net_buoyancy"],
        buoyancy_drive=kwargs["buoyancy_drive"],
        density=kwargs["density"],
        pressure=0.0 if kwargs["pressure"] is None else kwargs["pressure"],
        temperature=kwargs["temperature"],
        p=p0,
    )
    # the fitted columns: (name, group label or None) and the samples each acts on
    labels_all = {kind: _labels(data, kind, n) for kind in set(per.values())}
    has_dives = inputs["pressure"] is not None or _series(data, "dive") is not None
    dive_all = _labels(data, "dive", n) if has_dives else None
    columns: list[tuple[str, int | None]] = []
    members: list[np.ndarray] = []
    for name in fit:
        if name in per:
            lab = labels_all[per[name]][sel]
            for g in np.unique(lab):
                columns.append((name, int(g)))
                members.append(lab == g)
        else:
            columns.append((name, None))
            members.append(np.ones(m, bool))
    k = len(index)
    local = [kernel_names.index(name) if name in kernel_names else k for name, _ in columns]
    bias0 = _bias_start(data)
    start = np.array([bias0 if name in DATA_PARAMETERS else p0[model.param_index(name)] for name, _ in columns])
    names = [name if g is None else f"{name}[{per[name]} {g}]" for name, g in columns]
    lo, hi = _column_bounds(bounds, fit, columns, start)
    grouped_kernel = any(g is not None and name in kernel_names for name, g in columns)
    member_index = [np.nonzero(mask_c)[0] for mask_c in members]
    n_targets = len(weights)
    j_rows = np.concatenate([t * m + idx for idx in member_index for t in range(n_targets)])
    j_cols = np.concatenate([np.full(idx.size, c) for c, idx in enumerate(member_index) for t in range(n_targets)])
    has_bias = "vbd_bias" in fit
    target_rows = [OUTPUTS.index(name) for name in weights]
    sqrt_w = np.sqrt(np.array(list(weights.values())))
    meas = np.array([measured[name][sel] for name in weights])

    def expand(q):
        """p (global entries), per-sample kernel columns (or None) and the per-sample VBD bias."""
        p = p0.copy()
        arg = np.repeat(p0[index][:, None], m, axis=1) if grouped_kernel else None
        bias = np.zeros(m)
        for c, (name, g) in enumerate(columns):
            if name == "vbd_bias":
                bias[members[c]] = q[c]
            elif g is None:
                p[index[local[c]]] = q[c]
                if arg is not None:
                    arg[local[c]] = q[c]
            else:
                arg[local[c], members[c]] = q[c]
        return p, arg, bias

    def evaluate(q, y0=None):
        p, arg, bias = expand(q)
        try:
            model.vehicle_at(p)  # the fitted vehicle must stay valid
            for c, (name, g) in enumerate(columns):
                if g is not None and name in kernel_names:
                    trial = p.copy()
                    trial[index[local[c]]] = q[c]
                    model.vehicle_at(trial)
        except GliderError as exc:
            return None, str(exc)
        env_q = env
        if has_bias:
            env_q = env.copy()
            env_q[1] = env[1] - bias
        y, h, feasible, reason, d = solve_samples(
            model, env_q, p, y0, tuple(index), columns=arg, drive_sensitivity=has_bias
        )
        # a sample without a steady glide counts as modelled 0 (no steady flight, as gliderflight
        # does), so losing samples costs and the cost compares across iterates
        modelled = np.where(feasible, h[target_rows], 0.0)
        r = sqrt_w[:, None] * (modelled - meas)  # targets x samples
        G_local = d["G_p"]
        if has_bias:
            G_local = np.concatenate([G_local, -d["G_drive"].T[:, :, None]], axis=2)  # m x 2 x (k + 1)
        dh = np.zeros((m, len(target_rows), G_local.shape[2]))
        dy = -np.linalg.solve(d["G_y"][feasible], G_local[feasible])
        dh[feasible] = np.einsum("mtj,mjk->mtk", d["h_y"][feasible][:, target_rows, :], dy)
        # the Jacobian (targets x samples rows, columns) is sparse: a grouped column acts on its group only
        vals = [dh[idx, t, local[c]] * sqrt_w[t] for c, idx in enumerate(member_index) for t in range(n_targets)]
        J = sparse.csr_matrix((np.concatenate(vals), (j_rows, j_cols)), shape=(n_targets * m, len(columns)))
        state = {"p": p, "arg": arg, "bias": bias, "y": y, "h": h, "feasible": feasible, "reason": reason}
        return {**state, "r": r, "J": J}, ""

    q = start.copy()
    state, why = evaluate(q)
    if state is None:
        raise CalibrationError(f"the starting parameters are not a valid vehicle: {why}")
    if not state["feasible"].any():
        raise CalibrationError(
            f"no sample has a steady glide at the starting parameters: {state['reason'][0] or 'see steady_glides'}"
        )
    scale = np.where(np.abs(q) > 0, np.abs(q), 1.0)
    lam, status, iterations = 1e-6, "maximum iterations", 0

    def cost(st):
        return float(np.sum(st["r"] ** 2))

    for _ in range(max_iterations):
        r = state["r"].ravel()
        J = state["J"] @ sparse.diags(scale)
        A, g = (J.T @ J).toarray(), J.T @ r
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
        iterations += 1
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
    if int(f.sum()) <= len(columns):
        reasons = sorted(set(state["reason"][~f]))[:3]
        raise CalibrationError(
            f"the fit ended where only {int(f.sum())} of {f.size} samples have a steady glide, no more than the "
            f"{len(columns)} fitted parameters {names[:6]}: no fit is returned (reasons: {reasons}); start closer "
            "(p=...), bound the parameters (bounds=...) or check the data"
        )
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
    empty = [names[c] for c in range(len(columns)) if not (members[c] & f).any()]
    rows_f = np.concatenate([t * m + np.nonzero(f)[0] for t in range(n_targets)])
    J = state["J"][rows_f] @ sparse.diags(scale)
    cov, se, corr, condition, notes = fit_statistics(J, state["r"][:, f].ravel(), scale, names, q, start)
    if empty:
        notes.insert(0, f"{empty} act on no sample with a steady glide")
    identifiable = not notes
    if not identifiable:
        warnings.warn("; ".join(notes), IdentifiabilityWarning, stacklevel=2)
    # the per-sample series on the whole record (every finite sample, in the mask or not)
    p_fit, _, _ = expand(q)
    groups: dict[str, dict[int, float]] = {}
    group_se: dict[str, dict[int, float]] = {}
    for c, (name, g) in enumerate(columns):
        if g is not None:
            groups.setdefault(name, {})[g] = float(q[c])
            group_se.setdefault(name, {})[g] = float(se[c])
    for name in groups:
        if name in kernel_names:
            p_fit[model.param_index(name)] = float(np.mean(list(groups[name].values())))
    every = np.nonzero(finite)[0]  # inputs valid (input_mask) and a measured target
    kw_all = {k: (v[every] if v is not None else None) for k, v in inputs.items()}
    arg_all = np.repeat(p_fit[index][:, None], every.size, axis=1) if grouped_kernel else None
    bias_all = np.zeros(every.size)
    for name, values in groups.items():  # a sample of a group not fitted takes the groups' mean
        lab = labels_all[per[name]][every]
        for g_label in np.unique(lab):
            value = values.get(int(g_label), float(np.mean(list(values.values()))))
            if name == "vbd_bias":
                bias_all[lab == g_label] = value
            else:
                arg_all[kernel_names.index(name), lab == g_label] = value  # type: ignore[index]
    if has_bias and "vbd_bias" not in groups:
        bias_all[:] = q[[c for c, (nm, _) in enumerate(columns) if nm == "vbd_bias"][0]]
    drive_all = kw_all["buoyancy_drive"]
    env_all = sample_environment(
        model,
        every.size,
        pitch=pitch[every],
        net_buoyancy=kw_all["net_buoyancy"],
        buoyancy_drive=None if drive_all is None else drive_all - bias_all,
        density=kw_all["density"],
        pressure=0.0 if kw_all["pressure"] is None else kw_all["pressure"],
        temperature=kw_all["temperature"],
        p=p_fit,
    )
    y_start = np.full((2, every.size), np.nan)
    y_start[:, np.searchsorted(every, sel)] = state["y"]  # warm where the fit has solved
    # the fit's kernel (built once: only the fitted entries are symbolic), not a new one for the fitted p
    _, h_all, feasible_all, reason_all, _ = solve_samples(
        model, env_all, p_fit, y_start, symbolic=tuple(index), columns=arg_all
    )
    full_used = np.zeros(n, bool)
    full_used[sel[f]] = True
    coords = {"time": _series(data, "time")} if _series(data, "time") is not None else {"sample": np.arange(n)}
    dim = next(iter(coords))
    out: dict[str, Any] = {}
    for i, name in enumerate(OUTPUTS):
        values_i = np.full(n, np.nan)
        values_i[every[feasible_all]] = h_all[i, feasible_all]
        out[name] = (dim, values_i)
    feasible_full = np.zeros(n, bool)
    feasible_full[every] = feasible_all
    reason_full = np.where(missing_reason == "", "missing target", missing_reason).astype(object)
    reason_full[every] = reason_all
    out["feasible"] = (dim, feasible_full)
    out["reason"] = (dim, reason_full)
    out["used"] = (dim, full_used)
    if dive_all is not None:
        out["dive"] = (dim, dive_all)
    rms, rms_by_dive = {}, {}
    for t, name in enumerate(weights):
        res = np.full(n, np.nan)
        res[sel[f]] = state["h"][target_rows[t], f] - meas[t, f]
        out[f"residual_{name}"] = (dim, res)
        rms[name] = float(np.sqrt(np.nanmean(res[full_used] ** 2)))
        if dive_all is not None:
            rms_by_dive[name] = {
                int(g): float(np.sqrt(np.mean(res[full_used & (dive_all == g)] ** 2)))
                for g in np.unique(dive_all[full_used])
            }
    modelled = xr.Dataset(out, coords=coords)
    return CalibrationResult(
        fit=fit,
        values={nm: float(v) for nm, v in zip(names, q, strict=True)},
        initial={nm: float(v) for nm, v in zip(names, start, strict=True)},
        standard_errors={nm: float(v) for nm, v in zip(names, se, strict=True)},
        covariance=cov,
        correlation=corr,
        condition_number=condition,
        identifiable=identifiable,
        warnings=tuple(notes),
        targets=weights,
        rms=rms,
        n_samples=int(full_used.sum()),
        modelled=modelled,
        p=p_fit,
        status=status,
        iterations=iterations,
        time_s=clock.process_time() - began,
        columns=tuple(names),
        groups=groups,
        group_standard_errors=group_se,
        per=per,
        rms_by_dive=rms_by_dive,
        form=model_form(model, p_fit),
    )
