"""Pages generated from the code at build time (called by ``conf.py``), so they cannot drift:

- ``vehicle-file.md``: every table and key of a vehicle TOML file, from the Vehicle dataclasses
  (type, default, SI unit from the model's unit table, the class docstring);
- ``cli.md``: every command and option, from ``glider_casadi.cli.build_parser()``;
- ``metrics.md``: the metric registry (name, unit, description, motions);
- ``benchmarks.md``: the table of ``docs/benchmarks.json``, written by
  ``python -m benchmarks --json docs/benchmarks.json`` (absent: the page says how to make it).
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import math
import os
import typing
from pathlib import Path

DOCS = Path(__file__).resolve().parent

# TOML table -> (dataclass, prefix of the dotted parameter names)
_TABLES = (
    ("(top level)", "Vehicle", ""),
    ("[hull]", "Hull", "hull."),
    ("[wing], [horizontal_tail], [vertical_tail]", "LiftingSurface", "wing."),
    ("[mass]", "MassBudget", "mass."),
    ("[mass.movable]", "MovableMass", "mass.movable."),
    ("[mass.ballast]", "Ballast", "mass.ballast."),
    ("[coefficients] (K form)", "KCoefficients", "coefficients."),
    ("[coefficients] (dimensionless form)", "FlightCoefficients", "coefficients."),
    ("[buoyancy]", "Buoyancy", "buoyancy."),
)


def _write(path: Path, text: str) -> None:
    """Write only when changed (Sphinx then rebuilds only what changed)."""
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def _type_name(annotation) -> str:
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
    return str(text).replace("typing.", "").replace("|", "or")


def _default(field: dataclasses.Field) -> str:
    if field.default is not dataclasses.MISSING:
        value = field.default
    elif field.default_factory is not dataclasses.MISSING:
        value = field.default_factory()
    else:
        return "required"
    if isinstance(value, float) and field.name.endswith(("angle", "deflection", "sweep", "attack")) and value:
        return f"{value:.6g} rad ({math.degrees(value):.4g} deg)"
    if isinstance(value, float):
        return f"{value:.6g}"
    if value is None:
        return "none (table absent)"
    if value == ():
        return "empty"
    return f"`{value!r}`"


def _units() -> dict[str, str]:
    """SI units of every parameter-vector entry, from models of the presets (one of each kind)."""
    from glider_casadi import build_model, load_vehicle

    units: dict[str, str] = {}
    for preset in ("utp-tapered", "slocum-like", "slocum-gliderflight"):
        model = build_model(load_vehicle(preset))
        units.update(model.units.parameter)
    return units


def _unit_of(units: dict[str, str], dotted: str) -> str:
    for key in (dotted, f"{dotted}[0]", f"{dotted}[0][0]"):
        if key in units:
            return units[key]
    return ""


def vehicle_reference() -> str:
    from glider_casadi import vehicle as vmod

    units = _units()
    lines = [
        "# Vehicle file reference",
        "",
        "Generated from the dataclasses of `glider_casadi.vehicle` (a field added there appears here).",
        "A vehicle file is TOML; every value is SI. Angles are given in degrees under a key ending in",
        "`_deg` (`sweep_deg = 10`) or in radians under `_rad`; the writer picks the form that round-trips",
        "exactly. Units below are those of the parameter vector `p` (`model.units.parameter`); a key",
        "without a unit is a string, flag or structural choice, not an entry of `p`. `[sources]` maps",
        "a dotted key to its provenance (`paper: ...`, `derived: ...`, `assumed: ...`) and",
        "`[rate_limits]` maps an input to its largest rate (SI per second, or `<angle input>_deg` in",
        "deg/s). See the presets in `glider_casadi/vehicles/*.toml` for complete files.",
        "",
    ]
    for table, class_name, prefix in _TABLES:
        cls = getattr(vmod, class_name)
        hints = typing.get_type_hints(cls)
        doc = inspect.cleandoc(cls.__doc__ or "")
        lines += [f"## {table}", "", f"`glider_casadi.vehicle.{class_name}`.", ""]
        lines += [" ".join(paragraph.split()) + "\n" for paragraph in doc.split("\n\n")]
        lines += ["| key | type | default | unit |", "|---|---|---|---|"]
        for field in dataclasses.fields(cls):
            if field.name in ("sources", "rate_limits"):
                continue
            annotation = hints.get(field.name, field.type)
            if (
                dataclasses.is_dataclass(annotation)
                or "Coefficients" in str(annotation)
                or field.name
                in (
                    "hull",
                    "wing",
                    "horizontal_tail",
                    "vertical_tail",
                    "mass",
                    "movable",
                    "ballast",
                    "buoyancy",
                    "coefficients",
                )
            ):
                lines.append(f"| `{field.name}` | table | {_default(field)} | - |")
                continue
            unit = _unit_of(units, f"{prefix}{field.name}")
            lines.append(f"| `{field.name}` | {_type_name(annotation)} | {_default(field)} | {unit or '-'} |")
        lines.append("")
    return "\n".join(lines)


def _subcommands(parser: argparse.ArgumentParser):
    for action in parser._actions:  # argparse has no public accessor for sub-parsers
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help for choice in action._choices_actions}
            for name, sub in action.choices.items():
                yield name, helps.get(name), sub


def cli_reference() -> str:
    from glider_casadi.cli import build_parser

    os.environ["COLUMNS"] = "100"  # stable wrapping of argparse's help
    parser = build_parser()
    lines = [
        "# Command-line reference",
        "",
        "Generated from `glider_casadi.cli.build_parser()`. `glider-casadi` and `python -m glider_casadi`",
        "are the same command. Angles on the command line are in degrees; JSON and NetCDF outputs are SI.",
        "",
        "```text",
        parser.format_help().rstrip(),
        "```",
        "",
    ]

    def walk(prefix: str, p: argparse.ArgumentParser, level: int):
        for name, summary, sub in _subcommands(p):
            lines.extend([f"{'#' * level} `{prefix} {name}`", ""])
            if summary:
                lines.extend([summary, ""])
            lines.extend(["```text", sub.format_help().rstrip(), "```", ""])
            walk(f"{prefix} {name}", sub, level + 1)

    walk("glider-casadi", parser, 2)
    return "\n".join(lines)


def metrics_reference() -> str:
    from glider_casadi.design.metrics import get_metric, metric_names

    lines = [
        "# Metric registry",
        "",
        "Generated from `gc.metric_names()`: the one registry that sweeps, the optimiser, reports and",
        "the CLI (`glider-casadi metrics`) use. *Smooth* metrics are CasADi expressions of the trim and",
        "`p` (usable as optimisation objectives and constraints); the others are evaluated numerically.",
        "The pattern metric `lqr_gain[INPUT,STATE]` is built on request.",
        "",
        "| name | unit | smooth | motions | description |",
        "|---|---|---|---|---|",
    ]
    for name in metric_names():
        metric = get_metric(name)
        description = metric.description.replace("|", "\\|")
        lines.append(
            f"| `{name}` | {metric.unit} | {'yes' if metric.smooth else 'no'} | {', '.join(metric.kinds)} | "
            f"{description} |"
        )
    return "\n".join(lines) + "\n"


def benchmarks_page(source: Path) -> str:
    lines = [
        "# Benchmarks: generated table",
        "",
        "The table below is generated from `docs/benchmarks.json`, which the command",
        "",
        "    python -m benchmarks --json docs/benchmarks.json",
        "",
        "writes (a full run takes several minutes of CPU: run it on an idle machine and commit the",
        "file). See [Benchmarks](../benchmarks.md) for the method and the last full run's analysis.",
        "",
    ]
    if not source.exists():
        lines += [
            "```{note}",
            "`docs/benchmarks.json` is not in this checkout yet: run the command above to fill this page.",
            "```",
            "",
        ]
        return "\n".join(lines)
    import sys

    sys.path.insert(0, str(DOCS.parent))
    from benchmarks import harness

    report = json.loads(source.read_text())
    run, machine = report.get("run", {}), report.get("machine", {})
    lines += [
        f"Run: {run.get('mode', '?')} mode, {run.get('date', '?')}, {run.get('repeats', '?')} samples per case, "
        f"{run.get('duration_s', float('nan')):.0f} s; timer: {run.get('timer', '?')}.",
        "",
        "Machine: " + ", ".join(f"{key} {value}" for key, value in machine.items()) + ".",
        "",
        harness.markdown_table(report["cases"]),
        "",
    ]
    failed = run.get("failed_cases") or []
    if failed:
        lines += ["Failed cases: " + "; ".join(f"{f['case']}: {f['error']}" for f in failed), ""]
    return "\n".join(lines)


def generate_all(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    _write(out / "vehicle-file.md", vehicle_reference())
    _write(out / "cli.md", cli_reference())
    _write(out / "metrics.md", metrics_reference())
    _write(out / "benchmarks-table.md", benchmarks_page(DOCS / "benchmarks.json"))
