"""Tests of the ``trim``, ``linearize`` and ``lqr`` commands of ``glider-casadi`` (in process).

Outputs are parsed as JSON and checked against the Leonard-Graver closed form (physics.md §6),
kinematic identities, the Riccati equation, and eigenvalues recomputed from the printed A, B, K.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from glider_casadi import cli
from glider_casadi.trim import RESIDUAL_TOL
from glider_casadi.vehicles import load_vehicle, save_vehicle

SUCCESS_STATUSES = {"Solve_Succeeded", "Solved_To_Acceptable_Level", "Newton_Converged"}
TRIM_KEYS = {
    "status",
    "speed_m_s",
    "alpha_deg",
    "beta_deg",
    "phi_deg",
    "theta_deg",
    "flight_path_angle_deg",
    "yaw_rate_rad_s",
    "turn_radius_m",
    "horizontal_speed_m_s",
    "sink_rate_m_s",
    "net_buoyancy_kg",
    "movable_mass_x_m",
    "roll_mass_angle_deg",
    "elevator_deg",
    "rudder_deg",
    "residual_norm",
    "iterations",
    "solve_time_s",
}


def run(argv, capsys):
    """(exit status, stdout, stderr) of ``cli.main(argv)``."""
    status = cli.main(argv)
    out = capsys.readouterr()
    return status, out.out, out.err


def run_json(argv, capsys):
    status, out, err = run(argv + ["--json"], capsys)
    assert status == 0, err
    return json.loads(out)


def lg01(xi_deg, speed=0.3):
    """Leonard-Graver closed-form glide (physics.md §6) with the slocum-like K coefficients."""
    k = load_vehicle("slocum-like").coefficients
    xi = math.radians(xi_deg)
    cot = 1 / math.tan(xi)
    a = (
        0.5
        * (k.K_L / k.K_D)
        * math.tan(xi)
        * (-1 + math.sqrt(1 - 4 * (k.K_D / k.K_L**2) * cot * (k.K_D0 * cot + k.K_L0)))
    )
    theta = xi + a
    g, mbar, rp3, mf1, mf3 = 9.816, 9.0, 0.05, 5.0, 70.0
    m0 = (-math.sin(xi) * (k.K_D0 + k.K_D * a**2) + math.cos(xi) * (k.K_L0 + k.K_L * a)) * speed**2 / g
    rp1 = -rp3 * math.tan(theta) + (
        (mf3 - mf1) * speed**2 * math.cos(a) * math.sin(a) + (k.K_M0 + k.K_M * a) * speed**2
    ) / (mbar * g * math.cos(theta))
    return {
        "alpha_deg": math.degrees(a),
        "theta_deg": math.degrees(theta),
        "net_buoyancy_kg": m0,
        "movable_mass_x_m": rp1,
    }


def check_trim_json(data):
    assert set(data) >= TRIM_KEYS
    assert data["status"] in SUCCESS_STATUSES
    assert 0 <= data["residual_norm"] <= RESIDUAL_TOL
    assert isinstance(data["iterations"], int) and data["solve_time_s"] >= 0
    v, vh, sink = data["speed_m_s"], data["horizontal_speed_m_s"], data["sink_rate_m_s"]
    np.testing.assert_allclose(vh**2 + sink**2, v**2, rtol=1e-10)
    np.testing.assert_allclose(math.degrees(math.asin(-sink / v)), data["flight_path_angle_deg"], rtol=1e-9)
    if data["turn_radius_m"] is not None:
        np.testing.assert_allclose(data["turn_radius_m"], vh / abs(data["yaw_rate_rad_s"]), rtol=1e-10)


# ----------------------------------------------------------------------------- trim glide
def test_inverse_glide_json_matches_closed_form(capsys):
    data = run_json(
        ["trim", "glide", "--vehicle", "slocum-like", "--flight-path-angle", "-25", "--speed", "0.3"], capsys
    )
    check_trim_json(data)
    ref = lg01(-25.0)
    for key, value in ref.items():
        np.testing.assert_allclose(data[key], value, rtol=1e-6, err_msg=key)
    np.testing.assert_allclose(data["speed_m_s"], 0.3, rtol=1e-12)
    np.testing.assert_allclose(data["flight_path_angle_deg"], -25.0, rtol=1e-10)
    np.testing.assert_allclose(data["sink_rate_m_s"], 0.3 * math.sin(math.radians(25.0)), rtol=1e-10)
    np.testing.assert_allclose(data["horizontal_speed_m_s"], 0.3 * math.cos(math.radians(25.0)), rtol=1e-10)
    assert data["turn_radius_m"] is None
    for key in ("beta_deg", "phi_deg", "yaw_rate_rad_s", "roll_mass_angle_deg", "elevator_deg", "rudder_deg"):
        assert data[key] == 0.0, key


def test_climb_json_is_the_mirror(capsys):
    data = run_json(
        ["trim", "glide", "--vehicle", "slocum-like", "--flight-path-angle", "25", "--speed", "0.3"], capsys
    )
    check_trim_json(data)
    for key, value in lg01(-25.0).items():
        np.testing.assert_allclose(data[key], -value, rtol=1e-6, err_msg=key)


def test_forward_glide_json(capsys):
    ref = lg01(-45.0)
    data = run_json(
        [
            "trim",
            "glide",
            "--vehicle",
            "slocum-like",
            "--net-buoyancy",
            repr(ref["net_buoyancy_kg"]),
            "--movable-mass-x",
            repr(ref["movable_mass_x_m"]),
        ],
        capsys,
    )
    check_trim_json(data)
    np.testing.assert_allclose(data["speed_m_s"], 0.3, rtol=1e-8)
    np.testing.assert_allclose(data["flight_path_angle_deg"], -45.0, rtol=1e-8)
    np.testing.assert_allclose(data["alpha_deg"], ref["alpha_deg"], rtol=1e-6)


def test_vehicle_as_toml_path(tmp_path, capsys):
    path = save_vehicle(load_vehicle("slocum-like"), tmp_path / "copy.toml")
    args = ["trim", "glide", "--flight-path-angle", "-25", "--speed", "0.3"]
    from_file = run_json(args + ["--vehicle", str(path)], capsys)
    check_trim_json(from_file)
    for key, value in lg01(-25.0).items():
        np.testing.assert_allclose(from_file[key], value, rtol=1e-6, err_msg=key)
    assert from_file["vehicle"] == "slocum-like"


def test_glide_table_output(capsys):
    status, out, err = run(
        ["trim", "glide", "--vehicle", "slocum-like", "--flight-path-angle", "-25", "--speed", "0.3"], capsys
    )
    assert status == 0 and err == ""
    assert "alpha_deg:" in out and "net_buoyancy_kg:" in out
    value = float(next(line for line in out.splitlines() if line.startswith("alpha_deg:")).split(":")[1])
    np.testing.assert_allclose(value, lg01(-25.0)["alpha_deg"], rtol=1e-5)


# ----------------------------------------------------------------------------- trim spiral
@pytest.mark.parametrize("extra", [[], ["--rudder", "5"]])
def test_forward_spiral_json(capsys, extra):
    glide = run_json(
        ["trim", "glide", "--vehicle", "utp-rectangular", "--flight-path-angle", "-25", "--speed", "0.3"], capsys
    )
    data = run_json(
        [
            "trim",
            "spiral",
            "--vehicle",
            "utp-rectangular",
            "--net-buoyancy",
            repr(glide["net_buoyancy_kg"]),
            "--movable-mass-x",
            repr(glide["movable_mass_x_m"]),
            "--roll-mass-angle",
            "20",
        ]
        + extra,
        capsys,
    )
    check_trim_json(data)
    assert data["kind"] == "spiral" and data["turn_radius_m"] > 0 and data["yaw_rate_rad_s"] != 0
    np.testing.assert_allclose(data["roll_mass_angle_deg"], 20.0, rtol=1e-12)
    np.testing.assert_allclose(data["rudder_deg"], 5.0 if extra else 0.0, rtol=1e-12)
    np.testing.assert_allclose(data["net_buoyancy_kg"], glide["net_buoyancy_kg"], rtol=1e-15)
    assert "paper_turn_radius_m" in data
    np.testing.assert_allclose(
        data["depth_per_turn_m"], 2 * math.pi * data["sink_rate_m_s"] / abs(data["yaw_rate_rad_s"]), rtol=1e-10
    )


@pytest.mark.parametrize("direction,sign", [([], 1), (["--direction", "port"], -1), (["--direction", "starboard"], 1)])
def test_inverse_spiral_json(capsys, direction, sign):
    data = run_json(
        ["trim", "spiral", "--vehicle", "utp-tapered", "--turn-radius", "30", "--flight-path-angle", "-25"] + direction,
        capsys,
    )
    check_trim_json(data)
    np.testing.assert_allclose(data["turn_radius_m"], 30.0, rtol=1e-8)
    np.testing.assert_allclose(data["flight_path_angle_deg"], -25.0, rtol=1e-8)
    assert np.sign(data["yaw_rate_rad_s"]) == sign


def test_spiral_with_toml_path(tmp_path, capsys):
    path = save_vehicle(load_vehicle("utp-tapered"), tmp_path / "tapered.toml")
    data = run_json(
        ["trim", "spiral", "--vehicle", str(path), "--turn-radius", "30", "--flight-path-angle", "-25"], capsys
    )
    check_trim_json(data)
    np.testing.assert_allclose(data["turn_radius_m"], 30.0, rtol=1e-8)


# ----------------------------------------------------------------------------- linearize / lqr
LIN_ARGS = ["--vehicle", "utp-rectangular", "--flight-path-angle", "-25", "--speed", "0.3"]


@pytest.mark.parametrize(
    "reduce,states",
    [
        ("longitudinal", ["u", "w", "q", "theta"]),
        ("lateral", ["v", "p", "r", "phi"]),
        ("reduced", ["u", "v", "w", "p", "q", "r", "phi", "theta"]),
        ("full", ["N", "E", "D", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]),
    ],
)
def test_linearize_json(capsys, reduce, states):
    data = run_json(["linearize"] + LIN_ARGS + ["--reduce", reduce], capsys)
    assert {"A", "B", "state_names", "input_names", "eigenvalues"} <= set(data)
    assert data["state_names"] == states
    a, b = np.array(data["A"]), np.array(data["B"])
    assert a.shape == (len(states), len(states)) and b.shape == (len(states), len(data["input_names"]))
    eig = np.array([complex(re_, im) for re_, im in data["eigenvalues"]])
    assert all(len(pair) == 2 for pair in data["eigenvalues"])
    np.testing.assert_allclose(np.sort_complex(eig), np.sort_complex(np.linalg.eigvals(a)), rtol=1e-9, atol=1e-12)
    check_trim_json(data["trim"])
    if reduce == "full":
        assert np.sum(np.abs(eig) < 1e-9) == 4
    if "theta" in states and "D" in states:
        # kinematic entry dD/dtheta = -u c(theta) - w s(theta) (physics.md §8)
        trim = data["trim"]
        th, al, v = math.radians(trim["theta_deg"]), math.radians(trim["alpha_deg"]), trim["speed_m_s"]
        u, w = v * math.cos(al), v * math.sin(al)
        np.testing.assert_allclose(
            a[states.index("D"), states.index("theta")], -u * math.cos(th) - w * math.sin(th), rtol=1e-10
        )


def test_linearize_default_is_longitudinal_and_inputs_select(capsys):
    data = run_json(["linearize"] + LIN_ARGS, capsys)
    assert data["state_names"] == ["u", "w", "q", "theta"]
    assert data["input_names"] == ["net_buoyancy", "movable_mass_x", "elevator"]
    only = run_json(["linearize"] + LIN_ARGS + ["--inputs", "elevator"], capsys)
    assert only["input_names"] == ["elevator"]
    np.testing.assert_array_equal(np.array(only["B"])[:, 0], np.array(data["B"])[:, 2])


def _riccati_residual(a, b, q, r, p):
    res = a.T @ p + p @ a - p @ b @ np.linalg.solve(r, b.T @ p) + q
    return np.linalg.norm(res) / max(np.linalg.norm(p), np.linalg.norm(q), 1.0)


@pytest.mark.parametrize(
    "weights,q_diag,r_diag",
    [
        ([], [1, 1, 1, 1], [1]),
        (["--Q", "1,2,3,4", "--R", "2"], [1, 2, 3, 4], [2]),
        (["--Q", "5", "--R", "paper"], [5, 5, 5, 5], [1]),
        (["--Q", "bryson", "--R", "bryson"], None, None),
    ],
)
def test_lqr_json(capsys, weights, q_diag, r_diag):
    data = run_json(["lqr"] + LIN_ARGS + weights, capsys)
    lin = run_json(["linearize"] + LIN_ARGS + ["--inputs", "elevator"], capsys)
    assert data["input_names"] == ["elevator"]  # the paper's input by default
    k = np.array(data["K"])
    assert k.shape == (1, 4)
    a, b = np.array(lin["A"]), np.array(lin["B"])
    q, r, p = np.array(data["Q"]), np.array(data["R"]), np.array(data["P"])
    if q_diag is not None:
        np.testing.assert_array_equal(q, np.diag(q_diag))
        np.testing.assert_array_equal(r, np.diag(r_diag))
    assert _riccati_residual(a, b, q, r, p) < 1e-9
    np.testing.assert_allclose(k, np.linalg.solve(r, b.T @ p), rtol=1e-9)
    cl = np.array([complex(re_, im) for re_, im in data["closed_loop_eigenvalues"]])
    assert np.all(cl.real < 0)
    np.testing.assert_allclose(np.sort_complex(cl), np.sort_complex(np.linalg.eigvals(a - b @ k)), rtol=1e-9)


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "argv,match",
    [
        (
            ["trim", "glide", "--vehicle", "slocum-like", "--flight-path-angle", "-3", "--speed", "0.3"],
            "minimum glide angle",
        ),
        (["trim", "glide", "--vehicle", "slocum-like", "--flight-path-angle", "-25", "--speed", "2"], "ballast range"),
        (["trim", "glide", "--vehicle", "slocum-like", "--flight-path-angle", "0", "--speed", "0.3"], "nonzero"),
        (["trim", "glide", "--vehicle", "slocum-like", "--flight-path-angle", "-25"], "needs both"),
        (
            [
                "trim",
                "glide",
                "--vehicle",
                "slocum-like",
                "--flight-path-angle",
                "-25",
                "--speed",
                "0.3",
                "--elevator",
                "5",
            ],
            "no actuator 'elevator'",
        ),
        (["trim", "glide", "--vehicle", "slocum-like", "--net-buoyancy", "0.9"], "outside the actuator range"),
        (
            ["trim", "glide", "--vehicle", "no-such-glider", "--flight-path-angle", "-25", "--speed", "0.3"],
            "preset name",
        ),
        (["trim", "spiral", "--vehicle", "slocum-like", "--turn-radius", "1", "--flight-path-angle", "-25"], "tighter"),
        (
            ["trim", "spiral", "--vehicle", "slocum-like", "--turn-radius", "-4", "--flight-path-angle", "-25"],
            "positive",
        ),
        (["trim", "spiral", "--vehicle", "slocum-like", "--turn-radius", "30"], "needs flight_path_angle"),
        (["linearize"] + LIN_ARGS[:4] + ["--speed", "2", "--json"], "ballast range"),
        (["lqr"] + LIN_ARGS + ["--Q", "1,2"], "--Q needs 4 diagonal entries"),
        (["lqr"] + LIN_ARGS + ["--R", "abc"], "--R must be"),
        (["lqr"] + LIN_ARGS + ["--Q", "-1"], "positive semi-definite"),
        (["linearize"] + LIN_ARGS + ["--inputs", "aileron"], "inputs must be among"),
    ],
)
def test_infeasible_requests_exit_2_with_one_line(capsys, argv, match):
    """Refused requests: one error line; status 2 (input), 3 (infeasible) or 4 (solver failure)."""
    status, out, err = run(argv, capsys)
    assert status in (2, 3, 4)
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("glider-casadi: error: ")
    assert "Traceback" not in err
    assert match in lines[0]


def test_fuzz_regressions_lqr_tiny_r_and_spiral_speed(capsys):
    """Fuzz classes 2 and 5: an LQR with R = 1e-30 is refused (it returned a +2.2e12 closed-loop
    eigenvalue with exit 0), and a spiral's --speed is honoured, not silently dropped."""
    code = cli.main(
        ["lqr", "--vehicle", "utp-rectangular", "--flight-path-angle=-25", "--speed=0.3", "--R=1e-30", "--json"]
    )
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert len(captured.err.strip().splitlines()) == 1 and "LQR design" in captured.err
    code = cli.main(
        [
            "trim",
            "spiral",
            "--vehicle",
            "utp-tapered",
            "--net-buoyancy",
            "0.1",
            "--roll-mass-angle",
            "30",
            "--speed",
            "0.3",
            "--json",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["speed_m_s"] == pytest.approx(0.3, rel=1e-9)
    assert out["roll_mass_angle_deg"] == pytest.approx(30.0, rel=1e-12) and out["net_buoyancy_kg"] == pytest.approx(0.1)
