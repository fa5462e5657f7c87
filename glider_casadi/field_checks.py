"""Checks of single vehicle fields (numbers, intervals, ranges, inertia matrices): each raises a
VehicleValidationError saying what was expected and what was given; symbolic (CasADi) values
pass unchecked, so the model builder can rebuild vehicles with symbols."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from glider_casadi.errors import VehicleValidationError


def is_number(value: Any) -> bool:
    """Whether ``value`` is a plain number (not a bool, not a symbol)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def require(cond: bool, name: str, expected: str, value: Any) -> None:
    """VehicleValidationError "{name} must be {expected}, got {value!r}" unless ``cond``."""
    if not cond:
        raise VehicleValidationError(f"{name} must be {expected}, got {value!r}")


def check_positive(name: str, value: Any, unit: str) -> None:
    if is_number(value):
        require(math.isfinite(value) and value > 0, name, f"positive [{unit}]", value)


def check_nonneg(name: str, value: Any, unit: str) -> None:
    if is_number(value):
        require(math.isfinite(value) and value >= 0, name, f"non-negative [{unit}]", value)


def check_finite(name: str, value: Any, unit: str) -> None:
    if is_number(value):
        require(math.isfinite(value), name, f"a finite number [{unit}]", value)


def check_interval(name: str, value: Any, lo: float, hi: float, unit: str, lo_open=False) -> None:
    if is_number(value):
        ok = math.isfinite(value) and (value > lo if lo_open else value >= lo) and value <= hi
        bracket = "(" if lo_open else "["
        require(ok, name, f"in {bracket}{lo:g}, {hi:g}] [{unit}]", value)


def check_range(name: str, rng: Any, unit: str) -> None:
    if all(is_number(v) for v in rng):
        require(
            all(math.isfinite(v) for v in rng) and rng[0] <= rng[1],
            name,
            f"an interval [min, max] with min <= max [{unit}]",
            list(rng),
        )


def check_inertia(name: str, inertia: Any) -> None:
    if all(is_number(v) for row in inertia for v in row):
        mat = np.array(inertia, dtype=float)
        require(bool(np.all(np.isfinite(mat))), name, "a matrix of finite numbers [kg m^2]", inertia)
        require(
            np.allclose(mat, mat.T, rtol=0, atol=1e-12 * max(1.0, np.abs(mat).max())),
            name,
            "a symmetric 3x3 matrix [kg m^2]",
            inertia,
        )
        eig = np.linalg.eigvalsh(0.5 * (mat + mat.T))
        require(
            bool(np.all(eig > 0)),
            name,
            f"positive definite [kg m^2] (eigenvalues {np.round(eig, 6).tolist()})",
            inertia,
        )
        # the triangle inequality I1 + I2 >= I3 is a warning (vehicle_warnings): published
        # data sets break it
