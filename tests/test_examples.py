"""Every script in ``examples/`` runs as a user runs it (matplotlib Agg, in a scratch folder) and
draws what it says; the scripts' own asserts check their results against independent truths (the
trim's residual, the forward glide of the inverse glide's controls, a stable closed loop, the
acados expression against ``model.f``)."""

from __future__ import annotations

import runpy
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("plot_*.py"))


def test_every_user_task_and_exporter_has_an_example():
    names = " ".join(p.stem for p in EXAMPLES)
    for part in (
        "trim_points",
        "linearise_lqr",
        "wing_sweep_optimiser",
        "python_control",
        "do_mpc",
        "acados",
        "export_c",
    ):
        assert part in names, part


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path, monkeypatch, capsys):
    if "do_mpc" in path.stem:
        pytest.importorskip("do_mpc")
    monkeypatch.chdir(tmp_path)
    plt.close("all")
    namespace = runpy.run_path(str(path), run_name="__main__")
    printed = capsys.readouterr().out
    assert printed.strip(), "an example prints what it found"
    assert "p=array" not in printed and len(max(printed.splitlines(), key=len)) < 400  # concise reprs
    if "trim_points" in path.stem:
        glide, spiral = namespace["glide"], namespace["spiral"]
        assert glide.residual_norm <= 1e-9 and spiral.turn_radius == pytest.approx(15.0, rel=1e-9)
    if "wing_sweep" in path.stem:
        best, design = namespace["best"], namespace["design"]
        assert float(best.max_real_eigenvalue) <= -0.049
        # the optimum holds the wing area it was asked to hold (S = b c_r (1 + taper) / 2)
        span = float(design.p[list(namespace["model"].param_names).index("wing.span")])
        chord, taper = design.parameters["wing.root_chord"], design.parameters["wing.taper"]
        assert span * chord * (1 + taper) / 2 == pytest.approx(0.0882, rel=1e-6)
    if plt.get_fignums():
        fig = plt.figure(plt.get_fignums()[0])
        assert fig.dpi >= 150
        for ax in fig.axes:
            if ax.get_label() != "<colorbar>":  # labels carry units (a shared x axis labels the bottom one)
                assert "[" in ax.get_ylabel() and "[" in (ax.get_xlabel() or fig.axes[-1].get_xlabel())
    plt.close("all")
