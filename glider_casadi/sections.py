"""Section polars: C_l, C_d, C_m of a lifting surface's 2-D section as smooth functions of the
angle of attack, the chord Reynolds number and the transition amplification factor n_crit.

Tables over (alpha, log10 Re, n_crit) come from NeuralFoil (XFOIL-trained, MIT; ``pip install
glider_casadi[neuralfoil]``) for NACA 4-digit sections. The tables of the presets' sections ship
in ``glider_casadi/section_tables/`` as gzipped JSON with their SHA-256 in ``SHA256SUMS``
(regenerate them with ``python -m glider_casadi.sections --regenerate``); other sections are
generated on first use (about 2 s) and cached on disk with their hash.

:class:`SectionPolar` turns a table into tensor-product cubic B-splines (not-a-knot, interpolating
at the table's nodes, twice differentiable) over (alpha, log10 Re, n_crit). The grids are dense
where gliders fly (0.25-0.5 deg in alpha within +-12.5 deg, 1/48 decade at Re 1.6e4 ... 1.3e5 where the
laminar bubble bursts), so that between nodes the spline follows NeuralFoil to 0.02 in C_l and 3 %
in C_d (tests/test_sections.py). Reynolds numbers and n_crit beyond the table saturate C1-smoothly
(a quadratic run-out of width ``RE_RUNOUT`` decades, ``N_CRIT_RUNOUT``); the Reynolds-number floor,
10^2.5 = 316, is far below the chord Reynolds numbers of any glider strip in flight. Between 16 and
26 deg the coefficients blend (C2 smoothstep) into flat-plate values (C_l = sin 2a, C_d = C_d,min +
2 sin^2 a), so every angle, including reversed flow, has bounded forces.
"""

from __future__ import annotations

import gzip
import hashlib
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
from glider_casadi.vehicle import DEFAULT_N_CRIT, canonical_section, section_thickness

TABLE_DIR = Path(__file__).parent / "section_tables"
SHIPPED = ("NACA0012", "NACA0016")  # the presets' sections
TABLE_FORMAT = 2  # 2: (alpha, log10 Re, n_crit) tables; 1 (no key): (alpha, log10 Re) at n_crit 9
# table angles [deg]: 0.25 deg for 6 < |alpha| <= 12.5 (where the bubble moves and bursts), 0.5 deg
# within +-6, 1 deg to 16 (blend start), 2 deg to 26 (beyond it the flat plate's values hold)
_FINE = np.arange(6.25, 12.75, 0.25)
ALPHA_DEG = np.concatenate(
    [np.arange(-26.0, -16.0, 2.0), np.arange(-16.0, -12.5, 1.0), -_FINE[::-1], np.arange(-6.0, 6.25, 0.5), _FINE]
    + [np.arange(13.0, 16.5, 1.0), np.arange(18.0, 26.5, 2.0)]
)
# table Reynolds numbers 316 ... 1e6: 1/48 decade across the bubble-bursting range 1.6e4 ... 1.3e5
LOG10_RE = np.unique(
    np.round(
        np.concatenate(
            [np.arange(2.5, 3.7, 1 / 8), np.arange(3.7, 4.2, 1 / 24), np.arange(4.2, 5.1, 1 / 48)]
            + [np.linspace(5.1, 6.0, 12)]
        ),
        6,
    )
)
N_CRIT = np.array([1.0, 2, 3, 4, 5, 6, 7, 9, 12])  # table n_crit [-] (XFOIL's e^n amplification)
# C_m is smoother and enters only the pitching couple: its spline uses every other angle and every
# third Reynolds number of the table (fewer coefficients in every model graph)
CM_STRIDE = (2, 3)
RE_RUNOUT = 0.25  # [decades] C1 run-out of log10 Re into the table's end values
N_CRIT_RUNOUT = 0.5  # [-] the same for n_crit
BLEND_FROM = math.radians(16.0)  # [rad] |alpha| where the blend into flat-plate values begins
BLEND_TO = math.radians(26.0)  # [rad] |alpha| from which the coefficients are the flat plate's
COEFFICIENTS = ("CL", "CD", "CM")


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


