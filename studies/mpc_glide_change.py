"""Model predictive control of a glide change with do-mpc, closed loop on the nonlinear model.

The seed glider (utp-tapered) flies the -25 deg glide at 0.3 m/s; the MPC, built on
:func:`glider_casadi.to_do_mpc`, takes it to the -35 deg glide at 0.3 m/s with the buoyancy engine
and the sliding mass inside their ranges (the roll mass and flaps held at zero). The plant is
the full 6-DOF model integrated by :func:`glider_casadi.simulate` over each controller step
(zero-order hold), not do-mpc's own simulator. Needs the ``mpc`` extra (do-mpc).

Run ``main(out_dir, quick)``; writes ``results.json``, ``report.md`` and ``mpc_glide_change.png``.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from glider_casadi import io, plotting
from glider_casadi.dynamics import GliderModel, build_model
from glider_casadi.errors import ControlDesignError
from glider_casadi.interfaces import to_do_mpc
from glider_casadi.simulate import simulate
from glider_casadi.trim import TrimPoint, solve_steady_glide
from glider_casadi.vehicles import load_vehicle

if TYPE_CHECKING:
    import do_mpc

VEHICLE = "utp-tapered"
START_DEG, TARGET_DEG, SPEED = -25.0, -35.0, 0.3
T_STEP = 4.0  # [s] controller period
HORIZON = 15  # steps (60 s)
MOVED = ("net_buoyancy", "movable_mass_x")
# tracking scales: flight-path angle 0.5 deg, speed 5 mm/s, pitch rate 0.5 deg/s
SCALES = {"flight_path_angle": math.radians(0.5), "speed": 0.005}
PITCH_RATE_SCALE = math.radians(0.5)


def build_controller(model: GliderModel, target: TrimPoint, do_mpc_model: do_mpc.model.Model) -> do_mpc.controller.MPC:
    """A do-mpc MPC tracking the target glide's flight-path angle and speed."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import do_mpc

    mpc = do_mpc.controller.MPC(do_mpc_model)
    mpc.settings.n_horizon = HORIZON
    mpc.settings.t_step = T_STEP
    mpc.settings.store_full_solution = False
    mpc.settings.supress_ipopt_output()
    y_target = np.array(model.outputs(target.x, target.u, target.p)).ravel()
    aux = do_mpc_model.aux
    cost = sum(((aux[name] - y_target[model.output_names.index(name)]) / scale) ** 2 for name, scale in SCALES.items())
    cost += (do_mpc_model.x["pitch_rate"] / PITCH_RATE_SCALE) ** 2
    lo, hi = model.input_bounds(target.p)
    near = sum(
        1e-2
        * (
            (do_mpc_model.u[name] - target.u[model.input_index(name)])
            / (hi[model.input_index(name)] - lo[model.input_index(name)])
        )
        ** 2
        for name in MOVED
    )
    mpc.set_objective(mterm=cost, lterm=cost + near)  # the stage cost keeps the inputs near the target's
    mpc.set_rterm(**{name: 1.0 / (hi[model.input_index(name)] - lo[model.input_index(name)]) ** 2 for name in MOVED})
    for i, name in enumerate(model.input_names):
        low, high = (lo[i], hi[i]) if name in MOVED else (target.u[i], target.u[i])
        mpc.bounds["lower", "_u", name] = low
        mpc.bounds["upper", "_u", name] = high
    mpc.setup()
    return mpc


