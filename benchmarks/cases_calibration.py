"""Calibration on the shared Slocum record: glider_casadi.calibrate (Levenberg-Marquardt with
exact implicit-differentiation Jacobians) vs gliderflight's SteadyStateCalibrate (Nelder-Mead),
fitting C_D0 and the mass to the vertical speed between 10 and 35 dbar; accuracy: RMS
vertical-speed error [m/s] (target: gliderflight's published 0.0392). Skipped with a message when
gliderflight (``benchmark`` extra) or the record (../shared/data) is absent.
"""

from __future__ import annotations

import glider_casadi as gc
from benchmarks.harness import Accuracy, Candidate, Settings, case, compare

RMS_ACCURACY = Accuracy("RMS vertical-speed error [m/s]", 0.0392 + 5e-5)  # the published value, rounded


@case
def calibration(settings: Settings) -> list[dict]:
    """Fit of C_D0 and the glider mass on the Baltic Slocum record."""
    from studies.calibrate_slocum import DEFAULT_DATA, FIT, REFERENCE_DENSITY, VEHICLE, run_gliderflight

    try:
        import gliderflight  # noqa: F401
    except ImportError:
        print("  calibration: skipped (gliderflight is not installed: pip install -e '.[benchmark]')")
        return []
    if not DEFAULT_DATA.exists():
        print(f"  calibration: skipped (the record {DEFAULT_DATA} is absent)")
        return []
    data = gc.load_flight_data(DEFAULT_DATA, reference_density=REFERENCE_DENSITY)
    model = gc.build_model(gc.load_vehicle(VEHICLE))
    dbar = data["pressure"].values / 1e4
    mask = (dbar >= 10.0) & (dbar <= 35.0)
    project = Candidate(
        "project", lambda: gc.calibrate(model, data, fit=FIT, mask=mask), lambda fit, _: fit.rms["vertical_speed"]
    )
    baseline = Candidate("gliderflight", lambda: run_gliderflight(data, mask), lambda result, _: result["rms_m_s"])
    return compare("calibrate C_D0 and mass [slocum record, 6280 samples]", settings, project, [baseline], RMS_ACCURACY)
