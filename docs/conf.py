"""Sphinx configuration of the glider_casadi documentation.

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (warnings are errors). Choices:

- **Sphinx** (not mkdocs): autodoc/autosummary read the numpydoc docstrings of the package the
  way python-control, CasADi-adjacent projects and the scientific-Python ecosystem do, and
  sphinx-gallery runs the examples at build time so their figures never rot.
- **furo**: a maintained, fast, accessible theme with a sidebar navigation and no JavaScript
  framework; it builds in a fraction of pydata-sphinx-theme's time.
- **numpydoc**: the package's docstrings follow numpydoc (house style).
- **myst-parser**: the guide and theory pages are Markdown (the text the README and the notes
  already are), with dollar math rendered by MathJax; **sphinx-mathjax-offline** ships MathJax
  with the built pages, so the equations render offline (no CDN).

Generated pages (``docs/_generated/``): the vehicle-file reference from the Vehicle dataclasses,
the CLI reference from ``glider_casadi.cli.build_parser()``, the metric registry and the
benchmarks page from ``docs/benchmarks.json`` (see ``docs/_generate.py``).

``GLIDER_CASADI_DOCS_STUDIES=0`` shows the studies' gallery pages without running them (the test
suite does that: each study already runs in quick mode in its own test); by default every
example and every study runs in quick mode.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS))
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("GLIDER_CASADI_COMPILE", "0")

from _generate import generate_all  # noqa: E402

import glider_casadi  # noqa: E402

generate_all(DOCS / "_generated")

project = "glider_casadi"
author = "glider_casadi contributors"
copyright = "2026, glider_casadi contributors"
release = glider_casadi.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "sphinx-mathjax-offline",  # MathJax 3 copied into the build: equations render without a network
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "**.ipynb_checkpoints", "gallery_studies/*.py", "gallery_studies/GALLERY_HEADER.rst"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]

autosummary_generate = True
autodoc_default_options = {"members": True, "inherited-members": False, "show-inheritance": True}
autodoc_typehints = "none"  # numpydoc renders the types from the docstrings
numpydoc_show_class_members = False
numpydoc_validation_checks: set[str] = set()
numpydoc_xref_param_type = False

html_theme = "furo"
html_title = f"glider_casadi {release}"
html_static_path: list[str] = []
html_theme_options = {"navigation_with_keys": True}

# Docstrings write absolute values as |x| (plain text in the terminal's help()); reST would read
# them as substitutions, so each is defined as itself.
_ABSOLUTE = (
    "F",
    "L",
    "Re",
    "R",
    "alpha",
    "beta",
    "err",
    "gamma",
    "h_H",
    "m0",
    "nu1",
    "phi",
    "r",
    "sink_rate",
    "step",
    "theta",
    "trace",
    "v",
    "xdot",
)
rst_prolog = "\n".join(f".. |{name}| replace:: \\|{name}\\|" for name in _ABSOLUTE) + "\n"

_run_studies = os.environ.get("GLIDER_CASADI_DOCS_STUDIES", "1") != "0"
sphinx_gallery_conf = {
    "examples_dirs": [str(ROOT / "examples"), str(DOCS / "gallery_studies")],
    "gallery_dirs": ["gallery/examples", "gallery/studies"],
    # every example runs; the studies' pages run unless GLIDER_CASADI_DOCS_STUDIES=0
    "filename_pattern": r"/(plot|study)_" if _run_studies else r"/plot_",
    "ignore_pattern": r"(__init__|conftest)\.py",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "within_subsection_order": "FileNameSortKey",
    "show_memory": False,
    "min_reported_time": 10**6,
    "capture_repr": ("_repr_html_", "__repr__"),  # the studies' reports render as HTML
}


def _escape_bars(app, what, name, obj, options, lines):
    """Docstrings write absolute values as |x| (|r|^2, |m - rho V|, ...): outside inline literals
    every bar is escaped, so reST never reads one as a substitution (the list above covers the
    reST pages; this covers every docstring, new ones included)."""
    for i, line in enumerate(lines):
        if "|" in line:
            parts = line.split("``")
            parts[::2] = [re.sub(r"(?<!\\)\|", r"\\|", part) for part in parts[::2]]
            lines[i] = "``".join(parts)


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars, priority=400)  # before numpydoc (500)
