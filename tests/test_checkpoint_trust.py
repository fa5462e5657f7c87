"""Checkpoints are written without following planted files and re-verified on resume (issue 26,
item 3): a digest of the values, failures and chunk flags, and a random sample of the finished
chunks recomputed."""

from __future__ import annotations

import hashlib
import math
import os
import struct

import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.design.chunk_log import chunk_log_path
from glider_casadi.design.sweep_io import checkpoint_digest, failure_messages
from glider_casadi.errors import ModelError
from glider_casadi.trim import solve_steady_glide

GRID = {"flight_path_angle": np.radians([-20.0, -24.0, -28.0, -32.0, -36.0])}
OP = {"kind": "glide", "speed": 0.3}
METRICS = ("alpha", "net_buoyancy")


def _interrupted(model, path, after: int, grid=None):
    """A checkpoint of a sweep interrupted at solver call ``after`` (chunks of 2 points); the
    solver returned counts its calls in ``.calls["n"]``."""
    calls = {"n": 0}

    def interrupting(model, **kwargs):
        calls["n"] += 1
        if calls["n"] == after:
            raise KeyboardInterrupt
        return solve_steady_glide(model, **kwargs)

    interrupting.calls = calls  # type: ignore[attr-defined]
    with pytest.raises(KeyboardInterrupt):
        gc.sweep(
            model,
            grid or GRID,
            operating_point=OP,
            metrics=METRICS,
            progress=False,
            chunk_size=2,
            checkpoint=path,
            solve=interrupting,
        )
    return interrupting


def _resume(model, path, solve):
    return gc.sweep(
        model,
        GRID,
        operating_point=OP,
        metrics=METRICS,
        progress=False,
        chunk_size=2,
        checkpoint=path,
        resume=True,
        solve=solve,
    )


def _rewrite(path, edit, keep_digest=True):
    """Edit the checkpoint's Dataset in place (a forger); keep_digest=False recomputes the digest."""
    ds = gc.open_sweep(path)
    edit(ds)
    if not keep_digest:
        values = np.column_stack([ds[m].values.reshape(-1) for m in METRICS])
        ds.attrs["checkpoint_digest"] = checkpoint_digest(values, failure_messages(ds), ds["chunk_done"].values)
    os.remove(path)
    ds.to_netcdf(path, engine="netcdf4")


def test_an_untouched_checkpoint_resumes_to_the_clean_result(model_of, tmp_path):
    model = model_of("slocum-like")
    path = tmp_path / "ok.nc"
    solve = _interrupted(model, path, after=5)
    assert gc.open_sweep(path)["chunk_done"].values.tolist() == [1, 1, 0]
    resumed = _resume(model, path, solve)
    clean = gc.sweep(model, GRID, operating_point=OP, metrics=METRICS, progress=False, chunk_size=2, solve=solve)
    for name in METRICS:
        np.testing.assert_array_equal(resumed[name].values, clean[name].values)


@pytest.mark.parametrize("value", [0.123, math.nan])
def test_an_edited_value_is_refused_by_the_digest(model_of, tmp_path, value):
    model = model_of("slocum-like")
    path = tmp_path / "edited.nc"
    solve = _interrupted(model, path, after=5)
    _rewrite(path, lambda ds: ds["alpha"].values.__setitem__(1, value))
    with pytest.raises(ModelError, match="altered after it was written"):
        _resume(model, path, solve)


def test_an_edit_with_a_forged_digest_is_refused_by_the_recomputed_sample(model_of, tmp_path):
    model = model_of("slocum-like")
    path = tmp_path / "forged.nc"
    solve = _interrupted(model, path, after=5)  # chunks 0 and 1 finished: both are recomputed
    chunk_log_path(path).unlink()  # (else its records, replayed over the file, would undo the edit)
    _rewrite(path, lambda ds: ds["net_buoyancy"].values.__setitem__(2, 0.05), keep_digest=False)
    with pytest.raises(ModelError, match="recomputed does not match"):
        _resume(model, path, solve)


