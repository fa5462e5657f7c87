"""The paper's claims as maps over the operating point (issue 24): every claim evaluated over a
grid of flight-path angles (and roll-mass angles for the spiral) for every member of the
model-uncertainty band, members combined (polar n_crit x fin size), in three comparisons (the
paper's same span and root chord, equal wing area, equal exposed wing area); one dataset,
``verdicts.nc``, computed through :func:`glider_casadi.sweep`.

At each grid point the rules of :mod:`studies.paper_claims` give a verdict; over the band a point
is "holds" / "does not hold" when every member that has the trims agrees, "unresolved" otherwise
(members without a glide or spiral there are left out and named). Spirals whose
radius is below two hull lengths are on another branch (a tight, near-stalled corkscrew, not the
wide helix the paper compares): they are flagged, and a point where any member is flagged is
"other branch", never mixed into a verdict.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.colors import ListedColormap

from glider_casadi import plotting
from glider_casadi.design import sweep
from glider_casadi.design.metrics import metric_names, register_metric
from glider_casadi.dynamics import GliderModel
from glider_casadi.geometry import exposed_area, planform_area
from glider_casadi.linearize import linearize
from glider_casadi.stability import stability_margins
from glider_casadi.trim import TrimPoint, solve_steady_glide, solve_steady_spiral
from glider_casadi.vehicle import Vehicle
from studies.paper_claims import (
    MATERIAL,
    OPERATING_GAMMA,
    OPERATING_SPEED,
    PAPER,
    SPIRAL_ROLL,
    percentage_verdict,
    study_model,
    wing_of,
)

GAMMA_DEG = {False: (-15.0, -25.0, -35.0, -45.0), True: (-15.0, -25.0, -45.0)}
ROLL_DEG = {False: (15.0, 45.0, 60.0), True: (45.0,)}
COMPARISONS = {
    "paper": "same span and root chord (the paper's)",
    "fair": "same span and wing area",
    "exposed": "same span and exposed wing area (outside the hull)",
}
OTHER_BRANCH_LENGTHS = 2.0  # a spiral radius below this many hull lengths is another branch
SURFACES = ("wing", "horizontal_tail", "vertical_tail")
PERCENT_CLAIMS = (
    "surge_velocity_tapered_pct",
    "heave_velocity_tapered_pct",
    "pitch_angle_tapered_pct",
    "range_tapered_pct",
    "sink_rate_tapered_pct",
)
CLAIMS = (*PERCENT_CLAIMS, "pitch_moment_rectangular_higher", "spiral_radius_rectangular_smaller")
CODES = {"does not hold": 0, "holds": 1, "failed": 2, "other branch": 3}
GLIDE_METRICS = ("speed", "alpha", "theta", "glide_ratio", "sink_rate", "net_buoyancy", "movable_mass_x")
PITCH_METRICS = ("paper_pitch_damping_M_q", "paper_heave_pitch_decay")


# ----------------------------------------------------------------------------- pitch metrics
def _pitch_damping(model: GliderModel, trim: TrimPoint) -> float:
    return float(stability_margins(model, trim).derivatives["M_q_hydro"])


def _heave_pitch_decay(model: GliderModel, trim: TrimPoint) -> float:
    from glider_casadi.stability import modes

    lin = linearize(model, trim, "longitudinal", ("elevator",))
    pitch = [md.eigenvalue.real for md in modes(lin) if md.name.startswith("heave-pitch")]
    return float(max(pitch)) if pitch else float("nan")


def register_pitch_metrics() -> None:
    """The pitch claim's quantities as sweep metrics (once per process)."""
    known = set(metric_names())
    if "paper_pitch_damping_M_q" not in known:
        register_metric(
            "paper_pitch_damping_M_q",
            "kg m^2/s",
            "hydrodynamic pitch-damping derivative M_q at the trim",
            evaluate=_pitch_damping,
            kinds=("glide",),
        )
    if "paper_heave_pitch_decay" not in known:
        register_metric(
            "paper_heave_pitch_decay",
            "1/s",
            "real part of the least-damped heave-pitch mode of the longitudinal model",
            evaluate=_heave_pitch_decay,
            kinds=("glide",),
        )


