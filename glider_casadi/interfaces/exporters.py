"""The model as a component of other tools: do-mpc, python-control, acados and plain C.

Every exporter uses the descriptive state names (``model.state_labels``: 'north' ...
'yaw_rate'), the model's input names and the flight outputs ``model.output_names``; parameters
not made symbolic are fixed at ``p`` (default ``model.p``).
"""

from __future__ import annotations

import logging
import re
import subprocess
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from glider_casadi import io
from glider_casadi.arguments import model_argument, path_argument
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import ExportError
from glider_casadi.interfaces.symbols import model_symbols, parameter_expression, select_parameters, sx_model
from glider_casadi.linearize import jacobian_expressions
from glider_casadi.trim import TrimPoint, parameters_of_trim
from glider_casadi.trim.compiled import compiler

if TYPE_CHECKING:
    import control
    import do_mpc

C_TOLERANCE = 1e-12  # generated C against model.f, relative to max(1, |xdot|)


log = logging.getLogger("glider_casadi")


def _identifier(text: str) -> str:
    """A C / Python identifier from a vehicle or parameter name."""
    out = re.sub(r"\W", "_", text)
    return out if re.match(r"[A-Za-z_]", out) else f"g_{out}"


# ----------------------------------------------------------------------------- do-mpc
def to_do_mpc(
    model: GliderModel, *, uncertain: Sequence[str] | dict[str, Sequence[float]] = (), p: ArrayLike | None = None
) -> do_mpc.model.Model:
    """A set-up ``do_mpc.model.Model`` ('continuous', SX) of the glider.

    States ``model.state_labels``, inputs ``model.input_names``, the flight outputs as
    expressions (``model.aux['speed']`` ...). ``uncertain``: parameter names that become do-mpc
    parameters ``_p`` (their do-mpc names are the dotted names with '.', '[', ']' replaced by
    '_', listed in ``model.glider_parameter_names``); a dict ``{name: values}`` also stores the
    scenario values in ``model.glider_uncertainty_values`` for ``mpc.set_uncertainty_values``.
    All other parameters are fixed at ``p``. Needs the ``mpc`` extra (do-mpc)."""
    model_argument(model, error=ExportError)
    do_mpc = _import_do_mpc()
    values = dict(uncertain) if isinstance(uncertain, dict) else None
    names = select_parameters(model, tuple(uncertain))
    out = do_mpc.model.Model("continuous", "SX")
    x = ca.vertcat(*[out.set_variable("_x", label) for label in model.state_labels])
    u = ca.vertcat(*[out.set_variable("_u", name) for name in model.input_names])
    ids = {name: _identifier(name) for name in names}
    psym = ca.vertcat(*[out.set_variable("_p", ids[name]) for name in names]) if names else ca.SX(0, 1)
    base = sx_model(model)
    p_full = parameter_expression(model, psym, names, p)
    xdot = base.f(x, u, p_full)
    for i, label in enumerate(model.state_labels):
        out.set_rhs(label, xdot[i])
    y = base.outputs(x, u, p_full)
    for i, name in enumerate(model.output_names):
        out.set_expression(name, y[i])
    out.setup()
    out.glider_parameter_names = ids
    if values is not None:
        out.glider_uncertainty_values = {ids[k]: np.atleast_1d(np.asarray(v, float)) for k, v in values.items()}
    return out


def _import_do_mpc():
    try:
        with warnings.catch_warnings():  # do-mpc warns about its optional features on import
            warnings.simplefilter("ignore")
            import do_mpc
    except ImportError:
        raise ExportError("to_do_mpc needs do-mpc: pip install 'glider_casadi[mpc]'") from None
    return do_mpc


