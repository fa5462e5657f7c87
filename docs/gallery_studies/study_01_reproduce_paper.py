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

from studies import reproduce_paper
from studies.gallery import report, show_figures

out = Path(tempfile.mkdtemp(prefix="reproduce_paper_"))
results = reproduce_paper.main(out, quick=True)

# %%
# The figures the study wrote.
show_figures(out)

# %%
# The study's report (``report.md``), rendered.
report(out)
