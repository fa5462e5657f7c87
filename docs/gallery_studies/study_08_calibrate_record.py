"""
Calibration of any vehicle on a flight record
=============================================

The generic calibration path (``glider-casadi calibrate-study --vehicle V --fit A,B``): the
``slocum-gliderflight`` preset's C_D0 and mass fitted to the shared Baltic record between 10 and
35 dbar, with the fitted values in the source's own units, the identifiability verdict and the
RMS per dive (the page says so when the record is absent from this checkout).
Run: ``studies.calibrate_record.main(out_dir, data, vehicle, fit, pressure_range_dbar=(10, 35))``.
"""

import tempfile
from pathlib import Path

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

from studies import calibrate_record
from studies.calibrate_slocum import DEFAULT_DATA

out = Path(tempfile.mkdtemp(prefix="calibrate_record_"))
if DEFAULT_DATA.exists():
    results = calibrate_record.main(
        out,
        DEFAULT_DATA,
        "slocum-gliderflight",
        ("coefficients.C_D0", "mass.static_mass"),
        pressure_range_dbar=(10.0, 35.0),
    )
else:
    (out / "report.md").write_text(f"*(the flight record {DEFAULT_DATA} is not in this checkout)*\n")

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
