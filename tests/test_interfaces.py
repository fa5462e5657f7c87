"""The model for other tools: symbols, implicit form, outputs, units, parameter roles, exporters
(python-control, do-mpc, acados fields, C) and named state-space models.

Independent truths: the implicit residual vanishes on a simulated trajectory whose derivative is
taken by finite differences in time (not from f); outputs equal the trims' own kinematics; the
python-control linearisation (finite differences) equals our exact one; compiled C equals f.
"""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

import glider_casadi as gc
from glider_casadi.dynamics import OUTPUT_NAMES, STATE_NAMES
from glider_casadi.errors import ExportError, LinearizationError, ModelError, VehicleValidationError
from glider_casadi.linearize import full_jacobians
from glider_casadi.vehicles import dumps_vehicle, loads_vehicle, vehicle_from_dict, vehicle_to_dict


@pytest.fixture(scope="module")
def tapered(model_of):
    return model_of("utp-tapered")


@pytest.fixture(scope="module")
def glide(tapered):
    return gc.solve_steady_glide(tapered, flight_path_angle=math.radians(-25), speed=0.3)


@pytest.fixture(scope="module")
def spiral(tapered):
    return gc.solve_steady_spiral(tapered, net_buoyancy=0.05, roll_mass_angle=math.radians(20))


def _perturbed_run(model, trim):
    x0 = trim.x.copy()
    x0[STATE_NAMES.index("q")] += 0.02
    x0[STATE_NAMES.index("v")] += 0.01
    return gc.simulate(model, x0, 20.0, u=trim.u, dt=0.01, p=trim.p)


def test_f_impl_vanishes_along_a_simulated_trajectory(tapered, glide):
    run = _perturbed_run(tapered, glide)
    dt = run.t[1] - run.t[0]
    xdot_fd = (run.x[2:] - run.x[:-2]) / (2 * dt)  # central differences in time, independent of f
    worst = 0.0
    for k in range(1, len(run.t) - 1, 50):
        r = np.array(tapered.f_impl(run.x[k], xdot_fd[k - 1], run.u[k], run.p)).ravel()
        scale = np.abs(np.array(tapered.F(run.x[k], run.u[k], run.p))).max() + 1e-3
        worst = max(worst, np.abs(r).max() / scale)
        exact = np.array(tapered.f_impl(run.x[k], tapered.xdot(run.x[k], run.u[k], run.p), run.u[k], run.p)).ravel()
        assert np.abs(exact).max() <= 1e-12 * max(1.0, scale)
    assert worst < 1e-4  # O(dt^2) of the finite difference


@pytest.mark.parametrize("built", ["SX", "MX"])
@pytest.mark.parametrize("kind", ["SX", "MX"])
def test_symbols_reproduce_f_for_sx_and_mx_models(presets, models, mx_models, built, kind):
    model = (models if built == "SX" else mx_models)["utp-tapered"]
    s = model.symbols(kind)
    assert s.state_names[6] == "surge_velocity" and s.fossen_names[6] == "u"
    assert s.input_names == model.input_names and "wing.span" in s.parameter_names
    assert set(s.parameter_names) == set(model.dynamic_parameter_names)
    fn = s.function("check", ("f", "y", "force"))
    rng = np.random.default_rng(1)
    x = np.concatenate([[1, 2, 3], rng.uniform(-0.3, 0.3, 3), [0.3], rng.normal(0, 0.02, 5)])
    u = model.input_vector(net_buoyancy=0.03)
    pd = [model.p[model.param_index(n)] for n in s.parameter_names]
    xdot, y, force = (np.array(v).ravel() for v in fn(x, u, pd))
    assert np.allclose(xdot, models["utp-tapered"].xdot(x, u), rtol=1e-12, atol=1e-14)
    assert np.allclose(force, models["utp-tapered"].residual(x, u), rtol=1e-12, atol=1e-14)
    assert np.allclose(y, np.array(models["utp-tapered"].outputs(x, u, model.p)).ravel(), rtol=1e-12)
    impl = s.function("impl", ("f_impl",))
    assert np.abs(np.array(impl(x, xdot, u, pd))).max() < 1e-12


def test_symbols_parameter_choice_and_errors(tapered):
    s = tapered.symbols(parameters=("wing.span", "hull.drag_factor"))
    assert all(s.units[name] == s.units[symbol] for name, symbol in zip(s.state_names, s.fossen_names, strict=True))
    assert s.p.shape == (2, 1) and s.units.parameter == {"wing.span": "m", "hull.drag_factor": "-"}
    with pytest.raises(ModelError, match="kind"):
        tapered.symbols("DM")
    with pytest.raises(ModelError, match="not in this model"):
        tapered.symbols(parameters=("wing.nope",))


