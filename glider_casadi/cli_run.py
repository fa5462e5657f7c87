"""How the ``glider-casadi`` command line runs a parsed command: exit codes, warnings, errors.

Exit codes (:data:`EXIT_CODES`): 0 success; 1 internal error (a bug: one ``internal error`` line,
``GLIDER_CASADI_DEBUG=1`` shows the traceback); 2 usage or input error; 3 infeasible request (the
steady motion or design does not exist: :class:`~glider_casadi.errors.TrimInfeasibleError`,
:class:`~glider_casadi.errors.DesignInfeasibleError`); 4 solver failure
(:class:`~glider_casadi.errors.TrimFailedError`, :class:`~glider_casadi.errors.ManoeuvreError`);
130 interrupted (Ctrl-C). Every error is one line on stderr.

Warnings (``UserWarning`` and its subclasses, ``RuntimeWarning``) are shown once each, as one line
``glider-casadi: warning: ...`` on stderr; deprecation notices of the libraries are for developers
and stay hidden, as Python hides them by default.
"""

from __future__ import annotations

import importlib
import importlib.util
import io
import logging
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from glider_casadi.cli_output import native_output_silenced
from glider_casadi.errors import (
    DesignInfeasibleError,
    GliderError,
    ManoeuvreError,
    ModelError,
    TrimFailedError,
    TrimInfeasibleError,
)

EXIT_OK, EXIT_BUG, EXIT_USAGE, EXIT_INFEASIBLE, EXIT_SOLVER, EXIT_INTERRUPTED = 0, 1, 2, 3, 4, 130
EXIT_CODES = {
    EXIT_OK: "success",
    EXIT_BUG: "internal error (a bug; GLIDER_CASADI_DEBUG=1 shows the traceback)",
    EXIT_USAGE: "usage or input error",
    EXIT_INFEASIBLE: "infeasible request: the steady motion or design does not exist",
    EXIT_SOLVER: "solver failure: a solver did not reach a verified result",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C)",
}


def study(name: str) -> ModuleType:
    """The module ``studies.<name>``. The studies are not installed with the package; they live in
    the checkout beside it (``studies/``), which an editable install or a run from the checkout
    finds (the checkout's root is put on ``sys.path`` when ``studies`` is not importable)."""
    root = Path(__file__).resolve().parents[1]
    if importlib.util.find_spec("studies") is None and (root / "studies" / "__init__.py").exists():
        sys.path.insert(0, str(root))
    try:
        return importlib.import_module(f"studies.{name}")
    except ModuleNotFoundError as exc:
        if exc.name not in ("studies", f"studies.{name}"):
            raise
        raise ModelError(
            f"the study {name!r} lives in the project's checkout (studies/), which this installation does not "
            "have: clone the repository and install it with `python -m pip install -e .`"
        ) from None


def exit_code(exc: GliderError) -> int:
    """The exit status of a refused command: 3 infeasible, 4 solver failure, else 2."""
    if isinstance(exc, TrimInfeasibleError | DesignInfeasibleError):
        return EXIT_INFEASIBLE
    if isinstance(exc, TrimFailedError | ManoeuvreError):
        return EXIT_SOLVER
    return EXIT_USAGE


def one_line(message: object) -> str:
    """``message`` on one line (line breaks and runs of spaces as single spaces)."""
    return " ".join(str(message).split())


def _warning_printer(stream):
    """A ``warnings.showwarning`` that prints one line to the user's stderr: the current
    ``sys.stderr`` (a copy of the terminal's descriptor under :func:`native_output_silenced`), or
    ``stream`` where that context holds Python's stderr back (captured, embedded)."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        target = stream if isinstance(sys.stderr, io.StringIO) else sys.stderr
        print(f"glider-casadi: warning: {one_line(message)} ({category.__name__})", file=target, flush=True)

    return show


class _OneLine(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        return f"glider-casadi: {one_line(record.getMessage())}"


def _log_to(stream) -> logging.Handler:
    """Show the package's INFO log lines (progress of long steps) on the user's stderr;
    ``GLIDER_CASADI_LOG_LEVEL`` (e.g. WARNING, DEBUG) changes the level."""

    class Handler(logging.StreamHandler):
        def emit(self, record: logging.LogRecord) -> None:
            self.setStream(stream if isinstance(sys.stderr, io.StringIO) else sys.stderr)
            super().emit(record)

    handler = Handler(stream)
    handler.setFormatter(_OneLine())
    level = os.environ.get("GLIDER_CASADI_LOG_LEVEL", "INFO").upper()
    handler.setLevel(level if level in logging.getLevelNamesMapping() else "INFO")
    return handler


def with_figure_copies(func: Callable[[Any], int]) -> Callable[[Any], int]:
    """``func`` run inside :func:`glider_casadi.plotting.figure_copies` of a study's --figure-format."""

    def run_command(args) -> int:
        formats = getattr(args, "figure_format", None)
        if not formats:
            return func(args)
        from glider_casadi.plotting import figure_copies

        with figure_copies(*formats):
            return func(args)

    return run_command


def run(func: Callable[[Any], int], args: Any) -> int:
    """Run ``func(args)`` under the command line's contract (module docstring); returns the status."""
    stderr = sys.stderr
    logger = logging.getLogger("glider_casadi")
    handler = _log_to(stderr)
    logger.addHandler(handler)
    previous_level = logger.level
    logger.setLevel(min(handler.level, logging.WARNING))
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"), native_output_silenced():
            warnings.simplefilter("ignore")
            for category in (UserWarning, RuntimeWarning):
                warnings.simplefilter("once", category)
            warnings.showwarning = _warning_printer(stderr)
            return func(args)
    except GliderError as exc:
        print(f"glider-casadi: error: {one_line(exc)}", file=sys.stderr)
        return exit_code(exc)
    except BrokenPipeError:  # output piped into e.g. `head`: stop quietly
        sys.stderr.close()
        return EXIT_OK
    except OSError as exc:  # e.g. --out names a file or an unwritable place
        print(f"glider-casadi: error: {one_line(exc.strerror or exc)}: {exc.filename or ''}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("glider-casadi: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # a bug: one line all the same (GLIDER_CASADI_DEBUG=1 shows the traceback)
        if os.environ.get("GLIDER_CASADI_DEBUG"):
            raise
        print(
            f"glider-casadi: internal error (please report it, with GLIDER_CASADI_DEBUG=1 for the traceback): "
            f"{type(exc).__name__}: {one_line(exc)}",
            file=sys.stderr,
        )
        return EXIT_BUG
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous_level)
