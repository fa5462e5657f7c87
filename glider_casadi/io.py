"""Input and output helpers: strict JSON, UDUNITS-2 unit strings for files, provenance (package
version, git commit, vehicle name and hash, UTC time, command)."""

from __future__ import annotations

import json
import math
import re
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np


def json_ready(value: Any) -> Any:
    """Plain JSON data: NumPy scalars and arrays as Python values, dict keys as strings,
    non-finite floats as None (strict JSON has no Infinity or NaN)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``value`` (see :func:`json_ready`)."""
    return json.dumps(json_ready(value), indent=indent, allow_nan=False)


# ----------------------------------------------------------------------------- units in files
_UNIT_TOKEN = re.compile(r"^([A-Za-z_]+)(?:\^?(-?\d+))?$")
_UNIT_ALIASES = {"deg C": "degree_Celsius", "degC": "degree_Celsius", "deg": "degree", "s (unix)": "s"}


def unit_exponents(unit: str) -> dict[str, int]:
    """Base units and their powers of a unit string of this package (``"m/s"``, ``"kg m^2"``,
    ``"1/rad^2"``, ``"kg s m-1"``; ``"-"``, ``"1"`` or ``""`` for dimensionless); raises
    ValueError for a string it cannot read."""
    text = unit.strip()
    if text in ("", "-", "1"):
        return {}
    numerator, _, denominator = text.partition("/")
    if "/" in denominator or "(" in text:
        raise ValueError(f"cannot read the unit {unit!r} (one '/' at most, no parentheses)")
    powers: dict[str, int] = {}
    for part, sign in ((numerator, 1), (denominator, -1)):
        for token in part.split():
            if token == "1":
                continue
            match = _UNIT_TOKEN.match(token)
            if match is None:
                raise ValueError(f"cannot read the unit {unit!r} (token {token!r})")
            base, power = match.group(1), int(match.group(2) or 1)
            powers[base] = powers.get(base, 0) + sign * power
    return {base: n for base, n in powers.items() if n != 0}


def format_unit(powers: dict[str, int]) -> str:
    """A UDUNITS-2 unit string from base units and powers: ``{"m": 1, "s": -1}`` -> ``"m s-1"``
    (positive powers first); ``"1"`` when dimensionless."""
    terms = [f"{b}{n if n != 1 else ''}" for b, n in powers.items() if n > 0]
    terms += [f"{b}{n}" for b, n in powers.items() if n < 0]
    return " ".join(terms) or "1"


def udunits(unit: str) -> str:
    """The UDUNITS-2 spelling (CF ``units``) of a unit string of this package: ``"-"`` -> ``"1"``,
    ``"m/s"`` -> ``"m s-1"``, ``"m^2"`` -> ``"m2"``, ``"deg C"`` -> ``"degree_Celsius"``; ``"rad"``
    stays ``"rad"``. Raises ValueError for a string it cannot read."""
    if unit.strip() in _UNIT_ALIASES:
        return _UNIT_ALIASES[unit.strip()]
    return format_unit(unit_exponents(unit))


def unit_quotient(numerator: str, denominator: str) -> str:
    """The UDUNITS-2 unit of a quantity in ``numerator`` units per ``denominator`` unit
    (``"kg"``, ``"m/s"`` -> ``"kg s m-1"``)."""
    powers = unit_exponents(numerator)
    for base, n in unit_exponents(denominator).items():
        powers[base] = powers.get(base, 0) - n
    return format_unit({b: n for b, n in powers.items() if n != 0})


# ----------------------------------------------------------------------------- provenance
def git_commit(folder: str | Path | None = None) -> str | None:
    """The commit checked out in the git repository whose top level is ``folder`` (default: the
    folder holding the glider_casadi package, i.e. a source checkout), read from ``.git`` without
    running git; None outside a checkout or when it cannot be read (an installed package)."""
    top = Path(__file__).resolve().parents[1] if folder is None else Path(folder)
    git = top / ".git"
    try:
        if git.is_file():  # a worktree or submodule: "gitdir: <path>"
            text = git.read_text().strip()
            if not text.startswith("gitdir:"):
                return None
            git = (top / text.partition(":")[2].strip()).resolve()
        if not git.is_dir():
            return None
        common = git
        if (git / "commondir").is_file():
            common = (git / (git / "commondir").read_text().strip()).resolve()
        head = (git / "HEAD").read_text().strip()
        if not head.startswith("ref:"):
            return head if re.fullmatch(r"[0-9a-f]{40,64}", head) else None
        ref = head.partition(":")[2].strip()
        for base in (git, common):
            if (base / ref).is_file():
                commit = (base / ref).read_text().strip()
                return commit if re.fullmatch(r"[0-9a-f]{40,64}", commit) else None
        packed = common / "packed-refs"
        if packed.is_file():
            for line in packed.read_text().splitlines():
                commit, _, name = line.partition(" ")
                if name.strip() == ref and re.fullmatch(r"[0-9a-f]{40,64}", commit):
                    return commit
    except (OSError, UnicodeDecodeError):
        return None
    return None


def utc_now() -> str:
    """The current time as ISO 8601 UTC, to the second (``2026-01-31T12:00:00Z``)."""
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def vehicle_hash(vehicle_toml: str) -> str:
    """SHA-256 of a vehicle's TOML text (``glider_casadi.vehicles.dumps_vehicle``): equal for
    equal vehicles, so a result can be traced to the exact vehicle it was computed for."""
    import hashlib

    return hashlib.sha256(vehicle_toml.encode()).hexdigest()


def provenance(vehicle: Any = None, command: str | None = None) -> dict[str, str]:
    """What every written result carries: ``glider_casadi_version``, ``git_commit`` ("unknown"
    outside a checkout), ``date_created`` (UTC), ``command`` (default the running process's
    command line) and, for a ``vehicle`` (a Vehicle), ``vehicle`` (its name) and
    ``vehicle_sha256`` (:func:`vehicle_hash` of its TOML)."""
    import sys

    package = sys.modules.get("glider_casadi")  # (imported before any of its modules; no import circle)
    out = {
        "glider_casadi_version": str(getattr(package, "__version__", "unknown")),
        "git_commit": git_commit() or "unknown",
        "date_created": utc_now(),
        "command": command if command is not None else " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
    }
    if vehicle is not None:
        from glider_casadi.vehicles import dumps_vehicle

        out["vehicle"] = vehicle.name
        out["vehicle_sha256"] = vehicle_hash(dumps_vehicle(vehicle))
    return out


def provenance_line(record: dict[str, str]) -> str:
    """A Markdown report's closing line stating its :func:`provenance` (``record``)."""
    parts = [f"{key} {value}" for key, value in record.items() if key != "command"]
    command = record.get("command", "").replace("`", "'")
    return f"*Provenance: {'; '.join(parts)}; command `{command}`.*"


def write_report(path: str | Path, lines: list[str], vehicle: Any = None) -> Path:
    """Write a Markdown report (``lines``) closed by its provenance line (:func:`provenance` of
    ``vehicle``): package version, git commit, date, command. Returns the path."""
    path = Path(path)
    path.write_text("\n".join([*lines, "", provenance_line(provenance(vehicle))]) + "\n")
    return path
