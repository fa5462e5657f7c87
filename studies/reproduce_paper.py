"""Reproduce the seed paper: one glider with a rectangular vs a tapered NACA 0016 wing.

Run ``glider-casadi reproduce-paper --out DIR [--quick]`` or ``main(out_dir, quick)``. Writes
figures (PNG), ``report.md`` and ``results.json`` to ``out_dir``. Every number in the report is
computed by the study, except the paper's own values, which are quoted with their figure or
section (``PAPER``). Physics and the paper's errors: ../shared/theory §6-§11.

This module runs the stages; each lives in its own module: ``paper_claims`` (the claims, their
metrics per glider and pair, the verdict rules, the claims table), ``paper_dynamics`` (linear
models, LQR, simulations, the spiral check), ``paper_sweeps`` (sliding-mass sweeps and the glide
polar), ``paper_errors`` (the paper's printed forms vs corrected), ``paper_sensitivity`` (the
assumed parameters +-30 %), ``paper_decisive`` (the two comparisons and the uncertainty band)
``paper_verdicts`` (the claims as maps over the operating point and the band, ``verdicts.nc``)
and ``paper_report`` (report.md).

Operating point. The paper's "steady forward speed 0.3 m/s" is not an equilibrium of a
buoyancy glider (theory §6 flag); we use the wings-level glide at 0.3 m/s and a -25 deg
flight path for the rectangular glider. The paper compares the wings "under the same initial
conditions", so the tapered glider is flown with the *same controls* (net buoyancy, sliding
mass, elevator): its glide differs, and that difference is what the claims are about. The LQR
designs are made at each glider's own trim at the operating point.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

from glider_casadi.io import dumps as strict_json
from glider_casadi.io import provenance
from glider_casadi.vehicles import load_vehicle
from studies.paper_claims import (
    GLIDERS,
    OPERATING_GAMMA,
    OPERATING_SPEED,
    SPIRAL_ROLL,
    claim_rows,
    claim_verdicts,
    pair_metrics,
    study_model,
)
from studies.paper_decisive import decisive_claims, section_polar_figure
from studies.paper_dynamics import linear_results, lqr_designs, simulations, spiral_check
from studies.paper_errors import paper_error_rows, paper_form_gain, paper_longitudinal_model
from studies.paper_report import write_report
from studies.paper_sensitivity import sensitivity
from studies.paper_sweeps import glide_sweeps
from studies.paper_verdicts import run_verdict_maps

STAGES = 9


def _progress(step: int, text: str, t0: float) -> None:
    """A stage's start on stderr, with the wall time since ``t0`` and the process's CPU time [s]."""
    print(
        f"[{step}/{STAGES}] {text} ({time.perf_counter() - t0:.1f} s, CPU {time.process_time():.1f} s)",
        file=sys.stderr,
        flush=True,
    )


# ----------------------------------------------------------------------------- the study
def run_study(out_dir: Path, quick: bool = False) -> dict[str, Any]:
    """Compute everything, write figures; returns the results dictionary."""
    t0 = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    vehicles = {k: load_vehicle(n) for k, n in GLIDERS.items()}
    models = {k: study_model(v) for k, v in vehicles.items()}
    params = {k: m.p for k, m in models.items()}
    figures: list[str] = []
    results: dict[str, Any] = {
        "quick": quick,
        "operating_point": {
            "speed_m_s": OPERATING_SPEED,
            "flight_path_angle_deg": math.degrees(OPERATING_GAMMA),
            "spiral_roll_mass_angle_deg": math.degrees(SPIRAL_ROLL),
        },
    }

    _progress(1, "trims at the operating point and at equal controls", t0)
    base = pair_metrics(models, params)
    values = base.claim_values()
    verdicts = claim_verdicts(values)
    results["trims"] = {
        "own_operating_point": {k: base.own[k].to_json() for k in GLIDERS},
        "same_controls": {k: base.glide[k].to_json() for k in GLIDERS},
        "spiral_same_controls": {k: base.spiral[k].to_json() for k in GLIDERS},
    }
    results["pitch_derivatives"] = base.pitch_derivs

    _progress(2, "linear models, modes, margins and LQR", t0)
    lqr_paper, lqr_bryson = lqr_designs(base)
    results["linear"] = linear_results(models, base, lqr_paper, lqr_bryson)

    _progress(3, "open- and closed-loop nonlinear simulations", t0)
    results["simulation"], shown = simulations(out_dir, models, base, lqr_paper, lqr_bryson, quick)
    figures += shown

    _progress(4, "glide sweeps (sink rate, range, polar)", t0)
    results["sweeps"], shown = glide_sweeps(out_dir, models, base.own["rectangular"].control("net_buoyancy"), quick)
    figures += shown

    _progress(5, "steady spirals", t0)
    results["spiral_check"], shown_one = spiral_check(out_dir, models, base, quick)
    figures.append(shown_one)

    _progress(6, "the paper's errors, as printed vs corrected", t0)
    paper_models = {k: paper_longitudinal_model(models[k], base.own[k]) for k in GLIDERS}
    paper_gains = {k: paper_form_gain(paper_models[k], base.own[k]) for k in GLIDERS}
    results["paper_errors"] = paper_error_rows(
        models, base, lqr_paper, lqr_bryson, base.margins, paper_models, paper_gains
    )

    _progress(7, "sensitivity of each verdict to the assumed parameters", t0)
    results["sensitivity"] = sensitivity(models, vehicles, base, verdicts, quick)
    results["claims"] = claim_rows(values, verdicts, lqr_paper, paper_gains, results["sensitivity"])

    _progress(8, "decisive comparisons: paper vs fair pair, uncertainty band; report", t0)
    results["decisive"] = decisive_claims(vehicles, quick, base)
    figures.append(section_polar_figure(out_dir, vehicles).name)

    _progress(9, "verdict maps over the operating point and the band (verdicts.nc)", t0)
    results["verdict_maps"], shown = run_verdict_maps(out_dir, vehicles, quick)
    figures += shown
    results["claim_values"] = values
    results["figures"] = figures
    results["assumptions"] = {k: dict(v.sources) for k, v in vehicles.items()}
    results["runtime_s"] = time.perf_counter() - t0
    return results


def main(out_dir: str | Path = "results/paper", quick: bool = False) -> dict[str, Any]:
    """Run the study and write figures, report.md and results.json to ``out_dir``."""
    out_dir = Path(out_dir)
    results = run_study(out_dir, quick=quick)
    write_report(results, out_dir)
    (out_dir / "results.json").write_text(strict_json({**results, "provenance": provenance()}))
    print(
        f"wrote {out_dir / 'report.md'}, {out_dir / 'results.json'} and {len(results['figures'])} figures",
        file=sys.stderr,
    )
    return results


if __name__ == "__main__":  # pragma: no cover
    from studies import study_arguments

    out, quick = study_arguments("results/paper")
    main(out, quick=quick)
