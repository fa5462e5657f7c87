"""Vehicle definition: frozen dataclasses and their validation (files: :mod:`glider_casadi.vehicles`;
parameter vector: :mod:`glider_casadi.parameters`).

Body frame: origin at the centre of buoyancy of the hull (CO = CB), x forward, y starboard,
z down (theory §0). All values are SI with angles in radians; TOML files give angles in
degrees under keys ending in ``_deg`` (the human edge), or in radians under ``_rad`` (written
when no double in degrees converts back exactly, so the round trip is lossless).

Numeric leaves (floats, and tuples of floats) of a :class:`Vehicle` form the model's parameter
vector ``p`` (see :mod:`glider_casadi.parameters`),
so a compiled model serves any vehicle of the same structure. Validation runs on numeric
values only; a vehicle whose leaves are CasADi symbols is built unchecked for the model builder.
"""

from __future__ import annotations

import math
import re
import weakref
from collections.abc import Collection
from dataclasses import dataclass
from functools import lru_cache

from glider_casadi.errors import VehicleValidationError
from glider_casadi.field_checks import (
    check_finite,
    check_inertia,
    check_interval,
    check_nonneg,
    check_positive,
    check_range,
    is_number,
    printable_description,
    printable_name,
    require,
)
from glider_casadi.sea import SeaState
from glider_casadi.vehicle_parts import EnergyModel, SurfaceStructure
from glider_casadi.vehicle_tables import Buoyancy, FlightCoefficients, KCoefficients

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


# transition amplification factor of the e^n method (XFOIL's Ncrit): 9, XFOIL's default, "average
# wind tunnel" (Drela & Youngren, XFOIL 6.9 User Primer, 2001); the sea is taken as more turbulent
# (lower n_crit), hence the band members 2 and 5 beside it
DEFAULT_N_CRIT = 9.0


def canonical_section(section: str) -> str:
    """The section's name as the tables know it: 'naca 0016', 'NACA-0016' -> 'NACA0016'."""
    return section.strip().upper().replace(" ", "").replace("-", "")


@lru_cache(maxsize=128)
def section_thickness(section: str, name: str = "section") -> float:
    """Thickness ratio t/c [-] of a symmetric or cambered NACA 4-digit section name.

    ``"NACA0016"`` gives 0.16. Only the thickness is used by the build-up; camber is rejected
    because the coefficient model assumes symmetric sections. (Cached: every rebuilt surface
    checks its section.)
    """
    match = re.fullmatch(r"NACA(\d)(\d)(\d\d)", canonical_section(section))
    if not match:
        raise VehicleValidationError(f"{name} must be a NACA 4-digit name such as 'NACA0016', got {section!r}")
    if match.group(1) != "0" or match.group(2) != "0":
        raise VehicleValidationError(
            f"{name} must be a symmetric NACA 00xx section (camber is not modelled), got {section!r}"
        )
    t = int(match.group(3)) / 100.0
    if not 0.04 <= t <= 0.30:
        raise VehicleValidationError(f"{name} thickness must be 4 % to 30 % (NACA0004..NACA0030), got {section!r}")
    return t


