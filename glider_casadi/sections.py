"""Section polars: C_l, C_d, C_m of a lifting surface's 2-D section as smooth functions of the
angle of attack and the chord Reynolds number.

Tables over (alpha, Re) come from NeuralFoil (XFOIL-trained, MIT; ``pip install
glider_casadi[neuralfoil]``) for NACA 4-digit sections. The tables of the presets' sections ship
in ``glider_casadi/section_tables/`` (regenerate them with ``python -m glider_casadi.sections
NACA0012 NACA0016``); other sections are generated on first use and cached on disk.

:class:`SectionPolar` turns a table into CasADi B-spline interpolants (interpolating at the
table's nodes, twice differentiable) over (alpha, log10 Re). Between 16 and 26 deg the
coefficients blend (C2 smoothstep) into flat-plate values (C_l = sin 2a, C_d = C_d,min + 2 sin^2 a), so
every angle, including reversed flow, has bounded forces; Reynolds numbers are held at the
table's range.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from glider_casadi.errors import VehicleValidationError
from glider_casadi.private_cache import cache_root, private_folder, verified_bytes, write_private
from glider_casadi.vehicle import canonical_section, section_thickness

TABLE_DIR = Path(__file__).parent / "section_tables"
ALPHA_DEG = np.arange(-30.0, 30.5, 1.0)  # table angles [deg]
LOG10_RE = np.linspace(4.0, 6.5, 16)  # table Reynolds numbers 1e4 ... 3.2e6
BLEND_FROM = math.radians(16.0)  # [rad] |alpha| where the blend into flat-plate values begins
BLEND_TO = math.radians(26.0)  # [rad] |alpha| from which the coefficients are the flat plate's


def naca4_coordinates(section: str, n: int = 161) -> np.ndarray:
    """Closed-trailing-edge coordinates (x, y)/c of a NACA 4-digit section, upper surface from the
    trailing edge to the leading edge, then the lower surface back (cosine spacing)."""
    section_thickness(section, "section")  # validates the name
    digits = canonical_section(section).removeprefix("NACA")
    m, p, t = int(digits[0]) / 100, int(digits[1]) / 10, int(digits[2:]) / 100
    x = (1 - np.cos(np.linspace(0.0, np.pi, n))) / 2
    yt = 5 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    if m > 0:
        front = x < p
        yc = np.where(front, m / p**2 * (2 * p * x - x**2), m / (1 - p) ** 2 * ((1 - 2 * p) + 2 * p * x - x**2))
        slope = np.where(front, 2 * m / p**2 * (p - x), 2 * m / (1 - p) ** 2 * (p - x))
    else:
        yc, slope = np.zeros_like(x), np.zeros_like(x)
    theta = np.arctan(slope)
    upper = np.column_stack([x - yt * np.sin(theta), yc + yt * np.cos(theta)])
    lower = np.column_stack([x + yt * np.sin(theta), yc - yt * np.cos(theta)])
    return np.vstack([upper[::-1], lower[1:]])


def generate_table(
    section: str, alpha_deg: ArrayLike = ALPHA_DEG, log10_re: ArrayLike = LOG10_RE, model_size: str = "xlarge"
) -> dict:
    """A NeuralFoil table of ``section``: CL, CD, CM and the analysis confidence, each
    (n_alpha x n_re), with the grids and the generator's name and version."""
    try:
        import neuralfoil
    except ImportError:
        raise VehicleValidationError(
            f"section {section!r} has no shipped polar table and NeuralFoil is not installed: "
            "pip install 'glider_casadi[neuralfoil]'"
        ) from None
    coordinates = naca4_coordinates(section)
    alpha, log_re = np.meshgrid(np.asarray(alpha_deg, float), np.asarray(log10_re, float), indexing="ij")
    out = neuralfoil.get_aero_from_coordinates(
        coordinates, alpha=alpha.ravel(), Re=10 ** log_re.ravel(), model_size=model_size
    )
    shape = alpha.shape
    return {
        "section": section.upper(),
        "alpha_deg": np.asarray(alpha_deg, float).tolist(),
        "log10_re": np.asarray(log10_re, float).tolist(),
        **{
            key: np.asarray(out[src], float).reshape(shape).tolist()
            for key, src in (("CL", "CL"), ("CD", "CD"), ("CM", "CM"), ("confidence", "analysis_confidence"))
        },
        "generator": f"neuralfoil {getattr(neuralfoil, '__version__', '?')} ({model_size}), NACA 4-digit "
        "coordinates with 161 cosine-spaced points",
    }


