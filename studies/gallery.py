"""What a documentation gallery page shows of a study run: the figures it wrote and its report
rendered (sphinx-gallery shows open matplotlib figures, and the ``_repr_html_`` of a block's last
expression)."""

from __future__ import annotations

from pathlib import Path


def show_figures(out: Path) -> None:
    """Every PNG the study wrote under ``out``, one matplotlib figure each (150 dpi)."""
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    for png in sorted(Path(out).glob("**/*.png")):
        _, ax = plt.subplots(figsize=(8, 6), dpi=150)
        ax.imshow(mpimg.imread(png))
        ax.set_axis_off()
        ax.set_title(png.name)


class Report:
    """A study's Markdown report as HTML for the gallery page."""

    def __init__(self, path: Path):
        self.text = path.read_text() if path.exists() else "*(this run wrote no report)*"

    def _repr_html_(self) -> str:
        """The report rendered by myst-parser's Markdown parser (CommonMark with tables)."""
        from markdown_it import MarkdownIt

        return MarkdownIt("commonmark").enable("table").render(self.text)


def report(out: Path) -> Report:
    """The run's ``report.md`` (else its first Markdown file) under ``out``."""
    out = Path(out)
    path = out / "report.md"
    if not path.exists():
        path = next(iter(sorted(out.glob("*.md"))), path)
    return Report(path)
