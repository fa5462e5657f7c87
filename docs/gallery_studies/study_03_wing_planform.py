"""
Taper sweep of the wing planform
================================

Taper from tapered to rectangular at fixed root chord and at fixed area, and the optimal taper
at fixed area.
Quick mode: ``studies.wing_planform.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

from studies import wing_planform

out = Path(tempfile.mkdtemp(prefix="wing_planform_"))
wing_planform.main(out, quick=True)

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
