"""Loading run configs, cars and tracks: what comes out, overrides, resolved config, JSON Schema."""
from __future__ import annotations

import inspect
import json
import math
import shutil
from pathlib import Path

import pytest
import yaml

from mltp.config import (
    CarFile,
    InputError,
    TrackFile,
    apply_overrides,
    json_schema,
    load_car,
    load_run,
    load_track,
    parse_override,
)
from mltp.ocp.settings import RunSettings
from mltp.track.ribbon import Ribbon
from mltp.vehicle.params import SETUP_PARAMETERS, car_field_names
from test_config_errors import TRACK_YAML  # an open sector of 8 samples on y = 0.002 x^2 (about 71 m)

REPO = Path(__file__).resolve().parents[1]
FSAE = REPO / "cars" / "fsae.yaml"

FULL_RUN_YAML = """\
car: ../cars/fsae.yaml
track: ../tracks/short.yaml
model: dt
mesh: {nodes: 150, spacing_m: null, placement: uniform, curvature_weight: 0.5, degree: 3, scheme: radau, road: interpolated}
start: {speed_mps: 15.0, n_m: null}
objective: {steer_rate_weight: 1.0e-3, torque_rate_weight: 1.0e-3}
solver: {linear_solver: mumps, max_iter: 3000, tol: 1.0e-6, acceptable_tol: 1.0e-4, max_wall_time_s: 3600, continuation: true, ipopt_options: {}}
sensitivities: [car.brakes.balance, car.aero.balance]
"""


def write_project(root: Path, run_yaml: str = FULL_RUN_YAML, track_yaml: str = TRACK_YAML) -> Path:
    (root / "cars").mkdir()
    (root / "tracks").mkdir()
    (root / "configs").mkdir()
    shutil.copy(FSAE, root / "cars" / "fsae.yaml")
    (root / "tracks" / "short.yaml").write_text(track_yaml)
    config = root / "configs" / "run.yaml"
    config.write_text(run_yaml)
    return config


def test_fsae_car_gives_si_params_with_angles_in_radians():
    car = load_car(FSAE)
    assert car.name == "mltp FSAE reference car"
    assert car.mass == 280.0
    assert (car.inertia_xx, car.inertia_yy, car.inertia_zz) == (40.0, 160.0, 180.0)
    assert car.a == pytest.approx(0.837)
    assert car.b == pytest.approx(1.55 - 0.837)
    assert car.max_steer == pytest.approx(math.radians(120.0))
    assert car.camber_front == pytest.approx(math.radians(-1.5))
    assert car.camber_rear == pytest.approx(math.radians(-1.0))
    assert (car.brake_balance, car.aero_balance) == (0.60, 0.45)
    assert car.max_power == 80000.0
    assert car.tyre.Fz0 == 700.0
    assert (car.tyre.pKy1, car.tyre.pDx1, car.tyre.rCy1) == (67.0, 1.65, 1.05)
    assert car.slip_control is True  # the default: traction control and ABS
    assert all(isinstance(getattr(car, name), (float, str, bool, type(car.tyre))) for name in car_field_names())


def test_full_run_config_loads(tmp_path):
    config = write_project(tmp_path)
    loaded = load_run(config)
    assert isinstance(loaded.settings, RunSettings)
    assert loaded.settings.model == "dt"
    assert loaded.settings.mesh.nodes == 150
    assert loaded.settings.mesh.spacing is None
    assert loaded.settings.solver.max_wall_time == 3600.0
    assert loaded.settings.start.speed == 15.0
    assert loaded.run.sensitivities == ["car.brakes.balance", "car.aero.balance"]
    assert loaded.run.car == "../cars/fsae.yaml"
    assert loaded.car_source == tmp_path / "cars" / "fsae.yaml"
    assert loaded.track_source == tmp_path / "tracks" / "short.yaml"
    assert loaded.car == load_car(FSAE)
    assert isinstance(loaded.ribbon, Ribbon)
    assert loaded.ribbon.length == pytest.approx(70.9, abs=0.5)
    assert loaded.track_file.name == "parabola"
    # The resolved config inlines the car and the track in place of their paths.
    assert loaded.resolved["car"]["brakes"]["balance"] == 0.60
    assert loaded.resolved["track"]["centerline"]["y_m"][-1] == 9.8
    assert yaml.safe_load(loaded.resolved_yaml) == loaded.resolved
    assert len(loaded.sha256) == 64


