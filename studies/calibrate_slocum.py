"""Calibration of the Slocum steady-flight model on the shared Baltic record (gliderflight's example).

Fits C_D0 and the glider mass to the vertical speed from the pressure record on the samples
between 10 and 35 dbar, with the ``slocum-gliderflight`` preset, exactly as gliderflight's
documented example does (same model, same vertical-speed filter, same mask), and runs
gliderflight itself beside it when it is installed (the ``benchmark`` extra).

Run ``main(out_dir, quick, data=PATH)``; writes ``results.json``, ``results.nc`` (per-sample
series on the record's time axis), ``report.md`` and three figures.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from glider_casadi import io, plotting
from glider_casadi.calibration import calibrate, load_flight_data
from glider_casadi.dynamics import build_model
from glider_casadi.errors import CalibrationError
from glider_casadi.vehicles import load_vehicle

if TYPE_CHECKING:
    import xarray as xr

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "slocum-baltic-2016" / "slocum_flight.csv"
VEHICLE = "slocum-gliderflight"
FIT = ("coefficients.C_D0", "mass.static_mass")
PRESSURE_RANGE_DBAR = (10.0, 35.0)
REFERENCE_DENSITY = 1004.0  # [kg/m^3] pressure -> depth, gliderflight's rho0
GLIDERFLIGHT_README = {"C_d0": 0.14962, "m_g_kg": 70.1028, "rms_m_s": 0.0392, "samples": 6280, "time_s": 1.0}


def run_gliderflight(data: xr.Dataset, mask: np.ndarray) -> dict[str, Any] | None:
    """gliderflight's steady-state calibration on the same record and mask (None when absent)."""
    try:
        import gliderflight
    except ImportError:
        return None
    t, pressure_bar = data["time"].values, data["pressure"].values / 1e5
    began = time.process_time()
    gm = gliderflight.SteadyStateCalibrate(rho0=REFERENCE_DENSITY)
    gm.define(
        ah=3.8,
        Omega=math.radians(43),
        AR=7,
        Cd1=10.5,
        S=0.1,
        aw=3.7343,
        epsilon=5e-10,
        Cd0=0.15,
        mg=70,
        Vg=70 / REFERENCE_DENSITY,
    )
    gm.set_input_data(t, pressure_bar, data["pitch"].values, data["buoyancy_drive"].values, data["density"].values)
    gm.set_mask(~mask)  # gliderflight masks out where True
    fitted = gm.calibrate("Cd0", "mg")
    elapsed = time.process_time() - began
    gm.define(**fitted)
    result = gm.solve()
    error = (result.w - gm.input_data["dhdt"])[mask]
    return {
        "C_d0": float(fitted["Cd0"]),
        "m_g_kg": float(fitted["mg"]),
        "rms_m_s": float(np.sqrt(np.mean(error**2))),
        "samples": int(mask.sum()),
        "time_s": elapsed,
        "version": getattr(gliderflight, "__version__", ""),
    }


def run_study(data_path: str | Path = DEFAULT_DATA, quick: bool = False) -> dict[str, Any]:
    data = load_flight_data(data_path, reference_density=REFERENCE_DENSITY)
    model = build_model(load_vehicle(VEHICLE))
    dbar = data["pressure"].values / 1e4
    mask = (dbar >= PRESSURE_RANGE_DBAR[0]) & (dbar <= PRESSURE_RANGE_DBAR[1])
    first = calibrate(model, data, fit=FIT, targets={"vertical_speed": 1.0}, mask=mask)  # builds the kernels
    fit = calibrate(model, data, fit=FIT, targets={"vertical_speed": 1.0}, mask=mask)
    if not fit.status.startswith("converged"):
        raise CalibrationError(f"the calibration on {data_path} did not converge: {fit.status}")
    movable = model.value("mass.movable.mass")
    ours = {
        "C_d0": fit.values["coefficients.C_D0"],
        "m_g_kg": fit.values["mass.static_mass"] + movable,
        "rms_m_s": fit.rms["vertical_speed"],
        "samples": fit.n_samples,
        "time_s": fit.time_s,
        "first_call_time_s": first.time_s,
    }
    reference = None if quick else run_gliderflight(data, mask)
    return {
        "setup": {
            "data": str(data_path),
            "vehicle": VEHICLE,
            "fit": FIT,
            "pressure_range_dbar": PRESSURE_RANGE_DBAR,
            "reference_density_kg_m3": REFERENCE_DENSITY,
            "vertical_speed_filter": data["vertical_speed"].attrs.get("filter", ""),
            "samples_in_record": int(data.sizes["time"]),
            "samples_in_mask": int(mask.sum()),
        },
        "glider_casadi": ours,
        "calibration": fit.to_json(),
        "gliderflight": reference,
        "gliderflight_readme": GLIDERFLIGHT_README,
        "_fit": fit,
        "_data": data,
        "_mask": mask,
    }


