"""The main job's CPU time: ``glider-casadi reproduce-paper --quick`` and (full mode only) the full
run, each in a fresh process with a cold compile cache (an empty temporary ``GLIDER_CASADI_CACHE``),
as a user runs it the first time.

Clock: the CPU time (user + system) of the child process and of the processes it waited for
(``os.wait4``), so that a background compilation would count too; the job's own startup and
imports are included. Reference: the target the main job must meet (``TARGETS``: 10 s quick,
30 s full, on the project's 2-core machine), as the row's baseline, so ``ratio`` = target / CPU
time reads like the other rows (> 1: within the target). A previous release as the reference
would need its code checked out and a second cold run per sample, doubling the cost of a case
that is already the longest; the target is the requirement itself and does not move.

Samples: one quick run in quick mode (the smoke test); ``FULL_REPEATS`` runs of each in full
mode, reported as the median with the range in the note.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks.harness import REPO_ROOT, Settings, case, format_time

TARGETS = {"quick": 10.0, "full": 30.0}  # [s of CPU] the main job's targets (issue 24)
FULL_REPEATS = 3
RUN = "import sys; from glider_casadi.cli import main; sys.exit(main(sys.argv[1:]))"


def main_job_cpu(quick: bool) -> float:
    """CPU seconds (user + system) of one ``glider-casadi reproduce-paper [--quick]`` in a fresh
    process with a cold compile cache, writing to a temporary folder."""
    with tempfile.TemporaryDirectory(prefix="gc-main-job-") as tmp:
        out, cache = Path(tmp) / "paper", Path(tmp) / "cache"
        cache.mkdir()
        argv = [sys.executable, "-c", RUN, "reproduce-paper", "--out", str(out)] + (["--quick"] if quick else [])
        env = {**os.environ, "GLIDER_CASADI_CACHE": str(cache), "MPLBACKEND": "Agg"}
        proc = subprocess.Popen(
            argv, cwd=REPO_ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
        )
        stderr = proc.stderr.read() if proc.stderr is not None else ""
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            raise RuntimeError(f"reproduce-paper{' --quick' if quick else ''} failed: {stderr[-2000:]}")
        if not (out / "results.json").exists():
            raise RuntimeError(f"reproduce-paper wrote no results.json in {out}")
        return usage.ru_utime + usage.ru_stime


def _row(mode: str, times: list[float]) -> dict:
    target = TARGETS[mode]
    value = statistics.median(times)
    spread = f"{min(times):.1f}-{max(times):.1f} s over {len(times)} runs" if len(times) > 1 else "one run"
    note = (
        f"CPU (user + sys) of a fresh process, cold compile cache; {spread}; target {target:g} s "
        f"({'met' if value <= target else 'MISSED'})"
    )
    print(f"  main job {mode}: {format_time(value)} CPU ({spread}), target {target:g} s, ratio {target / value:.3g}")
    return {
        "name": f"reproduce-paper{' --quick' if mode == 'quick' else ''} (main job, cold cache)",
        "unit": "s",
        "clock": "child CPU (user + sys)",
        "project": value,
        "baseline_name": "target",
        "baseline": target,
        "ratio": target / value,
        "repeats": len(times),
        "samples": times,
        "note": note,
        "accuracy": {
            "metric": "none: a timing of the whole job (its numbers are checked by tests/test_reproduce_paper.py)",
            "target": None,
            "project": None,
            "baseline": None,
            "project_reached": None,
            "baseline_reached": None,
        },
    }


@case
def main_job(settings: Settings) -> list[dict]:
    """CPU time of the main job against its targets (quick; and full, in full mode)."""
    modes = ("quick",) if settings.quick else ("quick", "full")
    repeats = 1 if settings.quick else FULL_REPEATS
    return [_row(mode, [main_job_cpu(mode == "quick") for _ in range(repeats)]) for mode in modes]
