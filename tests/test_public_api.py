"""The public API as a user meets it: every name of ``gc.__all__`` resolves and is documented
(docstring coverage 100 %: every function's parameters, every result dataclass's fields and every
public method or property), every public exception and warning is reachable from the top level,
``dir(gc)`` lists the lazily loaded names, and the reprs are concise."""

from __future__ import annotations

import dataclasses
import inspect
import re

import pytest

import glider_casadi as gc
import glider_casadi.errors as errors

SKIP_PARAMETERS = {"self", "cls", "args", "kwargs"}


def _mentions(doc: str, name: str) -> bool:
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", doc) is not None


def _documented_names(obj) -> list[str]:
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj)]
    if inspect.isclass(obj):
        if issubclass(obj, BaseException):
            return []
        return [p for p in inspect.signature(obj).parameters if p not in SKIP_PARAMETERS]
    return [p for p in inspect.signature(obj).parameters if p not in SKIP_PARAMETERS]


@pytest.mark.parametrize("name", sorted(gc.__all__))
def test_public_name_is_documented(name):
    obj = getattr(gc, name)
    doc = inspect.getdoc(obj) or ""
    assert len(doc) >= 20, f"{name} has no docstring"
    missing = [p for p in _documented_names(obj) if not _mentions(doc, p)]
    assert not missing, f"{name}: undocumented parameters/fields {missing}"
    if inspect.isclass(obj) and not issubclass(obj, BaseException):
        for attr, member in vars(obj).items():
            if attr.startswith("_"):
                continue
            target = member.fget if isinstance(member, property) else member
            if callable(target) or isinstance(member, property):
                assert inspect.getdoc(target), f"{name}.{attr} has no docstring"


@pytest.mark.parametrize("name", sorted(n for n in gc.__all__ if inspect.isfunction(getattr(gc, n))))
def test_numeric_parameters_state_their_units(name):
    """Every float parameter of a public function has its unit within a line or two of a mention
    of its name in the docstring ("[m]", "[rad]", "[-]", "SI")."""
    function = getattr(gc, name)
    doc = inspect.getdoc(function) or ""
    floats = [
        p.name
        for p in inspect.signature(function).parameters.values()
        if str(p.annotation) in ("float", "float | None") or isinstance(p.default, float)
    ]
    missing = []
    for parameter in floats:
        mentions = re.finditer(rf"(?<![A-Za-z0-9_]){re.escape(parameter)}(?![A-Za-z0-9_])", doc)
        if not any(re.search(r"\[[^\]]*\]|\bSI\b", doc[m.end() : m.end() + 160]) for m in mentions):
            missing.append(parameter)
    assert not missing, f"{name}: no unit near {missing}"


def test_every_public_exception_and_warning_is_reachable_from_the_top_level():
    classes = {
        n
        for n, o in vars(errors).items()
        if inspect.isclass(o) and issubclass(o, (Exception, Warning)) and o.__module__ == errors.__name__
    }
    assert len(classes) >= 15
    for name in classes:
        assert getattr(gc, name) is getattr(errors, name) and name in gc.__all__
    assert issubclass(gc.TrimInfeasibleError, ValueError) and issubclass(gc.TrimFailedError, RuntimeError)


def test_dir_lists_every_public_name_including_lazy_ones():
    listing = dir(gc)
    for name in gc.__all__:
        assert name in listing, name
    assert {"to_nlsys", "export_c", "calibrate"} <= set(listing)
    for name in gc.__all__:
        getattr(gc, name)  # resolves (lazy ones import their module)
    with pytest.raises(AttributeError, match="no attribute"):
        gc.no_such_name  # noqa: B018