def neuralfoil_coefficients(
    section: str, alpha_deg: ArrayLike, reynolds: ArrayLike, n_crit: ArrayLike, model_size: str = "xlarge"
) -> dict[str, np.ndarray]:
    """NeuralFoil's CL, CD, CM and analysis confidence of ``section`` at the given angles [deg],
    Reynolds numbers and n_crit (broadcast together; VehicleValidationError without NeuralFoil)."""
    try:
        import neuralfoil
    except ImportError:
        raise VehicleValidationError(
            f"section {section!r} has no shipped polar table and NeuralFoil is not installed: "
            "pip install 'glider_casadi[neuralfoil]'"
        ) from None
    a, re, nc = np.broadcast_arrays(
        np.asarray(alpha_deg, float), np.asarray(reynolds, float), np.asarray(n_crit, float)
    )
    out = neuralfoil.get_aero_from_coordinates(
        naca4_coordinates(section), alpha=a.ravel(), Re=re.ravel(), n_crit=nc.ravel(), model_size=model_size
    )
    keys = (*COEFFICIENTS, "analysis_confidence")
    return {key: np.asarray(out[key], float).reshape(a.shape) for key in keys}


def generate_table(
    section: str,
    alpha_deg: ArrayLike = ALPHA_DEG,
    log10_re: ArrayLike = LOG10_RE,
    n_crit: ArrayLike = N_CRIT,
    model_size: str = "xlarge",
) -> dict:
    """A NeuralFoil table of ``section``: CL, CD, CM, each (n_alpha x n_re x n_crit) rounded to 5
    significant digits, with the grids and the generator's name and version."""
    grids = [np.asarray(g, float) for g in (alpha_deg, log10_re, n_crit)]
    alpha, log_re, nc = np.meshgrid(*grids, indexing="ij")
    out = neuralfoil_coefficients(section, alpha, 10**log_re, nc, model_size)
    import neuralfoil

    return {
        "section": section.upper(),
        "format": TABLE_FORMAT,
        "alpha_deg": grids[0].tolist(),
        "log10_re": grids[1].tolist(),
        "n_crit": grids[2].tolist(),
        **{key: _rounded(out[key]).tolist() for key in COEFFICIENTS},
        "generator": f"neuralfoil {getattr(neuralfoil, '__version__', '?')} ({model_size}), NACA 4-digit "
        "coordinates with 161 cosine-spaced points",
    }


def _rounded(values: np.ndarray, digits: int = 5) -> np.ndarray:
    """``values`` to ``digits`` significant digits (a shorter file, 1e-5 relative)."""
    scale = 10.0 ** (digits - 1 - np.floor(np.log10(np.maximum(np.abs(values), 1e-12))))
    return np.round(values * scale) / scale


def _cache_dir() -> Path:
    return private_folder(cache_root() / "section_tables", "section-table cache folder", VehicleValidationError)


def check_table(table: Any, section: str) -> dict:
    """``table`` when it is a physically plausible polar table of ``section`` (VehicleValidationError
    otherwise, saying what is wrong): the section's name, increasing grids covering -12...12 deg,
    Re 5e3...1e6 and n_crit 2...9, finite (n_alpha x n_re x n_crit) CL, CD, CM; C_d positive and
    below 1 within |alpha| <= 12 deg; at Re >= 2e5 (past the laminar-bubble range) a lift slope
    near zero lift of 2...12 per rad (thin-airfoil theory: 2 pi) and, for a symmetric (NACA 00xx)
    section, C_l odd in alpha to 0.05."""

    def bad(what: str) -> VehicleValidationError:
        return VehicleValidationError(f"polar table of {section!r}: {what}")

    if not isinstance(table, dict):
        raise bad(f"expected a JSON object, got {type(table).__name__}")
    if str(table.get("section", "")).upper() != section.upper():
        raise bad(f"it is the table of {table.get('section')!r}")
    try:
        alpha = np.asarray(table["alpha_deg"], float)
        log_re = np.asarray(table["log10_re"], float)
        n_crit = np.asarray(table["n_crit"], float)
        coefficients = {key: np.asarray(table[key], float) for key in COEFFICIENTS}
    except (KeyError, TypeError, ValueError) as exc:
        raise bad(f"missing or non-numeric entry ({exc})") from None
    covers = (("alpha_deg", alpha, -12.0, 12.0), ("log10_re", log_re, math.log10(5e3), 6.0), ("n_crit", n_crit, 2, 9))
    for name, grid, lo, hi in covers:
        if grid.ndim != 1 or grid.size < 4 or not np.all(np.diff(grid) > 0) or grid[0] > lo or grid[-1] < hi:
            raise bad(f"{name} must increase and cover [{lo:.4g}, {hi:.4g}] with at least 4 nodes")
    shape = (alpha.size, log_re.size, n_crit.size)
    for key, values in coefficients.items():
        if values.shape != shape or not np.all(np.isfinite(values)):
            raise bad(f"{key} must be a finite {' x '.join(map(str, shape))} array")
    inner = np.abs(alpha) <= 12.0
    cd = coefficients["CD"][inner]
    if not (np.all(cd > 0) and np.all(cd < 1)):
        raise bad(f"C_d must be in (0, 1) within |alpha| <= 12 deg, got {cd.min():.3g} ... {cd.max():.3g}")
    near = np.abs(alpha) <= 4.0
    cl = coefficients["CL"]
    high = cl[near][:, log_re >= math.log10(2e5)].reshape(int(near.sum()), -1)
    slope = np.polyfit(np.radians(alpha[near]), high, 1)[0]
    if not np.all((slope > 2.0) & (slope < 12.0)):
        raise bad(
            f"the lift slope near zero lift at Re >= 2e5 must be 2...12 per rad, got {slope.min():.3g} ... "
            f"{slope.max():.3g}"
        )
    if canonical_section(section).removeprefix("NACA")[:2] == "00":
        lines = cl.reshape(alpha.size, -1)
        mirrored = np.array([np.interp(-alpha[inner], alpha, line) for line in lines.T]).T
        odd = np.abs(lines[inner] + mirrored).max()
        if odd > 0.05:
            raise bad(f"a symmetric section's C_l must be odd in alpha (to 0.05), got an asymmetry of {odd:.3g}")
    return table


