"""The table parts of a vehicle definition: hydrodynamic force coefficients given directly
(``[coefficients]``: the K form of the seed paper, or the dimensionless C form with the
operators' model forms) and the flight-data buoyancy model (``[buoyancy]``). Held by
:class:`glider_casadi.vehicle.Vehicle` as optional fields."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glider_casadi.coefficient_forms import check_forms, force_density
from glider_casadi.field_checks import (
    check_finite,
    check_interval,
    check_nonneg,
    check_positive,
    is_number,
    require,
)


@dataclass(frozen=True)
class KCoefficients:
    """Given hydrodynamic coefficients in the Graver/Zhang K form (theory §4(b)).

    Forces [N] D = (K_D0 + K_D a^2) V^2, SF = K_beta b V^2, L = (K_L0 + K_L a) V^2; moments [N m]
    T1 = (K_MR b + K_p p) V^2, T2 = (K_M0 + K_M a + K_q q) V^2, T3 = (K_MY b + K_r r) V^2, all in
    the flow frame and rotated to the body frame. Units: K_D0, K_L0, K_D, K_L, K_beta [kg/m];
    K_M0, K_M, K_MR, K_MY [kg]; K_p, K_q, K_r [kg s]. ``added_mass`` is the 6x6 matrix M_A [SI]
    about the CO (positive-definite, Fossen sign: positive diagonal). ``munk_in_coefficients``:
    True when the moment coefficients were measured (CFD/tow tank) and so already contain the
    Munk moment; the model then removes the translational part of the added-mass Coriolis
    moment to avoid counting it twice (theory §2.3 option (ii)).
    """

    K_D0: float
    K_D: float
    K_L0: float
    K_L: float
    K_M0: float
    K_M: float
    K_q: float
    added_mass: tuple[tuple[float, ...], ...]
    K_beta: float = 0.0
    K_MR: float = 0.0
    K_p: float = 0.0
    K_MY: float = 0.0
    K_r: float = 0.0
    munk_in_coefficients: bool = False

    def __post_init__(self):
        _check_coefficients(self, "K", ("kg/m", "kg/m", "kg/m", "kg s"))


@dataclass(frozen=True)
class FlightCoefficients:
    """Dimensionless coefficients beside the K form (``[coefficients]`` with a reference_area):
    K = 1/2 rho S C for the forces (C_D0, C_D per rad^2, C_L0, C_L and C_beta per rad), 1/2 rho S l C
    for the moments (C_M0, C_M, C_MR, C_MY per rad) and for the rate terms (C_q, C_p, C_r [s]),
    so every force scales with the water density ``rho`` of the parameter vector. The rate terms
    keep the K form's V^2 q (damping moment 1/2 rho S l C_q q V^2), not the aeronautical
    C_mq q l / (2 V): they match that form only at one speed.
    reference_area S [m^2], reference_length l [m]; added_mass and munk_in_coefficients as in
    :class:`KCoefficients`. Model forms (:mod:`glider_casadi.coefficient_forms`): drag_scaling
    "constant" | "dynamic-pressure" (C_D0 (q/q_ref)^s) | "reynolds" (C_D0 (Re/Re_ref)^s) with
    s = drag_exponent, drag_reference = q_ref [Pa] or Re_ref [-]; angle_unit "rad" | "deg" of C_L
    and C_D; force_density "sample" | "reference" (forces at reference_density rho0 [kg/m^3]).
    """

    reference_area: float
    C_D0: float
    C_D: float
    C_L: float
    added_mass: tuple[tuple[float, ...], ...]
    reference_length: float = 1.0
    C_L0: float = 0.0
    C_M0: float = 0.0
    C_M: float = 0.0
    C_q: float = 0.0
    C_beta: float = 0.0
    C_MR: float = 0.0
    C_p: float = 0.0
    C_MY: float = 0.0
    C_r: float = 0.0
    munk_in_coefficients: bool = False
    drag_scaling: str = "constant"
    drag_exponent: float = 0.0
    drag_reference: float = 1.0
    angle_unit: str = "rad"
    force_density: str = "sample"
    reference_density: float = 1025.0

    def __post_init__(self):
        check_positive("coefficients.reference_area", self.reference_area, "m^2")
        check_positive("coefficients.reference_length", self.reference_length, "m")
        check_forms(self)
        unit = self.angle_unit if self.angle_unit in ("rad", "deg") else "rad"
        _check_coefficients(self, "C", ("-", f"1/{unit}^2", f"1/{unit}", "s"))

    def k_form(self, rho) -> KCoefficients:
        """The K coefficients at water density rho [kg/m^3] (numbers or CasADi expressions; the
        reference_density instead when force_density = "reference"). K_L and K_D are per
        ``angle_unit``; the drag's speed factor is applied by the hydrodynamic model."""
        force = 0.5 * force_density(self, rho) * self.reference_area
        moment = force * self.reference_length
        return KCoefficients(
            K_D0=force * self.C_D0,
            K_D=force * self.C_D,
            K_L0=force * self.C_L0,
            K_L=force * self.C_L,
            K_beta=force * self.C_beta,
            K_M0=moment * self.C_M0,
            K_M=moment * self.C_M,
            K_MR=moment * self.C_MR,
            K_MY=moment * self.C_MY,
            K_q=moment * self.C_q,
            K_p=moment * self.C_p,
            K_r=moment * self.C_r,
            added_mass=self.added_mass,
            munk_in_coefficients=self.munk_in_coefficients,
        )


