"""Wing-geometry optimisation with the steady glide as constraints (IPOPT, exact derivatives).

Design variables are entries of the model's parameter vector (e.g. ``wing.root_chord``,
``wing.taper``, ``wing.x``); the steady-glide state and the pitch-trim control are decision
variables too, and the longitudinal force residual F = 0 and the flight-path angle are
equality constraints, so the optimum is a trimmed glider by construction. The optimum is then
re-solved by the ordinary trim solver and returned only if it reproduces the glide.

Objectives at a given flight-path angle:

* ``"speed"``: maximise the speed through the water for a given net buoyancy (fastest transit);
* ``"net_buoyancy"``: minimise the net buoyancy needed for a given speed (least pumping energy).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from glider_casadi import geometry
from glider_casadi.dynamics import GliderModel, synchronized
from glider_casadi.errors import GliderError, ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.linearize import linearize
from glider_casadi.parameters import with_parameters
from glider_casadi.trim import ANGLE_MAX, SPEED_BOUNDS, TrimPoint, sink_rate_of, solve_steady_glide, steady_state

OBJECTIVES = ("speed", "net_buoyancy")
MATCH_TOL = 1e-6  # relative agreement of the re-solved trim with the optimiser's glide


@dataclass(frozen=True)
class GlideDesign:
    """Result of :func:`optimize_glide_design`.

    parameters: optimal design values by dotted name [SI]; p: the full parameter vector;
    objective, objective_value (speed [m/s] or net buoyancy [kg]); trim: the verified glide of
    the optimal design; baseline: the glide of the starting design at the same conditions;
    active_bounds: design parameters that ended on a bound (the optimum is then set by the box,
    not by the physics); eigen_stable / max_real_eigenvalue [1/s]: stability of the optimal
    glide (reduced 8-state model) -- the optimiser does not constrain it, so check it;
    status, iterations, solve_time_s of IPOPT.
    """

    parameters: dict[str, float]
    p: np.ndarray
    objective: str
    objective_value: float
    trim: TrimPoint
    baseline: TrimPoint
    active_bounds: tuple[str, ...]
    eigen_stable: bool
    max_real_eigenvalue: float
    status: str
    iterations: int
    solve_time_s: float

    def __repr__(self) -> str:
        """One line: the optimal parameters, objective and verdicts (no parameter vector)."""
        values = ", ".join(f"{name}={value:.4g}" for name, value in self.parameters.items())
        return (
            f"GlideDesign({self.objective}={self.objective_value:.6g}; {values}; active bounds "
            f"{list(self.active_bounds)}; eigen_stable={self.eigen_stable}; IPOPT {self.status}, "
            f"{self.iterations} iterations)"
        )


def _pitch_input(model: GliderModel) -> str:
    for name in ("movable_mass_x", "elevator"):
        if name in model.input_names:
            return name
    raise ModelError(f"vehicle '{model.vehicle.name}' has neither a sliding mass nor an elevator to trim pitch")


def _check_design(model: GliderModel, design: dict[str, tuple[float, float]], p0: np.ndarray) -> list[int]:
    if not design:
        raise ModelError("design must name at least one parameter with (lower, upper) bounds")
    index = []
    for name, bounds in design.items():
        i = model.param_index(name)
        lo, hi = (float(v) for v in bounds)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ModelError(f"design bounds of {name} must be finite with lower < upper, got {bounds}")
        for value in (lo, hi):  # both bounds must describe valid vehicles
            p = p0.copy()
            p[i] = value
            with_parameters(model.vehicle, p)
        index.append(i)
    return index


@synchronized
def optimize_glide_design(
    model: GliderModel,
    *,
    design: dict[str, tuple[float, float]],
    flight_path_angle: float,
    objective: str = "speed",
    net_buoyancy: float | None = None,
    speed: float | None = None,
    wing_area: float | None = None,
    p: np.ndarray | None = None,
) -> GlideDesign:
    """Optimise design parameters for a wings-level glide at ``flight_path_angle`` [rad].

    ``objective`` "speed" needs ``net_buoyancy`` [kg]; "net_buoyancy" needs ``speed`` [m/s].
    ``design`` maps dotted parameter names to (lower, upper) bounds [SI]; ``wing_area`` [m^2]
    optionally holds the wing planform area fixed (a fair comparison of planforms).
    The pitch is trimmed by the sliding mass (else the elevator); other controls stay nominal.

    model: the GliderModel; p: parameter vector [SI] the design starts from (default the model's).

    Raises
    ------
    ModelError, VehicleValidationError
        Malformed request or design bounds describing an invalid vehicle.
    TrimFailedError
        IPOPT failed (status attached) or the optimum does not re-solve to the same glide.
    """
    t0 = time.perf_counter()
    if objective not in OBJECTIVES:
        raise ModelError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    held = net_buoyancy if objective == "speed" else speed  # the value the objective holds fixed
    if held is None:
        needed = "net_buoyancy [kg]" if objective == "speed" else "speed [m/s]"
        raise ModelError(f"objective {objective!r} needs {needed}")
    if not 0 < abs(flight_path_angle) < math.radians(85):
        raise TrimInfeasibleError(
            f"flight-path angle must be nonzero and below 85 deg, got {math.degrees(flight_path_angle):.3g} deg"
        )
    p0 = model.check_p(p)
    index = _check_design(model, design, p0)
    pitch = _pitch_input(model)
    limits = model.input_limits(p0)
    if net_buoyancy is not None:
        lo_b, hi_b = limits["net_buoyancy"]
        if not (math.isfinite(net_buoyancy) and lo_b <= net_buoyancy <= hi_b):
            raise TrimInfeasibleError(
                f"net_buoyancy must be finite and in the ballast range [{lo_b:g}, {hi_b:g}] kg, got {net_buoyancy}"
            )
        if net_buoyancy * flight_path_angle >= 0:
            raise TrimInfeasibleError(
                f"a {'dive' if flight_path_angle < 0 else 'climb'} needs net buoyancy of the opposite sign to the "
                f"flight-path angle (heavy dives, light climbs), got {net_buoyancy} kg at "
                f"{math.degrees(flight_path_angle):.3g} deg"
            )
    if speed is not None and not (math.isfinite(speed) and SPEED_BOUNDS[0] <= speed <= SPEED_BOUNDS[1]):
        raise TrimInfeasibleError(f"speed must be in [{SPEED_BOUNDS[0]}, {SPEED_BOUNDS[1]}] m/s, got {speed}")
    if wing_area is not None:
        if not (math.isfinite(wing_area) and wing_area > 0):
            raise ModelError(f"wing_area must be positive and finite [m^2], got {wing_area}")
        area_params = {"wing.span", "wing.root_chord", "wing.taper"}
        if not area_params & set(design):
            raise ModelError(
                f"wing_area can be held only if the design varies one of {sorted(area_params)}, got {sorted(design)}"
            )

    if wing_area is not None and model.vehicle.wing is None:
        raise ModelError("wing_area needs a vehicle with a wing")
    nlp, area_fn = _design_nlp(model, tuple(index), pitch, objective, wing_area is not None)
    solver = _Bound(nlp, np.concatenate([p0, [wing_area or 1.0, -math.copysign(1.0, flight_path_angle)]]))
    lbg = [0, 0, 0, math.sin(flight_path_angle)] + ([1.0] if wing_area is not None else [])
    a_max = model.value("max_angle_of_attack", p0)
    lbz = [SPEED_BOUNDS[0], -a_max, -ANGLE_MAX, *limits["net_buoyancy"][:1], limits[pitch][0]]
    ubz = [SPEED_BOUNDS[1], a_max, ANGLE_MAX, limits["net_buoyancy"][1], limits[pitch][1]]
    if objective == "speed":
        lbz[3] = ubz[3] = held
    else:
        lbz[0] = ubz[0] = held
    lbz += [design[n][0] for n in design]
    ubz += [design[n][1] for n in design]

    # baseline glide at the same conditions, with the starting design (also the initial guess):
    # the inverse glide itself at a given speed, else the NLP with the design held
    guess = _guess(model, flight_path_angle, speed, net_buoyancy, pitch, p0, index)
    baseline_w = (
        guess
        if objective == "net_buoyancy"
        else _solve(solver, guess, lbz, ubz, lbg[:4], index, p0, fixed_design=True)[0]
    )
    baseline = _verify(model, baseline_w, pitch, p0, index, flight_path_angle)
    w, status, iters = _solve(solver, baseline_w, lbz, ubz, lbg, index, p0, fixed_design=False)
    p_opt = p0.copy()
    p_opt[index] = w[5:]
    trim = _verify(model, w, pitch, p_opt, index, flight_path_angle)
    if wing_area is not None:
        area = float(area_fn(w, p0))
        if not abs(area / wing_area - 1) <= MATCH_TOL:
            raise TrimFailedError(
                f"the optimum misses the wing area: {area:.6g} m^2 vs {wing_area:.6g} m^2", status="verification"
            )
    names = list(design)
    span = {n: design[n][1] - design[n][0] for n in names}
    active = tuple(
        n
        for k, n in enumerate(names)
        if min(abs(w[5 + k] - design[n][0]), abs(w[5 + k] - design[n][1])) <= 1e-6 * span[n]
    )
    eig = linearize(model, trim, "reduced", p=p_opt).eigenvalues()
    value = trim.speed if objective == "speed" else trim.control("net_buoyancy")
    return GlideDesign(
        {n: float(w[5 + k]) for k, n in enumerate(names)},
        p_opt,
        objective,
        float(value),
        trim,
        baseline,
        active,
        bool(np.all(eig.real < 0)),
        float(eig.real.max()),
        status,
        iters,
        time.perf_counter() - t0,
    )


def _design_nlp(model: GliderModel, index: tuple[int, ...], pitch: str, objective: str, with_area: bool):
    """IPOPT solver of the design problem, built once per (design set, objective, area flag) and
    cached on the model. NLP parameters: [p (all vehicle values), target area, dive sign]."""
    cache = model.cache.setdefault("glide_design", {})
    key = (index, pitch, objective, with_area)
    if key in cache:
        return cache[key]
    z = ca.SX.sym("z", 5 + len(index))  # V, alpha, theta, m0, pitch control, design parameters
    par = ca.SX.sym("par", len(model.param_names) + 2)
    speed_v, alpha, theta, m0, pitch_u = (z[i] for i in range(5))
    p_expr = par[: len(model.param_names)]
    for k, i in enumerate(index):
        p_expr[i] = z[5 + k]
    nominal = model.nominal_inputs()
    u_expr = ca.vertcat(
        *[m0 if n == "net_buoyancy" else pitch_u if n == pitch else nominal[n] for n in model.input_names]
    )
    x = steady_state(speed_v, alpha, 0, 0, theta, 0)
    vehicle = model.vehicle
    volume = vehicle.mass.neutral_mass / vehicle.water_density
    force_scale = 0.5 * vehicle.water_density * vehicle.reference_speed**2 * volume ** (2 / 3)
    scale = ca.DM([force_scale, force_scale, force_scale * vehicle.hull.length])
    g = [model.F(x, u_expr, p_expr)[[0, 2, 4]] / scale, -sink_rate_of(x) / speed_v]
    wing = with_parameters(vehicle, p_expr).wing
    area = geometry.planform_area(wing.span, wing.root_chord, wing.taper) if wing is not None else ca.SX(0)
    if with_area:
        g.append(area / par[-2])
    m0_scale = max(abs(model.input_limits()["net_buoyancy"][1]), 1e-9)
    f = -speed_v if objective == "speed" else par[-1] * m0 / m0_scale
    nlp = ca.nlpsol(
        "glide_design",
        "ipopt",
        {"x": z, "p": par, "f": f, "g": ca.vertcat(*g)},
        {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.tol": 1e-12,
            "ipopt.constr_viol_tol": 1e-12,
            "ipopt.sb": "yes",
            "ipopt.max_iter": 500,
        },
    )
    area_fn = ca.Function("design_wing_area", [z, par[: len(model.param_names)]], [area])
    cache[key] = (nlp, area_fn)
    return cache[key]


class _Bound:
    """An nlpsol with its parameter vector bound (callable like the solver)."""

    def __init__(self, nlp, par):
        self.nlp, self.par = nlp, par

    def __call__(self, **kwargs):
        return self.nlp(p=self.par, **kwargs)

    def stats(self):
        return self.nlp.stats()

    def size1_out(self, name):
        return self.nlp.size1_out(name)


def _guess(model, gamma, speed, net_buoyancy, pitch, p0, index) -> np.ndarray:
    """Initial point from an inverse glide of the starting design (exact when ``speed`` is given)."""
    v_guess = speed if speed is not None else model.value("reference_speed", p0)
    trim = solve_steady_glide(model, flight_path_angle=gamma, speed=v_guess, p=p0, free=("net_buoyancy", pitch))
    w = [trim.speed, trim.alpha, trim.theta, trim.control("net_buoyancy"), trim.control(pitch)]
    if net_buoyancy is not None and trim.control("net_buoyancy") != 0:  # V^2 scales with m0 at fixed alpha
        w[0] = trim.speed * math.sqrt(abs(net_buoyancy / trim.control("net_buoyancy")))
        w[3] = net_buoyancy
    return np.concatenate([w, p0[index]])


def _solve(solver, z0, lbz, ubz, lbg, index, p0, fixed_design: bool):
    """IPOPT from z0; ``lbg`` are the equality values (missing trailing rows, such as the area
    constraint of a held design, are left free)."""
    lbz, ubz = np.array(lbz, float), np.array(ubz, float)
    if fixed_design:
        lbz[5:] = ubz[5:] = p0[index]
    z0 = np.clip(np.asarray(z0, float), lbz, ubz)
    n_g = solver.size1_out("g")
    lo = np.full(n_g, -np.inf)
    hi = np.full(n_g, np.inf)
    lo[: len(lbg)] = hi[: len(lbg)] = lbg
    sol = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=lo, ubg=hi)
    stats = solver.stats()
    status = stats.get("return_status", "unknown")
    w = np.array(sol["x"]).ravel()
    if status != "Solve_Succeeded":
        what = "baseline glide" if fixed_design else "design optimisation"
        hint = (
            "; if the wing area is held, check that it is reachable within the design bounds"
            if len(lbg) > 4 and not fixed_design
            else ""
        )
        raise TrimFailedError(
            f"IPOPT did not solve the {what}: status {status} after {stats.get('iter_count', 0)} iterations{hint}",
            status=status,
            last_iterate={"speed": w[0], "alpha": w[1], "theta": w[2], "net_buoyancy": w[3]},
        )
    return w, status, int(stats.get("iter_count", 0))


def _verify(model, w, pitch, p, index, gamma) -> TrimPoint:
    """Re-solve the glide of (controls, design) with the trim solver; it must reproduce w."""
    with_parameters(model.vehicle, p)
    controls = {"net_buoyancy": float(w[3]), pitch: float(w[4])}
    try:
        trim = solve_steady_glide(model, **controls, p=p)
    except GliderError as exc:
        raise TrimFailedError(f"the optimised glide does not re-solve: {exc}", status="verification") from None
    if not (
        abs(trim.speed - w[0]) <= MATCH_TOL * w[0]
        and abs(trim.flight_path_angle - gamma) <= MATCH_TOL
        and abs(trim.alpha - w[1]) <= MATCH_TOL
    ):
        raise TrimFailedError(
            f"the optimised glide re-solves to a different glide (speed {trim.speed:.6g} vs {w[0]:.6g} m/s, "
            f"flight-path angle {math.degrees(trim.flight_path_angle):.6g} deg)",
            status="verification",
        )
    return trim
