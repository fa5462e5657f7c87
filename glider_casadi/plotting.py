"""Figures from result objects (SimulationResult, TrimPoint, sweep arrays). Agg backend, PNG."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402

from glider_casadi.design.sweep_io import failure_mask  # noqa: E402
from glider_casadi.errors import ModelError  # noqa: E402
from glider_casadi.simulate import SimulationResult  # noqa: E402
from glider_casadi.trim import TrimPoint  # noqa: E402

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

STATE_LABELS = {
    "u": ("surge velocity u", "m/s", 1.0),
    "w": ("heave velocity w", "m/s", 1.0),
    "q": ("pitch rate q", "deg/s", np.degrees(1.0)),
    "theta": ("pitch angle theta", "deg", np.degrees(1.0)),
    "v": ("sway velocity v", "m/s", 1.0),
    "p": ("roll rate p", "deg/s", np.degrees(1.0)),
    "r": ("yaw rate r", "deg/s", np.degrees(1.0)),
    "phi": ("roll angle phi", "deg", np.degrees(1.0)),
    "D": ("depth D", "m", 1.0),
}


def plot_state_history(path: str | Path, runs: dict[str, SimulationResult], state: str, title: str) -> Path:
    """One state's time history for several labelled runs (e.g. both wings)."""
    label, unit, factor = STATE_LABELS[state]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for name, run in runs.items():
        ax.plot(run.t, run.state(state) * factor, label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{label} [{unit}]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    return save_figure(fig, path)


def plot_curves(
    path: str | Path,
    curves: Mapping[str, tuple[ArrayLike, ArrayLike]],
    xlabel: str,
    ylabel: str,
    title: str,
    marker: str = "o-",
) -> Path:
    """Labelled x-y curves on one axis."""
    return plot_panels(path, [(curves, ylabel, title)], xlabel, marker, width=6.4)


def plot_panels(path: str | Path, panels: list[tuple], xlabel: str, marker: str = "o-", width: float = 5.2) -> Path:
    """Side-by-side panels, each (curves by label, y label with unit, title[, own x label]),
    sharing ``xlabel`` unless a panel gives its own; ``width`` [in] per panel."""
    fig, axes = plt.subplots(1, len(panels), figsize=(width * len(panels), 4.2))
    for ax, panel in zip(np.atleast_1d(axes), panels, strict=True):
        curves, ylabel, title = panel[:3]
        for name, (x, y) in curves.items():
            ax.plot(x, y, marker, label=name, markersize=3)
        ax.set_xlabel(panel[3] if len(panel) > 3 else xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_spirals(path: str | Path, spirals: dict[str, TrimPoint], turns: float = 2.0) -> Path:
    """Steady spirals in 3-D (depth down) and from above, with the turning radius in the legend."""
    fig = plt.figure(figsize=(11, 4.8))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    for name, trim in spirals.items():
        t = np.linspace(0.0, turns * 2 * np.pi / abs(trim.yaw_rate), 400)
        track = trim.track(t)
        label = f"{name}: R = {trim.turn_radius:.2f} m"
        ax3.plot(track[:, 1], track[:, 0], -track[:, 2], label=label)
        ax2.plot(track[:, 1], track[:, 0], label=label)
    ax3.set_xlabel("East [m]")
    ax3.set_ylabel("North [m]")
    ax3.set_zlabel("-depth [m]")
    ax3.set_title("steady spiral (3-D)")
    ax2.set_xlabel("East [m]")
    ax2.set_ylabel("North [m]")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_title("steady spiral (top view)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    return save_figure(fig, path)


FIGURE_DPI = 150  # raster figures (PNG); SVG and PDF are vector
FIGURE_FORMATS = ("png", "svg", "pdf")
# formats every saved figure is also written in (a study's --figure-format), see figure_copies
_COPY_FORMATS: ContextVar[tuple[str, ...]] = ContextVar("figure_copy_formats", default=())


@contextmanager
def figure_copies(*formats: str) -> Iterator[None]:
    """Within the block, :func:`save_figure` writes each figure also in ``formats`` ("svg",
    "pdf": vector copies beside the PNG, same name and folder)."""
    bad = [f for f in formats if f not in FIGURE_FORMATS]
    if bad:
        raise ModelError(f"figure formats are {', '.join(FIGURE_FORMATS)}; got {bad}")
    token = _COPY_FORMATS.set(tuple(formats))
    try:
        yield
    finally:
        _COPY_FORMATS.reset(token)


def readable_unit(unit: str) -> str:
    """A UDUNITS-2 unit as a label shows it: ``'m s-1'`` -> ``'m/s'``, ``'s-1'`` -> ``'1/s'``,
    ``'kg m2'`` -> ``'kg m^2'``, ``'1'`` -> ``'-'``."""
    if unit in ("1", ""):
        return "-"
    top: list[str] = []
    bottom: list[str] = []
    for token in unit.split():
        base, power = (token.rstrip("-0123456789") or token), token[len(token.rstrip("-0123456789")) :]
        exponent = int(power) if power not in ("", "-") else 1
        (top if exponent > 0 else bottom).append(base + (f"^{abs(exponent)}" if abs(exponent) != 1 else ""))
    if not bottom:
        return " ".join(top)
    return f"{' '.join(top) or '1'}/{' '.join(bottom) if len(bottom) == 1 else '(' + ' '.join(bottom) + ')'}"


def readable_name(name: str) -> str:
    """A variable or parameter name as words: ``'wing.root_chord'`` -> ``'wing root chord'``."""
    return name.replace(".", " ").replace("_", " ")


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Lay out ``fig``, write it to ``path`` (folders created; PNG at :data:`FIGURE_DPI`, or SVG
    or PDF by the suffix), and in the formats of an enclosing :func:`figure_copies`, and close it."""
    path = Path(path)
    if path.is_dir():  # (also "" and ".": the current folder)
        plt.close(fig)
        raise ModelError(f"cannot write the figure {str(path)!r}: it is a folder, give a file name such as plot.png")
    if path.suffix.lower().lstrip(".") not in FIGURE_FORMATS:
        plt.close(fig)
        raise ModelError(f"figure files are {', '.join(FIGURE_FORMATS)}; got {str(path)!r}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if fig.get_layout_engine() is None:  # (a figure with its own layout engine keeps it)
            fig.tight_layout()
        fig.savefig(path, dpi=FIGURE_DPI)
        for fmt in _COPY_FORMATS.get():  # (vector copies asked for by a study's --figure-format)
            if fmt != path.suffix.lower().lstrip("."):
                fig.savefig(path.with_suffix(f".{fmt}"), dpi=FIGURE_DPI)
    except (OSError, ValueError) as exc:  # (no such folder, not writable, a format matplotlib lacks)
        raise ModelError(f"cannot write the figure {str(path)!r}: {exc}") from None
    finally:
        plt.close(fig)
    return path


def _axis(ds, name: str) -> tuple[np.ndarray, str]:
    """Coordinate values and label, angles shown in degrees."""
    unit = ds[name].attrs.get("units", "1")
    values = np.asarray(ds[name].values, float)
    if unit == "rad":
        return np.degrees(values), f"{readable_name(name)} [deg]"
    return values, f"{readable_name(name)} [{readable_unit(unit)}]"


def sweep_slice(ds: xr.Dataset, names: Mapping[str, float] | None = None, skip: tuple[str, ...] = ()) -> str:
    """The slice a sweep Dataset was cut at, for titles: ``"flight_path_angle = -25 deg,
    speed = 0.3 m s-1"`` from its scalar coordinates (what ``ds.sel(...)`` left; angles in
    degrees), or from ``names`` {coordinate: value [SI]} when given; ``skip`` the plotted ones."""
    if names is None:
        names = {str(c): float(ds[c].values) for c in ds.coords if ds[c].ndim == 0 and c not in skip}
    parts = []
    for name, value in names.items():
        unit = ds[name].attrs.get("units", "1") if name in ds.coords else "1"
        if unit == "rad":
            parts.append(f"{name} = {np.degrees(value):.4g} deg")
        else:
            parts.append(f"{name} = {value:.4g}" + ("" if unit == "1" else f" {unit}"))
    return ", ".join(parts)


def plot_sweep(
    path: str | Path, ds: xr.Dataset, x: str, var: str, y: str | None = None, at: Mapping[str, float] | None = None
) -> Path:
    """A sweep variable over one (curve) or two (filled contours) grid dimensions of a 1-D/2-D
    ``xarray.Dataset`` slice; failed points are hatched (2-D) or marked (1-D), with the units.

    ``at`` {dimension: value [SI, rad]} selects the slice of further dimensions (nearest grid
    values). The title names the slice, from the scalar coordinates left by ``at`` or by the
    caller's ``ds.sel(...)`` (e.g. "at flight_path_angle = -25 deg")."""
    if at:
        unknown = [name for name in at if name not in ds.dims]
        if unknown:
            raise ModelError(f"at= names {unknown}, which are not dimensions of the sweep ({list(ds.dims)})")
        ds = ds.sel(dict(at), method="nearest")
    extra = [d for d in ds[var].dims if d not in (x, y)]
    if extra:
        raise ModelError(
            f"the sweep has further dimensions {extra}: choose a slice with at={{NAME: VALUE}} (SI, radians)"
        )
    data = ds[var]
    failed = failure_mask(ds)
    xs, xlabel = _axis(ds, x)
    values = np.asarray(data.values, float)
    unit = data.attrs.get("units", "1")
    shown, vlabel = (
        (np.degrees(values), f"{readable_name(var)} [deg]")
        if unit == "rad"
        else (values, f"{readable_name(var)} [{readable_unit(unit)}]")
    )
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if y is None:
        ax.plot(xs, shown, "o-")
        bad = np.asarray(failed.values)
        if bad.any():
            floor = np.nanmin(shown) if np.isfinite(shown).any() else 0.0
            ax.plot(xs[bad], np.full(int(bad.sum()), floor), "rx", label="no trim")
            ax.legend()
        ax.set_ylabel(vlabel)
    else:
        ys, ylabel = _axis(ds, y)
        grid = data.transpose(y, x)
        z = np.asarray(grid.values, float)
        z = np.degrees(z) if unit == "rad" else z
        bad = np.asarray(failed.transpose(y, x).values)
        if np.isfinite(z).sum() >= 4 and np.nanmax(z) > np.nanmin(z):
            filled = ax.contourf(xs, ys, np.ma.masked_invalid(z), levels=14, cmap="viridis")
            ax.contour(xs, ys, np.ma.masked_invalid(z), levels=filled.levels, colors="k", linewidths=0.4)
            fig.colorbar(filled, ax=ax, label=vlabel)
        else:
            mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(z), shading="nearest")
            fig.colorbar(mesh, ax=ax, label=vlabel)
        if bad.any():
            ax.contourf(xs, ys, bad.astype(float), levels=[0.5, 1.5], colors="none", hatches=["xx"])
            ax.plot([], [], "s", mfc="none", mec="k", label="no trim (hatched)")
            ax.legend(loc="upper right", fontsize=8)
        ax.set_ylabel(ylabel)
    ax.set_xlabel(xlabel)
    title = f"{readable_name(var)}: {ds.attrs.get('vehicle', '')}, {ds.attrs.get('kind', '')}"
    where = sweep_slice(ds, skip=(x,) + ((y,) if y else ()))
    ax.set_title(title + (f"\nat {where}" if where else ""), fontsize=10 if where else None)
    ax.grid(True, alpha=0.3)
    return save_figure(fig, path)
