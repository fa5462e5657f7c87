"""Vehicle definition: TOML round trip, validation, parameter vector, property-based checks."""

from __future__ import annotations

import copy
import dataclasses
import math
import re

import numpy as np
import pytest
from conftest import PRESETS, STEADY_PRESETS  # noqa: E402
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from glider_casadi.dynamics import build_model
from glider_casadi.errors import GliderError, UnknownVehicleError, VehicleValidationError
from glider_casadi.parameters import parameter_names, parameter_values, with_changes, with_parameters
from glider_casadi.vehicle import section_thickness
from glider_casadi.vehicle_checks import vehicle_warnings
from glider_casadi.vehicles import (
    dumps_vehicle,
    load_vehicle,
    loads_vehicle,
    preset_names,
    save_vehicle,
    vehicle_from_dict,
    vehicle_to_dict,
)


def _set(data: dict, path: tuple, value) -> dict:
    """Deep copy of ``data`` with the entry at ``path`` (keys and list indices) replaced."""
    out = copy.deepcopy(data)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


def _delete(data: dict, path: tuple) -> dict:
    out = copy.deepcopy(data)
    node = out
    for key in path[:-1]:
        node = node[key]
    del node[path[-1]]
    return out


# ----------------------------------------------------------------------------- presets and TOML
def test_preset_names():
    assert preset_names() == sorted(PRESETS + STEADY_PRESETS)


def test_presets_load(presets, preset_name):
    vehicle = presets[preset_name]
    assert vehicle.name == preset_name
    assert vehicle.hydro_kind == ("k-coefficients" if preset_name.startswith("slocum") else "geometry")
    assert vehicle.source("mass.movable.mass") != ""  # every preset records provenance


def test_toml_round_trip_is_lossless(presets, preset_name):
    vehicle = presets[preset_name]
    text = dumps_vehicle(vehicle)
    back = loads_vehicle(text)
    assert back == vehicle
    assert parameter_names(back) == parameter_names(vehicle)
    np.testing.assert_array_equal(parameter_values(back), parameter_values(vehicle))
    assert dumps_vehicle(back) == text  # and the text is a fixed point


def test_save_and_load_by_path(presets, tmp_path):
    vehicle = presets["utp-tapered"]
    path = save_vehicle(vehicle, tmp_path / "copy.toml")
    assert load_vehicle(path) == vehicle
    assert load_vehicle(str(path)) == vehicle


def test_dict_round_trip(presets, preset_name):
    vehicle = presets[preset_name]
    assert vehicle_from_dict(vehicle_to_dict(vehicle)) == vehicle


def test_toml_angles_are_degrees(presets):
    text = dumps_vehicle(presets["utp-rectangular"])
    assert re.search(r"^control_max_deflection_deg = 25\.0$", text, re.M)
    assert presets["utp-rectangular"].horizontal_tail.control_max_deflection == pytest.approx(
        math.radians(25), rel=1e-15
    )


def test_toml_round_trip_of_multiline_text(presets):
    vehicle = dataclasses.replace(presets["utp-tapered"], description="line one\nline two\ttabbed")
    assert loads_vehicle(dumps_vehicle(vehicle)) == vehicle


def test_toml_round_trip_of_quotes_and_backslashes(presets):
    vehicle = dataclasses.replace(presets["utp-tapered"], description='a "quoted" C:\\path é')
    assert loads_vehicle(dumps_vehicle(vehicle)) == vehicle


def test_toml_round_trip_of_radian_angles(presets):
    vehicle = with_changes(presets["utp-tapered"], **{"wing.sweep": 0.098})
    assert loads_vehicle(dumps_vehicle(vehicle)) == vehicle


def test_toml_round_trip_of_angles_that_came_from_degrees(presets):
    for deg in (0.5, 5.6, 12.3, 33.3, -17.0):
        vehicle = with_changes(presets["utp-tapered"], **{"wing.sweep": math.radians(deg)})
        assert loads_vehicle(dumps_vehicle(vehicle)) == vehicle