def test_reprs_are_concise(utp_rectangular_model=None):
    from math import radians

    model = gc.build_model(gc.load_vehicle("utp-rectangular"))
    glide = gc.solve_steady_glide(model, flight_path_angle=radians(-25), speed=0.3)
    lin = gc.linearize(model, glide, "longitudinal", inputs=("elevator",))
    design = gc.design_lqr(lin, *gc.bryson_weights(lin))
    run = gc.simulate(model, glide, 5.0, u=glide.u)
    for obj in (glide, lin, design, run):
        text = repr(obj)
        assert "\n" not in text and len(text) < 400 and "array(" not in text, text
    assert "flight_path_angle=-25.000 deg" in repr(glide) and "speed=0.3 m/s" in repr(glide)
    assert "['u', 'w', 'q', 'theta']" in repr(lin)


def test_an_active_stability_bound_is_reported_as_the_upper_bound_it_is():
    """``max_real_eigenvalue <= -sigma`` is an upper bound: at the optimum where it binds (the
    fastest -25 deg glide over the span needs a longer span than the box's lower end to decay at
    0.05 1/s) it is reported 'upper', and the verified eigenvalue sits on it."""
    import math

    model = gc.build_model(gc.load_vehicle("utp-rectangular"))
    dive = {"kind": "glide", "flight_path_angle": math.radians(-25), "net_buoyancy": 0.1}
    result = gc.optimize_design(
        model,
        design={"wing.span": (0.6, 1.2)},
        mission=[dive],
        objective=("max", "horizontal_speed"),
        constraints=[("max_real_eigenvalue", None, -0.05)],
    )
    assert result.active == {"max_real_eigenvalue[0]": "upper"}
    assert result.metrics[0]["max_real_eigenvalue"] == pytest.approx(-0.05, abs=1e-8)
    assert 0.6 < result.design["wing.span"] < 1.2


def test_states_answer_to_both_labels():
    """Fossen symbols and the exporters' descriptive names label the same states everywhere."""
    from math import radians

    from glider_casadi.names import STATE_LABELS, STATE_NAMES

    model = gc.build_model(gc.load_vehicle("utp-rectangular"))
    assert model.state_vector(surge_velocity=0.3, pitch=-0.4).tolist() == model.state_vector(u=0.3, theta=-0.4).tolist()
    for symbol, label in zip(STATE_NAMES, STATE_LABELS, strict=True):
        assert model.state_index(symbol) == model.state_index(label)
    glide = gc.solve_steady_glide(model, flight_path_angle=radians(-25), speed=0.3)
    lin = gc.linearize(model, glide, "longitudinal")
    assert lin.state_index("pitch_rate") == lin.state_index("q") == 2
    sys = lin.to_statespace(outputs=["surge_velocity", "theta"])
    assert list(sys.output_labels) == ["u", "theta"]
    run = gc.simulate(model, glide, 2.0, u=glide.u)
    assert (run.state("heave_velocity") == run.state("w")).all()
    Q, _ = gc.bryson_weights(lin, max_state={"pitch_rate": 0.5})
    assert Q[2, 2] == pytest.approx(1 / 0.5**2) and (gc.bryson_weights(lin, max_state={"q": 0.5})[0] == Q).all()
    with pytest.raises(gc.ModelError, match="descriptive name"):
        model.state_index("speed")
    with pytest.raises(gc.LinearizationError, match="one of"):
        lin.state_index("yaw")  # a state, but not one of the longitudinal model's


