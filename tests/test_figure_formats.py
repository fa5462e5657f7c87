"""Figures in PNG and vector formats: save_figure writes the copies a study's --figure-format
asks for (same name, beside the PNG), refuses unknown formats, and the study commands take the
option."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from glider_casadi import cli  # noqa: E402
from glider_casadi.errors import ModelError  # noqa: E402
from glider_casadi.plotting import figure_copies, save_figure  # noqa: E402


def _figure():
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    return fig


def test_vector_copies_are_written_beside_the_png(tmp_path):
    save_figure(_figure(), tmp_path / "plain.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plain.png"]
    with figure_copies("svg", "pdf"):
        save_figure(_figure(), tmp_path / "study.png")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["plain.png", "study.pdf", "study.png", "study.svg"]
    assert (tmp_path / "study.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
    assert (tmp_path / "study.pdf").read_bytes().startswith(b"%PDF")
    save_figure(_figure(), tmp_path / "after.png")  # the block ended: no copies
    assert not (tmp_path / "after.svg").exists()


def test_unknown_figure_formats_are_refused():
    with pytest.raises(ModelError, match="figure formats are png, svg, pdf"), figure_copies("eps"):
        pass


@pytest.mark.parametrize("command", ["reproduce-paper", "design-study", "calibrate-study"])
def test_study_commands_take_a_figure_format(command):
    args = cli.build_parser().parse_args([command, "--figure-format", "svg", "--figure-format", "pdf"])
    assert args.figure_format == ["svg", "pdf"]
