"""
Optimal dive-to-climb inflection
================================

Time- and pump-work-optimal inflection of the seed glider between two verified trims
(trajectory optimisation by collocation).
Quick mode: ``studies.inflection.main(out_dir, quick=True)``.
"""

import tempfile
from pathlib import Path

from studies import inflection
from studies.gallery import report, show_figures

out = Path(tempfile.mkdtemp(prefix="inflection_"))
results = inflection.main(out, quick=True)

# %%
# The figures the study wrote.
show_figures(out)

# %%
# The study's report (``report.md``), rendered.
report(out)
