"""Seeded fuzz campaigns of the error contract: every call returns a verified result or raises a
GliderError with a message; JSON output is strict; the CLI prints one line and exits 2 on error.

The classes are those of the reliability campaign: mutated vehicle files, random trim requests,
controller weights, simulation inputs and command lines (threads: tests/test_threads.py).
"""

from __future__ import annotations

import copy
import io
import json
import math
import os
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import glider_casadi as gc
from glider_casadi.cli import main as cli_main
from glider_casadi.errors import GliderError, TrimInfeasibleError
from glider_casadi.io import dumps
from glider_casadi.vehicle_checks import vehicle_warnings
from glider_casadi.vehicles import vehicle_from_dict, vehicle_to_dict

FUZZ = settings(
    max_examples=400,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
ODD_NUMBERS = st.sampled_from([0.0, -1.0, 1e300, -1e300, 1e-300, math.nan, math.inf, -math.inf, 2.0, 0.5, 10.0])


def _leaves(data, prefix=()):
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from _leaves(value, prefix + (i,))
    elif isinstance(data, (int, float)) and not isinstance(data, bool):
        yield prefix, data


def _mutated(data, path, how, odd):
    out = copy.deepcopy(data)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = odd if how == "replace" else node[path[-1]] * odd
    return out


@pytest.fixture(scope="module")
def preset_dicts():
    return {name: vehicle_to_dict(gc.load_vehicle(name)) for name in gc.preset_names()}


@pytest.mark.slow  # a campaign of 400 examples
@FUZZ
@given(
    name=st.sampled_from(["slocum-like", "utp-tapered"]),
    index=st.integers(0, 10_000),
    how=st.sampled_from(["replace", "scale"]),
    odd=ODD_NUMBERS,
)
def test_mutated_vehicle_files_load_or_refuse_with_a_message(preset_dicts, name, index, how, odd):
    data = preset_dicts[name]
    leaves = list(_leaves(data))
    path, _ = leaves[index % len(leaves)]
    try:
        vehicle = vehicle_from_dict(_mutated(data, path, how, odd))
    except GliderError as exc:
        assert str(exc) and "nan" not in str(exc).split("got")[0].lower()
        return
    summary = vehicle_warnings(vehicle)
    json.loads(dumps({"warnings": summary, "vehicle": vehicle_to_dict(vehicle)}))  # strict JSON


@pytest.fixture(scope="module")
def slocum(models):
    return models["slocum-like"]


ANGLES = st.floats(-1.5, 1.5, allow_nan=False)
SPEEDS = st.floats(0.0, 2.0, allow_nan=False)
BUOYANCY = st.floats(-0.6, 0.6, allow_nan=False)


@pytest.mark.slow  # a campaign of 400 examples
@FUZZ
@given(
    kind=st.sampled_from(["glide", "spiral"]),
    gamma=st.none() | ANGLES,
    speed=st.none() | SPEEDS,
    pitch=st.none() | ANGLES,
    net_buoyancy=st.none() | BUOYANCY,
    movable=st.none() | st.floats(-0.2, 0.2),
    roll=st.none() | st.floats(-1.2, 1.2),
    radius=st.none() | st.floats(-10, 500),
)
def test_random_trim_requests_are_verified_or_refused(
    slocum, kind, gamma, speed, pitch, net_buoyancy, movable, roll, radius
):
    try:
        if kind == "glide":
            trim = gc.solve_steady_glide(
                slocum,
                flight_path_angle=gamma,
                speed=speed,
                pitch=pitch,
                net_buoyancy=net_buoyancy,
                movable_mass_x=movable,
            )
        else:
            trim = gc.solve_steady_spiral(
                slocum,
                flight_path_angle=gamma,
                speed=speed,
                net_buoyancy=net_buoyancy,
                movable_mass_x=movable,
                roll_mass_angle=roll,
                turn_radius=radius,
            )
    except GliderError as exc:
        assert str(exc)
        return
    assert trim.residual_norm <= gc.trim.RESIDUAL_TOL
    assert np.all(np.isfinite(trim.x)) and np.all(np.isfinite(trim.u))
    if gamma is not None:
        assert trim.flight_path_angle == pytest.approx(gamma, abs=1e-8)
    if speed is not None:
        assert trim.speed == pytest.approx(speed, rel=1e-8)
    lo, hi = slocum.input_bounds(trim.p)
    assert np.all(trim.u >= lo - 1e-9) and np.all(trim.u <= hi + 1e-9)
    json.loads(dumps(trim.to_json()))


@pytest.fixture(scope="module")
def glide_model(models):
    model = models["utp-rectangular"]
    trim = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    return model, gc.linearize(model, trim, "longitudinal", inputs=("elevator",))


@pytest.mark.slow  # a campaign of 400 examples
@FUZZ
@given(q=st.floats(-30, 30), r=st.floats(-40, 40), negative=st.booleans())
def test_controller_weights_give_verified_designs_or_errors(glide_model, q, r, negative):
    _, lin = glide_model
    weight_q = np.eye(4) * 10.0**q * (-1 if negative else 1)
    try:
        design = gc.design_lqr(lin, weight_q, np.eye(1) * 10.0**r)
    except GliderError as exc:
        assert str(exc)
        return
    assert np.max(design.closed_loop_eigenvalues.real) < 0 and design.riccati_residual <= 1e-8


@pytest.mark.slow  # a campaign of 400 examples
@FUZZ
@given(
    t_final=st.floats(-1, 1e6) | st.sampled_from([math.inf, math.nan]),
    dt=st.floats(-1, 50),
    scale=st.sampled_from([1.0, 1.5, math.nan]),
    length=st.sampled_from([0, -1]),
)
def test_simulation_inputs_give_results_or_errors(glide_model, t_final, dt, scale, length):
    model, lin = glide_model
    trim = lin.trim
    p = trim.p.copy()
    p[model.param_index("wing.root_chord")] *= scale
    p = p if length == 0 else p[:-1]
    try:
        run = gc.simulate(model, trim.x, t_final, u=trim.u, dt=dt, p=p, max_steps=2000)
    except GliderError as exc:
        assert str(exc)
        return
    assert run.t[-1] == pytest.approx(t_final) and np.all(np.isfinite(run.x))


CLI_FLAGS = st.lists(
    st.sampled_from(
        [
            ["--flight-path-angle", "-25"],
            ["--flight-path-angle", "3"],
            ["--speed", "0.3"],
            ["--speed", "-1"],
            ["--net-buoyancy", "0.1"],
            ["--net-buoyancy", "1e-12"],
            ["--net-buoyancy", "nan"],
            ["--movable-mass-x", "0.02"],
            ["--roll-mass-angle", "30"],
            ["--turn-radius", "40"],
            ["--pitch", "-20"],
            ["--bank-angle", "10"],
            ["--free", "net_buoyancy,elevator"],
            ["--R", "1e-30"],
            ["--Q", "bryson"],
        ]
    ),
    min_size=0,
    max_size=4,
)


@settings(max_examples=80, deadline=None, derandomize=True)
@given(
    command=st.sampled_from(["trim glide", "trim spiral", "lqr", "linearize"]),
    vehicle=st.sampled_from(["slocum-like", "utp-rectangular", "no-such"]),
    flags=CLI_FLAGS,
)
def test_cli_prints_strict_json_or_one_error_line(command, vehicle, flags):
    argv = command.split() + ["--vehicle", vehicle] + [f for pair in flags for f in pair] + ["--json"]
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = cli_main(argv)
        except SystemExit as exc:  # flags that do not exist for this command: refused by the parser
            code = exc.code
    if code == 0:
        json.loads(out.getvalue())
    else:
        assert code in (2, 3, 4)  # input error, infeasible, solver failure
        lines = [line for line in err.getvalue().splitlines() if line.strip() and "glider-casadi: warning:" not in line]
        assert len(lines) == 1 and lines[0].startswith("glider-casadi: error: "), err.getvalue()


@pytest.mark.slow  # three threads, 12 random mixes of trims
@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    requests=st.lists(
        st.tuples(st.sampled_from(["glide", "glide-ipopt", "spiral"]), st.floats(-0.8, -0.2), st.floats(0.15, 0.45)),
        min_size=4,
        max_size=10,
    )
)
def test_threads_sharing_a_model_keep_the_contract(models, requests):
    """Random mixes of trims (Newton and IPOPT paths) from three threads on one shared model:
    the same verified results or the same errors as serially, and no crash."""
    from concurrent.futures import ThreadPoolExecutor

    model = models["utp-tapered"]

    def run(item):
        kind, gamma, value = item
        try:
            if kind == "spiral":
                trim = gc.solve_steady_spiral(
                    model, net_buoyancy=value / 3, movable_mass_x=0.02, roll_mass_angle=-gamma / 2
                )
            else:
                free = ("net_buoyancy", "movable_mass_x", "elevator") if kind == "glide-ipopt" else None
                trim = gc.solve_steady_glide(model, flight_path_angle=gamma, speed=value, free=free)
        except GliderError as exc:
            return type(exc).__name__
        return tuple(np.round(trim.u, 9))

    serial = [run(item) for item in requests]
    with ThreadPoolExecutor(max_workers=3) as pool:
        assert list(pool.map(run, requests)) == serial