@pytest.mark.parametrize("which", ["glide", "spiral"])
def test_outputs_equal_the_trims_kinematics(tapered, glide, spiral, which):
    trim = glide if which == "glide" else spiral
    y = dict(zip(tapered.output_names, np.array(tapered.outputs(trim.x, trim.u, trim.p)).ravel(), strict=True))
    assert y["speed"] == pytest.approx(trim.speed, rel=1e-12)
    assert y["angle_of_attack"] == pytest.approx(trim.alpha, abs=1e-12)
    assert y["sideslip"] == pytest.approx(trim.beta, abs=1e-12)
    assert y["flight_path_angle"] == pytest.approx(trim.flight_path_angle, abs=1e-10)
    assert y["sink_rate"] == pytest.approx(trim.sink_rate, rel=1e-10)
    assert y["horizontal_speed"] == pytest.approx(trim.horizontal_speed, rel=1e-10)
    assert y["turn_rate"] == pytest.approx(trim.yaw_rate, abs=1e-12)
    assert y["depth"] == 0.0
    # the outputs follow a simulated spiral: depth grows at the sink rate, heading at the turn rate
    run = gc.simulate(tapered, trim, 10.0, u=trim.u, dt=1.0)
    y_end = dict(zip(tapered.output_names, np.array(tapered.outputs(run.x[-1], trim.u, trim.p)).ravel(), strict=True))
    assert y_end["depth"] == pytest.approx(10.0 * trim.sink_rate, rel=1e-6)
    assert run.state("psi")[-1] == pytest.approx(10.0 * trim.yaw_rate, rel=1e-6, abs=1e-9)


def test_units_bounds_and_rate_limits(presets, tapered):
    units = tapered.units
    assert set(units.state) == set(STATE_NAMES) and set(units.output) == set(OUTPUT_NAMES)
    assert set(units.parameter) == set(tapered.param_names)
    assert units["q"] == "rad/s" and units["net_buoyancy"] == "kg" and units["wing.root_chord"] == "m"
    with pytest.raises(ModelError, match="no unit"):
        units["nothing"]
    lo, hi = tapered.state_bounds()
    assert lo[STATE_NAMES.index("u")] == 0.0 and hi[STATE_NAMES.index("theta")] == pytest.approx(math.radians(85))
    ulo, uhi = tapered.input_bounds()
    assert np.all(ulo < uhi)
    data = vehicle_to_dict(presets["utp-tapered"])
    data["rate_limits"] = {"net_buoyancy": 0.004, "roll_mass_angle_deg": 10.0}
    vehicle = vehicle_from_dict(data)
    assert dict(vehicle.rate_limits) == {"net_buoyancy": 0.004, "roll_mass_angle": pytest.approx(math.radians(10))}
    again = loads_vehicle(dumps_vehicle(vehicle))
    assert again.rate_limits == vehicle.rate_limits
    assert gc.build_model(again).rate_limits == dict(vehicle.rate_limits)
    assert len(gc.build_model(again).param_names) == len(tapered.param_names)  # rate limits are not parameters
    for bad, match in (
        ({"thrust": 1.0}, "an input"),
        ({"net_buoyancy": -1.0}, "positive"),
        ({"net_buoyancy_deg": 1.0}, "angle input"),
    ):
        data["rate_limits"] = bad
        with pytest.raises(VehicleValidationError, match=match):
            vehicle_from_dict(data)


def test_parameter_roles(model_of):
    slocum = model_of("slocum-like")
    roles = slocum.parameter_roles
    assert roles["hull.length"] == "metadata"  # a K-coefficient vehicle: the hull geometry is unused
    assert roles["max_angle_of_attack"] == "limit"
    assert roles["mass.ballast.net_buoyancy_range[1]"] == "limit"
    x = slocum.state_vector(u=0.3, v=0.01, w=0.01, phi=0.1, theta=-0.4, p=0.01, q=0.02, r=0.03)
    u = slocum.input_vector(net_buoyancy=0.1, roll_mass_angle=0.2)
    for name, role in roles.items():  # metadata and limits never change f; dynamics entries do
        p = slocum.p.copy()
        p[slocum.param_index(name)] *= 1.1
        p[slocum.param_index(name)] += 1e-3
        changed = not np.array_equal(slocum.xdot(x, u, p), slocum.xdot(x, u))
        if role != "dynamics":
            assert not changed, name
        elif not changed:  # roles are structural: only a zero factor may hide a dynamic entry
            assert name.startswith("mass.free_flooding_center") and slocum.value("mass.free_flooding_volume") == 0, name


