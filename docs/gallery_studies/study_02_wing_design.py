"""
Wing design over a mission
==========================

The UTP planform with the most range per energy over +-25 and +-35 deg glides with stable modes,
a turn-radius limit and a tip-chord Reynolds limit, and its Pareto front.
Quick mode: ``studies.wing_design.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

from studies import wing_design

out = Path(tempfile.mkdtemp(prefix="wing_design_"))
wing_design.main(out, quick=True)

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