# ----------------------------------------------------------------------------- round trips
# Every request built from a verified trim's own targets must solve (issue 26, item 1): seeded
# sources (forward and inverse glides, forward spirals; dives and climbs, controls at their limits,
# both presets, p perturbed by up to 10 %), and from each the targets asked back in six forms.

ROUND_TRIP_PRESETS = ("slocum-like", "utp-tapered")
PERTURBED = ("mass.static_mass", "hull.length", "wing.span", "wing.root_chord", "mass.movable.mass", "wing.x")


def _round_trip_source(model, rng, kind, p):
    """A verified trim to ask back: a glide (inverse or forward) or a forward spiral."""
    lo, hi = model.input_bounds(p)
    names = model.input_names
    climb = rng.random() < 0.35
    sign = -1.0 if climb else 1.0
    held = {}
    if "elevator" in names and rng.random() < 0.4:
        k = names.index("elevator")
        held["elevator"] = rng.uniform(lo[k], hi[k]) * 0.5
    if kind == "glide" and rng.random() < 0.5:
        gamma = -sign * math.radians(rng.uniform(12, 60))
        return gc.solve_steady_glide(model, p=p, flight_path_angle=gamma, speed=rng.uniform(0.1, 0.6), **held)
    k_nb, k_mm = names.index("net_buoyancy"), names.index("movable_mass_x")
    controls = dict(held)
    controls["net_buoyancy"] = sign * rng.uniform(0.05, 1.0) * (hi[k_nb] if not climb else -lo[k_nb])
    controls["movable_mass_x"] = sign * rng.uniform(0.0, 1.0) * (hi[k_mm] if not climb else -lo[k_mm])
    if rng.random() < 0.15:  # the sliding mass at its stop
        controls["movable_mass_x"] = hi[k_mm] if not climb else lo[k_mm]
    if rng.random() < 0.1:  # both at a limit
        controls["movable_mass_x"] = float(rng.choice([lo[k_mm], hi[k_mm]]))
        controls["net_buoyancy"] = hi[k_nb] if not climb else lo[k_nb]
    if kind == "spiral":
        k = names.index("roll_mass_angle")
        controls["roll_mass_angle"] = float(rng.choice([-1, 1])) * rng.uniform(0.03, 1.0) * hi[k]
        return gc.solve_steady_spiral(model, p=p, **controls)
    return gc.solve_steady_glide(model, p=p, **controls)


