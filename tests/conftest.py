"""Shared fixtures: the shipped presets and their compiled models, built once per session.

Building a geometry model costs about 0.2 s, so tests take the session-scoped models below and
never call ``build_model`` on a preset themselves unless they need a variant (MX, ideal fluid).

The background compilation of trim kernels (``compiled="auto"``) is off in the tests, so every
result is reproducible whatever the compiler's timing; the compiled path has its own tests
(``compiled=True``, and "auto" switched back on).
"""

from __future__ import annotations

import os

os.environ.setdefault("GLIDER_CASADI_COMPILE", "0")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from glider_casadi.dynamics import build_model  # noqa: E402
from glider_casadi.vehicles import load_vehicle  # noqa: E402

PRESETS = ("slocum-gliderflight", "slocum-like", "utp-rectangular", "utp-tapered")
GEOMETRY_PRESETS = ("utp-rectangular", "utp-tapered")


@pytest.fixture(scope="session")
def presets():
    """Every preset vehicle by name, loaded once."""
    return {name: load_vehicle(name) for name in PRESETS}


@pytest.fixture(scope="session")
def models(presets):
    """Compiled SX models (viscous) of every preset by name."""
    return {name: build_model(vehicle) for name, vehicle in presets.items()}


@pytest.fixture(scope="session")
def model_of(models):
    """The compiled model of a preset by name (shared, so solvers cached on it are reused)."""
    return models.__getitem__


@pytest.fixture(scope="session")
def ideal_models(presets):
    """Compiled SX ideal-fluid models (``viscous=False``) of every preset by name."""
    return {name: build_model(vehicle, viscous=False) for name, vehicle in presets.items()}


@pytest.fixture(scope="session")
def mx_models(presets):
    """Compiled MX models of every preset by name."""
    return {name: build_model(vehicle, "MX") for name, vehicle in presets.items()}


@pytest.fixture(params=PRESETS)
def preset_name(request):
    """Parametrises a test over the three preset names."""
    return request.param


@pytest.fixture(params=GEOMETRY_PRESETS)
def geometry_preset_name(request):
    """Parametrises a test over the two geometry build-up presets."""
    return request.param


@pytest.fixture
def rng():
    """A seeded random generator, so that every run draws the same 'random' points."""
    return np.random.default_rng(20150315)
