"""Steady flight over arrays of measured samples (the steady-flight model glider operators fit):
pitch imposed, surge and heave balanced, no moment balance (the sliding mass is free), at each
sample's water density; net buoyancy given, or from the buoyancy model and the engine's volume.

Newton over all samples at once (one mapped CasADi call per iteration), from a start on the small-angle
branch read off a table of the hydrodynamic force over the angle of attack. Samples without a
steady glide are flagged with the reason, never raised. The branch starts at alpha = 0 (a heavy
glider at alpha >= 0), which assumes zero lift at zero angle of attack (C_L0 = 0, as in the
shipped presets); the trim solvers measure it from the zero-lift angle instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.arguments import float_array
from glider_casadi.buoyancy_forms import net_buoyancy_expression
from glider_casadi.coefficient_forms import describe_forms
from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import CalibrationError
from glider_casadi.parameters import with_parameters
from glider_casadi.symbols import sx_model
from glider_casadi.trim.point import steady_state
from glider_casadi.vehicle import FlightCoefficients

if TYPE_CHECKING:
    import xarray as xr

NEWTON_TOL = 1e-10  # on the residual scaled by the net buoyancy's weight
MAX_NEWTON = 15
TABLE_POINTS = 721


@dataclass(frozen=True)
class SteadyKernel:
    """Functions of one sample, built once per model: ``newton(y, env, p) -> (G, dG/dy)`` and
    ``outputs(y, env, p) -> (h, dh/dy)``, y = [V, alpha], env = [pitch, drive_cc, m0, rho, P, T,
    use_drive]; G the surge and heave force rows scaled by the net buoyancy's weight;
    h = [vertical speed (up), speed through water, angle of attack, horizontal speed,
    flight-path angle, net buoyancy]; ``map("sensitivity", n)``: (y, env, p) -> dG/dp over
    the kernel's symbolic parameter entries."""

    newton: ca.Function
    outputs: ca.Function
    force_table: ca.Function
    m0: ca.Function
    G: ca.SX
    y: ca.SX
    env: ca.SX
    p: ca.SX
    mapped: dict

    def map(self, name: str, n: int, index: tuple[int, ...] = ()) -> ca.Function:
        """A mapped function over n samples, built once per (name, n, index)."""
        key = (name, n, index)
        if key not in self.mapped:
            if len(self.mapped) > 32:
                self.mapped.clear()
            if name == "sensitivity":  # with respect to every entry of the (folded) parameter argument
                base = ca.Function("steady_sensitivity", [self.y, self.env, self.p], [ca.jacobian(self.G, self.p)])
            elif name == "drive_sensitivity":  # with respect to the engine's volume (env[1])
                d_drive = ca.jacobian(self.G, self.env)[:, 1]
                base = ca.Function("drive_sensitivity", [self.y, self.env, self.p], [d_drive])
            else:
                base = getattr(self, name)
            self.mapped[key] = base.map(n)
        return self.mapped[key]


OUTPUTS = (
    "vertical_speed",
    "speed_through_water",
    "angle_of_attack",
    "horizontal_speed",
    "flight_path_angle",
    "net_buoyancy",
)


