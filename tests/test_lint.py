"""Lint, format and type checks as tests, so that CI fails on a regression: ruff (lint and
format, configured in pyproject.toml) over the tree, mypy over the package, studies and
benchmarks (the files and options in pyproject.toml)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(*command: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *command], cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_ruff_finds_nothing():
    result = _run("ruff", "check", "--no-cache", ".")
    assert result.returncode == 0, result.stdout + result.stderr


def test_ruff_format_changes_nothing():
    result = _run("ruff", "format", "--check", "--no-cache", ".")
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.slow
def test_mypy_finds_nothing(request, tmp_path):
    """mypy's incremental cache is kept in pytest's cache folder (``.pytest_cache/d/mypy``, cleared
    by ``pytest --cache-clear``): a first run checks every file (about 9 CPU-s), later runs only
    the changed files and their dependents (mypy's own invalidation), about 2 CPU-s."""
    cache = getattr(request.config, "cache", None)
    folder = cache.mkdir("mypy") if cache is not None else tmp_path / "mypy_cache"
    result = _run("mypy", "--cache-dir", str(folder))
    assert result.returncode == 0, result.stdout + result.stderr