def _check_coefficients(coefficients, prefix: str, units: tuple[str, str, str, str]) -> None:
    """The checks both coefficient forms share (``prefix`` "K" or "C"; units of D0, D, L and the
    pitch damping q): positive zero-lift drag and lift slope, non-negative induced drag and pitch
    damping, finite moment and lateral terms, and a valid added-mass matrix."""

    def value(name):
        return getattr(coefficients, f"{prefix}_{name}")

    check_positive(f"coefficients.{prefix}_D0", value("D0"), units[0])
    check_nonneg(f"coefficients.{prefix}_D", value("D"), units[1])
    check_positive(f"coefficients.{prefix}_L", value("L"), units[2])
    for name in ("L0", "M0", "M", "q", "beta", "MR", "p", "MY", "r"):
        check_finite(f"coefficients.{prefix}_{name}", value(name), "SI")
    q = value("q")
    check_nonneg(f"coefficients.-{prefix}_q (pitch damping)", -q if is_number(q) else 0.0, units[3])
    added_mass = coefficients.added_mass
    require(
        len(added_mass) == 6 and all(len(r) == 6 for r in added_mass),
        "coefficients.added_mass",
        "a 6x6 matrix",
        added_mass,
    )
    if all(is_number(v) for row in added_mass for v in row):
        mat = np.array(added_mass, dtype=float)
        require(bool(np.all(np.isfinite(mat))), "coefficients.added_mass", "a matrix of finite numbers", added_mass)
        require(
            np.allclose(mat, mat.T, atol=1e-9 * max(1.0, np.abs(mat).max())),
            "coefficients.added_mass",
            "symmetric (M_A = M_A^T)",
            added_mass,
        )
        eig = np.linalg.eigvalsh(mat)
        require(
            bool(np.all(eig >= -1e-12 * max(1.0, eig.max()))),
            "coefficients.added_mass",
            f"positive semi-definite (eigenvalues {np.round(eig, 6).tolist()})",
            added_mass,
        )
        require(
            bool(np.all(np.diag(mat)[:3] > 0)),
            "coefficients.added_mass",
            "a matrix with positive translational added masses (a body in water always has them)",
            added_mass,
        )


@dataclass(frozen=True)
class Buoyancy:
    """Buoyancy model for flight data (``[buoyancy]``): the displaced volume
    V = hull_volume f(P, T) + V_bp (f(P, T) if compress_pumped_volume else 1) at gauge pressure
    P [Pa] and temperature T [deg C], with the hull factor f by ``compression``:
    "linear" (default) f = 1 - compressibility P + thermal_expansion (T - reference_temperature),
    "exponential" f = exp(-compressibility P + thermal_expansion (T - reference_temperature))
    (the Seaglider basestation's form); V_bp [m^3] the buoyancy engine's pumped volume (reported
    in cm^3, positive = more buoyant), compressed with the hull when ``compress_pumped_volume``
    (default false). Net buoyancy m0 = m - rho V [kg], heavy positive, with m the vehicle's mass
    (static + movable). hull_volume [m^3] at P = 0 and reference_temperature [deg C];
    compressibility [1/Pa]; thermal_expansion [1/K].
    """

    hull_volume: float
    compressibility: float = 0.0
    thermal_expansion: float = 0.0
    reference_temperature: float = 10.0
    compression: str = "linear"
    compress_pumped_volume: bool = False

    def __post_init__(self):
        forms = ("linear", "exponential")
        require(self.compression in forms, "buoyancy.compression", "'linear' or 'exponential'", self.compression)
        flag = self.compress_pumped_volume
        require(isinstance(flag, bool), "buoyancy.compress_pumped_volume", "true or false", flag)
        check_positive("buoyancy.hull_volume", self.hull_volume, "m^3")
        check_interval("buoyancy.compressibility", self.compressibility, 0.0, 1e-7, "1/Pa")
        check_interval("buoyancy.thermal_expansion", self.thermal_expansion, -1e-3, 1e-3, "1/K")
        check_interval("buoyancy.reference_temperature", self.reference_temperature, -5.0, 40.0, "deg C")