def _round_trip_requests(trim):
    """(label, solver, request, targets to re-check) built from the trim's own targets."""
    c = trim.controls
    el = {"elevator": c["elevator"]} if "elevator" in c else {}
    gamma, speed, nb, mm = trim.flight_path_angle, trim.speed, c["net_buoyancy"], c["movable_mass_x"]
    if trim.kind == "glide":
        glide = gc.solve_steady_glide
        return [
            ("glide forward", glide, {"net_buoyancy": nb, "movable_mass_x": mm, **el}, {}),
            ("glide inverse", glide, {"flight_path_angle": gamma, "speed": speed, **el}, {}),
            ("glide pitch+ballast", glide, {"pitch": trim.theta, "net_buoyancy": nb, **el}, {"theta": trim.theta}),
            ("glide pitch+speed", glide, {"pitch": trim.theta, "speed": speed, **el}, {"theta": trim.theta}),
            ("glide speed+mass", glide, {"speed": speed, "movable_mass_x": mm, **el}, {"speed": speed}),
            ("glide angle+ballast", glide, {"flight_path_angle": gamma, "net_buoyancy": nb, **el}, {}),
            ("glide angle+mass", glide, {"flight_path_angle": gamma, "movable_mass_x": mm, **el}, {}),
        ]
    spiral, roll, d = gc.solve_steady_spiral, c["roll_mass_angle"], int(np.sign(trim.yaw_rate))
    radius = {"turn_radius": trim.turn_radius, "flight_path_angle": gamma, "direction": d}
    return [
        ("spiral forward", spiral, {"net_buoyancy": nb, "movable_mass_x": mm, "roll_mass_angle": roll, **el}, {}),
        ("spiral inverse radius", spiral, {**radius, "net_buoyancy": nb, **el}, {"turn_radius": trim.turn_radius}),
        (
            "spiral inverse rate",
            spiral,
            {"yaw_rate": trim.yaw_rate, "flight_path_angle": gamma, "net_buoyancy": nb, **el},
            {"yaw_rate": trim.yaw_rate},
        ),
        ("spiral inverse speed", spiral, {**radius, "speed": speed, **el}, {"speed": speed}),
        (
            "spiral angle+roll",
            spiral,
            {"flight_path_angle": gamma, "roll_mass_angle": roll, "movable_mass_x": mm, **el},
            {},
        ),
        (
            "spiral bank",
            spiral,
            {"bank_angle": trim.phi, "flight_path_angle": gamma, "net_buoyancy": nb, **el},
            {"phi": trim.phi},
        ),
    ]


