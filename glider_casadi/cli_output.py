"""What the command line prints: vehicle summaries, JSON or tree output, and the silencing of
compiled libraries' own output while a command runs."""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
from typing import Any

import numpy as np

from glider_casadi.coefficient_report import derived_coefficients
from glider_casadi.dynamics import input_limits, input_names, mass_properties
from glider_casadi.geometry import hull_volume
from glider_casadi.io import dumps as strict_json
from glider_casadi.io import json_ready
from glider_casadi.vehicle_checks import vehicle_warnings
from glider_casadi.vehicles import load_vehicle


def vehicle_summary(name_or_path: str) -> dict[str, Any]:
    """Mass budget and every derived coefficient of a vehicle, as JSON-ready data."""
    vehicle = load_vehicle(name_or_path)
    neutral = mass_properties(vehicle, 0.0)
    envelope = float(hull_volume(vehicle.hull))
    displaced = float(neutral.displaced_volume)
    mass = {
        "total_mass_kg": float(neutral.mass),
        "static_mass_kg": vehicle.mass.static_mass,
        "movable_mass_kg": vehicle.mass.movable.mass if vehicle.mass.movable else 0.0,
        "cg_m": np.array(neutral.cg).ravel().tolist(),
        "buoyancy_center_m": list(vehicle.mass.buoyancy_center),
        "inertia_about_co_kg_m2": np.array(neutral.inertia).tolist(),
        "displaced_volume_m3": displaced,
        "hull_envelope_volume_m3": envelope,
        "envelope_minus_displaced_m3": envelope - displaced,
        "ballast_kind": vehicle.mass.ballast.kind,
        "net_buoyancy_range_kg": list(vehicle.mass.ballast.net_buoyancy_range),
    }
    units = {"net_buoyancy": "kg", "movable_mass_x": "m"}
    limits = {
        (f"{k}_{units[k]}" if k in units else f"{k}_deg"): (
            list(rng) if k in units else [round(math.degrees(v), 9) for v in rng]
        )
        for k, rng in input_limits(vehicle).items()
    }
    return json_ready(
        {
            "name": vehicle.name,
            "description": vehicle.description,
            "inputs": list(input_names(vehicle)),
            "input_limits": limits,
            "mass_budget": mass,
            "coefficients": derived_coefficients(vehicle),
            "warnings": vehicle_warnings(vehicle),
            # a steady-flight vehicle: these parts are placeholders, not the vehicle's
            **({"undeclared_placeholders": list(vehicle.undeclared)} if vehicle.undeclared else {}),
            "sources": dict(vehicle.sources),
        }
    )


def print_tree(data: Any, indent: int = 0) -> None:
    """Print nested JSON-ready data as an indented tree (matrices row by row, floats to 6 digits)."""
    pad = "  " * indent
    for key, value in data.items():
        if isinstance(value, dict):
            print(f"{pad}{key}:")
            print_tree(value, indent + 1)
        elif isinstance(value, list) and value and isinstance(value[0], list):
            print(f"{pad}{key}:")
            for row in value:
                print(f"{pad}  [" + ", ".join(f"{v:10.4g}" for v in row) + "]")
        elif isinstance(value, float):
            print(f"{pad}{key}: {value:.6g}")
        else:
            print(f"{pad}{key}: {value}")


def print_json_or_table(data: dict, as_json: bool) -> None:
    """Print ``data`` as strict JSON or as a tree."""
    if as_json:
        print(strict_json(data))
    else:
        print_tree(json_ready(data))


@contextlib.contextmanager
def native_output_silenced():
    """Discard what compiled libraries (CasADi, IPOPT) write to the process's stdout and stderr
    while a command runs, so the CLI prints only its own output and at most one error line;
    Python's own sys.stdout and sys.stderr keep writing to the terminal."""
    try:
        real = sys.stdout.fileno() == 1 and sys.stderr.fileno() == 2
    except (OSError, ValueError, AttributeError):  # Python-level streams (captured, embedded)
        real = False
    if not real:  # embedded or captured: libraries write through Python's stderr, hold it back
        stderr = sys.stderr
        sys.stderr = io.StringIO()
        try:
            yield
        finally:
            sys.stderr = stderr
        return
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    devnull = os.open(os.devnull, os.O_WRONLY)
    streams = (sys.stdout, sys.stderr)
    try:
        sys.stdout = os.fdopen(os.dup(saved[1]), "w", buffering=1)
        sys.stderr = os.fdopen(os.dup(saved[2]), "w", buffering=1)
        for fd in (1, 2):
            os.dup2(devnull, fd)
        yield
    finally:
        replaced = (sys.stdout, sys.stderr)
        sys.stdout, sys.stderr = streams
        for fd, copy in saved.items():  # restore the descriptors first, whatever happens next
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)
        for stream in replaced:
            with contextlib.suppress(OSError, ValueError):
                stream.flush()
            with contextlib.suppress(OSError, ValueError):
                stream.close()


def metrics_table(as_json: bool) -> int:
    """Print the metric registry (``glider-casadi metrics``): name, unit, smooth (usable by the
    optimiser), the motions it is defined for and its description; returns the exit status."""
    from glider_casadi.design.metrics import get_metric, metric_names

    rows: list[dict[str, Any]] = []
    for name in metric_names():
        metric = get_metric(name)
        rows.append(
            {
                "name": name,
                "unit": metric.unit,
                "smooth": metric.smooth,
                "kinds": list(metric.kinds),
                "description": metric.description,
            }
        )
    if as_json:
        print(strict_json({"metrics": rows, "patterns": ["lqr_gain[INPUT,STATE]"]}))
        return 0
    width = max(len(str(row["name"])) for row in rows)
    units = max(len(str(row["unit"])) for row in rows)
    for row in rows:
        flag = "smooth" if row["smooth"] else "numeric"
        unit = f"[{row['unit']}]"
        print(f"{row['name']:{width}s}  {unit:{units + 2}s}  {flag:7s}  {row['description']}")
    print(f"{'lqr_gain[INPUT,STATE]':{width}s}  pattern: LQR gain from STATE to INPUT (glides)")
    return 0
