"""
Calibration on a Slocum flight record
=====================================

Steady-flight calibration of C_D0 and the glider mass on the shared Baltic record (the page
says so when the record is absent from this checkout).
Quick mode: ``studies.calibrate_slocum.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

from studies import calibrate_slocum
from studies.gallery import report, show_figures

out = Path(tempfile.mkdtemp(prefix="calibrate_slocum_"))
results = calibrate_slocum.main(out, quick=True)

# %%
# The figures the study wrote.
show_figures(out)

# %%
# The study's report (``report.md``), rendered.
report(out)
