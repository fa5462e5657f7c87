"""Named CasADi symbols and expressions of a model, for tools that build their own problems
(collocation, MPC, estimators); :meth:`GliderModel.symbols` and :mod:`glider_casadi.interfaces` hand them out.

The model's Functions are SX (or MX when built with ``symbolic='MX'``). SX Functions are called
on SX or MX symbols alike; an MX-built model is given an SX twin built from the same vehicle
(identical values), so ``symbols('SX')`` works for every model. The limit: expressions of the
two kinds cannot be mixed in one graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from glider_casadi.arguments import model_argument, names_argument
from glider_casadi.errors import ModelError
from glider_casadi.names import STATE_NAMES, ModelUnits

if TYPE_CHECKING:
    from glider_casadi.dynamics import GliderModel


@dataclass(frozen=True)
class ModelSymbols:
    """Symbols x (12), xdot (12), u, p and expressions of them.

    ``p`` holds only the chosen parameters (default: those entering the dynamics); the others
    are fixed at the numeric values they were built with, and ``p_full`` is the whole parameter
    vector as an expression. Expressions: ``f`` (explicit xdot), ``f_impl`` (implicit residual,
    zero along solutions), ``force`` (generalised force F), ``acceleration_matrix`` (M - A),
    ``y`` (the outputs ``output_names``). Names: ``state_names`` (descriptive, e.g.
    'surge_velocity'), ``fossen_names`` (N ... r), ``input_names``, ``parameter_names``;
    ``units`` of them all.

    kind: ``'SX'`` or ``'MX'``, the CasADi type of the symbols.
    """

    x: Any
    xdot: Any
    u: Any
    p: Any
    p_full: Any
    f: Any
    f_impl: Any
    force: Any
    acceleration_matrix: Any
    y: Any
    state_names: tuple[str, ...]
    fossen_names: tuple[str, ...]
    input_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    output_names: tuple[str, ...]
    units: ModelUnits
    kind: str

    def function(self, name: str, outputs: tuple[str, ...] = ("f",)) -> ca.Function:
        """A CasADi Function ``name(x, u, p) -> outputs`` (``xdot`` is an input too when
        ``f_impl`` is among the outputs)."""
        if not (isinstance(name, str) and name.isidentifier()):
            raise ModelError(f"name must be a function name (letters, digits, underscores), got {name!r:.40}")
        outputs = names_argument(outputs, "outputs")
        known = ("f", "f_impl", "force", "acceleration_matrix", "y")
        bad = [o for o in outputs if o not in known]
        if bad:
            raise ModelError(f"outputs must be among {known}, got {bad}")
        args = [self.x, self.xdot, self.u, self.p] if "f_impl" in outputs else [self.x, self.u, self.p]
        names = ["x", "xdot", "u", "p"] if "f_impl" in outputs else ["x", "u", "p"]
        return ca.Function(name, args, [getattr(self, o) for o in outputs], names, list(outputs))


def sx_model(model: GliderModel) -> GliderModel:
    """The model itself when SX-built, else its SX twin (same vehicle, same values)."""
    model_argument(model)
    if model.symbolic == "SX":
        return model
    if "sx_twin" not in model.cache:
        model.cache["sx_twin"] = type(model)(model.vehicle, symbolic="SX", viscous=model.viscous)
    return model.cache["sx_twin"]


def select_parameters(model: GliderModel, parameters: str | tuple[str, ...]) -> tuple[str, ...]:
    """Parameter names for 'dynamic' (those entering f), 'all' or an explicit list."""
    if not isinstance(parameters, str):
        names_argument(parameters, "parameters")
    if parameters == "dynamic":
        return model.dynamic_parameter_names
    if parameters == "all":
        return model.param_names
    if isinstance(parameters, str):
        raise ModelError(f"parameters must be 'dynamic', 'all' or a list of parameter names, got {parameters!r}")
    names = names_argument(parameters, "parameters")
    for name in names:
        model.param_index(name)
    if len(set(names)) != len(names):
        raise ModelError(f"parameters must not repeat, got {list(names)}")
    return names


def parameter_expression(model: GliderModel, symbols, names: tuple[str, ...], p=None):
    """The full parameter vector with the entries ``names`` replaced by ``symbols``."""
    values = model.check_p(p)
    entries = [ca.DM(float(v)) for v in values]
    for i, name in enumerate(names):
        entries[model.param_index(name)] = symbols[i]
    return ca.vertcat(*entries)


def model_symbols(
    model: GliderModel, kind: str = "SX", parameters: str | tuple[str, ...] = "dynamic", p=None
) -> ModelSymbols:
    """Named symbols (``kind`` 'SX' or 'MX') and the model's expressions of them; the
    parameters not chosen by ``parameters`` ('dynamic', 'all' or names) take the values of
    ``p`` (default ``model.p``)."""
    if not isinstance(kind, str) or kind not in ("SX", "MX"):
        raise ModelError(f"kind must be 'SX' or 'MX', got {kind!r}")
    sym = getattr(ca, kind)
    base = sx_model(model)
    names = select_parameters(model, parameters)
    x = ca.vertcat(*[sym.sym(label) for label in model.state_labels])
    xdot = ca.vertcat(*[sym.sym(f"d_{label}") for label in model.state_labels])
    u = ca.vertcat(*[sym.sym(name) for name in model.input_names]) if model.input_names else sym(0, 1)
    psym = ca.vertcat(*[sym.sym(name) for name in names]) if names else sym(0, 1)
    p_full = parameter_expression(model, psym, names, p)
    f = base.f(x, u, p_full)
    f_impl = base.f_impl(x, xdot, u, p_full)
    force = base.F(x, u, p_full)
    acc = base.M_acc(x, u, p_full)
    y = base.outputs(x, u, p_full)
    units = model.units
    state_units = {
        **units.state,
        **{label: units.state[s] for label, s in zip(model.state_labels, STATE_NAMES, strict=True)},
    }
    units = ModelUnits(state_units, units.input, units.output, {n: units.parameter[n] for n in names})
    return ModelSymbols(
        x,
        xdot,
        u,
        psym,
        p_full,
        f,
        f_impl,
        force,
        acc,
        y,
        tuple(model.state_labels),
        STATE_NAMES,
        tuple(model.input_names),
        names,
        tuple(model.output_names),
        units,
        kind,
    )


def numeric(value) -> np.ndarray:
    """A CasADi result as a flat float array."""
    return np.array(ca.DM(value)).ravel()
