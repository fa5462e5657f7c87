"""
Taper sweep of the wing planform
================================

Taper from tapered to rectangular at fixed root chord and at fixed area, and the optimal taper
at fixed area.
Quick mode: ``studies.wing_planform.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

from studies import wing_planform
from studies.gallery import report, show_figures

out = Path(tempfile.mkdtemp(prefix="wing_planform_"))
results = wing_planform.main(out, quick=True)

# %%
# The figures the study wrote.
show_figures(out)

# %%
# The study's report (``report.md``), rendered.
report(out)
