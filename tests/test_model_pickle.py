"""Models pickle (as their vehicle and options; rebuilt on unpickling) and travel to process
pools and Dask workers, where their trims equal the parent's."""

from __future__ import annotations

import math
import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import glider_casadi as gc


def _glide(model: gc.GliderModel) -> tuple[list[float], list[float], list[float]]:
    trim = gc.solve_steady_glide(model, flight_path_angle=math.radians(-25.0), speed=0.3)
    return trim.x.tolist(), trim.u.tolist(), model.p.tolist()


def test_a_pickled_model_is_the_same_model(model_of, presets):
    model = model_of("utp-tapered")
    variant = gc.build_model(gc.parameters.with_changes(presets["utp-tapered"], **{"wing.span": 1.1}))
    for original in (model, variant):
        data = pickle.dumps(original)
        assert len(data) < 50_000  # (the vehicle and options, not the CasADi graphs)
        copy = pickle.loads(data)
        assert copy is not original and copy.vehicle == original.vehicle
        assert (copy.symbolic, copy.viscous, copy.compiled) == (original.symbolic, original.viscous, original.compiled)
        np.testing.assert_array_equal(copy.p, original.p)
        x, u, p = _glide(copy)
        np.testing.assert_allclose(x, _glide(original)[0], rtol=1e-12, atol=1e-14)
        np.testing.assert_array_equal(p, original.p)


def test_models_travel_to_a_process_pool(model_of):
    model = model_of("slocum-like")
    with ProcessPoolExecutor(max_workers=1) as pool:
        x, u, p = pool.submit(_glide, model).result(timeout=120)
    here = _glide(model)
    np.testing.assert_allclose(x, here[0], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(u, here[1], rtol=1e-12, atol=1e-14)


@pytest.mark.slow  # a 2-process Dask cluster
def test_models_travel_to_dask_workers(model_of):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed ([dask] extra)")
    model = model_of("slocum-like")
    with (
        distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = client.gather(client.map(_glide, [model, model], pure=False))
    here = _glide(model)
    for x, u, _ in remote:
        np.testing.assert_allclose(x, here[0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(u, here[1], rtol=1e-12, atol=1e-14)
