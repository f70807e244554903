"""Bad, careless and hostile input, one table: each case builds its input in a fresh folder, runs one
command line, and must end with exit code 2, one message naming what was wrong (the file, key or
option), no traceback, and the folder exactly as it was (nothing written, nothing replaced)."""
from __future__ import annotations

import shutil
from pathlib import Path
from typing import Callable

import pytest
import yaml
from typer.testing import CliRunner

from mltp.cli import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


class Workspace:
    """A folder with a run config, its car and its track (copies of the demo's), to be broken."""

    def __init__(self, folder: Path):
        self.folder = folder
        shutil.copy(ROOT / "cars" / "fsae.yaml", folder / "car.yaml")
        shutil.copy(ROOT / "tracks" / "short.yaml", folder / "track.yaml")
        self.run = {"car": "car.yaml", "track": "track.yaml", "mesh": {"nodes": 20, "placement": "uniform"}}
        self.write_run()

    @property
    def config(self) -> str:
        return str(self.folder / "run.yaml")

    def write_run(self, **changes) -> str:
        (self.folder / "run.yaml").write_text(yaml.safe_dump({**self.run, **changes}))
        return self.config

    def edit(self, name: str, change: Callable[[dict], None]) -> None:
        path = self.folder / name
        data = yaml.safe_load(path.read_text())
        change(data)
        path.write_text(yaml.safe_dump(data))

    def file(self, name: str, content: str | bytes) -> str:
        path = self.folder / name
        path.write_bytes(content.encode() if isinstance(content, str) else content)
        return str(path)

    def out(self, name: str = "out.h5") -> str:
        return str(self.folder / name)


def _set(section: str, key: str, value) -> Callable[[dict], None]:
    def change(data: dict) -> None:
        data[section][key] = value
    return change


def _validate_after(step: Callable[[Workspace], object]) -> Callable[[Workspace], list[str]]:
    """`mltp validate` of the run config once `step` has broken one of its files."""
    def build(ws: Workspace) -> list[str]:
        step(ws)
        return ["validate", ws.config]
    return build


def _edit_car(change: Callable[[dict], object]) -> Callable[[Workspace], list[str]]:
    return _validate_after(lambda ws: ws.edit("car.yaml", change))


def _validate_car(section: str, key: str, value) -> Callable[[Workspace], list[str]]:
    return _edit_car(_set(section, key, value))


def _validate_run(**changes) -> Callable[[Workspace], list[str]]:
    return lambda ws: ["validate", ws.write_run(**changes)]


def _solve(*args: str) -> Callable[[Workspace], list[str]]:
    return lambda ws: ["solve", ws.config, *args, "--out", ws.out()]


def _config_text(text: str | bytes) -> Callable[[Workspace], list[str]]:
    return lambda ws: ["validate", ws.file("run.yaml", text)]


def _centerline(change: Callable[[dict], None]) -> Callable[[Workspace], list[str]]:
    return _validate_after(lambda ws: ws.edit("track.yaml", lambda data: change(data["centerline"])))


def _nan_at(key: str, i: int) -> Callable[[dict], None]:
    def change(line: dict) -> None:
        line[key][i] = float("nan")
    return change


def _cut(line: dict) -> None:
    for values in line.values():
        if isinstance(values, list):
            del values[2:]


def _out_is_the_config(ws: Workspace) -> list[str]:
    return ["solve", ws.config, "--out", ws.config]


def _out_in_a_folder_that_is_a_file(ws: Workspace) -> list[str]:
    ws.file("notes", "x")
    return ["solve", ws.config, "--out", str(ws.folder / "notes" / "out.h5")]


def _out_is_a_folder(ws: Workspace) -> list[str]:
    (ws.folder / "results").mkdir()
    return ["solve", ws.config, "--out", str(ws.folder / "results")]


def _warm_start(content: str | bytes) -> Callable[[Workspace], list[str]]:
    return lambda ws: ["solve", ws.config, "--warm-start", ws.file("start.h5", content), "--out", ws.out()]


def _text_result(*command: str, out: tuple[str, str] | None = None) -> Callable[[Workspace], list[str]]:
    """`command` given a text file as its result file; `out` (OPTION, NAME): an output in the folder."""
    def build(ws: Workspace) -> list[str]:
        args = [*command, ws.file("r.h5", "not a result")]
        return args + ([out[0], ws.out(out[1])] if out else [])
    return build


def _sweep(*args: str) -> Callable[[Workspace], list[str]]:
    return lambda ws: ["sweep", ws.config, *args, "-o", str(ws.folder / "sweep")]


