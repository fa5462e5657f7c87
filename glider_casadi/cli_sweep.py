"""The sweep subcommands of the command line: ``sweep`` (a grid of trims and metrics into
NetCDF, serial, forked workers or Dask) and ``plot-sweep`` (a figure of a written sweep).
Degrees at this edge, SI/radians inside (:data:`glider_casadi.cli_units.UNITS_RULE`)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from glider_casadi.cli_output import print_json_or_table
from glider_casadi.cli_units import metric_list, number, sweep_grid, sweep_value
from glider_casadi.dynamics import build_model
from glider_casadi.errors import ModelError
from glider_casadi.vehicles import load_vehicle


def cmd_sweep(args) -> int:
    """``glider-casadi sweep``: trims and metrics over a grid into a NetCDF file (and a summary)."""
    import shlex
    import time

    from glider_casadi.design.sweep import OPERATING_OPTIONS, sweep
    from glider_casadi.design.sweep_io import failure_counts

    model = build_model(load_vehicle(args.vehicle))
    grid = sweep_grid(model, args.grid)
    op: dict[str, Any] = {"kind": args.kind}
    for item in args.set or []:
        name, sep, text = item.partition("=")
        if not sep:
            raise ModelError(f"--set takes NAME=VALUE, got {item!r}")
        if name in OPERATING_OPTIONS[args.kind]:
            parsers: dict[str, Callable[[str], Any]] = {
                "free": lambda t: tuple(t.split(",")),
                "direction": {"port": -1, "starboard": 1}.get,
                "moment_balance": {"true": True, "false": False}.get,
            }
            parsed = parsers[name](text.lower() if name != "free" else text)
            if parsed is None:
                raise ModelError(
                    f"--set {name} takes {'port or starboard' if name == 'direction' else 'true or false'}, "
                    f"got {text!r}"
                )
            op[name] = parsed
            continue
        base, value = sweep_value(model, name, text)
        op[base] = value
    p = model.p.copy()
    for name in [k for k in op if k in model.param_names]:
        p[model.param_index(name)] = op.pop(name)
    metrics = None if not args.metrics else metric_list(args.metrics)
    client, cluster = None, None
    if args.dask:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ModelError("--dask needs dask.distributed: pip install 'glider_casadi[dask]'") from None
        if args.dask == "local":
            cluster = LocalCluster(
                n_workers=max(args.workers, 2), threads_per_worker=1, processes=True, dashboard_address=None
            )
            client = Client(cluster)
        else:
            try:
                client = Client(args.dask, timeout="10s")
            except (OSError, ValueError, TypeError) as exc:  # (a malformed address, no scheduler there)
                raise ModelError(f"--dask: cannot connect to the scheduler {args.dask!r}: {exc}") from None
    t0 = time.perf_counter()
    try:
        ds = sweep(
            model,
            grid,
            operating_point=op,
            metrics=metrics,
            workers=1 if client else args.workers,
            client=client,
            checkpoint=args.out,
            resume=args.resume,
            progress=not args.json,
            p=p,
            command=shlex.join(["glider-casadi", *getattr(args, "argv", ["sweep"])]),
        )
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    summary = {
        "out": str(args.out),
        "vehicle": ds.attrs["vehicle"],
        "kind": args.kind,
        "dims": {n: int(ds.sizes[n]) for n in grid},
        "n_points": int(np.prod([ds.sizes[n] for n in grid])),
        "n_failed": int(ds.attrs["n_failed"]),
        "failures_by_error": failure_counts(ds),
        "metrics": json.loads(ds.attrs["metrics"]),
        "time_s": time.perf_counter() - t0,
    }
    print_json_or_table(summary, args.json)
    return 0


def cmd_plot_sweep(args) -> int:
    """``glider-casadi plot-sweep``: a contour or carpet plot of one sweep variable, sliced with --at."""
    from glider_casadi.design.sweep import open_sweep
    from glider_casadi.plotting import plot_sweep

    ds = open_sweep(args.file)
    dims = list(ds["failure"].dims) if "failure" in ds else list(ds.dims)  # the grid's
    for name in [args.x] + ([args.y] if args.y else []):
        if name not in dims:
            raise ModelError(f"{name!r} is not a dimension of {args.file} (dimensions: {dims})")
    if args.var not in ds.data_vars or args.var in ("failure", "failure_message", "chunk_done"):
        raise ModelError(
            f"--var must be a metric of {args.file}: {json.loads(ds.attrs.get('metrics', '[]'))}, got {args.var!r}"
        )
    selection = {}
    for item in args.at or []:
        name, sep, text = item.partition("=")
        if not sep:
            raise ModelError(f"--at takes NAME=VALUE (angles in deg), got {item!r}")
        if name not in dims:
            raise ModelError(f"--at {name!r} is not a dimension of {args.file} ({dims})")
        angle = ds[name].attrs.get("units") == "rad"
        value = number(f"--at {name}", text, angle)
        selection[name] = math.radians(value) if angle else value
    extra = [d for d in ds[args.var].dims if d not in (args.x, args.y) and d not in selection]
    if extra:
        raise ModelError(
            f"the sweep has further dimensions {extra}: choose a slice with --at NAME=VALUE (SI; angles in deg)"
        )
    out = Path(args.out)
    if args.format is not None and out.suffix.lower() != f".{args.format}":
        out = out.with_suffix(f".{args.format}") if not out.suffix else out
        if out.suffix.lower() != f".{args.format}":
            raise ModelError(f"--out {args.out!r} does not end in .{args.format} (--format {args.format})")
    path = plot_sweep(out, ds, args.x, args.var, args.y, at=selection)
    print(path)
    return 0


__all__ = ["cmd_plot_sweep", "cmd_sweep"]
