"""The README's command-line and Python examples run as written (they are documentation that
must not rot)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from glider_casadi.cli import build_parser, main

README = (Path(__file__).parents[1] / "README.md").read_text()
DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "slocum-baltic-2016" / "slocum_flight.csv"


def _cli_examples() -> list[list[str]]:
    text = README.replace("\\\n", " ")
    commands = []
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith("glider-casadi "):
            continue
        line = re.sub(r"\s+#.*$", "", line)  # trailing comment
        line = re.sub(r"\[[^\]]*\]", "", line)  # optional parts
        commands.append(shlex.split(line)[1:])
    return commands


CLI_EXAMPLES = _cli_examples()


def test_readme_has_the_examples():
    names = {c[0] for c in CLI_EXAMPLES}
    assert {
        "vehicles",
        "show",
        "trim",
        "linearize",
        "lqr",
        "optimize-wing",
        "sweep",
        "plot-sweep",
        "reproduce-paper",
        "design-study",
    } <= names


SWEEP_COMMANDS = ("sweep", "plot-sweep")


# The studies' commands (their quick runs are made once per session by these conftest fixtures,
# shared with the studies' own tests, on the xdist worker of their group): the paper and design
# studies take about a minute each.
STUDY_RUNS = {
    "reproduce-paper": ("paper_quick", [pytest.mark.slow, pytest.mark.xdist_group("paper-quick")]),
    "design-study": ("design_quick", [pytest.mark.slow, pytest.mark.xdist_group("design-quick")]),
    "calibrate-study": ("calibrate_quick", [pytest.mark.xdist_group("calibrate-quick")]),
}
STUDY_EXAMPLES = [c for c in CLI_EXAMPLES if c[0] in STUDY_RUNS]


CLI_RUNS = [c for c in CLI_EXAMPLES if c[0] not in SWEEP_COMMANDS + tuple(STUDY_RUNS)]


@pytest.mark.parametrize(
    "args",
    # a mission design builds and solves its NLP (about 8 s)
    [pytest.param(c, marks=[pytest.mark.slow] if "--mission" in c else []) for c in CLI_RUNS],
    ids=[" ".join(c)[:60] for c in CLI_RUNS],
)
def test_readme_cli_example_runs(args, tmp_path, capsys):
    assert main(args) == 0, capsys.readouterr().err


@pytest.mark.parametrize("args", STUDY_EXAMPLES, ids=[" ".join(c)[:60] for c in STUDY_EXAMPLES])
def test_readme_study_example_parses(args):
    """A study's README command is a valid command line as written."""
    assert build_parser().parse_args(args).out


@pytest.mark.parametrize(
    "args",
    [pytest.param(c, marks=STUDY_RUNS[c[0]][1]) for c in STUDY_EXAMPLES],
    ids=[" ".join(c)[:60] for c in STUDY_EXAMPLES],
)
def test_readme_study_example_runs(args, request):
    """A study's README command, in quick mode into a scratch folder (once per session), exits with
    status 0 (checked by the shared run) and writes its report."""
    folder, _ = request.getfixturevalue(STUDY_RUNS[args[0]][0])
    assert (folder / "report.md").stat().st_size > 1000


def test_readme_sweep_examples_run_in_order(tmp_path, monkeypatch, capsys):
    """Each sweep writes the file its plot-sweep lines read (run in a scratch folder)."""
    monkeypatch.chdir(tmp_path)
    sweeps = [c for c in CLI_EXAMPLES if c[0] in SWEEP_COMMANDS]
    assert [c[0] for c in sweeps].count("sweep") >= 2 and "plot-sweep" in [c[0] for c in sweeps]
    for args in sweeps:
        assert main(args) == 0, capsys.readouterr().err
        if args[0] == "plot-sweep":
            assert (tmp_path / args[args.index("--out") + 1]).stat().st_size > 10_000


def test_readme_sweep_python_example_answers(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    block = next(b for b in re.findall(r"```python\n(.*?)```", README, re.S) if "gc.sweep(" in b)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    printed = capsys.readouterr().out.strip()
    assert printed in README  # the answer quoted in the README is what the example prints
    assert float(namespace["answer"]["max_real_eigenvalue"]) <= -0.049


def test_readme_python_example_runs():
    block = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    assert namespace["glide"].residual_norm <= 1e-9
    assert namespace["spiral"].turn_radius == pytest.approx(15.0, rel=1e-9)


@pytest.mark.slow
def _after_first_block(marker: str) -> dict:
    """Namespace of the README's first Python block followed by the block that holds ``marker``
    (it uses the first block's names)."""
    blocks = re.findall(r"```python\n(.*?)```", README, re.S)
    namespace: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    block = next(b for b in blocks if marker in b)
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102
    return namespace


@pytest.mark.slow  # the C export compiled at -O2 (about 13 s)
def test_readme_interfaces_example_runs(tmp_path, monkeypatch):
    """The 'model in other tools' block (the C export compiled and checked against f)."""
    monkeypatch.chdir(tmp_path)
    namespace = _after_first_block("gc.export_c(")
    assert (tmp_path / "build" / "c" / "glider.h").exists()
    assert namespace["gc"].__name__ == "glider_casadi"


@pytest.mark.slow  # a 30-interval trajectory optimisation (the inflection study's test is in the fast subset)
def test_readme_manoeuvre_example_runs():
    namespace = _after_first_block("gc.optimal_manoeuvre(")
    assert namespace["best"].max_deviation <= 5e-3


def test_readme_calibration_example_runs(monkeypatch):
    if not DATA.exists():
        pytest.skip(f"the shared flight record is absent ({DATA})")
    monkeypatch.chdir(Path(__file__).parents[1])  # the example's data path is relative to the project
    block = next(b for b in re.findall(r"```python\n(.*?)```", README, re.S) if "gc.calibrate(" in b)
    namespace: dict = {"gc": __import__("glider_casadi")}
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    assert namespace["fit"].rms["vertical_speed"] <= 0.03924
    assert int(namespace["glides"].feasible.sum()) > 6280