def round_trip_campaign(models, n_sources: int, seed: int):
    """(requests asked, failures as (label, error, request)) of the round trips of n_sources
    seeded sources; a solved request must meet its targets and the limits."""
    rng = np.random.default_rng(seed)
    asked, failures = 0, []
    for i in range(n_sources):
        model = models[ROUND_TRIP_PRESETS[i % 2]]
        p = model.p.copy()
        if rng.random() < 0.5:
            names = [n for n in PERTURBED if n in model.param_names]
            for name in rng.choice(names, 2, replace=False):
                p[model.param_index(str(name))] *= rng.uniform(0.9, 1.1)
        try:
            source = _round_trip_source(model, rng, "glide" if rng.random() < 0.5 else "spiral", p)
        except GliderError:
            continue  # (random controls need not trim: only verified trims are asked back)
        for label, solve, request, targets in _round_trip_requests(source):
            asked += 1
            try:
                trim = solve(model, p=p, **request)
            except GliderError as exc:
                failures.append((label, f"{type(exc).__name__}: {exc}", request))
                continue
            assert trim.residual_norm <= gc.trim.RESIDUAL_TOL
            lo, hi = model.input_bounds(p)
            assert np.all(trim.u >= lo - 1e-9) and np.all(trim.u <= hi + 1e-9), label
            for key in ("flight_path_angle", "speed", "net_buoyancy", "movable_mass_x", "roll_mass_angle"):
                if key in request:
                    value = trim.control(key) if key in trim.controls else getattr(trim, key)
                    assert value == pytest.approx(request[key], rel=1e-7, abs=1e-9), (label, key)
            for key, value in targets.items():
                assert getattr(trim, key) == pytest.approx(value, rel=1e-7, abs=1e-9), (label, key)
    return asked, failures


def test_round_trips_of_verified_trims_solve(models):
    """A fast seeded subset (about 200 requests): before the fixes of issue 26, 8 of these 208
    were refused (inverse spirals about a 0.3 m/s glide, general spirals from a glide beyond the
    pitch rail, climbs started as dives, steep glides whose Newton fell to V = 0)."""
    asked, failures = round_trip_campaign(models, 36, seed=26)
    assert asked >= 180
    assert not failures, failures[:5]


@pytest.mark.slow  # about 1,140 requests, 5-15 s
def test_round_trip_campaign_of_a_thousand_requests(models):
    """The seeded campaign of at least 1,000 requests: every one solves (before the fixes of
    issue 26: 98 of 1,139 refused; a 2,877-request campaign of another seed still finds 1, a
    general spiral of roll angle, sliding mass and elevator past a fold, notes/reliab.md)."""
    asked, failures = round_trip_campaign(models, 200, seed=2)
    assert asked >= 1000
    assert not failures, failures[:5]


def test_envelope_speed_range_claims_only_trimmable_speeds(models):
    """speed_range at random angles (seeded) claims only speeds the solver trims, at their own
    Reynolds numbers: the lower end rises above 0 where slow flight cannot reach the angle
    (before: (0, v_max), and 6 of 189 such checks on this vehicle refused)."""
    model = models["utp-tapered"]
    env = gc.glide_envelope(model, n_alpha=10)
    rng = np.random.default_rng(5)
    raised = [i for i, v in enumerate(env.min_speed) if v > 0]
    assert raised  # the low-Reynolds-number limit is present on this vehicle
    for i in raised[:2]:
        with pytest.raises(TrimInfeasibleError):
            gc.solve_steady_glide(model, flight_path_angle=env.flight_path_angle[i], speed=0.98 * env.min_speed[i])
        gc.solve_steady_glide(model, flight_path_angle=env.flight_path_angle[i], speed=env.min_speed[i])
    checked = 0
    for _ in range(80):
        gamma = rng.uniform(env.flight_path_angle.min(), env.flight_path_angle.max())
        lo, hi = env.speed_range(gamma)
        if hi <= 0:
            continue
        for speed in (max(lo, 0.01), rng.uniform(max(lo, 0.01), hi)):  # the slowest claimed, and any
            gc.solve_steady_glide(model, flight_path_angle=gamma, speed=speed)
        checked += 1
    assert checked >= 25


