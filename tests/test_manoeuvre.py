"""Optimal manoeuvres (Radau collocation of the implicit form) and the inflection study.

Independent checks: every result is re-simulated by ``simulate`` (CVODES) and compared with the
collocation states; the minimum time is at least the hand bound |delta m0| / rate of the
rate-limited pump; a time-optimal manoeuvre followed by steady flight is feasible for twice the
time, so the pump-work optimum over twice the time cannot need more work.

Convergence must not depend on the BLAS thread count (issue 31): the least-work inflection is solved
again in a subprocess with another OpenBLAS/OpenMP thread count and must take as many IPOPT iterations (within
20 %) to the same optimum, and both solves stay well inside the iteration budget.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.dynamics import STATE_NAMES
from glider_casadi.errors import ManoeuvreError
from glider_casadi.interfaces import manoeuvre

ROOT = Path(__file__).resolve().parents[1]
# the readers of the module's study run share one pytest-xdist worker (with --dist loadgroup), so it runs once
STUDY_GROUP = pytest.mark.xdist_group("inflection-quick")
# the study's least-work inflection (quick mode) over a given duration [s] (argv[1]); prints iterations and work
THRIFTY_SCRIPT = """
import json, math, sys
from glider_casadi import optimal_manoeuvre
from glider_casadi.dynamics import build_model
from glider_casadi.trim import solve_steady_glide
from glider_casadi.vehicles import load_vehicle
from studies import inflection as s
model = build_model(load_vehicle(s.VEHICLE))
dive, climb = (solve_steady_glide(model, flight_path_angle=math.radians(a), speed=s.SPEED) for a in s.ANGLES_DEG)
limits = model.input_limits()
rates = {n: (limits[n][1] - limits[n][0]) / t for n, t in s.FULL_RANGE_TIME_S.items()}
r = optimal_manoeuvre(
    model, dive, climb, objective="energy", N=20, rate_limits=rates, duration=float(sys.argv[1]),
    start_depth=s.START_DEPTH,
)
print(json.dumps({"iterations": r.iterations, "pump_energy_J": r.pump_energy_J}))
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from studies import inflection

    out = tmp_path_factory.mktemp("inflection")
    results = inflection.run_study(quick=True)
    public = {k: v for k, v in results.items() if not k.startswith("_")}
    inflection.plot(results, results["_model"], out)
    inflection.write_report(public, out)
    (out / "results.json").write_text(gc.io.dumps(public))
    return results, out


@STUDY_GROUP
def test_inflection_solves_and_resimulates(study):
    results, out = study
    for kind in ("time", "energy"):
        r = results["_results"][kind]
        assert r.status == "Solve_Succeeded"
        # 28 and 40 iterations with any BLAS thread count; the singular formulation took 64-95, or 1000
        assert 0 < r.iterations <= 80
        assert r.max_deviation <= 5e-3 and r.end_deviation <= 5e-3
        assert r.simulation.t[-1] == pytest.approx(r.duration, rel=1e-12)
        # the simulated path ends on the climb: speed and flight-path angle within 0.1 %/0.05 deg
        model = results["_model"]
        y = np.array(model.outputs(r.simulation.x[-1], r.u[-1], r.p)).ravel()
        assert y[model.output_names.index("speed")] == pytest.approx(0.3, rel=1e-3)
        assert math.degrees(y[model.output_names.index("flight_path_angle")]) == pytest.approx(25.0, abs=0.05)
    for name in ("report.md", "results.json", "inflection_inputs.png", "inflection_states.png", "inflection_path.png"):
        assert (out / name).stat().st_size > 0
    saved = json.loads((out / "results.json").read_text())
    assert saved["time"]["duration_s"] == pytest.approx(results["time"]["duration_s"])
    assert f"{saved['time']['duration_s']:.2f}" in (out / "report.md").read_text()


@STUDY_GROUP
def test_manoeuvre_respects_limits_and_hand_bounds(study):
    results, _ = study
    model = results["_model"]
    fastest, thrifty = results["_results"]["time"], results["_results"]["energy"]
    lo, hi = model.input_bounds(fastest.p)
    k = model.input_index("net_buoyancy")
    for r in (fastest, thrifty):
        h = r.duration / len(r.u)
        steps = np.diff(np.vstack([r.start.u, r.u]), axis=0)
        for name, rate in r.rate_limits.items():
            assert np.abs(steps[:, model.input_index(name)]).max() <= rate * h * (1 + 1e-6) + 1e-12
        assert np.all(r.u >= lo - 1e-9) and np.all(r.u <= hi + 1e-9)
        held = [model.input_index(n) for n in ("roll_mass_angle", "elevator", "rudder")]
        assert np.abs(r.u[:, held]).max() < 1e-9  # inputs equal at both trims stay put
        y = np.array(model.outputs.map(len(r.simulation.t))(r.simulation.x.T, r.simulation.u.T, r.p)).T
        alpha = y[:, model.output_names.index("angle_of_attack")]
        assert np.abs(alpha).max() <= model.value("max_angle_of_attack") * 1.01
    change = abs(fastest.end.u[k] - fastest.start.u[k])
    assert fastest.duration >= change / fastest.rate_limits["net_buoyancy"] - 1e-6
    assert thrifty.duration == pytest.approx(2 * fastest.duration)
    assert thrifty.pump_energy_J <= fastest.pump_energy_J + 1e-6
    # hand formula: the pump work is at least g * (start depth - deepest climb) * the lighter change
    g, d0 = model.value("gravity"), results["setup"]["start_depth_m"]
    shallowest = d0 + thrifty.x[:, 2].min()
    assert thrifty.pump_energy_J >= g * shallowest * change - 1e-6


