"""Shared fixtures: the shipped presets and their compiled models, built once per session.

Building a geometry preset's model costs about 1.3 s (its MX model 2 s), so tests take the
session-scoped models below (each built on first use) and never call ``build_model`` on a preset
themselves unless they need a variant (MX, ideal fluid).

The background compilation of trim kernels (``compiled="auto"``) is off in the tests, so every
result is reproducible whatever the compiler's timing; the compiled path has its own tests
(``compiled=True``, and "auto" switched back on).

The studies' quick runs (paper, wing design, Slocum calibration) are made once per test session,
through the command line, by :func:`run_once`: under pytest-xdist the first worker that needs a
run makes it in a folder every worker of the session shares (guarded by a file lock), the others
wait for it and read its outputs; a run that fails fails every test that reads it. Their readers
only read the folder (a test that writes to it would break the others) and carry
``pytest.mark.xdist_group(<run>)`` (the ``*_GROUP`` names below), so that with ``--dist
loadgroup`` they run on one worker and no other worker sits waiting for the lock.

The command line builds its model (``build_model(load_vehicle(...))``) on every call; in the tests,
calls with equal vehicles and options share one model per session (:func:`_cli_models_built_once`),
as a Python user shares one model between trims.

Compiled trim kernels are cached in ``GLIDER_CASADI_CACHE`` (default ~/.cache/glider_casadi),
shared by the workers: the package installs each library atomically (compiled in a private
folder, then renamed), so two workers compiling the same kernel at once only costs time.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import threading
import traceback
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

os.environ.setdefault("GLIDER_CASADI_COMPILE", "0")
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from glider_casadi.dynamics import build_model  # noqa: E402
from glider_casadi.vehicles import load_vehicle  # noqa: E402

try:
    import fcntl
except ImportError:  # (not POSIX: no lock; run without xdist there)
    fcntl = None  # type: ignore[assignment]

# xdist groups of the readers of each shared study run (``pytest.mark.xdist_group(name=...)``)
PAPER_GROUP, DESIGN_GROUP, CALIBRATE_GROUP = "paper-quick", "design-quick", "calibrate-quick"

# the shared Slocum flight record beside the project (calibration tests skip without it)
SLOCUM_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "slocum-baltic-2016" / "slocum_flight.csv"

PRESETS = ("slocum-gliderflight", "slocum-like", "utp-rectangular", "utp-tapered")
GEOMETRY_PRESETS = ("utp-rectangular", "utp-tapered")
STEADY_PRESETS = ("seaglider-basestation",)  # steady-flight vehicles: no moment model, so not in PRESETS


@pytest.fixture(scope="session")
def presets():
    """Every preset vehicle by name, loaded once."""
    return {name: load_vehicle(name) for name in PRESETS}


class LazyModels(Mapping):
    """Preset name -> model, each built on first access (a geometry preset's model takes 1.3 s,
    its MX model 2 s: a worker builds only those its tests use) and kept for the session."""

    def __init__(self, presets, **options):
        self._presets, self._options, self._built = presets, options, {}
        self._lock = threading.Lock()  # (threads of a test may ask for the same model)

    def __getitem__(self, name):
        with self._lock:
            if name not in self._built:
                self._built[name] = build_model(self._presets[name], **self._options)
            return self._built[name]

    def __iter__(self):
        return iter(self._presets)

    def __len__(self):
        return len(self._presets)

    def built(self) -> list:
        """The models built so far."""
        with self._lock:
            return list(self._built.values())


@pytest.fixture(scope="session")
def models(presets):
    """Compiled SX models (viscous) of every preset by name."""
    return LazyModels(presets)


# the design optimiser's caches of built problems on a model (design/problem.py, design/robust.py)
PROBLEM_CACHES = ("design_problems", "robust_problems")


@pytest.fixture(autouse=True, scope="module")
def _module_caches_released(models, ideal_models, mx_models):
    """The design problems a test module built on a session model (``model.cache`` entries
    PROBLEM_CACHES: 0.1-0.4 GB each, up to 16 kept per model) are dropped when the module ends,
    so that a worker's memory peaks with its largest module instead of growing with every module
    it runs (the design modules in one process: 1.55 GB before, 0.74 GB after). Within a module
    they stay (its tests share them); the model's other caches and ``model.shared`` (trim
    kernels, Jacobians, integrators, metric functions) stay for the session. (Freed by reference
    counting: the problems hold no cycles, so no ``gc.collect`` is needed.)"""
    yield
    for lazy in (models, ideal_models, mx_models):
        for model in lazy.built():
            for key in PROBLEM_CACHES:
                model.cache.pop(key, None)


@pytest.fixture(scope="session")
def model_of(models):
    """The compiled model of a preset by name (shared, so solvers cached on it are reused)."""
    return models.__getitem__


@pytest.fixture(scope="session")
def ideal_models(presets):
    """Compiled SX ideal-fluid models (``viscous=False``) of every preset by name."""
    return LazyModels(presets, viscous=False)


@pytest.fixture(scope="session")
def mx_models(presets):
    """Compiled MX models of every preset by name."""
    return LazyModels(presets, symbolic="MX")


@pytest.fixture(params=PRESETS)
def preset_name(request):
    """Parametrises a test over the three preset names."""
    return request.param


@pytest.fixture(params=GEOMETRY_PRESETS)
def geometry_preset_name(request):
    """Parametrises a test over the two geometry build-up presets."""
    return request.param


@pytest.fixture
def rng():
    """A seeded random generator, so that every run draws the same 'random' points."""
    return np.random.default_rng(20150315)


@contextlib.contextmanager
def _file_lock(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path`` between processes (held until the block exits)."""
    with open(path, "a") as fh:
        if fcntl is not None:
            fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            if fcntl is not None:
                fcntl.flock(fh, fcntl.LOCK_UN)