def write_series(results: dict[str, Any], path: Path) -> None:
    """results.nc: the modelled series on the record's time axis (time in s)."""
    ds = results["_fit"].modelled
    keep = [
        "speed_through_water",
        "vertical_speed",
        "angle_of_attack",
        "flight_path_angle",
        "net_buoyancy",
        "feasible",
        "used",
        "residual_vertical_speed",
    ]
    out = ds[keep].copy()
    out["measured_vertical_speed"] = results["_data"]["vertical_speed"]
    out["feasible"] = out["feasible"].astype("int8")
    out["used"] = out["used"].astype("int8")
    units = {
        "speed_through_water": "m/s",
        "vertical_speed": "m/s (positive up)",
        "angle_of_attack": "rad",
        "flight_path_angle": "rad",
        "net_buoyancy": "kg",
        "residual_vertical_speed": "m/s",
        "measured_vertical_speed": "m/s (positive up)",
        "feasible": "1 = steady glide exists",
        "used": "1 = in the mask and feasible",
    }
    for name, unit in units.items():
        out[name].attrs["units"] = unit
    out["time"].attrs["units"] = "s (unix)"
    out.attrs.update({"vehicle": VEHICLE, "fit": ", ".join(f"{k}={v:.6g}" for k, v in results["_fit"].values.items())})
    out.to_netcdf(path)


def _figure(path: Path, size, draw, xlabel: str, ylabel: str) -> None:
    """One figure: ``draw(ax)``, labels, grid, saved as PNG."""
    plt = plotting.plt
    fig, ax = plt.subplots(figsize=size)
    draw(ax)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    plotting.save_figure(fig, path)


def plot(results: dict[str, Any], out: Path) -> None:
    fit, data = results["_fit"], results["_data"]
    t = (data["time"].values - data["time"].values[0]) / 3600
    ds = fit.modelled

    def vertical_speed(ax):
        ax.plot(t, data["vertical_speed"].values, lw=0.5, color="0.6", label="measured (from pressure)")
        ax.plot(t, ds["vertical_speed"].values, lw=0.8, label="modelled (steady flight, fitted)")
        ax.set_ylim(-0.4, 0.4)
        ax.legend(fontsize=8)

    res = ds["residual_vertical_speed"].values
    _figure(out / "vertical_speed.png", (8.0, 3.8), vertical_speed, "time [h]", "vertical speed [m/s]")
    _figure(
        out / "residual_histogram.png",
        (5.0, 3.6),
        lambda ax: ax.hist(res[np.isfinite(res)], bins=80),
        "modelled - measured vertical speed [m/s]",
        "samples",
    )
    _figure(
        out / "angle_of_attack.png",
        (8.0, 3.4),
        lambda ax: ax.plot(t, np.degrees(ds["angle_of_attack"].values), lw=0.8),
        "time [h]",
        "angle of attack [deg]",
    )