def _cache_dir() -> Path:
    return private_folder(cache_root() / "section_tables", "section-table cache folder", VehicleValidationError)


def check_table(table: Any, section: str) -> dict:
    """``table`` when it is a physically plausible polar table of ``section`` (VehicleValidationError
    otherwise, saying what is wrong): the section's name, increasing grids covering -12...12 deg
    and Re 1e4...1e6, finite (n_alpha x n_re) CL, CD, CM; C_d positive and below 1 within
    |alpha| <= 12 deg; at Re >= 2e5 (past the laminar-bubble range) a lift slope near zero lift
    of 2...12 per rad (thin-airfoil theory: 2 pi) and, for a symmetric (NACA 00xx) section, C_l odd in alpha to 0.05."""

    def bad(what: str) -> VehicleValidationError:
        return VehicleValidationError(f"polar table of {section!r}: {what}")

    if not isinstance(table, dict):
        raise bad(f"expected a JSON object, got {type(table).__name__}")
    if str(table.get("section", "")).upper() != section.upper():
        raise bad(f"it is the table of {table.get('section')!r}")
    try:
        alpha = np.asarray(table["alpha_deg"], float)
        log_re = np.asarray(table["log10_re"], float)
        coefficients = {key: np.asarray(table[key], float) for key in ("CL", "CD", "CM")}
    except (KeyError, TypeError, ValueError) as exc:
        raise bad(f"missing or non-numeric entry ({exc})") from None
    for name, grid, lo, hi in (("alpha_deg", alpha, -12.0, 12.0), ("log10_re", log_re, 4.0, 6.0)):
        if grid.ndim != 1 or grid.size < 4 or not np.all(np.diff(grid) > 0) or grid[0] > lo or grid[-1] < hi:
            raise bad(f"{name} must increase and cover [{lo}, {hi}]")
    for key, values in coefficients.items():
        if values.shape != (alpha.size, log_re.size) or not np.all(np.isfinite(values)):
            raise bad(f"{key} must be a finite {alpha.size} x {log_re.size} array")
    inner = np.abs(alpha) <= 12.0
    cd = coefficients["CD"][inner]
    if not (np.all(cd > 0) and np.all(cd < 1)):
        raise bad(f"C_d must be in (0, 1) within |alpha| <= 12 deg, got {cd.min():.3g} ... {cd.max():.3g}")
    high = log_re >= math.log10(2e5)
    near = np.abs(alpha) <= 4.0
    cl = coefficients["CL"]
    slope = np.array([np.polyfit(np.radians(alpha[near]), cl[near, j], 1)[0] for j in np.where(high)[0]])
    if not np.all((slope > 2.0) & (slope < 12.0)):
        raise bad(
            f"the lift slope near zero lift at Re >= 2e5 must be 2...12 per rad, got {slope.min():.3g} ... "
            f"{slope.max():.3g}"
        )
    digits = canonical_section(section).removeprefix("NACA")
    if digits[:2] == "00":
        mirrored = np.array([np.interp(-a, alpha, cl[:, j]) for j in range(log_re.size) for a in alpha[inner]])
        odd = np.abs(cl[inner].T.ravel() + mirrored).max()
        if odd > 0.05:
            raise bad(f"a symmetric section's C_l must be odd in alpha (to 0.05), got an asymmetry of {odd:.3g}")
    return table


def load_table(section: str) -> dict:
    """The polar table of a section: shipped, else cached on disk (its recorded SHA-256 checked),
    else generated (NeuralFoil) and cached; every table passes :func:`check_table`. A cached
    table that fails its hash is made anew; one that fails the physical check is refused."""
    section_thickness(section, "section")  # validates the name
    name = canonical_section(section)
    shipped = TABLE_DIR / f"{name}.json"
    if shipped.exists():
        return check_table(_decoded(shipped.read_bytes(), shipped), name)
    path = _cache_dir() / f"{name}.json"
    data = verified_bytes(path, "cached section table", VehicleValidationError)
    if data is not None:
        return check_table(_decoded(data, path), name)
    table = check_table(generate_table(name), name)
    write_private(path, json.dumps(table).encode())
    return table


