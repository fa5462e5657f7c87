"""OpenMDAO component of a glider mission: design parameters in, every mission point's trim
and metrics out, with exact partial derivatives (optional extra ``openmdao``).

:class:`MissionComponent` solves each mission point's trim equations (the equality rows of the
design NLP of :func:`glider_casadi.optimize_design`: scaled F = 0, three longitudinal rows at a
glide, six at a spiral, and the flight-path angle where given) for its free steady variables y
at the design d, by the ordinary trim solvers and a Newton polish to 1e-13. The partials follow
from the implicit-function theorem: with R(y, d) = 0,

    dy/dd = -(dR/dy)^-1 dR/dd,      dm/dd = dm/dd|_y + dm/dy dy/dd

for every metric m (smooth registry metrics, and G_H, G_V at glides), all Jacobians by CasADi
(exact, no finite differences). Variable names: a dotted name with ':' for '.' (OpenMDAO reserves
the dot), an output per metric and point as ``<metric>_<k>``, each point's steady variables
[V, alpha, beta, phi, theta, Omega, u] as ``trim_<k>`` and, with ``stability_sigma``, the Routh
conditions ``stability_<k>`` (all > 0 iff max Re(eig) < -sigma).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from glider_casadi.design.metrics import get_metric
from glider_casadi.design.mission import margin_expressions, parse_mission, stability_conditions
from glider_casadi.design.nlp import polish_trims
from glider_casadi.design.problem import design_problem
from glider_casadi.design.start import start_trims
from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import GliderError, ModelError, TrimFailedError
from glider_casadi.trim.point import steady_variables

try:
    import openmdao.api as om
except ImportError:  # pragma: no cover - exercised only without the extra
    raise ModelError(
        "glider_casadi.interfaces.openmdao needs OpenMDAO: pip install 'glider_casadi[openmdao]'"
    ) from None

MARGINS = ("G_H", "G_V")
EQUATION_TOL = 1e-12  # scaled trim residual the polished trims must reach


def om_name(name: str) -> str:
    """An OpenMDAO variable name for a dotted name ('wing.root_chord' -> 'wing:root_chord')."""
    return name.replace(".", ":")


class MissionComponent(om.ExplicitComponent):
    """Mission trims and metrics of a glider design as an OpenMDAO ExplicitComponent.

    Options: ``model`` (GliderModel), ``design`` (dotted parameter names, the inputs [SI]),
    ``mission`` (mission points as for :func:`glider_casadi.optimize_design`; every point's
    trim must be square: as many free steady variables as equations), ``metrics`` (names; each
    output at every mission point where it is defined: smooth registry metrics, ``G_H``,
    ``G_V`` at glides), ``p`` (base parameter vector, default ``model.p``), ``stability_sigma``
    (optional decay rate sigma [1/s]: outputs ``stability_<k>``, the Routh conditions of the
    reduced model shifted by sigma at each point, all positive iff every mode decays faster than
    sigma, as the ``max_real_eigenvalue`` constraint of :func:`glider_casadi.optimize_design`).
    """

    def initialize(self) -> None:
        self.options.declare("model", types=GliderModel, desc="the glider model")
        self.options.declare("design", types=(list, tuple), desc="dotted names of the design parameters")
        self.options.declare("mission", types=(list, tuple), desc="mission points (dicts)")
        self.options.declare("metrics", types=(list, tuple), default=("horizontal_speed",), desc="metric names")
        self.options.declare("p", default=None, allow_none=True, desc="base parameter vector")
        self.options.declare(
            "stability_sigma",
            default=None,
            allow_none=True,
            desc="decay rate sigma [1/s]: outputs stability_<k>, all > 0 iff every mode decays faster than sigma",
        )

    # ------------------------------------------------------------------ setup
    def setup(self) -> None:
        model: GliderModel = self.options["model"]
        self._gc_model = model
        self._gc_design = [str(n) for n in self.options["design"]]
        if not self._gc_design:
            raise ModelError("MissionComponent needs at least one design parameter")
        self._gc_p0 = model.check_p(self.options["p"])
        self._gc_points = parse_mission(model, list(self.options["mission"]))
        bounds = {n: (-np.inf, np.inf) for n in self._gc_design}
        # the design NLP's own rows and unknowns (objective irrelevant here: its equalities only)
        problem = design_problem(model, bounds, self._gc_points, ("max", "speed"), ())
        self._gc_problem = problem
        self._gc_nd = nd = len(problem.index)
        lbz, ubz, _ = problem.box_bounds(self._gc_points, bounds)
        self._gc_lbz, self._gc_ubz = lbz, ubz
        self._gc_free = nd + np.nonzero(lbz[nd:] < ubz[nd:])[0]
        self._gc_lbg, _ = problem.row_bounds(self._gc_points, ())
        if len(self._gc_free) != len(problem.equalities):
            raise ModelError(
                f"MissionComponent needs square trims: the mission has {len(self._gc_free)} free steady variables and "
                f"{len(problem.equalities)} trim equations; hold or free controls so that they match"
            )
        self._gc_outputs, expressions = self._metric_expressions(problem)
        sigma = self.options["stability_sigma"]
        self._gc_stability: list[tuple[str, int, int]] = []  # (label, first row, size)
        if sigma is not None:
            for k, pt in enumerate(self._gc_points):
                cond = stability_conditions(model, pt.kind, problem.ws[k], problem.p_expr, float(sigma))
                self._gc_stability.append((f"stability_{k}", sum(int(e.shape[0]) for e in expressions), cond.shape[0]))
                expressions.append(cond)
        values = ca.vertcat(*expressions) if expressions else ca.SX(0, 1)
        self._gc_metric_fn = ca.Function(
            "om_metrics", [problem.z, problem.par], [values, ca.jacobian(values, problem.z)]
        )
        for name in self._gc_design:
            self.add_input(om_name(name), float(self._gc_p0[model.param_index(name)]), desc=f"design parameter {name}")
        for k, pt in enumerate(self._gc_points):
            self.add_output(
                f"trim_{k}", np.zeros(problem.nw), desc=f"steady variables of mission point {k} ({pt.kind})"
            )
        for label, _, _ in self._gc_outputs:
            self.add_output(label, 0.0)
        for label, _, size in self._gc_stability:
            self.add_output(
                label, np.zeros(size), desc="Routh conditions of the shifted reduced model (all > 0: stable)"
            )
        self.declare_partials("*", "*", method="exact")
        self._gc_last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _metric_expressions(self, problem) -> tuple[list[tuple[str, str, int]], list[Any]]:
        out, expressions = [], []
        for name in self.options["metrics"]:
            found = False
            for k, pt in enumerate(self._gc_points):
                if name in MARGINS:
                    if pt.kind != "glide":
                        continue
                    expr = margin_expressions(self._gc_model, problem.ws[k], problem.p_expr)[MARGINS.index(name)]
                else:
                    metric = get_metric(name)
                    if not metric.smooth:
                        raise ModelError(
                            f"metric {name!r} is not smooth: MissionComponent outputs smooth registry metrics "
                            f"and {MARGINS}"
                        )
                    if pt.kind not in metric.kinds:
                        continue
                    expr = problem.point_metrics[k][name]
                out.append((f"{om_name(name)}_{k}", name, k))
                expressions.append(expr)
                found = True
            if not found:
                raise ModelError(f"metric {name!r} is defined at no point of the mission")
        return out, expressions

    # ------------------------------------------------------------------ evaluation
    def _gc_solve(self, inputs) -> tuple[np.ndarray, np.ndarray]:
        """(z, p) at the design of ``inputs``: the trims by the ordinary solvers, polished on the
        NLP's equality rows."""
        model, problem = self._gc_model, self._gc_problem
        d = np.array([float(inputs[om_name(n)][0]) for n in self._gc_design])
        if self._gc_last is not None and np.array_equal(self._gc_last[0], d):
            return self._gc_last[1], self._gc_last[2]  # (compute_partials after compute at the same design)
        p = self._gc_p0.copy()
        p[problem.index] = d
        try:
            model.vehicle_at(p)
            trims = start_trims(model, self._gc_points, p)
        except GliderError as exc:
            raise om.AnalysisError(f"no trim at design {dict(zip(self._gc_design, d, strict=True))}: {exc}") from None
        z = np.concatenate([d, *[steady_variables(t) for t in trims]])
        z = polish_trims(problem, z, self._gc_lbz, self._gc_ubz, self._gc_lbg, p)
        residual = np.array(problem.function("equalities")(z, p)[0]).ravel() - self._gc_lbg[problem.equalities]
        if not np.max(np.abs(residual), initial=0.0) <= EQUATION_TOL:
            raise TrimFailedError(
                f"MissionComponent: the trims did not polish (scaled residual {np.abs(residual).max():.3g})"
            )
        self._gc_last = (d, z, p)
        return z, p

    def compute(self, inputs, outputs) -> None:
        z, p = self._gc_solve(inputs)
        nw, nd = self._gc_problem.nw, self._gc_nd
        for k in range(len(self._gc_points)):
            outputs[f"trim_{k}"] = z[nd + k * nw : nd + (k + 1) * nw]
        values = np.array(self._gc_metric_fn(z, p)[0]).ravel()
        for (label, _, _), value in zip(self._gc_outputs, values, strict=False):
            outputs[label] = value
        for label, start, size in self._gc_stability:
            outputs[label] = values[start : start + size]

    def compute_partials(self, inputs, partials) -> None:
        z, p = self._gc_solve(inputs)
        problem, nd, nw = self._gc_problem, self._gc_nd, self._gc_problem.nw
        jac = np.array(problem.function("equalities")(z, p)[1].full())
        dy_dd = -np.linalg.solve(jac[:, self._gc_free], jac[:, :nd])  # implicit-function theorem
        dz_dd = np.zeros((len(z), nd))
        dz_dd[:nd] = np.eye(nd)
        dz_dd[self._gc_free] = dy_dd
        metric_jac = np.array(self._gc_metric_fn(z, p)[1].full())
        dm_dd = metric_jac @ dz_dd
        for j, name in enumerate(self._gc_design):
            for k in range(len(self._gc_points)):
                partials[f"trim_{k}", om_name(name)] = dz_dd[nd + k * nw : nd + (k + 1) * nw, j]
            for i, (label, _, _) in enumerate(self._gc_outputs):
                partials[label, om_name(name)] = dm_dd[i, j]
            for label, start, size in self._gc_stability:
                partials[label, om_name(name)] = dm_dd[start : start + size, j]


def mission_component(
    model: GliderModel,
    design: Sequence[str] | Mapping[str, Any],
    mission: Sequence[Mapping[str, Any]],
    metrics: Sequence[str] = ("horizontal_speed",),
    p: np.ndarray | None = None,
) -> MissionComponent:
    """A :class:`MissionComponent` (``design``: names, or a design dict whose keys are used)."""
    return MissionComponent(model=model, design=list(design), mission=list(mission), metrics=tuple(metrics), p=p)


__all__ = ["MissionComponent", "mission_component", "om_name"]
