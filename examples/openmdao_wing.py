"""
A glider wing designed in OpenMDAO
==================================

A glider wing designed in OpenMDAO (SLSQP on the exact partials of glider_casadi's
MissionComponent), against ``gc.optimize_design`` on the same problem.

Two problems on utp-rectangular, both maximising the mean horizontal speed of the glides:

* ``TWO_GLIDES``: root chord and x of the wing for glides at -25 deg (net buoyancy +0.1 kg)
  and +25 deg (-0.1 kg), tip-chord Reynolds number >= 2e4 and G_V >= 0.3;
* ``README``: the README's mission (the two glides and a spiral at 30 deg roll-mass angle,
  weight 0) with root chord, span and x, every mode decaying at >= 0.01 1/s (the Routh
  conditions of the component's ``stability_<k>`` outputs), turn radius <= 25 m at the spiral,
  tip-chord Re >= 2e4 and G_V >= 0.3.

Run ``python examples/openmdao_wing.py`` (needs ``pip install 'glider_casadi[openmdao]'``).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import openmdao.api as om

import glider_casadi as gc
from glider_casadi.design import get_metric
from glider_casadi.interfaces.openmdao import MissionComponent, om_name

GLIDES = [
    {"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1},
    {"kind": "glide", "flight_path_angle": math.radians(25), "net_buoyancy": -0.1},
]
SPIRAL = {
    "kind": "spiral",
    "flight_path_angle": math.radians(-25),
    "net_buoyancy": 0.1,
    "roll_mass_angle": math.radians(30),
    "weight": 0,
}
PROBLEMS: dict[str, dict[str, Any]] = {
    "TWO_GLIDES": {
        "mission": GLIDES,
        "design": {"wing.root_chord": (0.06, 0.2), "wing.x": (-0.1, 0.1)},
        "constraints": [("wing.tip_chord_reynolds", 2e4, None), ("G_V", 0.3, None)],
    },
    "README": {
        "mission": [*GLIDES, SPIRAL],
        "design": {"wing.root_chord": (0.06, 0.2), "wing.span": (0.6, 1.2), "wing.x": (-0.1, 0.1)},
        "constraints": [
            ("max_real_eigenvalue", None, -0.01),
            ("turn_radius_magnitude", None, 25.0, 2),
            ("wing.tip_chord_reynolds", 2e4, None),
            ("G_V", 0.3, None),
        ],
    },
}


def openmdao_problem(model: gc.GliderModel, mission: list, design: dict, constraints: list) -> om.Problem:
    """The OpenMDAO problem of an ``optimize_design`` request (objective: the weighted mean
    horizontal speed; constraints as (metric, lower, upper[, point])), solved by SLSQP."""
    sigma = next((-c[2] for c in constraints if c[0] == "max_real_eigenvalue"), None)
    metrics = ["horizontal_speed"] + [c[0] for c in constraints if c[0] != "max_real_eigenvalue"]
    prob = om.Problem(reports=False)
    comp = MissionComponent(model=model, design=list(design), mission=mission, metrics=metrics, stability_sigma=sigma)
    prob.model.add_subsystem("glider", comp, promotes=["*"])
    weights = [pt.get("weight", 1.0) for pt in mission]
    terms = [k for k, w in enumerate(weights) if w > 0]
    expression = " + ".join(f"{weights[k]} * s{k}" for k in terms)
    prob.model.add_subsystem(
        "mean",
        om.ExecComp(f"speed = ({expression}) / {sum(weights[k] for k in terms)}"),
        promotes_inputs=[(f"s{k}", f"horizontal_speed_{k}") for k in terms],
    )
    for name, (lo, hi) in design.items():
        prob.model.add_design_var(om_name(name), lower=lo, upper=hi, ref=hi - lo)
    prob.model.add_objective("mean.speed", scaler=-10.0)  # maximise
    for c in constraints:
        name, lo, hi = c[0], c[1], c[2]
        points = [c[3]] if len(c) == 4 else range(len(mission))
        for k in points:
            if name == "max_real_eigenvalue":
                prob.model.add_constraint(f"stability_{k}", lower=0.0)
                continue
            kind = mission[k].get("kind", "glide")
            if kind not in (("glide",) if name in ("G_H", "G_V") else get_metric(name).kinds):
                continue  # (not defined at that point, e.g. G_V at a spiral)
            label = f"{om_name(name)}_{k}"
            scale = max(abs(v) for v in (lo, hi) if v is not None) or 1.0
            prob.model.add_constraint(label, lower=lo, upper=hi, ref=scale)
    prob.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=1e-12, maxiter=200, disp=False)
    prob.setup()
    return prob


def compare(model: gc.GliderModel, problem: str) -> dict[str, dict[str, float]]:
    """The OpenMDAO optimum of ``PROBLEMS[problem]`` and optimize_design's."""
    spec = PROBLEMS[problem]
    prob = openmdao_problem(model, spec["mission"], spec["design"], spec["constraints"])
    with warnings.catch_warnings():  # (Routh entries that no design variable moves)
        warnings.simplefilter("ignore", om.DerivativesWarning)
        prob.run_driver()
    found = {name: float(prob.get_val(om_name(name))[0]) for name in spec["design"]}
    reference = gc.optimize_design(
        model,
        design=spec["design"],
        mission=spec["mission"],
        objective=("max", "horizontal_speed"),
        constraints=spec["constraints"],
    )
    return {
        "openmdao": {**found, "objective": float(prob.get_val("mean.speed")[0])},
        "optimize_design": {**reference.design, "objective": reference.objective_value},
    }


def main() -> dict[str, dict[str, dict[str, float]]]:
    model = gc.build_model(gc.load_vehicle("utp-rectangular"))
    out = {}
    for problem in PROBLEMS:
        out[problem] = result = compare(model, problem)
        print(f"{problem}: OpenMDAO SLSQP {result['openmdao']}")
        print(f"{problem}: optimize_design {result['optimize_design']}")
    return out


if __name__ == "__main__":
    main()
