"""Checks of single vehicle fields (numbers, intervals, ranges, inertia matrices): each raises a
VehicleValidationError saying what was expected and what was given; symbolic (CasADi) values
pass unchecked, so the model builder can rebuild vehicles with symbols."""

from __future__ import annotations

import math
import unicodedata
from functools import lru_cache
from typing import Any

import numpy as np

from glider_casadi.errors import VehicleValidationError


def is_number(value: Any) -> bool:
    """Whether ``value`` is a plain number (not a bool, not a symbol)."""
    kind = type(value)
    if kind is float or kind is int:  # the common case, without the isinstance chain
        return True
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def require(cond: bool, name: str, expected: str, value: Any) -> None:
    """VehicleValidationError "{name} must be {expected}, got {value!r}" unless ``cond``."""
    if not cond:
        raise VehicleValidationError(f"{name} must be {expected}, got {value!r}")


# the messages below are formatted only when a check fails (vehicles are re-validated per new p)
def check_positive(name: str, value: Any, unit: str) -> None:
    if (type(value) is float or is_number(value)) and not (math.isfinite(value) and value > 0):
        require(False, name, f"positive [{unit}]", value)


def check_nonneg(name: str, value: Any, unit: str) -> None:
    if (type(value) is float or is_number(value)) and not (math.isfinite(value) and value >= 0):
        require(False, name, f"non-negative [{unit}]", value)


def check_finite(name: str, value: Any, unit: str) -> None:
    if (type(value) is float or is_number(value)) and not math.isfinite(value):
        require(False, name, f"a finite number [{unit}]", value)


def check_interval(name: str, value: Any, lo: float, hi: float, unit: str, lo_open=False) -> None:
    if type(value) is float or is_number(value):
        ok = math.isfinite(value) and (value > lo if lo_open else value >= lo) and value <= hi
        if not ok:
            bracket = "(" if lo_open else "["
            require(False, name, f"in {bracket}{lo:g}, {hi:g}] [{unit}]", value)


def check_range(name: str, rng: Any, unit: str) -> None:
    if all(is_number(v) for v in rng) and not (all(math.isfinite(v) for v in rng) and rng[0] <= rng[1]):
        require(False, name, f"an interval [min, max] with min <= max [{unit}]", list(rng))


@lru_cache(maxsize=256)
def _inertia_problem(inertia: tuple) -> str | None:
    """What a numeric inertia matrix fails to be (None when valid); cached by value, as sweeps
    rebuild vehicles whose inertias rarely change."""
    mat = np.array(inertia, dtype=float)
    if not np.all(np.isfinite(mat)):
        return "a matrix of finite numbers [kg m^2]"
    if not np.allclose(mat, mat.T, rtol=0, atol=1e-12 * max(1.0, np.abs(mat).max())):
        return "a symmetric 3x3 matrix [kg m^2]"
    eig = np.linalg.eigvalsh(0.5 * (mat + mat.T))
    if not np.all(eig > 0):
        return f"positive definite [kg m^2] (eigenvalues {np.round(eig, 6).tolist()})"
    return None


def check_inertia(name: str, inertia: Any) -> None:
    if all(is_number(v) for row in inertia for v in row):
        try:
            problem = _inertia_problem(inertia)
        except TypeError:  # an unhashable matrix (lists): checked uncached
            problem = _inertia_problem.__wrapped__(inertia)
        if problem is not None:
            require(False, name, problem, inertia)
        # the triangle inequality I1 + I2 >= I3 is a warning (vehicle_warnings): published
        # data sets break it


@lru_cache(maxsize=64)
def printable_name(name: str) -> bool:
    """Whether a name has 1 to 200 characters, none a control character or line break (cached:
    a vehicle rebuilt for a new p keeps its name)."""
    return 0 < len(name) <= 200 and not any(unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp") for ch in name)


@lru_cache(maxsize=64)
def printable_description(text: str) -> bool:
    """Whether a text has no control characters other than newline and tab (cached)."""
    return not any(unicodedata.category(ch) in ("Cc", "Cf") and ch not in "\n\t" for ch in text)
