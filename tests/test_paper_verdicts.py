"""The paper study's verdict maps (studies/paper_verdicts.py): the dataset the quick study writes,
its agreement with the study's own single-point trims, and the comparison and band helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from glider_casadi.geometry import exposed_area, planform_area
from glider_casadi.vehicles import load_vehicle
from studies import paper_verdicts as pv
from studies.paper_claims import GLIDERS, OPERATING_GAMMA, wing_of


@pytest.fixture(scope="module")
def vehicles():
    return {k: load_vehicle(n) for k, n in GLIDERS.items()}


@pytest.mark.slow
@pytest.mark.xdist_group("paper-quick")
def test_quick_study_writes_the_verdict_maps(paper_quick):
    """verdicts.nc holds every claim over (member, comparison, flight-path angle[, roll]); its
    headline point (-25 deg, baseline, paper comparison) equals the study's own trims at the
    operating point (results.json: claim_values and trims, solved directly, not through the sweep)."""
    out, results = paper_quick
    ds = xr.open_dataset(out / "verdicts.nc")
    assert list(ds.comparison.values) == list(pv.COMPARISONS)
    assert ds.member.size == len(results["verdict_maps"]["members"]) >= 2
    for claim in pv.CLAIMS:
        codes = ds[f"verdict_{claim}"].values
        assert set(np.unique(codes)) <= set(pv.CODES.values())
    head = ds.sel(member=ds.member.values[0], comparison="paper", flight_path_angle=math.degrees(OPERATING_GAMMA))
    values = results["claim_values"]
    for key in ("surge_velocity_tapered_pct", "heave_velocity_tapered_pct", "pitch_angle_tapered_pct"):
        assert float(head[key]) == pytest.approx(values[key], rel=1e-6, abs=1e-6), key
    assert float(head["pitch_damping_rect_over_tapered"]) == pytest.approx(
        values["pitch_damping_rect_over_tapered"], rel=1e-6
    )
    own = results["trims"]["own_operating_point"]["rectangular"]
    assert float(head["sink_rate_rectangular_m_s"]) == pytest.approx(own["sink_rate_m_s"], rel=1e-6)
    regions = results["verdict_maps"]["regions"]
    assert set(regions) == set(pv.COMPARISONS) and set(regions["paper"]) == set(pv.CLAIMS)
    report = (out / "report.md").read_text()
    assert "## Verdicts over the operating point" in report and "verdict_map_paper.png" in results["figures"]


def test_comparison_pairs_equalise_the_stated_area(vehicles):
    rect = wing_of(vehicles["rectangular"])
    fair = wing_of(pv.comparison_pair(vehicles, "fair")["tapered"])
    exposed = wing_of(pv.comparison_pair(vehicles, "exposed")["tapered"])
    assert float(planform_area(fair.span, fair.root_chord, fair.taper)) == pytest.approx(
        float(planform_area(rect.span, rect.root_chord, rect.taper)), rel=1e-12
    )
    assert float(exposed_area(exposed, False)) == pytest.approx(float(exposed_area(rect, False)), rel=1e-12)
    assert exposed.root_chord != pytest.approx(fair.root_chord, rel=1e-3)  # the hull hides different areas


def test_band_verdicts_and_regions():
    assert pv.band_verdict(np.array([1, 1, 1])) == "holds"
    assert pv.band_verdict(np.array([0, 0])) == "does not hold"
    assert pv.band_verdict(np.array([1, 0])) == "unresolved"
    assert pv.band_verdict(np.array([1, 3])) == "other branch"
    assert pv.band_verdict(np.array([[1, 1], [1, 0]])) == "unresolved"  # rolls disagree
    assert pv.band_verdict(np.array([1, 2, 1])) == "holds"  # a member without the trim is left out
    assert pv.band_verdict(np.array([2, 2])) == "failed"
    labels = ["holds", "holds", "unresolved", "does not hold", "does not hold"]
    assert pv._ranges(np.array([-15.0, -20, -25, -30, -35]), labels) == {
        "holds": "-15 ... -20 deg",
        "unresolved": "-25 deg",
        "does not hold": "-30 ... -35 deg",
    }


def test_full_band_combines_polar_and_fin_size():
    members = pv.band_members(quick=False)
    for n_crit in ("9", "5", "2"):
        assert f"polar n_crit {n_crit}" in members
    assert {"polar n_crit 9 x fin x1.3", "polar n_crit 2 x fin x1.3", "fin size x0.7"} <= set(members)
