"""Timing harness: interleaved, repeated measurements, result rows, the case registry, reports.

Timer: ``time.process_time``, the CPU time of this process (all threads) in seconds, so that
other load on a shared machine counts less than with wall time. A case may pass another clock
(the import-time case uses the wall time of child processes).

A case is a function ``case(settings) -> list[dict]`` registered with :func:`case`; each dict is
one row of the JSON ``cases`` list (see :func:`compare` and :func:`project_only`).
"""

from __future__ import annotations

import gc
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi
import control
import numpy as np
import scipy

import glider_casadi
from benchmarks import THREAD_VARIABLES

REPO_ROOT = Path(__file__).resolve().parents[1]
BASELINE_NAMES = frozenset(
    {
        "scipy-fsolve",
        "scipy-fsolve-warm",
        "python-control-find_operating_point",
        "python-control-linearize",
        "solve_ivp-LSODA-steady-state",
        "solve_ivp-LSODA",
        "solve_ivp-RK45",
        "finite-differences",
        "scipy-care",
        "gliderflight",
        "casadi-rootfinder-compiled",
        "casadi-map-rootfinder-compiled",
    }
)
# a first call longer than this [s] is timed one call per sample without a calibration call
CALIBRATION_LIMIT = 0.5


@dataclass(frozen=True)
class Settings:
    """Run settings: ``quick`` mode, ``repeats`` timed samples per candidate, and the minimum
    duration of one sample ``min_sample`` [s] (short calls are repeated within a sample)."""

    quick: bool
    repeats: int
    min_sample: float

    @classmethod
    def for_mode(cls, quick: bool) -> Settings:
        """Quick: 3 samples of at least 2 ms; full: 21 samples of at least 20 ms."""
        return cls(True, 3, 0.002) if quick else cls(False, 21, 0.02)


@dataclass(frozen=True)
class Accuracy:
    """What a case's accuracy function measures (``metric``, with its unit) and the bound every
    run must meet (``target``; None: reported only)."""

    metric: str
    target: float | None


@dataclass(frozen=True)
class Candidate:
    """One timed callable: ``label`` is 'project' or a baseline name; ``run()`` returns a result;
    ``accuracy(result, reference)`` [units of the case's metric], with ``reference`` the
    project's first result, is evaluated after every run (None: not checked)."""

    label: str
    run: Callable[[], Any]
    accuracy: Callable[[Any, Any], float] | None = None


@dataclass(frozen=True)
class Timing:
    """Per-call times [s] of a candidate's samples (``calls`` calls per sample) and the worst
    accuracy over all its timed runs (None if not checked; inf if not finite)."""

    label: str
    times: tuple[float, ...]
    calls: int
    worst_accuracy: float | None

    @property
    def median(self) -> float:
        """Median time per call [s]."""
        return statistics.median(self.times)