# ----------------------------------------------------------------------------- dataclasses
@dataclass(frozen=True)
class Hull:
    """Prolate-spheroid hull (theory §2.2, §4(c)).

    length, diameter [m]; x_center [m] position of the hull centre on the body x axis;
    skin_friction law: "laminar", "turbulent" (Prandtl-Schlichting) or "ittc" (ITTC-57);
    crossflow_drag_coefficient C_dc [-] and crossflow_efficiency eta_J [-] (Jorgensen);
    drag_factor [-] multiplies the Hoerner axial drag (uncertainty studies; 1 = as derived);
    viscous_lift_coefficient c_L,d [1/rad, on d^2]: linear viscous body lift, default 0 (off:
    its size is uncertain; Prestero 2001 uses 1.2 from Hoerner's body data for a hull of l/d
    near 8, which the paper study's uncertainty band applies) acting at viscous_lift_center [-]
    of the length aft of the nose (0.65, same source).
    """

    length: float
    diameter: float
    x_center: float = 0.0
    skin_friction: str = "turbulent"
    crossflow_drag_coefficient: float = 1.2
    crossflow_efficiency: float = 0.6
    drag_factor: float = 1.0
    viscous_lift_coefficient: float = 0.0
    viscous_lift_center: float = 0.65

    def __post_init__(self):
        check_positive("hull.length", self.length, "m")
        check_positive("hull.diameter", self.diameter, "m")
        if is_number(self.length) and is_number(self.diameter):
            require(
                self.diameter <= 0.95 * self.length,
                "hull.diameter",
                f"at most 0.95 x hull.length = {0.95 * self.length:g} m (a prolate spheroid; the "
                "Lamb factors lose accuracy towards a sphere)",
                self.diameter,
            )
        check_finite("hull.x_center", self.x_center, "m")
        require(
            self.skin_friction in ("laminar", "turbulent", "ittc"),
            "hull.skin_friction",
            "one of 'laminar', 'turbulent', 'ittc'",
            self.skin_friction,
        )
        check_nonneg("hull.crossflow_drag_coefficient", self.crossflow_drag_coefficient, "-")
        check_interval("hull.crossflow_efficiency", self.crossflow_efficiency, 0.0, 1.0, "-")
        check_interval("hull.drag_factor", self.drag_factor, 0.0, 5.0, "-", lo_open=True)
        check_interval("hull.viscous_lift_coefficient", self.viscous_lift_coefficient, 0.0, 5.0, "1/rad")
        check_interval("hull.viscous_lift_center", self.viscous_lift_center, 0.0, 1.0, "-")


@dataclass(frozen=True)
class LiftingSurface:
    """Trapezoidal lifting surface: a wing, a horizontal tail or a vertical fin.

    span [m] tip to tip for horizontal surfaces, root-to-tip height for a vertical fin (which
    rises from its root towards -z). root_chord [m]; taper = tip/root chord, in (0, 1];
    sweep [rad] of the quarter-chord line; section: NACA 4-digit name; x, z [m] position of the
    root quarter-chord point; exposed_root_offset [m]: spanwise distance from the root to where
    the surface leaves the hull (hull radius for a wing through the hull; 0 if fully exposed);
    control_chord_fraction [-]: flap (elevator/rudder) chord over local chord, 0 for none;
    control_max_deflection [rad]; efficiency [-]: dynamic-pressure ratio eta_t at the surface;
    section_lift_slope_factor [-]: ratio of the viscous section lift slope to the thin-airfoil
    value with thickness correction (theory §4(c)); profile_drag_factor [-] multiplies the
    Hoerner profile drag (C_d0 is uncertain by +-50 % at glider Reynolds numbers, theory §12);
    skin_friction: law of the profile drag, "laminar" (default: chord Reynolds numbers of gliders
    are 1e4-1e5), "turbulent" or "ittc". section_model: "thin-airfoil" (lift slope a0 times the
    viscous factor, Hoerner profile drag) or "polar" (the section's C_l and C_d over angle and
    chord Reynolds number from :mod:`glider_casadi.sections`; the profile-drag factor still
    applies, the lift-slope factor and the friction law do not). n_crit [-]: transition
    amplification factor of the polar (e^n method; default 9, XFOIL's "average wind tunnel"; 1-12,
    lower for more turbulent water; a parameter in p). unsteady_lift: "quasi-steady"
    (default) or "indicial" (R.T. Jones' two-state circulatory lift, model states of
    :mod:`glider_casadi.unsteady_lift`; trims unchanged). span_model: "strip" (default: each strip
    at the finite-wing slope, induced drag from the Oswald factor) or "lifting-line" (spanwise
    circulation solved with the section's lift, :mod:`glider_casadi.lifting_line`).
    """

    span: float
    root_chord: float
    taper: float = 1.0
    sweep: float = 0.0
    section: str = "NACA0016"
    x: float = 0.0
    z: float = 0.0
    exposed_root_offset: float = 0.0
    control_chord_fraction: float = 0.0
    control_max_deflection: float = math.radians(25.0)
    efficiency: float = 1.0
    section_lift_slope_factor: float = 0.8
    profile_drag_factor: float = 1.0
    skin_friction: str = "laminar"
    section_model: str = "thin-airfoil"
    unsteady_lift: str = "quasi-steady"
    structure: SurfaceStructure | None = None
    n_crit: float = DEFAULT_N_CRIT
    span_model: str = "strip"

    def validate(self, name: str) -> None:
        require(
            self.span_model in ("strip", "lifting-line"),
            f"{name}.span_model",
            "'strip' (strips at the finite-wing slope) or 'lifting-line' (spanwise circulation solution)",
            self.span_model,
        )
        check_interval(f"{name}.n_crit", self.n_crit, 1.0, 12.0, "-")
        kinds = ("quasi-steady", "indicial")
        require(
            self.unsteady_lift in kinds, f"{name}.unsteady_lift", "'quasi-steady' or 'indicial'", self.unsteady_lift
        )
        require(
            self.section_model in ("thin-airfoil", "polar"),
            f"{name}.section_model",
            "'thin-airfoil' (linear lift, Hoerner profile drag) or 'polar' (NeuralFoil C_l, C_d tables)",
            self.section_model,
        )
        check_positive(f"{name}.span", self.span, "m")
        check_positive(f"{name}.root_chord", self.root_chord, "m")
        check_interval(f"{name}.taper", self.taper, 0.0, 1.0, "-", lo_open=True)
        if is_number(self.sweep):
            check_interval(f"{name}.sweep_deg", math.degrees(self.sweep), -60.0, 60.0, "deg")
        section_thickness(self.section, f"{name}.section")
        check_finite(f"{name}.x", self.x, "m")
        check_finite(f"{name}.z", self.z, "m")
        check_nonneg(f"{name}.exposed_root_offset", self.exposed_root_offset, "m")
        if is_number(self.exposed_root_offset) and is_number(self.span):
            require(
                self.exposed_root_offset < 0.45 * self.span,
                f"{name}.exposed_root_offset",
                f"less than 0.45 * span = {0.45 * self.span:g} [m]",
                self.exposed_root_offset,
            )
        check_interval(f"{name}.control_chord_fraction", self.control_chord_fraction, 0.0, 0.8, "-")
        if is_number(self.control_max_deflection):
            check_interval(
                f"{name}.control_max_deflection_deg", math.degrees(self.control_max_deflection), 0.0, 45.0, "deg"
            )
        check_interval(f"{name}.efficiency", self.efficiency, 0.0, 1.5, "-", lo_open=True)
        check_interval(f"{name}.section_lift_slope_factor", self.section_lift_slope_factor, 0.3, 1.2, "-")
        check_interval(f"{name}.profile_drag_factor", self.profile_drag_factor, 0.0, 5.0, "-", lo_open=True)
        require(
            self.skin_friction in ("laminar", "turbulent", "ittc"),
            f"{name}.skin_friction",
            "one of 'laminar', 'turbulent', 'ittc'",
            self.skin_friction,
        )

    @property
    def has_control(self) -> bool:
        """Whether the surface carries a flap (elevator or rudder); structural, not a parameter."""
        return bool(is_number(self.control_chord_fraction) and self.control_chord_fraction > 0)