# ----------------------------------------------------------------------------- band and pairs
def _surfaces(vehicle: Vehicle, **changes: Any) -> Vehicle:
    return dataclasses.replace(
        vehicle,
        **{s: dataclasses.replace(getattr(vehicle, s), **changes) for s in SURFACES if getattr(vehicle, s) is not None},
    )


def _fin(vehicle: Vehicle, factor: float) -> Vehicle:
    fin = vehicle.vertical_tail
    if fin is None:
        return vehicle
    return dataclasses.replace(vehicle, vertical_tail=dataclasses.replace(fin, span=fin.span * factor))


def _polar(vehicle: Vehicle, n_crit: float) -> Vehicle:
    return _surfaces(vehicle, section_model="polar", n_crit=n_crit)


def band_members(quick: bool) -> dict[str, Any]:
    """Members of the band: label -> function of a vehicle giving the variant; the NeuralFoil
    polar at n_crit 9 (XFOIL's average tunnel), 5 and 2 (more turbulent water), the fin size x0.7
    and x1.3, polar n_crit 9 and 2 x fin x1.3, and the far-wake downwash; quick: the
    baseline and the polar at n_crit 2. (The members that do not move the maps at the study's point,
    section lift slope, hull friction and viscous lift, downwash lag, stay in the single-point
    band of :mod:`studies.paper_decisive`: each map member costs about a CPU-second.)"""
    members: dict[str, Any] = {"baseline (thin-airfoil)": lambda v: v}
    if quick:  # a smoke test of the maps (the combined members only in the full run)
        members["polar n_crit 2"] = lambda v: _polar(v, 2.0)
        return members
    for n_crit in (9.0, 5.0, 2.0):
        members[f"polar n_crit {n_crit:g}"] = lambda v, n=n_crit: _polar(v, n)
    for factor in (0.7, 1.3):
        members[f"fin size x{factor:g}"] = lambda v, f=factor: _fin(v, f)
    # combined: the transition assumption with the fin size (the two members that move the
    # spiral most): both ends of n_crit with the larger fin (with the x0.7 fin most spirals of
    # the polar model have no forward solution and cost an IPOPT fallback each, 3.5 CPU-s a pair)
    for n_crit, factor in ((9.0, 1.3), (2.0, 1.3)):
        members[f"polar n_crit {n_crit:g} x fin x{factor:g}"] = lambda v, n=n_crit, f=factor: _fin(_polar(v, n), f)
    members["far-wake downwash"] = lambda v: dataclasses.replace(
        v, downwash="far-wake" if v.downwash != "far-wake" else "datcom"
    )
    return members


def comparison_pair(vehicles: dict[str, Vehicle], comparison: str) -> dict[str, Vehicle]:
    """The pair of a comparison: the presets, or the tapered wing's root chord scaled to the
    rectangular wing's area ("fair") or exposed area ("exposed"; both linear in the root chord)."""
    rect, tapered = wing_of(vehicles["rectangular"]), wing_of(vehicles["tapered"])
    if comparison == "paper":
        return dict(vehicles)
    if comparison == "fair":
        target = float(planform_area(rect.span, rect.root_chord, rect.taper))
        current = float(planform_area(tapered.span, tapered.root_chord, tapered.taper))
    else:
        target, current = float(exposed_area(rect, False)), float(exposed_area(tapered, False))
    wing = dataclasses.replace(tapered, root_chord=tapered.root_chord * target / current)
    return {"rectangular": vehicles["rectangular"], "tapered": dataclasses.replace(vehicles["tapered"], wing=wing)}


# ----------------------------------------------------------------------------- sweeps
def _column(ds: xr.Dataset, name: str) -> np.ndarray:
    return np.asarray(ds[name].values, float)


def _own_glides(model: GliderModel, gammas: np.ndarray, pitch: bool) -> xr.Dataset:
    """Each glider's own glide at the operating speed and neutral elevator over the flight-path angles."""
    metrics = GLIDE_METRICS + (PITCH_METRICS if pitch else ())
    return sweep(
        model,
        {"flight_path_angle": gammas},
        operating_point={"kind": "glide", "speed": OPERATING_SPEED, "elevator": 0.0},
        metrics=list(metrics),
        progress=False,
        chunk_size=len(gammas),
    )


def _controls_by_gamma(own: xr.Dataset, gammas: np.ndarray) -> dict[float, tuple[float, float]]:
    m0, xm = _column(own, "net_buoyancy"), _column(own, "movable_mass_x")
    return {float(g): (float(a), float(b)) for g, a, b in zip(gammas, m0, xm, strict=True)}