def shipped_table_path(section: str) -> Path:
    """Where the shipped table of a section would be (gzipped JSON)."""
    return TABLE_DIR / f"{canonical_section(section)}.json.gz"


def _shipped_digests() -> dict[str, str]:
    path = TABLE_DIR / "SHA256SUMS"
    if not path.exists():
        return {}
    pairs = (line.split() for line in path.read_text().splitlines() if line.strip())
    return {name: digest for digest, name in pairs}


def read_shipped_table(section: str) -> dict | None:
    """The shipped table of a section after its SHA-256 (recorded in ``SHA256SUMS``) and
    :func:`check_table` pass; None when none ships. A shipped table whose bytes do not match
    its record is an error (a damaged installation), never used."""
    path = shipped_table_path(section)
    if not path.exists():
        return None
    data = path.read_bytes()
    recorded = _shipped_digests().get(path.name)
    actual = hashlib.sha256(data).hexdigest()
    if recorded != actual:
        raise VehicleValidationError(
            f"the shipped section table {str(path)!r} has SHA-256 {actual[:12]}..., its record in SHA256SUMS is "
            f"{(recorded or 'missing')[:12]}...: reinstall glider_casadi or run `python -m glider_casadi.sections "
            "--regenerate`"
        )
    try:
        return check_table(json.loads(gzip.decompress(data)), canonical_section(section))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise VehicleValidationError(f"the shipped section table {str(path)!r} is not gzipped JSON ({exc})") from None


def load_table(section: str) -> dict:
    """The polar table of a section: shipped, else cached on disk (its recorded SHA-256 checked),
    else generated (NeuralFoil) and cached; every table passes :func:`check_table`. A cached
    table that fails its hash, or is of an older format, is made anew; one that fails the
    physical check is refused."""
    section_thickness(section, "section")  # validates the name
    name = canonical_section(section)
    shipped = read_shipped_table(name)
    if shipped is not None:
        return shipped
    path = _cache_dir() / f"{name}.json"
    data = verified_bytes(path, "cached section table", VehicleValidationError)
    if data is not None:
        cached = _decoded(data, path)
        if not (isinstance(cached, dict) and cached.get("format", 1) < TABLE_FORMAT):
            return check_table(cached, name)
    table = check_table(generate_table(name), name)
    write_private(path, json.dumps(table).encode())
    return table


def _decoded(data: bytes, path: Path) -> Any:
    try:
        return json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise VehicleValidationError(f"the section table {str(path)!r} is not valid JSON ({exc}); delete it") from None


def _not_a_knot(nodes: np.ndarray) -> np.ndarray:
    """Knot vector of the cubic not-a-knot spline interpolating at ``nodes`` (scipy's convention)."""
    return np.concatenate([[nodes[0]] * 4, nodes[2:-2], [nodes[-1]] * 4])


