"""Models built once per structure: ``build_model`` of a vehicle that differs from a built one
only in values of p reuses that model's functions; the reused model must equal an independent
build of the same vehicle (every function at random points, and the trims), and any change of
structure must give a different key."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.dynamics import MODEL_FUNCTIONS
from glider_casadi.parameters import structure_key, with_changes


def _replace(vehicle, path: str, value):
    """``vehicle`` with the (dotted, dataclass) field ``path`` set to ``value``."""
    head, _, rest = path.partition(".")
    if not rest:
        return dataclasses.replace(vehicle, **{head: value})
    return dataclasses.replace(vehicle, **{head: _replace(getattr(vehicle, head), rest, value)})


# variants that keep the structure: values of p only (a flap's size, not its existence)
VALUE_VARIANTS = {
    "utp-tapered": {
        "wing.span": 1.2,
        "wing.root_chord": 0.09,
        "wing.taper": 0.8,
        "wing.sweep": 0.2,
        "horizontal_tail.control_chord_fraction": 0.45,
        "mass.static_mass": 10.5,
        "mass.static_cg[2]": 0.006,
        "water_density": 1010.0,
        "hull.length": 1.1,
    },
    "slocum-like": {"mass.static_mass": 50.0, "water_density": 1020.0, "mass.movable.mass": 8.0},
}

# structural changes (field path, new value) of utp-tapered: each must change the key
STRUCTURE_CHANGES = [
    ("wing.section", "NACA0012"),
    ("wing.section_model", "polar"),
    ("wing.skin_friction", "turbulent"),
    ("horizontal_tail.control_chord_fraction", 0.0),  # the elevator disappears
    ("vertical_tail.control_chord_fraction", 0.0),  # the rudder disappears
    ("reynolds_speed", "reference"),
    ("downwash", "far-wake"),
    ("downwash_lag", False),
    ("mass.ballast.kind", "bladder"),
    ("mass.movable.roll_angle_range", (0.0, 0.0)),  # the roll input disappears
    ("vertical_tail", None),
]


def _agree(a: gc.GliderModel, b: gc.GliderModel, rng: np.random.Generator) -> None:
    """Every model function of a and b agrees at random states and inputs (p of each model)."""
    np.testing.assert_array_equal(a.p, b.p)
    assert a.param_names == b.param_names and a.input_names == b.input_names
    lo, hi = a.input_bounds()
    for _ in range(5):
        x = rng.uniform(-0.3, 0.3, 12) + np.r_[np.zeros(6), 0.4, np.zeros(5)]
        u = rng.uniform(lo, hi)
        for name in ("f", "F", "M_acc", "outputs"):
            np.testing.assert_allclose(
                np.array(getattr(a, name)(x, u, a.p)), np.array(getattr(b, name)(x, u, b.p)), rtol=1e-12, atol=1e-13
            )
        np.testing.assert_allclose(np.array(a.M(u, a.p)), np.array(b.M(u, b.p)), rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("preset", sorted(VALUE_VARIANTS))
def test_a_variant_in_values_reuses_the_model_and_equals_an_independent_build(preset, rng):
    base = gc.build_model(gc.load_vehicle(preset))
    variant_vehicle = with_changes(base.vehicle, **VALUE_VARIANTS[preset])
    variant_vehicle = dataclasses.replace(variant_vehicle, name=f"{preset}-variant", description="another label")
    assert structure_key(variant_vehicle) == structure_key(base.vehicle)
    reused = gc.build_model(variant_vehicle)
    fresh = gc.build_model(variant_vehicle, reuse=False)
    assert all(getattr(reused, n) is getattr(base, n) for n in MODEL_FUNCTIONS)
    assert reused.shared is base.shared and reused.lock is base.lock
    assert fresh.shared is not base.shared and fresh.f is not base.f
    assert reused.vehicle is variant_vehicle and reused.vehicle.name == f"{preset}-variant"
    assert not np.array_equal(reused.p, base.p)
    _agree(reused, fresh, rng)
    # the trims of the reused model equal the independent build's (and are the variant's own)
    for model_pair in ((reused, fresh),):
        glides = [gc.solve_steady_glide(m, flight_path_angle=math.radians(-25.0), speed=0.3) for m in model_pair]
        np.testing.assert_allclose(glides[0].x, glides[1].x, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(glides[0].u, glides[1].u, rtol=1e-10, atol=1e-12)
        np.testing.assert_array_equal(glides[0].p, reused.p)
        linear = [gc.linearize(m, g) for m, g in zip(model_pair, glides, strict=True)]
        np.testing.assert_allclose(linear[0].A, linear[1].A, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize(("path", "value"), STRUCTURE_CHANGES, ids=[c[0] for c in STRUCTURE_CHANGES])
def test_a_structural_change_gets_its_own_model(presets, path, value):
    base = presets["utp-tapered"]
    changed = _replace(base, path, value)
    assert structure_key(changed) != structure_key(base)
    assert gc.build_model(changed).f is not gc.build_model(base).f


def test_the_reused_models_are_bounded(presets, monkeypatch):
    from glider_casadi import dynamics

    monkeypatch.setattr(dynamics, "BUILT_STRUCTURES", 2)
    monkeypatch.setattr(dynamics, "_built", type(dynamics._built)())
    base = presets["utp-tapered"]
    first = gc.build_model(base)
    assert gc.build_model(base).f is first.f
    gc.build_model(_replace(base, "downwash", "far-wake"))
    gc.build_model(_replace(base, "reynolds_speed", "reference"))  # a third structure: the first goes
    assert len(dynamics._built) == 2
    assert gc.build_model(base).f is not first.f


def test_parameters_of_refuses_a_vehicle_of_another_structure_with_the_same_names(presets):
    """Another section has the same parameter names but another graph: its p must not be used."""
    model = gc.build_model(presets["utp-tapered"])
    other = _replace(presets["utp-tapered"], "wing.section", "NACA0012")
    with pytest.raises(gc.errors.ModelError, match="does not have the structure"):
        model.parameters_of(other)
    p = model.parameters_of(with_changes(model.vehicle, **{"wing.span": 1.1}))
    assert p[model.param_index("wing.span")] == 1.1
