"""Cold-start costs (issue 30, project only): the cost of a new parameter vector ``p`` that keeps
the model's structure (``model.vehicle_at(p)``: the vehicle rebuilt and re-validated for ``p``),
and the compile cost of a kernel (generated C, compiler CPU seconds, break-even call count).

Per-new-p case: utp-tapered, a fresh ``p`` every call (one entry changed: the wing root chord, the
horizontal tail span, the static mass, the hull length, cycled), so the per-p cache never hits.
Context in the note: the same vehicles rebuilt from scratch (``parameters.with_parameters`` plus the
full layout check), the validation every new p cost before the rebuild became incremental.
Target: <= 20 us per new p (CPU time; the machine is shared, so timings are noisy).

Compile-cost case: the glide Newton kernel (slocum-like; utp-tapered too in full mode) compiled
in an empty temporary kernel cache; the compiler's CPU time is that of the child processes
(``RUSAGE_CHILDREN``); call times are medians at a real trim's arguments through the evaluation
buffer; break-even = compiler CPU / (interpreted - compiled call time), the calls after which
``compiled="auto"`` starts compiling (:mod:`glider_casadi.trim.compile_cost`).
"""

from __future__ import annotations

import itertools
import math
import os
import resource
import statistics
import tempfile
import time
from pathlib import Path

import casadi as ca

import glider_casadi as gc
from benchmarks.harness import Candidate, Settings, case, format_time, measure, project_only
from glider_casadi import parameters
from glider_casadi.trim.compile_cost import compile_seconds
from glider_casadi.trim.compiled import compile_function, compiler
from glider_casadi.trim.newton import BufferedFunction
from glider_casadi.vehicle_checks import check_layout

PER_NEW_P_TARGET = 20e-6  # [s] issue 30
CHANGED = ("wing.root_chord", "horizontal_tail.span", "mass.static_mass", "hull.length")


def _fresh_p(model, count: int = 4096):
    """Endless parameter vectors, each one entry of ``CHANGED`` off the model's own p, from a ring
    of ``count`` distinct ones built up front (so their making is not timed)."""
    index = [model.param_index(name) for name in CHANGED]
    ring = []
    for k in range(1, count + 1):
        p = model.p.copy()
        p[index[k % len(index)]] *= 1.0 + 1e-9 * k  # distinct bytes, valid values
        ring.append(p)
    return itertools.cycle(ring).__next__


@case
def per_new_p(settings: Settings) -> list[dict]:
    """``model.vehicle_at(p)`` for a new p of the same structure [s per new p]."""
    model = gc.build_model(gc.load_vehicle("utp-tapered"))
    fresh = _fresh_p(model)
    full = _fresh_p(model)

    def incremental():
        model.cache.pop("vehicle_at", None)  # never a cache hit: every call is a new p to it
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


# ----------------------------------------------------------------------------- compile cost per kernel
def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _per_call(run, seconds: float) -> float:
    """Median CPU time [s] of one call of ``run`` over 5 samples of about ``seconds`` each."""
    run()
    start, n = time.process_time(), 0
    while time.process_time() - start < seconds / 5:
        run()
        n += 1
    calls, samples = max(n * 5, 1), []
    for _ in range(5):
        start = time.process_time()
        for _ in range(calls):
            run()
        samples.append((time.process_time() - start) / calls)
    return statistics.median(samples)


def kernel_compile_row(preset: str, settings: Settings) -> dict:
    """Compile cost of the glide Newton kernel of ``preset`` in an empty kernel cache: kB of C,
    compiler CPU s (measured vs the cost model's estimate), interpreted and compiled call times at
    a real trim's arguments and the break-even call count C / (t_i - t_c)."""
    with tempfile.TemporaryDirectory(prefix="gc-compile-cost-") as tmp:
        previous = os.environ.get("GLIDER_CASADI_CACHE")
        os.environ["GLIDER_CASADI_CACHE"] = tmp
        try:
            model = gc.build_model(gc.load_vehicle(preset), compiled=False, reuse=False)
            gc.solve_steady_glide(model, flight_path_angle=math.radians(-25.0), speed=0.3)
            kernel = model.shared["trim"].kernel("glide", 4)
            function = kernel.function
            args = [a.copy() for a in kernel.single._state()[2]]  # the last trim's arguments
            folder = Path(tmp) / "c"
            folder.mkdir()
            generator = ca.CodeGenerator("kernel.c", {"with_header": False})
            generator.add(function)
            generator.generate(f"{folder}/")
            c_kb = (folder / "kernel.c").stat().st_size / 1e3
            estimate = compile_seconds(function)
            before = _child_cpu()
            compiled = compile_function(function)
            compile_cpu = _child_cpu() - before
        finally:
            if previous is None:
                os.environ.pop("GLIDER_CASADI_CACHE", None)
            else:
                os.environ["GLIDER_CASADI_CACHE"] = previous
    interpreted, native = BufferedFunction(function), BufferedFunction(compiled)
    budget = 0.2 if settings.quick else 1.0
    t_i = _per_call(lambda: interpreted(*args), budget)
    t_c = _per_call(lambda: native(*args), budget)
    break_even = compile_cpu / (t_i - t_c) if t_i > t_c else None
    note = (
        f"{c_kb:.0f} kB of C, {len(function.serialize()) / 1e3:.0f} kB serialized; compiler {compile_cpu:.2f} s CPU "
        f"(cost model {estimate:.2f} s); call {format_time(t_i)} interpreted, {format_time(t_c)} compiled "
        f"({t_i / t_c:.1f}x); break-even "
        + (f"{break_even:,.0f} calls" if break_even is not None else "never (compiled is not faster)")
    )
    row = project_only(f"compile glide kernel ({preset})", settings, compile_cpu, "process_time", note)
    row.update(c_kb=c_kb, compile_estimate_s=estimate, call_interpreted_s=t_i, call_compiled_s=t_c)
    row["break_even_calls"] = break_even
    return row


@case
def kernel_compile_cost(settings: Settings) -> list[dict]:
    """Generated C size, compile seconds and break-even call count per kernel (issue 30)."""
    if compiler() is None:
        print("  kernel_compile_cost: no C compiler, skipped")
        return []
    presets = ("slocum-like",) if settings.quick else ("slocum-like", "utp-tapered")
    return [kernel_compile_row(preset, settings) for preset in presets]