# ----------------------------------------------------------------------------- python-control
def to_nlsys(
    model: GliderModel, *, p: ArrayLike | None = None, outputs: str = "states", name: str | None = None
) -> control.NonlinearIOSystem:
    """``control.NonlinearIOSystem`` of the model: states ``model.state_labels``, inputs
    ``model.input_names``; ``outputs`` 'states' (y = x), 'flight' (``model.output_names``) or
    'all' (both). ``p`` (default ``model.p``) is the system parameter ``params['p']``.

    name: the system name (default from the vehicle)."""
    import control

    model_argument(model, error=ExportError)
    if (
        not isinstance(outputs, str)
        or outputs not in ("states", "flight", "all")
        or not isinstance(name, (str, type(None)))
    ):
        raise ExportError(
            f"outputs must be 'states', 'flight' or 'all' and name a str or None, got {outputs!r:.40}, {name!r:.40}"
        )
    if outputs not in ("states", "flight", "all"):
        raise ExportError(f"outputs must be 'states', 'flight' or 'all', got {outputs!r}")
    p0 = model.check_p(p)
    names = {
        "states": list(model.state_labels),
        "flight": list(model.output_names),
        "all": list(model.state_labels) + list(model.output_names),
    }[outputs]

    def parameters(params) -> np.ndarray:
        return p0 if not params or params.get("p") is None else model.check_p(params["p"])

    def update(t, x, u, params):
        return np.array(model.f(x, u, parameters(params))).ravel()

    def output(t, x, u, params):
        if outputs == "states":
            return np.asarray(x, float)
        y = np.array(model.outputs(x, u, parameters(params))).ravel()
        return y if outputs == "flight" else np.concatenate([np.asarray(x, float), y])

    return control.nlsys(
        update,
        output,
        states=list(model.state_labels),
        inputs=list(model.input_names),
        outputs=names,
        params={"p": p0},
        name=_identifier(name or model.vehicle.name),
    )


def nlsys_operating_point(model: GliderModel, trim: TrimPoint, outputs: str = "states") -> control.OperatingPoint:
    """``control.OperatingPoint`` of a verified trim for :func:`to_nlsys` (states, inputs and
    outputs in its order); linearise with ``control.linearize(sys, op, params={'p': trim.p})``.

    model: the GliderModel of the trim."""
    import control

    p = parameters_of_trim(model, trim, None, ExportError)
    if not isinstance(outputs, str):
        raise ExportError(f"outputs must be 'states', 'flight' or 'all', got {outputs!r:.40}")
    y = np.array(model.outputs(trim.x, trim.u, p)).ravel()
    out = {"states": trim.x, "flight": y, "all": np.concatenate([trim.x, y])}.get(outputs)
    if out is None:
        raise ExportError(f"outputs must be 'states', 'flight' or 'all', got {outputs!r}")
    return control.OperatingPoint(np.array(trim.x), np.array(trim.u), out)


# ----------------------------------------------------------------------------- acados
@dataclass(frozen=True)
class AcadosModelFields:
    """The fields of an ``acados_template.AcadosModel`` as CasADi SX expressions: name, x,
    xdot, u, p, f_expl_expr, f_impl_expr, and the flight outputs y (e.g. for a cost);
    ``p_values`` the numeric values of p; names of every entry.

    state_names, input_names, parameter_names, output_names: the names of the entries of x, u, p and
    y.
    """

    name: str
    x: Any
    xdot: Any
    u: Any
    p: Any
    f_expl_expr: Any
    f_impl_expr: Any
    y: Any
    p_values: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    output_names: tuple[str, ...]

    def __repr__(self) -> str:
        """One line: the sizes and the parameter names' count (no expressions)."""
        return (
            f"AcadosModelFields({self.name!r}: {len(self.state_names)} states, inputs {list(self.input_names)}, "
            f"{len(self.parameter_names)} parameters, {len(self.output_names)} outputs)"
        )

    def to_acados(self) -> Any:
        """An ``acados_template.AcadosModel`` with these fields (needs acados installed)."""
        try:
            # optional dependency without stubs, usually not installed where mypy runs
            from acados_template import AcadosModel  # type: ignore[import-not-found]
        except ImportError:
            raise ExportError(
                "to_acados needs acados_template (acados' Python interface); the fields themselves need no acados"
            ) from None
        model = AcadosModel()
        for key in ("name", "x", "xdot", "u", "p", "f_expl_expr", "f_impl_expr"):
            setattr(model, key, getattr(self, key))
        return model


