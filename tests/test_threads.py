"""One model shared by several threads: every result equals the serial one, nothing crashes."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import glider_casadi as gc


def test_threads_sharing_one_model_give_the_serial_results(presets):
    model = gc.build_model(presets["utp-tapered"])
    requests = [("glide", {"flight_path_angle": math.radians(-20 - k), "speed": 0.25 + 0.01 * k}) for k in range(8)]
    # more free controls than equations: the IPOPT path, which crashes the interpreter without the lock
    requests += [
        (
            "glide",
            {
                "flight_path_angle": math.radians(-22 - k),
                "speed": 0.3,
                "free": ("net_buoyancy", "movable_mass_x", "elevator"),
            },
        )
        for k in range(6)
    ]
    requests += [
        ("spiral", {"net_buoyancy": 0.1, "movable_mass_x": 0.02, "roll_mass_angle": math.radians(10 + 2 * k)})
        for k in range(4)
    ]

    def run(item):
        kind, kwargs = item
        trim = (gc.solve_steady_glide if kind == "glide" else gc.solve_steady_spiral)(model, **kwargs)
        lin = gc.linearize(model, trim, "reduced", inputs=())
        return trim.u, trim.x, lin.A

    serial = [run(item) for item in requests]
    with ThreadPoolExecutor(max_workers=4) as pool:
        for _ in range(3):
            for (u, x, a), (u0, x0, a0) in zip(pool.map(run, requests), serial, strict=True):
                np.testing.assert_allclose(u, u0, rtol=1e-12, atol=1e-15)
                np.testing.assert_allclose(x, x0, rtol=1e-12, atol=1e-15)
                np.testing.assert_allclose(a, a0, rtol=1e-12, atol=1e-15)
