"""Every written study result carries its provenance (package version, git commit, date,
command): the results.json key and the report's closing line, read back from the shared quick
runs and from io.write_report itself."""

from __future__ import annotations

import json

import pytest

import glider_casadi as gc
from glider_casadi import io
from glider_casadi.vehicles import dumps_vehicle

KEYS = ("glider_casadi_version", "git_commit", "date_created", "command")


def test_a_report_closes_with_its_provenance(tmp_path):
    vehicle = gc.load_vehicle("utp-tapered")
    path = io.write_report(tmp_path / "report.md", ["# A report", "", "a line"], vehicle=vehicle)
    last = path.read_text().splitlines()[-1]
    assert last.startswith("*Provenance: ") and gc.__version__ in last
    assert "vehicle utp-tapered" in last and f"vehicle_sha256 {io.vehicle_hash(dumps_vehicle(vehicle))}" in last


@pytest.mark.slow
@pytest.mark.xdist_group("paper-quick")
def test_the_paper_study_outputs_carry_their_provenance(paper_quick):
    folder, results = paper_quick
    record = json.loads((folder / "results.json").read_text())["provenance"]
    assert set(KEYS) <= set(record) and record["glider_casadi_version"] == gc.__version__
    assert "reproduce-paper" in record["command"]
    last = (folder / "report.md").read_text().splitlines()[-1]
    assert last.startswith("*Provenance: ") and record["git_commit"] in last
