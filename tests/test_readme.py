"""The command-line and Python examples of the README and of the documentation's Markdown pages
(``docs/**/*.md``) run as written: documentation that must not rot. Every Python block runs on
its own, in a fresh namespace (a reader copies one block, not a sequence)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from glider_casadi.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
DOC_PAGES = sorted(
    p for p in (ROOT / "docs").glob("**/*.md") if "_generated" not in p.parts and "_build" not in p.parts
)
DOCS = README + "\n".join(p.read_text() for p in DOC_PAGES)  # every text a user reads
BLOCKS = [
    (path.relative_to(ROOT).as_posix(), block)
    for path in [ROOT / "README.md", *DOC_PAGES]
    for block in re.findall(r"```python\n(.*?)```", path.read_text(), re.S)
]
DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "slocum-baltic-2016" / "slocum_flight.csv"


def _cli_examples() -> list[list[str]]:
    text = DOCS.replace("\\\n", " ")
    commands = []
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith("glider-casadi "):
            continue
        line = re.sub(r"\s+#.*$", "", line)  # trailing comment
        line = re.sub(r"\[[^\]]*\]", "", line)  # optional parts
        command = shlex.split(line)[1:]
        if command not in commands:  # the README repeats some of the guide's commands
            commands.append(command)
    return commands


CLI_EXAMPLES = _cli_examples()


def test_readme_is_an_introduction():
    """At most 150 lines, a figure, the two commands, a short Python example, links into the docs."""
    lines = README.splitlines()
    assert len(lines) <= 150
    assert "    python -m pip install -e . && glider-casadi reproduce-paper --out results/paper" in lines
    assert '    python -m pip install -e ".[test]" && python -m pytest -q' in lines
    figure = re.search(r"!\[[^\]]+\]\(([^)]+)\)", README).group(1)
    assert (ROOT / figure).stat().st_size > 10_000
    first = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    assert len(first.strip().splitlines()) <= 12
    for link in re.findall(r"\]\(((?:docs|examples)/[^)#]+)\)", README):
        assert (ROOT / link).exists(), link


def test_ci_runs_exactly_the_readme_test_command():
    script = (ROOT / ".ci" / "run").read_text()
    assert 'python -m pip install -e ".[test]" && python -m pytest -q' in script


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
    block = next(b for _, b in BLOCKS if "gc.sweep(" in b and "admissible" in b)
    namespace: dict = {}
    exec(compile(block, "sweeps.md", "exec"), namespace)  # noqa: S102 - the documentation's own example
    printed = capsys.readouterr().out.strip()
    assert printed in DOCS  # the answer quoted in the documentation is what the example prints
    assert float(namespace["answer"]["max_real_eigenvalue"]) <= -0.049


def test_readme_python_example_runs():
    block = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    assert namespace["glide"].residual_norm <= 1e-9
    assert namespace["spiral"].turn_radius == pytest.approx(15.0, rel=1e-9)


def _block(marker: str) -> str:
    return next(b for _, b in BLOCKS if marker in b)


def _run_block(block: str, name: str) -> dict:
    namespace: dict = {}
    exec(compile(block, name, "exec"), namespace)  # noqa: S102 - the documentation's own example
    return namespace


# blocks with their own test below (slow, or needing the shared flight record)
OWN_TESTS = ("gc.export_c(", "gc.optimal_manoeuvre(", "gc.calibrate(", "gc.pareto(", "gc.sweep(")


@pytest.mark.parametrize(
    "source,block",
    [(s, b) for s, b in BLOCKS if not any(marker in b for marker in OWN_TESTS)],
    ids=[f"{s}:{b.strip().splitlines()[-1][:40]}" for s, b in BLOCKS if not any(m in b for m in OWN_TESTS)],
)
def test_every_python_block_runs_on_its_own(source, block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _run_block(block, source)


@pytest.mark.slow  # the C export compiled at -O2 (about 13 s)
def test_interfaces_example_runs(tmp_path, monkeypatch):
    """The 'model in other tools' block (the C export compiled and checked against f)."""
    monkeypatch.chdir(tmp_path)
    namespace = _run_block(_block("gc.export_c("), "exporters.md")
    assert (tmp_path / "build" / "c" / "glider.h").exists()
    assert namespace["gc"].__name__ == "glider_casadi"


@pytest.mark.slow  # a 30-interval trajectory optimisation (the inflection study's test is in the fast subset)
def test_manoeuvre_example_runs():
    namespace = _run_block(_block("gc.optimal_manoeuvre("), "exporters.md")
    assert namespace["best"].max_deviation <= 5e-3


@pytest.mark.slow  # a mission optimisation and a 5-point Pareto front
def test_design_example_runs():
    namespace = _run_block(_block("gc.pareto("), "design.md")
    result = namespace["result"]
    assert result.metrics[0]["max_real_eigenvalue"] <= -0.01 + 1e-9
    assert all(lo - 1e-12 <= result.design[k] <= hi + 1e-12 for k, (lo, hi) in namespace["design"].items())


def test_calibration_example_runs(monkeypatch):
    if not DATA.exists():
        pytest.skip(f"the shared flight record is absent ({DATA})")
    monkeypatch.chdir(ROOT)  # the example's data path is relative to the project
    namespace = _run_block(_block("gc.calibrate("), "calibration.md")
    assert namespace["fit"].rms["vertical_speed"] <= 0.03924
    assert int(namespace["glides"].feasible.sum()) > 6280
