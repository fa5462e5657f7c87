"""Calibration of any vehicle's steady-flight model on a flight record (``glider-casadi
calibrate-study --vehicle V --format F --fit A,B --per vbd_bias=dive``).

Loads the record (:func:`glider_casadi.load_flight_data`; a Seaglider record's sg_cal_* constants
start the fit), fits the named parameters (some per dive, profile or segment) to the vertical
speed, and writes ``results.json`` and ``report.md``: the model form, the fitted values with
standard errors in the source's own units (per degree, cc, 1/dbar, as the vehicle file and the
basestation state them), the identifiability verdict and the RMS per dive.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from glider_casadi import io
from glider_casadi.calibration import calibrate, load_flight_data
from glider_casadi.calibration.data import RECORD_DENSITY_FORMATS
from glider_casadi.calibration.readers import SG_CAL_TO_P, record_parameters
from glider_casadi.dynamics import build_model
from glider_casadi.errors import CalibrationError
from glider_casadi.vehicle import FlightCoefficients
from glider_casadi.vehicles import load_vehicle

SOURCE_NAMES = {target: f"sg_cal {name}" for name, (target, _) in SG_CAL_TO_P.items()}
SOURCE_NAMES["vbd_bias"] = "sg_cal vbdbias"  # the start of the fit (calibrate reads the record's vbd_bias)


def source_unit(model, name: str) -> tuple[str, float]:
    """The unit a parameter's source states it in, and the factor from the SI value to it."""
    c = model.vehicle.coefficients
    angle = c.angle_unit if isinstance(c, FlightCoefficients) else "rad"
    if name == "coefficients.C_L":
        return f"1/{angle}", 1.0
    if name == "coefficients.C_D":
        return f"1/{angle}^2", 1.0
    if name == "coefficients.C_D0":
        if isinstance(c, FlightCoefficients) and c.drag_scaling == "dynamic-pressure" and c.drag_reference == 1.0:
            return "Pa^(-s) (q in Pa)", 1.0
        return "-", 1.0
    table = {
        "buoyancy.hull_volume": ("cc", 1e6),
        "buoyancy.compressibility": ("1/dbar", 1e4),
        "buoyancy.thermal_expansion": ("1/K", 1.0),
        "buoyancy.reference_temperature": ("deg C", 1.0),
        "vbd_bias": ("cc", 1.0),
        "coefficients.drag_exponent": ("-", 1.0),
        "coefficients.reference_density": ("kg/m^3", 1.0),
    }
    if name in table:
        return table[name]
    if name.startswith("mass."):
        return "kg", 1.0
    return "SI", 1.0


def run(
    data: str | Path | list,
    vehicle: str,
    fit: tuple[str, ...],
    per: dict[str, str] | None = None,
    fmt: str | None = None,
    pressure_range_dbar: tuple[float, float] | None = None,
) -> dict[str, Any]:
    model = build_model(load_vehicle(vehicle))
    rho_ref = model.value("water_density")
    # Seaglider and OG1 records: the vertical speed in their own in-situ density; others at the model's
    ds = load_flight_data(data, format=fmt)
    if ds.attrs["format"] not in RECORD_DENSITY_FORMATS:
        ds = load_flight_data(data, format=fmt, reference_density=rho_ref)
    p = record_parameters(model, ds)
    mask = None
    if pressure_range_dbar is not None:
        dbar = ds["pressure"].values / 1e4
        mask = (dbar >= pressure_range_dbar[0]) & (dbar <= pressure_range_dbar[1])
    result = calibrate(model, ds, fit=fit, per=per or {}, mask=mask, p=p)
    rows = []
    for column in result.columns:
        name = column.split("[")[0]
        unit, factor = source_unit(model, name)
        rows.append(
            {
                "parameter": column,
                "source_name": SOURCE_NAMES.get(name, ""),
                "value": result.values[column] * factor,
                "standard_error": result.standard_errors[column] * factor,
                "initial": result.initial[column] * factor,
                "unit": unit,
            }
        )
    return {
        "setup": {
            "data": str(data),
            "vehicle": vehicle,
            "format": ds.attrs.get("format", ""),
            "fit": list(fit),
            "per": per or {},
            "pressure_range_dbar": pressure_range_dbar,
            "samples_in_record": int(ds.sizes["time"]),
            "vertical_speed_filter": ds["vertical_speed"].attrs.get("filter", "from the file"),
        },
        "form": result.form,
        "parameters": rows,
        "rms_m_s": result.rms["vertical_speed"],
        "rms_by_dive_m_s": {str(k): v for k, v in result.rms_by_dive.get("vertical_speed", {}).items()},
        "samples": result.n_samples,
        "identifiable": result.identifiable,
        "warnings": list(result.warnings),
        "status": result.status,
        "condition_number": result.condition_number,
        "time_s": result.time_s,
    }