def _kernel(model: GliderModel, p: np.ndarray, index: tuple[int, ...] | None) -> SteadyKernel:
    """The kernel of ``model``; with ``index``, every entry of ``p`` but those is folded in as a
    number (several times fewer operations per sample) and the functions take p[index]."""
    key = (
        ("steady_kernel",)
        if index is None
        else ("steady_kernel", tuple(index), np.where(np.isin(np.arange(p.size), index), 0.0, p).tobytes())
    )
    cache = model.cache.setdefault("steady_kernels", {})
    if key in cache:
        return cache[key]
    if len(cache) > 8:
        cache.clear()
    base = sx_model(model)
    y, env = ca.SX.sym("y", 2), ca.SX.sym("env", 7)
    if index is None:
        p_arg = p_full = ca.SX.sym("p", len(model.param_names))
    else:
        p_arg = ca.SX.sym("q", len(index))
        entries = [ca.SX(float(v)) for v in p]
        for i, k in enumerate(index):
            entries[k] = p_arg[i]
        p_full = ca.vertcat(*entries)
    theta, drive, m0_given, rho, pressure, temperature, use_drive = (env[i] for i in range(7))
    # the sample's water; the net buoyancy m0 is the sample's own (the model's reference state
    # is set to the sample's water, so the model adds no density or compression change to it)
    entries = ca.vertsplit(p_full)
    entries[model.param_index("water_density")] = entries[model.param_index("reference_density")] = rho
    entries[model.param_index("sea.pressure")] = ca.SX(0.0)
    if model.vehicle.buoyancy is not None:
        entries[model.param_index("sea.temperature")] = entries[model.param_index("buoyancy.reference_temperature")]
    p_sample = ca.vertcat(*entries)
    vsym = with_parameters(model.vehicle, p_sample)
    if model.vehicle.buoyancy is not None:
        m0 = use_drive * net_buoyancy_expression(vsym, drive, rho, pressure, temperature) + (1 - use_drive) * m0_given
    else:
        m0 = m0_given
    speed, alpha = y[0], y[1]
    x = steady_state(speed, alpha, 0.0, 0.0, theta, 0.0)
    nominal = model.nominal_inputs()
    u = ca.vertcat(*[m0 if n == "net_buoyancy" else nominal[n] for n in model.input_names])
    force = base.F(x, u, p_sample)
    scale = vsym.gravity * ca.sqrt(m0**2 + 1e-6)
    G = ca.vertcat(force[0], force[2]) / scale
    gamma = theta - alpha
    h = ca.vertcat(speed * ca.sin(gamma), speed, alpha, speed * ca.cos(gamma), gamma, m0)
    newton = ca.Function("steady_newton", [y, env, p_arg], [G, ca.jacobian(G, y)], ["y", "env", "p"], ["G", "G_y"])
    outputs = ca.Function("steady_outputs", [y, env, p_arg], [h, ca.jacobian(h, y)], ["y", "env", "p"], ["h", "h_y"])
    # hydrodynamic force in body axes at unit speed (no rotation: no Coriolis force), over alpha
    a = ca.SX.sym("alpha")
    tau, coriolis, _, _ = base.terms(steady_state(1.0, a, 0.0, 0.0, 0.0, 0.0), ca.DM(model.input_vector()), p_full)
    table = ca.Function("force_table", [a, p_arg], [ca.vertcat(tau[0] + coriolis[0], tau[2] + coriolis[2])])
    kernel = SteadyKernel(newton, outputs, table, ca.Function("net_buoyancy", [env, p_arg], [m0]), G, y, env, p_arg, {})
    cache[key] = kernel
    return kernel


def _pitch_reason(heavy: bool, theta: float, limit: float) -> str:
    """Why a sample's pitch has no steady glide: what the net buoyancy needs and what was given."""
    if heavy:
        need = f"pitch {math.degrees(limit):+.3g} deg or below (descending)"
    else:
        need = f"pitch {math.degrees(limit):+.3g} deg or above (climbing)"
    return (
        f"a {'heavy' if heavy else 'light'} glider (net buoyancy {'> 0' if heavy else '< 0'}) glides steadily "
        f"within max_angle_of_attack only at {need}, got pitch {math.degrees(theta):+.3g} deg"
    )