def _same_control_glides(model: GliderModel, gammas: np.ndarray, controls: dict) -> xr.Dataset:
    """The glide of ``model`` at the rectangular glider's controls of each flight-path angle."""

    def solve(model, p, warm_start, flight_path_angle):
        m0, xm = controls[float(flight_path_angle)]
        if not (math.isfinite(m0) and math.isfinite(xm)):
            raise_failed("the rectangular glider has no glide at this flight-path angle")
        return solve_steady_glide(model, net_buoyancy=m0, movable_mass_x=xm, elevator=0.0, p=p, warm_start=warm_start)

    return sweep(
        model,
        {"flight_path_angle": gammas},
        operating_point={"kind": "glide"},
        metrics=list(GLIDE_METRICS),
        solve=solve,
        progress=False,
        chunk_size=len(gammas),
    )


def _spirals(model: GliderModel, gammas: np.ndarray, rolls: np.ndarray, controls: dict) -> xr.Dataset:
    """Spirals at each roll-mass angle with the rectangular glider's controls (ballast and sliding
    mass) of its glide at each flight-path angle and a neutral elevator: the turn the paper's
    Fig. 19 starts from the glide (equal controls, as every other claim; forward spirals, whose
    failures are cheap, where the constant-flight-path-angle form scans for other branches)."""

    def solve(model, p, warm_start, flight_path_angle, roll_mass_angle):
        m0, xm = controls[float(flight_path_angle)]
        if not (math.isfinite(m0) and math.isfinite(xm)):
            raise_failed("the rectangular glider has no glide at this flight-path angle")
        return solve_steady_spiral(
            model,
            net_buoyancy=m0,
            movable_mass_x=xm,
            roll_mass_angle=roll_mass_angle,
            elevator=0.0,
            p=p,
            warm_start=warm_start,
        )

    # one warm-start chain per roll-mass angle along the flight-path angles
    return sweep(
        model,
        {"roll_mass_angle": rolls, "flight_path_angle": gammas},
        operating_point={"kind": "spiral"},
        metrics=["turn_radius_magnitude"],
        solve=solve,
        progress=False,
        chunk_size=len(gammas),
    ).transpose("flight_path_angle", "roll_mass_angle", ...)


def raise_failed(why: str) -> None:
    from glider_casadi.errors import TrimFailedError

    raise TrimFailedError(why)