_VALID_SURFACES: weakref.WeakSet[LiftingSurface] = weakref.WeakSet()
_VALID_SURFACE_IDS: weakref.WeakValueDictionary[int, LiftingSurface] = weakref.WeakValueDictionary()


def _validate_surface(surface: LiftingSurface, name: str) -> None:
    """``surface.validate(name)``, skipped for a surface equal to one already found valid (the
    checks depend on its fields only), so a vehicle rebuilt with one changed surface (sweeps)
    validates just that one. The very objects found valid are recognised by identity first (a
    rebuild keeps its unchanged surfaces), without hashing and comparing their fields."""
    if _VALID_SURFACE_IDS.get(id(surface)) is surface:
        return
    try:
        if surface in _VALID_SURFACES:
            _VALID_SURFACE_IDS[id(surface)] = surface
            return
    except TypeError:  # unhashable field values: validate every time
        surface.validate(name)
        return
    surface.validate(name)
    _VALID_SURFACES.add(surface)
    _VALID_SURFACE_IDS[id(surface)] = surface


@dataclass(frozen=True)
class MovableMass:
    """Internal mass (battery pack) sliding along x and/or rotating about a body-x axis.

    Its CG is at r = [x, -R sin(gamma), axis_z + R cos(gamma)] (theory §5, [Z13]) with x the
    sliding position and gamma the roll-mass angle (positive moves it to port). mass [kg];
    x_range [m]; x_nominal [m]; axis_z [m] z of the rotation axis; eccentric_radius R [m];
    roll_angle_range [rad]; inertia [kg m^2] about its own CG at gamma = 0.
    """

    mass: float
    x_range: tuple[float, float]
    x_nominal: float
    axis_z: float = 0.0
    eccentric_radius: float = 0.0
    roll_angle_range: tuple[float, float] = (0.0, 0.0)
    inertia: Mat3 = ((1e-3, 0.0, 0.0), (0.0, 1e-3, 0.0), (0.0, 0.0, 1e-3))

    def __post_init__(self):
        check_positive("mass.movable.mass", self.mass, "kg")
        check_range("mass.movable.x_range", self.x_range, "m")
        if is_number(self.x_nominal) and all(is_number(v) for v in self.x_range):
            require(
                self.x_range[0] <= self.x_nominal <= self.x_range[1],
                "mass.movable.x_nominal",
                f"inside x_range [{self.x_range[0]:g}, {self.x_range[1]:g}] [m]",
                self.x_nominal,
            )
        check_finite("mass.movable.axis_z", self.axis_z, "m")
        check_nonneg("mass.movable.eccentric_radius", self.eccentric_radius, "m")
        if all(is_number(v) for v in self.roll_angle_range):
            degrees = [math.degrees(v) for v in self.roll_angle_range]
            check_range("mass.movable.roll_angle_range_deg", degrees, "deg")
            require(
                degrees[0] >= -180.0 and degrees[1] <= 180.0,
                "mass.movable.roll_angle_range_deg",
                "within [-180, 180] [deg]",
                degrees,
            )
        check_inertia("mass.movable.inertia", self.inertia)

    @property
    def can_slide(self) -> bool:
        return bool(self.x_range[1] > self.x_range[0])

    @property
    def can_roll(self) -> bool:
        return bool(self.eccentric_radius > 0 and self.roll_angle_range[1] > self.roll_angle_range[0])