def to_acados_model(
    model: GliderModel,
    *,
    parameters: str | tuple[str, ...] = "dynamic",
    p: ArrayLike | None = None,
    name: str | None = None,
) -> AcadosModelFields:
    """acados model fields of the glider (no acados needed): ``parameters`` 'dynamic' (default,
    the entries of p that enter f), 'all', or a list of names become acados parameters; the rest
    are fixed at ``p``.

    name: the acados model name (default from the vehicle)."""
    s = model_symbols(model, "SX", parameters=parameters, p=p)
    values = model.check_p(p)
    p_values = np.array([values[model.param_index(n)] for n in s.parameter_names])
    return AcadosModelFields(
        _identifier(name or f"glider_{model.vehicle.name}"),
        s.x,
        s.xdot,
        s.u,
        s.p,
        s.f,
        s.f_impl,
        s.y,
        p_values,
        s.state_names,
        s.input_names,
        s.parameter_names,
        s.output_names,
    )


# ----------------------------------------------------------------------------- C
@dataclass(frozen=True)
class CExport:
    """Generated C of the model: ``source`` and ``header`` files, ``library`` (compiled shared
    object, or None with ``reason``), the generated ``functions`` by name, and ``max_error``,
    the largest relative difference of the compiled f from ``model.f`` at the check points.

    directory: the folder the files were written to; interface: the contents of
    ``<prefix>_interface.json`` (argument order, names, units, p).
    """

    directory: Path
    source: Path
    header: Path
    library: Path | None
    functions: tuple[str, ...]
    max_error: float | None
    reason: str = ""
    interface: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        """One line: where the files are, what was compiled and the check (no interface dump)."""
        built = f"library {self.library.name}" if self.library is not None else f"not compiled ({self.reason})"
        error = "unchecked" if self.max_error is None else f"max relative error {self.max_error:.1e}"
        files = f"{self.source.name}, {self.header.name}, {built}"
        return f"CExport({self.directory}: {files}; {error}; {list(self.functions)})"


def _c_functions(model: GliderModel, prefix: str) -> list[ca.Function]:
    base = sx_model(model)
    x, xdot = ca.SX.sym("x", 12), ca.SX.sym("xdot", 12)
    u, p = ca.SX.sym("u", len(model.input_names)), ca.SX.sym("p", len(model.param_names))
    f = base.f(x, u, p)
    a, b, _ = jacobian_expressions(base, x, u, p)
    return [
        ca.Function(f"{prefix}_f", [x, u, p], [f], ["x", "u", "p"], ["xdot"]),
        ca.Function(f"{prefix}_jacobians", [x, u, p], [a, b], ["x", "u", "p"], ["A", "B"]),
        ca.Function(
            f"{prefix}_f_impl", [x, xdot, u, p], [base.f_impl(x, xdot, u, p)], ["x", "xdot", "u", "p"], ["residual"]
        ),
        ca.Function(f"{prefix}_outputs", [x, u, p], [base.outputs(x, u, p)], ["x", "u", "p"], ["y"]),
    ]