def test_to_nlsys_linearisation_equals_ours(tapered, glide, spiral):
    import control

    sys = gc.to_nlsys(tapered, outputs="all")
    assert sys.name == "utp_tapered" and sys.state_labels[6] == "surge_velocity"
    assert sys.output_labels[-8:] == list(OUTPUT_NAMES)
    for trim in (glide, spiral):
        op = gc.nlsys_operating_point(tapered, trim, outputs="all")
        rates = sys.dynamics(0.0, op.states, op.inputs, {"p": trim.p})
        assert np.abs(rates[[3, 4, 6, 7, 8, 9, 10, 11]]).max() < 1e-9  # steady (position and heading move)
        lin = control.linearize(sys, op, eps=1e-7, params={"p": trim.p})
        ours = gc.linearize(tapered, trim)
        scale = max(1.0, np.abs(ours.A).max())
        assert np.abs(lin.A - ours.A).max() <= 1e-6 * scale
        assert np.abs(lin.B - ours.B).max() <= 1e-6 * max(1.0, np.abs(ours.B).max())
        flight = ours.to_statespace(outputs=list(OUTPUT_NAMES))
        assert np.abs(lin.C[12:] - flight.C).max() <= 1e-6 * max(1.0, np.abs(flight.C).max())
    with pytest.raises(ExportError, match="outputs"):
        gc.to_nlsys(tapered, outputs="some")


def test_statespace_is_named_and_keeps_its_trim(tapered, glide):
    lin = gc.linearize(tapered, glide, reduce="longitudinal")
    sys = lin.to_statespace(outputs=["speed", "angle_of_attack", "flight_path_angle", "theta"])
    assert sys.name == "utp-tapered glide gamma=-25deg V=300mm/s"  # no decimal commas, no '.'
    assert sys.trim is glide
    y0 = sys.operating_point.outputs
    assert y0 == pytest.approx([glide.speed, glide.alpha, glide.flight_path_angle, glide.theta], abs=1e-12)
    # C against central differences of the output function in the longitudinal states
    idx = [STATE_NAMES.index(s) for s in lin.state_names]
    k = [OUTPUT_NAMES.index(n) for n in ("speed", "angle_of_attack", "flight_path_angle")]
    for col, i in enumerate(idx):
        dx = np.zeros(12)
        dx[i] = 1e-6
        fd = (
            np.array(tapered.outputs(glide.x + dx, glide.u, glide.p)).ravel()
            - np.array(tapered.outputs(glide.x - dx, glide.u, glide.p)).ravel()
        ) / 2e-6
        assert sys.C[:3, col] == pytest.approx(fd[k], abs=1e-8)
    assert lin.to_statespace().output_labels == list(lin.state_names)
    with pytest.raises(LinearizationError, match="depends on"):
        lin.to_statespace(outputs=["turn_rate"])
    with pytest.raises(LinearizationError, match="distinct names"):
        lin.to_statespace(outputs=["speed", "speed"])


def test_acados_fields(tapered, glide):
    fields = gc.to_acados_model(tapered)
    assert fields.name == "glider_utp_tapered"
    assert fields.x.shape == (12, 1) and fields.p.shape[0] == len(tapered.dynamic_parameter_names)
    f = ca.Function("f", [fields.x, fields.u, fields.p], [fields.f_expl_expr])
    impl = ca.Function("i", [fields.x, fields.xdot, fields.u, fields.p], [fields.f_impl_expr])
    x = glide.x + 0.01
    xdot = np.array(f(x, glide.u, fields.p_values)).ravel()
    assert np.allclose(xdot, tapered.xdot(x, glide.u), rtol=1e-12, atol=1e-15)
    assert np.abs(np.array(impl(x, xdot, glide.u, fields.p_values))).max() < 1e-12
    try:
        import acados_template  # noqa: F401
    except ImportError:
        with pytest.raises(ExportError, match="acados"):
            fields.to_acados()