def _import(content: bytes, *args: str) -> Callable[[Workspace], list[str]]:
    return lambda ws: ["track", "import", ws.file("t.csv", content), *args, "-o", ws.out("t.yaml")]


CASES = {
    # the run config as a file
    "yaml syntax": (_config_text("car: [car.yaml\n"), "run.yaml:2"),
    "yaml tab indentation": (_config_text("car: car.yaml\nmesh:\n\tnodes: 20\n"), "run.yaml"),
    "yaml binary": (_config_text(bytes(range(256)) * 4), "run.yaml"),
    "yaml NUL character": (_config_text("car: car.yaml\x00\n"), "valid YAML"),
    "yaml empty": (_config_text(""), "run.yaml"),
    "yaml a list": (_config_text("- car.yaml\n- track.yaml\n"), "mapping"),
    "yaml a scalar": (_config_text("just words\n"), "mapping"),
    "yaml markup-like value": (_config_text("car: '[/x]'\n"), "[/x]"),
    "yaml deep nesting": (_config_text("a: " + "[" * 5000 + "]" * 5000 + "\n"), "nested at most"),
    # the run config's keys
    "run unknown key": (_validate_run(meshh={"nodes": 20}), "meshh"),
    "run missing car": (lambda ws: ["validate", ws.file("run.yaml", "track: track.yaml\n")], "car"),
    "run car file missing": (_validate_run(car="nowhere.yaml"), "nowhere.yaml"),
    "run track file missing": (_validate_run(track="nowhere.yaml"), "nowhere.yaml"),
    "run model unknown": (_validate_run(model="bicycle"), "model"),
    "run nodes text": (_validate_run(mesh={"nodes": "many"}), "nodes"),
    "run nodes one": (_validate_run(mesh={"nodes": 1}), "nodes"),
    "run nodes negative": (_validate_run(mesh={"nodes": -5}), "nodes"),
    "run degree zero": (_validate_run(mesh={"nodes": 20, "degree": 0}), "degree"),
    "run scheme unknown": (_validate_run(mesh={"nodes": 20, "scheme": "euler"}), "scheme"),
    "run placement unknown": (_validate_run(mesh={"nodes": 20, "placement": "random"}), "placement"),
    "run road unknown": (_validate_run(mesh={"nodes": 20, "road": "flat"}), "road"),
    "run spacing negative": (_validate_run(mesh={"spacing_m": -1.0}), "spacing_m"),
    "run start speed negative": (_validate_run(start={"speed_mps": -3.0}), "speed_mps"),
    "run tolerance zero": (_validate_run(solver={"tol": 0.0}), "tol"),
    "run linear solver unknown": (_validate_run(solver={"linear_solver": "ma27"}), "linear_solver"),
    "run ipopt output file": (_validate_run(solver={"ipopt_options": {"output_file": "/tmp/x"}}), "output_file"),
    "run ipopt option file": (_validate_run(solver={"ipopt_options": {"option_file_name": "/etc/passwd"}}),
                              "option_file_name"),
    "run ipopt option unknown": (_validate_run(solver={"ipopt_options": {"no_such_option": 1}}), "no_such_option"),
    "run rate weight negative": (_validate_run(objective={"steer_rate_weight": -1.0}), "steer_rate_weight"),
    # the car file
    "car a list": (_validate_after(lambda ws: ws.file("car.yaml", "- 1\n- 2\n")), "mapping"),
    "car unknown key": (_validate_car("chassis", "colour", "red"), "colour"),
    "car mass negative": (_validate_car("chassis", "mass_kg", -280.0), "mass_kg"),
    "car mass text": (_validate_car("chassis", "mass_kg", "heavy"), "mass_kg"),
    "car wheelbase zero": (_validate_car("chassis", "wheelbase_m", 0.0), "wheelbase_m"),
    "car cog high": (_validate_car("chassis", "cog_height_m", 100.0), "cog_height_m"),
    "car wheel radius": (_validate_car("wheels", "radius_m", 5.0), "radius_m"),
    "car brake balance": (_validate_car("brakes", "balance", 2.0), "balance"),
    "car drag negative": (_validate_car("aero", "cd", -0.5), "cd"),
    "car power zero": (_validate_car("powertrain", "max_power_W", 0.0), "max_power_W"),
    "car steering ratio zero": (_validate_car("steering", "ratio", 0.0), "ratio"),
    "car tyre load zero": (_validate_car("tyre", "Fz0_N", 0.0), "Fz0_N"),
    "car tyre stiffness negative": (_validate_car("tyre", "lateral", {"pKy1": -5.0}), "pKy1"),
    "car tyre missing": (_edit_car(lambda d: d.pop("tyre")), "tyre"),
    "car tir file missing": (_edit_car(lambda d: d.__setitem__("tyre", {"tir": "none.tir"})), "none.tir"),
    "car chassis missing": (_edit_car(lambda d: d.pop("chassis")), "chassis"),
    "car chassis key missing": (_edit_car(lambda d: d["chassis"].pop("mass_kg")), "mass_kg"),
    # the track file
    "track NaN sample": (_centerline(_nan_at("z_m", 3)), "z_m"),
    "track too few samples": (_centerline(_cut), "track.yaml"),
    "track a scalar": (_validate_after(lambda ws: ws.file("track.yaml", "12\n")), "mapping"),
    # command-line options
    "cli nodes negative": (_solve("--nodes", "-5"), "--nodes"),
    "cli nodes text": (_solve("--nodes", "lots"), "--nodes"),
    "cli nodes beyond memory": (_solve("--nodes", "100000000000000000000"), "memory"),
    "cli model unknown": (_solve("--model", "kart"), "--model"),
    "cli set without value": (_solve("--set", "mesh.nodes"), "mesh.nodes"),
    "cli set unknown key": (_solve("--set", "car.chassis.colour=red"), "colour"),
    "cli set bad value": (_solve("--set", "mesh.nodes=abc"), "mesh.nodes"),
    "cli set markup": (_solve("--set", "car.name=[/x]"), "car.name"),
    "cli config missing": (lambda ws: ["solve", str(ws.folder / "none.yaml"), "--out", ws.out()], "none.yaml"),
    # output paths
    "out names the config": (_out_is_the_config, "run.yaml"),
    "out is a folder": (_out_is_a_folder, "results"),
    "out below a file": (_out_in_a_folder_that_is_a_file, "notes"),
    # warm starts and result files
    "warm start text": (_warm_start("not a result"), "start.h5"),
    "warm start truncated HDF5": (_warm_start(b"\x89HDF\r\n\x1a\n" + bytes(600)), "start.h5"),
    "warm start missing": (lambda ws: ["solve", ws.config, "--warm-start", str(ws.folder / "none.h5"),
                                       "--out", ws.out()], "none.h5"),
    "summary of a text file": (_text_result("summary"), "r.h5"),
    "export of a text file": (_text_result("export", out=("--out", "r.csv")), "r.h5"),
    "plot of a text file": (_text_result("plot", out=("-o", "figs")), "r.h5"),
    "check energy of a text file": (_text_result("check", "energy"), "r.h5"),
    # sweeps and optimisation
    "sweep one value": (_sweep("--set", "car.brakes.balance=0.6"), "balance"),
    "sweep bad axis": (_sweep("--set", "car.brakes.balance=a:b:c"), "balance"),
    "sweep too many points": (_sweep("--set", "car.brakes.balance=0.5:0.7:100000000"), "balance"),
    "sweep unknown key": (_sweep("--set", "car.brakes.colour=1,2"), "colour"),
    "optimize beyond the range": (_solve("--optimize", "car.brakes.balance=-5:5"), "brakes.balance"),
    "optimize unknown key": (_solve("--optimize", "car.brakes.colour=0:1"), "colour"),
    # track import
    "import binary": (_import(bytes(range(256)) * 8, "--format", "centerline"), "t.csv"),
    "import unknown format": (_import(b"x,y\n0,0\n", "--format", "gpx"), "--format"),
    "import into a missing folder": (lambda ws: ["track", "import", ws.file("t.csv", "x_m,y_m,w_tr_right_m,w_tr_left_m\n"
                                                                           "0,0,4,4\n10,0,4,4\n20,0,4,4\n"),
                                                 "--format", "centerline", "-o",
                                                 str(ws.folder / "none" / "t.yaml")], "none"),
}


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): (p.is_dir(), p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*")}


@pytest.mark.parametrize("name", CASES)
def test_bad_input_is_refused_with_one_message_and_nothing_written(tmp_path, name):
    build, fragment = CASES[name]
    ws = Workspace(tmp_path)
    args = build(ws)
    before = _snapshot(tmp_path)
    result = runner.invoke(app, args)
    message = " ".join(result.output.split())
    assert result.exit_code == 2, (args, result.output, result.exception)
    assert "Traceback" not in result.output and not isinstance(result.exception, Exception), result.exception
    assert fragment in message, (fragment, result.output)
    assert _snapshot(tmp_path) == before