def _branch_start(model: GliderModel, kernel: SteadyKernel, theta, m0, rho, p, arg):
    """Start (V, alpha) on the small-angle branch for each sample, and the reason where none exists."""
    a_max = model.value("max_angle_of_attack", p)
    alphas = np.linspace(-a_max, a_max, TABLE_POINTS)
    f = np.array(kernel.map("force_table", TABLE_POINTS)(alphas, arg))  # 2 x n: body x and z at V = 1
    fx, fz = f[0], f[1]
    pitch_dive = np.arctan2(fx, -fz)  # pitch at which the force is vertical and upward (heavy glider)
    pitch_climb = np.arctan2(-fx, fz)  # ... and downward (light glider)
    zero = TABLE_POINTS // 2
    alpha0 = np.full(theta.shape, np.nan)
    reason = np.full(theta.shape, "", dtype=object)
    for heavy, pitch_of in ((True, pitch_dive), (False, pitch_climb)):
        side = slice(zero, None) if heavy else slice(zero, None, -1)
        a_side, t_side = alphas[side], np.unwrap(pitch_of[side])
        # the small-angle branch: from alpha = 0 to where the pitch turns (d gamma / d alpha = -1,
        # a little beyond the best lift/drag)
        turn = int(np.argmax(t_side)) if heavy else int(np.argmin(t_side))
        a_branch, t_branch = a_side[: turn + 1], t_side[: turn + 1]
        limit = t_branch[-1]
        sel = (m0 > 0) if heavy else (m0 < 0)
        if heavy:
            ok = sel & (theta <= limit)
            alpha0[ok] = np.interp(theta[ok], t_branch, a_branch)
        else:
            ok = sel & (theta >= limit)
            alpha0[ok] = np.interp(-theta[ok], -t_branch, a_branch)
        for i in np.nonzero(sel & ~ok)[0]:
            reason[i] = _pitch_reason(heavy, float(theta[i]), float(limit))
    reason[m0 == 0] = "zero net buoyancy: no steady glide"
    force = np.hypot(np.interp(alpha0, alphas, fx), np.interp(alpha0, alphas, fz))
    rho_ref = model.value("water_density", p)
    speed0 = np.sqrt(np.abs(m0) * model.value("gravity", p) / (force * rho / rho_ref))
    return np.vstack([speed0, alpha0]), reason


