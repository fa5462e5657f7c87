"""The built-in metrics of the registry (:mod:`glider_casadi.design.metrics`): the trim
quantities and controls, the flow-force, energy, mass-budget, current and geometry metrics as
CasADi expressions, and the linear ones (eigenvalues, stability margins) evaluated from verified
trims, with their batched forms (:mod:`glider_casadi.design.linear_metrics`). Registered when
:mod:`glider_casadi.design` is imported."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from glider_casadi import geometry
from glider_casadi.design import budget_metrics as budget
from glider_casadi.design import linear_metrics as lm
from glider_casadi.design.metrics import KINDS, SURFACES, PointSymbols, register_metric
from glider_casadi.dynamics import INPUT_UNITS, GliderModel
from glider_casadi.errors import ModelError
from glider_casadi.frames import rot_zyx
from glider_casadi.trim import TrimPoint
from glider_casadi.vehicle import INPUT_ORDER


# ----------------------------------------------------------------------------- smooth metrics
def _flow_force(s: PointSymbols):
    """Hydrodynamic force (tau_hyd + Munk/Coriolis force) resolved along and across the velocity
    [N]: (drag, lift magnitude)."""
    tau, coriolis, _, _ = s.model.terms(s.x, s.u, s.p)
    force = tau[0:3] + coriolis[0:3]
    v_hat = s.x[6:9] / s.speed
    along = ca.dot(force, v_hat)
    lift = ca.sqrt(ca.fmax(ca.sumsqr(force - along * v_hat), 1e-30))
    return -along, lift


def _ground_speed(s: PointSymbols):
    """|R nu_1 + v_c| in the horizontal plane [m/s] (the current of p, a glide heading north)."""
    velocity = rot_zyx(s.x[3], s.x[4], s.x[5]) @ s.x[6:9]
    sea = s.vehicle.sea
    return ca.sqrt((velocity[0] + sea.current_north) ** 2 + (velocity[1] + sea.current_east) ** 2 + 1e-24)


def _surface_area(name: str):
    def area(s: PointSymbols):
        surf = getattr(s.vehicle, name)
        return geometry.reference_area(surf, name == "vertical_tail")

    return area


def _surface_aspect(name: str):
    def aspect(s: PointSymbols):
        surf = getattr(s.vehicle, name)
        return geometry.effective_aspect_ratio(surf, name == "vertical_tail")

    return aspect


def _tip_reynolds(name: str):
    def reynolds(s: PointSymbols):
        surf = getattr(s.vehicle, name)
        return s.speed * surf.root_chord * surf.taper / s.vehicle.kinematic_viscosity

    return reynolds


def _min_chord_reynolds(s: PointSymbols):
    surfaces = [getattr(s.vehicle, n) for n in SURFACES if getattr(s.model.vehicle, n) is not None]
    if not surfaces:
        return ca.SX(np.nan)
    tip = surfaces[0].root_chord * surfaces[0].taper
    for surf in surfaces[1:]:
        tip = ca.fmin(tip, surf.root_chord * surf.taper)
    return s.speed * tip / s.vehicle.kinematic_viscosity


def _min_chord(s: PointSymbols):
    surfaces = [getattr(s.vehicle, n) for n in SURFACES if getattr(s.model.vehicle, n) is not None]
    chord = surfaces[0].root_chord * surfaces[0].taper
    for surf in surfaces[1:]:
        chord = ca.fmin(chord, surf.root_chord * surf.taper)
    return chord


def register_builtin() -> None:
    """Register every built-in metric (run once, on import of this module)."""
    smooth = [
        ("speed", "m/s", "speed through the water |nu1|", lambda s: s.w[0]),
        ("alpha", "rad", "angle of attack", lambda s: s.w[1]),
        ("beta", "rad", "sideslip angle", lambda s: s.w[2]),
        ("phi", "rad", "roll angle", lambda s: s.w[3]),
        ("theta", "rad", "pitch angle", lambda s: s.w[4]),
        ("yaw_rate", "rad/s", "yaw rate about the vertical, positive turning to starboard", lambda s: s.w[5]),
        ("flight_path_angle", "rad", "flight-path angle, negative descending", lambda s: ca.asin(-s.sink / s.w[0])),
        ("sink_rate", "m/s", "depth rate, positive down", lambda s: s.sink),
        ("horizontal_speed", "m/s", "speed through the water in the horizontal plane", lambda s: s.horizontal_speed),
        (
            "lift_to_drag",
            "-",
            "hydrodynamic lift over drag (forces across/along the velocity, incl. Munk)",
            lambda s: (lambda d, lift: lift / d)(*_flow_force(s)),
        ),
        (
            "glide_ratio",
            "-",
            "horizontal distance per depth change, horizontal_speed / |sink_rate|",
            lambda s: s.horizontal_speed / ca.fabs(s.sink),
        ),
        (
            "min_chord_reynolds",
            "-",
            "smallest chord Reynolds number of the lifting surfaces (tip chord at the trim speed)",
            _min_chord_reynolds,
        ),
    ]
    for name, unit, desc, expr in smooth:
        register_metric(name, unit, desc, expression=expr)
    register_metric(
        "turn_radius",
        "m",
        "turn radius of the helix, signed: positive turning to starboard",
        expression=lambda s: s.horizontal_speed / s.w[5],
        kinds=("spiral",),
    )
    register_metric(
        "turn_radius_magnitude",
        "m",
        "turn radius of the helix |R|, either direction",
        expression=lambda s: s.horizontal_speed / ca.fabs(s.w[5]),
        kinds=("spiral",),
    )
    register_metric(
        "range_per_energy",
        "m/J",
        "horizontal distance per unit energy: horizontal_speed / mean_power, pumping |m0|/rho of "
        "volume against the pressure rho g z at the bottom of each dive of depth z (|m0| g z per half "
        "cycle, i.e. |m0| g |sink_rate| on average) at the pump efficiency, plus the hotel load "
        "(vehicle.energy; without it an ideal pump and no hotel load: glide_ratio / (|m0| g)); m0 the "
        "local net buoyancy m - rho V in the trim's water",
        expression=budget.range_per_energy,
    )
    register_metric(
        "mean_power",
        "W",
        "mean electric power: |m0| g |sink_rate| / pump_efficiency + hotel_power (vehicle.energy), m0 local",
        expression=budget.mean_power,
    )
    register_metric(
        "endurance",
        "s",
        "battery_energy / mean_power: time until the usable battery energy is spent (vehicle.energy)",
        expression=lambda s: budget.energy_model(s, "endurance").battery_energy / budget.mean_power(s),
    )
    register_metric(
        "mission_range",
        "m",
        "horizontal distance flown on the battery: endurance x horizontal_speed (vehicle.energy)",
        expression=lambda s: (
            budget.energy_model(s, "mission_range").battery_energy / budget.mean_power(s) * s.horizontal_speed
        ),
    )
    register_metric("min_chord", "m", "smallest chord of the lifting surfaces (a tip chord)", expression=_min_chord)
    for name, unit, desc, part in budget.MASS_METRICS:  # at the trim's ballast and internal-mass positions
        register_metric(name, unit, desc, expression=(lambda f: lambda s: f(budget.declared_mass_properties(s)))(part))
    for name, unit, desc, expr in budget.LAYOUT_METRICS:
        register_metric(name, unit, desc, expression=expr)
    register_metric(
        "depth_per_turn",
        "m",
        "depth change per full turn, positive descending",
        expression=lambda s: 2 * math.pi * s.sink / ca.fabs(s.w[5]),
        kinds=("spiral",),
    )
    # --- currents (issue 25): the trim flies in the water of p, heading north (psi = 0), in the
    # uniform current sea.current_north/east of p; over ground its velocity adds the current
    register_metric(
        "ground_speed",
        "m/s",
        "horizontal speed over ground in the current of p (sea.current_north/east), the glide heading north",
        expression=lambda s: _ground_speed(s),
        kinds=("glide",),
    )
    register_metric(
        "range_over_ground",
        "-",
        "horizontal distance over ground per depth change in the current of p, ground_speed / |sink_rate| "
        "(times a dive's depth: its range over ground), the glide heading north",
        expression=lambda s: _ground_speed(s) / ca.fabs(s.sink),
        kinds=("glide",),
    )
    for name in INPUT_ORDER:
        register_metric(
            name, INPUT_UNITS[name], f"control input {name}", expression=(lambda n: lambda s: s.control(n))(name)
        )
    for surf in SURFACES:
        register_metric(f"{surf}.area", "m^2", f"{surf} reference planform area", expression=_surface_area(surf))
        register_metric(f"{surf}.aspect_ratio", "-", f"{surf} effective aspect ratio", expression=_surface_aspect(surf))
        register_metric(
            f"{surf}.tip_chord_reynolds",
            "-",
            f"{surf} tip-chord Reynolds number at the trim speed",
            expression=_tip_reynolds(surf),
        )
    linear = [
        (
            "max_real_eigenvalue",
            "1/s",
            "largest real part of the eigenvalues of the reduced 8-state model (negative: stable)",
            _max_real_eigenvalue,
            KINDS,
            lm.max_real_eigenvalue,
        ),
        (
            "slowest_mode_damping_ratio",
            "-",
            "damping ratio of the slowest mode (reduced model)",
            lambda m, t: _slowest(m, t)[0],
            KINDS,
            lm.slowest_mode_damping_ratio,
        ),
        (
            "slowest_mode_time_constant",
            "s",
            "time constant 1/|Re| of the slowest mode (reduced model)",
            lambda m, t: _slowest(m, t)[1],
            KINDS,
            lm.slowest_mode_time_constant,
        ),
        (
            "G_H",
            "-",
            "horizontal-plane (sway-yaw) stability margin 1 - N_v Y_r/(N_r Y_v)",
            lambda m, t: _margins(m, t).G_H,
            ("glide",),
            lm.horizontal_margin,
        ),
        (
            "G_V",
            "-",
            "vertical-plane (heave-pitch) stability margin 1 - M_w Z_q/(M_q Z_w)",
            lambda m, t: _margins(m, t).G_V,
            ("glide",),
            lm.vertical_margin,
        ),
        (
            "residual_norm",
            "-",
            "scaled force residual of the verified trim",
            lambda m, t: t.residual_norm,
            KINDS,
            lm.residual_norms,
        ),
    ]
    for name, unit, desc, fun, kinds, batch in linear:
        register_metric(name, unit, desc, evaluate=fun, kinds=kinds, batch=batch)


def _reduced(model: GliderModel, trim: TrimPoint):
    from glider_casadi.linearize import linearize

    return linearize(model, trim, "reduced", inputs=())


def _max_real_eigenvalue(model: GliderModel, trim: TrimPoint) -> float:
    return float(np.max(np.linalg.eigvals(_reduced(model, trim).A).real))


def _slowest(model: GliderModel, trim: TrimPoint) -> tuple[float, float]:
    eig = np.linalg.eigvals(_reduced(model, trim).A)
    eig = eig[np.abs(eig) > 1e-9]
    if eig.size == 0:
        raise ModelError("every eigenvalue of the reduced model is zero: no slowest mode")
    lam = eig[np.argmax(eig.real)]
    return float(-lam.real / abs(lam)), float(1 / abs(lam.real)) if lam.real != 0 else math.inf


def _margins(model: GliderModel, trim: TrimPoint):
    from glider_casadi.stability import stability_margins

    return stability_margins(model, trim)


register_builtin()

__all__ = ["register_builtin"]
