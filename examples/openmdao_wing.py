"""The wing of the README's two-glide mission designed in OpenMDAO (SLSQP on exact partials of
glider_casadi's MissionComponent), against ``gc.optimize_design`` on the same problem.

Design: wing root chord and wing x position of utp-rectangular; mission: glides at -25 deg
(net buoyancy +0.1 kg) and +25 deg (-0.1 kg); objective: the largest mean horizontal speed;
constraints: tip-chord Reynolds number >= 2e4 and vertical-plane margin G_V >= 0.3 at both
glides. Run ``python examples/openmdao_wing.py`` (needs ``pip install 'glider_casadi[openmdao]'``).
"""

from __future__ import annotations

import math

import openmdao.api as om

import glider_casadi as gc
from glider_casadi.interfaces.openmdao import MissionComponent, om_name

MISSION = [
    {"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1},
    {"kind": "glide", "flight_path_angle": math.radians(25), "net_buoyancy": -0.1},
]
DESIGN = {"wing.root_chord": (0.06, 0.2), "wing.x": (-0.1, 0.1)}
RE_MIN, GV_MIN = 2e4, 0.3
CONSTRAINTS = [("wing.tip_chord_reynolds", RE_MIN, None), ("G_V", GV_MIN, None)]


def openmdao_problem(model: gc.GliderModel) -> om.Problem:
    """The OpenMDAO problem: the mission component, the mean speed, SLSQP."""
    prob = om.Problem(reports=False)
    metrics = ("horizontal_speed", "wing.tip_chord_reynolds", "G_V")
    prob.model.add_subsystem(
        "glider", MissionComponent(model=model, design=list(DESIGN), mission=MISSION, metrics=metrics), promotes=["*"]
    )
    prob.model.add_subsystem(
        "mean",
        om.ExecComp("speed = (s0 + s1) / 2"),
        promotes_inputs=[("s0", "horizontal_speed_0"), ("s1", "horizontal_speed_1")],
    )
    for name, (lo, hi) in DESIGN.items():
        prob.model.add_design_var(om_name(name), lower=lo, upper=hi, ref=hi - lo)
    prob.model.add_objective("mean.speed", scaler=-10.0)  # maximise
    for k in range(len(MISSION)):
        prob.model.add_constraint(f"wing:tip_chord_reynolds_{k}", lower=RE_MIN, ref=RE_MIN)
        prob.model.add_constraint(f"G_V_{k}", lower=GV_MIN)
    prob.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=1e-12, maxiter=200, disp=False)
    prob.setup()
    return prob


def main() -> dict[str, dict[str, float]]:
    model = gc.build_model(gc.load_vehicle("utp-rectangular"))
    prob = openmdao_problem(model)
    prob.run_driver()
    found = {name: float(prob.get_val(om_name(name))[0]) for name in DESIGN}
    reference = gc.optimize_design(
        model, design=DESIGN, mission=MISSION, objective=("max", "horizontal_speed"), constraints=CONSTRAINTS
    )
    print(f"OpenMDAO SLSQP: {found}, mean horizontal speed {float(prob.get_val('mean.speed')[0]):.9f} m/s")
    print(f"optimize_design: {reference.design}, {reference.objective_value:.9f} m/s")
    return {
        "openmdao": {**found, "objective": float(prob.get_val("mean.speed")[0])},
        "optimize_design": {**reference.design, "objective": reference.objective_value},
    }


if __name__ == "__main__":
    main()
