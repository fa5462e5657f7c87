"""Sweep cases: a 20 x 20 wing grid of inverse glides (root chord x taper of utp-tapered at
-25 deg and 0.3 m/s) against a user's loop of scipy ``fsolve`` warm-started from the previous
point; the speed-up of two forked workers (wall time); peak memory of a 10,000-point sweep.

The project's sweep is batched (one mapped Newton solve per round of a chunk), with the default
(compiled) and the interpreted trim kernels; every point of both is checked against the scaled
residual bound.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import numpy as np
from scipy.optimize import fsolve

import glider_casadi as gc
from benchmarks.harness import REPO_ROOT, Candidate, Settings, case, compare, measure, project_only
from benchmarks.problems import ROOT_XTOL, TRIM_ACCURACY
from glider_casadi.trim import steady_state
from glider_casadi.trim.context import residual_scales

GAMMA = math.radians(-25.0)
SPEED = 0.3
METRICS = ("net_buoyancy", "movable_mass_x", "lift_to_drag", "glide_ratio")
OPERATING_POINT = {"kind": "glide", "flight_path_angle": GAMMA, "speed": SPEED}


def _grid(n: int) -> dict[str, np.ndarray]:
    return {"wing.root_chord": np.linspace(0.08, 0.16, n), "wing.taper": np.linspace(0.3, 1.0, n)}


def _fsolve_loop(model: gc.GliderModel, grid: dict[str, np.ndarray], first: gc.TrimPoint) -> np.ndarray:
    """A user's sweep: fsolve (finite differences) on alpha, theta, net buoyancy and sliding mass
    at every grid point, warm-started from the previous point; returns the solutions (n x 4)."""
    i_chord, i_taper = model.param_index("wing.root_chord"), model.param_index("wing.taper")
    k_m0, k_x = model.input_index("net_buoyancy"), model.input_index("movable_mass_x")
    u = first.u.copy()
    z = np.array([first.alpha, first.theta, first.control("net_buoyancy"), first.control("movable_mass_x")])
    out = []
    for chord in grid["wing.root_chord"]:
        for taper in grid["wing.taper"]:
            p = model.p.copy()
            p[i_chord], p[i_taper] = chord, taper
            scale = residual_scales(model, SPEED, p)

            def equations(z, p=p, scale=scale):
                u[k_m0], u[k_x] = z[2], z[3]
                x = np.array(steady_state(SPEED, z[0], 0, 0, z[1], 0)).ravel()
                f = model.residual(x, u, p) / scale
                return [f[0], f[2], f[4], math.sin(z[1] - z[0]) - math.sin(GAMMA)]

            z = fsolve(equations, z, xtol=ROOT_XTOL)
            out.append(np.concatenate([z, [chord, taper]]))
    return np.array(out)


def _loop_accuracy(model: gc.GliderModel, solutions: np.ndarray) -> float:
    """Worst scaled residual (six rows) and flight-path error over a loop's solutions."""
    worst = 0.0
    for alpha, theta, m0, xm, chord, taper in solutions:
        p = model.p.copy()
        p[model.param_index("wing.root_chord")], p[model.param_index("wing.taper")] = chord, taper
        u = model.input_vector(net_buoyancy=m0, movable_mass_x=xm)
        x = np.array(steady_state(SPEED, alpha, 0, 0, theta, 0)).ravel()
        worst = max(
            worst,
            float(np.linalg.norm(model.residual(x, u, p) / residual_scales(model, SPEED, p))),
            abs(math.sin(theta - alpha) - math.sin(GAMMA)),
        )
    return worst


def _sweep_accuracy(ds) -> float:
    """Worst scaled residual of a sweep; inf if any point failed."""
    return float(ds["residual_norm"].max()) if (ds["failure"].values == 0).all() else math.inf