@dataclass(frozen=True)
class Ballast:
    """Buoyancy engine. net buoyancy m0 = m_rb - rho * displaced volume [kg], heavy positive.

    kind "pump": water ballast mass at ``position`` (changes mass, CG, inertia);
    kind "bladder": external oil bladder at ``position`` (changes displaced volume and CB).
    net_buoyancy_range [kg] is what the engine can reach.
    """

    net_buoyancy_range: tuple[float, float]
    position: Vec3 = (0.0, 0.0, 0.0)
    kind: str = "pump"

    def __post_init__(self):
        check_range("mass.ballast.net_buoyancy_range", self.net_buoyancy_range, "kg")
        for i, v in enumerate(self.position):
            check_finite(f"mass.ballast.position[{i}]", v, "m")
        require(self.kind in ("pump", "bladder"), "mass.ballast.kind", "'pump' or 'bladder'", self.kind)


@dataclass(frozen=True)
class MassBudget:
    """Mass budget. static_mass [kg] with CG static_cg [m] and inertia about that CG [kg m^2];
    an optional movable mass; the buoyancy engine; buoyancy_center [m] of the neutral hull;
    free_flooding_volume [m^3] of water inside the envelope that moves with the vehicle (fairing,
    wet payload bays) with its centroid free_flooding_center [m]: it adds its mass and inertia
    (as a point mass) and the same displaced volume, so net buoyancy is unchanged (0: none).

    At zero net buoyancy the displaced volume is (static_mass + movable.mass) / rho (theory §3:
    the volume follows from the mass budget, not from the hull envelope).
    """

    static_mass: float
    static_cg: Vec3
    static_inertia: Mat3
    ballast: Ballast
    movable: MovableMass | None = None
    buoyancy_center: Vec3 = (0.0, 0.0, 0.0)
    free_flooding_volume: float = 0.0
    free_flooding_center: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self):
        check_positive("mass.static_mass", self.static_mass, "kg")
        check_nonneg("mass.free_flooding_volume", self.free_flooding_volume, "m^3")
        for i, value in enumerate(self.free_flooding_center):
            check_finite(f"mass.free_flooding_center[{i}]", value, "m")
        for i, v in enumerate(self.static_cg):
            check_finite(f"mass.static_cg[{i}]", v, "m")
        for i, v in enumerate(self.buoyancy_center):
            check_finite(f"mass.buoyancy_center[{i}]", v, "m")
        check_inertia("mass.static_inertia", self.static_inertia)
        if is_number(self.static_mass) and all(is_number(v) for v in self.ballast.net_buoyancy_range):
            lo, hi = self.ballast.net_buoyancy_range
            total = self.static_mass + (self.movable.mass if self.movable else 0.0)
            require(
                max(abs(lo), abs(hi)) < 0.2 * total,
                "mass.ballast.net_buoyancy_range",
                f"within +-20 % of the vehicle mass {total:g} kg",
                [lo, hi],
            )

    @property
    def neutral_mass(self):
        """Rigid-body mass at zero net buoyancy [kg]."""
        return self.static_mass + (self.movable.mass if self.movable is not None else 0.0)


