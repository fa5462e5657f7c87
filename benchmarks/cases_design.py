"""Design-loop cases (issue 23): sweep throughput with the default metrics (every trim quantity
and control, glide performance, surface sizes, slowest mode, G_H, G_V), and the README's mission
optimisation (two glides and a spiral with its stability constraint): build + first solve, and
a re-solve of the built problem, in a fresh process with its peak memory.

Targets (issue 23): >= 2,000 points per CPU-s for the default-metric sweep, <= 2 ms per
failing point (a grid of glides too shallow to fly, every point refused); the mission
re-solve <= 3 s and <= 500 MB, build + first solve <= 20 s. The targets are the rows'
baselines (``baseline_name`` "target"), so ``ratio`` = target / measured reads like the other
rows (> 1: within the target).
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys

import numpy as np

import glider_casadi as gc
from benchmarks.harness import REPO_ROOT, Candidate, Settings, case, format_time, measure
from benchmarks.problems import TRIM_ACCURACY
from glider_casadi.design import default_metrics

GAMMA = math.radians(-25.0)
SPEED = 0.3
OPERATING_POINT = {"kind": "glide", "flight_path_angle": GAMMA, "speed": SPEED}
TARGETS = {"points_per_cpu_s": 2000.0, "failing_point_s": 2e-3, "resolve_s": 3.0, "build_s": 20.0, "resolve_mb": 500.0}


def _target_row(name: str, settings: Settings, value: float, target: float, note: str, samples=None) -> dict:
    print(f"  {name}: {format_time(value)} (target {format_time(target)}, ratio {target / value:.3g}; {note})")
    return {
        "name": name,
        "unit": "s",
        "clock": "process_time",
        "project": value,
        "baseline_name": "target",
        "baseline": target,
        "ratio": target / value,
        "repeats": settings.repeats if samples is None else len(samples),
        "note": note,
        **({} if samples is None else {"samples": samples}),
        "accuracy": {
            "metric": TRIM_ACCURACY.metric,
            "target": TRIM_ACCURACY.target,
            "project": None,
            "baseline": None,
            "project_reached": None,
            "baseline_reached": None,
        },
    }


@case
def design_sweep_default_metrics(settings: Settings) -> list[dict]:
    """A 20 x 20 (quick: 8 x 8) wing grid (root chord x taper of utp-tapered at -25 deg,
    0.3 m/s) with the default metrics: CPU time per point and points per CPU-s; and an
    all-infeasible grid: CPU time per failing point. With the compiled trim kernels (what
    ``compiled="auto"`` gives once compiled) and the interpreted ones (no C compiler)."""
    n = 8 if settings.quick else 20
    rows = []
    for variant, compiled in (("", True), ("interpreted, ", False)):
        model = gc.build_model(gc.load_vehicle("utp-tapered"), compiled=compiled)
        rows += _sweep_rows(settings, model, n, variant)
    return rows


def _sweep_rows(settings: Settings, model: gc.GliderModel, n: int, variant: str) -> list[dict]:
    grid = {"wing.root_chord": np.linspace(0.08, 0.16, n), "wing.taper": np.linspace(0.3, 1.0, n)}

    def run():
        return gc.sweep(model, grid, operating_point=OPERATING_POINT, progress=False)

    def accuracy(ds, _):  # every point solved and verified, every default metric finite
        names = default_metrics(model, "glide")
        ok = (ds["failure"].values == 0).all() and all(np.isfinite(ds[v].values).all() for v in names)
        return float(ds["residual_norm"].max()) if ok else math.inf

    (timing,) = measure(settings, [Candidate("project", run, accuracy)])
    per_point = timing.median / (n * n)
    rate = 1 / per_point
    row = _target_row(
        f"sweep-{n * n}-glides default metrics [{variant}utp-tapered] (per point)",
        settings,
        per_point,
        1 / TARGETS["points_per_cpu_s"],
        f"{rate:.0f} points/CPU-s (target >= {TARGETS['points_per_cpu_s']:.0f}); batched linear metrics",
    )
    row["accuracy"]["project"] = timing.worst_accuracy
    target = TRIM_ACCURACY.target
    row["accuracy"]["project_reached"] = (
        timing.worst_accuracy is not None and target is not None and timing.worst_accuracy <= target
    )
    row["points_per_cpu_s"] = rate
    # failing points: glides too shallow for every wing of the grid (TrimInfeasibleError each)
    shallow = {"flight_path_angle": np.radians(np.linspace(-1.0, -3.0, n)), "wing.root_chord": grid["wing.root_chord"]}

    def run_failing():
        return gc.sweep(model, shallow, operating_point={"kind": "glide", "speed": SPEED}, progress=False)

    def all_failed(ds, _):  # every point refused with its reason, none silently NaN
        return 0.0 if int(ds.attrs["n_failed"]) == n * n and (ds["failure"].values > 0).all() else math.inf

    (failing,) = measure(settings, [Candidate("project", run_failing, all_failed)])
    fail_row = _target_row(
        f"sweep-{n * n}-glides all infeasible, default metrics [{variant}utp-tapered] (per failing point)",
        settings,
        failing.median / (n * n),
        TARGETS["failing_point_s"],
        f"flight-path angles -1 to -3 deg x root chord, every point TrimInfeasibleError (target <= "
        f"{TARGETS['failing_point_s'] * 1e3:g} ms)",
    )
    fail_row["accuracy"].update(metric="every point failed with a code", target=None, project=failing.worst_accuracy)
    return [row, fail_row]


MISSION_SCRIPT = """
import json, resource, sys, time
from math import radians
import glider_casadi as gc
repeats = int(sys.argv[1])
mission = [
    {"kind": "glide", "flight_path_angle": radians(-25), "net_buoyancy": 0.1},
    {"kind": "glide", "flight_path_angle": radians(25), "net_buoyancy": -0.1},
    {"kind": "spiral", "flight_path_angle": radians(-25), "net_buoyancy": 0.1,
     "roll_mass_angle": radians(30), "weight": 0},
]
kwargs = dict(
    design={"wing.root_chord": (0.06, 0.2), "wing.span": (0.6, 1.2), "wing.x": (-0.1, 0.1)},
    mission=mission,
    objective=("max", "horizontal_speed"),
    constraints=[("max_real_eigenvalue", None, -0.01), ("turn_radius_magnitude", None, 25.0, 2),
                 ("wing.tip_chord_reynolds", 2e4, None), ("G_V", 0.3, None)],
)
t0 = time.process_time()
model = gc.build_model(gc.load_vehicle("utp-rectangular"))
first = gc.optimize_design(model, **kwargs)
build = time.process_time() - t0
resolves = []
for _ in range(repeats):
    t0 = time.process_time()
    again = gc.optimize_design(model, **kwargs)
    resolves.append(time.process_time() - t0)
    assert abs(again.objective_value - first.objective_value) <= 1e-8 * abs(first.objective_value)
