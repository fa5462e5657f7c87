"""
Exporter: acados
================

The fields an ``acados`` ``AcadosModel`` needs (x, xdot, u, p, explicit and implicit dynamics)
as CasADi SX expressions; acados itself is not needed to build them
(``fields.to_acados()`` makes the ``AcadosModel`` where acados is installed).
"""

import casadi as ca
import numpy as np

import glider_casadi as gc

model = gc.build_model(gc.load_vehicle("utp-rectangular"))
fields = gc.to_acados_model(model)
print(fields)
# the explicit expression agrees with the model's own f at a random state
f = ca.Function("f", [fields.x, fields.u, fields.p], [fields.f_expl_expr])
rng = np.random.default_rng(0)
x = np.zeros(12)
x[6:] = rng.normal(scale=[0.3, 0.01, 0.02, 0.01, 0.01, 0.01])
u = model.input_vector(net_buoyancy=0.1)
error = np.max(np.abs(np.array(f(x, u, fields.p_values)) - np.array(model.f(x, u, model.p))))
print(f"largest difference from model.f: {error:.1e}")
assert error < 1e-12