def session_root(tmp_path_factory) -> Path:
    """A folder of this test session that every pytest-xdist worker shares (the base temporary
    folder itself without xdist)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def run_once(tmp_path_factory, name: str, produce: Callable[[Path], str]) -> tuple[Path, str]:
    """(folder, text) of ``produce(folder)``, run once per test session in ``<session>/name`` and
    shared by every worker: the first caller runs it under a file lock, later callers (other
    workers included) wait for the lock and read the folder and the returned text (saved in
    ``name.out``). A failed run is recorded (``name.failed``, its traceback) and fails every caller."""
    root = session_root(tmp_path_factory)
    folder, done, failed = root / name, root / f"{name}.out", root / f"{name}.failed"
    with _file_lock(root / f"{name}.lock"):
        if failed.exists():
            pytest.fail(f"the shared run {name!r} failed earlier in this session:\n{failed.read_text()}", pytrace=False)
        if not done.exists():
            folder.mkdir(parents=True, exist_ok=True)
            try:
                text = produce(folder)
            except BaseException:
                failed.write_text(traceback.format_exc())
                raise
            done.write_text(text)
    return folder, done.read_text()


def run_cli_once(tmp_path_factory, name: str, argv: list[str], fresh_process: bool = True) -> tuple[Path, str]:
    """(folder, standard output) of ``glider-casadi ARGV --out folder``, run once per session
    (:func:`run_once`), by default in a fresh process (so that a study's memory, 3 GB for the
    design study, is not kept by the worker for the rest of the session), else in this one; the
    run fails unless it exits with status 0."""
    from glider_casadi.cli import main

    def produce(folder: Path) -> str:
        command = [*argv, "--out", str(folder)]
        if fresh_process:
            done = subprocess.run(
                [sys.executable, "-c", "import sys; from glider_casadi.cli import main; sys.exit(main())", *command],
                capture_output=True,
                text=True,
                timeout=1800,
            )
            status, out, err = done.returncode, done.stdout, done.stderr
        else:
            stdout, stderr = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                status = main(command)
            out, err = stdout.getvalue(), stderr.getvalue()
        assert status == 0, f"glider-casadi {' '.join(argv)} exited with {status}:\n{out[-2000:]}\n{err[-4000:]}"
        return out

    return run_once(tmp_path_factory, name, produce)


@pytest.fixture(scope="session")
def shared_run(tmp_path_factory):
    """:func:`run_once` of this session: ``shared_run(name, produce) -> (folder, text)``."""
    return lambda name, produce: run_once(tmp_path_factory, name, produce)


@pytest.fixture(scope="session")
def paper_quick(tmp_path_factory):
    """(folder, results.json) of ``glider-casadi reproduce-paper --quick``, run once per session."""
    import json

    folder, _ = run_cli_once(tmp_path_factory, PAPER_GROUP, ["reproduce-paper", "--quick"])
    return folder, json.loads((folder / "results.json").read_text())


@pytest.fixture(scope="session")
def design_quick(tmp_path_factory):
    """(folder, results.json) of ``glider-casadi design-study --quick``, run once per session."""
    import json

    folder, _ = run_cli_once(tmp_path_factory, DESIGN_GROUP, ["design-study", "--quick"])
    return folder, json.loads((folder / "results.json").read_text())


@pytest.fixture(scope="session")
def calibrate_quick(tmp_path_factory):
    """(folder, standard output) of ``glider-casadi calibrate-study --data SLOCUM_DATA --quick``,
    run once per session (skips when the shared flight record is absent)."""
    if not SLOCUM_DATA.exists():
        pytest.skip(f"the shared flight record is absent ({SLOCUM_DATA}); it lives in ../shared/data")
    argv = ["calibrate-study", "--data", str(SLOCUM_DATA), "--quick"]
    return run_cli_once(tmp_path_factory, CALIBRATE_GROUP, argv, fresh_process=False)  # (a few seconds, 0.2 GB)


@pytest.fixture(autouse=True, scope="session")
def _cli_models_built_once():
    """``glider_casadi.cli.build_model`` memoised for the session: a vehicle equal to one built
    before (a frozen dataclass: every field compared), with the same options and compile settings,
    gets the model built then. Vehicles that cannot be hashed are built every time, and so is the
    model of ``optimize-wing`` (its NLPs, 0.25 GB each, are cached on the model and would stay for
    the session)."""
    from glider_casadi import cli

    original_build, original_optimize = cli.build_model, cli._cmd_optimize
    built: dict = {}
    fresh = threading.local()

    def build_model_once(vehicle, *args, **kwargs):
        key = (
            vehicle,
            args,
            tuple(sorted(kwargs.items())),
            os.environ.get("GLIDER_CASADI_COMPILE"),
            os.environ.get("GLIDER_CASADI_CACHE"),
        )
        try:
            hash(key)
        except TypeError:
            return original_build(vehicle, *args, **kwargs)
        if getattr(fresh, "on", False):
            return original_build(vehicle, *args, **kwargs)
        if key not in built:
            built[key] = original_build(vehicle, *args, **kwargs)
        return built[key]

    def optimize_on_a_fresh_model(args):
        fresh.on = True
        try:
            return original_optimize(args)
        finally:
            fresh.on = False

    patch = pytest.MonkeyPatch()
    patch.setattr(cli, "build_model", build_model_once)
    patch.setattr(cli, "_cmd_optimize", optimize_on_a_fresh_model)
    yield
    patch.undo()
