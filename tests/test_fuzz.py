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
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import glider_casadi as gc
from glider_casadi.cli import main as cli_main
from glider_casadi.errors import GliderError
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