@dataclass(frozen=True)
class Vehicle:
    """A complete glider. With ``coefficients`` given, the K-coefficient hydrodynamic model is
    used; otherwise the geometry build-up (which needs ``wing``; tails are optional).

    water_density [kg/m^3] of the water the vehicle flies in; reference_density [kg/m^3] the
    density at which the mass budget's ballast (the ``net_buoyancy`` input) is stated (default
    water_density); sea: the water's gauge pressure and temperature (:class:`SeaState`, default
    the reference state), which act through the ``[buoyancy]`` model; kinematic_viscosity
    [m^2/s]; gravity [m/s^2]; reference_speed [m/s]
    is the speed at which derivatives and coefficients are reported; reynolds_speed: "actual"
    (default: the build-up's Reynolds numbers follow the flow speed |nu1|, smoothly) or
    "reference" (frozen at reference_speed, so forces scale exactly with V^2); downwash: the
    downwash-gradient model at the horizontal tail, "datcom" (default) or "far-wake";
    downwash_lag: the tail sees the downwash of l/V earlier (alpha-dot term, default on);
    max_angle_of_attack [rad] bounds every trim: the coefficient models have no stall, so
    steady motions beyond it are outside their validity and reported as infeasible.
    ``rate_limits`` maps input names to the actuators' largest rates [SI per s: kg/s, m/s,
    rad/s] (metadata for trajectory optimisation and MPC; not part of ``p``).
    ``sources`` maps a dotted field name to its provenance ("paper: ...", "derived: ...",
    "assumed: ...").
    ``undeclared``: the moment-model parts a steady-flight vehicle file left out (filled with
    placeholders, see :mod:`glider_casadi.steady_vehicle`; not part of ``p``).

    name: the vehicle's name; mass: the MassBudget; hull: the Hull; wing, horizontal_tail,
    vertical_tail: LiftingSurface or None; coefficients: given hydrodynamic coefficients or None;
    buoyancy: the Buoyancy model or None (net buoyancy is then the input); description: free text;
    energy: the EnergyModel (pump efficiency, hotel load, battery) or None.
    """

    name: str
    mass: MassBudget
    hull: Hull
    wing: LiftingSurface | None = None
    horizontal_tail: LiftingSurface | None = None
    vertical_tail: LiftingSurface | None = None
    coefficients: KCoefficients | FlightCoefficients | None = None
    buoyancy: Buoyancy | None = None
    water_density: float = 1025.0
    reference_density: float | None = None
    sea: SeaState | None = None
    kinematic_viscosity: float = 1.19e-6
    gravity: float = 9.81
    reference_speed: float = 0.3
    max_angle_of_attack: float = math.radians(12.0)
    reynolds_speed: str = "actual"
    downwash: str = "datcom"
    downwash_lag: bool = True
    description: str = ""
    rate_limits: tuple[tuple[str, float], ...] = ()
    sources: tuple[tuple[str, str], ...] = ()
    undeclared: tuple[str, ...] = ()
    energy: EnergyModel | None = None

    def __post_init__(self):
        require(
            isinstance(self.name, str) and printable_name(self.name),
            "name",
            "a string of 1 to 200 printable characters (no control characters or line breaks)",
            self.name,
        )
        require(
            isinstance(self.description, str) and printable_description(self.description),
            "description",
            "a string without control characters other than newline and tab",
            self.description,
        )
        check_interval("water_density", self.water_density, 900.0, 1100.0, "kg/m^3")
        if self.reference_density is None:  # the ballast is stated in the vehicle's own water
            object.__setattr__(self, "reference_density", self.water_density)
        check_interval("reference_density", self.reference_density, 900.0, 1100.0, "kg/m^3")
        if self.sea is None:  # at the reference state: P = 0, T = the [buoyancy] reference temperature
            t_ref = self.buoyancy.reference_temperature if self.buoyancy is not None else 10.0
            object.__setattr__(self, "sea", SeaState(temperature=t_ref))
        check_interval("kinematic_viscosity", self.kinematic_viscosity, 1e-7, 1e-4, "m^2/s", lo_open=True)
        check_interval("gravity", self.gravity, 9.7, 9.9, "m/s^2")
        check_interval("reference_speed", self.reference_speed, 0.01, 5.0, "m/s")
        require(
            self.downwash in ("datcom", "far-wake"),
            "downwash",
            "'datcom' (DATCOM 4.4.1 downwash gradient at the tail) or 'far-wake' (2 a/(pi A))",
            self.downwash,
        )
        require(isinstance(self.downwash_lag, bool), "downwash_lag", "true or false", self.downwash_lag)
        require(
            self.reynolds_speed in ("actual", "reference"),
            "reynolds_speed",
            "'actual' (Reynolds numbers follow the flow speed) or 'reference' (frozen at reference_speed)",
            self.reynolds_speed,
        )
        if is_number(self.max_angle_of_attack):
            check_interval("max_angle_of_attack_deg", math.degrees(self.max_angle_of_attack), 2.0, 30.0, "deg")
        for name in ("wing", "horizontal_tail", "vertical_tail"):
            surface = getattr(self, name)
            if surface is not None:
                _validate_surface(surface, name)
        for name, rate in self.rate_limits:
            require(name in INPUT_ORDER, f"rate_limits.{name}", f"an input, one of {INPUT_ORDER}", name)
            check_positive(f"rate_limits.{name}", rate, "SI units per second")
        if self.coefficients is None and self.wing is None:
            raise VehicleValidationError(
                "wing must be given when no [coefficients] table is (the geometry build-up needs a wing), got neither"
            )
        if self.coefficients is not None and any(getattr(self, s) is not None for s in SURFACE_NAMES):
            raise VehicleValidationError(
                "[coefficients] and lifting surfaces exclude each other (the K-coefficient model ignores the "
                f"geometry of {[s for s in SURFACE_NAMES if getattr(self, s) is not None]}): give one of them"
            )

    def check_changed_parts(self, names: Collection[str]) -> None:
        """The checks of :meth:`__post_init__` for a copy of a validated vehicle in which only the
        parts ``names`` (dataclass fields such as 'wing' or 'mass', present before and after) were
        replaced by new parts of their own, which validated themselves when built: only changed
        lifting surfaces are validated here, as every other check reads the vehicle's own fields
        and which parts exist, both unchanged. Any other name runs every check."""
        if not _PART_FIELDS.issuperset(names):
            self.__post_init__()
            return
        for name in SURFACE_NAMES:
            if name in names:  # (new values: validated without the caches of _validate_surface)
                getattr(self, name).validate(name)

    @property
    def hydro_kind(self) -> str:
        """'k-coefficients' or 'geometry'."""
        return "k-coefficients" if self.coefficients is not None else "geometry"

    def source(self, key: str) -> str:
        """Provenance note of a dotted field name, '' when none is recorded."""
        if not isinstance(key, str):
            raise VehicleValidationError(f"key must be a dotted field name (a string), got {key!r:.40}")
        return dict(self.sources).get(key, "")


SURFACE_NAMES = ("wing", "horizontal_tail", "vertical_tail")
_PART_FIELDS = frozenset(("mass", "hull", "coefficients", "buoyancy", *SURFACE_NAMES))  # Vehicle's dataclass fields
INPUT_ORDER = ("net_buoyancy", "movable_mass_x", "roll_mass_angle", "elevator", "rudder")  # model inputs
ANGLE_INPUTS = ("roll_mass_angle", "elevator", "rudder")
METADATA_FIELDS = ("sources", "rate_limits", "undeclared")  # Vehicle fields that are not parameters

ANGLE_FIELDS = {"sweep", "control_max_deflection", "roll_angle_range", "max_angle_of_attack"}


__all__ = [
    "Hull",
    "LiftingSurface",
    "MovableMass",
    "Ballast",
    "MassBudget",
    "KCoefficients",
    "FlightCoefficients",
    "Buoyancy",
    "Vehicle",
    "INPUT_ORDER",
    "ANGLE_INPUTS",
    "METADATA_FIELDS",
    "section_thickness",
]