def test_cache_folder_follows_the_platform_and_the_override(monkeypatch, tmp_path):
    from glider_casadi.private_cache import cache_root

    monkeypatch.delenv("GLIDER_CASADI_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    import sys

    if sys.platform.startswith("linux"):
        assert cache_root() == tmp_path / "xdg" / "glider_casadi"
    monkeypatch.setenv("GLIDER_CASADI_CACHE", str(tmp_path / "mine"))
    assert cache_root() == tmp_path / "mine"


def test_progress_degrades_to_log_lines_off_a_terminal(caplog):
    """Off a terminal (as here: pytest captures stderr) a long step logs lines, never '\\r'."""
    import logging

    from glider_casadi.progress import LineProgress, progress

    with caplog.at_level(logging.INFO, logger="glider_casadi"):
        reporter = progress(100, "sweep", unit="pt")
        assert isinstance(reporter, LineProgress)
        for _ in range(100):
            reporter.update(1)
        reporter.close()
    lines = [r.getMessage() for r in caplog.records]
    assert lines[0] == "sweep: 100/100 pt to do" and lines[-1].startswith("sweep: 100/100 pt (100 %")
    assert 10 <= len(lines) <= 12 and not any("\r" in line for line in lines)  # one line per 10 %


def test_written_results_carry_their_provenance(tmp_path):
    """A sweep file and the C export's interface JSON, read back: package version, git commit,
    vehicle name and hash, date and command."""
    import json
    import math

    import xarray as xr

    from glider_casadi.io import vehicle_hash
    from glider_casadi.vehicles import dumps_vehicle

    vehicle = gc.load_vehicle("utp-tapered")
    model = gc.build_model(vehicle)
    path = tmp_path / "sweep.nc"
    gc.sweep(
        model,
        {"wing.taper": [0.5, 1.0]},
        operating_point={"kind": "glide", "flight_path_angle": math.radians(-25), "speed": 0.3},
        metrics=["net_buoyancy"],
        checkpoint=path,
        progress=False,
        command="test-sweep",
    )
    with xr.open_dataset(path) as ds:
        attrs = dict(ds.attrs)
    assert attrs["glider_casadi_version"] == gc.__version__
    assert attrs["git_commit"] and attrs["date_created"].endswith("Z")
    assert attrs["vehicle"].startswith("utp-tapered")
    assert attrs["vehicle_sha256"] == vehicle_hash(attrs["vehicle_toml"])
    assert "test-sweep" in attrs["history"]
    export = gc.export_c(model, tmp_path / "c", compile=False)
    record = json.loads((tmp_path / "c" / "glider_interface.json").read_text())["provenance"]
    assert record["glider_casadi_version"] == gc.__version__ and record["vehicle"] == "utp-tapered"
    assert record["vehicle_sha256"] == vehicle_hash(dumps_vehicle(vehicle)) and len(record["vehicle_sha256"]) == 64
    assert record["date_created"].endswith("Z") and record["command"]
    assert export.interface["provenance"] == record


def test_plot_sweep_writes_png_svg_pdf_with_readable_labels(tmp_path, capsys):
    import math

    import matplotlib.image as mpimg

    from glider_casadi import cli
    from glider_casadi.plotting import readable_unit

    assert [readable_unit(u) for u in ("m s-1", "s-1", "kg m2", "1", "m")] == ["m/s", "1/s", "kg m^2", "-", "m"]
    model = gc.build_model(gc.load_vehicle("utp-tapered"))
    path = tmp_path / "s.nc"
    gc.sweep(
        model,
        {"wing.taper": [0.4, 0.7, 1.0], "wing.root_chord": [0.1, 0.14]},
        operating_point={"kind": "glide", "flight_path_angle": math.radians(-25), "speed": 0.3},
        metrics=["max_real_eigenvalue"],
        checkpoint=path,
        progress=False,
    )
    base = ["plot-sweep", str(path), "--x", "wing.taper", "--y", "wing.root_chord", "--var", "max_real_eigenvalue"]
    assert cli.main([*base, "--out", str(tmp_path / "f.png")]) == 0
    image = mpimg.imread(tmp_path / "f.png")
    assert image.shape[1] >= 6.4 * 150 - 1  # 150 dpi
    assert cli.main([*base, "--out", str(tmp_path / "f"), "--format", "svg"]) == 0
    svg = (tmp_path / "f.svg").read_text()
    assert "<svg" in svg
    assert cli.main([*base, "--out", str(tmp_path / "g.pdf")]) == 0
    assert (tmp_path / "g.pdf").read_bytes().startswith(b"%PDF")
    assert cli.main([*base, "--out", str(tmp_path / "h.png"), "--format", "pdf"]) == 2
    assert "does not end in .pdf" in capsys.readouterr().err
