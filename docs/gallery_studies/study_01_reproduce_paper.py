"""
The seed-paper study (main job)
===============================

The rectangular against tapered wing comparison of the seed paper: its claims beside our numbers,
its errors as printed and corrected, and the sensitivity of each verdict. The whole report is
printed below.
Quick mode: ``studies.reproduce_paper.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

from studies import reproduce_paper

out = Path(tempfile.mkdtemp(prefix="reproduce_paper_"))
reproduce_paper.main(out, quick=True)

# %%
# The report (in full) and the figures the study wrote.
report = out / "report.md"
if report.exists():
    lines = report.read_text().splitlines()
    print("\n".join(lines if True else lines[:40]))
for png in sorted(out.glob("**/*.png")):
    fig, ax = plt.subplots(figsize=(8, 6), dpi=150)
    ax.imshow(mpimg.imread(png))
    ax.set_axis_off()
    ax.set_title(png.name)
