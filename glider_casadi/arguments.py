"""Checks of the types of public functions' arguments, so that a wrong type (None, a string
where a model belongs, a dict where numbers belong) is a GliderError naming what was expected
and what was given instead of an AttributeError or TypeError from deep inside."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi.errors import GliderError, ModelError
from glider_casadi.model_evaluation import NumericEvaluation


def model_argument(model: Any, what: str = "model", error: type[GliderError] = ModelError):
    """``model`` when it is a GliderModel (its numeric-evaluation base class: no import of the
    dynamics module, which imports this one), else ``error``."""
    if not isinstance(model, NumericEvaluation):
        raise error(f"{what} must be a GliderModel (gc.build_model(vehicle)), got {type(model).__name__}")
    return model


def instance_argument(value: Any, cls: type, what: str, hint: str, error: type[GliderError] = ModelError):
    """``value`` when it is a ``cls``, else ``error`` saying where one comes from (``hint``)."""
    if not isinstance(value, cls):
        raise error(f"{what} must be a {cls.__name__} ({hint}), got {type(value).__name__}")
    return value


def path_argument(value: Any, what: str, error: type[GliderError] = ModelError) -> Path:
    """``value`` as a Path when it is a non-empty str or os.PathLike without NUL bytes."""
    if not isinstance(value, (str, os.PathLike)) or isinstance(value, bytes):
        raise error(f"{what} must be a file path (str or pathlib.Path), got {type(value).__name__}")
    text = os.fspath(value)
    if not isinstance(text, str) or not text or "\0" in text:
        raise error(f"{what} must be a non-empty file path without NUL characters, got {text!r}")
    return Path(text)


def float_array(value: Any, what: str, error: type[GliderError] = ModelError) -> np.ndarray:
    """``value`` as a float array; ``error`` when it holds no numbers."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be numbers (an array of floats), got {type(value).__name__}") from None


def real_number(
    value: Any,
    what: str,
    error: type[GliderError] = ModelError,
    *,
    lower: float = -math.inf,
    upper: float = math.inf,
    unit: str = "",
) -> float:
    """``value`` as a finite float in [``lower``, ``upper``] (a bool, a string, an array of
    another size than one: ``error`` naming ``what``, the range and its ``unit``)."""
    bracket = f" [{unit}]" if unit else ""
    expected = (
        f"must be in [{lower:g}, {upper:g}]{bracket} (a finite number)"
        if math.isfinite(lower) or math.isfinite(upper)
        else f"must be a finite number{bracket}"
    )
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise error(f"{what} {expected}, got {value!r:.40}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise error(f"{what} {expected}, got {type(value).__name__} {value!r:.40}") from None
    if not (math.isfinite(number) and lower <= number <= upper):
        raise error(f"{what} {expected}, got {number!r}")
    return number


def seed_argument(value: Any, what: str = "seed", error: type[GliderError] = ModelError) -> int | None:
    """``value`` when it is None (fresh randomness) or a non-negative integer, else ``error``."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise error(f"{what} must be None or a non-negative integer, got {value!r:.40}")
    return int(value)


def choice_argument(value: Any, choices: tuple[str, ...], what: str, error: type[GliderError] = ModelError) -> str:
    """``value`` when it is one of the strings ``choices``, else ``error`` listing them."""
    if not isinstance(value, str) or value not in choices:
        raise error(f"{what} must be one of {choices}, got {value!r:.40}")
    return value


def names_argument(value: Any, what: str, error: type[GliderError] = ModelError) -> tuple[str, ...]:
    """``value`` as a tuple of names when it is a list or tuple of strings (a single string is
    refused: it would be read letter by letter), else ``error``."""
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
        raise error(f"{what} must be a list or tuple of names (strings), got {type(value).__name__} {value!r:.40}")
    return tuple(value)


def name_argument(value: Any, what: str, error: type[GliderError] = ModelError) -> str:
    """``value`` when it is a string, else ``error`` (before any lookup by it)."""
    if not isinstance(value, str):
        raise error(f"{what} must be a name (a string), got {type(value).__name__} {value!r:.40}")
    return value