def solve_samples(
    model: GliderModel,
    env: np.ndarray,
    p: np.ndarray,
    y0: np.ndarray | None = None,
    sensitivity: tuple[int, ...] = (),
    symbolic: tuple[int, ...] | None = None,
    columns: np.ndarray | None = None,
    drive_sensitivity: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Vectorised steady glides of the samples ``env`` (7 x n, see SteadyKernel): y (2 x n),
    outputs h (6 x n), feasible mask, reason strings, and the derivatives at y (G_y, h_y and,
    for the parameter entries ``sensitivity``, G_p; with ``drive_sensitivity``, G_drive, the
    derivative by the engine's volume). ``symbolic``: the entries of p the kernel keeps symbolic
    (default ``sensitivity``), so calls that differ only there share one kernel. ``columns``:
    the values of those entries per sample (len(index) x n) instead of p's (grouped fits)."""
    index = tuple(sensitivity if symbolic is None else symbolic)  # all others are folded in as numbers
    kernel = _kernel(model, p, index)
    arg = p[list(index)] if columns is None else np.asarray(columns, float)
    n = env.shape[1]
    theta, drive, m0_given, rho, pressure, temperature, use_drive = env
    fn, out = kernel.map("newton", n), kernel.map("outputs", n)
    m0 = np.array(kernel.map("m0", n)(env, arg)).ravel()
    table_arg = arg if arg.ndim == 1 or arg.shape[1] == 1 else arg.mean(axis=1)  # a start: one table
    start, reason = _branch_start(model, kernel, theta, m0, rho, p, table_arg)
    y = start if y0 is None else np.where(np.isfinite(y0).all(axis=0) & (reason == ""), y0, start)
    active = reason == ""
    y[:, ~active] = 1.0  # placeholders, never reported
    for iteration in range(MAX_NEWTON + 1):
        G, G_y = (np.array(v) for v in fn(y, env, arg))
        G_y = G_y.reshape(2, n, 2).transpose(1, 0, 2)  # n x 2 x 2
        norm = np.abs(G).max(axis=0)
        todo = active & (norm > NEWTON_TOL)
        if not todo.any() or iteration == MAX_NEWTON:
            break
        step = np.zeros((2, n))
        singular = todo & ~(np.abs(np.linalg.det(G_y)) > 1e-300)
        if singular.any():  # flagged one by one, the others go on
            reason[singular] = "singular steady-flight Jacobian"
            active &= ~singular
            todo &= ~singular
        step[:, todo] = np.linalg.solve(G_y[todo], -G[:, todo].T[..., None])[..., 0].T
        y[:, todo] += step[:, todo]
        y[0] = np.where(todo, np.maximum(y[0], 1e-3), y[0])
    h, h_y = (np.array(v) for v in out(y, env, arg))
    k = len(sensitivity)
    if k and tuple(sensitivity) != index:
        raise CalibrationError("sensitivity must name the kernel's symbolic entries")  # programming error
    G_p = np.array(kernel.map("sensitivity", n)(y, env, arg)) if k else np.zeros((2, n * 0))
    G_drive = np.array(kernel.map("drive_sensitivity", n)(y, env, arg)) if drive_sensitivity else np.zeros((2, 0))
    a_max = model.value("max_angle_of_attack", p)
    converged = active & (norm <= 1e3 * NEWTON_TOL) & np.isfinite(norm)
    reason[active & ~converged] = "Newton did not converge on the small-angle branch"
    heavy_ok = (m0 > 0) & (y[1] >= 0) | (m0 < 0) & (y[1] <= 0)
    bad_branch = converged & (~heavy_ok | (np.abs(y[1]) > a_max) | (y[0] <= 0))
    reason[bad_branch] = (
        "the solution left the small-angle branch (angle of attack of the wrong sign or beyond max_angle_of_attack)"
    )
    feasible = converged & ~bad_branch
    y = np.where(feasible, y, np.nan)  # a warm start only where a steady glide was found
    derivatives = {
        "G_drive": G_drive,
        "G_y": G_y,
        "G_p": G_p.reshape(2, n, k).transpose(1, 0, 2),
        "h_y": h_y.reshape(6, n, 2).transpose(1, 0, 2),
    }
    return y, h, feasible, reason, derivatives


def sample_environment(
    model: GliderModel,
    n: int,
    *,
    pitch: ArrayLike,
    net_buoyancy: ArrayLike | None = None,
    buoyancy_drive: ArrayLike | None = None,
    density: ArrayLike | None = None,
    pressure: ArrayLike = 0.0,
    temperature: ArrayLike | None = None,
    p: ArrayLike | None = None,
) -> np.ndarray:
    """The 7 x n environment matrix of :func:`solve_samples` from named arrays (scalars broadcast)."""
    vehicle = model.vehicle_at(p)
    if (net_buoyancy is None) == (buoyancy_drive is None):
        raise CalibrationError("give exactly one of net_buoyancy [kg] or buoyancy_drive [cm^3]")
    if buoyancy_drive is not None and vehicle.buoyancy is None:
        raise CalibrationError(
            f"buoyancy_drive needs a vehicle with a [buoyancy] model; '{vehicle.name}' has none "
            "(give net_buoyancy in kg)"
        )
    density = vehicle.water_density if density is None else density
    temperature = (
        (vehicle.buoyancy.reference_temperature if vehicle.buoyancy is not None else 10.0)
        if temperature is None
        else temperature
    )
    use_drive = 0.0 if buoyancy_drive is None else 1.0
    columns: list[Any] = [
        pitch,
        0.0 if buoyancy_drive is None else buoyancy_drive,
        0.0 if net_buoyancy is None else net_buoyancy,
        density,
        pressure,
        temperature,
        use_drive,
    ]
    env = np.zeros((7, n))
    names = ("pitch", "buoyancy_drive", "net_buoyancy", "density", "pressure", "temperature", "")
    for i, (name, value) in enumerate(zip(names, columns, strict=True)):
        arr = float_array(value, name or "p", CalibrationError)
        if arr.ndim > 1 or arr.size not in (1, n):
            raise CalibrationError(f"{name} must be a scalar or a series of {n} samples, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise CalibrationError(f"{name} must be finite, got {int((~np.isfinite(arr)).sum())} non-finite samples")
        env[i] = arr
    if np.any((env[3] < 900) | (env[3] > 1100)):
        raise CalibrationError(
            f"density must be within [900, 1100] kg/m^3, got {env[3].min():.6g} .. {env[3].max():.6g}"
        )
    if np.any(np.abs(env[0]) >= math.pi / 2):
        raise CalibrationError("pitch must be within (-90, 90) deg (radians expected)")
    return env


def model_form(model: GliderModel, p: np.ndarray | None = None) -> str:
    """The steady-flight model's form in one line: force laws and buoyancy law."""
    vehicle = model.vehicle_at(p)
    c = vehicle.coefficients
    if isinstance(c, FlightCoefficients):
        forces = describe_forms(c)
    elif c is not None:
        forces = "K coefficients: D = (K_D0 + K_D a^2) V^2, L = (K_L0 + K_L a) V^2, a in rad"
    else:
        forces = "geometry build-up (hull, wing and tails)"
    b = vehicle.buoyancy
    if b is None:
        return forces + "; net buoyancy given"
    law = (
        "exp(-kappa P + a_T (T - T_ref))"
        if getattr(b, "compression", "linear") == "exponential"
        else ("1 - kappa P + a_T (T - T_ref)")
    )
    pumped = "(V_h + V_bp) f" if getattr(b, "compress_pumped_volume", False) else "V_h f + V_bp"
    return f"{forces}; buoyancy m - rho V, V = {pumped}, f = {law}"


def input_mask(pitch: np.ndarray, inputs: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Samples whose inputs are all finite with |pitch| < 90 deg and density in [900, 1100] kg/m^3,
    and the reason of the others ("missing input: density" ...): the rule steady_glides and
    calibrate share (a scalar applies to every sample)."""
    pitch = np.atleast_1d(np.asarray(pitch, float))
    n = pitch.size
    bad = {}
    for name, value in {"pitch": pitch, **inputs}.items():
        if value is None:
            continue
        arr = np.asarray(value, float)
        if arr.size == 1:
            bad[name] = np.full(n, not bool(np.isfinite(arr).all()))
        elif arr.shape == (n,):
            bad[name] = ~np.isfinite(arr)
    finite = ~np.any(list(bad.values()), axis=0)
    reason = np.full(n, "", dtype=object)
    for i in np.nonzero(~finite)[0]:
        reason[i] = "missing input: " + ", ".join(k for k, v in bad.items() if v[i])
    with np.errstate(invalid="ignore"):
        steep = finite & (np.abs(pitch) >= math.pi / 2)
        density = inputs.get("density")
        odd = np.zeros(n, bool)
        if density is not None and np.ndim(density) == 1 and np.size(density) == n:  # a series (a scalar
            rho = np.asarray(density, float)  # out of range is an argument error, raised)
            odd = finite & ((rho < 900) | (rho > 1100))
    reason[steep] = "pitch beyond +-90 deg (radians expected)"
    reason[odd & ~steep] = "density outside [900, 1100] kg/m^3"
    return finite & ~steep & ~odd, reason


@synchronized
def steady_glides(
    model: GliderModel,
    *,
    pitch: ArrayLike,
    net_buoyancy: ArrayLike | None = None,
    buoyancy_drive: ArrayLike | None = None,
    density: ArrayLike | None = None,
    pressure: ArrayLike = 0.0,
    temperature: ArrayLike | None = None,
    p: ArrayLike | None = None,
    time: ArrayLike | None = None,
) -> xr.Dataset:
    """Steady glides at measured pitch [rad] for arrays of samples, as an ``xarray.Dataset`` over
    ``sample`` (or ``time`` [s] when given): speed_through_water, angle_of_attack,
    flight_path_angle [rad], vertical_speed (positive up) and horizontal_speed [m/s],
    net_buoyancy [kg], ``feasible`` and the ``reason`` where no steady glide exists.

    Net buoyancy [kg, heavy positive] directly, or ``buoyancy_drive`` [cm^3] through the vehicle's
    ``[buoyancy]`` model with gauge ``pressure`` [Pa] and ``temperature`` [deg C]; ``density``
    [kg/m^3] per sample (default the vehicle's). Surge and heave balance only (the sliding mass
    is free), the steady-flight model of glider operators.

    ``net_buoyancy`` here (given, and the output series) is the LOCAL net buoyancy m - rho V of
    each sample in its own water, as measured or computed from the engine volume: the kernel sets
    ``reference_density`` to the sample's density, so the model adds no density change to it.
    This differs from the ``net_buoyancy`` input of :func:`glider_casadi.solve_steady_glide` and
    the model, a ballast setting stated at ``reference_density`` rho_ref: in water of density rho
    the two are related by m0_local = m0_setting + (rho_ref - rho) V_ref (a pumped hull without
    compression; :func:`glider_casadi.ocean.local_net_buoyancy` and
    :func:`glider_casadi.ocean.ballast_for` convert in general). At rho = rho_ref they agree.

    p: parameter vector [SI] (default the model's; e.g. ``fit.p`` of a calibration)."""
    import xarray as xr

    p = model.check_p(p)
    pitch_arr = np.atleast_1d(float_array(pitch, "pitch", CalibrationError))
    n = pitch_arr.size
    given = {
        name: None if value is None else float_array(value, name, CalibrationError)
        for name, value in {
            "net_buoyancy": net_buoyancy,
            "buoyancy_drive": buoyancy_drive,
            "density": density,
            "pressure": pressure,
            "temperature": temperature,
        }.items()
    }
    for name, value in given.items():
        if value is not None and (np.ndim(value) > 1 or np.size(value) not in (1, n)):
            raise CalibrationError(f"{name} must be a scalar or a series of {n} samples, got shape {np.shape(value)}")
    finite, missing = input_mask(pitch_arr, given)  # reported per sample, never raised
    keep = np.nonzero(finite)[0]
    subset = {k: (v if v is None or np.size(v) == 1 else np.asarray(v, float)[keep]) for k, v in given.items()}
    env = sample_environment(model, keep.size, pitch=pitch_arr[keep], p=p, **subset)  # type: ignore[arg-type]
    y_k, h_k, feasible_k, reason_k, _ = solve_samples(model, env, p) if keep.size else (None, None, None, None, None)
    h = np.full((len(OUTPUTS), n), np.nan)
    feasible = np.zeros(n, bool)
    reason = missing.copy()
    if keep.size:
        h[:, keep] = h_k
        feasible[keep] = feasible_k
        reason[keep] = reason_k
    if time is not None and np.shape(time) != (n,):
        raise CalibrationError(f"time must be a series of the {n} samples, got shape {np.shape(time)}")
    dim = "time" if time is not None else "sample"
    coords = {dim: np.asarray(time, float)} if time is not None else {dim: np.arange(n)}
    data: dict[str, tuple[Any, ...]] = {}
    units = {
        "vertical_speed": "m/s (positive up)",
        "speed_through_water": "m/s",
        "angle_of_attack": "rad",
        "horizontal_speed": "m/s",
        "flight_path_angle": "rad",
        "net_buoyancy": "kg",
    }
    for i, name in enumerate(OUTPUTS):
        values = np.where(feasible, h[i], np.nan)
        data[name] = (dim, values, {"units": units[name]})
    data["feasible"] = (dim, feasible)
    data["reason"] = (dim, np.array([str(r) for r in reason], dtype=object))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        {
            "vehicle": model.describe_vehicle(p),
            "model": "steady glide, pitch imposed, surge and heave balanced (no moment balance)",
        }
    )
    return ds