def _forge_log_record(log, k, row, metric, value):
    """Rewrite record k of the chunk log with one value changed and its digest recomputed."""
    blob = bytearray(log.read_bytes())
    header_end = blob.index(b"\n") + 1
    position = header_end
    while True:
        (length,) = struct.unpack_from("<Q", blob, position)
        body = bytes(blob[position + 8 : position + 8 + length - 32])
        index, n_payload, n_data = struct.unpack_from("<QQQ", body)
        if index == k:
            data = np.frombuffer(body[24 + n_payload :], dtype="<f8").copy().reshape(-1, len(METRICS))
            data[row, metric] = value
            body = body[: 24 + n_payload] + data.tobytes()
            blob[position + 8 : position + 8 + length] = body + hashlib.sha256(body).digest()
            log.write_bytes(bytes(blob))
            return
        position += 8 + length


def test_a_forged_chunk_log_record_is_refused_by_the_recomputed_sample(model_of, tmp_path):
    model = model_of("slocum-like")
    path = tmp_path / "log.nc"
    solve = _interrupted(model, path, after=5)
    path.unlink()  # as if killed before any NetCDF write: the log alone holds chunks 0 and 1
    _forge_log_record(chunk_log_path(path), 1, 0, 0, 0.2)
    with pytest.raises(ModelError, match="recomputed does not match"):
        _resume(model, path, solve)


def test_a_killed_sweep_resumes_from_its_chunk_log_alone(model_of, tmp_path):
    """Only the log survives (killed before the first NetCDF rewrite): the finished chunks are
    taken from it (rechecked, not recomputed for the sweep) and the result equals a clean run."""
    model = model_of("slocum-like")
    path = tmp_path / "alone.nc"
    solve = _interrupted(model, path, after=5)
    path.unlink()
    before = solve.calls["n"]
    resumed = _resume(model, path, solve)
    assert solve.calls["n"] - before == 4 + 1  # the recheck of chunks 0 and 1 (2 points each), then chunk 2
    clean = gc.sweep(model, GRID, operating_point=OP, metrics=METRICS, progress=False, chunk_size=2, solve=solve)
    for name in METRICS:
        np.testing.assert_array_equal(resumed[name].values, clean[name].values)
    assert not chunk_log_path(path).exists()  # a finished sweep keeps no log


def test_a_chunk_record_costs_the_chunk_not_the_sweep(model_of, tmp_path):
    """The log grows by the same number of bytes per chunk in a sweep of 5 and of 15 points (the
    NetCDF rewrite of the whole sweep is no longer the per-chunk checkpoint)."""
    model = model_of("slocum-like")
    sizes = []
    for n in (5, 15):
        grid = {"flight_path_angle": np.radians(np.linspace(-20.0, -36.0, n))}
        path = tmp_path / f"size{n}.nc"
        _interrupted(model, path, after=5, grid=grid)
        sizes.append(chunk_log_path(path).stat().st_size)
    assert sizes[0] == sizes[1]  # (two chunks of two points each in both)


def test_planted_symlinks_beside_the_checkpoint_are_not_followed(model_of, tmp_path):
    """Before: a symlink at <out>.tmp got its target overwritten by the checkpoint writer."""
    model = model_of("slocum-like")
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    path = tmp_path / "sweep.nc"
    for name in (path.name + ".tmp", "." + path.name + ".tmp"):
        os.symlink(victim, tmp_path / name)
    gc.sweep(model, GRID, operating_point=OP, metrics=METRICS, progress=False, chunk_size=2, checkpoint=path)
    assert victim.read_text() == "precious"
    assert not path.is_symlink() and "alpha" in gc.open_sweep(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["victim.txt", "sweep.nc", "sweep.nc.tmp", ".sweep.nc.tmp"]
    )  # no temporary folder left behind


def test_a_checkpoint_in_a_missing_folder_is_a_glider_error(model_of, tmp_path):
    with pytest.raises(ModelError, match="cannot (write the sweep file|open the chunk log)"):
        gc.sweep(
            model_of("slocum-like"),
            GRID,
            operating_point=OP,
            metrics=METRICS,
            progress=False,
            checkpoint=tmp_path / "no-such-folder" / "sweep.nc",
        )
