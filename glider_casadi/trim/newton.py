"""Vectorised Newton iteration for square trim problems, and the optional compiled (C) path.

A Newton *kernel* is one CasADi Function ``step(z, fixed) -> (z - J(z)^-1 r(z), ||r(z)||_inf)``
of a square residual r (k equations, k unknowns), built once per model and problem size. Many
trims are solved together by mapping the step over columns, each column with its own
convergence mask, so a batch costs one CasADi call per iteration instead of one per point.

With a C compiler present, :func:`compile_function` generates C for a kernel, compiles it once
and caches the shared library on disk by a hash of the function (and of the CasADi version);
the interpreted Function is the fallback and gives the same numbers to rounding (1e-12).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import casadi as ca
import numpy as np

from glider_casadi.errors import ModelError

RESIDUAL_STOP = 1e-13  # ||r||_inf of the scaled equations at which a column has converged
STEP_STOP = 1e-15  # relative Newton step below which a column has converged
MAX_ITER = 40
_COMPILE_LOCK = threading.Lock()


def newton_step_function(name: str, residual: ca.Function) -> ca.Function:
    """The Newton step of ``residual(z, fixed) -> r`` (square): ``(z, fixed) -> (z_next, ||r||_inf)``."""
    z = ca.SX.sym("z", residual.size1_in(0))
    fixed = ca.SX.sym("fixed", residual.size1_in(1))
    r = residual(z, fixed)
    return ca.Function(name, [z, fixed], [z - ca.solve(ca.jacobian(r, z), r), ca.norm_inf(r)],
                       ["z", "fixed"], ["z_next", "residual"])


class BufferedFunction:
    """Low-overhead calls of a dense CasADi Function through its evaluation buffer (a few
    microseconds instead of tens per call); one buffer per thread, so it is safe to share."""

    def __init__(self, function: ca.Function):
        self.function = function
        self._local = threading.local()

    def _state(self):
        state = getattr(self._local, "state", None)
        if state is None:
            f = self.function
            buffer, evaluate = f.buffer()
            args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
            results = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
            for i, a in enumerate(args):
                buffer.set_arg(i, memoryview(a))
            for i, r in enumerate(results):
                buffer.set_res(i, memoryview(r))
            state = self._local.state = (buffer, evaluate, args, results)
        return state

    def __call__(self, *inputs) -> list[np.ndarray]:
        """Outputs (copies, flattened column-major) for dense inputs."""
        _, evaluate, args, results = self._state()
        for arg, value in zip(args, inputs):
            arg[:] = np.ravel(value, order="F")
        evaluate()
        return [r.copy() for r in results]


class NewtonKernel:
    """Newton on one step Function (interpreted or compiled): single columns through the
    evaluation buffer, batches through maps cached per batch size."""

    def __init__(self, step: ca.Function):
        self.step = step
        self.single = BufferedFunction(step)
        self._maps: dict[int, ca.Function] = {}
        self._lock = threading.Lock()

    def _mapped(self, n: int) -> ca.Function:
        with self._lock:
            if n not in self._maps:
                if len(self._maps) > 16:
                    self._maps.clear()
                self._maps[n] = self.step if n == 1 else self.step.map(n)
            return self._maps[n]

    def solve_one(self, z0: np.ndarray, fixed: np.ndarray, max_iter: int = MAX_ITER) -> tuple[np.ndarray, bool, int]:
        """Newton from one start z0 (k,) with parameters ``fixed``: (z, converged, iterations)."""
        z = np.array(z0, dtype=float)
        for iteration in range(max_iter):
            z_next, norm = self.single(z, fixed)
            if norm[0] <= RESIDUAL_STOP:
                return z, True, iteration
            if not np.isfinite(z_next).all():
                return z, False, iteration
            tiny = np.abs(z_next - z).max() <= STEP_STOP * (1 + np.abs(z).max())
            z = z_next
            if tiny:
                return z, True, iteration + 1
        return z, False, max_iter

    def solve(self, z0: np.ndarray, fixed: np.ndarray, max_iter: int = MAX_ITER
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Newton from the columns of z0 (k x N) with parameters ``fixed`` (n_f x N).

        Returns (z, converged mask, iterations per column). A column stops when its residual
        norm is below RESIDUAL_STOP, its step is negligible, or it becomes non-finite (failed).
        """
        z = np.array(z0, dtype=float, ndmin=2, copy=True)
        fixed = np.asarray(fixed, dtype=float)
        n = z.shape[1]
        done = np.zeros(n, dtype=bool)
        ok = np.zeros(n, dtype=bool)
        iterations = np.zeros(n, dtype=int)
        for _ in range(max_iter):
            active = np.where(~done)[0]
            if active.size == 0:
                break
            if active.size == 1:
                z_next, norm = self.single(z[:, active[0]], fixed[:, active[0]])
                z_next, norm = z_next.reshape(-1, 1), norm
            else:
                z_next, norm = self._mapped(active.size)(z[:, active], fixed[:, active])
                z_next, norm = np.array(z_next).reshape(z.shape[0], -1), np.array(norm).ravel()
            small = norm <= RESIDUAL_STOP
            ok[active[small]] = done[active[small]] = True
            moving = active[~small]
            step_ok = ~small
            new = z_next[:, step_ok]
            finite = np.all(np.isfinite(new), axis=0)
            done[moving[~finite]] = True
            tiny = (np.abs(new - z[:, moving]).max(axis=0)  # the same test as solve_one
                    <= STEP_STOP * (1 + np.abs(z[:, moving]).max(axis=0))) & finite
            z[:, moving[finite]] = new[:, finite]
            iterations[moving] += 1
            ok[moving[tiny]] = done[moving[tiny]] = True
        return z, ok, iterations


def compiler() -> str | None:
    """Path of a C compiler (``CC``, cc, gcc or clang), None when there is none."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def cache_dir() -> Path:
    """Folder of compiled kernels: ``GLIDER_CASADI_CACHE`` or ~/.cache/glider_casadi."""
    return Path(os.environ.get("GLIDER_CASADI_CACHE", Path.home() / ".cache" / "glider_casadi"))


def compile_function(function: ca.Function) -> ca.Function:
    """``function`` generated as C, compiled (-O1) and loaded, cached on disk by its hash.

    Raises ModelError when no compiler exists or compilation fails (callers fall back to the
    interpreted function)."""
    cc = compiler()
    if cc is None:
        raise ModelError("no C compiler found (set CC, or install cc/gcc/clang) for the compiled path")
    digest = hashlib.sha256((ca.__version__ + function.serialize()).encode()).hexdigest()[:24]
    name = f"gc_{function.name()}_{digest}"
    folder = cache_dir()
    library = folder / f"{name}.so"
    with _COMPILE_LOCK:
        if not library.exists():
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=folder) as tmp:
                renamed = ca.Function(name, function.sx_in(), function.call(function.sx_in()),
                                      function.name_in(), function.name_out())
                generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
                generator.add(renamed)
                generator.generate(f"{tmp}/")
                source = Path(tmp) / f"{name}.c"
                built = Path(tmp) / f"{name}.so"
                result = subprocess.run([cc, "-O1", "-shared", "-fPIC", str(source), "-o", str(built), "-lm"],
                                        capture_output=True, text=True)
                if result.returncode != 0:
                    raise ModelError(f"compiling {function.name()} failed: {result.stderr.strip()[:300]}")
                os.replace(built, library)
    return ca.external(name, str(library))