def spline_function(name: str, grids: list[np.ndarray], values: np.ndarray) -> ca.Function:
    """A CasADi function x (len(grids)) -> the tensor-product cubic not-a-knot spline that
    interpolates ``values`` (shape of the grids) at the grid nodes; its coefficients come from one
    1-D collocation solve per axis (milliseconds, where CasADi's own bspline interpolant takes
    tens of seconds on these grids). Callable with SX and MX (a call node, not inlined)."""
    from scipy.interpolate import BSpline  # (here: importing glider_casadi stays light)

    coefficients = np.asarray(values, float)
    for axis, nodes in enumerate(grids):
        collocation = BSpline.design_matrix(nodes, _not_a_knot(nodes), 3).toarray()
        moved = np.moveaxis(coefficients, axis, 0)
        solved = np.linalg.solve(collocation, moved.reshape(nodes.size, -1)).reshape(moved.shape)
        coefficients = np.moveaxis(solved, 0, axis)
    knots = [_not_a_knot(nodes).tolist() for nodes in grids]
    spline = ca.Function.bspline(name, knots, coefficients.ravel(order="F").tolist(), [3] * len(grids), 1, {})
    x = ca.MX.sym("x", len(grids))
    return ca.Function(name, [x], [spline(x)], {"never_inline": True})


def saturate(x: Any, lo: float, hi: float, runout: float) -> Any:
    """``x`` held C1-smoothly in [lo, hi]: exactly x within [lo + runout, hi - runout], a
    quadratic run-out (slope 1 -> 0) over ``runout`` on either side of each end, the end value
    beyond."""

    def floor(y, a):  # a + ((y - a + d)^2)/(4 d) between a - d and a + d
        quadratic = a + (y - a + runout) ** 2 / (4 * runout)
        return ca.if_else(y >= a + runout, y, ca.if_else(y <= a - runout, a, quadratic))

    return -floor(-floor(x, lo), -hi)


def _thinned(n: int, stride: int) -> np.ndarray:
    """Every ``stride``-th of n node indices, the last one always kept."""
    return np.unique(np.r_[np.arange(0, n, stride), n - 1])


@dataclass(frozen=True)
class SectionPolar:
    """Smooth C_l, C_d, C_m [-] of one section at angle of attack ``alpha`` [rad], chord Reynolds
    number ``reynolds`` [-] and transition amplification factor ``n_crit`` [-] (floats or CasADi
    expressions)."""

    section: str
    tables: ca.Function  # (alpha [rad], log10 Re, n_crit) -> (C_l, C_d, C_m)
    alpha_range: tuple[float, float]
    log10_re_range: tuple[float, float]
    n_crit_range: tuple[float, float]
    cd_min: float

    @classmethod
    def from_table(cls, table: dict) -> SectionPolar:
        grids = [np.radians(np.asarray(table["alpha_deg"], float))]
        grids += [np.asarray(table[key], float) for key in ("log10_re", "n_crit")]
        shape = tuple(g.size for g in grids)
        values = []
        for key in COEFFICIENTS:
            value = np.asarray(table[key], float)
            if value.shape != shape or not np.all(np.isfinite(value)):
                raise VehicleValidationError(
                    f"polar table of {table.get('section')!r}: {key} must be a finite {' x '.join(map(str, shape))} "
                    "array"
                )
            values.append(value)
        splines = [
            spline_function(f"{table['section']}_{key}", grids, v)
            for key, v in zip(COEFFICIENTS[:2], values[:2], strict=True)
        ]
        rows = [_thinned(grids[0].size, CM_STRIDE[0]), _thinned(grids[1].size, CM_STRIDE[1])]
        coarse = [grids[0][rows[0]], grids[1][rows[1]], grids[2]]
        splines.append(spline_function(f"{table['section']}_CM", coarse, values[2][np.ix_(rows[0], rows[1])]))
        x = ca.MX.sym("x", 3)
        tables = ca.Function(f"{table['section']}_polar", [x], [ca.vertcat(*(s(x) for s in splines))])
        inner = np.abs(grids[0]) <= BLEND_TO
        return cls(
            table["section"],
            tables,
            (grids[0][0], grids[0][-1]),
            (grids[1][0], grids[1][-1]),
            (grids[2][0], grids[2][-1]),
            float(np.min(values[1][inner])),
        )

    def _arguments(self, alpha, reynolds, n_crit):
        a = ca.fmin(ca.fmax(alpha, self.alpha_range[0]), self.alpha_range[1])  # the flat plate's beyond 26 deg
        log_re = saturate(ca.log10(ca.fmax(reynolds, 1e-300)), *self.log10_re_range, RE_RUNOUT)
        nc = saturate(n_crit, *self.n_crit_range, N_CRIT_RUNOUT)
        t = ca.fmin(ca.fmax((ca.fabs(alpha) - BLEND_FROM) / (BLEND_TO - BLEND_FROM), 0), 1)
        blend = t**3 * (10 - 15 * t + 6 * t**2)  # C2 smoothstep: exactly the table below BLEND_FROM
        return ca.vertcat(a, log_re, nc), blend

    def coefficients(self, alpha: Any, reynolds: Any, n_crit: Any = DEFAULT_N_CRIT) -> tuple[Any, Any, Any]:
        """(C_l, C_d, C_m) [-] from one table call (C_m about the quarter chord, nose-up positive)."""
        args, blend = self._arguments(alpha, reynolds, n_crit)
        values = self.tables(args)
        flat = (ca.sin(2 * alpha), self.cd_min + 2 * ca.sin(alpha) ** 2, -0.5 * ca.sin(alpha))
        # flat plate: C_N = 2 sin a at mid-chord
        return tuple((1 - blend) * values[k] + blend * flat[k] for k in range(3))

    def coefficients_batch(self, points: list[tuple[Any, Any, Any]]) -> list[tuple[Any, Any, Any]]:
        """(C_l, C_d, C_m) at each (alpha [rad], reynolds, n_crit) of ``points`` from one call of the
        tables mapped over the points (as :meth:`coefficients`, which it equals)."""
        args, blends = zip(*(self._arguments(*point) for point in points), strict=True)
        values = self._mapped(len(points))(ca.horzcat(*args))
        out = []
        for k, ((alpha, _, _), blend) in enumerate(zip(points, blends, strict=True)):
            flat = (ca.sin(2 * alpha), self.cd_min + 2 * ca.sin(alpha) ** 2, -0.5 * ca.sin(alpha))
            out.append(tuple((1 - blend) * values[i, k] + blend * flat[i] for i in range(3)))
        return out

    def _mapped(self, n: int) -> ca.Function:
        """The tables mapped over n points (3 x n -> 3 x n), one never-inlined call, built once per n."""
        cache = self.__dict__.setdefault("_maps", {})
        if n not in cache:
            x = ca.MX.sym("x", 3, n)
            cache[n] = ca.Function(f"{self.section}_polar_{n}", [x], [self.tables.map(n)(x)], {"never_inline": True})
        return cache[n]

    def cl(self, alpha: Any, reynolds: Any, n_crit: Any = DEFAULT_N_CRIT) -> Any:
        """Lift coefficient [-]."""
        return self.coefficients(alpha, reynolds, n_crit)[0]

    def cd(self, alpha: Any, reynolds: Any, n_crit: Any = DEFAULT_N_CRIT) -> Any:
        """Profile drag coefficient [-]."""
        return self.coefficients(alpha, reynolds, n_crit)[1]

    def cm(self, alpha: Any, reynolds: Any, n_crit: Any = DEFAULT_N_CRIT) -> Any:
        """Quarter-chord pitching moment coefficient [-] (nose-up positive)."""
        return self.coefficients(alpha, reynolds, n_crit)[2]