def write_report(results: dict[str, Any], out: Path) -> None:
    s, ours, ref, cal = results["setup"], results["glider_casadi"], results["gliderflight"], results["calibration"]
    readme = results["gliderflight_readme"]
    lines = [
        "# Calibration of the Slocum steady-flight model on the Baltic record",
        "",
        f"Data: `{s['data']}` ({s['samples_in_record']} samples); fit {', '.join(s['fit'])} to the vertical speed "
        f"({s['vertical_speed_filter']}) on the {s['samples_in_mask']} samples between "
        f"{s['pressure_range_dbar'][0]:g} and {s['pressure_range_dbar'][1]:g} dbar; vehicle `{s['vehicle']}` "
        "(gliderflight's steady model: its lift, drag and buoyancy with compressibility).",
        "",
        "| | C_d0 | m_g [kg] | RMS vertical speed [m/s] | samples | CPU time [s] |",
        "|---|---|---|---|---|---|",
        f"| glider_casadi | {ours['C_d0']:.5f} | {ours['m_g_kg']:.4f} | {ours['rms_m_s']:.5f} | {ours['samples']} | "
        f"{ours['time_s']:.2f} (first call, building the kernels: {ours['first_call_time_s']:.2f}) |",
    ]
    if ref is not None:
        lines.append(
            f"| gliderflight {ref['version']} (run here, same mask) | {ref['C_d0']:.5f} | {ref['m_g_kg']:.4f} | "
            f"{ref['rms_m_s']:.5f} | {ref['samples']} | {ref['time_s']:.2f} |"
        )
    lines.append(
        f"| gliderflight (data README) | {readme['C_d0']:.5f} | {readme['m_g_kg']:.4f} | {readme['rms_m_s']:.4f} | "
        f"{readme['samples']} | about {readme['time_s']:.0f} |"
    )
    se = cal["standard_errors"]
    lines += [
        "",
        f"Standard errors: C_D0 {se['coefficients.C_D0']:.2g}, mass {se['mass.static_mass']:.2g} kg; "
        f"correlation {cal['correlation'][0][1]:+.3f}; correlation-matrix condition number "
        f"{cal['condition_number']:.3g}; "
        f"identifiable: {cal['identifiable']}. Status: {cal['status']}, {cal['iterations']} iterations.",
        "",
        "Exact derivatives (implicit differentiation of every sample's steady glide) and Levenberg-Marquardt "
        "replace gliderflight's Nelder-Mead; the model and the vertical-speed filter are the same. "
        + (
            f"Differences to gliderflight run here: C_d0 {ours['C_d0'] - ref['C_d0']:+.2g}, m_g "
            f"{ours['m_g_kg'] - ref['m_g_kg']:+.2g} kg, RMS {ours['rms_m_s'] - ref['rms_m_s']:+.2g} m/s "
            "(gliderflight solves for the angle of attack on a table, we solve each sample's glide exactly)."
            if ref is not None
            else "gliderflight was not run (quick mode)."
        ),
        "",
        "![vertical speed](vertical_speed.png)",
        "",
        "![residuals](residual_histogram.png)",
        "",
        "![angle of attack](angle_of_attack.png)",
    ]
    io.write_report(out / "report.md", lines)


def main(
    out_dir: str | Path = "results/calibrate_slocum", quick: bool = False, data: str | Path = DEFAULT_DATA
) -> dict[str, Any] | None:
    data_path = Path(data)
    if not data_path.exists():
        print(
            f"skipped: the flight record {data_path} is not there (it lives in ../shared/data; pass --data PATH)",
            file=sys.stderr,
        )
        return None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = run_study(data_path, quick)
    public = {k: v for k, v in results.items() if not k.startswith("_")}
    (out / "results.json").write_text(io.dumps({**public, "provenance": io.provenance()}) + "\n")
    write_series(results, out / "results.nc")
    plot(results, out)
    write_report(public, out)
    print(f"wrote {out / 'report.md'}, results.json, results.nc and 3 figures", file=sys.stderr)
    return public


if __name__ == "__main__":  # pragma: no cover
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default=str(DEFAULT_DATA), help="the flight record (CSV or NetCDF)")
    parser.add_argument("--out", default="results/calibrate_slocum", help="output directory")
    parser.add_argument("--quick", action="store_true", help="skip running gliderflight")
    args = parser.parse_args()
    try:
        main(args.out, args.quick, data=args.data)
    except CalibrationError as exc:
        sys.exit(f"calibrate-study: {exc}")
