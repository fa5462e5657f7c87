"""``python -m benchmarks [--quick] [--json FILE]``: run every registered case, print a Markdown
table and optionally write the JSON report ``{"machine": ..., "run": ..., "cases": [...]}``.

A case that raises is reported (message printed, listed under ``run.failed_cases``) and the
exit status is 1; the other cases still run.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
import traceback
from datetime import UTC, datetime

from benchmarks import NUMPY_PRELOADED, THREAD_VARIABLES, harness

# case modules, each registering its cases on import (add new modules here, e.g. "cases_sweep")
CASE_MODULES = (
    "cases_trim",
    "cases_linear",
    "cases_simulate",
    "cases_sweep",
    "cases_dask",
    "cases_design",
    "cases_peer",
    "cases_calibration",
    "cases_cold",
    "cases_import",
    "cases_main",
)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description=(
            "Time glider_casadi against baselines in one process: median CPU time per call and "
            "ratio = baseline / project (> 1: the project is faster)."
        ),
    )
    parser.add_argument("--quick", action="store_true", help="3 repeats of short samples (smoke run)")
    parser.add_argument("--json", metavar="FILE", help="write the JSON report to FILE")
    args = parser.parse_args(argv)
    threads = ", ".join(f"{name}=1" for name in THREAD_VARIABLES)
    print(
        f"{threads} set before numpy was imported (single-threaded BLAS/OpenMP; shared, noisy machine)"
        if not NUMPY_PRELOADED
        else f"{threads} set, but numpy was imported earlier: the settings may not apply"
    )

    start = time.perf_counter()
    for module in CASE_MODULES:
        importlib.import_module(f"benchmarks.{module}")
    settings = harness.Settings.for_mode(args.quick)
    print(
        f"timer: time.process_time (CPU s per call, medians of {settings.repeats} interleaved samples "
        f"of >= {settings.min_sample:g} s); import time: wall clock"
    )
    rows, failed = [], []
    for case in harness.CASES:
        print(f"{case.__name__}:", flush=True)
        try:
            rows += case(settings)
        except Exception as exc:  # report the failure and go on with the other cases
            failed.append({"case": case.__name__, "error": f"{type(exc).__name__}: {exc}"})
            print(f"  CASE FAILED: {case.__name__}: {type(exc).__name__}: {exc}", file=sys.stderr)
            traceback.print_exc()
    duration = time.perf_counter() - start
    print()
    print(harness.markdown_table(rows))
    missed = [
        f"{r['name']} {r['baseline_name']}: {', '.join(harness.missed_accuracy(r))}"
        for r in rows
        if harness.missed_accuracy(r)
    ]
    print(
        f"\n{len(rows)} rows in {duration:.1f} s ({'quick' if args.quick else 'full'} mode); "
        f"accuracy bound missed: {missed or 'none'}; failed cases: {[f['case'] for f in failed] or 'none'}"
    )
    if args.json:
        report = {
            "machine": harness.machine_info(),
            "run": {
                "mode": "quick" if args.quick else "full",
                "repeats": settings.repeats,
                "min_sample_s": settings.min_sample,
                "timer": "time.process_time (CPU seconds of this process per call); "
                "import time: wall seconds of child processes",
                "date": datetime.now(UTC).isoformat(timespec="seconds"),
                "duration_s": duration,
                "failed_cases": failed,
            },
            "cases": rows,
        }
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=2)
            fh.write("\n")
        print(f"JSON written to {args.json}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
