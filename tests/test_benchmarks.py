"""Smoke test of ``python -m benchmarks --quick``: it runs and writes a well-formed JSON report.

No timing thresholds: timings are reported by the benchmarks, not tested. The quick run is made
one case module at a time, in a fresh process each (``benchmarks.__main__.main`` as ``python -m
benchmarks --quick --json FILE`` runs it, with ``CASE_MODULES`` and the registered cases cut down
to those one module defines), so that the modules run in parallel under pytest-xdist and no test
takes the whole run (about 90 s of CPU). Each module's run is made once per session
(conftest.run_once) and read by its checks and by the check that the modules together give every
baseline.
"""

from __future__ import annotations

import ast
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def _case_modules() -> tuple[str, ...]:
    """``benchmarks.__main__.CASE_MODULES``, read from the source (importing ``benchmarks`` here
    would set its BLAS thread variables in the test process)."""
    tree = ast.parse((REPO_ROOT / "benchmarks" / "__main__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "CASE_MODULES" for t in node.targets):
            return tuple(ast.literal_eval(node.value))
    raise AssertionError("benchmarks/__main__.py defines no CASE_MODULES")


CASE_MODULES = _case_modules()
# ``python -m benchmarks --quick --json FILE`` with only the cases of one case module (a module
# may import another's, registering its cases too: those are run with their own module)
QUICK_RUN = (
    "import importlib, sys\n"
    "import benchmarks.__main__ as bench\n"
    "from benchmarks import harness\n"
    "module = 'benchmarks.' + sys.argv[1]\n"
    "importlib.import_module(module)\n"
    "harness.CASES[:] = [case for case in harness.CASES if case.__module__ == module]\n"
    "bench.CASE_MODULES = (sys.argv[1],)\n"
    "sys.exit(bench.main(['--quick', '--json', sys.argv[2]]))\n"
)


BASELINE_NAMES = {
    "scipy-fsolve",
    "scipy-fsolve-warm",
    "python-control-find_operating_point",
    "python-control-linearize",
    "solve_ivp-LSODA-steady-state",
    "solve_ivp-LSODA",
    "solve_ivp-RK45",
    "finite-differences",
    "scipy-care",
    "gliderflight",  # issue 13: calibration (skipped without gliderflight or the shared record)
    "casadi-rootfinder-compiled",  # issue 29: the compiled CasADi peer (needs a C compiler)
    "casadi-map-rootfinder-compiled",
    "target",  # issue 24: the main job's CPU time against its target (cases_main)
}
PEER_NAMES = {"casadi-rootfinder-compiled", "casadi-map-rootfinder-compiled"}
MACHINE_KEYS = {"platform", "cpu_count", "python", "casadi", "numpy", "scipy", "blas_threads"}
ROW_KEYS = {"name", "unit", "project", "baseline_name", "baseline", "ratio"}
ACCURACY_KEYS = {"metric", "target", "project", "baseline", "project_reached", "baseline_reached"}


def _positive_time(value) -> bool:
    return isinstance(value, float) and math.isfinite(value) and value > 0


def _quick_run(shared_run, module: str) -> tuple[dict, str]:
    """(JSON report, standard output) of the quick benchmarks of one case module, run once per session."""

    def produce(folder: Path) -> str:
        proc = subprocess.run(
            [sys.executable, "-c", QUICK_RUN, module, str(folder / "bench.json")],
            cwd=REPO_ROOT,
            env={**os.environ, "MPLBACKEND": "Agg"},
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        return proc.stdout

    folder, stdout = shared_run(f"bench-{module}", produce)
    return json.loads((folder / "bench.json").read_text()), stdout


# case modules whose quick run takes a few seconds (the others, 8-20 s of CPU each, are slow tests)
FAST_MODULES = {"cases_linear"}


@pytest.mark.parametrize(
    "module", [pytest.param(m, marks=[] if m in FAST_MODULES else [pytest.mark.slow]) for m in CASE_MODULES]
)
def test_quick_benchmarks_write_valid_json(shared_run, module):
    report, stdout = _quick_run(shared_run, module)
    assert "OPENBLAS_NUM_THREADS=1" in stdout and "| case | project | baseline |" in stdout
    assert {"machine", "cases"} <= set(report)
    assert set(report["machine"]) >= MACHINE_KEYS
    assert report["machine"]["blas_threads"] == {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    assert report["run"]["mode"] == "quick" and report["run"]["failed_cases"] == []
    rows = report["cases"]
    if not rows and module == "cases_calibration" and "calibration: skipped" in stdout:
        reason = next(line.strip() for line in stdout.splitlines() if "calibration: skipped" in line)
        pytest.skip(f"the calibration benchmark needs gliderflight and the shared Slocum record ({reason})")
    assert rows and len({r["name"] + str(r["baseline_name"]) for r in rows}) == len(rows)
    for row in rows:
        assert set(row) >= ROW_KEYS, row
        assert row["unit"] == "s" and _positive_time(row["project"]), row
        if row["baseline_name"] is None:  # project-only measurement (import time)
            assert row["baseline"] is None and row["ratio"] is None, row
            continue
        assert row["baseline_name"] in BASELINE_NAMES, row
        assert _positive_time(row["baseline"]) and _positive_time(row["ratio"]), row
        assert math.isclose(row["ratio"], row["baseline"] / row["project"], rel_tol=1e-12), row
        assert set(row["accuracy"]) >= ACCURACY_KEYS, row
        assert row["accuracy"]["baseline_reached"] in (True, False, None), row
        assert row["accuracy"]["project_reached"] is not False, row  # the project always meets the bound


@pytest.mark.slow
def test_quick_benchmarks_together_give_every_baseline(shared_run):
    """The case modules' quick runs (shared with the test above) together hold every baseline,
    each row once."""
    rows = [row for module in CASE_MODULES for row in _quick_run(shared_run, module)[0]["cases"]]
    assert len({r["name"] + str(r["baseline_name"]) for r in rows}) == len(rows)
    optional = set() if _gliderflight_case_runs() else {"gliderflight"}
    if _has_compiler():
        assert {r["baseline_name"] for r in rows} >= PEER_NAMES  # the peer rows are part of --quick
    else:
        optional |= PEER_NAMES
    assert {r["baseline_name"] for r in rows} == (BASELINE_NAMES - optional) | {None}


@pytest.mark.slow  # imports the benchmarks' baselines (about 5 s)
def test_benchmarks_command_line():
    """``python -m benchmarks`` is the entry point (its options; the runs above call its main)."""
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--help"], cwd=REPO_ROOT, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert "--quick" in proc.stdout and "--json" in proc.stdout


def test_import_leaves_heavy_optional_modules_unloaded():
    """`import glider_casadi` stays cheap (issue 9): python-control, xarray, SciPy and Dask load on use."""
    import subprocess
    import sys

    code = (
        "import sys, glider_casadi; print(sorted(m for m in ('control', 'xarray', 'scipy', 'dask', 'netCDF4') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def _gliderflight_case_runs() -> bool:
    from studies.calibrate_slocum import DEFAULT_DATA

    try:
        import gliderflight  # noqa: F401
    except ImportError:
        return False
    return DEFAULT_DATA.exists()


def _has_compiler() -> bool:
    from glider_casadi.trim.compiled import compiler

    return compiler() is not None