print(json.dumps({"build_s": build, "resolve_s": resolves, "objective": first.objective_value,
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


@case
def design_mission(settings: Settings) -> list[dict]:
    """The README mission optimisation in a fresh process (cold compile cache not forced: the
    design NLP is not compiled): build + first solve, then 3 (quick: 1) re-solves."""
    repeats = 1 if settings.quick else 3
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", MISSION_SCRIPT, str(repeats)],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    resolve = statistics.median(result["resolve_s"])
    memory = f"peak RSS {result['peak_mb']:.0f} MB of the process (target <= {TARGETS['resolve_mb']:.0f} MB)"
    rows = [
        _target_row(
            "design-mission build + first solve [utp-rectangular, README]",
            settings,
            result["build_s"],
            TARGETS["build_s"],
            f"CPU of a fresh process incl. model build; objective {result['objective']:.6g}",
            [result["build_s"]],
        ),
        _target_row(
            "design-mission re-solve [utp-rectangular, README]",
            settings,
            resolve,
            TARGETS["resolve_s"],
            f"median of {repeats}; {memory}",
            result["resolve_s"],
        ),
    ]
    for row in rows:
        row["peak_memory_mb"] = result["peak_mb"]
        row["accuracy"]["metric"] = "none: the optimum is re-verified by optimize_design itself"
        row["accuracy"]["target"] = None
    return rows