# ----------------------------------------------------------------------------- hostile command lines
# Every command line, however hostile, ends with a result (exit 0) or one line on stderr and an
# exit code of 2 (usage), 3 (infeasible) or 4 (solver failure), never a traceback (issue 26, item
# 2; the codes as the docs helper assigns them, so the test holds before and after that change).

HOSTILE_NUMBERS = ["nan", "inf", "-inf", "1e308", "-1e308", "-1", "0", "abc", "", "1e-320", "0x10", "1,2"]


@pytest.fixture(scope="module")
def hostile_files(tmp_path_factory):
    """A small valid sweep file and hostile vehicle, mission and data files."""
    folder = tmp_path_factory.mktemp("hostile-cli")
    sweep_file = folder / "sweep.nc"
    code = cli_main(
        ["sweep", "--vehicle", "slocum-like", "--kind", "glide", "--grid", "speed=0.2:0.4:2", "--grid",
         "flight_path_angle=-25:-35:2", "--metrics", "alpha,net_buoyancy", "--out", str(sweep_file)]
    )  # fmt: skip
    assert code == 0
    text = (gc.vehicles.PRESET_DIR / "utp-tapered.toml").read_text()
    files = {
        "sweep": str(sweep_file),
        "nested": folder / "nested.toml",
        "naca-space": folder / "naca-space.toml",
        "latin1": folder / "latin1.toml",
        "mission-bad": folder / "mission-bad.toml",
        "mission-types": folder / "mission-types.toml",
        "data-bad": folder / "data.csv",
        "data-empty": folder / "empty.csv",
        "data-record": folder / "record.csv",
    }
    files["nested"].write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    files["naca-space"].write_text(text.replace('"NACA0016"', '"NACA 0016"'))
    files["latin1"].write_bytes(text.encode("utf-8") + "# caf\xe9\n".encode("latin-1"))
    files["mission-bad"].write_text("[[point\nflight_path_angle_deg = ")
    files["mission-types"].write_text('[[point]]\nflight_path_angle_deg = "steep"\nweight = [1, 2]\n')
    files["data-bad"].write_text("time_s,pressure_Pa\nx,y\n1,2\n")
    files["data-empty"].write_text("")
    rows = [f"{t:.0f},{0.01 * t:.2f},-25,-200,1025" for t in range(0, 400, 10)]  # a readable 40-sample dive
    header = "time_s,pressure_dbar,pitch_deg,buoyancy_drive_cc,density_kg_m3\n"
    files["data-record"].write_text(header + "\n".join(rows) + "\n")
    return {k: str(v) for k, v in files.items()}


