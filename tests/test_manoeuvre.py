"""Optimal manoeuvres (Radau collocation of the implicit form) and the inflection study.

Independent checks: every result is re-simulated by ``simulate`` (CVODES) and compared with the
collocation states; the minimum time is at least the hand bound |delta m0| / rate of the
rate-limited pump; a time-optimal manoeuvre followed by steady flight is feasible for twice the
time, so the pump-work optimum over twice the time cannot need more work.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.errors import ManoeuvreError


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


def test_inflection_solves_and_resimulates(study):
    results, out = study
    for kind in ("time", "energy"):
        r = results["_results"][kind]
        assert r.status == "Solve_Succeeded"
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