def test_unknown_preset_raises():
    with pytest.raises(UnknownVehicleError, match=r"got 'no-such-glider'"):
        load_vehicle("no-such-glider")
    with pytest.raises(LookupError):  # leaves subclass the matching built-in
        load_vehicle("no-such-glider")


def test_missing_file_raises(tmp_path):
    with pytest.raises(UnknownVehicleError, match="existing TOML file"):
        load_vehicle(tmp_path / "absent.toml")


def test_invalid_toml_text_raises():
    with pytest.raises(VehicleValidationError, match="not valid TOML"):
        loads_vehicle("name = \n")


# ----------------------------------------------------------------------------- validation rules
_BAD = [
    # (path, value, message pattern)
    (("hull", "length"), -1.0, r"hull\.length must be positive \[m\], got -1\.0"),
    (("hull", "length"), 0.0, r"hull\.length must be positive"),
    (("hull", "diameter"), 0.0, r"hull\.diameter must be positive"),
    (("hull", "diameter"), 2.0, r"hull\.diameter must be at most 0\.95 x hull\.length"),
    (("wing", "span"), -0.2, r"wing\.span must be positive \[m\], got -0\.2"),
    (("wing", "root_chord"), 0.0, r"wing\.root_chord must be positive"),
    (("horizontal_tail", "span"), 0.0, r"horizontal_tail\.span must be positive"),
    (("vertical_tail", "root_chord"), -0.01, r"vertical_tail\.root_chord must be positive"),
    (("wing", "taper"), 0.0, r"wing\.taper must be in \(0, 1\]"),
    (("wing", "taper"), -0.5, r"wing\.taper must be in \(0, 1\]"),
    (("wing", "taper"), 1.2, r"wing\.taper must be in \(0, 1\]"),
    (("wing", "exposed_root_offset"), 0.9, r"wing\.exposed_root_offset must be less than"),
    (("wing", "sweep_deg"), 70.0, r"wing\.sweep"),
    (("mass", "static_mass"), 0.0, r"mass\.static_mass must be positive \[kg\]"),
    (("mass", "static_mass"), -40.0, r"mass\.static_mass must be positive \[kg\]"),
    (("mass", "movable", "mass"), 0.0, r"mass\.movable\.mass must be positive \[kg\]"),
    (
        ("mass", "static_inertia"),
        [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
        r"mass\.static_inertia must be positive definite",
    ),
    (
        ("mass", "static_inertia"),
        [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        r"mass\.static_inertia must be positive definite",
    ),
    (
        ("mass", "static_inertia"),
        [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        r"mass\.static_inertia must be a symmetric",
    ),
    (
        ("mass", "movable", "inertia"),
        [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        r"mass\.movable\.inertia must be positive definite",
    ),
    (("mass", "movable", "x_nominal"), 0.2, r"mass\.movable\.x_nominal must be inside x_range"),
    (("mass", "movable", "x_range"), [0.1, -0.1], r"mass\.movable\.x_range must be an interval"),
    (("mass", "movable", "eccentric_radius"), -0.01, r"mass\.movable\.eccentric_radius must be non-negative"),
    (("mass", "movable", "roll_angle_range_deg"), [-200.0, 0.0], r"mass\.movable\.roll_angle_range"),
    (("mass", "ballast", "net_buoyancy_range"), [-20.0, 20.0], r"mass\.ballast\.net_buoyancy_range must be within"),
    (("mass", "ballast", "kind"), "piston", r"mass\.ballast\.kind must be 'pump' or 'bladder'"),
    (("mass", "static_cg"), [0.0, 0.0, math.inf], r"mass\.static_cg\[2\] must be a finite number"),
    (("hull", "skin_friction"), "rough", r"hull\.skin_friction must be one of"),
    (("hull", "crossflow_efficiency"), 1.5, r"hull\.crossflow_efficiency must be in \[0, 1\]"),
    (("water_density",), 0.0, r"water_density must be in \[900, 1100\]"),
    (("reference_speed",), -0.3, r"reference_speed must be in"),
    (("gravity",), 1.0, r"gravity must be in"),
    (("wing", "span"), math.nan, r"wing\.span must be positive"),
    # unknown keys
    (("wing", "spam"), 1.0, r"wing: unknown key\(s\) \['spam'\]"),
    (("mass", "movable", "colour"), "red", r"mass\.movable: unknown key\(s\) \['colour'\]"),
    (("wingspan",), 1.0, r"vehicle: unknown key\(s\) \['wingspan'\]"),
    (("wing", "sweep"), 0.1, r"wing: unknown key\(s\) \['sweep'\]"),  # angles only as *_deg
    # wrong types
    (("wing", "span"), "0.98", r"wing\.span must be a number, got '0\.98'"),
    (("wing", "span"), True, r"wing\.span must be a number, got True"),
    (("wing", "section"), 16, r"wing\.section must be a string"),
    (("mass", "static_cg"), [0.0, 0.0], r"mass\.static_cg must be a list of 3 numbers"),
    (("mass", "static_inertia"), [1.0, 2.0, 3.0], r"mass\.static_inertia must be a 3x3"),
    (("hull",), 3.0, r"hull must be a table"),
    (("mass", "movable"), [1.0], r"mass\.movable must be a table"),
    (("name",), 3, r"name must be a string"),
    (("sources",), {"wing.x": 1}, r"sources must be a table of strings"),
    # bad section names
    (("wing", "section"), "NACA2412", r"section must be a symmetric NACA 00xx section"),
    (("wing", "section"), "Eppler 387", r"section must be a NACA 4-digit name"),
    (("wing", "section"), "NACA0002", r"section thickness must be 4 % to 30 %"),
]


@pytest.mark.parametrize("path, value, pattern", _BAD, ids=[f"{'.'.join(map(str, p))}={v!r}"[:60] for p, v, _ in _BAD])
def test_validation_rejects_bad_input(presets, path, value, pattern):
    data = _set(vehicle_to_dict(presets["utp-tapered"]), path, value)
    with pytest.raises(VehicleValidationError, match=pattern):
        vehicle_from_dict(data)


def test_validation_error_is_a_value_error(presets):
    data = _set(vehicle_to_dict(presets["utp-tapered"]), ("hull", "length"), -1.0)
    with pytest.raises(ValueError):
        vehicle_from_dict(data)


_BAD_K = [
    ("K_L", 0.0, r"coefficients\.K_L must be positive"),
    ("K_D0", -1.0, r"coefficients\.K_D0 must be positive"),
    ("K_D0", 0.0, r"coefficients\.K_D0 must be positive"),
    ("K_q", 5.0, r"coefficients\.-K_q \(pitch damping\) must be non-negative"),
    ("K_M", math.inf, r"coefficients\.K_M must be a finite number"),
    ("added_mass", [[1.0] * 6] * 5, r"coefficients\.added_mass must be a 6x6"),
    (
        "added_mass",
        [[1.0 if i == j else (0.5 if (i, j) == (0, 1) else 0.0) for j in range(6)] for i in range(6)],
        r"coefficients\.added_mass must be symmetric",
    ),
    (
        "added_mass",
        [[-1.0 if i == j == 0 else (1.0 if i == j else 0.0) for j in range(6)] for i in range(6)],
        r"coefficients\.added_mass must be positive semi-definite",
    ),
    ("munk_in_coefficients", 1, r"coefficients\.munk_in_coefficients must be true or false"),
]


@pytest.mark.parametrize("key, value, pattern", _BAD_K, ids=[k for k, _, _ in _BAD_K])
def test_validation_rejects_bad_k_coefficients(presets, key, value, pattern):
    data = _set(vehicle_to_dict(presets["slocum-like"]), ("coefficients", key), value)
    with pytest.raises(VehicleValidationError, match=pattern):
        vehicle_from_dict(data)


@pytest.mark.parametrize(
    "path, pattern",
    [
        (("hull",), r"vehicle: missing required key\(s\) \['hull'\]"),
        (("name",), r"vehicle: missing required key\(s\) \['name'\]"),
        (("wing", "span"), r"wing: missing required key\(s\) \['span'\]"),
        (("mass", "movable", "x_range"), r"mass\.movable: missing required key\(s\) \['x_range'\]"),
        (("wing",), r"wing must be given when no \[coefficients\] table is"),
    ],
)
def test_validation_rejects_missing_keys(presets, path, pattern):
    with pytest.raises(VehicleValidationError, match=pattern):
        vehicle_from_dict(_delete(vehicle_to_dict(presets["utp-tapered"]), path))


def test_bad_section_error_names_the_surface(presets):
    data = _set(vehicle_to_dict(presets["utp-tapered"]), ("horizontal_tail", "section"), "NACA2412")
    with pytest.raises(VehicleValidationError, match=r"horizontal_tail\.section"):
        vehicle_from_dict(data)


def test_huge_integer_is_a_validation_error(presets):
    text = dumps_vehicle(presets["utp-tapered"]).replace("length = 1.04", "length = 1" + "0" * 400, 1)
    with pytest.raises(VehicleValidationError, match=r"hull\.length"):
        loads_vehicle(text)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("path", [("mass", "static_inertia"), ("mass", "movable", "inertia")])
def test_non_finite_inertia_is_a_validation_error(presets, path):
    bad = [[0.01, 0.0, 0.0], [0.0, math.inf, 0.0], [0.0, 0.0, 0.01]]
    data = _set(vehicle_to_dict(presets["utp-tapered"]), path, bad)
    with pytest.raises(VehicleValidationError, match=re.escape(".".join(path)) + r" must .*finite"):
        vehicle_from_dict(data)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_non_finite_added_mass_is_a_validation_error(presets):
    data = vehicle_to_dict(presets["slocum-like"])
    data = _set(data, ("coefficients", "added_mass", 2, 2), math.inf)
    with pytest.raises(VehicleValidationError, match=r"coefficients\.added_mass must .*finite"):
        vehicle_from_dict(data)


def test_section_thickness():
    assert section_thickness("NACA0016") == pytest.approx(0.16, rel=1e-15)
    assert section_thickness("naca 0012") == pytest.approx(0.12, rel=1e-15)
    assert section_thickness("NACA-0009") == pytest.approx(0.09, rel=1e-15)


# ----------------------------------------------------------------------------- parameter vector
def test_parameter_names_and_values_are_consistent(presets, preset_name):
    vehicle = presets[preset_name]
    names = parameter_names(vehicle)
    values = parameter_values(vehicle)
    assert len(names) == len(set(names)) == values.shape[0]
    assert values.dtype == float
    lookup = dict(zip(names, values, strict=True))
    assert lookup["mass.static_mass"] == vehicle.mass.static_mass
    assert lookup["hull.length"] == vehicle.hull.length
    assert lookup["mass.static_inertia[1][1]"] == vehicle.mass.static_inertia[1][1]
    assert lookup["mass.movable.roll_angle_range[1]"] == vehicle.mass.movable.roll_angle_range[1]
    assert "name" not in names and not any(n.startswith("sources") for n in names)
    if vehicle.wing is not None:
        assert lookup["wing.sweep"] == vehicle.wing.sweep  # radians inside
        assert lookup["wing.root_chord"] == vehicle.wing.root_chord


def test_with_parameters_identity(presets, preset_name):
    vehicle = presets[preset_name]
    assert with_parameters(vehicle, parameter_values(vehicle)) == vehicle


def test_with_changes_changes_only_the_named_parameter(presets):
    vehicle = presets["utp-tapered"]
    changed = with_changes(vehicle, **{"wing.root_chord": 0.1, "mass.static_cg[2]": 0.01})
    assert changed.wing.root_chord == 0.1
    assert changed.mass.static_cg == (0.0, 0.0, 0.01)
    names = parameter_names(vehicle)
    delta = parameter_values(changed) - parameter_values(vehicle)
    moved = {names[i] for i in np.flatnonzero(delta)}
    assert moved == {"wing.root_chord", "mass.static_cg[2]"}
    # the vector round trip: set the same values through with_parameters
    p = parameter_values(vehicle).copy()
    p[names.index("wing.root_chord")] = 0.1
    p[names.index("mass.static_cg[2]")] = 0.01
    assert with_parameters(vehicle, p) == changed
    assert changed.name == vehicle.name and changed.sources == vehicle.sources


def test_with_changes_validates(presets):
    vehicle = presets["utp-tapered"]
    with pytest.raises(VehicleValidationError, match=r"wing\.taper must be in \(0, 1\]"):
        with_changes(vehicle, **{"wing.taper": 1.5})
    with pytest.raises(VehicleValidationError, match=r"mass\.movable\.x_nominal must be inside"):
        with_changes(vehicle, **{"mass.movable.x_nominal": 0.3})
    with pytest.raises(VehicleValidationError, match=r"unknown parameter 'wing\.chord'"):
        with_changes(vehicle, **{"wing.chord": 0.1})


def test_with_parameters_rejects_wrong_length(presets):
    vehicle = presets["utp-tapered"]
    n = len(parameter_names(vehicle))
    with pytest.raises(VehicleValidationError, match=f"must have {n} entries, got {n - 1}"):
        with_parameters(vehicle, np.zeros(n - 1))


def test_model_parameters_match_vehicle(models, presets, preset_name):
    model, vehicle = models[preset_name], presets[preset_name]
    assert list(model.param_names) == parameter_names(vehicle)
    np.testing.assert_array_equal(model.p, parameter_values(vehicle))
    changed = with_changes(vehicle, **{"mass.static_mass": vehicle.mass.static_mass + 1.0})
    np.testing.assert_array_equal(model.parameters_of(changed), parameter_values(changed))


# ----------------------------------------------------------------------------- property-based
def _numeric_paths(data, prefix=()):
    """Paths to every numeric leaf of a TOML-shaped dict (table keys and list indices)."""
    if isinstance(data, dict):
        for key, value in data.items():
            if key != "sources":
                yield from _numeric_paths(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from _numeric_paths(value, prefix + (i,))
    elif isinstance(data, (int, float)) and not isinstance(data, bool):
        yield prefix


_PRESET_DICTS = {}


def _preset_dict(name):
    if name not in _PRESET_DICTS:
        _PRESET_DICTS[name] = vehicle_to_dict(load_vehicle(name))
    return _PRESET_DICTS[name]


_INVALID = st.sampled_from([-1.0, 0.0, -1e-3, math.nan, math.inf, -math.inf, 1e6, "0.1", True, [0.1], {}])


@st.composite
def _perturbed_vehicle_dict(draw, allow_invalid=True):
    """A preset dict with 1-3 numeric leaves perturbed: scaled, shifted or replaced by a bad value."""
    name = draw(st.sampled_from(PRESETS))
    data = copy.deepcopy(_preset_dict(name))
    paths = list(_numeric_paths(data))
    kinds = ["scale", "shift", "invalid"] if allow_invalid else ["scale", "shift"]
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(paths))
        node = data
        for key in path[:-1]:
            node = node[key]
        old = node[path[-1]]
        numeric = isinstance(old, (int, float)) and not isinstance(old, bool)
        kind = draw(st.sampled_from(kinds)) if numeric else "invalid"  # an earlier draw may have replaced it
        if kind == "scale":
            node[path[-1]] = old * draw(st.floats(0.5, 1.5))
        elif kind == "shift":
            node[path[-1]] = old + draw(st.floats(-0.05, 0.05))
        elif allow_invalid:
            node[path[-1]] = draw(_INVALID)
    return data


def _moderate_state(draw_floats):
    x = np.zeros(12)
    x[3] = draw_floats(-0.8, 0.8)  # phi
    x[4] = draw_floats(-0.8, 0.8)  # theta
    x[6] = draw_floats(0.1, 0.6)  # u
    x[7] = draw_floats(-0.05, 0.05)  # v
    x[8] = draw_floats(-0.08, 0.08)  # w
    x[9:12] = [draw_floats(-0.2, 0.2) for _ in range(3)]
    return x


@pytest.mark.slow  # 25 models built (about 12 s)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=_perturbed_vehicle_dict(), draw=st.data())
def test_random_vehicle_dicts_build_finite_models_or_raise_glider_errors(data, draw):
    try:
        vehicle = vehicle_from_dict(data)
    except GliderError as exc:
        event(f"rejected: {type(exc).__name__}")
        return  # any other exception type fails the test
    event("accepted")
    model = build_model(vehicle)

    def floats(lo, hi):
        return draw.draw(st.floats(lo, hi))

    x = _moderate_state(floats)
    u = model.input_vector()
    for name, (lo, hi) in model.input_limits().items():
        u[model.input_index(name)] = floats(lo, hi)
    xdot = model.xdot(x, u)
    assert np.all(np.isfinite(xdot)), (x, u, xdot)


@settings(max_examples=40, deadline=None)
@given(data=_perturbed_vehicle_dict(allow_invalid=False))
def test_random_valid_vehicles_round_trip_through_toml(data):
    try:
        vehicle = vehicle_from_dict(data)
    except GliderError:
        return
    back = loads_vehicle(dumps_vehicle(vehicle))
    assert back == vehicle
    np.testing.assert_array_equal(parameter_values(back), parameter_values(vehicle))


_POSITIVE_FIELDS = [
    (("hull", "length"), "hull.length"),
    (("hull", "diameter"), "hull.diameter"),
    (("wing", "span"), "wing.span"),
    (("wing", "root_chord"), "wing.root_chord"),
    (("horizontal_tail", "span"), "horizontal_tail.span"),
    (("vertical_tail", "span"), "vertical_tail.span"),
    (("mass", "static_mass"), "mass.static_mass"),
    (("mass", "movable", "mass"), "mass.movable.mass"),
    (("wing", "taper"), "wing.taper"),
    (("horizontal_tail", "taper"), "horizontal_tail.taper"),
]


@settings(max_examples=50, deadline=None)
@given(
    field=st.sampled_from(_POSITIVE_FIELDS),
    value=st.floats(max_value=0.0, allow_nan=False) | st.just(math.nan) | st.integers(-(10**6), 0),
)
def test_non_positive_sizes_and_masses_are_rejected_naming_the_field(field, value):
    path, name = field
    data = _set(_preset_dict("utp-tapered"), path, value)
    with pytest.raises(VehicleValidationError, match=re.escape(name)):
        vehicle_from_dict(data)


@settings(max_examples=30, deadline=None)
@given(x_nominal=st.floats(allow_nan=False, allow_infinity=False).filter(lambda v: not -0.05 <= v <= 0.05))
def test_movable_mass_outside_its_rail_is_rejected(x_nominal):
    data = _set(_preset_dict("utp-tapered"), ("mass", "movable", "x_range"), [-0.05, 0.05])
    data = _set(data, ("mass", "movable", "x_nominal"), x_nominal)
    with pytest.raises(VehicleValidationError, match=r"mass\.movable\.x_nominal must be inside x_range"):
        vehicle_from_dict(data)


def test_vehicle_warnings_flag_the_seed_mass_budget(presets):
    """physics.md §3: the 1.04 x 0.28 m spheroid displaces 43.76 kg of sea water, more than 40 kg."""
    from glider_casadi.vehicle_checks import vehicle_warnings

    warnings = vehicle_warnings(presets["utp-rectangular"])
    assert any("43.76 kg" in w and "40.00 kg" in w for w in warnings)
    assert vehicle_warnings(presets["slocum-like"]) == []  # envelope chosen to match its mass budget
    high_cg = dataclasses.replace(
        presets["slocum-like"], mass=dataclasses.replace(presets["slocum-like"].mass, static_cg=(0.0, 0.0, -0.05))
    )
    assert any("not below the CB" in w for w in vehicle_warnings(high_cg))


# ----------------------------------------------------------------------------- physical layout (fuzz classes)
_LAYOUT = [
    (("mass", "static_cg"), [10.0, 0.0, 0.0], r"mass\.static_cg must be inside the hull envelope"),
    (("mass", "ballast", "position"), [3.0, 0.0, 0.0], r"mass\.ballast\.position must be inside"),
    (("mass", "movable", "x_range"), [-0.08, 2.0], r"mass\.movable\.x_range \(max\) must be inside"),
    (("horizontal_tail", "x"), 2.0, r"horizontal_tail\.x, horizontal_tail\.z must be a root near"),
    (("wing", "root_chord"), 1e300, r"wing\.root_chord must be at most the hull length"),
    (("wing", "span"), 50.0, r"wing\.span must be at most 10 hull lengths"),
    (("mass", "static_mass"), 1e300, r"mass must be a mass budget the hull can carry"),
    (
        ("mass", "static_inertia"),
        [[1e3, 0.0, 0.0], [0.0, 1e3, 0.0], [0.0, 0.0, 1e3]],
        r"mass\.static_inertia must be at most m \(L\^2 \+ D\^2\)/4",
    ),
]


@pytest.mark.parametrize("path, value, pattern", _LAYOUT, ids=[".".join(map(str, p)) for p, _, _ in _LAYOUT])
def test_layout_a_naval_architect_would_refuse(presets, path, value, pattern):
    data = _set(vehicle_to_dict(presets["utp-tapered"]), path, value)
    with pytest.raises(VehicleValidationError, match=pattern):
        vehicle_from_dict(data)


def test_layout_checks_apply_to_parameter_vectors_too(model_of):
    model = model_of("utp-tapered")
    p = model.p.copy()
    p[model.param_index("mass.static_cg[0]")] = 10.0
    with pytest.raises(VehicleValidationError, match="inside the hull envelope"):
        model.vehicle_at(p)


def test_wing_and_coefficients_exclude_each_other(presets):
    data = vehicle_to_dict(presets["slocum-like"])
    data["wing"] = vehicle_to_dict(presets["utp-tapered"])["wing"]
    with pytest.raises(VehicleValidationError, match=r"\[coefficients\] and lifting surfaces exclude each other"):
        vehicle_from_dict(data)


def test_zero_added_mass_is_refused(presets):
    data = _set(vehicle_to_dict(presets["slocum-like"]), ("coefficients", "added_mass"), [[0.0] * 6] * 6)
    with pytest.raises(VehicleValidationError, match="positive translational added masses"):
        vehicle_from_dict(data)


def test_triangle_inequality_is_a_warning_unless_strict(presets, tmp_path):
    """Published data sets break the triangle inequality of principal moments: they load with a
    warning, and strict loading refuses them."""
    data = _set(
        vehicle_to_dict(presets["utp-tapered"]),
        ("mass", "movable", "inertia"),
        [[0.001, 0.0, 0.0], [0.0, 0.001, 0.0], [0.0, 0.0, 0.003]],
    )
    vehicle = vehicle_from_dict(data)
    assert any("triangle inequality" in w for w in vehicle_warnings(vehicle))
    path = save_vehicle(vehicle, tmp_path / "triangle.toml")
    assert load_vehicle(path).mass.movable.inertia[2][2] == 0.003
    with pytest.raises(VehicleValidationError, match="strict checks.*triangle inequality"):
        load_vehicle(path, strict=True)


def test_presets_pass_strict_checks_except_the_documented_displacement(presets):
    for name in presets:
        problems = vehicle_warnings(load_vehicle(name))
        assert all("hull envelope displaces" in w for w in problems), problems
