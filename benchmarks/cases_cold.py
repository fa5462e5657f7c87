"""Cold-start costs (issue 30, project only): the cost of a new parameter vector ``p`` that keeps
the model's structure (``model.vehicle_at(p)``: the vehicle rebuilt and re-validated for ``p``).

Per-new-p case: utp-tapered, a fresh ``p`` every call (one entry changed: the wing root chord, the
horizontal tail span, the static mass, the hull length, cycled), so the per-p cache never hits.
Context in the note: the same vehicles rebuilt from scratch (``parameters.with_parameters`` plus the
full layout check), the validation every new p cost before the rebuild became incremental.
Target: <= 20 us per new p (CPU time; the machine is shared, so timings are noisy).
"""

from __future__ import annotations

import itertools

import glider_casadi as gc
from benchmarks.harness import Candidate, Settings, case, format_time, measure, project_only
from glider_casadi import parameters
from glider_casadi.vehicle_checks import check_layout

PER_NEW_P_TARGET = 20e-6  # [s] issue 30
CHANGED = ("wing.root_chord", "horizontal_tail.span", "mass.static_mass", "hull.length")


def _fresh_p(model):
    """Endless distinct parameter vectors, each one entry of ``CHANGED`` off the model's own p."""
    index = [model.param_index(name) for name in CHANGED]
    counter = itertools.count(1)

    def make():
        k = next(counter)
        p = model.p.copy()
        p[index[k % len(index)]] *= 1.0 + 1e-9 * k  # distinct bytes, valid values
        return p

    return make


@case
def per_new_p(settings: Settings) -> list[dict]:
    """``model.vehicle_at(p)`` for a new p of the same structure [s per new p]."""
    model = gc.build_model(gc.load_vehicle("utp-tapered"))
    fresh = _fresh_p(model)
    full = _fresh_p(model)

    def incremental():
        model.cache.pop("vehicle_at", None)  # never a cache hit: every call is a new p
        return model.vehicle_at(fresh())

    def from_scratch():
        return check_layout(parameters.with_parameters(model.vehicle, full()))

    ours, scratch = measure(settings, [Candidate("project", incremental), Candidate("scratch", from_scratch)])
    met = "met" if ours.median <= PER_NEW_P_TARGET else "MISSED"
    note = (
        f"utp-tapered, one of {len(CHANGED)} entries changed per call; target {format_time(PER_NEW_P_TARGET)} "
        f"({met}); a full rebuild and validation of the same vehicles: {format_time(scratch.median)} "
        f"({scratch.median / ours.median:.2g}x)"
    )
    return [project_only("vehicle_at per new p (utp-tapered)", settings, ours.median, "process_time", note)]