def test_manoeuvre_errors(model_of, presets):
    model = model_of("utp-tapered")
    a = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    b = gc.solve_steady_glide(model, flight_path_angle=math.radians(-30), speed=0.3)
    with pytest.raises(ManoeuvreError, match="objective"):
        gc.optimal_manoeuvre(model, a, b, objective="fuel")
    with pytest.raises(ManoeuvreError, match="N must be"):
        gc.optimal_manoeuvre(model, a, b, N=1)
    with pytest.raises(ManoeuvreError, match="rate_limits"):
        gc.optimal_manoeuvre(model, a, b, rate_limits={"net_buoyancy": -1.0})
    with pytest.raises(ManoeuvreError, match="must be among the free inputs"):
        gc.optimal_manoeuvre(model, a, b, inputs=("net_buoyancy",))
    p = a.p.copy()
    p[model.param_index("hull.drag_factor")] *= 1.3
    other = gc.solve_steady_glide(model, flight_path_angle=math.radians(-30), speed=0.3, p=p)
    with pytest.raises(ManoeuvreError, match="p does not describe"):
        gc.optimal_manoeuvre(model, a, other)
    with pytest.raises(ManoeuvreError, match="no optimal manoeuvre"):  # the pump cannot change that fast
        gc.optimal_manoeuvre(
            model, a, b, N=6, substeps=1, max_duration=0.5, rate_limits={"net_buoyancy": 1e-4, "movable_mass_x": 1e-4}
        )


@pytest.mark.slow  # a second solve in a child process
@STUDY_GROUP
def test_manoeuvre_converges_alike_with_other_blas_thread_counts(study):
    """The same solve in a subprocess with another OpenBLAS/OpenMP thread count: as many iterations
    (within 20 %) to the same optimum. Rounding in the factorisation must not steer IPOPT."""
    thrifty = study[0]["_results"]["energy"]  # the solve that took 95 iterations, or hit 1000 with one thread
    threads = "2" if os.environ.get("OPENBLAS_NUM_THREADS") == "1" else "1"
    env = dict(os.environ, OPENBLAS_NUM_THREADS=threads, OMP_NUM_THREADS=threads, GLIDER_CASADI_COMPILE="0")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    run = subprocess.run(
        [sys.executable, "-c", THRIFTY_SCRIPT, repr(thrifty.duration)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    other = json.loads(run.stdout.strip().splitlines()[-1])
    assert abs(other["iterations"] - thrifty.iterations) <= 0.2 * thrifty.iterations
    assert other["pump_energy_J"] == pytest.approx(thrifty.pump_energy_J, rel=1e-6)


@STUDY_GROUP
def test_end_trim_pins_only_the_states_the_inputs_move(study):
    """The lateral states of the symmetric dive-to-climb are not pinned at the end (that made the
    collocation Jacobian rank-deficient), yet the re-simulation ends on them."""
    results, _ = study
    model, r = results["_model"], results["_results"]["time"]
    free = manoeuvre._free_inputs(model, r.start, r.end, None)
    pinned = manoeuvre._pinned_end_states(model, r.start, r.end, free, r.p)
    assert [STATE_NAMES[i] for i in pinned] == ["theta", "u", "w", "q"]
    lateral = [STATE_NAMES.index(name) for name in ("phi", "v", "p", "r")]
    assert np.abs(r.simulation.x[:, lateral]).max() <= 1e-9


def test_manoeuvre_iteration_budget(model_of, monkeypatch):
    """A solve that needs more than MAX_ITERATIONS stops with a ManoeuvreError saying so."""
    model = model_of("utp-tapered")
    a = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)
    b = gc.solve_steady_glide(model, flight_path_angle=math.radians(25), speed=0.3)
    monkeypatch.setattr(manoeuvre, "MAX_ITERATIONS", 3)
    with pytest.raises(
        ManoeuvreError, match=r"iteration budget: expected IPOPT to converge in at most 3 iterations, got 'Maximum_"
    ):
        gc.optimal_manoeuvre(model, a, b, N=6, substeps=1)
