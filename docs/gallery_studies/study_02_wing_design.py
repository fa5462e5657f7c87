"""
Wing design over a mission
==========================

The UTP planform with the most range per energy over +-25 and +-35 deg glides with stable modes,
a turn-radius limit and a tip-chord Reynolds limit, and its Pareto front.
Quick mode: ``studies.wing_design.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

from studies import wing_design
from studies.gallery import report, show_figures

out = Path(tempfile.mkdtemp(prefix="wing_design_"))
results = wing_design.main(out, quick=True)

# %%
# The figures the study wrote.
show_figures(out)

# %%
# The study's report (``report.md``), rendered.
report(out)