# ----------------------------------------------------------------------------- claims on the grid
def _percent(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return 100.0 * (a / b - 1.0)


def _percent_code(paper: float, ours: float) -> int:
    if not math.isfinite(ours):
        return CODES["failed"]
    return CODES[percentage_verdict(paper, ours)[0]]


def pair_map(models: dict[str, GliderModel], vehicles: dict[str, Vehicle], gammas, rolls, cache: dict) -> dict:
    """Claim values [per gamma (and roll)] and verdict codes of one pair; ``cache`` keeps the
    rectangular glider's sweeps (one vehicle in every comparison)."""
    rect_key = (id(models["rectangular"]), models["rectangular"].p.tobytes())
    if rect_key not in cache:
        own_r = _own_glides(models["rectangular"], gammas, pitch=True)
        controls = _controls_by_gamma(own_r, gammas)
        cache[rect_key] = (own_r, controls, _spirals(models["rectangular"], gammas, rolls, controls))
    own_r, controls, spiral_r = cache[rect_key]
    own_t = _own_glides(models["tapered"], gammas, pitch=True)
    same_t = _same_control_glides(models["tapered"], gammas, controls)
    spiral_t = _spirals(models["tapered"], gammas, rolls, controls)
    v_r, a_r, v_t, a_t = (_column(d, k) for d in (own_r, same_t) for k in ("speed", "alpha"))
    values = {
        "surge_velocity_tapered_pct": _percent(v_t * np.cos(a_t), v_r * np.cos(a_r)),
        "heave_velocity_tapered_pct": _percent(v_t * np.sin(a_t), v_r * np.sin(a_r)),
        "pitch_angle_tapered_pct": _percent(np.abs(_column(same_t, "theta")), np.abs(_column(own_r, "theta"))),
        "range_tapered_pct": _percent(_column(same_t, "glide_ratio"), _column(own_r, "glide_ratio")),  # cot|gamma|
        "sink_rate_tapered_pct": _percent(_column(same_t, "sink_rate"), _column(own_r, "sink_rate")),
        "pitch_damping_rect_over_tapered": _column(own_r, "paper_pitch_damping_M_q")
        / _column(own_t, "paper_pitch_damping_M_q"),
        "pitch_mode_decay_rectangular": _column(own_r, "paper_heave_pitch_decay"),
        "pitch_mode_decay_tapered": _column(own_t, "paper_heave_pitch_decay"),
        "heave_velocity_rectangular_m_s": v_r * np.sin(a_r),
        "heave_velocity_tapered_m_s": v_t * np.sin(a_t),
        "sink_rate_rectangular_m_s": _column(own_r, "sink_rate"),
        "sink_rate_tapered_m_s": _column(same_t, "sink_rate"),
        "spiral_radius_rectangular_m": np.asarray(spiral_r["turn_radius_magnitude"].values, float),
        "spiral_radius_tapered_m": np.asarray(spiral_t["turn_radius_magnitude"].values, float),
    }
    codes = {key: np.array([_percent_code(PAPER[key][0], x) for x in values[key]]) for key in PERCENT_CLAIMS}
    ratio, d_r, d_t = (
        values[k]
        for k in ("pitch_damping_rect_over_tapered", "pitch_mode_decay_rectangular", "pitch_mode_decay_tapered")
    )
    holds = (ratio > 1 + MATERIAL) & (d_r < d_t * (1 + MATERIAL))
    codes["pitch_moment_rectangular_higher"] = np.where(
        np.isfinite(ratio + d_r + d_t), holds.astype(int), CODES["failed"]
    )
    r_r, r_t = values["spiral_radius_rectangular_m"], values["spiral_radius_tapered_m"]
    length = min(v.hull.length for v in vehicles.values())
    other = (r_r < OTHER_BRANCH_LENGTHS * length) | (r_t < OTHER_BRANCH_LENGTHS * length)
    spiral = np.where(r_r < r_t * (1 - MATERIAL), CODES["holds"], CODES["does not hold"])
    spiral = np.where(other, CODES["other branch"], spiral)
    codes["spiral_radius_rectangular_smaller"] = np.where(np.isfinite(r_r + r_t), spiral, CODES["failed"])
    return {"values": values, "codes": codes}


def verdict_maps(vehicles: dict[str, Vehicle], quick: bool) -> xr.Dataset:
    """The verdicts dataset: claim values and verdict codes over (member, comparison, gamma[, roll])."""
    register_pitch_metrics()
    gammas = np.radians(GAMMA_DEG[quick])
    rolls = np.radians(ROLL_DEG[quick])
    members = band_members(quick)
    cache: dict = {}
    results: dict[tuple[str, str], dict] = {}
    for label, variant in members.items():
        for comparison in COMPARISONS:
            pair = {k: variant(v) for k, v in comparison_pair(vehicles, comparison).items()}
            models = {k: study_model(v) for k, v in pair.items()}
            results[label, comparison] = pair_map(models, pair, gammas, rolls, cache)
    return _dataset(results, list(members), gammas, rolls, vehicles)


def _dataset(results: dict, members: list[str], gammas, rolls, vehicles) -> xr.Dataset:
    comparisons = list(COMPARISONS)
    coords = {
        "member": members,
        "comparison": comparisons,
        "flight_path_angle": ("flight_path_angle", np.degrees(gammas), {"units": "degree"}),
        "roll_mass_angle": ("roll_mass_angle", np.degrees(rolls), {"units": "degree"}),
    }
    data_vars: dict[str, Any] = {}
    sample = next(iter(results.values()))
    for key, value in {**sample["values"], **{f"verdict_{k}": v for k, v in sample["codes"].items()}}.items():
        dims = ("member", "comparison", "flight_path_angle") + (("roll_mass_angle",) if np.ndim(value) == 2 else ())
        stacked = np.array(
            [
                [
                    results[m, c]["codes" if key.startswith("verdict_") else "values"][key.removeprefix("verdict_")]
                    for c in comparisons
                ]
                for m in members
            ]
        )
        data_vars[key] = (dims, stacked)
    ds = xr.Dataset(data_vars, coords=coords)
    ds.attrs.update(
        {
            "title": "seed-paper claims over the operating point and the model-uncertainty band",
            "verdict_codes": "; ".join(f"{v} {k}" for k, v in CODES.items()),
            "headline_point": f"flight-path angle {math.degrees(OPERATING_GAMMA):g} deg, roll-mass angle "
            f"{math.degrees(SPIRAL_ROLL):g} deg, baseline member, paper comparison",
            "other_branch": f"spiral radius below {OTHER_BRANCH_LENGTHS:g} hull lengths "
            f"({OTHER_BRANCH_LENGTHS * min(v.hull.length for v in vehicles.values()):.2f} m)",
            "operating_speed_m_s": OPERATING_SPEED,
        }
    )
    return ds


# ----------------------------------------------------------------------------- summaries and figure
def band_verdict(codes: np.ndarray) -> str:
    """One grid point over the band: every member that has the trims the same verdict, else
    "unresolved"; a point where any member is on another spiral branch is "other branch"; members
    without a trim there (no glide or spiral at those controls) are left out ("failed" only when
    none has one; :func:`verdict_regions` names them)."""
    codes = np.asarray(codes).ravel()
    if np.any(codes == CODES["other branch"]):
        return "other branch"
    solved = codes[codes != CODES["failed"]]
    if solved.size == 0:
        return "failed"
    return "holds" if np.all(solved == 1) else "does not hold" if np.all(solved == 0) else "unresolved"


def _ranges(gammas_deg: np.ndarray, labels: list[str]) -> dict[str, str]:
    """For each verdict, the flight-path angles where it stands, as contiguous ranges."""
    out: dict[str, list[str]] = {}
    start = 0
    for k in range(1, len(labels) + 1):
        if k == len(labels) or labels[k] != labels[start]:
            lo, hi = gammas_deg[start], gammas_deg[k - 1]
            out.setdefault(labels[start], []).append(f"{lo:g} deg" if lo == hi else f"{lo:g} ... {hi:g} deg")
            start = k
    return {key: ", ".join(v) for key, v in out.items()}


def verdict_regions(ds: xr.Dataset) -> dict[str, dict[str, Any]]:
    """Per comparison and claim: the band verdict at each flight-path angle (the spiral's over its
    roll-mass angles too: a flight-path angle whose rolls disagree is "unresolved"), the regions
    of each verdict and the verdict at the headline point."""
    gammas = np.asarray(ds.flight_path_angle.values, float)
    out: dict[str, dict[str, Any]] = {}
    for comparison in COMPARISONS:
        rows = {}
        for claim in CLAIMS:
            codes = np.asarray(ds[f"verdict_{claim}"].sel(comparison=comparison).values)
            per_gamma = [band_verdict(codes[:, k]) for k in range(len(gammas))]
            baseline = codes[0]
            head = int(np.argmin(np.abs(gammas - math.degrees(OPERATING_GAMMA))))
            if baseline.ndim == 2:
                rolls = np.asarray(ds.roll_mass_angle.values, float)
                head_code = baseline[head, int(np.argmin(np.abs(rolls - math.degrees(SPIRAL_ROLL))))]
            else:
                head_code = baseline[head]
            members = list(ds.member.values)
            failed = {
                f"{gammas[k]:g}": [members[m] for m in range(len(members)) if np.any(codes[m, k] == CODES["failed"])]
                for k in range(len(gammas))
            }
            rows[claim] = {
                "per_gamma": per_gamma,
                "members_without_trim": {g: m for g, m in failed.items() if m},
                "regions": _ranges(gammas, per_gamma),
                "headline_baseline": {v: k for k, v in CODES.items()}[int(head_code)],
            }
        out[comparison] = rows
    return out


def verdict_map_figure(out_dir: Path, ds: xr.Dataset, comparison: str = "paper") -> Path:
    """Verdict maps: each claim over (flight-path angle x band member), the spiral's at the
    headline roll-mass angle and over (flight-path angle x roll-mass angle) for the baseline; the
    headline point is circled."""
    colours = ListedColormap(["#d62728", "#2ca02c", "#7f7f7f", "#9467bd"])
    gammas = np.asarray(ds.flight_path_angle.values, float)
    rolls = np.asarray(ds.roll_mass_angle.values, float)
    members = list(ds.member.values)
    head_g = int(np.argmin(np.abs(gammas - math.degrees(OPERATING_GAMMA))))
    head_r = int(np.argmin(np.abs(rolls - math.degrees(SPIRAL_ROLL))))
    fig, axes = plt.subplots(2, 4, figsize=(18, 4 + 0.45 * len(members)), constrained_layout=True)
    panels = [*CLAIMS, "spiral over roll"]
    for ax, claim in zip(axes.ravel(), panels, strict=True):
        if claim == "spiral over roll":
            codes = np.asarray(ds["verdict_spiral_radius_rectangular_smaller"].sel(comparison=comparison).values)[0].T
            ax.imshow(codes, cmap=colours, vmin=0, vmax=3, aspect="auto", origin="lower")
            ax.set_yticks(range(len(rolls)), [f"{r:g}" for r in rolls])
            ax.set_ylabel("roll-mass angle [deg]")
            ax.set_title("spiral, baseline member", fontsize=9)
            ax.plot(head_g, head_r, "o", mfc="none", mec="k", ms=14, mew=2)
        else:
            codes = np.asarray(ds[f"verdict_{claim}"].sel(comparison=comparison).values)
            if codes.ndim == 3:
                codes = codes[:, :, head_r]
            ax.imshow(codes, cmap=colours, vmin=0, vmax=3, aspect="auto", origin="upper")
            ax.set_yticks(
                range(len(members)), members if claim in (CLAIMS[0], CLAIMS[4]) else [""] * len(members), fontsize=7
            )
            ax.set_title(claim.replace("_", " "), fontsize=9)
            ax.plot(head_g, 0, "o", mfc="none", mec="k", ms=14, mew=2)
        ax.set_xticks(range(len(gammas)), [f"{g:g}" for g in gammas])
        ax.set_xlabel("flight-path angle [deg]")
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours(i)) for i in range(4)]
    fig.legend(handles, list(CODES), loc="lower right", fontsize=8)
    fig.suptitle(f"Verdict maps, {COMPARISONS[comparison]} (circle: the study's headline point)")
    path = out_dir / f"verdict_map_{comparison}.png"
    return plotting.save_figure(fig, path)


