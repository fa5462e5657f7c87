"""Sweeps at scale and the CLI's units (issue 23): degrees for every angle on the command line,
failures as codes plus a message table, failing points solved once, CF-1.10 files with
provenance, and replaced metrics reaching sweeps and the optimiser."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import uuid
from datetime import datetime
from pathlib import Path

import netCDF4
import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi import cli, cli_units, plotting
from glider_casadi.design import sweep_io
from glider_casadi.design.metrics import register_metric, registry_version, resolve_metrics
from glider_casadi.design.sweep import failure_mask, failure_messages
from glider_casadi.design.sweep_spec import make_spec
from glider_casadi.errors import ModelError, TrimFailedError, TrimInfeasibleError
from glider_casadi.io import git_commit, udunits, unit_quotient
from glider_casadi.trim import solve_steady_glide

GLIDE = {"kind": "glide", "speed": 0.3}
GAMMAS_DEG = (-35.0, -25.0, -15.0)
SOURCE = Path(gc.__file__).resolve().parents[1]  # the checkout the package is imported from (if one)
# UDUNITS-2 products of powers of base symbols, or "1"
UDUNITS = re.compile(r"^(1|[A-Za-z_]+(-?\d+)?( [A-Za-z_]+(-?\d+)?)*)$")


def _run(argv):
    try:
        return cli.main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.fixture(scope="module")
def angle_sweep_file(model_of, tmp_path_factory):
    """A written 3 x 2 sweep over the flight-path angle [rad] and the wing taper (taper 1.5: an
    invalid wing, so three points fail)."""
    path = tmp_path_factory.mktemp("scale") / "angles.nc"
    gc.sweep(
        model_of("utp-tapered"),
        {"flight_path_angle": np.radians(GAMMAS_DEG), "wing.taper": [0.5, 1.5]},
        operating_point=GLIDE,
        metrics=("net_buoyancy", "alpha"),
        progress=False,
        checkpoint=path,
    )
    return path


def _captured_figures(monkeypatch) -> list:
    """The figures plot_sweep draws, kept instead of written (their titles and lines are read)."""
    figures: list = []

    def keep(fig, path):
        figures.append(fig)
        return Path(path)

    monkeypatch.setattr(plotting, "save_figure", keep)
    return figures


# ----------------------------------------------------------------------------- A: degrees on the CLI
def test_at_in_degrees_selects_the_slice_the_python_api_selects_in_radians(angle_sweep_file, tmp_path, monkeypatch):
    figures = _captured_figures(monkeypatch)
    argv = [
        "plot-sweep",
        str(angle_sweep_file),
        "--x",
        "wing.taper",
        "--var",
        "alpha",
        "--out",
        str(tmp_path / "a.png"),
    ]
    assert _run([*argv, "--at", "flight_path_angle=-25"]) == 0
    ds = gc.open_sweep(angle_sweep_file)
    python = ds.sel(flight_path_angle=math.radians(-25), method="nearest")
    plotting.plot_sweep(tmp_path / "b.png", ds, "wing.taper", "alpha", at={"flight_path_angle": math.radians(-25)})
    plotting.plot_sweep(tmp_path / "c.png", python, "wing.taper", "alpha")  # sliced by the caller
    expected = np.degrees(python["alpha"].values)  # (plotted in degrees)
    assert float(python["flight_path_angle"]) == pytest.approx(math.radians(-25), rel=1e-12)
    for fig in figures:
        ax = fig.axes[0]
        np.testing.assert_allclose(ax.lines[0].get_ydata(), expected, rtol=1e-12, equal_nan=True)
        assert ax.get_title().endswith("at flight_path_angle = -25 deg")
    assert len(figures) == 3
    # the slice of a grid parameter in SI, and the nearest grid value named in the title
    assert _run([*argv[:3], "flight_path_angle", *argv[4:], "--at", "wing.taper=0.6"]) == 0
    assert figures[-1].axes[0].get_title().endswith("at wing.taper = 0.5")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--at", "flight_path_angle=steep"], "--at flight_path_angle must be a finite number [deg], got 'steep'"),
        (["--at", "flight_path_angle"], "--at takes NAME=VALUE"),
        (["--at", "flight_path_angle=nan"], "finite number [deg]"),
        (["--at", "speed=0.3"], "'speed' is not a dimension"),
        ([], "further dimensions ['flight_path_angle']: choose a slice with --at NAME=VALUE (SI; angles in deg)"),
    ],
)
def test_bad_plot_slices_exit_2_with_one_line(angle_sweep_file, tmp_path, capsys, argv, message):
    base = [
        "plot-sweep",
        str(angle_sweep_file),
        "--x",
        "wing.taper",
        "--var",
        "alpha",
        "--out",
        str(tmp_path / "x.png"),
    ]
    assert _run(base + argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("glider-casadi: error:") and message in lines[0]
    assert "Traceback" not in captured.err and not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["optimize-wing", "--flight-path-angle", "-25", "--net-buoyancy", "0.1", "--design", "wing.sweep=a:30"],
            "--design wing.sweep bound must be a finite number [deg], got 'a'",
        ),
        (
            ["optimize-wing", "--flight-path-angle", "-25", "--net-buoyancy", "0.1", "--design", "wing.sweep=30"],
            "--design takes NAME=LOWER:UPPER",
        ),
        (
            ["sweep", "--kind", "glide", "--grid", "flight_path_angle=-30:x:3", "--out", "{tmp}/s.nc"],
            "flight_path_angle must be a finite number [deg], got 'x'",
        ),
        (
            [
                "sweep",
                "--kind",
                "glide",
                "--grid",
                "wing.taper=0.5:1:3",
                "--set",
                "flight_path_angle=inf",
                "--out",
                "{tmp}/s.nc",
            ],
            "flight_path_angle must be a finite number [deg], got 'inf'",
        ),
    ],
)
def test_non_numeric_cli_values_exit_2_with_one_line(tmp_path, capsys, argv, message):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert _run([argv[0], "--vehicle", "utp-tapered", *argv[1:]]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]


def test_design_bounds_and_constraints_of_angles_read_degrees():
    assert cli_units.design_bounds(["wing.sweep=10:30", "wing.root_chord=0.06:0.2"]) == {
        "wing.sweep": (math.radians(10), math.radians(30)),
        "wing.root_chord": (0.06, 0.2),
    }
    assert cli_units.constraint_in_si(("alpha", None, 5.0)) == ("alpha", None, math.radians(5.0))
    assert cli_units.constraint_in_si(("theta", -20.0, None, 1)) == ("theta", math.radians(-20.0), None, 1)
    assert cli_units.constraint_in_si(("max_real_eigenvalue", None, -0.01)) == ("max_real_eigenvalue", None, -0.01)
    assert cli_units.constraint_in_si(("yaw_rate", 0.1, None)) == ("yaw_rate", 0.1, None)  # a rate: SI
    assert cli_units.shown_parameter("wing.sweep", math.radians(12.5)) == "12.5 deg"
    assert cli_units.shown_parameter("wing.root_chord", 0.12) == "0.12 m"
    assert cli_units.shown_parameter("wing.taper", 0.5) == "0.5"


def test_optimize_wing_takes_an_angle_design_in_degrees_and_prints_it_in_degrees(capsys):
    argv = ["optimize-wing", "--vehicle", "utp-tapered", "--flight-path-angle", "-25", "--net-buoyancy", "0.1"]
    argv += ["--design", "wing.sweep=10:30"]
    assert _run([*argv, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    sweep = data["parameters"]["wing.sweep"]  # JSON: SI, radians, inside the box given in degrees
    assert math.radians(10) - 1e-9 <= sweep <= math.radians(30) + 1e-9
    assert _run(argv) == 0
    table = capsys.readouterr().out
    shown = re.search(r"^  wing\.sweep: (\S+) deg$", table, re.M)
    assert shown is not None and float(shown.group(1)) == pytest.approx(math.degrees(sweep), rel=1e-5, abs=1e-6)


# ----------------------------------------------------------------------------- B: failure codes
def test_failures_of_a_million_points_take_codes_and_a_table_in_memory_and_on_disk(model_of, tmp_path):
    """10^6 synthetic points, 17 % failing with distinct 270-character reasons: the codes (4 MB)
    and the message table stay far below the fixed-width strings (1.1 GB), in memory and on disk."""
    model = model_of("utp-tapered")
    n = 1000
    grid = {"wing.taper": np.linspace(0.3, 1.0, n), "flight_path_angle": np.radians(np.linspace(-60, -2, n))}
    spec = make_spec(model, grid, GLIDE, ["net_buoyancy"], None, None, 64)
    failing = np.flatnonzero(np.random.default_rng(23).random(spec.n_points) < 0.17)
    failures = np.full(spec.n_points, "", dtype=object)
    failures[failing] = [f"TrimInfeasibleError: point {i} " + "x" * 250 for i in failing.tolist()]
    width = max(len(f) for f in failures[failing])
    ds = sweep_io.sweep_dataset(
        model, spec, resolve_metrics(model, "glide", spec.metrics), np.zeros((spec.n_points, 1)), failures
    )
    table = ds["failure_message"].values
    in_memory = ds["failure"].nbytes + table.nbytes + sum(len(m.encode()) for m in table)
    assert ds["failure"].dtype == np.int32 and ds["failure"].nbytes == 4 * 10**6
    assert len(table) == failing.size + 1 and in_memory <= 150e6
    assert spec.n_points * width * 4 > 1e9  # what np.array(failures, dtype=str) took
    assert int(ds.attrs["n_failed"]) == failing.size
    path = tmp_path / "million.nc"
    sweep_io.write_sweep(path, ds, "2026-01-01T00:00:00Z", "test")
    assert path.stat().st_size <= 150e6
    with netCDF4.Dataset(path) as nc:
        codes = nc["failure"][:].reshape(-1)
        assert nc["failure"].dtype == np.int32 and nc["failure_message"].dtype is str
        sample = failing[:: failing.size // 50]
        assert [nc["failure_message"][int(codes[i])] for i in sample] == failures[sample].tolist()
        assert (codes[failures == ""] == 0).all()


def test_codes_follow_the_grid_order_and_read_back_as_messages():
    messages = ["", "b", "a", "", "b", "c"]
    codes, table = sweep_io.encode_failures(messages)
    assert codes.tolist() == [0, 1, 2, 0, 1, 3] and table == ["", "b", "a", "c"]
    import xarray as xr

    ds = xr.Dataset({"failure": (("x",), codes), "failure_message": (("failure_kind",), np.array(table, object))})
    assert failure_messages(ds).tolist() == messages
    assert failure_mask(ds).values.tolist() == [m != "" for m in messages]
    assert sweep_io.failure_counts(xr.Dataset({"failure": (("x",), np.array(["", "E: a", "E: b", "F: c"]))})) == {
        "E": 2,
        "F": 1,
    }
    old = xr.Dataset({"failure": (("x",), np.array(messages, dtype=str))})  # a file from before the codes
    assert failure_messages(old).tolist() == messages and failure_mask(old).values.tolist()[1]
    with pytest.raises(ModelError, match="message table has 4 entries"):
        failure_messages(ds.assign(failure=("x", codes + 1)))


def test_resumed_sweep_with_failures_equals_the_clean_run(model_of, tmp_path):
    model = model_of("utp-tapered")
    grid = {"flight_path_angle": np.radians([-60.0, -50.0, -40.0, -30.0, -20.0, -5.0, -3.0])}
    calls = {"n": 0}

    def interrupting(model, **kwargs):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return solve_steady_glide(model, **kwargs)

    kwargs = {"operating_point": GLIDE, "metrics": ("net_buoyancy",), "progress": False, "chunk_size": 3}
    path = tmp_path / "resume.nc"
    with pytest.raises(KeyboardInterrupt):
        gc.sweep(model, grid, checkpoint=path, solve=interrupting, **kwargs)
    resumed = gc.sweep(model, grid, checkpoint=path, resume=True, solve=interrupting, **kwargs)
    clean = gc.sweep(model, grid, solve=interrupting, **kwargs)
    assert resumed.identical(clean)
    assert int(resumed.attrs["n_failed"]) >= 3 and resumed["failure_message"].size >= 4
    assert gc.open_sweep(path).drop_attrs().identical(clean.drop_attrs())


# ----------------------------------------------------------------------------- C: a failing point solved once
def test_an_infeasible_point_is_not_solved_again_cold_but_a_failed_solve_is(model_of):
    model = model_of("slocum-like")
    calls: list = []

    def solver(model, warm_start=None, **kwargs):
        calls.append((kwargs["flight_path_angle"], warm_start is not None))
        if kwargs["flight_path_angle"] < math.radians(-50):
            raise TrimInfeasibleError("too steep (test)")
        if kwargs["flight_path_angle"] < math.radians(-40):
            raise TrimFailedError("did not converge from " + ("the warm start" if warm_start else "cold"))
        return solve_steady_glide(model, warm_start=warm_start, **kwargs)

    grid = {"flight_path_angle": np.radians([-30.0, -45.0, -55.0])}
    ds = gc.sweep(model, grid, operating_point=GLIDE, metrics=("speed",), solve=solver, progress=False)
    assert calls == [(grid["flight_path_angle"][0], False)] + [(g, True) for g in grid["flight_path_angle"][1:2]] + [
        (grid["flight_path_angle"][1], False),  # a solver failure from the warm start: retried cold
        (grid["flight_path_angle"][2], True),  # a verdict on the request: not solved again
    ]
    assert failure_messages(ds).tolist() == [
        "",
        "TrimFailedError: did not converge from cold",
        "TrimInfeasibleError: too steep (test)",
    ]


# ----------------------------------------------------------------------------- D: CF-1.10 files
def test_written_sweep_file_carries_cf_attributes_and_provenance(angle_sweep_file):
    with netCDF4.Dataset(angle_sweep_file) as nc:
        attrs = {k: nc.getncattr(k) for k in nc.ncattrs()}
        assert attrs["Conventions"] == "CF-1.10" and attrs["title"] == "glider_casadi glide sweep of utp-tapered"
        datetime.strptime(attrs["date_created"], "%Y-%m-%dT%H:%M:%SZ")  # ISO 8601, UTC
        commit = _checkout_commit()
        assert attrs["glider_casadi_version"] == gc.__version__ and attrs["git_commit"] == (commit or "unknown")
        assert re.fullmatch(
            r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ glider_casadi\.design\.sweep\.sweep \(Python\) "
            rf"\[glider_casadi {re.escape(gc.__version__)}, git {commit or 'unknown'}\]",
            attrs["history"],
        )
        assert attrs["source"] == f"glider_casadi {gc.__version__} (git commit {commit or 'unknown'})"
        assert set(nc.variables) == {
            "flight_path_angle",
            "wing_taper",  # (CF names: wing.taper is stored as wing_taper, see sweep_io.cf_named)
            "net_buoyancy",
            "alpha",
            "failure",
            "failure_message",
        }
        units = {}
        for name, var in nc.variables.items():
            assert var.getncattr("long_name"), name
            if var.dtype is not str:
                units[name] = var.getncattr("units")
                assert UDUNITS.match(units[name]), (name, units[name])
        assert units == {
            "flight_path_angle": "rad",
            "wing_taper": "1",
            "net_buoyancy": "kg",
            "alpha": "rad",
            "failure": "1",
        }
        for name in ("flight_path_angle", "wing_taper"):
            assert "_FillValue" not in nc[name].ncattrs()
    ds = gc.open_sweep(angle_sweep_file)
    assert plotting._axis(ds, "flight_path_angle")[1] == "flight path angle [deg]"  # readers keep 'rad'
    assert "failure" in ds and int(ds.attrs["n_failed"]) == 3


def _checkout_commit() -> str | None:
    git = shutil.which("git")
    if git is None or not (SOURCE / ".git").exists():
        return None
    done = subprocess.run([git, "-C", str(SOURCE), "rev-parse", "HEAD"], capture_output=True, text=True, check=False)
    return done.stdout.strip() if done.returncode == 0 else None


def test_cli_sweep_file_records_its_command_line(tmp_path, capsys):
    out = tmp_path / "cli.nc"
    argv = ["sweep", "--vehicle", "utp-tapered", "--kind", "glide", "--grid", "flight_path_angle=-60:-20:3"]
    argv += ["--set", "speed=0.3", "--metrics", "net_buoyancy", "--out", str(out), "--json"]
    assert _run(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["failures_by_error"] == {"TrimInfeasibleError": 1} and summary["n_failed"] == 1
    ds = gc.open_sweep(out)
    assert ds.attrs["command"].startswith("glider-casadi sweep --vehicle utp-tapered --kind glide")
    assert ds.attrs["command"] in ds.attrs["history"] and "chunk_done" not in ds
    np.testing.assert_allclose(ds["flight_path_angle"].values, np.radians([-60, -40, -20]), rtol=1e-12)


def test_git_commit_reads_checkouts_without_git_and_none_outside_one(tmp_path):
    assert git_commit(tmp_path) is None
    commit = "0123456789abcdef0123456789abcdef01234567"
    repo = tmp_path / "repo"
    (repo / ".git" / "refs" / "heads").mkdir(parents=True)
    (repo / ".git" / "HEAD").write_text("ref: refs/heads/main\n")
    (repo / ".git" / "packed-refs").write_text(f"# pack-refs with: peeled\n{commit} refs/heads/main\n")
    assert git_commit(repo) == commit  # a packed ref
    (repo / ".git" / "refs" / "heads" / "main").write_text(commit[::-1] + "\n")
    assert git_commit(repo) == commit[::-1]  # a loose ref
    worktree = tmp_path / "worktree"
    (repo / ".git" / "worktrees" / "wt").mkdir(parents=True)
    (repo / ".git" / "worktrees" / "wt" / "HEAD").write_text(commit + "\n")  # detached
    worktree.mkdir()
    (worktree / ".git").write_text(f"gitdir: {repo / '.git' / 'worktrees' / 'wt'}\n")
    assert git_commit(worktree) == commit
    (repo / ".git" / "HEAD").write_text("garbage")
    assert git_commit(repo) is None


def test_units_are_written_in_udunits_spelling():
    assert [udunits(u) for u in ("-", "m/s", "1/s", "m^2", "kg m^2", "kg/m^3", "1/rad^2", "rad", "deg C")] == [
        "1",
        "m s-1",
        "s-1",
        "m2",
        "kg m2",
        "kg m-3",
        "rad-2",
        "rad",
        "degree_Celsius",
    ]
    assert unit_quotient("kg", "m/s") == "kg s m-1" and unit_quotient("rad", "rad") == "1"
    assert gc.design.get_metric("lqr_gain[movable_mass_x,theta]").unit == "m rad-1"
    assert sweep_io.coordinate_unit("coefficients.added_mass[4][1]", "glide") == "kg m"
    with pytest.raises(ModelError, match="unit must be SI products"):
        register_metric("test_bad_unit", "kg per (m/s)", "bad", evaluate=lambda model, trim: 1.0)


# ----------------------------------------------------------------------------- E: replaced metrics
def test_a_replaced_metric_reaches_sweeps(model_of):
    model = model_of("utp-tapered")
    grid = {"flight_path_angle": np.radians([-30.0, -20.0])}
    values = []
    register_metric("test_scaled_speed", "m/s", "test", expression=lambda s: s.speed, replace=True)
    for factor in (1.0, 2.0):
        version = registry_version()
        register_metric("test_scaled_speed", "m/s", "test", expression=lambda s, f=factor: f * s.speed, replace=True)
        assert registry_version() == version + 1
        ds = gc.sweep(model, grid, operating_point=GLIDE, metrics=("test_scaled_speed",), progress=False)
        values.append(ds["test_scaled_speed"].values)
    np.testing.assert_allclose(values, [[0.3, 0.3], [0.6, 0.6]], rtol=1e-12)
    version = registry_version()
    register_metric(f"test_new_{uuid.uuid4().hex}", "m/s", "test", expression=lambda s: s.speed)
    assert registry_version() == version  # a new name leaves the cached functions valid


def test_a_replaced_metric_reaches_the_optimiser(presets):
    model = gc.build_model(presets["utp-rectangular"])
    mission = [{"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1}]
    results = []
    for factor in (1.0, 2.0):
        register_metric(
            "test_scaled_range", "m/s", "test", expression=lambda s, f=factor: f * s.horizontal_speed, replace=True
        )
        results.append(
            gc.optimize_design(
                model, design={"wing.root_chord": (0.06, 0.2)}, mission=mission, objective=("max", "test_scaled_range")
            )
        )
    assert results[1].objective_value == pytest.approx(2 * results[0].objective_value, rel=1e-9)
