"""
Exporter: do-mpc
================

A set-up ``do_mpc.model.Model`` of the glider, with the hull drag factor as an uncertain
parameter. Needs the ``mpc`` extra (``pip install "glider_casadi[mpc]"``); the study
``studies/mpc_glide_change.py`` closes the loop with an MPC built on it.
"""

import importlib.util

import glider_casadi as gc

if importlib.util.find_spec("do_mpc") is None:
    print('do-mpc is not installed: pip install "glider_casadi[mpc]"')
else:
    model = gc.build_model(gc.load_vehicle("utp-rectangular"))
    mpc_model = gc.to_do_mpc(model, uncertain={"hull.drag_factor": [0.9, 1.0, 1.1]})
    print("states:", list(mpc_model.x.keys())[:4], "... inputs:", list(mpc_model.u.keys()))
    print("uncertain parameters:", mpc_model.glider_parameter_names)
    assert mpc_model.n_x == 12