def _hostile_command(draw, files, out_dir):
    vehicle = draw(
        st.sampled_from(
            [
                "slocum-like",
                "utp-tapered",
                "no-such",
                files["nested"],
                files["naca-space"],
                files["latin1"],
                files["sweep"],
                str(out_dir),
            ]
        )
    )
    number = draw(st.sampled_from(HOSTILE_NUMBERS + ["-25", "0.3", "0.1"]))
    out = draw(
        st.sampled_from(
            [
                str(out_dir / "o.nc"),
                str(out_dir / "o.png"),
                "/no/such/dir/o.nc",
                str(out_dir),
                str(out_dir / "caf\udce9.nc"),
                "",
                files["sweep"] + "/x.png",
            ]
        )
    )
    kind = draw(st.sampled_from(["trim", "sweep", "plot-sweep", "lqr", "optimize-wing", "show", "calibrate"]))
    if kind == "trim":
        return [
            "trim",
            draw(st.sampled_from(["glide", "spiral"])),
            "--vehicle",
            vehicle,
            draw(st.sampled_from(["--flight-path-angle", "--speed", "--net-buoyancy", "--turn-radius"])),
            number,
        ]
    if kind == "sweep":
        grid = draw(
            st.sampled_from(
                [
                    "speed=0.2:0.4:2",
                    "speed=0.2:0.4:1000000000",
                    "wing.taper=0.3:1:nan",
                    "nosuch=1:2:3",
                    "speed=",
                    "speed=0.2:0.4",
                    f"flight_path_angle={number}:-30:2",
                ]
            )
        )
        extra = draw(
            st.sampled_from(
                [
                    [],
                    ["--dask", "not a url"],
                    ["--workers", number],
                    ["--metrics", "lqr_gain[x"],
                    ["--metrics", "failure"],
                    ["--set", f"speed={number}"],
                    ["--resume"],
                ]
            )
        )
        return [
            "sweep",
            "--vehicle",
            vehicle,
            "--kind",
            "glide",
            "--grid",
            grid,
            "--set",
            "flight_path_angle=-25",
            "--out",
            out,
            *extra,
        ]
    if kind == "plot-sweep":
        source = draw(st.sampled_from([files["sweep"], files["nested"], "/no/such.nc", str(out_dir)]))
        extra = draw(
            st.sampled_from(
                [
                    [],
                    ["--y", "speed"],
                    ["--y", "nosuch"],
                    ["--at", f"speed={number}"],
                    ["--at", "nosuch=1"],
                    ["--at", "speed"],
                ]
            )
        )
        x = draw(st.sampled_from(["flight_path_angle", "speed", "nosuch", ""]))
        return [
            "plot-sweep",
            source,
            "--x",
            x,
            "--var",
            draw(st.sampled_from(["alpha", "nosuch"])),
            "--out",
            out,
            *extra,
        ]
    if kind == "lqr":
        return [
            "lqr",
            "--vehicle",
            vehicle,
            "--flight-path-angle",
            "-25",
            "--speed",
            "0.3",
            draw(st.sampled_from(["--Q", "--R"])),
            draw(st.sampled_from([number, "bryson", "1,2", "1e308,1,1,1"])),
        ]
    if kind == "optimize-wing":
        mission = draw(st.sampled_from([files["mission-bad"], files["mission-types"], files["nested"], "/no/such"]))
        return ["optimize-wing", "--vehicle", vehicle, "--mission", mission, "--design", f"wing.taper=0.3:{number}"]
    if kind == "show":
        return ["show", vehicle, "--json"]
    data = draw(
        st.sampled_from([files["data-bad"], files["data-empty"], files["nested"], "/no/such.csv", files["data-record"]])
    )
    extra = draw(
        st.sampled_from(
            [
                [],
                ["--format", draw(st.sampled_from(["netcdf", "seaglider", "og1", "slocum"]))],
                ["--fit", draw(st.sampled_from(["nosuch", "coefficients.C_D0,coefficients.C_D0", ",", number]))],
                ["--per", draw(st.sampled_from(["x", "=", "coefficients.C_D0=nosuch", "nosuch=dive"]))],
                ["--pressure-range", draw(st.sampled_from([number, f"{number},1", "5,1", "x,y", "1e308,inf"]))],
                ["--vehicle", vehicle],
            ]
        )
    )
    return ["calibrate-study", "--data", data, "--out", str(out_dir / "cal"), "--quick", *extra]


def _run_hostile_command(files, out_dir, draw):
    argv = _hostile_command(draw, files, out_dir)
    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    os.chdir(out_dir)  # (relative outputs land there)
    try:
        with redirect_stdout(out), redirect_stderr(err):
            try:
                code = cli_main(argv)
            except SystemExit as exc:  # argparse's own usage errors
                code = exc.code
    finally:
        os.chdir(here)
    text = err.getvalue()
    assert "Traceback" not in text, (argv, text)
    if code != 0:
        lines = [line for line in text.splitlines() if line.strip() and not line.startswith("usage:")]
        assert code in (2, 3, 4), (argv, code, text)
        assert len(lines) == 1, (argv, text)


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_hostile_command_lines_end_in_one_line_and_a_known_code(hostile_files, tmp_path_factory, data):
    """40 hostile command lines (before: a 1e9-point grid ran out of memory, '--dask "not a url"',
    an empty flight record and a figure format matplotlib lacks ended in internal errors)."""
    _run_hostile_command(hostile_files, tmp_path_factory.mktemp("out"), data.draw)


@pytest.mark.slow  # 200 hostile command lines (seeded by the test name: other examples than the 40)
@settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_hostile_command_line_campaign(hostile_files, tmp_path_factory, data):
    _run_hostile_command(hostile_files, tmp_path_factory.mktemp("out"), data.draw)