def export_c(
    model: GliderModel,
    directory: str | Path,
    *,
    prefix: str = "glider",
    compile: bool = True,
    cflags: tuple[str, ...] = ("-O2",),
    check_points: int = 20,
    seed: int = 0,
) -> CExport:
    """Generate C for f (xdot), its Jacobians A and B, the implicit form and the outputs, with a
    header (``<prefix>.c``, ``<prefix>.h``) and ``<prefix>_interface.json`` (argument order,
    names, units, ``p`` of the model); compiled to ``lib<prefix>.so`` when a C compiler exists and
    ``compile`` (``cflags``: -O2 takes about 13 s for a geometry vehicle, -O0 under 2 s), then
    checked against ``model.f`` at ``check_points`` random states (relative 1e-12, else
    ExportError). Every function takes the full parameter vector p.

    directory: output folder (created); seed: random seed of the check points."""
    if not (isinstance(check_points, int) and not isinstance(check_points, bool) and 1 <= check_points <= 10_000):
        raise ExportError(
            f"check_points must be an integer in [1, 10000] (the compiled f is always checked), got {check_points!r}"
        )
    directory = path_argument(directory, "directory", ExportError)
    prefix = _identifier(prefix)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"cannot create the export directory {str(directory)!r}: {exc}") from None
    functions = _c_functions(model, prefix)
    generator = ca.CodeGenerator(f"{prefix}.c", {"with_header": True})
    for function in functions:
        generator.add(function)
    generator.generate(f"{directory}/")
    interface = {
        "functions": {fn.name(): {"inputs": fn.name_in(), "outputs": fn.name_out()} for fn in functions},
        "states": list(model.state_labels),
        "state_symbols": list(model.state_names),
        "inputs": list(model.input_names),
        "outputs": list(model.output_names),
        "parameters": list(model.param_names),
        "parameter_roles": model.parameter_roles,
        "units": {
            "states": model.units.state,
            "inputs": model.units.input,
            "outputs": model.units.output,
            "parameters": model.units.parameter,
        },
        "p": model.p.tolist(),
        "vehicle": model.vehicle.name,
        "provenance": io.provenance(model.vehicle),
    }
    (directory / f"{prefix}_interface.json").write_text(io.dumps(interface) + "\n")
    source, header = directory / f"{prefix}.c", directory / f"{prefix}.h"
    names = tuple(fn.name() for fn in functions)
    cc = compiler() if compile else None
    if cc is None:
        reason = "compile=False" if not compile else "no C compiler found (set CC, or install cc/gcc/clang)"
        return CExport(directory, source, header, None, names, None, reason, interface)
    library = directory / f"lib{prefix}.so"
    log.info(
        "export_c: compiling %s with %s %s (about 13 s at -O2 for a geometry vehicle)",
        source.name,
        cc,
        " ".join(cflags),
    )
    result = subprocess.run(
        [cc, *cflags, "-shared", "-fPIC", str(source), "-o", str(library), "-lm"], capture_output=True, text=True
    )
    if result.returncode != 0:
        raise ExportError(f"compiling {source} failed: {result.stderr.strip()[:400]}")
    error = _check_compiled(model, library, f"{prefix}_f", check_points, seed)
    if not error <= C_TOLERANCE:
        raise ExportError(
            f"the compiled {prefix}_f differs from model.f by {error:.3g} (relative), expected <= {C_TOLERANCE:g}"
        )
    return CExport(directory, source, header, library, names, error, "", interface)


def _check_compiled(model: GliderModel, library: Path, name: str, points: int, seed: int) -> float:
    """Largest relative difference of the compiled f from model.f at random flight states."""
    try:
        compiled = ca.external(name, str(library))
    except RuntimeError as exc:
        raise ExportError(f"loading {library} failed: {str(exc).splitlines()[0]}") from None
    rng = np.random.default_rng(seed)
    lo, hi = model.input_bounds()
    worst = 0.0
    for _ in range(points):
        x = np.concatenate(
            [
                rng.normal(0, 10, 3),
                rng.uniform(-0.5, 0.5, 3),
                [rng.uniform(0.1, 0.6)],
                rng.normal(0, 0.05, 2),
                rng.normal(0, 0.1, 3),
            ]
        )
        u = rng.uniform(lo, hi)
        reference = model.xdot(x, u)
        got = np.array(compiled(x, u, model.p)).ravel()
        worst = max(worst, float(np.max(np.abs(got - reference)) / max(1.0, np.max(np.abs(reference)))))
    return worst


__all__ = [
    "AcadosModelFields",
    "CExport",
    "export_c",
    "nlsys_operating_point",
    "to_acados_model",
    "to_do_mpc",
    "to_nlsys",
]