def write_report(results: dict[str, Any], out: Path) -> None:
    s = results["setup"]
    lines = [
        f"# Steady-flight calibration of `{s['vehicle']}`",
        "",
        f"Data: `{s['data']}` ({s['format']}, {s['samples_in_record']} samples; vertical speed "
        f"{s['vertical_speed_filter']}). Fit {', '.join(s['fit'])}"
        + (f", per group: {', '.join(f'{k} per {v}' for k, v in s['per'].items())}" if s["per"] else "")
        + (
            f"; samples between {s['pressure_range_dbar'][0]:g} and {s['pressure_range_dbar'][1]:g} dbar"
            if s["pressure_range_dbar"]
            else ""
        )
        + f". {results['samples']} samples used.",
        "",
        f"Model form: {results['form']}.",
        "",
        "| parameter | source name | value | standard error | start | unit |",
        "|---|---|---|---|---|---|",
    ]
    for r in results["parameters"]:
        lines.append(
            f"| {r['parameter']} | {r['source_name']} | {r['value']:.6g} | {r['standard_error']:.3g} | "
            f"{r['initial']:.6g} | {r['unit']} |"
        )
    lines += [
        "",
        f"RMS vertical speed {results['rms_m_s']:.5f} m/s. Identifiable: {results['identifiable']}"
        + (f" ({'; '.join(results['warnings'])})" if results["warnings"] else "")
        + f"; correlation-matrix condition number {results['condition_number']:.3g}; status {results['status']}; "
        f"{results['time_s']:.2f} s CPU.",
        "",
        "RMS per dive:",
        "",
        "| dive | RMS vertical speed [m/s] |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v:.5f} |" for k, v in results["rms_by_dive_m_s"].items()]
    io.write_report(out / "report.md", lines)


def main(out_dir: str | Path, data, vehicle: str, fit, per=None, fmt=None, pressure_range_dbar=None) -> dict[str, Any]:
    if not fit:
        raise CalibrationError("--fit must name at least one parameter")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = run(data, vehicle, tuple(fit), per, fmt, pressure_range_dbar)
    (out / "results.json").write_text(io.dumps({**results, "provenance": io.provenance()}) + "\n")
    write_report(results, out)
    return results


def cli_main(args, default_data) -> int:
    """``glider-casadi calibrate-study`` with --vehicle / --format / --fit / --per / --pressure-range."""

    per = {}
    for item in ",".join(args.per or []).split(","):
        if item.strip():
            name, sep, kind = item.partition("=")
            if not sep:
                raise CalibrationError(f"--per takes NAME=dive|profile|segment, got {item!r}")
            per[name.strip()] = kind.strip()
    fit = tuple(n.strip() for n in (args.fit or "coefficients.C_D0,mass.static_mass").split(",") if n.strip())
    limits = None
    if args.pressure_range is not None:
        try:
            lo, hi = (float(v) for v in args.pressure_range.split(","))
        except ValueError:
            raise CalibrationError(f"--pressure-range takes MIN,MAX [dbar], got {args.pressure_range!r}") from None
        limits = (lo, hi)
    data = args.data if args.data is not None else str(default_data)
    results = main(
        args.out, data, args.vehicle or "slocum-gliderflight", fit, per, args.format, pressure_range_dbar=limits
    )
    values = ", ".join(
        f"{r['parameter']} = {r['value']:.6g} +- {r['standard_error']:.2g} {r['unit']}"
        for r in results["parameters"][:6]
    )
    more = len(results["parameters"]) - 6
    print(
        f"{values}{f' (+{more} more)' if more > 0 else ''}; RMS vertical speed {results['rms_m_s']:.5f} m/s on "
        f"{results['samples']} samples, {results['time_s']:.2f} s; wrote {args.out}/report.md"
    )
    return 0


__all__ = ["cli_main", "main", "run", "source_unit"]
