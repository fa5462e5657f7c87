"""Symbolic 6-DOF glider model in CasADi (theory §1-§3, §5).

    M(u, p) nu_dot = F(x, u, p),   F = tau_hyd + [p1 x nu2 ; p1 x nu1 + p2 x nu2] - g(eta)

with M = M_RB + M_A, [p1; p2] = M nu (Kirchhoff form of -C_RB nu - C_A nu), and
eta_dot = J(eta) nu. The internal masses are frozen at the commanded positions (exact at
equilibria and for the free response, theory §5). The model is built once per vehicle
*structure*; every numeric value of the vehicle is an entry of the parameter vector ``p``.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi import parameters as parameters_mod
from glider_casadi.errors import ModelError
from glider_casadi.frames import euler_rate_matrix, flow_angles, gravity_direction, rot_x, rot_zyx, skew
from glider_casadi.hydro import hydrodynamics_for
from glider_casadi.model_evaluation import NumericEvaluation, synchronized
from glider_casadi.model_parameters import ParameterVector
from glider_casadi.names import (
    EULER_LIMIT,
    INPUT_UNITS,
    LIMIT_PARAMETERS,
    OUTPUT_NAMES,
    OUTPUT_UNITS,
    PARAMETER_ROLES,
    STATE_LABELS,
    STATE_NAMES,
    STATE_UNITS,
    ModelUnits,
    input_limits,
    input_names,
)
from glider_casadi.sea import sea_displacement
from glider_casadi.surface_mass import surface_mass_budget
from glider_casadi.symbols import ModelSymbols, model_symbols
from glider_casadi.vehicle import Vehicle

# (the names and the evaluation helpers are re-exported: ``glider_casadi.dynamics`` is where
# the model's users import them from)
__all__ = [
    "EULER_LIMIT",
    "INPUT_UNITS",
    "LIMIT_PARAMETERS",
    "OUTPUT_NAMES",
    "OUTPUT_UNITS",
    "PARAMETER_ROLES",
    "STATE_LABELS",
    "STATE_NAMES",
    "STATE_UNITS",
    "DynamicsTerms",
    "GliderModel",
    "MassProperties",
    "ModelUnits",
    "build_model",
    "dynamics_terms",
    "flight_outputs",
    "input_limits",
    "input_names",
    "kirchhoff_terms",
    "mass_properties",
    "restoring_forces",
    "rigid_body_mass_matrix",
    "synchronized",
]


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
    """Mass, CG, inertia about the CO and buoyancy of the vehicle (theory §3, §5).

    net_buoyancy m0 [kg] (heavy positive) at the reference state (``reference_density``, the
    ``[buoyancy]`` reference pressure and temperature); movable_x [m] sliding-mass position
    (default its nominal); roll_angle [rad] roll-mass angle. Ballast "pump" adds m0 of water at
    the ballast position (volume fixed at neutral, m_neutral / rho_ref); "bladder" keeps the mass
    and changes the displaced volume by -m0/rho_ref at the bladder position. In other water the
    displaced volume follows :func:`glider_casadi.sea.sea_displacement` (pressure, temperature),
    and the restoring force takes the water's density rho. Free-flooding water (``mass.free_flooding_volume``)
    adds its mass and inertia at its centroid and the same displaced volume.
    """
    mass = vehicle.mass
    rho = vehicle.water_density
    rho_ref = vehicle.reference_density  # the ballast's volumes are stated at this density
    neutral_volume = mass.neutral_mass / rho_ref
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
    surfaces = surface_mass_budget(vehicle)  # structures of the lifting surfaces (None: off)
    if surfaces is not None:  # (with their trim ballast: neutral at rho, glider_casadi.surface_mass)
        total_m = total_m + surfaces.mass
        first_moment = first_moment + surfaces.first_moment
        inertia = inertia + surfaces.inertia
    flooded = rho * mass.free_flooding_volume  # entrained water: mass and volume, no net buoyancy
    r_ff = ca.vertcat(*mass.free_flooding_center)
    total_m = total_m + flooded
    first_moment = first_moment + flooded * r_ff
    inertia = inertia + _point_inertia(flooded, r_ff)
    neutral_volume = neutral_volume + mass.free_flooding_volume
    r_bal = ca.vertcat(*mass.ballast.position)
    volume_moment = mass.neutral_mass / rho_ref * ca.vertcat(*mass.buoyancy_center) + mass.free_flooding_volume * r_ff
    if surfaces is not None:
        neutral_volume = neutral_volume + surfaces.volume
        volume_moment = volume_moment + surfaces.volume_moment
    r_b0 = volume_moment / neutral_volume
    if mass.ballast.kind == "pump":
        total_m = total_m + net_buoyancy
        first_moment = first_moment + net_buoyancy * r_bal
        inertia = inertia + _point_inertia(net_buoyancy, r_bal)
        volume = neutral_volume
        r_b = r_b0
    else:
        delta = -net_buoyancy / rho_ref
        volume = neutral_volume + delta
        r_b = (neutral_volume * r_b0 + delta * r_bal) / volume
    volume, r_b = sea_displacement(vehicle, volume, r_b, mass.free_flooding_volume)  # pressure, temperature
    return MassProperties(total_m, first_moment / total_m, inertia, volume, r_b)


def rigid_body_mass_matrix(props: MassProperties):
    """M_RB about the CO, [[m I, -m S(r_g)], [m S(r_g), I_o]] (theory §2.1)."""
    m, s = props.mass, skew(props.cg)
    return ca.vertcat(ca.horzcat(m * ca.DM.eye(3), -m * s), ca.horzcat(m * s, props.inertia))


def restoring_forces(vehicle: Vehicle, props: MassProperties, phi, theta):
    """g(eta) = -[(W - B) k ; (W r_g - B r_b) x k], k = R^T e3 (theory §3)."""
    g = vehicle.gravity
    weight = props.mass * g
    buoyancy = vehicle.water_density * g * props.displaced_volume
    k = gravity_direction(phi, theta)
    lever = weight * props.cg - buoyancy * props.buoyancy_center
    return -ca.vertcat((weight - buoyancy) * k, ca.cross(lever, k))


def kirchhoff_terms(mass_matrix, nu):
    """-C(nu) nu = [p1 x nu2 ; p1 x nu1 + p2 x nu2] with [p1; p2] = M nu (theory §2.3)."""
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
    # nu is relative to the water (Fossen's nu_r); over ground the position also moves with the current
    sea = vehicle.sea
    assert sea is not None  # (Vehicle.__post_init__ fills it)
    current = ca.vertcat(sea.current_north, sea.current_east, 0.0)
    kin = ca.vertcat(rot_zyx(phi, theta, psi) @ nu[0:3] + current, euler_rate_matrix(phi, theta) @ nu[3:6])
    # energy of the frozen-mass system: kinetic + gravity/buoyancy potential (z down)
    g = vehicle.gravity
    weight = props.mass * g
    buoyancy = vehicle.water_density * g * props.displaced_volume
    k = gravity_direction(phi, theta)
    potential = -(weight - buoyancy) * x[2] - ca.dot(weight * props.cg - buoyancy * props.buoyancy_center, k)
    energy = 0.5 * ca.dot(nu, mass_matrix @ nu) + potential
    return DynamicsTerms(mass_matrix, acceleration, tau, coriolis, restoring, residual, kin, energy)


def flight_outputs(x):
    """Outputs of state x (theory §0, §9): speed |nu1| [m/s], angle of attack and sideslip
    [rad], flight-path angle gamma = asin(-D_dot/V) (climb positive) [rad], sink rate D_dot
    (positive down) and horizontal speed [m/s], depth D [m], turn rate psi_dot [rad/s]."""
    speed, alpha, beta = flow_angles(x[6:9])
    velocity = rot_zyx(x[3], x[4], x[5]) @ x[6:9]
    horizontal = ca.sqrt(velocity[0] ** 2 + velocity[1] ** 2)
    gamma = ca.atan2(-velocity[2], horizontal)  # = asin(-D_dot/V), smooth up to |gamma| = 90 deg
    turn_rate = (euler_rate_matrix(x[3], x[4]) @ x[9:12])[2]
    return ca.vertcat(speed, alpha, beta, gamma, velocity[2], horizontal, x[2], turn_rate)


def compile_mode(compiled: bool | str) -> bool | str:
    """The trim kernels' compile mode: True, False or "auto" (False when the environment
    variable ``GLIDER_CASADI_COMPILE`` is 0, off or no)."""
    if not isinstance(compiled, (bool, str)) or compiled not in (True, False, "auto"):
        raise ModelError(f"compiled must be True, False or 'auto', got {compiled!r}")
    if compiled == "auto" and os.environ.get("GLIDER_CASADI_COMPILE", "auto").strip().lower() in ("0", "off", "no"):
        return False
    return compiled


class GliderModel(ParameterVector, NumericEvaluation):
    """Compiled 6-DOF model of one vehicle structure.

    Safe to share across threads: the public solvers (trims, linearisation, simulation, sweeps)
    hold ``model.lock`` while they run, so one model serves one call at a time; for parallel
    work use processes (``sweep(workers=...)``) or one model per thread.

    symbolic: ``'SX'`` or ``'MX'``, the CasADi type the model was built with; viscous: hydrodynamic
    forces on (False: ideal fluid, added mass and restoring forces only); compiled: the compile
    policy of the trim kernels (``'auto'``, True, False); source: where the vehicle came from
    (preset name or file path).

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
    cache, shared : dict
        What solvers built on this model keep: ``cache`` for this vehicle's values, ``shared``
        (trim kernels, Jacobians; functions of p) for every model of its structure.
    """

    lock: threading.RLock
    shared: dict[str, Any]

    def __init__(
        self,
        vehicle: Vehicle,
        symbolic: str = "SX",
        viscous: bool = True,
        compiled: bool | str = "auto",
        source: GliderModel | None = None,
    ):
        if symbolic not in ("SX", "MX"):
            raise ModelError(f"symbolic must be 'SX' or 'MX', got {symbolic!r}")
        self.vehicle = vehicle
        self.compiled = compile_mode(compiled)
        self.lock = threading.RLock() if source is None else source.lock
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
        self.output_names = OUTPUT_NAMES
        self.state_labels = STATE_LABELS
        if source is not None:  # same structure: the source's graph with this vehicle's p
            for name in MODEL_FUNCTIONS:
                setattr(self, name, getattr(source, name))
            self.shared = source.shared
            return
        # functions of p built on the model (trim kernels, Jacobians): shared with the models of
        # the same structure that build_model makes from this one
        self.shared = {}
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
        self.outputs = ca.Function("outputs", [x, u, p], [flight_outputs(x)], ["x", "u", "p"], ["y"])

    def __reduce__(self):
        """Pickled as its vehicle and options: unpickling builds the model (reused per structure
        in the receiving process), with fresh caches and lock; the CasADi functions are not sent."""
        return (build_model, (self.vehicle, self.symbolic, self.viscous, self.compiled))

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

    def symbols(self, kind: str = "SX", parameters: str | tuple[str, ...] = "dynamic", p=None) -> ModelSymbols:
        """Named CasADi symbols and expressions of the model (see :func:`glider_casadi.symbols.model_symbols`)."""
        return model_symbols(self, kind=kind, parameters=parameters, p=p)


# the model's CasADi functions of (x, u, p): shared by every model of one structure
MODEL_FUNCTIONS = ("f", "F", "M", "M_acc", "terms", "f_impl", "outputs")

BUILT_STRUCTURES = 16  # models kept for reuse by build_model (least recently used dropped)

_built: OrderedDict[tuple, GliderModel] = OrderedDict()
_built_lock = threading.Lock()


def build_model(
    vehicle: Vehicle,
    symbolic: str = "SX",
    viscous: bool = True,
    compiled: bool | str = "auto",
    reuse: bool = True,
) -> GliderModel:
    """Build the CasADi 6-DOF model of ``vehicle`` (``symbolic`` 'SX' or 'MX').

    ``viscous=False`` gives the ideal-fluid model (no lift, drag or damping). ``compiled``: the
    trim solvers' Newton kernels as C (see :mod:`glider_casadi.trim.newton`), generated and
    compiled once (0.6-15 s each here; native code on x86-64 Linux) and cached on disk by a hash of
    the function: ``"auto"`` (default) compiles a kernel in a background process when a C
    compiler exists, once its interpreted calls so far would have repaid the compiler's CPU time
    (a cost model from measured times, :mod:`glider_casadi.trim.compile_cost`), solving with
    the interpreted kernel until the library is ready (a cached library is used at once;
    the environment variable ``GLIDER_CASADI_COMPILE=0`` turns this off,
    ``gc.trim.wait_compiled(model)`` compiles every kernel now); ``True`` compiles on first use
    and waits; ``False`` never compiles. Compiled and interpreted kernels agree to 1e-12.
    Without a compiler, or when compilation fails, the interpreted kernels are used and
    ``model.shared["compiled_fallback"]`` says why.

    ``reuse`` (default): a vehicle with the structure of one built before (equal
    :func:`glider_casadi.parameters.structure_key`: it differs only in values of p) gets a model
    that shares that model's functions, trim kernels and lock (0.1 ms instead of a build), so
    studies and sweeps over variants pay one build; the last ``BUILT_STRUCTURES`` structures
    are kept. Models that share a lock serve one call at a time: for threads that solve at once,
    build their models with ``reuse=False`` (an independent build).
    """
    if not isinstance(vehicle, Vehicle):
        raise ModelError(f"build_model needs a Vehicle (gc.load_vehicle(...)), got {type(vehicle).__name__}")
    if (
        not (isinstance(symbolic, str) and symbolic in ("SX", "MX"))
        or not isinstance(viscous, bool)
        or not isinstance(reuse, bool)
    ):
        raise ModelError(
            "symbolic must be 'SX' or 'MX', viscous and reuse True or False, got "
            f"{symbolic!r:.20}, {viscous!r:.20}, {reuse!r:.20}"
        )
    if not reuse:
        return GliderModel(vehicle, symbolic=symbolic, viscous=viscous, compiled=compiled)
    key = (parameters_mod.structure_key(vehicle), symbolic, viscous, compile_mode(compiled))
    with _built_lock:
        source = _built.get(key)
        if source is not None:
            _built.move_to_end(key)
    if source is not None:
        return GliderModel(vehicle, symbolic=symbolic, viscous=viscous, compiled=compiled, source=source)
    model = GliderModel(vehicle, symbolic=symbolic, viscous=viscous, compiled=compiled)
    with _built_lock:
        _built[key] = model
        while len(_built) > BUILT_STRUCTURES:
            _built.popitem(last=False)
    return model