@pytest.mark.slow  # generates and compiles C
def test_export_c_equals_f(tmp_path, tapered):
    result = gc.export_c(tapered, tmp_path / "c", cflags=("-O0",), check_points=10)
    if result.library is None:
        pytest.skip(f"no C compiler: {result.reason}")
    assert result.max_error <= 1e-12 and result.header.exists() and result.source.exists()
    assert "glider_f" in result.header.read_text() and "glider_jacobians" in result.functions
    interface = json.loads((tmp_path / "c" / "glider_interface.json").read_text())
    assert interface["states"][6] == "surge_velocity" and len(interface["p"]) == len(tapered.param_names)
    jac = ca.external("glider_jacobians", str(result.library))
    x = tapered.state_vector(u=0.3, w=0.02, theta=-0.4, q=0.01)
    u = tapered.input_vector(net_buoyancy=0.05)
    a, b = (np.array(v) for v in jac(x, u, tapered.p))
    a_ref, b_ref = full_jacobians(tapered, x, u)
    assert np.allclose(a, a_ref, rtol=1e-12, atol=1e-14) and np.allclose(b, b_ref, rtol=1e-12, atol=1e-14)
    plain = gc.export_c(tapered, tmp_path / "plain", compile=False)
    assert plain.library is None and plain.reason == "compile=False" and plain.source.exists()


@pytest.fixture(scope="module")
def mpc_study(tmp_path_factory):
    pytest.importorskip("do_mpc", reason="do-mpc is not installed (pip install 'glider_casadi[mpc]')")
    from studies import mpc_glide_change

    out = tmp_path_factory.mktemp("mpc")
    results = mpc_glide_change.main(out, quick=True)
    for name in ("report.md", "results.json", "mpc_glide_change.png"):
        assert (out / name).stat().st_size > 0
    return results


@pytest.mark.slow  # the quick MPC study (about 12 s)
def test_do_mpc_closed_loop_reaches_the_target_glide(mpc_study, tapered):
    assert mpc_study["setup"]["steps"] == 10
    assert abs(mpc_study["final_error"]["flight_path_angle_deg"]) < 0.05
    assert abs(mpc_study["final_error"]["speed_m_s"]) < 5e-4
    assert mpc_study["inputs_within_limits"]
    lo, hi = tapered.input_limits()["net_buoyancy"]  # the ballast range [kg]
    assert all(lo <= v <= hi for v in mpc_study["inputs"]["net_buoyancy"])


def test_to_do_mpc_model(tapered):
    pytest.importorskip("do_mpc", reason="do-mpc is not installed")
    dm = gc.to_do_mpc(tapered, uncertain={"hull.drag_factor": [0.9, 1.1]})
    assert list(dm.x.keys())[:12] == list(tapered.state_labels)
    assert "hull_drag_factor" in dm.p.keys() and dm.glider_uncertainty_values["hull_drag_factor"].tolist() == [0.9, 1.1]  # noqa: SIM118 (a CasADi struct: no __contains__)
    x = tapered.state_vector(u=0.3, w=0.02, theta=-0.4)
    u = tapered.input_vector(net_buoyancy=0.05)
    p = tapered.p.copy()
    p[tapered.param_index("hull.drag_factor")] = 1.1
    got = np.array(dm._rhs_fun(x, u, [], [], 1.1, [])).ravel()
    assert np.allclose(got, tapered.xdot(x, u, p), rtol=1e-12, atol=1e-15)


def test_mx_built_models_linearize_and_simulate_like_sx(models, mx_models):
    """An MX model's f holds a symbolic linear solve SX cannot evaluate; every tool must still
    work on it and agree with the SX model (regression: linearize and simulate built SX graphs)."""
    sx, mx = models["utp-tapered"], mx_models["utp-tapered"]
    glide_sx = gc.solve_steady_glide(sx, flight_path_angle=math.radians(-25), speed=0.3)
    glide_mx = gc.solve_steady_glide(mx, flight_path_angle=math.radians(-25), speed=0.3)
    assert np.allclose(gc.linearize(mx, glide_mx).A, gc.linearize(sx, glide_sx).A, rtol=1e-12, atol=1e-13)
    run_sx = gc.simulate(sx, glide_sx.x, 10.0, u=glide_sx.u * 1.01)
    run_mx = gc.simulate(mx, glide_mx.x, 10.0, u=glide_mx.u * 1.01)
    assert np.allclose(run_mx.x, run_sx.x, rtol=1e-9, atol=1e-11)
    fields = gc.to_acados_model(mx)
    assert fields.f_expl_expr.shape == (12, 1)
