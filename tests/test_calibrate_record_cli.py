"""``glider-casadi calibrate-study --vehicle --format --fit --per``: the report states the model form,
the fitted values with standard errors in the source's units and the RMS per dive.

Truths: the generating parameters of the synthetic basestation record (tests/basestation_reference.py
via test_grouped_calibration._record); gliderflight's published RMS on the shared Slocum record.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_grouped_calibration import BIASES, TRUE, _record

from glider_casadi.cli import main

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "slocum-baltic-2016" / "slocum_flight.csv"


def test_calibrate_study_on_a_seaglider_record(tmp_path, capsys):
    data, _ = _record()
    data["dive"].attrs["units"] = "1"
    for name, unit in (
        ("pitch", "rad"),
        ("buoyancy_drive", "cc"),
        ("density", "kg/m^3"),
        ("pressure", "Pa"),
        ("temperature", "degC"),
        ("vertical_speed", "m/s"),
    ):
        data[name].attrs["units"] = unit
    data["time"].attrs["units"] = "s"
    path = tmp_path / "record.nc"
    data.to_netcdf(path)
    out = tmp_path / "out"
    code = main(
        [
            "calibrate-study",
            "--data",
            str(path),
            "--format",
            "netcdf",
            "--vehicle",
            "seaglider-basestation",
            "--fit",
            "coefficients.C_L,coefficients.C_D0",
            "--per",
            "vbd_bias=dive",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "coefficients.C_L = " in printed and "1/deg" in printed
    results = json.loads((out / "results.json").read_text())
    rows = {r["parameter"]: r for r in results["parameters"]}
    assert rows["coefficients.C_L"]["source_name"] == "sg_cal hd_a" and rows["coefficients.C_L"]["unit"] == "1/deg"
    assert rows["coefficients.C_L"]["value"] == pytest.approx(
        TRUE["hd_a"], abs=3 * rows["coefficients.C_L"]["standard_error"]
    )
    assert rows["vbd_bias[dive 3]"]["unit"] == "cc"
    assert rows["vbd_bias[dive 3]"]["value"] == pytest.approx(
        BIASES[2], abs=3 * rows["vbd_bias[dive 3]"]["standard_error"]
    )
    assert sorted(results["rms_by_dive_m_s"]) == ["1", "2", "3", "4", "5", "6"]
    report = (out / "report.md").read_text()
    assert "Model form: D = q S (C_D0 (q/q_ref)^s + C_D a^2)" in report and "RMS per dive" in report
    assert "| vbd_bias[dive 6] |" in report
    assert main(["calibrate-study", "--data", str(path), "--per", "vbd_bias", "--out", str(out)]) == 2


def test_calibrate_study_generic_path_keeps_the_slocum_result(tmp_path, capsys):
    if not DATA.exists():
        pytest.skip(f"the shared flight record is absent ({DATA}); it lives in ../shared/data")
    out = tmp_path / "slocum"
    code = main(
        [
            "calibrate-study",
            "--data",
            str(DATA),
            "--vehicle",
            "slocum-gliderflight",
            "--fit",
            "coefficients.C_D0,mass.static_mass",
            "--pressure-range",
            "10,35",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    assert results["samples"] == 6280 and results["rms_m_s"] <= 0.03924
    assert results["time_s"] <= 1.0 * 3  # gliderflight's ~1 s (CPU time; the host is shared and noisy)
    assert results["identifiable"]
