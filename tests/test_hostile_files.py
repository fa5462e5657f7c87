"""Hostile vehicle files and names: what is written is escaped, what cannot be written safely is
refused, and parsing has size and nesting limits (a clear VehicleValidationError, never a
RecursionError or a different vehicle on reload)."""

from __future__ import annotations

import dataclasses

import pytest

import glider_casadi as gc
from glider_casadi.errors import VehicleValidationError
from glider_casadi.vehicles import MAX_FILE_CHARS, MAX_NESTING, dumps_vehicle, loads_vehicle

# names a user (or an attacker) might give; each either round-trips exactly or is refused
ODD_NAMES = [
    "glider'; water_density = 900 #",
    'x" = 1\n[hull]\nlength = 9',
    "Ünïcødé glider – ⌀ 0.2 m",
    "quotes ' and \" and \\ backslash",
    "tab\tinside",
]
BAD_NAMES = ["line\nbreak", "nul\x00", "bell\x07", "", "x" * 201, "rtl\u202eoverride", "para\u2029sep"]


@pytest.mark.parametrize("name", ODD_NAMES)
def test_odd_names_round_trip_exactly_and_cannot_inject(presets, tmp_path, name):
    try:
        vehicle = dataclasses.replace(presets["utp-tapered"], name=name)
    except VehicleValidationError as exc:
        assert "control characters" in str(exc)  # (the tab)
        return
    path = gc.save_vehicle(vehicle, tmp_path / "v.toml")
    text = path.read_text()
    assert text.count("\n[hull]\n") == 1 and "water_density = 900" not in text.replace(repr(name), "")
    again = gc.load_vehicle(path)
    assert again == vehicle and again.name == name


@pytest.mark.parametrize("name", BAD_NAMES, ids=range(len(BAD_NAMES)))
def test_names_with_control_characters_are_refused(presets, name):
    with pytest.raises(VehicleValidationError, match="name must be a string of 1 to 200 printable"):
        dataclasses.replace(presets["slocum-like"], name=name)


def test_a_crafted_name_in_a_file_is_refused(presets):
    text = dumps_vehicle(presets["slocum-like"]).replace('name = "slocum-like"', 'name = "a\\u0000b"')
    with pytest.raises(VehicleValidationError, match="name must be"):
        loads_vehicle(text)


@pytest.mark.parametrize("depth", [MAX_NESTING + 1, 100_000])
def test_deep_nesting_is_refused_before_parsing(depth):
    with pytest.raises(VehicleValidationError, match=f"at most {MAX_NESTING} deep"):
        loads_vehicle("a = " + "[" * depth + "]" * depth)


def test_brackets_inside_strings_and_comments_do_not_count(presets):
    text = dumps_vehicle(dataclasses.replace(presets["slocum-like"], description="[" * 100))
    text += "# " + "{" * 100 + "\n"
    assert loads_vehicle(text).description == "[" * 100


def test_oversized_files_are_refused():
    with pytest.raises(VehicleValidationError, match=f"at most {MAX_FILE_CHARS} characters"):
        loads_vehicle("# " + "x" * MAX_FILE_CHARS)


def test_section_names_with_spaces_or_dashes_are_accepted_as_the_same_section(presets):
    for spelling in ("NACA 0016", "naca-0016", " NACA0016 "):
        wing = dataclasses.replace(presets["utp-tapered"].wing, section=spelling)
        assert gc.vehicle.section_thickness(wing.section) == 0.16


def test_a_polar_section_spelt_with_a_space_is_the_same_polar():
    from glider_casadi.sections import load_table, section_polar

    assert load_table("naca 0016") == load_table("NACA0016")
    for spelling in ("NACA 0016", "naca-0016"):
        for alpha, reynolds in ((0.05, 1e5), (-0.2, 3e4)):
            expected = float(section_polar("NACA0016").cl(alpha, reynolds))
            assert float(section_polar(spelling).cl(alpha, reynolds)) == expected
