"""Glide sweeps of the seed-paper study: sink rate, range and speed over the sliding-mass range
at the rectangular glider's ballast (the paper's Figs. 17-18) and the glide polar over the
ballast range."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi import plotting
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import GliderError
from glider_casadi.trim import TrimPoint, solve_steady_glide
from studies.paper_claims import DIVE_DEPTH_M, GLIDERS


def glide_chain(model: GliderModel, settings: list[dict[str, float]]) -> list[TrimPoint | str]:
    """Forward glides at the given control settings, in order, each warm-started from the last
    one solved and retried cold (whose failure names the reason): per setting the verified
    TrimPoint or the failure ("TrimInfeasibleError: ..."), as a sweep's warm-start chain."""
    out: list[TrimPoint | str] = []
    warm = None
    for controls in settings:
        try:
            try:
                trim = solve_steady_glide(model, warm_start=warm, **controls)
            except GliderError:
                if warm is None:
                    raise
                trim = solve_steady_glide(model, **controls)
        except GliderError as exc:
            out.append(f"{type(exc).__name__}: {exc}")
            continue
        out.append(trim)
        warm = trim
    return out


def glide_sweeps(
    out_dir: Path, models: dict[str, GliderModel], net_buoyancy: float, quick: bool
) -> tuple[dict[str, Any], list[str]]:
    """results.json's ``sweeps`` and the figures: each glider over the sliding-mass range at the
    ballast ``net_buoyancy`` [kg] (sink rate vs glide angle, range per dive, glide polar), and at
    several ballasts (speed vs glide angle); unsolved points are listed in ``failures``."""
    n_x = 6 if quick else 16
    sweep: dict[str, dict[str, list]] = {}
    failures: list[str] = []
    for k in GLIDERS:
        lo, hi = models[k].input_limits()["movable_mass_x"]
        xs = np.linspace(lo, hi, n_x)
        runs = glide_chain(
            models[k], [{"net_buoyancy": net_buoyancy, "elevator": 0.0, "movable_mass_x": x} for x in xs]
        )
        failures += [f"{k} x_p={x:.4f}: {r}" for x, r in zip(xs, runs, strict=True) if isinstance(r, str)]
        trims = [r for r in runs if isinstance(r, TrimPoint)]
        sweep[k] = {
            "movable_mass_x_m": [float(x) for x, r in zip(xs, runs, strict=True) if isinstance(r, TrimPoint)],
            "flight_path_angle_deg": np.degrees([t.flight_path_angle for t in trims]).tolist(),
            "speed_m_s": [t.speed for t in trims],
            "sink_rate_m_s": [t.sink_rate for t in trims],
            "horizontal_speed_m_s": [t.horizontal_speed for t in trims],
        }
    figures = [
        plotting.plot_curves(
            out_dir / "fig17_sink_rate_vs_glide_angle.png",
            {f"{k} wing": (-np.array(sweep[k]["flight_path_angle_deg"]), sweep[k]["sink_rate_m_s"]) for k in GLIDERS},
            "glide angle below horizontal [deg]",
            "sink rate [m/s]",
            f"sink rate vs glide angle at m0 = {1000 * net_buoyancy:.0f} g (paper Fig. 17)",
        ).name,
        plotting.plot_panels(
            out_dir / "fig18_sink_rate_vs_horizontal_range.png",
            [
                (
                    {
                        f"{k} wing": (
                            DIVE_DEPTH_M
                            * np.array(sweep[k]["horizontal_speed_m_s"])
                            / np.array(sweep[k]["sink_rate_m_s"]),
                            sweep[k]["sink_rate_m_s"],
                        )
                        for k in GLIDERS
                    },
                    "sink rate [m/s]",
                    f"horizontal range per {DIVE_DEPTH_M:.0f} m dive (paper Fig. 18)",
                ),
                (
                    {f"{k} wing": (sweep[k]["horizontal_speed_m_s"], sweep[k]["sink_rate_m_s"]) for k in GLIDERS},
                    "sink rate [m/s]",
                    "glide polar: sink rate vs horizontal speed",
                    "horizontal speed [m/s]",
                ),
            ],
            f"horizontal range per {DIVE_DEPTH_M:.0f} m dive [m]",
        ).name,
    ]
    polar: dict[str, dict[str, dict[str, list]]] = {k: {} for k in GLIDERS}
    m0_grid = np.linspace(0.05, 0.25, 3 if quick else 5)
    curves = {}
    for k in GLIDERS:
        lo, hi = models[k].input_limits()["movable_mass_x"]
        xs = np.linspace(lo, hi, n_x)
        for m0 in m0_grid:
            runs = glide_chain(models[k], [{"net_buoyancy": m0, "movable_mass_x": x, "elevator": 0.0} for x in xs])
            failures += [
                f"{k} m0={m0:.3f} x_p={x:.4f}: {r}" for x, r in zip(xs, runs, strict=True) if isinstance(r, str)
            ]
            trims = [r for r in runs if isinstance(r, TrimPoint)]
            gam = (-np.degrees([t.flight_path_angle for t in trims])).tolist()
            spd = [t.speed for t in trims]
            polar[k][f"{m0:.3f}"] = {"glide_angle_deg": gam, "speed_m_s": spd}
            curves[f"{k}, m0 = {1000 * m0:.0f} g"] = (gam, spd)
    figures.append(
        plotting.plot_curves(
            out_dir / "glide_polar_speed_vs_glide_angle.png",
            curves,
            "glide angle below horizontal [deg]",
            "speed [m/s]",
            "glide polar over the ballast range (sliding-mass sweeps)",
        ).name
    )
    return {"sink_vs_angle_same_buoyancy": sweep, "glide_polar": polar, "failures": failures}, figures
