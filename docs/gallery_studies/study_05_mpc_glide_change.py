"""
MPC of a glide change
=====================

A do-mpc MPC moving the seed glider from the -25 deg to the -35 deg glide, closed loop on the
nonlinear model (needs the ``mpc`` extra).
Quick mode: ``studies.mpc_glide_change.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

from studies import mpc_glide_change

out = Path(tempfile.mkdtemp(prefix="mpc_glide_change_"))
mpc_glide_change.main(out, quick=True)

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