def _decoded(data: bytes, path: Path) -> Any:
    try:
        return json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise VehicleValidationError(f"the section table {str(path)!r} is not valid JSON ({exc}); delete it") from None


@dataclass(frozen=True)
class SectionPolar:
    """Smooth C_l, C_d, C_m [-] of one section at angle of attack ``alpha`` [rad] and chord
    Reynolds number ``reynolds`` [-] (floats or CasADi expressions)."""

    section: str
    cl_table: ca.Function
    cd_table: ca.Function
    cm_table: ca.Function
    alpha_range: tuple[float, float]
    re_range: tuple[float, float]
    cd_min: float

    @classmethod
    def from_table(cls, table: dict) -> SectionPolar:
        alpha = np.radians(np.asarray(table["alpha_deg"], float))
        log_re = np.asarray(table["log10_re"], float)
        grid = [alpha, log_re]

        def spline(key: str) -> ca.Function:
            values = np.asarray(table[key], float)
            if values.shape != (alpha.size, log_re.size) or not np.all(np.isfinite(values)):
                raise VehicleValidationError(
                    f"polar table of {table.get('section')!r}: {key} must be a finite "
                    f"{alpha.size} x {log_re.size} array"
                )
            return ca.interpolant(f"{table['section']}_{key}", "bspline", grid, values.ravel(order="F"))

        return cls(
            table["section"],
            spline("CL"),
            spline("CD"),
            spline("CM"),
            (alpha[0], alpha[-1]),
            (10 ** log_re[0], 10 ** log_re[-1]),
            float(np.min(table["CD"])),
        )

    def _arguments(self, alpha, reynolds):
        a = ca.fmin(ca.fmax(alpha, self.alpha_range[0]), self.alpha_range[1])
        log_re = ca.log10(ca.fmin(ca.fmax(reynolds, self.re_range[0]), self.re_range[1]))
        t = ca.fmin(ca.fmax((ca.fabs(alpha) - BLEND_FROM) / (BLEND_TO - BLEND_FROM), 0), 1)
        blend = t**3 * (10 - 15 * t + 6 * t**2)  # C2 smoothstep: exactly the table below BLEND_FROM
        return ca.vertcat(a, log_re), blend

    def cl(self, alpha: Any, reynolds: Any) -> Any:
        """Lift coefficient [-]."""
        args, blend = self._arguments(alpha, reynolds)
        return (1 - blend) * self.cl_table(args) + blend * ca.sin(2 * alpha)

    def cd(self, alpha: Any, reynolds: Any) -> Any:
        """Profile drag coefficient [-]."""
        args, blend = self._arguments(alpha, reynolds)
        return (1 - blend) * self.cd_table(args) + blend * (self.cd_min + 2 * ca.sin(alpha) ** 2)

    def cm(self, alpha: Any, reynolds: Any) -> Any:
        """Quarter-chord pitching moment coefficient [-] (nose-up positive)."""
        args, blend = self._arguments(alpha, reynolds)
        return (1 - blend) * self.cm_table(args) - blend * 0.5 * ca.sin(alpha)  # flat plate: C_N = 2 sin a at mid-chord


@lru_cache(maxsize=32)
def section_polar(section: str) -> SectionPolar:
    """The :class:`SectionPolar` of a NACA 4-digit section, built once per process."""
    return SectionPolar.from_table(load_table(canonical_section(section)))


def main(argv: list[str] | None = None) -> int:
    """Regenerate the shipped tables: ``python -m glider_casadi.sections NACA0012 NACA0016``."""
    names = sys.argv[1:] if argv is None else argv
    TABLE_DIR.mkdir(exist_ok=True)
    for name in names:
        table = generate_table(name)
        (TABLE_DIR / f"{name.upper()}.json").write_text(json.dumps(table))
        print(
            f"wrote {TABLE_DIR / (name.upper() + '.json')}: {len(table['alpha_deg'])} angles x "
            f"{len(table['log10_re'])} Reynolds numbers ({table['generator']})"
        )
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
