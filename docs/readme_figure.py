"""Regenerate the README's figure from the wing-sweep example:
``python docs/readme_figure.py`` writes ``docs/images/wing-sweep.png`` (150 dpi)."""

import os
import runpy
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
import matplotlib.pyplot as plt  # noqa: E402

here = Path(__file__).resolve().parent
runpy.run_path(str(here.parent / "examples" / "plot_03_wing_sweep_optimiser.py"), run_name="__main__")
plt.figure(plt.get_fignums()[0]).savefig(here / "images" / "wing-sweep.png", dpi=150)
