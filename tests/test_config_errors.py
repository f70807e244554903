"""Bad input: every problem is an InputError naming the file, key path, line, value and expectation."""
from __future__ import annotations

from pathlib import Path

import pytest

from mltp.config import InputError, load_car, load_run, load_track, parse_override
from mltp.config.errors import NOTHING, Problem

REPO = Path(__file__).resolve().parents[1]
FSAE_TEXT = (REPO / "cars" / "fsae.yaml").read_text()

TRACK_YAML = """\
name: parabola
closed: false
centerline:
  x_m: [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0]
  y_m: [0.0, 0.2, 0.8, 1.8, 3.2, 5.0, 7.2, 9.8]
  width_left_m: [4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0]
  width_right_m: [4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0]
"""

RUN_YAML = """\
car: ../cars/car.yaml
track: ../tracks/track.yaml
model: dt
mesh: {nodes: 50}
solver: {tol: 1.0e-6}
"""


def write_project(root: Path, *, car: str = FSAE_TEXT, track: str = TRACK_YAML, run: str = RUN_YAML) -> Path:
    for folder in ("cars", "tracks", "configs"):
        (root / folder).mkdir()
    (root / "cars" / "car.yaml").write_text(car)
    (root / "tracks" / "track.yaml").write_text(track)
    (root / "configs" / "run.yaml").write_text(run)
    return root / "configs" / "run.yaml"


def line_of(text: str, fragment: str) -> int:
    """1-based line of the only line of `text` containing `fragment`."""
    hits = [number for number, line in enumerate(text.splitlines(), start=1) if fragment in line]
    assert len(hits) == 1, (fragment, hits)
    return hits[0]


def problems_of(call, *args) -> tuple[Problem, ...]:
    with pytest.raises(InputError) as info:
        call(*args)
    return info.value.problems


