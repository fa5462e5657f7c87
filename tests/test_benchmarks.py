"""Smoke test of ``python -m benchmarks --quick``: it runs and writes a well-formed JSON report.

No timing thresholds: timings are reported by the benchmarks, not tested (about 30 s).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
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
}
PEER_NAMES = {"casadi-rootfinder-compiled", "casadi-map-rootfinder-compiled"}
MACHINE_KEYS = {"platform", "cpu_count", "python", "casadi", "numpy", "scipy", "blas_threads"}
ROW_KEYS = {"name", "unit", "project", "baseline_name", "baseline", "ratio"}
ACCURACY_KEYS = {"metric", "target", "project", "baseline", "project_reached", "baseline_reached"}


def _positive_time(value) -> bool:
    return isinstance(value, float) and math.isfinite(value) and value > 0


def test_quick_benchmarks_write_valid_json(tmp_path):
    out = tmp_path / "bench.json"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--json", str(out)],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "OPENBLAS_NUM_THREADS=1" in proc.stdout and "| case | project | baseline |" in proc.stdout

    report = json.loads(out.read_text())
    assert {"machine", "cases"} <= set(report)
    assert set(report["machine"]) >= MACHINE_KEYS
    assert report["machine"]["blas_threads"] == {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    rows = report["cases"]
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
    optional = set() if _gliderflight_case_runs() else {"gliderflight"}
    if _has_compiler():
        assert {r["baseline_name"] for r in rows} >= PEER_NAMES  # the peer rows are part of --quick
    else:
        optional |= PEER_NAMES
    assert {r["baseline_name"] for r in rows} == (BASELINE_NAMES - optional) | {None}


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
    from glider_casadi.trim.newton import compiler

    return compiler() is not None