def test_defaults_fill_a_minimal_config_and_paths_are_relative_to_it(tmp_path, monkeypatch):
    config = write_project(tmp_path, run_yaml="car: ../cars/fsae.yaml\ntrack: ../tracks/short.yaml\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    loaded = load_run(config)
    assert loaded.settings == RunSettings()  # nodes 200, radau degree 3, mumps, ...
    assert loaded.resolved["mesh"]["nodes"] == 200
    assert loaded.resolved["track"]["smoothing"] == {"spacing_m": 2.0, "strength": 1.0}


def test_track_smoothing_defaults_are_the_ribbons():
    defaults = inspect.signature(Ribbon.from_samples).parameters
    track = yaml.safe_load(TRACK_YAML)
    smoothing = TrackFile.model_validate(track).smoothing
    assert smoothing.strength == defaults["smoothing"].default
    assert smoothing.spacing_m == defaults["resample_spacing"].default


def test_spacing_instead_of_nodes(tmp_path):
    config = write_project(tmp_path, run_yaml=FULL_RUN_YAML.replace("nodes: 150, spacing_m: null", "spacing_m: 2.5"))
    mesh = load_run(config).settings.mesh
    assert (mesh.nodes, mesh.spacing) == (None, 2.5)


def test_float_without_dot_is_a_float(tmp_path):
    config = write_project(tmp_path, run_yaml=FULL_RUN_YAML.replace("tol: 1.0e-6", "tol: 1e-7"))
    assert load_run(config).settings.solver.tol == 1e-7


def test_overrides_reach_car_settings_and_track(tmp_path):
    config = write_project(tmp_path)
    loaded = load_run(
        config,
        [
            "car.brakes.balance=0.62",
            "car.aero.balance=0.45",
            "mesh.nodes=800",
            "solver.tol=1e-8",
            "model=aba",
            "track.smoothing.strength=2.0",  # the track file has no smoothing block
            "solver.ipopt_options.mu_init=1e-4",  # free-form mapping: any key
            ("car.chassis.mass_kg", 300),  # already parsed (as sweeps pass them)
        ],
    )
    assert loaded.car.brake_balance == 0.62
    assert loaded.car.mass == 300.0
    assert loaded.settings.mesh.nodes == 800
    assert loaded.settings.solver.tol == 1e-8
    assert loaded.settings.model == "aba"
    assert loaded.settings.solver.extra_options == {"mu_init": 1e-4}
    assert loaded.track_file.smoothing.strength == 2.0
    assert loaded.resolved["car"]["brakes"]["balance"] == 0.62


def test_later_override_wins_and_mesh_can_switch_to_spacing(tmp_path):
    config = write_project(tmp_path)
    loaded = load_run(config, ["mesh.nodes=10", "mesh.nodes=null", "mesh.spacing_m=3"])
    assert (loaded.settings.mesh.nodes, loaded.settings.mesh.spacing) == (None, 3.0)


def test_sha256_follows_the_values_not_the_way_they_are_given(tmp_path):
    config = write_project(tmp_path)
    base = load_run(config)
    assert load_run(config).sha256 == base.sha256
    assert load_run(config, ["car.brakes.balance=0.60"]).sha256 == base.sha256
    changed = load_run(config, ["car.brakes.balance=0.62"])
    assert changed.sha256 != base.sha256
    assert load_run(config, ["mesh.nodes=151"]).sha256 not in (base.sha256, changed.sha256)


def test_resolved_yaml_loads_again_to_the_same_run(tmp_path):
    config = write_project(tmp_path)
    loaded = load_run(config, ["car.aero.cl=3.3"])
    copy = tmp_path / "resolved.yaml"
    copy.write_text(loaded.resolved_yaml)
    again = load_run(copy)
    assert again.sha256 == loaded.sha256
    assert again.car == loaded.car
    assert again.settings == loaded.settings
    assert isinstance(again.run.car, CarFile)
    assert again.car_source == copy


def test_load_track_reads_a_track_file(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text(TRACK_YAML)
    ribbon = load_track(path)
    assert isinstance(ribbon, Ribbon)
    assert ribbon.name == "parabola"
    assert not ribbon.closed


def test_parse_override():
    assert parse_override("car.brakes.balance=0.62") == ("car.brakes.balance", 0.62)
    assert parse_override(" track.closed = false") == ("track.closed", False)
    assert parse_override("solver.tol=1e-8") == ("solver.tol", 1e-8)
    assert parse_override("mesh.spacing_m=") == ("mesh.spacing_m", None)
    assert parse_override("sensitivities=[car.aero.cl]") == ("sensitivities", ["car.aero.cl"])
    assert parse_override("solver.ipopt_options.x=a=b") == ("solver.ipopt_options.x", "a=b")


def test_apply_overrides_copies_and_creates_missing_levels():
    resolved = {"car": {"brakes": {"balance": 0.6}}, "mesh": {"nodes": 10}}
    result = apply_overrides(resolved, [("car.brakes.balance", 0.5), ("start.speed_mps", 20.0)])
    assert result == {"car": {"brakes": {"balance": 0.5}}, "mesh": {"nodes": 10}, "start": {"speed_mps": 20.0}}
    assert resolved["car"]["brakes"]["balance"] == 0.6
    with pytest.raises(InputError, match="start has keys: speed_mps, n_m"):
        apply_overrides(resolved, [("start.speed", 20.0)])


def test_every_setup_parameter_is_a_valid_override_path(tmp_path):
    config = write_project(tmp_path)
    base = load_run(config)
    for key, field_name in SETUP_PARAMETERS.items():
        value = getattr(base.car, field_name) * 0.9
        assert getattr(load_run(config, [(key, value)]).car, field_name) == pytest.approx(value)


@pytest.mark.parametrize("kind", ["run", "car", "track"])
def test_json_schema_describes_every_property(kind):
    schema = json_schema(kind)
    json.dumps(schema)
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert schema["additionalProperties"] is False
    models = [schema, *schema.get("$defs", {}).values()]
    for model in models:
        for name, prop in model.get("properties", {}).items():
            assert prop.get("description"), f"{model.get('title')}.{name} has no description"
    if kind == "car":
        assert "brakes" in schema["required"]
        brakes = schema["$defs"]["Brakes"]["properties"]["balance"]
        assert (brakes["minimum"], brakes["maximum"]) == (0, 1)
    if kind == "run":
        assert {"car", "track", "mesh", "sensitivities"} <= set(schema["properties"])


def test_json_schema_of_unknown_kind():
    with pytest.raises(InputError, match="one of: run, car, track"):
        json_schema("tyre")


@pytest.mark.parametrize("path", sorted((REPO / "tracks").glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_tracks_validate_and_build(path):
    ribbon = load_track(path)
    assert ribbon.length > 0