@lru_cache(maxsize=32)
def section_polar(section: str) -> SectionPolar:
    """The :class:`SectionPolar` of a NACA 4-digit section, built once per process."""
    return SectionPolar.from_table(load_table(canonical_section(section)))


def write_shipped_tables(names: list[str]) -> list[str]:
    """Regenerate the shipped tables of ``names`` (NeuralFoil) and their SHA256SUMS; lines saying what was written."""
    TABLE_DIR.mkdir(exist_ok=True)
    digests = _shipped_digests()
    lines = []
    for section in names:
        name = canonical_section(section)
        table = check_table(generate_table(name), name)
        data = gzip.compress(json.dumps(table, separators=(",", ":")).encode(), compresslevel=9, mtime=0)
        path = shipped_table_path(name)
        path.write_bytes(data)
        digests[path.name] = hashlib.sha256(data).hexdigest()
        lines.append(
            f"wrote {path} ({len(data) / 1024:.0f} kB): {len(table['alpha_deg'])} angles x {len(table['log10_re'])} "
            f"Reynolds numbers x {len(table['n_crit'])} n_crit ({table['generator']})"
        )
    sums = "".join(f"{digest}  {file}\n" for file, digest in sorted(digests.items()))
    (TABLE_DIR / "SHA256SUMS").write_text(sums)
    return lines


def main(argv: list[str] | None = None) -> int:
    """Regenerate the shipped tables: ``python -m glider_casadi.sections --regenerate [NAMES]``
    (default the presets' sections, NACA0012 and NACA0016)."""
    args = sys.argv[1:] if argv is None else argv
    names = [a for a in args if a != "--regenerate"] or list(SHIPPED)
    if "--regenerate" not in args and not [a for a in args if not a.startswith("-")]:
        print(main.__doc__)
        return 2
    for line in write_shipped_tables(names):
        print(line)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
