"""Symbolic 6-DOF glider model in CasADi (physics.md §1-§3, §5).

    M(u, p) nu_dot = F(x, u, p),   F = tau_hyd + [p1 x nu2 ; p1 x nu1 + p2 x nu2] - g(eta)

with M = M_RB + M_A, [p1; p2] = M nu (Kirchhoff form of -C_RB nu - C_A nu), and
eta_dot = J(eta) nu. The internal masses are frozen at the commanded positions (exact at
equilibria and for the free response, physics.md §5). The model is built once per vehicle
*structure*; every numeric value of the vehicle is an entry of the parameter vector ``p``.
"""

from __future__ import annotations

import functools
import math
import os
import threading
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi import parameters as parameters_mod
from glider_casadi.errors import ModelError
from glider_casadi.frames import euler_rate_matrix, flow_angles, gravity_direction, rot_x, rot_zyx, skew
from glider_casadi.hydro import hydrodynamics_for
from glider_casadi.vehicle import INPUT_ORDER, Vehicle
from glider_casadi.vehicle_checks import check_layout

STATE_NAMES = ("N", "E", "D", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
# descriptive state names for other tools (Fossen's u, p clash with the usual input/parameter names)
STATE_LABELS = (
    "north",
    "east",
    "down",
    "roll",
    "pitch",
    "yaw",
    "surge_velocity",
    "sway_velocity",
    "heave_velocity",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
)
STATE_UNITS = dict(
    zip(STATE_NAMES, ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"), strict=True)
)
OUTPUT_UNITS = {
    "speed": "m/s",
    "angle_of_attack": "rad",
    "sideslip": "rad",
    "flight_path_angle": "rad",
    "sink_rate": "m/s",
    "horizontal_speed": "m/s",
    "depth": "m",
    "turn_rate": "rad/s",
}
OUTPUT_NAMES = tuple(OUTPUT_UNITS)
# Euler angles stay inside the zyx chart (theta = +-90 deg is its singularity); surge forward
EULER_LIMIT = math.radians(85.0)
INPUT_UNITS = {
    "net_buoyancy": "kg",
    "movable_mass_x": "m",
    "roll_mass_angle": "rad",
    "elevator": "rad",
    "rudder": "rad",
}


def input_names(vehicle: Vehicle) -> tuple[str, ...]:
    """Inputs of the actuators this vehicle has, in the fixed order of ``INPUT_ORDER``.

    Flaps are inputs only with the geometry build-up: the K-coefficient model has no control
    derivatives, so an elevator or rudder there would have no effect.
    """
    movable = vehicle.mass.movable
    geometric = vehicle.coefficients is None
    present = {
        "net_buoyancy": True,
        "movable_mass_x": movable is not None and movable.can_slide,
        "roll_mass_angle": movable is not None and movable.can_roll,
        "elevator": geometric and vehicle.horizontal_tail is not None and vehicle.horizontal_tail.has_control,
        "rudder": geometric and vehicle.vertical_tail is not None and vehicle.vertical_tail.has_control,
    }
    return tuple(name for name in INPUT_ORDER if present[name])


LIMIT_PARAMETERS = {
    "net_buoyancy": ("mass.ballast.net_buoyancy_range[0]", "mass.ballast.net_buoyancy_range[1]"),
    "movable_mass_x": ("mass.movable.x_range[0]", "mass.movable.x_range[1]"),
    "roll_mass_angle": ("mass.movable.roll_angle_range[0]", "mass.movable.roll_angle_range[1]"),
    "elevator": ("horizontal_tail.control_max_deflection",),
    "rudder": ("vertical_tail.control_max_deflection",),
}


def input_limits(vehicle: Vehicle) -> dict[str, tuple[float, float]]:
    """Actuator ranges by input name [SI units, rad]."""
    mass = vehicle.mass
    limits = {"net_buoyancy": tuple(mass.ballast.net_buoyancy_range)}
    if mass.movable is not None:
        limits["movable_mass_x"] = tuple(mass.movable.x_range)
        limits["roll_mass_angle"] = tuple(mass.movable.roll_angle_range)
    for name, surf in (("elevator", vehicle.horizontal_tail), ("rudder", vehicle.vertical_tail)):
        if surf is not None:
            limits[name] = (-surf.control_max_deflection, surf.control_max_deflection)
    return {k: v for k, v in limits.items() if k in input_names(vehicle)}


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body mass properties with the internal masses at given positions.

    mass [kg]; cg r_g [m]; inertia I_o about the CO [kg m^2]; displaced_volume [m^3];
    buoyancy_center r_b [m]. Values are CasADi expressions (DM for numeric input).
    """

    mass: Any
    cg: Any
    inertia: Any
    displaced_volume: Any
    buoyancy_center: Any


def _point_inertia(mass, r):
    """Inertia about the CO of a point mass at r: -m S(r)^2 [kg m^2]."""
    s = skew(r)
    return -mass * (s @ s)


def _mat3(rows):
    return ca.vertcat(*[ca.horzcat(*row) for row in rows])


def mass_properties(vehicle: Vehicle, net_buoyancy, movable_x=None, roll_angle=0.0) -> MassProperties:
    """Mass, CG, inertia about the CO and buoyancy of the vehicle (physics.md §3, §5).

    net_buoyancy m0 [kg] (heavy positive); movable_x [m] sliding-mass position (default its
    nominal); roll_angle [rad] roll-mass angle. Ballast "pump" adds m0 of water at the ballast
    position (volume fixed at neutral); "bladder" keeps the mass and changes the displaced
    volume by -m0/rho at the bladder position. Free-flooding water (``mass.free_flooding_volume``)
    adds its mass and inertia at its centroid and the same displaced volume.
    """
    mass = vehicle.mass
    rho = vehicle.water_density
    neutral_volume = mass.neutral_mass / rho
    r_s = ca.vertcat(*mass.static_cg)
    total_m = mass.static_mass
    first_moment = mass.static_mass * r_s
    inertia = _mat3(mass.static_inertia) + _point_inertia(mass.static_mass, r_s)
    movable = mass.movable
    if movable is not None:
        x = movable.x_nominal if movable_x is None else movable_x
        r_p = ca.vertcat(
            x,
            -movable.eccentric_radius * ca.sin(roll_angle),
            movable.axis_z + movable.eccentric_radius * ca.cos(roll_angle),
        )
        rot = rot_x(roll_angle)
        total_m = total_m + movable.mass
        first_moment = first_moment + movable.mass * r_p
        inertia = inertia + rot @ _mat3(movable.inertia) @ rot.T + _point_inertia(movable.mass, r_p)
    flooded = rho * mass.free_flooding_volume  # entrained water: mass and volume, no net buoyancy
    r_ff = ca.vertcat(*mass.free_flooding_center)
    total_m = total_m + flooded
    first_moment = first_moment + flooded * r_ff
    inertia = inertia + _point_inertia(flooded, r_ff)
    neutral_volume = neutral_volume + mass.free_flooding_volume
    r_bal = ca.vertcat(*mass.ballast.position)
    r_b0 = (
        mass.neutral_mass / rho * ca.vertcat(*mass.buoyancy_center) + mass.free_flooding_volume * r_ff
    ) / neutral_volume
    if mass.ballast.kind == "pump":
        total_m = total_m + net_buoyancy
        first_moment = first_moment + net_buoyancy * r_bal
        inertia = inertia + _point_inertia(net_buoyancy, r_bal)
        volume = neutral_volume
        r_b = r_b0
    else:
        delta = -net_buoyancy / rho
        volume = neutral_volume + delta
        r_b = (neutral_volume * r_b0 + delta * r_bal) / volume
    return MassProperties(total_m, first_moment / total_m, inertia, volume, r_b)


def rigid_body_mass_matrix(props: MassProperties):
    """M_RB about the CO, [[m I, -m S(r_g)], [m S(r_g), I_o]] (physics.md §2.1)."""
    m, s = props.mass, skew(props.cg)
    return ca.vertcat(ca.horzcat(m * ca.DM.eye(3), -m * s), ca.horzcat(m * s, props.inertia))


def restoring_forces(vehicle: Vehicle, props: MassProperties, phi, theta):
    """g(eta) = -[(W - B) k ; (W r_g - B r_b) x k], k = R^T e3 (physics.md §3)."""
    g = vehicle.gravity
    weight = props.mass * g
    buoyancy = vehicle.water_density * g * props.displaced_volume
    k = gravity_direction(phi, theta)
    lever = weight * props.cg - buoyancy * props.buoyancy_center
    return -ca.vertcat((weight - buoyancy) * k, ca.cross(lever, k))


def kirchhoff_terms(mass_matrix, nu):
    """-C(nu) nu = [p1 x nu2 ; p1 x nu1 + p2 x nu2] with [p1; p2] = M nu (physics.md §2.3)."""
    mom = mass_matrix @ nu
    p1, p2 = mom[0:3], mom[3:6]
    nu1, nu2 = nu[0:3], nu[3:6]
    return ca.vertcat(ca.cross(p1, nu2), ca.cross(p1, nu1) + ca.cross(p2, nu2))


@dataclass(frozen=True)
class DynamicsTerms:
    """All terms of the equations of motion at one (x, u) (CasADi expressions).

    mass_matrix M = M_RB + M_A; acceleration_matrix M - A(nu) multiplies nu_dot in the dynamics
    (A: forces proportional to nu_dot beyond added mass, the downwash lag)."""

    mass_matrix: Any
    acceleration_matrix: Any
    hydrodynamic: Any
    coriolis: Any
    restoring: Any
    residual: Any
    kinematics: Any
    energy: Any


def _inputs_by_name(vehicle: Vehicle, u) -> dict[str, Any]:
    names = input_names(vehicle)
    return {name: u[i] for i, name in enumerate(names)}


def dynamics_terms(vehicle: Vehicle, x, u, structure: Vehicle | None = None, viscous: bool = True) -> DynamicsTerms:
    """Evaluate every term of the model for state x (12) and input u (vehicle's inputs).

    Works with numeric (DM/float) or symbolic (SX/MX) vehicles, states and inputs.
    ``structure`` is the numeric vehicle when ``vehicle`` holds symbols. ``viscous=False`` drops
    tau_hyd and the Munk correction that goes with it (ideal fluid: added mass only, Kirchhoff
    equations, energy-conserving).
    """
    structure = vehicle if structure is None else structure
    inputs = _inputs_by_name(structure, u)
    props = mass_properties(
        vehicle, inputs["net_buoyancy"], inputs.get("movable_mass_x"), inputs.get("roll_mass_angle", 0.0)
    )
    hydro = hydrodynamics_for(vehicle, structure)
    mass_matrix = rigid_body_mass_matrix(props) + hydro.added_mass()
    phi, theta, psi = x[3], x[4], x[5]
    nu = x[6:12]
    tau = hydro.forces(nu, inputs.get("elevator", 0.0), inputs.get("rudder", 0.0)) if viscous else ca.DM.zeros(6, 1)
    coriolis = kirchhoff_terms(mass_matrix, nu)
    if viscous:  # the Munk part already inside tau_hyd is removed only when tau_hyd is present
        coriolis = coriolis + ca.vertcat(ca.DM.zeros(3, 1), hydro.munk_correction(nu))
    restoring = restoring_forces(vehicle, props, phi, theta)
    residual = tau + coriolis - restoring
    # forces from flow-angle rates (downwash lag) move to the left: (M - A(nu)) nu_dot = F
    acceleration = mass_matrix - hydro.downwash_lag_matrix(nu) if viscous else mass_matrix
    kin = ca.vertcat(rot_zyx(phi, theta, psi) @ nu[0:3], euler_rate_matrix(phi, theta) @ nu[3:6])
    # energy of the frozen-mass system: kinetic + gravity/buoyancy potential (z down)
    g = vehicle.gravity
    weight = props.mass * g
    buoyancy = vehicle.water_density * g * props.displaced_volume
    k = gravity_direction(phi, theta)
    potential = -(weight - buoyancy) * x[2] - ca.dot(weight * props.cg - buoyancy * props.buoyancy_center, k)
    energy = 0.5 * ca.dot(nu, mass_matrix @ nu) + potential
    return DynamicsTerms(mass_matrix, acceleration, tau, coriolis, restoring, residual, kin, energy)


def flight_outputs(x):
    """Outputs of state x (physics.md §0, §9): speed |nu1| [m/s], angle of attack and sideslip
    [rad], flight-path angle gamma = asin(-D_dot/V) (climb positive) [rad], sink rate D_dot
    (positive down) and horizontal speed [m/s], depth D [m], turn rate psi_dot [rad/s]."""
    speed, alpha, beta = flow_angles(x[6:9])
    velocity = rot_zyx(x[3], x[4], x[5]) @ x[6:9]
    horizontal = ca.sqrt(velocity[0] ** 2 + velocity[1] ** 2)
    gamma = ca.atan2(-velocity[2], horizontal)  # = asin(-D_dot/V), smooth up to |gamma| = 90 deg
    turn_rate = (euler_rate_matrix(x[3], x[4]) @ x[9:12])[2]
    return ca.vertcat(speed, alpha, beta, gamma, velocity[2], horizontal, x[2], turn_rate)


@dataclass(frozen=True)
class ModelUnits:
    """SI units by name: ``state`` (Fossen symbols), ``input``, ``output`` and ``parameter``
    (dotted names); ``units[name]`` looks a name up in all four."""

    state: dict[str, str]
    input: dict[str, str]
    output: dict[str, str]
    parameter: dict[str, str]

    def __getitem__(self, name: str) -> str:
        for table in (self.state, self.input, self.output, self.parameter):
            if name in table:
                return table[name]
        raise ModelError(f"no unit for {name!r}: not a state, input, output or parameter of this model")


PARAMETER_ROLES = ("dynamics", "limit", "metadata")


def synchronized(function):
    """Run ``function(model, ...)`` holding the model's lock: cached CasADi solvers (IPOPT,
    integrators, evaluation buffers' owners) are not safe to run concurrently, so threads sharing
    a model take turns (re-entrant, so nested calls work). A first argument that is not a
    GliderModel (a Vehicle) runs unlocked: it builds its own model."""

    @functools.wraps(function)
    def locked(model, *args, **kwargs):
        lock = getattr(model, "lock", None)
        if lock is None:
            return function(model, *args, **kwargs)
        with lock:
            return function(model, *args, **kwargs)

    return locked


class GliderModel:
    """Compiled 6-DOF model of one vehicle structure.

    Safe to share across threads: the public solvers (trims, linearisation, simulation, sweeps)
    hold ``model.lock`` while they run, so one model serves one call at a time; for parallel
    work use processes (``sweep(workers=...)``) or one model per thread.

    Attributes
    ----------
    vehicle : Vehicle
        The numeric vehicle the model was built from.
    f : casadi.Function
        ``(x, u, p) -> xdot``, 12 states ``STATE_NAMES``, inputs ``input_names``.
    F : casadi.Function
        ``(x, u, p) -> F``, the generalised force [N, N m]: tau_hyd + Coriolis/Kirchhoff - restoring
        (the right-hand side of M_acc nu_dot = F; trims impose F = 0).
    M : casadi.Function
        ``(u, p) -> M``, the 6x6 mass matrix M_RB + M_A.
    M_acc : casadi.Function
        ``(x, u, p) -> M - A(nu)``, the matrix of nu_dot in the dynamics (M_acc nu_dot = F):
        M plus the downwash-lag terms (equal to M without a tail or with ``downwash_lag`` off).
    terms : casadi.Function
        ``(x, u, p) -> (tau_hyd, coriolis, restoring, energy)``.
    f_impl : casadi.Function
        ``(x, xdot, u, p) -> [eta_dot - J(eta) nu ; M_acc nu_dot - F]``, the implicit form (zero
        along every solution; F the generalised force: hydrodynamic + Coriolis/Kirchhoff -
        restoring, [N, N m]).
    outputs : casadi.Function
        ``(x, u, p) -> y``, the named flight outputs ``OUTPUT_NAMES`` (units ``OUTPUT_UNITS``).
    p : numpy.ndarray
        The vehicle's numeric parameter vector; ``param_names`` names its entries.
    """

    def __init__(self, vehicle: Vehicle, symbolic: str = "SX", viscous: bool = True, compiled: bool | str = "auto"):
        if symbolic not in ("SX", "MX"):
            raise ModelError(f"symbolic must be 'SX' or 'MX', got {symbolic!r}")
        if compiled not in (True, False, "auto"):
            raise ModelError(f"compiled must be True, False or 'auto', got {compiled!r}")
        if compiled == "auto" and os.environ.get("GLIDER_CASADI_COMPILE", "auto").strip().lower() in ("0", "off", "no"):
            compiled = False
        self.vehicle = vehicle
        self.compiled = compiled
        self.lock = threading.RLock()
        self.symbolic = symbolic
        self.viscous = viscous
        self.state_names = STATE_NAMES
        self.input_names = input_names(vehicle)
        self.param_names = tuple(parameters_mod.parameter_names(vehicle))
        self._param_position = {name: i for i, name in enumerate(self.param_names)}
        # solvers built on this model by trim/linearize, reused across calls
        self.cache: dict[str, Any] = {}
        self.p = parameters_mod.parameter_values(vehicle)
        self.p.setflags(write=False)
        self._limit_index = {
            name: tuple(self.param_names.index(k) for k in LIMIT_PARAMETERS[name]) for name in self.input_names
        }
        sym = getattr(ca, symbolic)
        x = sym.sym("x", 12)
        u = sym.sym("u", len(self.input_names))
        p = sym.sym("p", len(self.param_names))
        vsym = parameters_mod.with_parameters(vehicle, p)
        t = dynamics_terms(vsym, x, u, structure=vehicle, viscous=viscous)
        nu_dot = ca.solve(t.acceleration_matrix, t.residual)
        xdot = ca.vertcat(t.kinematics, nu_dot)
        # SX graphs repeat subexpressions the build-up computes in several places (rotations,
        # section polars): common-subexpression elimination removes them (40 % of F for the
        # geometry presets); the results agree with the unshared graphs to rounding
        xdot_sym = sym.sym("xdot", 12)
        implicit = ca.vertcat(xdot_sym[0:6] - t.kinematics, t.acceleration_matrix @ xdot_sym[6:12] - t.residual)
        expressions = [
            xdot,
            t.residual,
            t.acceleration_matrix,
            t.hydrodynamic,
            t.coriolis,
            t.restoring,
            t.energy,
            implicit,
        ]
        if symbolic == "SX":  # one pass over everything (the functions below share most nodes)
            expressions = ca.cse(expressions)
        xdot, residual, acceleration, hydrodynamic, coriolis, restoring, energy, implicit = expressions
        self.f = ca.Function("f", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
        self.F = ca.Function("F", [x, u, p], [residual], ["x", "u", "p"], ["F"])
        self.M = ca.Function("M", [u, p], [t.mass_matrix], ["u", "p"], ["M"])
        self.M_acc = ca.Function("M_acc", [x, u, p], [acceleration], ["x", "u", "p"], ["M_acc"])
        self.terms = ca.Function(
            "terms",
            [x, u, p],
            [hydrodynamic, coriolis, restoring, energy],
            ["x", "u", "p"],
            ["tau_hyd", "coriolis", "restoring", "energy"],
        )
        self.f_impl = ca.Function("f_impl", [x, xdot_sym, u, p], [implicit], ["x", "xdot", "u", "p"], ["residual"])
        self.output_names = OUTPUT_NAMES
        self.outputs = ca.Function("outputs", [x, u, p], [flight_outputs(x)], ["x", "u", "p"], ["y"])
        self.state_labels = STATE_LABELS

    # ------------------------------------------------------------------ names and vectors
    def state_index(self, name: str) -> int:
        """Index of a state by Fossen symbol."""
        if name not in self.state_names:
            raise ModelError(f"state must be one of {self.state_names}, got {name!r}")
        return self.state_names.index(name)

    def input_index(self, name: str) -> int:
        """Index of an input by name."""
        if name not in self.input_names:
            raise ModelError(f"input must be one of {self.input_names} for vehicle '{self.vehicle.name}', got {name!r}")
        return self.input_names.index(name)

    def param_index(self, name: str) -> int:
        """Index of a parameter by dotted name (e.g. 'wing.root_chord')."""
        index = self._param_position.get(name)
        if index is None:
            raise ModelError(f"parameter {name!r} is not in this model; see model.param_names")
        return index

    def state_vector(self, **values: float) -> np.ndarray:
        """12-vector from named states; unnamed states are 0."""
        x = np.zeros(12)
        for name, value in values.items():
            x[self.state_index(name)] = value
        return x

    def nominal_inputs(self) -> dict[str, float]:
        """Neutral actuator settings: zero net buoyancy and flaps, movable mass at nominal."""
        nominal = {"net_buoyancy": 0.0, "roll_mass_angle": 0.0, "elevator": 0.0, "rudder": 0.0}
        if self.vehicle.mass.movable is not None:
            nominal["movable_mass_x"] = self.vehicle.mass.movable.x_nominal
        return {name: nominal[name] for name in self.input_names}

    def input_vector(self, **values: float) -> np.ndarray:
        """Input vector from named inputs; unnamed inputs take their nominal value."""
        u = self._nominal_vector.copy()
        for name, value in values.items():
            u[self.input_index(name)] = value
        return u

    @functools.cached_property
    def _nominal_vector(self) -> np.ndarray:
        """:meth:`nominal_inputs` as a vector (the vehicle does not change)."""
        return np.array(list(self.nominal_inputs().values()), dtype=float)

    def input_limits(self, p=None) -> dict[str, tuple[float, float]]:
        """Actuator ranges by input name [SI, rad], read from the parameter vector ``p``
        (default ``self.p``), so a vehicle varied through ``p`` has its own limits."""
        p = self.p if p is None else p
        return {
            name: (float(lo), float(hi))
            for name, (lo, hi) in zip(self.input_names, self.input_limit_entries(p), strict=True)
        }

    def input_limit_entries(self, p) -> list[tuple]:
        """(lower, upper) actuator bound of each input (``input_names`` order) as entries of ``p``
        (numbers, or CasADi expressions of a symbolic p)."""
        out = []
        for name in self.input_names:
            index = self._limit_index[name]
            out.append((p[index[0]], p[index[1]]) if len(index) == 2 else (-p[index[0]], p[index[0]]))
        return out

    def input_bounds(self, p=None) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper actuator bounds as vectors in ``input_names`` order."""
        limits = self.input_limits(p)
        return (np.array([limits[n][0] for n in self.input_names]), np.array([limits[n][1] for n in self.input_names]))

    def value(self, name: str, p=None) -> float:
        """One named parameter [SI] of ``p`` (default ``self.p``), e.g. 'max_angle_of_attack'."""
        return float((self.p if p is None else p)[self.param_index(name)])

    def check_p(self, p) -> np.ndarray:
        """``p`` as a float vector of this model's length with finite entries (default ``self.p``)."""
        if p is None:
            return self.p
        try:
            arr = np.asarray(p, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(f"p must be a vector of {len(self.param_names)} numbers, got {type(p).__name__}") from None
        if arr.shape != (len(self.param_names),):
            raise ModelError(f"p must have {len(self.param_names)} entries (model.param_names), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            bad = [self.param_names[i] for i in np.where(~np.isfinite(arr))[0][:5]]
            raise ModelError(f"p must be finite, got non-finite entries {bad}")
        return arr

    def vehicle_at(self, p=None) -> Vehicle:
        """The validated numeric vehicle of parameter vector ``p`` (cached for the last few p)."""
        p = self.check_p(p)
        if p is self.p:
            return self.vehicle
        key = p.tobytes()
        cache = self.cache.setdefault("vehicle_at", {})
        vehicle = cache.get(key)
        if vehicle is None:  # rebuild (and validate) only what p changes
            vehicle = check_layout(
                parameters_mod.with_changed_leaves(self.vehicle, self.changed_parameters(p)), numeric=True
            )
            if len(cache) > 64:
                cache.clear()
            cache[key] = vehicle
        return vehicle

    def changed_parameters(self, p) -> dict[str, float]:
        """Entries of ``p`` that differ from the model's own vehicle, by dotted name."""
        p = self.check_p(p)
        return {self.param_names[i]: float(p[i]) for i in np.where(p != self.p)[0]}

    def describe_vehicle(self, p=None) -> str:
        """The vehicle's name, with the parameters ``p`` changes (e.g. 'utp-tapered [wing.taper=0.5]')."""
        changed = self.changed_parameters(p)
        if not changed:
            return self.vehicle.name
        items = [f"{k}={v:.6g}" for k, v in list(changed.items())[:4]]
        more = f", +{len(changed) - 4} more" if len(changed) > 4 else ""
        return f"{self.vehicle.name} [{', '.join(items)}{more}]"

    def parameters_of(self, vehicle: Vehicle) -> np.ndarray:
        """Parameter vector of another vehicle with this model's structure."""
        names = tuple(parameters_mod.parameter_names(vehicle))
        if names != self.param_names or input_names(vehicle) != self.input_names:
            raise ModelError(
                f"vehicle '{vehicle.name}' does not have the structure of the model "
                f"built for '{self.vehicle.name}'; build a model for it"
            )
        return parameters_mod.parameter_values(vehicle)

    # ------------------------------------------------------------------ interfaces
    @property
    def units(self) -> ModelUnits:
        """SI units of every state, input, output and parameter."""
        return ModelUnits(
            dict(STATE_UNITS),
            {n: INPUT_UNITS[n] for n in self.input_names},
            dict(OUTPUT_UNITS),
            {n: parameters_mod.parameter_unit(n) for n in self.param_names},
        )

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper state bounds (12-vectors, ``STATE_NAMES`` order) where the model is
        valid: roll and pitch within +-85 deg (the zyx Euler chart), surge velocity u >= 0
        (forward flight, where the coefficient models hold); all else unbounded."""
        lo, hi = np.full(12, -np.inf), np.full(12, np.inf)
        for name in ("phi", "theta"):
            lo[STATE_NAMES.index(name)], hi[STATE_NAMES.index(name)] = -EULER_LIMIT, EULER_LIMIT
        lo[STATE_NAMES.index("u")] = 0.0
        return lo, hi

    @property
    def rate_limits(self) -> dict[str, float]:
        """The vehicle file's actuator rate limits [SI/s] for this model's inputs (may be empty)."""
        return {name: rate for name, rate in self.vehicle.rate_limits if name in self.input_names}

    @property
    def parameter_roles(self) -> dict[str, str]:
        """Role of every entry of ``p``: 'dynamics' (enters f), 'limit' (actuator ranges and
        max_angle_of_attack: bounds of trims and optimisers) or 'metadata' (enters neither,
        e.g. the hull geometry of a K-coefficient vehicle or the movable mass's nominal position)."""
        if "parameter_roles" not in self.cache:
            sym = getattr(ca, self.symbolic)
            x, u, p = sym.sym("x", 12), sym.sym("u", len(self.input_names)), sym.sym("p", len(self.param_names))
            used = set(ca.jacobian(self.f(x, u, p), p).sparsity().get_col())
            limits = {name for name in self.param_names if name == "max_angle_of_attack"}
            limits.update(self.param_names[i] for idx in self._limit_index.values() for i in idx)
            self.cache["parameter_roles"] = {
                name: "dynamics" if i in used else "limit" if name in limits else "metadata"
                for i, name in enumerate(self.param_names)
            }
        return dict(self.cache["parameter_roles"])

    @property
    def dynamic_parameter_names(self) -> tuple[str, ...]:
        """The entries of ``p`` that enter the dynamics f (see :attr:`parameter_roles`)."""
        roles = self.parameter_roles
        return tuple(name for name in self.param_names if roles[name] == "dynamics")

    def symbols(self, kind: str = "SX", parameters: str | tuple[str, ...] = "dynamic", p=None):
        """Named CasADi symbols and expressions of the model (see
        :func:`glider_casadi.interfaces.model_symbols`)."""
        from glider_casadi.interfaces.symbols import model_symbols

        return model_symbols(self, kind=kind, parameters=parameters, p=p)

    # ------------------------------------------------------------------ numeric evaluation
    def xdot(self, x, u, p=None) -> np.ndarray:
        """Numeric xdot for state x and input u (default parameters ``self.p``)."""
        return np.array(self.f(x, u, self.p if p is None else p)).ravel()

    def residual(self, x, u, p=None) -> np.ndarray:
        """Numeric force residual F [N, N m]."""
        return np.array(self.F(x, u, self.p if p is None else p)).ravel()

    def mass_matrix(self, u, p=None) -> np.ndarray:
        """Numeric 6x6 mass matrix M_RB + M_A."""
        return np.array(self.M(u, self.p if p is None else p))

    def acceleration_matrix(self, x, u, p=None) -> np.ndarray:
        """Numeric 6x6 matrix of nu_dot in M_acc nu_dot = F (mass matrix plus downwash lag)."""
        return np.array(self.M_acc(x, u, self.p if p is None else p))


def build_model(
    vehicle: Vehicle, symbolic: str = "SX", viscous: bool = True, compiled: bool | str = "auto"
) -> GliderModel:
    """Build the CasADi 6-DOF model of ``vehicle`` (``symbolic`` 'SX' or 'MX').

    ``viscous=False`` gives the ideal-fluid model (no lift, drag or damping). ``compiled``: the
    trim solvers' Newton kernels as C (see :mod:`glider_casadi.trim.newton`), generated and
    compiled once (0.6-15 s each here; native code on x86-64 Linux) and cached on disk by a hash of
    the function: ``"auto"`` (default) compiles a kernel once it is hot (16 evaluations:
    repeated trims, any sweep) in a background process when a C compiler exists, solving with
    the interpreted kernel until the library is ready (a cached library is used from then on;
    the environment variable ``GLIDER_CASADI_COMPILE=0`` turns this off,
    ``gc.trim.wait_compiled(model)`` compiles every kernel now); ``True`` compiles on first use
    and waits; ``False`` never compiles. Compiled and interpreted kernels agree to 1e-12.
    Without a compiler, or when compilation fails, the interpreted kernels are used and
    ``model.cache["compiled_fallback"]`` says why.
    """
    return GliderModel(vehicle, symbolic=symbolic, viscous=viscous, compiled=compiled)
