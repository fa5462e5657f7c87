"""
Dive through a pycnocline
=========================

utp-tapered with a compressible hull, trimmed for -30 deg / 0.3 m/s in the upper water, dives with
its controls held through a tanh pycnocline (1024 -> 1025.4 kg/m^3, 18 -> 8 deg C): the simulated
speed against the steady glides in the local water at each depth.
Quick mode: ``studies.pycnocline.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

from studies import pycnocline
from studies.gallery import report, show_figures

out = Path(tempfile.mkdtemp(prefix="pycnocline_"))
results = pycnocline.main(out, quick=True)

# %%
# The figures the study wrote.
show_figures(out)

# %%
# The study's report (``report.md``), rendered.
report(out)
