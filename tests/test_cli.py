"""Smoke tests of the ``glider-casadi`` command line (in process, and the installed script)."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest
from conftest import PRESETS, STEADY_PRESETS  # noqa: E402

from glider_casadi import cli


def _run(argv):
    """Exit status of ``cli.main(argv)``, whether it returns it or raises SystemExit."""
    try:
        return cli.main(argv)
    except SystemExit as exc:
        return exc.code


def test_vehicles_lists_every_preset(capsys):
    assert _run(["vehicles"]) == 0
    out = capsys.readouterr().out
    lines = [line.split()[0] for line in out.splitlines() if line.strip()]
    assert sorted(lines) == sorted(PRESETS + STEADY_PRESETS)
    assert "k-coefficients" in out and "geometry" in out


def test_show_json(capsys):
    assert _run(["show", "utp-tapered", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"mass_budget", "coefficients"} <= set(data)
    assert data["name"] == "utp-tapered"
    assert data["coefficients"]["surfaces"]["wing"]["lift_slope_per_rad"] > 0
    assert data["mass_budget"]["total_mass_kg"] == pytest.approx(40.0, rel=1e-12)
    # the displaced volume follows the mass budget, 40 kg / 1025 kg/m^3 (physics.md §3)
    assert data["mass_budget"]["displaced_volume_m3"] == pytest.approx(40.0 / 1025.0, rel=1e-12)


def test_show_json_of_k_coefficient_vehicle(capsys):
    assert _run(["show", "slocum-like", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["coefficients"]["hydrodynamic_model"] == "k-coefficients"
    assert data["coefficients"]["k_coefficients"]["K_L"] == pytest.approx(132.5, rel=1e-15)


def test_show_text(capsys):
    assert _run(["show", "utp-rectangular"]) == 0
    out = capsys.readouterr().out
    assert "mass_budget:" in out and "lift_slope_per_rad" in out


def test_show_accepts_a_toml_path(tmp_path, presets, capsys):
    from glider_casadi.vehicles import save_vehicle

    path = save_vehicle(presets["utp-rectangular"], tmp_path / "mine.toml")
    assert _run(["show", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["name"] == "utp-rectangular"


def test_unknown_vehicle_exits_2_with_one_line_error(capsys):
    assert _run(["show", "no-such-glider"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("glider-casadi: error:")
    assert "no-such-glider" in lines[0]


def test_invalid_vehicle_file_exits_2(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\n[hull]\nlength = -1.0\ndiameter = 0.2\n')
    assert _run(["show", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "hull.length must be positive" in err[0]


def test_console_script_runs():
    exe = shutil.which("glider-casadi")
    assert exe is not None, "the glider-casadi console script is not installed (pip install -e .)"
    done = subprocess.run([exe, "vehicles"], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    for name in PRESETS:
        assert name in done.stdout


def test_help_states_the_degree_rule_once_and_the_options_name_it():
    parser = cli.build_parser()
    top = " ".join(parser.format_help().split())
    assert top.count("every angle given on the command line is in degrees") == 1
    subparsers = next(a for a in parser._actions if a.choices and "sweep" in a.choices).choices
    for command, option in (
        ("plot-sweep", "--at"),
        ("sweep", "--grid"),
        ("sweep", "--set"),
        ("optimize-wing", "--design"),
    ):
        action = next(a for a in subparsers[command]._actions if option in a.option_strings)
        assert "in deg" in action.help, (command, option)


def test_ctrl_c_ends_with_one_line_and_status_130(monkeypatch, capsys):
    """Ctrl-C (KeyboardInterrupt) in the middle of a command: exit 130 and one stderr line, never a
    traceback. (In-process: a SIGINT sent to a child process under pytest-xdist was not delivered
    reliably, see the session note.)"""
    from glider_casadi import cli

    def interrupted(args):
        print("working", file=__import__("sys").stderr)
        raise KeyboardInterrupt

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    for action in parser._subparsers._group_actions[0].choices.values():
        action.set_defaults(func=interrupted)
    assert cli.main(["vehicles"]) == 130
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[-1] == "glider-casadi: interrupted" and not any("Traceback" in line for line in lines)


def test_an_internal_error_is_one_line_with_status_1(monkeypatch, capsys):
    from glider_casadi import cli

    def broken(args):
        raise ValueError("a bug\nover two lines")

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    for action in parser._subparsers._group_actions[0].choices.values():  # every command is broken
        action.set_defaults(func=broken)
    assert cli.main(["vehicles"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "internal error" in err and "ValueError: a bug over two lines" in err


def test_python_dash_m_is_the_command_line_and_the_version_is_the_distributions():
    import subprocess
    import sys
    from importlib import metadata

    import glider_casadi as gc

    assert gc.__version__ == metadata.version("glider_casadi")
    out = subprocess.run(
        [sys.executable, "-m", "glider_casadi", "vehicles"], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0 and "utp-tapered" in out.stdout


def test_version_metrics_and_subcommand_descriptions(capsys):
    import glider_casadi as gc
    from glider_casadi import cli
    from glider_casadi.design.metrics import metric_names

    with pytest.raises(SystemExit) as exit_info:
        cli.main(["--version"])
    assert exit_info.value.code == 0 and capsys.readouterr().out.strip() == f"glider-casadi {gc.__version__}"
    assert cli.main(["metrics", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["metrics"]
    assert [m["name"] for m in listed] == metric_names()
    assert {m["name"]: m["unit"] for m in listed}["speed"] == "m/s"
    assert cli.main(["metrics"]) == 0 and "[m/s]" in capsys.readouterr().out
    parser = cli.build_parser()
    subparsers = next(a for a in parser._actions if a.dest == "command").choices
    for name, sub in subparsers.items():
        assert sub.description, name


def test_exit_codes_tell_infeasible_from_usage_and_solver_failure(monkeypatch, capsys):
    from glider_casadi import cli
    from glider_casadi.errors import TrimFailedError

    # -3 deg is shallower than the minimum glide angle of the preset: infeasible, status 3
    assert cli.main(["trim", "glide", "--vehicle", "utp-tapered", "--flight-path-angle", "-3", "--speed", "0.3"]) == 3
    assert "shallower than the minimum glide angle" in capsys.readouterr().err
    assert cli.main(["show", "no-such-glider"]) == 2
    capsys.readouterr()

    def fails(args):
        raise TrimFailedError("Newton did not converge (status: Maximum_Iterations_Exceeded)")

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    for action in parser._subparsers._group_actions[0].choices.values():
        action.set_defaults(func=fails)
    assert cli.main(["vehicles"]) == 4
    assert capsys.readouterr().err.strip().splitlines() == [
        "glider-casadi: error: Newton did not converge (status: Maximum_Iterations_Exceeded)"
    ]


def test_warnings_are_shown_once_on_one_line(monkeypatch, capsys):
    import warnings

    from glider_casadi import cli

    def warns(args):
        for _ in range(3):
            warnings.warn("the envelope displaces more\\nthan the mass budget", UserWarning, stacklevel=1)
        return 0

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    for action in parser._subparsers._group_actions[0].choices.values():
        action.set_defaults(func=warns)
    assert cli.main(["vehicles"]) == 0
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == ["glider-casadi: warning: the envelope displaces more\\nthan the mass budget (UserWarning)"]


def test_studies_are_not_installed_but_the_cli_finds_them():
    """No top-level ``studies`` package goes into site-packages; the CLI imports the checkout's."""
    import tomllib
    from pathlib import Path

    from glider_casadi.cli_run import study

    root = Path(__file__).resolve().parents[1]
    config = tomllib.loads((root / "pyproject.toml").read_text())
    packages = config["tool"]["setuptools"]["packages"]
    assert all(name == "glider_casadi" or name.startswith("glider_casadi.") for name in packages)
    assert Path(study("reproduce_paper").__file__).resolve().parent.parent == root or "studies" in packages
    assert callable(study("wing_design").main)
