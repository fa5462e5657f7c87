"""The lifting line's circulation residual at a trim (surfaces with ``span_model = "lifting-line"``
and a section polar): the chord-Newton steps of :mod:`glider_casadi.lifting_line` are unrolled in
the model graph, so a trim is accepted only where they have converged."""

from __future__ import annotations

import casadi as ca
import numpy as np

from glider_casadi import lifting_line
from glider_casadi import parameters as parameters_mod
from glider_casadi.dynamics import GliderModel
from glider_casadi.hydro import GeometryHydrodynamics, hydrodynamics_for

SURFACES = ("wing", "horizontal_tail", "vertical_tail")


def iterated_surfaces(model: GliderModel) -> tuple[str, ...]:
    """Names of the surfaces whose circulation is iterated (lifting line with a section polar);
    structural, so kept in ``model.shared`` (asked on every verified trim)."""
    names = model.shared.get("iterated_surfaces")
    if names is None:
        v = model.vehicle
        names = model.shared["iterated_surfaces"] = tuple(
            name
            for name in SURFACES
            if getattr(v, name) is not None
            and getattr(v, name).span_model == "lifting-line"
            and getattr(v, name).section_model == "polar"
            and v.coefficients is None
        )
    return names


def circulation_residual_function(model: GliderModel) -> ca.Function | None:
    """``(x, u, p) -> r``: the largest |residual| of the circulation equations [C_l units] over the
    iterated surfaces (None without any); built once per model structure."""
    names = iterated_surfaces(model)
    if not names or not model.viscous:
        return None
    cached = model.shared.get("lifting_line_residual")
    if cached is None:
        x = ca.SX.sym("x", 12)
        u = ca.SX.sym("u", len(model.input_names))
        p = ca.SX.sym("p", len(model.param_names))
        vsym = parameters_mod.with_parameters(model.vehicle, p)
        hydro = hydrodynamics_for(vsym, model.vehicle)
        assert isinstance(hydro, GeometryHydrodynamics)
        nu = x[6:12]
        inputs = dict(zip(model.input_names, ca.vertsplit(u), strict=True))
        shifts = {
            name: hydro.surface_shift(name, nu, inputs.get("elevator", 0.0), inputs.get("rudder", 0.0))
            for name in names
        }
        worst = lifting_line.circulation_residual(vsym, model.vehicle, nu, hydro.reynolds_speed(nu[0:3]), shifts)
        cached = ca.Function("lifting_line_residual", [x, u, p], [worst], ["x", "u", "p"], ["residual"])
        model.shared["lifting_line_residual"] = cached
    return cached


def circulation_residual(model: GliderModel, x, u, p) -> float:
    """The largest circulation residual [C_l units] at (x, u, p); 0 without iterated surfaces."""
    fn = circulation_residual_function(model)
    return 0.0 if fn is None else float(fn(np.asarray(x, float), np.asarray(u, float), np.asarray(p, float)))


__all__ = ["circulation_residual", "circulation_residual_function", "iterated_surfaces"]
