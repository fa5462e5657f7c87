"""The ``glider-casadi`` command line.

Subcommands: ``vehicles``, ``show``, ``trim glide``, ``trim spiral``, ``linearize``, ``lqr``,
``optimize-wing``, ``sweep``, ``plot-sweep``, ``design-study``, ``calibrate-study``, ``reproduce-paper``.
Degrees at this edge, SI/radians inside (:data:`UNITS_RULE`).
Every error from glider_casadi is printed as one line on stderr; exit codes 2 (usage), 3
(infeasible), 4 (solver failure): :mod:`glider_casadi.cli_run`.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from glider_casadi.cli_output import metrics_table, print_json_or_table, print_tree, vehicle_summary
from glider_casadi.cli_run import EXIT_CODES, run, study, with_figure_copies
from glider_casadi.cli_sweep import cmd_plot_sweep, cmd_sweep
from glider_casadi.cli_units import (
    UNITS_RULE,
    constraint_in_si,
    design_bounds,
    lqr_weights,
    shown_parameter,
)
from glider_casadi.design.optimize import optimize_glide_design
from glider_casadi.dynamics import build_model
from glider_casadi.errors import CalibrationError, ModelError
from glider_casadi.io import dumps as strict_json
from glider_casadi.linearize import linearize
from glider_casadi.stability import design_lqr
from glider_casadi.trim import solve_steady_glide, solve_steady_spiral
from glider_casadi.vehicles import load_vehicle, preset_names


def _cmd_vehicles(args) -> int:
    for name in preset_names():
        vehicle = load_vehicle(name)
        print(f"{name:18s} {vehicle.hydro_kind:15s} {vehicle.description}")
    return 0


def _cmd_show(args) -> int:
    summary = vehicle_summary(args.vehicle)
    if args.json:
        print(strict_json(summary))
    else:
        print_tree(summary)
    return 0


def _trim_from_args(args):
    """Solve the glide or spiral a ``trim``-style command line asks for."""
    model = build_model(load_vehicle(args.vehicle))
    rad = lambda v: None if v is None else math.radians(v)  # noqa: E731
    kind = getattr(args, "kind", "glide")
    if kind == "spiral":
        return model, solve_steady_spiral(
            model,
            net_buoyancy=args.net_buoyancy,
            movable_mass_x=args.movable_mass_x,
            roll_mass_angle=rad(args.roll_mass_angle),
            rudder=rad(args.rudder),
            elevator=rad(args.elevator),
            turn_radius=args.turn_radius,
            flight_path_angle=rad(args.flight_path_angle),
            speed=args.speed,
            bank_angle=rad(getattr(args, "bank_angle", None)),
            direction={"port": -1, "starboard": 1, None: None}[args.direction],
        )
    free = tuple(args.free.split(",")) if getattr(args, "free", None) else None
    return model, solve_steady_glide(
        model,
        flight_path_angle=rad(args.flight_path_angle),
        speed=args.speed,
        pitch=rad(getattr(args, "pitch", None)),
        net_buoyancy=args.net_buoyancy,
        movable_mass_x=args.movable_mass_x,
        elevator=rad(args.elevator),
        free=free,
        moment_balance=not getattr(args, "no_moment_balance", False),
    )


def _cmd_trim(args) -> int:
    _, trim = _trim_from_args(args)
    print_json_or_table(trim.to_json(), args.json)
    return 0


def _add_trim_arguments(p: argparse.ArgumentParser, spiral: bool) -> None:
    p.add_argument("--vehicle", required=True, help="preset name or TOML path")
    p.add_argument("--flight-path-angle", type=float, help="flight-path angle [deg], negative descending")
    p.add_argument("--speed", type=float, help="speed through the water [m/s]")
    p.add_argument("--net-buoyancy", type=float, help="net buoyancy [kg], positive heavy")
    p.add_argument("--movable-mass-x", type=float, help="sliding-mass x position in the body frame [m]")
    p.add_argument("--elevator", type=float, help="elevator angle [deg], positive nose-down")
    if not spiral:
        p.add_argument("--pitch", type=float, help="pitch angle [deg] (with any consistent other targets)")
        p.add_argument(
            "--free",
            help="controls solved for, comma-separated (default: as many as needed of "
            "net_buoyancy,movable_mass_x,elevator), e.g. net_buoyancy,elevator",
        )
        p.add_argument(
            "--no-moment-balance",
            action="store_true",
            help="impose surge and heave only (the operators' steady-flight model)",
        )
    if spiral:
        p.add_argument("--roll-mass-angle", type=float, help="roll-mass angle about body x [deg]")
        p.add_argument("--rudder", type=float, help="rudder angle [deg], positive nose-to-starboard")
        p.add_argument("--turn-radius", type=float, help="turning radius [m] (inverse spiral)")
        p.add_argument("--bank-angle", type=float, help="bank (roll) angle phi [deg], positive starboard down")
        p.add_argument(
            "--direction",
            choices=("starboard", "port"),
            default=None,
            help="turn direction of an inverse spiral (default starboard)",
        )
    p.add_argument("--json", action="store_true", help="print JSON")


def _linear_from_args(args, paper_input: bool = False):
    model, trim = _trim_from_args(args)
    inputs = tuple(args.inputs.split(",")) if args.inputs else None
    if inputs is None and paper_input and args.reduce == "longitudinal" and "elevator" in model.input_names:
        inputs = ("elevator",)  # the seed paper's LQR input
    return model, linearize(model, trim, args.reduce, inputs=inputs)


def _cmd_linearize(args) -> int:
    _, lin = _linear_from_args(args)
    eig = lin.eigenvalues()
    print_json_or_table(
        {
            "A": lin.A.tolist(),
            "B": lin.B.tolist(),
            "state_names": list(lin.state_names),
            "input_names": list(lin.input_names),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
            "reduction": lin.reduction,
            "trim": lin.trim.to_json(),
        },
        args.json,
    )
    return 0


def _cmd_lqr(args) -> int:
    model, lin = _linear_from_args(args, paper_input=True)
    design = design_lqr(lin, lqr_weights(args.Q, lin, "Q"), lqr_weights(args.R, lin, "R"))
    eig = design.closed_loop_eigenvalues
    print_json_or_table(
        {
            "K": design.K.tolist(),
            "closed_loop_eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
            "state_names": list(lin.state_names),
            "input_names": list(lin.input_names),
            "Q": design.Q.tolist(),
            "R": design.R.tolist(),
            "P": design.P.tolist(),
            "riccati_residual": design.riccati_residual,
            "open_loop_eigenvalues": [[float(e.real), float(e.imag)] for e in lin.eigenvalues()],
        },
        args.json,
    )
    return 0


def _cmd_optimize(args) -> int:
    design = design_bounds(args.design)  # (refused before the model is built)
    model = build_model(load_vehicle(args.vehicle))
    if args.mission is not None:
        return _optimize_mission(model, design, args)
    if args.objective not in ("speed", "net_buoyancy") or args.flight_path_angle is None or args.constraint:
        raise ModelError(
            "without --mission, optimize-wing optimises one glide: --flight-path-angle and --objective "
            f"speed | net_buoyancy, no --constraint (got objective {args.objective!r}); give --mission "
            "FILE.toml for a mission with max:METRIC / min:METRIC objectives and constraints"
        )
    result = optimize_glide_design(
        model,
        design=design,
        flight_path_angle=math.radians(args.flight_path_angle),
        objective=args.objective,
        net_buoyancy=args.net_buoyancy,
        speed=args.speed,
        wing_area=args.wing_area,
    )
    baseline = {n: float(model.p[model.param_index(n)]) for n in design}
    shown = (
        (lambda values: values) if args.json else (lambda values: {n: shown_parameter(n, v) for n, v in values.items()})
    )
    print_json_or_table(
        {
            "objective": result.objective,
            "objective_value": result.objective_value,
            "parameters": shown(result.parameters),
            "baseline_parameters": shown(baseline),
            "baseline_objective_value": (
                result.baseline.speed if result.objective == "speed" else result.baseline.control("net_buoyancy")
            ),
            "active_bounds": list(result.active_bounds),
            "eigen_stable": result.eigen_stable,
            "max_real_eigenvalue": result.max_real_eigenvalue,
            "status": result.status,
            "iterations": result.iterations,
            "solve_time_s": result.solve_time_s,
            "trim": result.trim.to_json(),
        },
        args.json,
    )
    return 0


def _optimize_mission(model, design, args) -> int:
    from glider_casadi.design import optimize_design
    from glider_casadi.design.mission import load_mission, parse_constraint

    sense, _, metric = args.objective.partition(":")
    if sense not in ("max", "min") or not metric:
        raise ModelError(
            f"--objective with --mission takes max:METRIC or min:METRIC (e.g. max:horizontal_speed), "
            f"got {args.objective!r}"
        )
    constraints = [constraint_in_si(parse_constraint(c)) for c in args.constraint or ()]
    result = optimize_design(
        model, design=design, mission=load_mission(args.mission), objective=(sense, metric), constraints=constraints
    )
    if args.json:
        print(result.to_json())
        return 0
    print(
        f"{result.objective}: {result.objective_value:.6g} (start {result.baseline_value:.6g}); {result.status}, "
        f"{result.iterations} iterations, {result.solve_time_s:.2f} s"
    )
    for name, value in result.design.items():
        bound = f"  ({result.active[name]} bound)" if name in result.active else ""
        print(f"  {name:32s} {shown_parameter(name, value)}{bound}")
    for label, side in result.active.items():
        if label not in result.design:
            print(f"  active: {label} ({side})")
    return 0


def _cmd_design_study(args) -> int:
    design_study = study("wing_design").main

    design_study(args.out, quick=args.quick)
    return 0


def _cmd_calibrate_study(args) -> int:
    calibration = study("calibrate_slocum")
    DEFAULT_DATA, calibrate_study = calibration.DEFAULT_DATA, calibration.main  # noqa: N806

    if any(v is not None for v in (args.vehicle, args.format, args.fit, args.per, args.pressure_range)):
        from studies.calibrate_record import cli_main  # any vehicle, format, fit and grouping

        return cli_main(args, DEFAULT_DATA)
    data = DEFAULT_DATA if args.data is None else Path(args.data)
    if not data.exists():
        raise CalibrationError(
            f"the flight record {str(data)!r} does not exist (the shared Slocum record is "
            "../shared/data/slocum-baltic-2016/slocum_flight.csv beside the project)"
        )
    results = calibrate_study(args.out, quick=args.quick, data=data)
    if results is None:  # the study skips a missing record (checked above)
        raise CalibrationError(f"the flight record {str(data)!r} does not exist")
    ours = results["glider_casadi"]
    print(
        f"C_d0 = {ours['C_d0']:.5f}, m_g = {ours['m_g_kg']:.4f} kg, RMS vertical speed {ours['rms_m_s']:.5f} m/s "
        f"on {ours['samples']} samples, {ours['time_s']:.2f} s; wrote {args.out}/report.md"
    )
    return 0


def _cmd_reproduce(args) -> int:
    reproduce = study("reproduce_paper").main

    reproduce(args.out, quick=args.quick)
    return 0


def _add_linear_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", required=True, help="preset name or TOML path")
    p.add_argument("--flight-path-angle", type=float, required=True, help="glide flight-path angle [deg]")
    p.add_argument("--speed", type=float, required=True, help="glide speed [m/s]")
    p.add_argument("--elevator", type=float, help="held elevator angle [deg]")
    p.add_argument("--reduce", choices=("longitudinal", "lateral", "full", "reduced"), default="longitudinal")
    p.add_argument("--inputs", help="comma-separated input names (default: those acting on the reduction)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(net_buoyancy=None, movable_mass_x=None, kind="glide")


class _Parser(argparse.ArgumentParser):
    """argparse with the CLI's error contract: one line on stderr, exit status 2."""

    def error(self, message: str):
        print(f"glider-casadi: error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``glider-casadi``."""
    from glider_casadi import __version__

    codes = "; ".join(f"{code} {meaning}" for code, meaning in EXIT_CODES.items())
    parser = _Parser(
        prog="glider-casadi",
        description="Steady glides and spirals, linear models, LQR, sweeps and design optimisation of "
        f"underwater gliders. {UNITS_RULE}",
        epilog=f"Exit status: {codes}.",
    )
    parser.add_argument("--version", action="version", version=f"glider-casadi {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("metrics", help="list the metric registry (sweeps, optimiser) with units")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=lambda args: metrics_table(args.json))
    p = sub.add_parser("vehicles", help="list the preset vehicles")
    p.set_defaults(func=_cmd_vehicles)
    p = sub.add_parser("show", help="mass budget and derived coefficients of a vehicle")
    p.add_argument("vehicle", help="preset name or TOML path")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_show)
    trim = sub.add_parser("trim", help="steady glide or spiral").add_subparsers(dest="kind", required=True)
    p = trim.add_parser("glide", help="wings-level glide: inverse (angle, speed) or forward (controls)")
    _add_trim_arguments(p, spiral=False)
    p.set_defaults(func=_cmd_trim)
    p = trim.add_parser("spiral", help="steady spiral: forward (controls) or inverse (radius, angle)")
    _add_trim_arguments(p, spiral=True)
    p.set_defaults(func=_cmd_trim)
    p = sub.add_parser("linearize", help="A, B and eigenvalues at a glide")
    _add_linear_arguments(p)
    p.set_defaults(func=_cmd_linearize)
    p = sub.add_parser("lqr", help="LQR gains at a glide (default the paper's Q = I, R = 1)")
    _add_linear_arguments(p)
    p.add_argument("--Q", help="'paper' (identity, default), 'bryson', or diagonal entries a,b,c,...")
    p.add_argument("--R", help="'paper' (identity, default), 'bryson', or diagonal entries")
    p.set_defaults(func=_cmd_lqr)
    p = sub.add_parser("optimize-wing", help="optimise design parameters over a mission (or one glide)")
    p.add_argument("--vehicle", required=True, help="preset name or TOML path")
    p.add_argument("--mission", metavar="FILE.toml", help="mission points as [[point]] tables (angles *_deg)")
    p.add_argument(
        "--constraint",
        action="append",
        metavar="METRIC<=VALUE",
        help="with --mission: METRIC<=VALUE or METRIC>=VALUE [@POINT], SI units, angle metrics (alpha, theta, "
        "...) in deg (repeatable)",
    )
    p.add_argument("--flight-path-angle", type=float, help="without --mission: glide flight-path angle [deg]")
    p.add_argument(
        "--objective",
        default="speed",
        help="with --mission max:METRIC or min:METRIC; else speed (at given --net-buoyancy) or "
        "net_buoyancy (at given --speed)",
    )
    p.add_argument("--net-buoyancy", type=float, help="net buoyancy [kg] (objective speed)")
    p.add_argument("--speed", type=float, help="speed [m/s] (objective net_buoyancy)")
    p.add_argument(
        "--design",
        nargs="+",
        required=True,
        metavar="NAME=LO:HI",
        help="design parameters with bounds (SI; angle parameters such as wing.sweep in deg), e.g. "
        "wing.root_chord=0.06:0.2 wing.taper=0.3:1 wing.sweep=0:30",
    )
    p.add_argument("--wing-area", type=float, help="hold the wing planform area fixed [m^2]")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_optimize)
    p = sub.add_parser("sweep", help="trims and metrics over a grid of parameters and operating points (NetCDF)")
    p.add_argument("--vehicle", required=True, help="preset name or TOML path")
    p.add_argument("--kind", choices=("glide", "spiral"), required=True, help="steady motion at every point")
    p.add_argument(
        "--grid",
        nargs="+",
        action="extend",
        required=True,
        metavar="NAME=START:STOP:N",
        help="swept parameter or operating-point quantity (SI; angles in deg), e.g. wing.taper=0.3:1:8 "
        "flight_path_angle=-45:-15:7",
    )
    p.add_argument(
        "--set",
        nargs="+",
        action="extend",
        metavar="NAME=VALUE",
        help="fixed targets/controls (flight_path_angle=-25 speed=0.3, free=a,b, direction=port) "
        "or vehicle parameters (SI; angles in deg)",
    )
    p.add_argument("--metrics", help="comma-separated metric names (default: the kind's standard set)")
    p.add_argument("--out", required=True, help="NetCDF file (also the checkpoint for --resume)")
    p.add_argument("--workers", type=int, default=1, help="forked worker processes (default 1)")
    p.add_argument("--dask", metavar="ADDRESS|local", help="run on a Dask scheduler, or a local 2-process cluster")
    p.add_argument("--resume", action="store_true", help="continue an interrupted sweep in --out")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=cmd_sweep)
    p = sub.add_parser("plot-sweep", help="contour/carpet plot of a sweep variable")
    p.add_argument("file", help="NetCDF file written by 'sweep'")
    p.add_argument("--x", required=True, help="dimension on the x axis")
    p.add_argument("--y", help="dimension on the y axis (omit for a curve)")
    p.add_argument("--var", required=True, help="metric to plot")
    p.add_argument(
        "--at",
        nargs="+",
        metavar="NAME=VALUE",
        help="slice of further dimensions at the nearest grid value (SI; angles in deg), e.g. flight_path_angle=-25",
    )
    p.add_argument("--out", required=True, help="figure path (.png at 150 dpi, .svg or .pdf)")
    p.add_argument("--format", choices=("png", "svg", "pdf"), help="figure format (default: from --out's suffix)")
    p.set_defaults(func=cmd_plot_sweep)
    p = sub.add_parser("design-study", help="the UTP wing-design study: mission optimum, Pareto front, report")
    p.add_argument("--out", default="results/wing_design", help="output folder (default results/wing_design)")
    p.add_argument("--quick", action="store_true", help="reduced study for a smoke test")
    _add_figure_format(p)
    p.set_defaults(func=_cmd_design_study)
    p = sub.add_parser("calibrate-study", help="calibrate the Slocum steady-flight model on a flight record")
    p.add_argument(
        "--data",
        default=None,
        help="flight record, CSV with <series>_<unit> columns or NetCDF (default the shared Slocum "
        "record, ../shared/data/slocum-baltic-2016/slocum_flight.csv beside the project)",
    )
    p.add_argument("--out", default="results/calibrate_slocum", help="output folder (default results/calibrate_slocum)")
    p.add_argument("--quick", action="store_true", help="skip running gliderflight beside it")
    p.add_argument("--vehicle", default=None, help="preset or TOML file to calibrate (default slocum-gliderflight)")
    p.add_argument("--format", default=None, choices=("csv", "netcdf", "seaglider", "og1", "slocum"))
    p.add_argument(
        "--fit", default=None, help="comma-separated parameters (default coefficients.C_D0,mass.static_mass)"
    )
    p.add_argument("--per", action="append", default=None, help="NAME=dive|profile|segment, fitted per group")
    p.add_argument("--pressure-range", default=None, help="MIN,MAX [dbar]: the samples used (default all)")
    _add_figure_format(p)
    p.set_defaults(func=_cmd_calibrate_study)
    p = sub.add_parser("reproduce-paper", help="the seed-paper study: report, figures, JSON")
    p.add_argument("--out", default="results/paper", help="output folder (default results/paper)")
    p.add_argument("--quick", action="store_true", help="short runs for a smoke test (< 60 s)")
    _add_figure_format(p)
    p.set_defaults(func=_cmd_reproduce)
    _describe(parser)
    return parser


def _add_figure_format(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--figure-format",
        action="append",
        choices=("svg", "pdf"),
        default=None,
        help="also write every figure in this vector format beside its PNG (repeatable)",
    )


def _describe(parser: argparse.ArgumentParser) -> None:
    """Every subcommand's --help opens with its one-line summary (argparse shows it only in the list)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                sub = action.choices[choice.dest]
                if sub.description is None and choice.help:
                    sub.description = choice.help[0].upper() + choice.help[1:] + "."
                _describe(sub)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (:data:`glider_casadi.cli_run.EXIT_CODES`)."""
    args = build_parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # (the provenance of written files)
    return run(with_figure_copies(args.func), args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