def _timed(run: Callable[[], Any], calls: int, clock: Callable[[], float]) -> tuple[list[Any], float]:
    """Results of ``calls`` calls of ``run`` and their total time [s], garbage collector off."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        start = clock()
        results = [run() for _ in range(calls)]
        elapsed = clock() - start
    finally:
        if enabled:
            gc.enable()
    return results, elapsed


def measure(
    settings: Settings, candidates: list[Candidate], clock: Callable[[], float] = time.process_time
) -> list[Timing]:
    """Time the candidates interleaved (A, B, A, B, ...), ``settings.repeats`` samples each.

    Every candidate is first called once untimed (building and warming its solvers; the first
    candidate's result is the reference passed to the accuracy functions) and, if that call was
    short, once more to choose the number of calls per sample.
    """
    reference = None
    calls = []
    for k, cand in enumerate(candidates):
        results, elapsed = _timed(cand.run, 1, clock)
        if k == 0:
            reference = results[0]
        if elapsed < CALIBRATION_LIMIT:
            _, elapsed = _timed(cand.run, 1, clock)
        calls.append(max(1, math.ceil(settings.min_sample / max(elapsed, 1e-9))))
    times: list[list[float]] = [[] for _ in candidates]
    worst: list[float | None] = [None] * len(candidates)
    for _ in range(settings.repeats):
        for k, cand in enumerate(candidates):
            results, elapsed = _timed(cand.run, calls[k], clock)
            times[k].append(elapsed / calls[k])
            if cand.accuracy is not None:
                values = [float(cand.accuracy(r, reference)) for r in results]
                value = max(v if math.isfinite(v) else math.inf for v in values)
                previous = worst[k]
                worst[k] = value if previous is None else max(previous, value)
    return [Timing(c.label, tuple(t), n, w) for c, t, n, w in zip(candidates, times, calls, worst, strict=True)]


def compare(
    name: str, settings: Settings, project: Candidate, baselines: list[Candidate], accuracy: Accuracy
) -> list[dict[str, Any]]:
    """Rows of a project callable against its baselines (CPU seconds per call).

    ratio = baseline / project median (> 1: the project is faster). A candidate whose worst
    accuracy misses ``accuracy.target`` is printed and recorded (``accuracy.*_reached`` False).
    """
    for cand in baselines:
        if cand.label not in BASELINE_NAMES:
            raise ValueError(f"baseline name must be one of {sorted(BASELINE_NAMES)}, got {cand.label!r}")
    timings = measure(settings, [project, *baselines])
    proj = timings[0]
    rows = []
    for base in timings[1:]:
        acc = {
            "metric": accuracy.metric,
            "target": accuracy.target,
            "project": proj.worst_accuracy,
            "baseline": base.worst_accuracy,
            "project_reached": _reached(proj.worst_accuracy, accuracy.target),
            "baseline_reached": _reached(base.worst_accuracy, accuracy.target),
        }
        for who, label in (("project", "project"), ("baseline", base.label)):
            if acc[f"{who}_reached"] is False:
                print(
                    f"  ACCURACY MISSED: {name}: {label} reached {acc[who]:.3g} ({accuracy.metric}), "
                    f"target {accuracy.target:g}"
                )
        rows.append(
            {
                "name": name,
                "unit": "s",
                "clock": "process_time",
                "project": proj.median,
                "baseline_name": base.label,
                "baseline": base.median,
                "ratio": base.median / proj.median,
                "repeats": settings.repeats,
                "calls_per_sample": {"project": proj.calls, "baseline": base.calls},
                "accuracy": acc,
            }
        )
        print(
            f"  {name}: project {format_time(proj.median)}, {base.label} {format_time(base.median)}, "
            f"ratio {base.median / proj.median:.3g}"
        )
    return rows


def _reached(value: float | None, target: float | None) -> bool | None:
    return None if value is None or target is None else bool(value <= target)


def project_only(name: str, settings: Settings, value: float, clock: str, note: str) -> dict[str, Any]:
    """Row of a measurement without a baseline (``baseline_name``, ``baseline``, ``ratio`` null);
    ``value`` [s] measured with ``clock`` ('process_time' or 'wall')."""
    print(f"  {name}: project {format_time(value)} ({note}; no baseline)")
    return {
        "name": name,
        "unit": "s",
        "clock": clock,
        "project": value,
        "baseline_name": None,
        "baseline": None,
        "ratio": None,
        "repeats": settings.repeats,
        "note": note,
    }


# ----------------------------------------------------------------------------- registry
CASES: list[Callable[[Settings], list[dict[str, Any]]]] = []


def case(fn: Callable[[Settings], list[dict[str, Any]]]) -> Callable[[Settings], list[dict[str, Any]]]:
    """Register a case function (run in registration order by ``python -m benchmarks``)."""
    CASES.append(fn)
    return fn


# ----------------------------------------------------------------------------- reports
def format_time(seconds: float | None) -> str:
    """Duration with a readable unit (s, ms, us); '-' for None."""
    if seconds is None:
        return "-"
    for unit, factor in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if abs(seconds) >= factor:
            return f"{seconds / factor:.3g} {unit}"
    return f"{seconds / 1e-9:.3g} ns"


def missed_accuracy(row: dict[str, Any]) -> list[str]:
    """Who ('project', 'baseline') missed the accuracy bound in a row."""
    acc = row.get("accuracy", {})
    return [who for who in ("project", "baseline") if acc.get(f"{who}_reached") is False]


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table: case | project | baseline | baseline time | ratio | accuracy (worst over the
    runs of project / baseline, the bound if any, and the metric)."""
    lines = [
        "| case | project | baseline | baseline time | ratio | accuracy: project / baseline |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        if row["baseline_name"] is None:
            lines.append(
                f"| {row['name']} | {format_time(row['project'])} ({row['clock']}) | "
                f"none (project only: {row['note']}) | - | - | - |"
            )
            continue
        acc = row["accuracy"]
        shown = " / ".join("-" if acc[who] is None else f"{acc[who]:.2g}" for who in ("project", "baseline"))
        missed = missed_accuracy(row)
        if missed:
            shown += f" (MISSED by {' and '.join(missed)}: bound {acc['target']:g})"
        elif acc["target"] is not None:
            shown += f" <= {acc['target']:g}"
        lines.append(
            f"| {row['name']} | {format_time(row['project'])} | {row['baseline_name']} | "
            f"{format_time(row['baseline'])} | {row['ratio']:.3g} | {shown} ({acc['metric']}) |"
        )
    return "\n".join(lines)


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def machine_info() -> dict[str, Any]:
    """Platform, CPUs, load, Python and library versions, BLAS and its thread settings."""
    blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
    return {
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "cpus_available": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "casadi": casadi.__version__,  # type: ignore[attr-defined]  # casadi's bundled __init__.pyi omits it
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "control": control.__version__,
        "glider_casadi": glider_casadi.__version__,
        "glider_casadi_commit": _git_commit(),
        "blas": f"{blas.get('name')} {blas.get('version')}",
        "blas_threads": {name: os.environ.get(name) for name in THREAD_VARIABLES},
        "executable": sys.executable,
    }
