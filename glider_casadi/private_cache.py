"""The on-disk cache (compiled kernels, generated section tables): private folders and files
of this user, each file written atomically with its SHA-256 recorded beside it, and read back
only when it is still the user's own private regular file whose bytes match the record.

``GLIDER_CASADI_CACHE`` names the cache folder (default: the platform's user cache folder,
``$XDG_CACHE_HOME/glider_casadi`` or ``~/.cache/glider_casadi`` on Linux; see :func:`cache_root`).
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
from pathlib import Path

from glider_casadi.errors import GliderError

FIX = "run `chmod 700` on it (files 600) or set GLIDER_CASADI_CACHE to a private folder"


def cache_root() -> Path:
    """The cache folder: ``GLIDER_CASADI_CACHE``, else the platform's user cache folder from
    platformdirs (on Linux ``$XDG_CACHE_HOME/glider_casadi``, by default ~/.cache/glider_casadi;
    ~/Library/Caches on macOS, %LOCALAPPDATA% on Windows)."""
    explicit = os.environ.get("GLIDER_CASADI_CACHE")
    if explicit:
        return Path(explicit)
    import platformdirs

    return platformdirs.user_cache_path("glider_casadi", appauthor=False)


def private_folder(folder: Path, what: str, error: type[GliderError]) -> Path:
    """``folder``, created 0700 (with its parents) when missing; ``error`` when it cannot be made
    or is not a folder of this user that only the user can write."""
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        info = folder.lstat()
    except OSError as exc:
        raise error(
            f"cannot create the {what} {str(folder)!r}: {exc} (set GLIDER_CASADI_CACHE to a writable folder)"
        ) from None
    check_private(folder, info, what, stat.S_ISDIR(info.st_mode), error)
    return folder


def check_private(path: Path, info: os.stat_result, what: str, right_kind: bool, error: type[GliderError]) -> None:
    """``error`` unless ``path`` (its lstat ``info``) is of the right kind (no symlink), owned by
    this user and not writable by group or others."""
    owner = getattr(os, "getuid", lambda: info.st_uid)()
    if not right_kind or info.st_uid != owner or info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise error(
            f"refusing the {what} {str(path)!r} (mode {stat.filemode(info.st_mode)}, owner uid {info.st_uid}): "
            f"the cache is read only from folders and files of this user (uid {owner}) that group and others "
            f"cannot write; {FIX}"
        )


def digest_path(path: Path) -> Path:
    """Where the SHA-256 of a cached file is recorded."""
    return path.with_name(path.name + ".sha256")


def record_digest(path: Path) -> None:
    """Record the SHA-256 of a file this process has just written (0600, atomically; the file
    itself made owner-only whatever the umask, keeping its execute bit for libraries)."""
    os.chmod(path, 0o700 if path.stat().st_mode & stat.S_IXUSR else 0o600)
    _write_atomic(digest_path(path), (hashlib.sha256(path.read_bytes()).hexdigest() + "\n").encode())


def write_private(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` (0600, atomically, never through a link) and record its SHA-256."""
    _write_atomic(path, data)
    record_digest(path)


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", dir=path.parent)  # (0600, O_EXCL: no link followed)
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def verified_bytes(path: Path, what: str, error: type[GliderError]) -> bytes | None:
    """The bytes of the cached ``path`` when they match its recorded SHA-256; None when the file
    or its record is missing or they do not match (both are then removed, so the entry is made
    anew). ``error`` when either is not the user's own private regular file."""
    record = digest_path(path)
    try:
        for item in (path, record):
            info = item.lstat()
            check_private(item, info, what, stat.S_ISREG(info.st_mode), error)
        data = path.read_bytes()
        expected = record.read_text().strip()
    except FileNotFoundError:
        return None
    if hashlib.sha256(data).hexdigest() != expected:
        for item in (path, record):
            item.unlink(missing_ok=True)
        return None
    return data
