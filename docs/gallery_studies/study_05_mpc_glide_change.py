"""
MPC of a glide change
=====================

A do-mpc MPC moving the seed glider from the -25 deg to the -35 deg glide, closed loop on the
nonlinear model (needs the ``mpc`` extra).
Quick mode: ``studies.mpc_glide_change.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

from studies import mpc_glide_change
from studies.gallery import report, show_figures

out = Path(tempfile.mkdtemp(prefix="mpc_glide_change_"))
results = mpc_glide_change.main(out, quick=True)

# %%
# The figures the study wrote.
show_figures(out)

# %%
# The study's report (``report.md``), rendered.
report(out)
