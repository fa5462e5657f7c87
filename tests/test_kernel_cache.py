"""Nothing compiled is loaded unverified: the kernel cache folder must be the user's own and
private, each library is loaded only when its bytes match the SHA-256 recorded when it was
built (a corrupt or planted library is rebuilt, its code never runs), files are private
whatever the umask. Each check runs in a fresh process (a loaded library stays loaded)."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from glider_casadi.trim.compiled import compiler

pytestmark = pytest.mark.skipif(compiler() is None, reason="no C compiler on this machine: no compiled path")

TRIM = "t = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25), speed=0.3)\nprint(repr(t.u.tolist()))\n"


def _run(cache: Path, body: str, umask: int | None = None) -> list[str]:
    """Standard output lines of ``body`` in a child process using the kernel cache ``cache``."""
    script = (
        "import math, os\n"
        + (f"os.umask({umask})\n" if umask is not None else "")
        + f"os.environ['GLIDER_CASADI_CACHE'] = {str(cache)!r}\n"
        "import glider_casadi as gc\n" + body
    )
    out = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "GLIDER_CASADI_COMPILE": "0"},
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip().splitlines()


COMPILED = "model = gc.build_model(gc.load_vehicle('slocum-like'), compiled=True)\n"
AUTO = (
    "os.environ['GLIDER_CASADI_COMPILE'] = 'auto'\nmodel = gc.build_model(gc.load_vehicle('slocum-like'))\n"
    + TRIM
    + "gc.trim.wait_compiled(model)\n"
)


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, str]:
    """A kernel cache built under umask 000 by a compiled trim, and that trim's inputs."""
    cache = tmp_path_factory.mktemp("built") / "cache"
    return cache, _run(cache, COMPILED + TRIM, umask=0)[-1]


def _copy(built: tuple[Path, str], tmp_path: Path) -> Path:
    cache = tmp_path / "cache"
    shutil.copytree(built[0], cache, symlinks=True)  # (modes kept)
    return cache


def test_cache_files_are_private_whatever_the_umask(built):
    cache = built[0]
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    libraries = list(cache.glob("*.so"))
    assert libraries
    for library in libraries:
        assert stat.S_IMODE(library.stat().st_mode) & 0o077 == 0
        record = library.with_name(library.name + ".sha256")
        assert stat.S_IMODE(record.stat().st_mode) & 0o077 == 0 and len(record.read_text().strip()) == 64


@pytest.mark.slow  # three child processes that rebuild the kernel
def test_a_corrupt_or_planted_library_is_rebuilt_and_its_code_never_runs(built, tmp_path):
    """A library replaced by garbage, or by another valid library with a constructor, fails its
    recorded hash: it is removed and rebuilt, the constructor never runs, the trim is the same."""
    cache, good = _copy(built, tmp_path), built[1]
    libraries = sorted(cache.glob("*.so"))
    marker = tmp_path / "constructor-ran"
    planted_c = tmp_path / "planted.c"
    planted_c.write_text(
        "#include <stdio.h>\n__attribute__((constructor)) static void hit(void) "
        f'{{ FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n'
    )
    planted = tmp_path / "planted.so"
    subprocess.run([str(compiler()), "-shared", "-fPIC", str(planted_c), "-o", str(planted)], check=True)
    libraries[0].write_bytes(planted.read_bytes())
    for library in libraries[1:]:
        library.write_bytes(b"not a library")
    for body in (COMPILED + TRIM, AUTO + TRIM + "print(model.shared.get('compiled_fallback'))\n"):
        lines = _run(cache, body)
        assert not marker.exists()
        u = lines[-2] if body.startswith("os.environ") else lines[-1]
        np.testing.assert_allclose(eval(u), eval(good), rtol=1e-12, atol=1e-15)
    assert all(library.read_bytes() != planted.read_bytes() for library in cache.glob("*.so"))


@pytest.mark.parametrize("mode", [0o777, 0o770])
def test_a_cache_others_can_write_is_refused_with_the_fix(tmp_path, mode):
    """Compiled code from a folder group or others can write is never loaded: compiled=True and
    "auto" fall back to the interpreted kernels and say why (same trim)."""
    cache = tmp_path / "cache"
    cache.mkdir()
    os.chmod(cache, mode)
    lines = _run(cache, AUTO + TRIM + "print(model.shared.get('compiled_fallback'))\n")
    assert "refusing the kernel cache folder" in lines[-1] and "chmod 700" in lines[-1]
    lines = _run(cache, COMPILED + TRIM + "print(model.shared.get('compiled_fallback'))\n")
    assert "refusing the kernel cache folder" in lines[-1]
    assert not list(cache.glob("*.so"))


def test_a_symlinked_library_is_refused(built, tmp_path):
    cache = _copy(built, tmp_path)
    library = sorted(cache.glob("*.so"))[0]
    elsewhere = tmp_path / "elsewhere.so"
    library.rename(elsewhere)
    library.symlink_to(elsewhere)
    lines = _run(cache, COMPILED + TRIM + "print(model.shared.get('compiled_fallback'))\n")
    assert "refusing the compiled kernel file" in lines[-1]
    np.testing.assert_allclose(eval(lines[-2]), eval(built[1]), rtol=1e-12, atol=1e-15)