@case
def sweep_grid(settings: Settings) -> list[dict]:
    """20 x 20 (quick: 8 x 8) inverse-glide sweep vs a warm-started fsolve loop, with the default
    (compiled) and the interpreted trim kernels; two workers on a 40 x 40 (quick: 8 x 8) grid."""
    n = 8 if settings.repeats < 10 else 20
    interpreted = gc.build_model(gc.load_vehicle("utp-tapered"), compiled=False)
    compiled = gc.build_model(gc.load_vehicle("utp-tapered"), compiled=True)
    grid = _grid(n)
    metrics = (*METRICS, "residual_norm")
    first = gc.solve_steady_glide(interpreted, flight_path_angle=GAMMA, speed=SPEED)
    baseline = Candidate(
        "scipy-fsolve-warm",
        lambda: _fsolve_loop(interpreted, grid, first),
        lambda sol, _: _loop_accuracy(interpreted, sol),
    )
    rows = []
    for variant, model in (("", compiled), ("interpreted, ", interpreted)):
        project = Candidate(
            "project",
            lambda: gc.sweep(model, grid, operating_point=OPERATING_POINT, metrics=metrics, progress=False),
            lambda ds, _: _sweep_accuracy(ds),
        )
        rows += compare(f"sweep-{n * n}-glides [{variant}utp-tapered]", settings, project, [baseline], TRIM_ACCURACY)
        rows[-1]["note"] = (
            f"{n * n / rows[-1]['project']:.0f} points/s on one core (batched"
            f"{', interpreted kernels' if variant else ', compiled kernels'}), per sweep CPU time"
        )
    m = 8 if settings.repeats < 10 else 40
    big = _grid(m)

    def same_as_serial(ds, serial_ds) -> float:  # every point verified, and the serial sweep's numbers
        return _sweep_accuracy(ds) if ds.identical(serial_ds) else math.inf

    serial, forked = measure(
        settings,
        [
            Candidate(
                "serial",
                lambda: gc.sweep(
                    compiled,
                    big,
                    operating_point=OPERATING_POINT,
                    metrics=metrics,
                    progress=False,
                    chunk_size=max(1, m * m // 8),
                ),
                same_as_serial,
            ),
            Candidate(
                "workers=2",
                lambda: gc.sweep(
                    compiled,
                    big,
                    operating_point=OPERATING_POINT,
                    metrics=metrics,
                    progress=False,
                    chunk_size=max(1, m * m // 8),
                    workers=2,
                ),
                same_as_serial,
            ),
        ],
        clock=time.perf_counter,
    )
    for timing in (serial, forked):
        worst, target = timing.worst_accuracy, TRIM_ACCURACY.target
        if worst is None or target is None or not worst <= target:
            raise RuntimeError(
                f"the {timing.label} sweep missed the accuracy bound or differs from the serial one: "
                f"{timing.worst_accuracy}"
            )
    rows.append(
        project_only(
            f"sweep-{m * m}-glides workers=2 [utp-tapered]",
            settings,
            forked.median,
            "wall",
            f"wall time; {serial.median / forked.median:.2f}x the serial sweep's {serial.median:.3g} s (8 chunks)",
        )
    )
    return rows


MEMORY_SCRIPT = """
import json, math, resource, numpy as np, glider_casadi as gc
model = gc.build_model(gc.load_vehicle("utp-tapered"), compiled=True)
n = {n}
ds = gc.sweep(model, {{"wing.root_chord": np.linspace(0.08, 0.16, n), "wing.taper": np.linspace(0.3, 1.0, n)}},
              operating_point={{"kind": "glide", "flight_path_angle": math.radians(-25), "speed": 0.3}},
              metrics={metrics}, progress=False)
print(json.dumps({{"peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                   "failed": int(ds.attrs["n_failed"])}}))
"""


@case
def sweep_memory(settings: Settings) -> list[dict]:
    """Peak resident memory of a 10,000-point (quick: 1,024) sweep in a fresh process [MB]."""
    n = 32 if settings.repeats < 10 else 100
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", MEMORY_SCRIPT.format(n=n, metrics=repr(METRICS))],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    row = project_only(
        f"sweep-{n * n}-glides peak memory [utp-tapered]",
        settings,
        time.perf_counter() - t0,
        "wall",
        f"peak RSS {result['peak_mb']:.0f} MB of the whole process, {result['failed']} failed points",
    )
    row["peak_memory_mb"] = result["peak_mb"]
    return [row]
