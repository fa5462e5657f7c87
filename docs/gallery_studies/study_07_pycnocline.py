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

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

from studies import pycnocline

out = Path(tempfile.mkdtemp(prefix="pycnocline_"))
results = pycnocline.main(out, quick=True)

# %%
# The figures the study wrote.
for png in sorted(out.glob("**/*.png")):
    fig, ax = plt.subplots(figsize=(8, 6), dpi=150)
    ax.imshow(mpimg.imread(png))
    ax.set_axis_off()
    ax.set_title(png.name)

# %%
# The study's report (``report.md``), rendered.
from markdown_it import MarkdownIt  # noqa: E402  (myst-parser's Markdown parser)


class Report:
    """The report as HTML for the gallery page (sphinx-gallery shows ``_repr_html_``)."""

    def __init__(self, path):
        self.text = path.read_text() if path.exists() else "*(this run wrote no report)*"

    def _repr_html_(self):
        return MarkdownIt("commonmark").enable("table").render(self.text)


Report(out / "report.md" if (out / "report.md").exists() else next(iter(sorted(out.glob("*.md"))), out / "report.md"))
