"""
Calibration on a Slocum flight record
=====================================

Steady-flight calibration of C_D0 and the glider mass on the shared Baltic record (the page
says so when the record is absent from this checkout).
Quick mode: ``studies.calibrate_slocum.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

from studies import calibrate_slocum

out = Path(tempfile.mkdtemp(prefix="calibrate_slocum_"))
calibrate_slocum.main(out, quick=True)

# %%
# The report (its first lines) and the figures the study wrote.
report = out / "report.md"
if report.exists():
    lines = report.read_text().splitlines()
    print("\n".join(lines if False else lines[:40]))
for png in sorted(out.glob("**/*.png")):
    fig, ax = plt.subplots(figsize=(8, 6), dpi=150)
    ax.imshow(mpimg.imread(png))
    ax.set_axis_off()
    ax.set_title(png.name)
