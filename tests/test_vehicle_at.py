"""``model.vehicle_at(p)`` rebuilds and re-validates only what ``p`` changes (issue 30): its verdict
on every single-entry change, valid or not, and the vehicle it returns must equal those of an
independent rebuild from scratch (``with_parameters`` + the full ``check_layout``), error message
included."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import PRESETS

from glider_casadi.dynamics import build_model
from glider_casadi.errors import ModelError, VehicleValidationError
from glider_casadi.parameters import with_parameters
from glider_casadi.vehicle_checks import check_layout

# factors and replacements applied to one entry at a time: small valid steps, sign flips, zeros
# and huge values (most of them invalid somewhere)
STEPS = (lambda v: v * 1.01 + 1e-3, lambda v: -v - 1e-3, lambda v: 0.0, lambda v: v * 1e3 + 10.0)


def _scratch(vehicle, p):
    """Verdict of the full rebuild: ('ok', vehicle) or ('error', message)."""
    try:
        return "ok", check_layout(with_parameters(vehicle, p))
    except VehicleValidationError as exc:
        return "error", str(exc)


def _incremental(model, p):
    try:
        return "ok", model.vehicle_at(p)
    except VehicleValidationError as exc:
        return "error", str(exc)


@pytest.mark.parametrize("preset", PRESETS)
def test_every_single_entry_change_gets_the_verdict_of_a_full_rebuild(model_of, preset):
    model = model_of(preset)
    refused = accepted = 0
    for i in range(len(model.param_names)):
        for step in STEPS:
            p = model.p.copy()
            p[i] = step(p[i])
            if p[i] == model.p[i]:
                continue
            expected, got = _scratch(model.vehicle, p), _incremental(model, p)
            assert got[0] == expected[0], (model.param_names[i], p[i], expected, got)
            if expected[0] == "error":
                assert got[1] == expected[1], model.param_names[i]
                refused += 1
            else:
                assert got[1] == expected[1], model.param_names[i]  # dataclass equality, every field
                accepted += 1
    assert refused > len(model.param_names) // 2 and accepted > len(model.param_names)  # both kinds tested


def test_two_entries_in_different_parts_are_both_checked(model_of):
    """A valid change in one part does not excuse an invalid one in another."""
    model = model_of("utp-tapered")
    p = model.p.copy()
    p[model.param_index("wing.root_chord")] *= 1.05
    p[model.param_index("horizontal_tail.taper")] = 1.5
    with pytest.raises(VehicleValidationError, match=r"horizontal_tail\.taper must be in \(0, 1\]"):
        model.vehicle_at(p)
    p[model.param_index("horizontal_tail.taper")] = 0.9
    assert model.vehicle_at(p).horizontal_tail.taper == pytest.approx(0.9, rel=0, abs=0)


def test_a_model_of_a_vehicle_off_its_layout_checks_every_new_p_in_full(presets):
    """A vehicle assembled in code is not layout-checked; a model of it must then run every
    layout check for a new p (a changed wing does not hide the CG outside the hull)."""
    base = presets["utp-tapered"]
    mass = dataclasses.replace(base.mass, static_cg=(10.0, 0.0, 0.0))
    odd = dataclasses.replace(base, mass=mass)  # passes the field checks, fails the layout
    with pytest.raises(VehicleValidationError, match="inside the hull envelope"):
        check_layout(odd)
    model = build_model(odd)
    p = model.p.copy()
    p[model.param_index("wing.root_chord")] *= 1.05
    with pytest.raises(VehicleValidationError, match=r"mass\.static_cg must be inside the hull envelope"):
        model.vehicle_at(p)


def test_a_non_finite_or_misshapen_p_is_refused(model_of):
    model = model_of("utp-tapered")
    p = model.p.copy()
    p[3] = np.nan
    with pytest.raises(ModelError, match="p must be finite"):
        model.vehicle_at(p)
    with pytest.raises(ModelError, match=r"p must have \d+ entries"):
        model.vehicle_at(model.p[:-1].copy())
    p = model.p.copy()
    p[model.param_index("wing.span")] *= 1.1
    assert model.vehicle_at(list(p)) == model.vehicle_at(p)  # a list is converted and checked
