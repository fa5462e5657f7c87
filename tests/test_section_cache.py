"""Generated section tables are cached privately and checked before use: the recorded SHA-256
(a tampered cache entry is made anew), and the physics of every table (a valid-looking table
with C_L = 0 or C_D < 0 is refused with the reason, never used)."""

from __future__ import annotations

import copy
import gzip
import hashlib
import json
import os

import numpy as np
import pytest

from glider_casadi import sections
from glider_casadi.errors import VehicleValidationError
from glider_casadi.private_cache import digest_path, write_private

SECTION = "NACA0009"  # not shipped: its table comes from the cache (or NeuralFoil)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache folder and a stand-in generator (the shipped NACA0012 table renamed), which
    counts its calls, so no test needs NeuralFoil."""
    monkeypatch.setenv("GLIDER_CASADI_CACHE", str(tmp_path / "cache"))
    source = sections.read_shipped_table("NACA0012")
    calls = []

    def generate(name, *args, **kwargs):
        calls.append(name)
        return {**copy.deepcopy(source), "section": name}

    monkeypatch.setattr(sections, "generate_table", generate)
    return tmp_path / "cache" / "section_tables", calls, source


def test_a_generated_table_is_cached_with_its_hash_and_reused(cache):
    folder, calls, _ = cache
    first = sections.load_table(SECTION)
    again = sections.load_table(SECTION)
    assert calls == [SECTION] and first == again
    path = folder / f"{SECTION}.json"
    assert oct(folder.stat().st_mode & 0o777) == "0o700" and path.stat().st_mode & 0o077 == 0
    assert len(digest_path(path).read_text().strip()) == 64


def test_a_tampered_cache_entry_is_made_anew(cache):
    folder, calls, _ = cache
    sections.load_table(SECTION)
    path = folder / f"{SECTION}.json"
    table = json.loads(path.read_text())
    table["CL"][30][5][2] += 0.3  # plausible, but not what was generated
    path.write_text(json.dumps(table))
    reloaded = sections.load_table(SECTION)
    assert calls == [SECTION, SECTION] and reloaded["CL"][30][5][2] != table["CL"][30][5][2]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda t: t.update(CL=np.zeros_like(t["CL"]).tolist()), "lift slope"),
        (lambda t: t.update(CD=(-np.asarray(t["CD"])).tolist()), "C_d must be in"),
        (lambda t: t.update(CL=(np.asarray(t["CL"]) + 0.2).tolist()), "odd in alpha"),
        (lambda t: t.update(CM=np.asarray(t["CM"])[:5].tolist()), "CM must be a finite"),
        (lambda t: t.update(section="NACA2412"), "it is the table of"),
        (lambda t: t.update(log10_re=t["log10_re"][::-1]), "log10_re must increase"),
    ],
)
def test_a_physically_wrong_table_is_refused_even_with_a_valid_hash(cache, change, message):
    folder, _, source = cache
    table = {**copy.deepcopy(source), "section": SECTION}
    change(table)
    folder.mkdir(parents=True, mode=0o700)
    write_private(folder / f"{SECTION}.json", json.dumps(table).encode())  # (its hash recorded)
    with pytest.raises(VehicleValidationError, match=message):
        sections.load_table(SECTION)


def test_a_corrupt_entry_with_a_valid_hash_is_a_clear_error(cache):
    folder, _, _ = cache
    folder.mkdir(parents=True, mode=0o700)
    write_private(folder / f"{SECTION}.json", b"{not json")
    with pytest.raises(VehicleValidationError, match="not valid JSON"):
        sections.load_table(SECTION)


def test_a_cache_others_can_write_is_refused(cache):
    folder, calls, _ = cache
    folder.mkdir(parents=True)
    os.chmod(folder, 0o777)
    with pytest.raises(VehicleValidationError, match="refusing the section-table cache folder"):
        sections.load_table(SECTION)
    assert calls == []


def test_the_shipped_tables_pass_their_hash_and_the_physical_check():
    for name in sections.SHIPPED:
        data = sections.shipped_table_path(name).read_bytes()
        assert hashlib.sha256(data).hexdigest() in (sections.TABLE_DIR / "SHA256SUMS").read_text()
        assert sections.check_table(json.loads(gzip.decompress(data)), name)


def test_a_damaged_shipped_table_is_an_error(tmp_path, monkeypatch):
    folder = tmp_path / "tables"
    folder.mkdir()
    source = sections.shipped_table_path("NACA0016").read_bytes()
    (folder / "SHA256SUMS").write_text((sections.TABLE_DIR / "SHA256SUMS").read_text())
    (folder / "NACA0016.json.gz").write_bytes(source[:-1] + bytes([source[-1] ^ 1]))
    monkeypatch.setattr(sections, "TABLE_DIR", folder)
    with pytest.raises(VehicleValidationError, match="SHA256SUMS"):
        sections.load_table("NACA0016")


def test_an_older_format_cache_entry_is_made_anew(cache):
    folder, calls, source = cache
    old = {key: value for key, value in source.items() if key not in ("format", "n_crit")}
    folder.mkdir(parents=True, mode=0o700)
    write_private(folder / f"{SECTION}.json", json.dumps({**old, "section": SECTION}).encode())
    assert sections.load_table(SECTION)["format"] == sections.TABLE_FORMAT and calls == [SECTION]
