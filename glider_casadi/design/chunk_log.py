"""The append-only log of a sweep's finished chunks beside its checkpoint (``<out>.chunks``).

A finished chunk is appended as one record with one ``os.write`` to a file opened with
``O_APPEND | O_NOFOLLOW`` (mode 0600), so a checkpoint costs the size of the chunk, not of the
sweep; the NetCDF checkpoint itself is rewritten only now and then (and at the end). On resume the
records are replayed over the NetCDF checkpoint (or alone, when the sweep was killed before its
first NetCDF write); a torn last record (killed mid-write) is ignored, a record whose SHA-256 does
not match, or a log of another sweep, is refused. The log is removed when the sweep finishes.

Record layout (little endian): u64 length of the rest; u64 chunk index, u64 payload length, u64
values length; the JSON payload (the chunk's failure messages); the values (float64, rows x
metrics, C order); the SHA-256 of everything after the length.
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
from pathlib import Path

import numpy as np

from glider_casadi.design.sweep_spec import SweepSpec
from glider_casadi.errors import ModelError

MAGIC = b"glider_casadi chunk log 1 "


def chunk_log_path(path: Path) -> Path:
    """The log beside checkpoint ``path``."""
    return path.with_name(path.name + ".chunks")


class ChunkLog:
    """The open log of one sweep (created when missing, its header naming the sweep's fingerprint)."""

    def __init__(self, path: Path, spec: SweepSpec):
        flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
        try:
            self.fd = os.open(path, flags, 0o600)
        except OSError as exc:  # (ELOOP: a symlink planted there)
            raise ModelError(f"cannot open the chunk log {str(path)!r} of the checkpoint: {exc}") from None
        self.path = path
        if os.fstat(self.fd).st_size == 0:
            os.write(self.fd, MAGIC + spec.fingerprint().encode("ascii") + b"\n")

    def append(self, k: int, values: np.ndarray, failures) -> None:
        payload = json.dumps([str(m) for m in failures]).encode("utf-8", "surrogatepass")
        data = np.ascontiguousarray(values, dtype="<f8").tobytes()
        body = struct.pack("<QQQ", k, len(payload), len(data)) + payload + data
        record = body + hashlib.sha256(body).digest()
        os.write(self.fd, struct.pack("<Q", len(record)) + record)

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


def replay_chunk_log(path: Path, spec: SweepSpec, values: np.ndarray, failures: np.ndarray, done: np.ndarray) -> int:
    """Apply the records of the log at ``path`` to ``values``, ``failures`` and ``done``; the
    number of records applied. ModelError for a log of another sweep or an altered record."""
    try:
        with open(path, "rb") as handle:
            blob = handle.read()
    except OSError as exc:
        raise ModelError(f"cannot read the chunk log {str(path)!r}: {exc}") from None
    header = MAGIC + spec.fingerprint().encode("ascii") + b"\n"
    if not blob.startswith(header):
        raise ModelError(
            f"chunk log {str(path)!r} was written by a different sweep (or is no chunk log); remove it or use "
            "another checkpoint path"
        )
    position, applied, n_metrics = len(header), 0, values.shape[1]
    while position + 8 <= len(blob):
        (length,) = struct.unpack_from("<Q", blob, position)
        record = blob[position + 8 : position + 8 + length]
        if len(record) < length or length < 24 + 32:
            break  # a torn last record: the sweep was killed while writing it
        body, digest = record[:-32], record[-32:]
        if hashlib.sha256(body).digest() != digest:
            raise ModelError(f"chunk log {str(path)!r} was altered (a record does not match its digest); remove it")
        k, n_payload, n_data = struct.unpack_from("<QQQ", body)
        rows = spec.chunk(int(k)) if k < spec.n_chunks else range(0)
        if len(rows) == 0 or 24 + n_payload + n_data != len(body) or n_data != 8 * len(rows) * n_metrics:
            raise ModelError(f"chunk log {str(path)!r} holds a record that does not fit this sweep; remove it")
        messages = json.loads(body[24 : 24 + n_payload].decode("utf-8", "surrogatepass"))
        chunk = np.frombuffer(body[24 + n_payload :], dtype="<f8").reshape(len(rows), n_metrics)
        if len(messages) != len(rows) or np.isinf(chunk).any():
            raise ModelError(f"chunk log {str(path)!r} holds a record that does not fit this sweep; remove it")
        values[rows.start : rows.stop] = chunk
        failures[rows.start : rows.stop] = messages
        done[int(k)] = True
        applied += 1
        position += 8 + length
    return applied
