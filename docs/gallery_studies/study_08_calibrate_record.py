"""
Calibration of any vehicle on a flight record
=============================================

The generic calibration path (``glider-casadi calibrate-study --vehicle V --fit A,B``): the
``slocum-gliderflight`` preset's C_D0 and mass fitted to the shared Baltic record between 10 and
35 dbar, with the fitted values in the source's own units, the identifiability verdict and the
RMS per dive (the page says so when the record is absent from this checkout).
Run: ``studies.calibrate_record.main(out_dir, data, vehicle, fit, pressure_range_dbar=(10, 35))``.
"""

import tempfile
from pathlib import Path

from studies import calibrate_record
from studies.calibrate_slocum import DEFAULT_DATA
from studies.gallery import report, show_figures

out = Path(tempfile.mkdtemp(prefix="calibrate_record_"))
if DEFAULT_DATA.exists():
    results = calibrate_record.main(
        out,
        DEFAULT_DATA,
        "slocum-gliderflight",
        ("coefficients.C_D0", "mass.static_mass"),
        pressure_range_dbar=(10.0, 35.0),
    )
else:
    (out / "report.md").write_text(f"*(the flight record {DEFAULT_DATA} is not in this checkout)*\n")

# %%
# The figures the study wrote.
show_figures(out)

# %%
# The study's report (``report.md``), rendered.
report(out)
