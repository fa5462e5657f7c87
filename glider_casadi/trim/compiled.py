"""Compiled kernels: C generated from a CasADi Function, compiled once and cached on disk by a
hash of the function, CasADi, the architecture (and CPU), the compiler and its flags, loaded
only after it is verified (:func:`compile_function`; :class:`BackgroundCompile` compiles in a
background process).

Nothing is loaded unverified: the cache folder must belong to the user and not be writable by
group or others (it is created 0700); each library's SHA-256 is recorded beside it when it is
built, and a library whose bytes do not match its record (or has none) is never loaded but
rebuilt. The library is hashed from the bytes that are then loaded (a private copy), so it
cannot change between the check and ``dlopen``.
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import casadi as ca

from glider_casadi.errors import ModelError
from glider_casadi.private_cache import cache_root, private_folder, record_digest, verified_bytes


def compiler() -> str | None:
    """Path of a C compiler (``CC``, cc, gcc or clang), None when there is none."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def private_cache_dir() -> Path:
    """The kernel cache folder (:func:`glider_casadi.private_cache.cache_root`), created 0700;
    ModelError when it is not this user's own folder that only the user can write (compiled
    code from it would run in this process)."""
    return private_folder(cache_root(), "kernel cache folder", ModelError)


def _verified_bytes(library: Path) -> bytes | None:
    """The library's bytes when they match their record (see :func:`verified_bytes`)."""
    return verified_bytes(library, "compiled kernel file", ModelError)


@functools.cache
def compile_flags() -> tuple[str, str]:
    """(optimisation flags, the target they build for): ``-O2 -march=native`` on x86-64 Linux when
    the compiler accepts it, the target being the CPU's model and instruction-set flags
    (/proc/cpuinfo) and what ``-march=native`` expands to for the compiler (its -m options), all
    of it in the library hash, so a cache shared by several machines never loads code built for
    another CPU; ``-O1`` (generic code) elsewhere. Native code evaluates the utp-tapered
    Jacobians about 25 % faster. Both with ``-fno-semantic-interposition`` when the compiler
    takes it: CasADi's helpers (casadi_sq, casadi_copy, ...) are global functions, which in a
    shared library are otherwise called through the PLT and never inlined (the utp-tapered
    inverse-spiral kernel: 30 -> 25 us)."""
    cc = compiler()
    flags, target = "-O1", platform.machine()
    if cc is not None and platform.system() == "Linux" and platform.machine() in ("x86_64", "AMD64"):
        native = _native_target(cc)
        if native is not None:
            flags, target = "-O2 -march=native", native
    if cc is not None and _accepts(cc, "-fno-semantic-interposition"):
        flags += " -fno-semantic-interposition"
    return flags, target


