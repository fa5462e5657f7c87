"""The documentation builds with warnings as errors, and renders in a real browser.

The build runs ``python -m sphinx -W -b html docs <tmp>`` in a child process with
``GLIDER_CASADI_DOCS_STUDIES=0`` (the examples run; the studies' gallery pages are shown without
running them, since each study's quick run has its own test). Where Debian's chromium is installed
(``which chromium``), the index and one gallery page are opened headless: the page title, the
navigation and a rendered matplotlib figure (pixels of matplotlib's default blue) are checked on
the screenshot and the DOM, and that the theory page's equations were typeset by the MathJax the
build ships (offline). Without chromium the browser test is skipped and says so.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("docs-build")]


@pytest.fixture(scope="module")
def built_docs(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("docs_html")
    env = {**os.environ, "GLIDER_CASADI_DOCS_STUDIES": "0", "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", "-d", str(out / ".doctrees"), "docs", str(out)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-5000:]
    return out


def test_sphinx_builds_every_part(built_docs):
    for page in (
        "index.html",
        "getting-started/index.html",
        "guide/trims.html",
        "theory/glide.html",
        "reference/api.html",
        "reference/generated/glider_casadi.solve_steady_glide.html",
        "_generated/cli.html",
        "_generated/vehicle-file.html",
        "_generated/metrics.html",
        "gallery/examples/plot_01_trim_points.html",
        "gallery/studies/study_01_reproduce_paper.html",
        "benchmarks.html",
    ):
        assert (built_docs / page).stat().st_size > 2000, page
    # generated pages follow the code: every subcommand, every registry metric
    from glider_casadi.cli import build_parser
    from glider_casadi.design.metrics import metric_names

    cli = (built_docs / "_generated" / "cli.html").read_text()
    choices = next(a for a in build_parser()._actions if a.dest == "command").choices
    assert all(f"glider-casadi {name}" in cli for name in choices)
    metrics = (built_docs / "_generated" / "metrics.html").read_text()
    assert all(name in metrics for name in metric_names())
    # the vehicle-file reference names every table and key the shipped presets use
    import tomllib

    reference = (built_docs / "_generated" / "vehicle-file.html").read_text()
    for preset in sorted((ROOT / "glider_casadi" / "vehicles").glob("*.toml")):
        data = tomllib.loads(preset.read_text())

        def keys(table: dict, path: str = ""):
            for key, value in table.items():
                if path in ("sources", "rate_limits"):
                    continue
                if isinstance(value, dict):
                    yield from keys(value, key)
                else:
                    yield key.removesuffix("_deg").removesuffix("_rad")

        missing = sorted(
            {
                key
                for key in keys(data)
                if f'<code class="docutils literal notranslate"><span class="pre">{key}</span>' not in reference
            }
        )
        assert not missing, (preset.name, missing)
    # the examples ran at build time and made their figures
    figures = list((built_docs / "_images").glob("sphx_glr_plot_*_001.png"))
    assert len(figures) >= 4, figures
    # the theory renders its equations through MathJax
    assert "mathjax" in (built_docs / "theory" / "glide.html").read_text().lower()


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _browse(binary: str, page: Path, tmp_path: Path, name: str, screenshot: bool = True) -> tuple[str, np.ndarray]:
    """(DOM, screenshot pixels) of ``page`` from one headless chromium run (``--dump-dom`` and
    ``--screenshot`` together: one browser start per page, about 1 CPU-s each)."""
    shot = tmp_path / f"{name}.png"
    command = [binary, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--window-size=1280,3000"]
    command += ["--virtual-time-budget=5000", "--dump-dom", *([f"--screenshot={shot}"] if screenshot else [])]
    done = subprocess.run([*command, page.as_uri()], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "</html>" in done.stdout, done.stdout[-2000:] + done.stderr[-2000:]  # the whole DOM was dumped
    if not screenshot:
        return done.stdout, np.zeros((1, 1, 3))
    assert shot.exists(), done.stderr[-2000:]
    import matplotlib.image as mpimg

    return done.stdout, mpimg.imread(shot)[..., :3]


def test_pages_render_in_a_headless_browser(built_docs, tmp_path):
    binary = _chromium()
    if binary is None:
        pytest.skip("chromium is not installed (apt-get install chromium): the browser check did not run")
    dom, image = _browse(binary, built_docs / "index.html", tmp_path, "index")
    assert "<title>glider_casadi" in dom
    assert 'class="sidebar-tree"' in dom and "User guide" in dom  # furo's navigation
    assert image.std() > 0.02  # not a blank page
    dom, image = _browse(binary, built_docs / "gallery" / "examples" / "plot_01_trim_points.html", tmp_path, "gallery")
    assert "Trim points" in dom.split("</title>")[0]
    assert 'class="sidebar-tree"' in dom
    assert "sphx_glr_plot_01_trim_points_001.png" in dom
    # the figure is drawn: pixels of matplotlib's default line colour C0 = (31, 119, 180)
    c0 = np.array([31, 119, 180]) / 255
    blue = np.all(np.abs(image - c0) < 0.08, axis=-1)
    assert blue.sum() > 200, blue.sum()
    # the theory's equations are typeset by the MathJax shipped with the pages (no network)
    dom, _ = _browse(binary, built_docs / "theory" / "glide.html", tmp_path, "theory", screenshot=False)
    assert dom.count("<mjx-container") >= 20 and "\\frac" not in dom.split("<mjx-container")[1][:2000]