def run_study(quick: bool = False) -> dict[str, Any]:
    model = build_model(load_vehicle(VEHICLE))
    start, target = (
        solve_steady_glide(model, flight_path_angle=math.radians(a), speed=SPEED) for a in (START_DEG, TARGET_DEG)
    )
    steps = 10 if quick else 25
    began = time.process_time()
    mpc = build_controller(model, target, to_do_mpc(model))
    build_s = time.process_time() - began
    x = start.x.copy()
    mpc.x0 = x
    mpc.u0 = start.u
    mpc.set_initial_guess()
    xs = [x.copy()]
    us: list[np.ndarray] = []
    outputs = [np.array(model.outputs(x, start.u, start.p)).ravel()]
    step_s: list[float] = []
    for _ in range(steps):
        tick = time.process_time()
        u = np.array(mpc.make_step(x)).ravel()
        step_s.append(time.process_time() - tick)
        if not mpc.solver_stats.get("success", False):  # never apply an unconverged MPC step silently
            raise ControlDesignError(
                f"do-mpc's NLP failed at t = {len(us) * T_STEP:g} s: {mpc.solver_stats.get('return_status')}"
            )
        x = simulate(model, x, T_STEP, u=u, dt=T_STEP, p=start.p).x[-1]  # plant: the nonlinear model
        xs.append(x.copy())
        us.append(u)
        outputs.append(np.array(model.outputs(x, u, start.p)).ravel())
    ys = np.array(outputs)
    y_target = np.array(model.outputs(target.x, target.u, target.p)).ravel()
    gamma, speed = (ys[:, model.output_names.index(n)] for n in ("flight_path_angle", "speed"))
    g_t, v_t = (y_target[model.output_names.index(n)] for n in ("flight_path_angle", "speed"))
    lo, hi = model.input_bounds()
    return {
        "setup": {
            "vehicle": VEHICLE,
            "start_deg": START_DEG,
            "target_deg": TARGET_DEG,
            "speed_m_s": SPEED,
            "t_step_s": T_STEP,
            "horizon": HORIZON,
            "steps": steps,
            "moved_inputs": MOVED,
            "tracking_scales": {"flight_path_angle_deg": 0.5, "speed_m_s": 0.005},
        },
        "t_s": (np.arange(steps + 1) * T_STEP).tolist(),
        "flight_path_angle_deg": np.degrees(gamma).tolist(),
        "speed_m_s": speed.tolist(),
        "inputs": {name: [float(u[model.input_index(name)]) for u in us] for name in MOVED},
        "target": {
            "flight_path_angle_deg": math.degrees(g_t),
            "speed_m_s": v_t,
            "inputs": {n: float(target.u[model.input_index(n)]) for n in MOVED},
        },
        "final_error": {
            "flight_path_angle_deg": float(math.degrees(gamma[-1] - g_t)),
            "speed_m_s": float(speed[-1] - v_t),
        },
        "inputs_within_limits": bool(all(np.all(u >= lo - 1e-9) and np.all(u <= hi + 1e-9) for u in us)),
        "build_time_s": build_s,
        "mean_step_time_s": float(np.mean(step_s)),
    }


def plot(results: dict[str, Any], path: Path) -> None:
    plt = plotting.plt
    t = np.array(results["t_s"])
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True)
    axes[0].plot(t, results["flight_path_angle_deg"], "o-", ms=3, label="closed loop")
    axes[0].axhline(results["target"]["flight_path_angle_deg"], color="k", ls="--", label="target")
    axes[0].set_ylabel("flight-path angle [deg]")
    axes[1].plot(t, results["speed_m_s"], "o-", ms=3)
    axes[1].axhline(results["target"]["speed_m_s"], color="k", ls="--")
    axes[1].set_ylabel("speed [m/s]")
    for name, factor, unit in (("net_buoyancy", 1e3, "g"), ("movable_mass_x", 1e3, "mm")):
        axes[2].step(t[:-1], np.array(results["inputs"][name]) * factor, where="post", label=f"{name} [{unit}]")
    axes[2].set_xlabel("time [s]")
    axes[2].set_ylabel("inputs")
    axes[0].legend()
    axes[2].legend()
    for ax in axes:
        ax.grid(True, alpha=0.3)
    plotting.save_figure(fig, path)


def write_report(results: dict[str, Any], out: Path) -> None:
    s, err = results["setup"], results["final_error"]
    lines = [
        f"# MPC glide change of {s['vehicle']} (do-mpc)",
        "",
        f"From the {s['start_deg']:+.0f} deg to the {s['target_deg']:+.0f} deg glide at {s['speed_m_s']} m/s: "
        f"do-mpc MPC on `gc.to_do_mpc(model)` (orthogonal collocation, horizon {s['horizon']} x {s['t_step_s']} s), "
        f"moving {', '.join(s['moved_inputs'])} within their ranges; plant: the 6-DOF model by `simulate`.",
        "",
        f"After {s['steps']} steps ({s['steps'] * s['t_step_s']:.0f} s): flight-path angle error "
        f"{err['flight_path_angle_deg']:+.3f} deg, speed error {err['speed_m_s'] * 1e3:+.2f} mm/s; inputs within "
        f"limits: {results['inputs_within_limits']}. MPC set-up {results['build_time_s']:.1f} s, "
        f"{results['mean_step_time_s']:.2f} s CPU per step.",
        "",
        "![closed loop](mpc_glide_change.png)",
    ]
    io.write_report(out / "report.md", lines)


def main(out_dir: str | Path = "results/mpc_glide_change", quick: bool = False) -> dict[str, Any] | None:
    out = Path(out_dir)
    if importlib.util.find_spec("do_mpc") is None:
        print("skipped: do-mpc is not installed (pip install 'glider_casadi[mpc]')", file=sys.stderr)
        return None
    results = run_study(quick)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(io.dumps({**results, "provenance": io.provenance()}) + "\n")
    plot(results, out / "mpc_glide_change.png")
    write_report(results, out)
    print(f"wrote {out / 'report.md'}, {out / 'results.json'} and mpc_glide_change.png", file=sys.stderr)
    return results


if __name__ == "__main__":  # pragma: no cover
    from studies import study_arguments

    out, quick = study_arguments("results/mpc_glide_change")
    main(out, quick=quick)