def _native_target(cc: str) -> str | None:
    """The CPU's cpuinfo model and flags and what ``cc`` expands ``-march=native`` to, or None when
    either is unknown or the compiler refuses the flag."""
    try:
        info = Path("/proc/cpuinfo").read_text()
        probe = subprocess.run(
            [cc, "-march=native", "-###", "-x", "c", "-c", os.devnull, "-o", os.devnull],
            capture_output=True,
            text=True,
            timeout=60,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    lines = [line for line in info.splitlines() if line.startswith(("model name", "flags"))]
    expanded = sorted(
        {token.strip('"') for token in probe.stderr.split() if token.strip('"').startswith(("-m", "+"))}
    )  # (gcc's -m options, clang's +features)
    if not (lines and probe.returncode == 0 and expanded):
        return None
    return "\n".join([*dict.fromkeys(lines), " ".join(expanded)])


def _accepts(cc: str, flag: str) -> bool:
    """Whether the compiler ``cc`` compiles (an empty file) with ``flag``."""
    try:
        probe = subprocess.run(
            [cc, flag, "-Werror", "-x", "c", "-c", os.devnull, "-o", os.devnull],
            capture_output=True,
            text=True,
            timeout=60,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return probe.returncode == 0


def _library_name(function: ca.Function, serialized: str | None = None) -> str:
    """File stem of the compiled library of ``function``: its name and a hash of it, of CasADi's
    version, of the machine's architecture (and CPU, for native code), of the compiler and its
    flags (a shared home folder may serve several machines). ``serialized``: ``function.serialize()``
    when the caller has it (tens of ms for a large kernel)."""
    flags, cpu = compile_flags()
    version = ca.__version__  # type: ignore[attr-defined]  # (missing from CasADi's stubs)
    text = function.serialize() if serialized is None else serialized
    key = "\n".join([version, platform.machine(), cpu, compiler() or "", flags, text])
    return f"gc_{function.name()}_{hashlib.sha256(key.encode()).hexdigest()[:24]}"


def _load(function: ca.Function, name: str, library: Path) -> ca.Function:
    """The verified compiled library of ``function`` as a CasADi Function (ModelError when it is
    missing, fails its check or does not load)."""
    data = _verified_bytes(library)
    if data is None:
        raise ModelError(
            f"the compiled {function.name()} at {library} is missing or does not match its recorded "
            "SHA-256 (removed; it is rebuilt on next use)"
        )
    copy = Path(tempfile.mkdtemp(prefix="gc-load-")) / library.name  # (0700: the checked bytes are the loaded ones)
    fd = os.open(copy, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o700)
    with os.fdopen(fd, "wb") as out:
        out.write(data)
    try:
        return ca.external(name, str(copy))
    except RuntimeError as exc:
        raise ModelError(
            f"loading the compiled {function.name()} from {library} failed (delete the file to "
            f"rebuild it): {' '.join(str(exc).split())[:200]}"
        ) from None
    finally:
        shutil.rmtree(copy.parent, ignore_errors=True)  # (the mapping stays valid once loaded)


def _compile_command(function: ca.Function, name: str, library: Path) -> str:
    """Generate the C of ``function`` (as ``name``) in a fresh folder beside ``library`` and
    return the shell command that compiles it (:func:`compile_flags`), installs the library
    atomically, keeps the compiler's errors in ``<library>.log`` when it fails, and removes the
    folder in either case (so it completes and cleans up even if this process exits first)."""
    cc = compiler()
    if cc is None:
        raise ModelError("no C compiler found (set CC, or install cc/gcc/clang) for the compiled path")
    try:
        tmp = Path(tempfile.mkdtemp(prefix="build-", dir=library.parent))  # (not named like the C file: CasADi refuses)
    except OSError as exc:
        raise ModelError(
            f"cannot write compiled kernels to {library.parent}: {exc} (set GLIDER_CASADI_CACHE to a writable folder)"
        ) from None
    try:
        inputs = function.mx_in() if function.is_a("MXFunction") else function.sx_in()
        renamed = ca.Function(name, inputs, function.call(inputs), function.name_in(), function.name_out())  # type: ignore[arg-type]  # (SX or MX, matched)
        generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        generator.add(renamed)
        generator.generate(f"{tmp}/")
    except (RuntimeError, OSError) as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise ModelError(f"generating C for {function.name()} failed: {' '.join(str(exc).split())[:300]}") from None
    q = shlex.quote
    source, built, log = (q(str(tmp / f"{name}{ext}")) for ext in (".c", ".so", ".log"))
    return (
        f"if {q(cc)} {compile_flags()[0]} -shared -fPIC {source} -o {built} -lm 2> {log}; "
        f"then mv -f {built} {q(str(library))}; status=$?; "
        f"else status=1; mv -f {log} {q(str(library))}.log; fi; rm -rf {q(str(tmp))}; exit $status"
    )


def _failure(function: ca.Function, library: Path) -> ModelError:
    """The compiler's error of a failed compilation (its log removed)."""
    log = library.parent / f"{library.name}.log"
    try:
        message = log.read_text().strip()[:300]
        log.unlink()
    except OSError:
        message = "no compiler output"
    return ModelError(f"compiling {function.name()} failed: {message or 'no compiler output'}")


def compile_function(function: ca.Function) -> ca.Function:
    """``function`` generated as C, compiled (:func:`compile_flags`) and loaded, cached on disk by its hash.

    Raises ModelError when no compiler exists or compilation or loading fails (callers fall back
    to the interpreted function)."""
    name = _library_name(function)
    library = private_cache_dir() / f"{name}.so"
    with _LOCK:
        if _verified_bytes(library) is None:
            if (
                subprocess.run(_compile_command(function, name, library), shell=True).returncode != 0
                or not library.exists()
            ):
                raise _failure(function, library)
            record_digest(library)
    return _load(function, name, library)


def load_cached(function: ca.Function, serialized: str | None = None) -> ca.Function | None:
    """The compiled ``function`` when its verified library is already in the kernel cache (no
    compiler runs), else None; ModelError when the cache folder is not private or loading fails.
    ``serialized`` as for :func:`_library_name`."""
    name = _library_name(function, serialized)
    library = private_cache_dir() / f"{name}.so"
    if _verified_bytes(library) is None:
        return None
    return _load(function, name, library)


MAX_BACKGROUND_COMPILES = 1  # compiler processes at a time (the other core keeps solving)
# one lock for the queue and every job (reentrant: polling may start the next job)
_LOCK = threading.RLock()
_QUEUED: list[BackgroundCompile] = []  # waiting for a compiler slot, in order of request
_RUNNING: list[BackgroundCompile] = []


def _reset_after_fork() -> None:
    """A forked child neither waits for nor starts its parent's compilations (it only loads
    libraries that appear), and starts with a fresh lock."""
    global _LOCK
    _LOCK = threading.RLock()
    _QUEUED.clear()
    _RUNNING.clear()


os.register_at_fork(after_in_child=_reset_after_fork)


def _pump() -> None:
    """Start queued compilations while fewer than MAX_BACKGROUND_COMPILES compilers run."""
    with _LOCK:
        _RUNNING[:] = [job for job in _RUNNING if job._process is not None and job._process.poll() is None]
        while _QUEUED and len(_RUNNING) < MAX_BACKGROUND_COMPILES:
            job = _QUEUED.pop(0)
            job._start()
            if job._process is not None:
                _RUNNING.append(job)


class BackgroundCompile:
    """:func:`compile_function` with the compiler running as a background process, at most
    MAX_BACKGROUND_COMPILES at a time (queued in order of request): the C is generated when its
    turn comes (on a calling thread, as all CasADi work), :meth:`poll` loads the library once
    the compiler has finished. A library already cached is ready at once. Thread-safe; in a
    forked child it only waits for the library file."""

    def __init__(self, function: ca.Function):
        self.function = function
        self.name = _library_name(function)
        self.library = private_cache_dir() / f"{self.name}.so"
        self._process: subprocess.Popen[bytes] | None = None
        self._error: ModelError | None = None
        self._pid = os.getpid()
        self._started = _verified_bytes(self.library) is not None
        if not self._started:
            with _LOCK:
                _QUEUED.append(self)
            _pump()

    def _start(self) -> None:
        """Generate the C and start the compiler (nothing when the library has appeared since);
        called with the lock held."""
        try:
            if _verified_bytes(self.library) is None:
                self._process = subprocess.Popen(
                    _compile_command(self.function, self.name, self.library),
                    shell=True,
                    stdin=subprocess.DEVNULL,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
        except ModelError as exc:
            self._error = exc
        except OSError as exc:
            self._error = ModelError(f"starting the compiler for {self.function.name()} failed: {exc}")
        self._started = True

    def poll(self) -> ca.Function | None:
        """The compiled Function when ready, None while it waits or compiles; ModelError if it failed."""
        if os.getpid() != self._pid:  # a forked child: the compiler (if any) is the parent's
            return _load(self.function, self.name, self.library) if _verified_bytes(self.library) else None
        with _LOCK:
            if not self._started:
                _pump()
                if not self._started:
                    return None
            if self._error is not None:
                raise self._error
            process = self._process
            if process is not None:
                status = process.poll()
                if status is None:
                    return None
                self._process = None
                if status != 0 or not self.library.exists():
                    self._error = _failure(self.function, self.library)
                    raise self._error
                record_digest(self.library)
        return _load(self.function, self.name, self.library)

    def wait(self, timeout: float | None = None) -> None:
        """Block until the compiler has finished, after the compilations queued before it (each
        at most ``timeout`` s; ModelError beyond)."""
        try:
            while True:
                with _LOCK:
                    started, process = self._started, self._process
                    running = [job._process for job in _RUNNING if job._process is not None]
                if started:
                    break
                for other in running:
                    other.wait(timeout)
                _pump()
            if process is not None:
                process.wait(timeout)
        except subprocess.TimeoutExpired:
            raise ModelError(f"compiling {self.function.name()} took longer than {timeout} s") from None