def heave_rows(ds: xr.Dataset) -> list[dict[str, Any]]:
    """Body heave w and sink rate of the baseline paper comparison at each flight-path angle."""
    base = ds.sel(member=ds.member.values[0], comparison="paper")
    rows = []
    for k, gamma in enumerate(ds.flight_path_angle.values):
        rows.append(
            {
                "flight_path_angle_deg": float(gamma),
                "w_rectangular_m_s": float(base.heave_velocity_rectangular_m_s.values[k]),
                "w_tapered_m_s": float(base.heave_velocity_tapered_m_s.values[k]),
                "w_tapered_pct": float(base.heave_velocity_tapered_pct.values[k]),
                "sink_rate_tapered_pct": float(base.sink_rate_tapered_pct.values[k]),
            }
        )
    return rows


def run_verdict_maps(out_dir: Path, vehicles: dict[str, Vehicle], quick: bool) -> tuple[dict[str, Any], list[str]]:
    """Compute the maps, write ``verdicts.nc`` and the figures; (summary for results.json, figure names)."""
    ds = verdict_maps(vehicles, quick)
    path = out_dir / "verdicts.nc"
    ds.to_netcdf(path)
    figures = [verdict_map_figure(out_dir, ds, c).name for c in ("paper", "fair")]
    members = list(ds.member.values)
    summary = {
        "file": path.name,
        "members": members,
        "flight_path_angle_deg": [float(g) for g in ds.flight_path_angle.values],
        "roll_mass_angle_deg": [float(r) for r in ds.roll_mass_angle.values],
        "regions": verdict_regions(ds),
        "heave": heave_rows(ds),
        "other_branch": ds.attrs["other_branch"],
        "spiral_radius_range_m": [
            float(np.nanmin(ds.spiral_radius_rectangular_m.values)),
            float(np.nanmax(ds.spiral_radius_rectangular_m.values)),
        ],
        "wing": {
            c: {k: float(exposed_area(wing_of(v), False)) for k, v in comparison_pair(vehicles, c).items()}
            for c in COMPARISONS
        },
    }
    return summary, figures


__all__ = ["CLAIMS", "CODES", "COMPARISONS", "band_members", "run_verdict_maps", "verdict_maps", "verdict_regions"]