def only_problem(call, *args) -> Problem:
    problems = problems_of(call, *args)
    assert len(problems) == 1, [str(p) for p in problems]
    return problems[0]


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """Run with the temporary project as the working directory, so files show as relative paths."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_out_of_range_names_file_line_key_value_and_expectation(in_tmp):
    car = FSAE_TEXT.replace("  balance: 0.60", "  balance: 1.4")
    write_project(in_tmp, car=car)
    problem = only_problem(load_run, "configs/run.yaml")
    line = line_of(car, "balance: 1.4")
    assert str(problem) == (
        f"cars/car.yaml:{line}: brakes.balance = 1.4: expected a number <= 1 (front share of the brake torque [-])"
    )
    assert (problem.source, problem.key, problem.line, problem.value) == ("cars/car.yaml", "brakes.balance", line, 1.4)


def test_missing_run_config(in_tmp):
    problem = only_problem(load_run, "configs/nope.yaml")
    assert problem.source == "configs/nope.yaml"
    assert "an existing file (not found)" in str(problem)


def test_missing_car_file_points_at_the_car_key(in_tmp):
    write_project(in_tmp, run=RUN_YAML.replace("../cars/car.yaml", "../cars/nope.yaml"))
    problem = only_problem(load_run, "configs/run.yaml")
    assert (problem.source, problem.key, problem.line, problem.value) == (
        "configs/run.yaml", "car", 1, "../cars/nope.yaml"
    )
    assert "cars/nope.yaml not found" in problem.expected


def test_missing_car_key(in_tmp):
    write_project(in_tmp, run=RUN_YAML.replace("car: ../cars/car.yaml\n", ""))
    problem = only_problem(load_run, "configs/run.yaml")
    assert (problem.source, problem.key, problem.value) == ("configs/run.yaml", "car", NOTHING)
    assert "path of the car YAML file" in problem.expected


def test_yaml_syntax_error_has_line_and_column(in_tmp):
    car = FSAE_TEXT.replace("  cd: 1.2\n", "  cd: [1.2\n")
    write_project(in_tmp, car=car)
    problem = only_problem(load_run, "configs/run.yaml")
    assert problem.source == "cars/car.yaml"
    assert problem.line is not None and problem.column is not None
    assert str(problem).startswith(f"cars/car.yaml:{problem.line}:{problem.column}: expected valid YAML (")


def test_duplicate_key(in_tmp):
    write_project(in_tmp, run=RUN_YAML + "model: aba\n")
    problem = only_problem(load_run, "configs/run.yaml")
    assert (problem.key, problem.line) == ("model", 6)
    assert "first given at line 3" in problem.expected


def test_top_level_must_be_a_mapping(in_tmp):
    write_project(in_tmp, track="- 1\n- 2\n")
    problem = only_problem(load_run, "configs/run.yaml")
    assert problem.source == "tracks/track.yaml"
    assert "a mapping of keys at the top level (found a list)" in str(problem)


def test_unknown_key_lists_the_valid_ones_and_suggests(in_tmp):
    car = FSAE_TEXT.replace("  mass_kg: 280.0", "  mas_kg: 280.0")
    write_project(in_tmp, car=car)
    problems = problems_of(load_run, "configs/run.yaml")
    by_key = {p.key: p for p in problems}
    assert set(by_key) == {"chassis.mas_kg", "chassis.mass_kg"}  # unknown, and the required one missing
    unknown = by_key["chassis.mas_kg"]
    assert unknown.line == line_of(car, "mas_kg: 280.0")
    assert "chassis has keys: mass_kg, inertia_kgm2" in unknown.expected
    assert "did you mean mass_kg?" in unknown.expected
    missing = by_key["chassis.mass_kg"]
    assert missing.line == line_of(car, "chassis:")  # the nearest key that is in the file
    assert "a value for this required key" in missing.expected


@pytest.mark.parametrize(
    ("old", "new", "key", "expected"),
    [
        ("  mass_kg: 280.0", "  mass_kg: heavy", "chassis.mass_kg", "a number (total mass"),
        ("  mass_kg: 280.0", "  mass_kg: true", "chassis.mass_kg", "a number (total mass"),
        ("  mass_kg: 280.0", '  mass_kg: "280"', "chassis.mass_kg", "a number (total mass"),
        ("  mass_kg: 280.0", "  mass_kg: .nan", "chassis.mass_kg", "a finite number"),
        ("  mass_kg: 280.0", "  mass_kg: -1", "chassis.mass_kg", "a number > 0"),
        ("  radius_m: 0.228", "  radius_m: 0", "wheels.radius_m", "a number > 0 (loaded rolling radius"),
        ("cog_to_front_axle_m: 0.837", "cog_to_front_axle_m: 1.6", "chassis.cog_to_front_axle_m", "wheelbase_m = 1.55"),
        ("drive: rear_open_differential", "drive: awd", "powertrain.drive", "'rear_open_differential'"),
        ("brakes:\n  balance: 0.60\n  max_torque_Nm: 2400.0\n", "brakes: 0.6\n", "brakes", "a mapping of keys"),
    ],
)
def test_wrong_type_and_out_of_range_in_the_car(in_tmp, old, new, key, expected):
    car = FSAE_TEXT.replace(old, new)
    assert car != FSAE_TEXT
    write_project(in_tmp, car=car)
    problems = [p for p in problems_of(load_run, "configs/run.yaml") if p.key == key]
    assert problems, key
    assert problems[0].source == "cars/car.yaml"
    assert problems[0].line == line_of(car, new.strip().split("\n")[0])
    assert expected in problems[0].expected


def test_load_car_alone_reports_the_car_file(tmp_path):
    path = tmp_path / "car.yaml"
    path.write_text(FSAE_TEXT.replace("camber_front_deg: -1.5", "camber_front_deg: -25"))
    problem = only_problem(load_car, path)
    assert problem.source == str(path)
    assert problem.key == "wheels.camber_front_deg"
    assert problem.expected.startswith("a number >= -10 (")


@pytest.mark.parametrize(
    ("line", "key", "expected"),
    [
        ("model: abc", "model", "'dt' or 'aba'"),
        ("mesh: {nodes: 50.5}", "mesh.nodes", "an integer"),
        ("mesh: {nodes: 50, spacing_m: 2.0}", "mesh.spacing_m", "give exactly one of nodes and spacing_m"),
        ("mesh: {nodes: 50, scheme: gauss}", "mesh.scheme", "'radau' or 'legendre'"),
        ("sensitivities: [car.brakes.bias]", "sensitivities[0]", "'car.brakes.balance'"),
        ("solver: {ipopt_options: {mu_init: [1]}}", "solver.ipopt_options", "mu_init: a number"),
        ("solver: {ipopt_options: {output_file: /tmp/x}}", "solver.ipopt_options", "output_file: a numerical IPOPT"),
        ("solver: {ipopt_options: {option_file_name: /etc/passwd}}", "solver.ipopt_options", "option_file_name"),
        ("solver: {ipopt_options: {linear_solver: ma27}}", "solver.ipopt_options", "solver.linear_solver"),
        ("solver: {ipopt_options: {mu_strategy: fast}}", "solver.ipopt_options", "monotone, adaptive"),
        ("solver: {ipopt_options: {max_iter: 1.5}}", "solver.ipopt_options", "max_iter: an integer"),
        ("start: {speed_mps: 0}", "start.speed_mps", "a number > 0"),
        ("objective: {steer_rate_weight: 1, torque: 2}", "objective.torque", "objective has keys"),
        ("color: red", "color", "the top level has keys: model, mesh"),
    ],
)
def test_bad_run_settings(in_tmp, line, key, expected):
    lines = RUN_YAML.splitlines()
    top = line.split(":")[0]
    lines = [existing for existing in lines if not existing.startswith(f"{top}:")]
    lines.insert(2, line)
    run = "\n".join(lines) + "\n"
    write_project(in_tmp, run=run)
    problem = only_problem(load_run, "configs/run.yaml")
    assert (problem.source, problem.key, problem.line) == ("configs/run.yaml", key, 3)
    assert expected in problem.expected


def test_bad_track_values(in_tmp):
    track = TRACK_YAML.replace(
        "  width_left_m: [4.0, 4.0, 4.0", "  width_left_m: [4.0, 4.0, -4.0"
    ).replace("  y_m: [0.0, 0.2, 0.8, ", "  y_m: [0.2, 0.8, ")
    write_project(in_tmp, track=track)
    problems = {p.key: p for p in problems_of(load_run, "configs/run.yaml")}
    assert set(problems) == {"centerline.width_left_m[2]", "centerline.y_m"}
    width = problems["centerline.width_left_m[2]"]
    assert (width.source, width.line, width.value) == ("tracks/track.yaml", 6, -4.0)
    assert width.expected.startswith("a number > 0 (distance from the centre line to the left edge [m])")
    assert "a list of 8 values, as many as x_m (got 7)" in problems["centerline.y_m"].expected


def test_degenerate_track_is_an_input_error_naming_the_track_file(in_tmp):
    track = TRACK_YAML.replace("[0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0]", "[0.0, 10.0, 10.0, 30.0, 40.0, 50.0, 60.0, 70.0]")
    track = track.replace("[0.0, 0.2, 0.8, 1.8, 3.2, 5.0, 7.2, 9.8]", "[0.0, 0.2, 0.2, 1.8, 3.2, 5.0, 7.2, 9.8]")
    write_project(in_tmp, track=track)
    problem = only_problem(load_run, "configs/run.yaml")
    assert (problem.source, problem.key, problem.line) == ("tracks/track.yaml", "centerline", 3)
    assert problem.expected.startswith("a usable track centre line (")
    assert "duplicated consecutive points" in problem.expected
    path = in_tmp / "tracks" / "track.yaml"
    assert only_problem(load_track, path).source == str(path)


def test_every_problem_of_every_file_at_once(in_tmp):
    car = FSAE_TEXT.replace("  balance: 0.60", "  balance: 1.4")
    track = TRACK_YAML.replace("closed: false", "closed: maybe")
    run = RUN_YAML.replace("model: dt", "model: abc")
    write_project(in_tmp, car=car, track=track, run=run)
    with pytest.raises(InputError) as info:
        load_run("configs/run.yaml", ["mesh.nodez=3", "nonsense"])
    rendered = str(info.value).splitlines()
    assert len(rendered) == len(info.value.problems) == 5
    assert {p.source for p in info.value.problems} == {"cars/car.yaml", "tracks/track.yaml", "configs/run.yaml", "--set"}
    assert any(line.startswith("tracks/track.yaml:2: closed = 'maybe': expected true or false (") for line in rendered)
    assert any(line.startswith("configs/run.yaml:3: model = 'abc': expected 'dt' or 'aba' (") for line in rendered)


def test_override_values_are_validated_and_blamed_on_the_command_line(in_tmp):
    write_project(in_tmp)
    problem = only_problem(load_run, "configs/run.yaml", ["car.brakes.balance=1.4"])
    assert (problem.source, problem.key, problem.line, problem.value) == ("--set", "car.brakes.balance", None, 1.4)
    assert str(problem) == "--set car.brakes.balance = 1.4: expected a number <= 1 (front share of the brake torque [-])"
    problem = only_problem(load_run, "configs/run.yaml", ["track.closed=3"])
    assert str(problem).startswith("--set track.closed = 3: expected true or false (")
    problem = only_problem(load_run, "configs/run.yaml", ["model=abc"])
    assert str(problem).startswith("--set model = 'abc': expected 'dt' or 'aba' (")
    # a whole block replaced from the command line: errors inside it are the override's too
    problem = only_problem(load_run, "configs/run.yaml", ["car.brakes={balance: 0.5}"])
    assert (problem.source, problem.key) == ("--set", "car.brakes.max_torque_Nm")


def test_override_that_makes_the_track_degenerate(in_tmp):
    write_project(in_tmp)
    problem = only_problem(load_run, "configs/run.yaml", ["track.closed=true"])
    assert problem.source == "tracks/track.yaml"
    assert "does not close" in problem.expected


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("car.brakes.balanc=0.6", "a known key path (car.brakes has keys: balance, max_torque_Nm; did you mean balance?)"),
        ("cars.brakes.balance=0.6", "the top level has keys: car, track, model"),
        ("mesh.nodes.count=3", "mesh.nodes is a single value, not a mapping"),
        ("track.centerline.x_m.3=1", "track.centerline.x_m is a single value"),
    ],
)
def test_unknown_override_path(in_tmp, override, expected):
    write_project(in_tmp)
    problem = only_problem(load_run, "configs/run.yaml", [override])
    assert (problem.source, problem.key) == ("--set", override.split("=")[0])
    assert expected in problem.expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("car.brakes.balance", "--set 'car.brakes.balance': expected KEY=VALUE"),
        ("=0.6", "--set '=0.6': expected KEY=VALUE"),
        ("car..balance=0.6", "--set 'car..balance': expected a dotted key path"),
        ("mesh.nodes=[1, 2", "--set mesh.nodes = '[1, 2': expected a YAML value ("),
    ],
)
def test_malformed_override(text, expected):
    problem = only_problem(parse_override, text)
    assert str(problem).startswith(expected)


def test_problem_rendering():
    assert str(Problem("a.yaml", "x.y", "a number", line=3, value="q")) == "a.yaml:3: x.y = 'q': expected a number"
    assert str(Problem("a.yaml", "x", "a value", line=3)) == "a.yaml:3: x: expected a value"
    assert str(Problem("a.yaml", "", "valid YAML (oops)", line=3, column=7)) == "a.yaml:3:7: expected valid YAML (oops)"
    long_list = str(Problem("a.yaml", "x", "short", value=list(range(100))))
    assert long_list.startswith("a.yaml: x = [0, 1, 2") and "..." in long_list and len(long_list) < 100
    with pytest.raises(ValueError):
        InputError([])
