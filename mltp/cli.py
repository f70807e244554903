"""`mltp` command line (DESIGN.md sec. 1.1): parse, call the library, render. The only module that prints.

Exit codes: 0 solved and converged; 1 the solver did not converge (the result is still written);
2 bad input or usage (nothing written); 130 interrupted (nothing half-written).
"""
from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.live import Live
from rich.markup import escape
from rich.table import Table

from mltp import interrupt
from mltp.atomic import replacing
from mltp.config import InputError, json_schema, load_run
from mltp.config.errors import OVERRIDE_SOURCE, Problem
from mltp.track.ribbon import TrackError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
                  help="Minimum-lap-time planning of race cars on 3D tracks.")
track_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Track files: import public data, show a track.")
app.add_typer(track_app, name="track")
check_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Physics checks of a solved result.")
app.add_typer(check_app, name="check")
tyre_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Tyre models (.tir property files or a car's tyre): curves, plot.")
app.add_typer(tyre_app, name="tyre")
out = Console(emoji=False)
err = Console(stderr=True, emoji=False)


def _fail_input(error: Exception) -> None:
    err.print(f"[bold red]error:[/] {escape(str(error))}", markup=True, highlight=False)
    raise typer.Exit(2)


def _load(config: Path, overrides: list[str], options: dict[str, str] | None = None):
    """The run; `options` maps a run-config key to the command-line option that set it (`--nodes`
    sets mesh.nodes), so that a problem with it names the option."""
    options = options or {}
    try:
        return load_run(config, overrides)
    except InputError as e:
        _fail_input(InputError([dataclasses.replace(p, source=options[p.key], key="")
                                if p.source == OVERRIDE_SOURCE and p.key in options else p for p in e.problems]))


def _check_out(target: Path, inputs: list[Path]) -> None:
    """An output file may not be an input, a folder, or below a file."""
    resolved = target.resolve()
    folder = next(p for p in resolved.parents if p.exists())
    if any(resolved == Path(p).resolve() for p in inputs) or target.is_dir() or not folder.is_dir():
        _fail_input(InputError([Problem(source="--out", key="", value=str(target),
                                        expected="a result path that is neither an input file nor a folder, "
                                                 "in a folder")]))


class _IpoptProgress:
    """One live line per stage: iteration, objective, primal infeasibility, elapsed time; written to
    a file or pipe (no terminal), one plain line per iteration instead."""

    def __init__(self, console: Console):
        self.console = console
        self.live: Live | None = None
        self.stage = ""
        self.last = None

    def __call__(self, stage, info) -> None:
        line = (f"{escape(stage):>10} iter {info.iteration:4d}  objective {info.objective:12.6f}  "
                f"inf_pr {info.inf_pr:9.2e}  {info.elapsed_s:7.1f} s")
        self.last = info
        if not self.console.is_terminal:
            self.stage = stage
            self.console.print(line, markup=False, highlight=False, soft_wrap=True)
            return
        if stage != self.stage:
            self.close()
            self.stage = stage
            self.live = Live(console=self.console, refresh_per_second=4, transient=False)
            self.live.start()
        self.live.update(f"[cyan]{line[:10]}[/]{line[10:]}")

    def close(self) -> None:
        if self.live is not None:
            self.live.stop()
            self.live = None


def _summary_table(rows: list[dict], title: str | None = None, varied: list[str] = ()) -> Table:
    """The results table; with `varied`, the file name and one column per varied setting after the time."""
    table = Table(title=title)
    columns = (["file"] if varied else []) + ["model", "status", "time (s)", *varied,
                                              "nodes", "vars", "cons", "iter", "wall (s)"]
    for col in columns:
        table.add_column(escape(col), justify="left" if col in ("file", "model", "status") else "right",
                         overflow="fold", min_width=len(col) if col in varied else None)
    for r in rows:
        style = "green" if r["status"] == "converged" else "red"
        cells = [escape(Path(r["file"]).name)] if varied else []
        cells += [r["model"], f"[{style}]{escape(r['status'])}[/]", f"{r['lap_time_s']:.3f}",
                  *[escape(_cell(r[k])) for k in varied],
                  str(r["nodes"]), str(r["variables"]), str(r["constraints"]), str(r["iterations"]), f"{r['wall_s']:.1f}"]
        table.add_row(*cells)
    return table


@app.command()
def solve(
    config: Path = typer.Argument(..., help="run config YAML"),
    model: Optional[str] = typer.Option(None, "--model", help="dt or aba (default: the config's model)"),
    out_file: Optional[Path] = typer.Option(None, "--out", help="result file (default results/<config>.h5)"),
    nodes: Optional[int] = typer.Option(None, "--nodes", help="number of mesh intervals N"),
    set_: list[str] = typer.Option([], "--set", help="override KEY=VALUE (dotted path), repeatable"),
    warm_start: Optional[Path] = typer.Option(None, "--warm-start", help="earlier result to start from"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress output"),
    as_json: bool = typer.Option(False, "--json", help="print the summary as JSON"),
    optimize: Optional[str] = typer.Option(None, "--optimize",
                                           help="KEY=LO:HI: make a setup parameter a decision variable"),
) -> None:
    """Solve one case and write one HDF5 result."""
    from mltp.pipeline import MODELS, solve_case
    from mltp.results.h5io import read_summary, write_result

    overrides = list(set_)
    if nodes is not None:
        overrides += [f"mesh.nodes={nodes}", "mesh.spacing_m=null"]
    if model is not None and model not in MODELS:
        _fail_input(InputError([Problem(source="--model", key="", value=model, expected=f"one of {', '.join(MODELS)}")]))
    run = _load(config, overrides, {"mesh.nodes": "--nodes"} if nodes is not None else None)
    if warm_start is not None and not warm_start.is_file():
        _fail_input(InputError([Problem(source="--warm-start", key="", value=str(warm_start),
                                        expected="an existing mltp result file (.h5)")]))
    target = out_file or Path("results") / f"{config.stem}.h5"
    _check_out(target, [config, run.car_source, run.track_source] + ([warm_start] if warm_start is not None else []))
    opt = _parse_optimize(optimize) if optimize is not None else None
    if opt is not None:  # both bounds must be values the key may take
        for bound in (opt.lo, opt.hi):
            _load(config, [*overrides, f"{opt.key}={bound!r}"])
    progress = None if (quiet or as_json) else _IpoptProgress(err)
    try:
        with interrupt.deferred():
            result = solve_case(run, model=model, warm_start=warm_start, progress=progress, optimize=opt)
    except InputError as e:
        _fail_input(e)
    except KeyboardInterrupt:
        err.print("[red]interrupted: nothing written[/]")
        raise typer.Exit(130)
    finally:
        if progress is not None:
            progress.close()
    if not result.converged and _holds_converged(target):
        target = target.with_name(f"{target.stem}.failed.h5")
        err.print(f"not converged: written to {target}, beside the converged result it would have replaced",
                  markup=False)
    write_result(target, result)
    rows = read_summary(target)
    if as_json:
        extra = {name: {"sensitivities": m.sensitivities,
                        **({"optimized": {m.attrs["optimized_parameter"]: m.attrs["optimized_value"]}}
                           if "optimized_parameter" in m.attrs else {}),
                        **({"worst_violation": {"s_m": m.attrs["worst_violation_s"],
                                                "row": m.attrs["worst_violation_row"],
                                                "value": m.attrs["worst_violation"]}}
                           if "worst_violation_s" in m.attrs else {})}
                 for name, m in result.models.items()}
        out.print_json(json.dumps({"file": str(target), "models": rows, "extra": extra}))
    elif not quiet:
        out.print(_summary_table(rows, title=f"{run.ribbon.name}: {target}"))
        for name, m in result.models.items():
            if "optimized_parameter" in m.attrs:
                out.print(f"{name}: optimum {m.attrs['optimized_parameter']} = {m.attrs['optimized_value']:.6g}")
            if m.sensitivities:
                out.print(_sensitivity_table(name, m.sensitivities))
            if "worst_violation_s" in m.attrs:
                out.print(f"{name}: not converged; the largest constraint violation, "
                          f"{m.attrs['worst_violation']:.3g} (scaled), is at s = {m.attrs['worst_violation_s']:.0f} m "
                          f"({m.attrs['worst_violation_row']} row)", markup=False)
    raise typer.Exit(0 if result.converged else 1)


def _holds_converged(path: Path) -> bool:
    """Whether `path` is a result file whose every model converged."""
    from mltp.results.h5io import read_summary

    try:
        rows = read_summary(path)
    except (OSError, KeyError, ValueError):
        return False
    return bool(rows) and all(r["status"] == "converged" for r in rows)


def _parse_optimize(text: str):
    """`car.brakes.balance=0.5:0.7` -> Optimize; exits 2 when malformed or not a setup parameter."""
    from mltp.pipeline import Optimize
    from mltp.vehicle.params import SETUP_PARAMETERS

    key, _, spec = text.partition("=")
    try:
        lo, hi = (float(v) for v in spec.split(":"))
        assert lo < hi and key in SETUP_PARAMETERS
    except (ValueError, AssertionError):
        _fail_input(InputError([Problem(source="--optimize", key=key, value=spec,
                                        expected=f"KEY=LO:HI with LO < HI, KEY one of {', '.join(SETUP_PARAMETERS)}")]))
    return Optimize(key, lo, hi)


def _sensitivity_table(model: str, sens: dict[str, float]) -> Table:
    table = Table(title=f"{model}: d(objective)/dp at the solution (envelope theorem)")
    table.add_column("parameter")
    table.add_column("d(time)/dp [s per unit]", justify="right")
    for key, value in sens.items():
        table.add_row(key, f"{value:+.6g}")
    return table


@app.command()
def validate(config: Path = typer.Argument(..., help="run config YAML"),
             set_: list[str] = typer.Option([], "--set", help="override KEY=VALUE")) -> None:
    """Load and validate a run config with its car and track; print what was found."""
    run = _load(config, list(set_))
    car, rib, st = run.car, run.ribbon, run.settings
    table = Table(title=f"{config}: valid", show_header=False)
    table.add_row("car", f"{car.name} ({run.car_source}): {car.mass:.1f} kg, wheelbase {car.wheelbase:.3f} m, "
                         f"{car.max_power / 1000:.0f} kW, k_b {car.brake_balance:.2f}, k_a {car.aero_balance:.2f}")
    table.add_row("track", f"{rib.name} ({run.track_source}): {rib.length:.1f} m, "
                           f"{'closed lap' if rib.closed else 'open sector'}")
    mesh = f"{st.mesh.nodes} intervals" if st.mesh.nodes else f"spacing {st.mesh.spacing} m"
    table.add_row("mesh", f"{mesh}, {st.mesh.placement}, {st.mesh.scheme} degree {st.mesh.degree}, "
                          f"road {st.mesh.road}")
    table.add_row("model", st.model)
    table.add_row("config sha256", run.sha256)
    out.print(table)


@app.command()
def schema(kind: str = typer.Argument("run", help="run, car or track"),
           output: Optional[Path] = typer.Option(None, "-o", "--output", help="write to FILE")) -> None:
    """JSON Schema of the YAML files (for editors)."""
    try:
        text = json.dumps(json_schema(kind), indent=2)
    except InputError as e:
        _fail_input(e)
    if output is None:
        sys.stdout.write(text + "\n")
        return
    _writable_file(output, "-o")
    with replacing(output) as tmp:
        tmp.write_text(text + "\n")


def _writable_file(path: Path, option: str) -> None:
    """Exit 2 unless `path` can be a file written: not a folder, in an existing folder."""
    if path.is_dir() or not path.parent.is_dir():
        _fail_input(InputError([Problem(source=str(path), key=option, expected="a file path in an existing folder")]))


@app.command()
def summary(files: list[Path] = typer.Argument(..., help="result files"),
            csv_file: Optional[Path] = typer.Option(None, "--csv", help="also write the table as CSV"),
            markdown: bool = typer.Option(False, "--markdown", help="print a Markdown table")) -> None:
    """Table of results: file, model, status, lap time, nodes, variables, iterations, wall time, and
    the settings that differ between the files (what a sweep or a comparison varied)."""
    from mltp.results.csvfile import write_csv
    from mltp.results.h5io import read_summary
    from mltp.results.settings_diff import file_settings, varied_settings

    rows, settings = [], {}
    for f in files:
        if not f.is_file():
            _fail_input(InputError([Problem(source=str(f), key="", expected="an existing result file")]))
        try:
            rows += read_summary(f)
            settings[str(f)] = file_settings(f)
        except (OSError, KeyError, ValueError) as e:
            _fail_input(InputError([Problem(source=str(f), key="", expected=f"an mltp result file ({e})")]))
    varied = [k for k in varied_settings(list(settings.values())) if k != "model"]
    for r in rows:
        r.update({k: settings[r["file"]].get(k, "") for k in varied})
    keys = ["file", "track", "model", "status", "lap_time_s", "nodes", "variables", "constraints",
            "iterations", "wall_s", *varied]
    if csv_file is not None:
        _writable_file(csv_file, "--csv")
        write_csv(csv_file, keys, [[r[k] for k in keys] for r in rows])
    if markdown:
        lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
        lines += ["| " + " | ".join(f"{r[k]:.3f}" if isinstance(r[k], float) else str(r[k]) for k in keys) + " |"
                  for r in rows]
        sys.stdout.write("\n".join(lines) + "\n")
    else:
        out.print(_summary_table(rows, varied=varied))


def _cell(value) -> str:
    """A table cell: numbers in %g, anything else as text."""
    return f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


def _existing(paths: list[Path]) -> None:
    for f in paths:
        if not f.exists():
            _fail_input(InputError([Problem(source=str(f), key="", expected="an existing mltp result file")]))


@app.command()
def plot(
    file: Path = typer.Argument(..., help="result file"),
    compare: list[Path] = typer.Option([], "--compare", help="further result files to overlay"),
    out_dir: Path = typer.Option(Path("figures"), "-o", "--out-dir", help="folder for the PNG figures"),
    zoom: Optional[str] = typer.Option(None, "--zoom", help="distance range S0:S1 [m] of the zoomed map"),
    speed_unit: str = typer.Option("m/s", "--speed-unit", help="m/s, km/h or mph"),
) -> None:
    """PNG figures: racing line, velocities and yaw rate, inputs, tyre loads, g-g diagram, friction use,
    and for the multibody suspension travel, camber and tyre deflection."""
    from mltp.results.plots import SPEED_UNITS, plot_result

    if speed_unit not in SPEED_UNITS:
        _fail_input(InputError([Problem(source="--speed-unit", key="", value=speed_unit,
                                        expected=f"one of {', '.join(SPEED_UNITS)}")]))

    files = [file, *compare]
    _existing(files)
    window = None
    if zoom is not None:
        try:
            window = tuple(float(v) for v in zoom.split(":"))
            assert len(window) == 2 and window[0] < window[1]
        except (ValueError, AssertionError):
            _fail_input(InputError([Problem(source="--zoom", key="", value=zoom, expected="S0:S1 with S0 < S1 [m]")]))
    try:
        written = plot_result(files, out_dir, zoom=window, speed_unit=speed_unit)
    except (OSError, KeyError) as e:
        _fail_input(InputError([Problem(source=str(file), key="", expected=f"an mltp result file ({e})")]))
    for path in written:
        out.print(str(path))


@app.command()
def report(
    inputs: list[Path] = typer.Argument(..., help="result files, or a sweep folder"),
    output: Path = typer.Option(Path("report.html"), "-o", "--output", help="HTML file to write"),
) -> None:
    """One self-contained HTML page: summary table, solver statistics and the figures."""
    from mltp.results.report import write_report

    _existing(inputs)
    try:
        path = write_report(inputs, output)
    except (OSError, KeyError, FileNotFoundError) as e:
        _fail_input(InputError([Problem(source=", ".join(map(str, inputs)), key="", expected=f"mltp results ({e})")]))
    out.print(str(path))


@app.command()
def kinematics(
    car: Path = typer.Argument(..., help="car YAML with a suspension: section"),
    out_dir: Path = typer.Option(Path("figures/kinematics"), "-o", "--out-dir", help="folder for the PNG figures"),
) -> None:
    """Suspension fit quality (the cubics of paper equation 2) and camber, steer/toe and spring length against travel."""
    from mltp.results.kinematics_plots import kinematics_report

    try:
        rows, written = kinematics_report(car, out_dir)
    except InputError as e:
        _fail_input(e)
    table = Table(title=f"{car}: suspension fit quality",
                  caption="residual: cubic of eq. 2 - solved closure on the grid; closure error: max |F| there")
    for col in ("corner", "coordinate", "max |residual|", "RMS residual", "closure error"):
        table.add_column(col, justify="left" if col in ("corner", "coordinate") else "right", no_wrap=True)
    scale = {"m": (1e6, "um"), "rad": (1e3, "mrad")}
    for r in rows:
        factor, unit = scale[r["unit"]]
        table.add_row(r["corner"] + ("" if r["steered"] else " (z only)"), r["coordinate"],
                      f"{factor * r['max_residual']:.3g} {unit}", f"{factor * r['rms_residual']:.3g} {unit}",
                      f"{r['closure_error']:.1e}")
    out.print(table)
    for path in written:
        out.print(str(path))


#: the energy audit's limits, as shares of the drive work: the balance and the road's work
ENERGY_BALANCE_LIMIT, ROAD_WORK_LIMIT = 1e-3, 1e-4


@check_app.command("energy")
def check_energy(
    result: Path = typer.Argument(..., help="result HDF5"),
    model: str = typer.Option("", "--model", help="aba or dt (default: aba when the file has it, else dt)"),
    as_json: bool = typer.Option(False, "--json", help="print the audit as JSON"),
) -> None:
    """Energy audit: energies at the start and the end against the work of every force.

    Exit 1 when the balance misses by more than 1e-3 of the drive work, the road does more than
    1e-4 of it (multibody), or the slip-dependent part of a tyre's friction power (the force less
    the Magic Formula's at zero slip) is positive."""
    import h5py

    from mltp.energy_audit import audit_file

    _existing([result])
    try:
        if not model:
            with h5py.File(result, "r") as f:
                model = "aba" if "aba" in f else "dt"
        audit = audit_file(result, model)
    except InputError as e:
        _fail_input(e)
    except (ValueError, KeyError, OSError) as e:
        _fail_input(InputError([Problem(source=str(result), key="", expected=f"an mltp result file ({e})")]))
    road = audit.work.get("road", 0.0)
    ok = (abs(audit.relative(audit.residual)) <= ENERGY_BALANCE_LIMIT
          and abs(audit.relative(road)) <= ROAD_WORK_LIMIT
          and audit.max_slip_power <= 0.0)
    if as_json:
        out.print_json(json.dumps({"model": audit.model, "energy_start_J": audit.energy_start,
                                   "energy_end_J": audit.energy_end, "work_J": audit.work,
                                   "road_work_at_nodes_J": audit.road_work_at_nodes,
                                   "residual_J": audit.residual, "residual_share": audit.relative(audit.residual),
                                   "road_share": audit.relative(road), "potential_gap_J": audit.potential_gap,
                                   "max_friction_power_W": audit.max_friction_power,
                                   "max_slip_power_W": audit.max_slip_power, "ok": ok}))
    else:
        name = {"aba": "multibody", "dt": "double-track"}[audit.model]
        table = Table(title=f"{result}: energy audit ({name})")
        for col in ("term", "J", "of drive work"):
            table.add_column(col, justify="left" if col == "term" else "right")
        for key in audit.energy_start:
            change = audit.energy_end[key] - audit.energy_start[key]
            table.add_row(f"change of {key} energy", f"{change:,.1f}", f"{audit.relative(change):+.3e}")
        for key, value in audit.work.items():
            table.add_row(f"work: {key}", f"{value:,.1f}", f"{audit.relative(value):+.3e}")
        table.add_row("residual (change - work)", f"{audit.residual:,.2f}", f"{audit.relative(audit.residual):+.3e}")
        out.print(table)
        if audit.potential_gap is not None:
            out.print(f"gravity's work + m g (climb of the CoM over the ribbon): {audit.potential_gap:,.1f} J "
                      f"({audit.relative(audit.potential_gap):+.2e} of the drive work; the lift by the banking "
                      "that the planar model does not see)")
        out.print(f"largest tyre friction power: {audit.max_friction_power:.3g} W; of its slip-dependent part "
                  f"(the force less the Magic Formula's at zero slip: camber thrust, shifts): "
                  f"{audit.max_slip_power:.3g} W (must be <= 0)")
        limits = f"balance limit {ENERGY_BALANCE_LIMIT:g}" + (
            f", road limit {ROAD_WORK_LIMIT:g}" if "road" in audit.work else "")
        out.print(f"{limits} of the drive work: " + ("[green]pass[/]" if ok else "[red]FAIL[/]"))
    raise typer.Exit(0 if ok else 1)


@app.command()
def compare(
    files: list[Path] = typer.Argument(..., help="result files (the first run is the reference)"),
    out_dir: Path = typer.Option(Path("compare"), "--out", "-o", help="folder for the figures and compare.csv"),
) -> None:
    """Runs on one track against the first: speed, delta-T against distance, racing line, inputs and
    loads overlaid; a delta table by corner and in total (printed, and written as compare.csv)."""
    from mltp.results.compare import compare_runs, delta_table, write_comparison

    _existing(files)
    if out_dir.exists() and not out_dir.is_dir():
        _fail_input(InputError([Problem(source=str(out_dir), key="--out", expected="a folder (this is a file)")]))
    try:
        comparison = compare_runs(files)
    except (KeyError, OSError, ValueError) as e:
        _fail_input(InputError([Problem(source=", ".join(map(str, files)), key="",
                                        expected=f"result files of runs on one track ({str(e).strip(chr(39))})")]))
    written = write_comparison(comparison, out_dir)
    for i, run in enumerate(comparison.runs):
        out.print(f"#{i + 1}: {run.label}" + (" (reference)" if i == 0 else ""), markup=False)
    header, rows = delta_table(comparison, short=True)
    table = Table(title="time by corner, against #1")
    for col in header:
        table.add_column(escape(col), justify="left" if col == "segment" else "right")
    for row in rows:
        table.add_row(*[escape(c) for c in row], style="bold" if row[0] == "total" else None)
    out.print(table)
    for path in written:
        out.print(str(path), markup=False)


@app.command()
def animate(
    result: Path = typer.Argument(..., help="result HDF5"),
    output: Path = typer.Option(..., "--out", help="lap.gif, or lap.mp4 (needs ffmpeg)"),
    model: str = typer.Option("", "--model", help="dt or aba (default: aba when the file has it, else dt)"),
    fps: float = typer.Option(20.0, "--fps", help="frames per second of the video"),
    playback: float = typer.Option(1.0, "--playback", help="how many times faster than real time"),
) -> None:
    """The car moving on the ribbon in plan view (for the multibody with its roll and pitch), speed
    and time overlaid."""
    import h5py
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from mltp.results.animation import render

    _existing([result])
    problems = []
    if not output.parent.is_dir():
        problems.append(Problem(source=str(output), key="--out", expected="a path in an existing folder"))
    if not (0.0 < fps <= 120.0):
        problems.append(Problem(source="--fps", key="", value=fps, expected="a number in (0, 120]"))
    if not (0.0 < playback <= 1000.0):
        problems.append(Problem(source="--playback", key="", value=playback, expected="a number in (0, 1000]"))
    if problems:
        _fail_input(InputError(problems))
    try:
        if not model:
            with h5py.File(result, "r") as f:
                model = "aba" if "aba" in f else "dt"
        with Progress(TextColumn("[cyan]frames"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                      console=err) as bar:
            task = bar.add_task("frames", total=None)
            written = render(result, model, output, fps=fps, playback=playback,
                             on_frame=lambda done, total: bar.update(task, completed=done, total=total))
    except (KeyError, OSError, ValueError) as e:
        _fail_input(InputError([Problem(source=str(result), key=f"/{model}", expected=str(e).strip("'\""))]))
    out.print(f"{written}", markup=False)


@app.command("export")
def export(
    result: Path = typer.Argument(..., help="result HDF5"),
    output: Path = typer.Option(..., "--out", help="CSV file to write"),
    model: str = typer.Option("", "--model", help="dt or aba (default: aba when the file has it, else dt)"),
) -> None:
    """Every node channel of one model as CSV: one row per node, distance first, units in the header."""
    import h5py

    from mltp.results.csvfile import write_csv
    from mltp.results.export import channel_table

    _existing([result])
    if output.resolve() == result.resolve() or output.is_dir():
        _fail_input(InputError([Problem(source=str(output), key="--out",
                                        expected="a CSV file path that is neither the result nor a folder")]))
    if not output.parent.is_dir():
        _fail_input(InputError([Problem(source=str(output), key="--out", expected="a path in an existing folder")]))
    try:
        if not model:
            with h5py.File(result, "r") as f:
                model = "aba" if "aba" in f else "dt"
        header, rows = channel_table(result, model)
    except (KeyError, OSError, ValueError) as e:
        _fail_input(InputError([Problem(source=str(result), key=f"/{model}", expected=str(e).strip("'\""))]))
    write_csv(output, header, rows)
    out.print(f"{output}: {rows.shape[0]} nodes, {rows.shape[1]} channels of /{model}", markup=False)


#: the most nodes `track show` marks (a 1 m mesh of 100 km)
TRACK_SHOW_MAX_NODES = 100_000
#: values per axis and rows of `mltp tyre curves`
TYRE_GRID_MAX = 10_000
TYRE_ROWS_MAX = 2_000_000


def _tyre(source: Path):
    from mltp.config import load_tyre

    if not source.is_file():
        _fail_input(InputError([Problem(source=str(source), key="", expected="an existing .tir or car YAML file")]))
    try:
        return load_tyre(source)
    except InputError as e:
        _fail_input(e)


def _numbers(text: str, option: str, default: tuple[float, ...]) -> tuple[float, ...]:
    """A comma-separated list of numbers, or a:b:n (n values from a to b)."""
    if not text:
        return default
    try:
        if ":" in text:
            a, b, n = text.split(":")
            if int(n) < 1 or int(n) > TYRE_GRID_MAX:
                raise ValueError
            return tuple(float(v) for v in np.linspace(float(a), float(b), int(n)))
        values = tuple(float(v) for v in text.split(","))
        if not values or len(values) > TYRE_GRID_MAX or not all(np.isfinite(values)):
            raise ValueError
        return values
    except ValueError:
        _fail_input(InputError([Problem(source=option, key="", value=text,
                                        expected=f"numbers v1,v2,... or a:b:n (at most {TYRE_GRID_MAX} values)")]))


@tyre_app.command("curves")
def tyre_curves(
    source: Path = typer.Argument(..., help=".tir property file, or a car YAML"),
    output: Path = typer.Option(..., "--out", help="CSV to write"),
    loads: str = typer.Option("", "--loads", help="vertical loads [N] (default 0.25, 0.5, 1, 1.5, 2 x Fz0)"),
    cambers: str = typer.Option("", "--cambers", help="cambers [rad] (default -4, -2, 0, 2 deg)"),
    slip_ratios: str = typer.Option("", "--slip-ratios", help="slip ratios (default -0.3:0.3:25)"),
    slip_angles: str = typer.Option("", "--slip-angles", help="slip angles [rad] (default -12 to 12 deg, 25)"),
) -> None:
    """Force curves on a grid of loads, cambers, slip ratios and slip angles, every slip ratio with
    every slip angle (combined slip); columns fz_N, camber_rad, slip_ratio, slip_angle_rad, fx_N, fy_N
    with tan(slip angle) = -v_sy / |v_cx| (Pacejka's convention, whatever the file's)."""
    from mltp.vehicle.tyre_curves import COLUMNS, Grid, curves, default_grid

    mf = _tyre(source)
    base = default_grid(mf)
    grid = Grid(_numbers(loads, "--loads", base.loads), _numbers(cambers, "--cambers", base.cambers),
                _numbers(slip_ratios, "--slip-ratios", base.slip_ratios),
                _numbers(slip_angles, "--slip-angles", base.slip_angles))
    if min(grid.loads) <= 0:
        _fail_input(InputError([Problem(source="--loads", key="", value=loads, expected="positive loads [N]")]))
    size = len(grid.loads) * len(grid.cambers) * len(grid.slip_ratios) * len(grid.slip_angles)
    if size > TYRE_ROWS_MAX:
        _fail_input(InputError([Problem(source="--loads, --cambers, --slip-ratios, --slip-angles", key="", value=size,
                                        expected=f"a grid of at most {TYRE_ROWS_MAX:,} rows")]))
    _writable_file(output, "--out")
    rows = curves(mf, grid)
    with replacing(output, suffix=".csv") as tmp:
        np.savetxt(tmp, rows, delimiter=",", header=",".join(COLUMNS), comments="", fmt="%.10g")
    out.print(f"{output}: {len(rows):,} rows", markup=False)


@tyre_app.command("plot")
def tyre_plot(
    source: Path = typer.Argument(..., help=".tir property file, or a car YAML"),
    output: Optional[Path] = typer.Option(None, "-o", "--output", help="PNG to write (default SOURCE.png)"),
) -> None:
    """Pure lateral and longitudinal force against slip at several loads, camber's effect, and the
    combined-slip envelope at the nominal load."""
    from mltp.results.tyre_plots import plot_tyre

    mf = _tyre(source)
    target = output or source.with_suffix(".png")
    _writable_file(target, "-o")
    label = f"{source.name}: MF {mf.version[0]}.{mf.version[1]}, F_z0 = {mf.Fz0:,.0f} N"
    out.print(str(plot_tyre(mf, label, target)), markup=False)


@track_app.command("show")
def track_show(
    track: Path = typer.Argument(..., help="track YAML"),
    output: Optional[Path] = typer.Option(None, "-o", "--output", help="PNG to write (default TRACK.png)"),
    nodes: Optional[int] = typer.Option(None, "--nodes", help="mesh intervals to mark"),
) -> None:
    """Plan view with widths, elevation, slope and banking against distance, and the node placement."""
    from mltp.results.trackplots import plot_track

    if nodes is not None and not 1 <= nodes <= TRACK_SHOW_MAX_NODES:
        _fail_input(InputError([Problem(source="--nodes", key="", value=nodes,
                                        expected=f"an integer from 1 to {TRACK_SHOW_MAX_NODES:,}")]))
    target = output or track.with_suffix(".png")
    _writable_file(target, "-o")
    try:
        from mltp.config import load_track

        load_track(track)
        path = plot_track(track, target, nodes=nodes)
    except InputError as e:
        _fail_input(e)
    out.print(str(path))


@track_app.command("import")
def track_import(
    source: Path = typer.Argument(..., help="CSV file"),
    fmt: str = typer.Option(..., "--format", help="centerline or bounds3d"),
    output: Path = typer.Option(..., "-o", "--output", help="track YAML to write"),
    closed: bool = typer.Option(True, "--closed/--open", help="closed lap or open sector"),
    s_from: Optional[float] = typer.Option(None, "--from", help="sector start, arc length [m]"),
    s_to: Optional[float] = typer.Option(None, "--to", help="sector end, arc length [m]"),
    name: Optional[str] = typer.Option(None, "--name", help="track name (default: the file name)"),
) -> None:
    """Convert public track data (centre line + widths, or 3D left/right bounds) to a track YAML."""
    from mltp.track.importers import import_bounds3d_csv, import_centerline_csv, ribbon_from_track_dict, write_track_yaml

    importers = {"centerline": import_centerline_csv, "bounds3d": import_bounds3d_csv}
    if fmt not in importers:
        _fail_input(InputError([Problem(source="--format", key="", value=fmt,
                                        expected="centerline or bounds3d")]))
    if not source.is_file():
        _fail_input(InputError([Problem(source=str(source), key="", expected="an existing CSV file")]))
    _writable_file(output, "-o")
    try:
        data = importers[fmt](source, closed=closed, s_from=s_from, s_to=s_to, name=name)
        ribbon = ribbon_from_track_dict(data)
    except TrackError as e:
        _fail_input(e)
    write_track_yaml(output, data)
    out.print(f"{output}: {ribbon.name}, {ribbon.length:.1f} m, {'closed' if ribbon.closed else 'open'}, "
              f"{len(data['centerline']['x_m'])} samples")


@app.command()
def sweep(
    config: Path = typer.Argument(..., help="run config YAML"),
    set_: list[str] = typer.Option(..., "--set", help="KEY=a:b:n or KEY=v1,v2,... (a setup parameter), repeatable"),
    model: str = typer.Option("dt", "--model", help="vehicle model"),
    out_dir: Path = typer.Option(Path("results/sweep"), "-o", "--out-dir", help="folder for the point files"),
    nodes: Optional[int] = typer.Option(None, "--nodes", help="number of mesh intervals N"),
    workers: Optional[int] = typer.Option(None, "--workers", help="local worker processes (default 1), "
                                          "or with --scheduler the points solved at a time (default: its worker threads)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler address, tcp://HOST:PORT"),
) -> None:
    """Parameter study over setup parameters: one HDF5 per point, summary.csv/.h5 and figures."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from mltp.sweeps import check_plan, parse_axis, run_sweep

    try:
        axes = [parse_axis(text) for text in set_]
        check_plan(axes, out_dir, model)
    except InputError as e:
        _fail_input(e)
    if workers is not None and workers < 1:
        _fail_input(InputError([Problem(source="--workers", key="", value=workers, expected="an integer >= 1")]))
    base = [f"mesh.nodes={nodes}", "mesh.spacing_m=null"] if nodes is not None else []
    columns = (TextColumn("[cyan]sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[last]}"),
               TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn())
    with Progress(*columns, console=err, transient=False) as bar:
        task = bar.add_task("sweep", total=None, last="")

        def on_point(outcome, done, total):
            style = "green" if outcome.status == "converged" else "red"
            bar.update(task, completed=done, total=total,
                       last=f"[{style}]#{outcome.position} {escape(outcome.status)}[/] {outcome.wall_s:.1f} s")
            if not err.is_terminal:  # a log file: one line per point
                err.print(f"sweep {done}/{total}: #{outcome.position} {outcome.status} {outcome.wall_s:.1f} s",
                          markup=False, highlight=False)

        try:
            with interrupt.deferred():
                result = run_sweep(config, axes, out_dir, model=model, base_overrides=base, workers=workers,
                                   scheduler=scheduler, on_point=on_point)
        except InputError as e:
            bar.stop()
            _fail_input(e)
        except KeyboardInterrupt:
            bar.stop()
            err.print(f"[red]interrupted: finished points are kept in {out_dir}; rerun to resume[/]")
            raise typer.Exit(130)
    keys = result.parameters
    table = Table(title=f"sweep {out_dir}: {result.solved} solved, {result.skipped} already done, "
                        f"{len(result.rows)} results in the folder")
    for col in (*keys, "status", "sector time [s]", "iterations", "wall [s]", *result.sensitivities):
        table.add_column(escape(col if col not in result.sensitivities else f"d/d {col}"), justify="right")
    for i, r in enumerate(result.rows):
        style = "green" if r["status"] == "converged" else "red"
        cells = [escape(_cell(r[k])) for k in keys] + [f"[{style}]{escape(r['status'])}[/]",
                                                         f"{r['lap_time_s']:.4f}", str(r["iterations"]),
                                                         f"{r['wall_s']:.2f}" if r["wall_s"] != "" else ""]
        cells += [f"{v[i]:+.4g}" for v in result.sensitivities.values()]
        table.add_row(*cells, style="bold" if i == result.best else None)
    out.print(table)
    if result.best is not None:
        r = result.rows[result.best]
        out.print(f"best: {', '.join(f'{k} = {_cell(r[k])}' for k in keys)}: {r['lap_time_s']:.4f} s", markup=False)
    for path in result.figures:
        out.print(str(path))
    raise typer.Exit(0 if result.converged else 1)


@app.command()
def regress(
    baselines: Path = typer.Argument(..., help="baselines YAML (cases with expected sector times)"),
    update: bool = typer.Option(False, "--update", help="rewrite the expected values with the new results"),
) -> None:
    """Re-solve the listed cases and compare their sector times with the stored ones."""
    from mltp.regress import load_baselines, run_regression, update_baselines

    if not baselines.is_file():
        _fail_input(InputError([Problem(source=str(baselines), key="", expected="an existing baselines YAML file")]))
    try:
        cases = load_baselines(baselines)
        with err.status("solving the regression cases") as status, interrupt.deferred():
            outcomes = run_regression(cases, on_case=lambda o: status.update(f"done: {o.case.name}"))
    except InputError as e:
        _fail_input(e)
    except KeyboardInterrupt:
        err.print("[red]interrupted[/]")
        raise typer.Exit(130)
    table = Table(title=f"regression {baselines}")
    for col in ("case", "status", "expected [s]", "got [s]", "difference [s]", "tolerance [s]", "result"):
        table.add_column(col, justify="left" if col in ("case", "status", "result") else "right")
    for o in outcomes:
        d = o.difference_s
        verdict = "[green]pass[/]" if o.passed else "[red]FAIL[/]"
        table.add_row(o.case.name, o.status, "-" if o.case.expected_s is None else f"{o.case.expected_s:.6f}",
                      f"{o.got_s:.6f}", "-" if d is None else f"{d:+.2e}", f"{o.case.tolerance_s:.1e}", verdict)
    out.print(table)
    missing = [o.case.name for o in outcomes if o.case.expected_s is None]
    if missing and not update:
        out.print(f"no expected value for {', '.join(missing)}: run `mltp regress {baselines} --update` "
                  "to store the times just solved", markup=False)
    if update:
        n = update_baselines(baselines, outcomes)
        out.print(f"{baselines}: {n} expected values updated")
        raise typer.Exit(0 if n == len(outcomes) else 1)
    raise typer.Exit(0 if all(o.passed for o in outcomes) else 1)


#: exit code of an internal error (a bug, not the input's fault)
EXIT_INTERNAL = 3


def main(argv: list[str] | None = None) -> None:
    """The console entry: the app, with an unexpected exception told in one line (the traceback
    with --debug, anywhere on the command line)."""
    args = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in args
    try:
        app(args=[a for a in args if a != "--debug"], prog_name="mltp")
    except Exception as exc:  # everything a user can cause is handled before; this is a bug
        if debug:
            raise
        err.print(f"internal error: {type(exc).__name__}: {exc} (run again with --debug for the traceback, and "
                  "please report it)", markup=False, highlight=False)
        raise SystemExit(EXIT_INTERNAL) from None
