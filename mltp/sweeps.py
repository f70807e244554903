"""Parameter sweeps over setup parameters: plan (pure), execute (local processes or Dask), collect.

A sweep varies setup parameters only (`SETUP_PARAMETERS`: they enter the NLP as p), so every point
has the same NLP: each worker builds it once (`CaseSolver`, cached per worker thread) and re-solves
it with p changed, warm-started primal and dual from a solved neighbour. The plan orders the grid in
snake (boustrophedon) order, so consecutive points differ by one step of one parameter; the workers
start at the heads of contiguous stretches of that order and a `Frontier` hands each free worker the
unsolved point nearest to a solved one.

Each point's run is the base config with the point's overrides applied, so its resolved config's
sha256 identifies it: a rerun skips points whose file holds that hash and a converged status.
Results are written by the calling process, one HDF5 file per point, atomically, as they arrive, so
Ctrl-C or a kill leaves every finished point intact. A point whose solve raises is recorded with
status "error: ..." and the sweep goes on.
"""
from __future__ import annotations

import csv
import hashlib
import itertools
import multiprocessing as mp
import queue
import signal
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np
import yaml

from mltp import interrupt
from mltp.atomic import replacing
from mltp.config import InputError, LoadedRun, Problem, apply_overrides, load_run
from mltp.config.errors import OVERRIDE_SOURCE
from mltp.case_solver import CaseSolver, Guesses, Starts, models_solved
from mltp.resources import check_memory
from mltp.results.h5io import read_summary, read_trajectory, text, write_result
from mltp.results.plots import SWEEP_SUMMARY_KEYS
from mltp.results.settings_diff import file_settings
from mltp.results.result import SolveResult
from mltp.vehicle.params import SETUP_PARAMETERS


# ------------------------------------------------------------------------------------------ plan
@dataclass(frozen=True)
class Axis:
    key: str  # a SETUP_PARAMETERS config path
    values: tuple[float, ...]


@dataclass(frozen=True)
class Point:
    position: int  # in the snake order
    index: tuple[int, ...]  # grid index, one per axis
    values: tuple[float, ...]

    def overrides(self, axes: Sequence[Axis]) -> list[tuple[str, float]]:
        return [(a.key, v) for a, v in zip(axes, self.values)]

    def file_name(self, axes: Sequence[Axis]) -> str:
        return "_".join(f"{a.key.removeprefix('car.')}={v:.6g}" for a, v in zip(axes, self.values)) + ".h5"


def parse_axis(text: str) -> Axis:
    """`KEY=a:b:n` (n values from a to b) or `KEY=v1,v2,...` (or one value); KEY a setup parameter."""
    key, sep, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()

    def bad(expected: str, value=spec) -> InputError:
        return InputError([Problem(OVERRIDE_SOURCE, key, expected, value=value)])

    if not sep or not key:
        raise InputError([Problem(OVERRIDE_SOURCE, "", "KEY=SPEC, e.g. car.brakes.balance=0.5:0.7:5", value=text)])
    if key not in SETUP_PARAMETERS:
        raise bad(f"a setup parameter that enters the NLP as p ({', '.join(SETUP_PARAMETERS)}); "
                  "other keys cannot be swept", value=key)
    try:
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
            if not 1 <= n <= MAX_POINTS:
                raise ValueError
            values = tuple(round(float(v), 12) for v in np.linspace(a, b, n))
        else:
            values = tuple(float(v) for v in spec.split(","))
    except ValueError:
        raise bad(f"a:b:n (1 <= n <= {MAX_POINTS:,} values from a to b) or v1,v2,... (numbers)") from None
    if not all(np.isfinite(values)):
        raise bad("finite numbers")
    if len(set(values)) != len(values):
        raise bad("distinct values")
    return Axis(key, values)


def snake_order(shape: Sequence[int]) -> list[tuple[int, ...]]:
    """Every index of the grid, consecutive ones differing by one step along one axis (the last axis
    varies fastest and reverses direction whenever a slower axis steps)."""
    if not shape:
        return [()]
    inner = snake_order(shape[1:])
    return [(i, *rest) for i in range(shape[0]) for rest in (inner if i % 2 == 0 else inner[::-1])]


def plan(axes: Sequence[Axis]) -> list[Point]:
    """The grid of all axes in snake order."""
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise InputError([Problem(OVERRIDE_SOURCE, k, "each parameter set once") for k in keys if keys.count(k) > 1])
    indices = snake_order([len(a.values) for a in axes])
    return [Point(pos, idx, tuple(a.values[i] for a, i in zip(axes, idx))) for pos, idx in enumerate(indices)]


def split_chains(items: Sequence, n: int) -> list[list]:
    """`items` cut into at most n contiguous chains of nearly equal length (none empty)."""
    n = max(1, min(n, len(items)))
    bounds = np.linspace(0, len(items), n + 1).round().astype(int)
    return [list(items[a:b]) for a, b in itertools.pairwise(bounds) if b > a]


# -------------------------------------------------------------------------------------- prepare
@dataclass
class Job:
    """One point to solve: its run (base config + the point's overrides) and where its file goes."""

    point: Point
    run: LoadedRun
    path: Path
    done: bool  # the file exists, with this run's config sha256 and a converged status


def _file_state(path: Path, model: str) -> tuple[str, str] | None:
    """(config sha256, status) of an existing result file, None when missing or unreadable."""
    try:
        with h5py.File(path, "r") as f:
            return text(f.attrs["config_sha256"]), text(f[model].attrs["status"])
    except (OSError, KeyError):
        return None


def prepare(config: Path, axes: Sequence[Axis], out_dir: Path, *, model: str = "dt",
            base_overrides: Sequence[str] = ()) -> list[Job]:
    """Load and validate every point's run (InputError listing every bad point) and mark the done ones."""
    jobs, problems = [], []
    for point in plan(axes):
        try:
            run = load_run(config, [*base_overrides, *point.overrides(axes)])
        except InputError as exc:
            problems.extend(exc.problems)
            continue
        path = out_dir / point.file_name(axes)
        state = _file_state(path, model)
        jobs.append(Job(point, run, path, state == (run.sha256, "converged")))
    if problems:
        raise InputError(list({str(p): p for p in problems}.values()))  # a bad base override: once
    check_memory(jobs[0].run, model)  # a sweep varies setup parameters only: one mesh for every point
    return jobs


# -------------------------------------------------------------------------------------- execute
@dataclass
class Outcome:
    """What a worker sends back for one point."""

    position: int
    status: str
    result: SolveResult | None  # None when the solve raised
    warm: Starts | None  # this point's solutions when every model converged (a start for its neighbours)
    wall_s: float = 0.0


@dataclass
class Task:
    """One point for a worker, with its start: a neighbour's solution (primal and dual) or its file's
    trajectories (primal), or neither (cold)."""

    position: int
    run: LoadedRun
    warm: Starts | None = None
    guess: Guesses | None = None


def grid_distance(a: Sequence[int], b: Sequence[int]) -> int:
    """Steps between two grid indices (one step: one parameter moved to its next value)."""
    return sum(abs(i - j) for i, j in zip(a, b))


class Frontier:
    """Which point a free worker solves next, and from what.

    The next point is the unassigned one nearest (in grid steps) to a solved point, ties broken by the
    distance to the point that worker just finished, then by plan order; it starts from that nearest
    solution. Before anything is solved, the workers start cold at the heads of `seeds` contiguous
    stretches of the snake order. Any free worker takes any point, so a slow point holds up one worker
    only. Points whose result files are already in the folder serve as solved points through their
    trajectories.
    """

    def __init__(self, jobs: Sequence[Job], model: str, seeds: int):
        self._jobs = {j.point.position: j for j in jobs}
        self._unassigned = [j.point.position for j in jobs if not j.done]
        self._sources: dict[int, Starts | None] = {j.point.position: None for j in jobs if j.done}
        self._seeds = [chain[0] for chain in split_chains(self._unassigned, seeds)]
        self._models = models_solved(model)

    @property
    def exhausted(self) -> bool:
        return not self._unassigned

    def unassigned(self) -> list[int]:
        return list(self._unassigned)

    def next(self, last: int | None = None) -> Task | None:
        if not self._unassigned:
            return None
        if not self._sources:
            seed = self._seeds.pop(0) if self._seeds else self._unassigned[0]
            self._unassigned.remove(seed)
            return Task(seed, self._jobs[seed].run)
        index = {pos: self._jobs[pos].point.index for pos in (*self._unassigned, *self._sources)}

        def source_of(pos: int) -> int:
            return min(self._sources, key=lambda s: (grid_distance(index[pos], index[s]), s != last, s))

        def rank(pos: int) -> tuple:
            near = grid_distance(index[pos], index[source_of(pos)])
            return near, grid_distance(index[pos], index[last]) if last in index else 0, pos

        pos = min(self._unassigned, key=rank)
        self._unassigned.remove(pos)
        source = source_of(pos)
        starts = self._sources[source]
        if starts is not None:
            return Task(pos, self._jobs[pos].run, warm=starts)
        path = self._jobs[source].path
        return Task(pos, self._jobs[pos].run, guess={name: read_trajectory(path, name) for name in self._models})

    def record(self, outcome: Outcome) -> None:
        """A converged point becomes a start for its neighbours."""
        if outcome.warm is not None:
            self._sources[outcome.position] = outcome.warm


_LOCAL = threading.local()  # per worker thread: the NLP of the last sweep structure (a CaseSolver)


def structure_key(run: LoadedRun, model: str) -> str:
    """Hash of the resolved config without its setup parameters: equal keys, equal NLPs."""
    neutral = apply_overrides(run.resolved, [(k, None) for k in SETUP_PARAMETERS])
    text = yaml.safe_dump(neutral, sort_keys=True) + model
    return hashlib.sha256(text.encode()).hexdigest()


def solve_task(task: Task, model: str) -> Outcome:
    """Solve one point with this thread's NLP for its structure (built on first use)."""
    key = structure_key(task.run, model)
    t0 = time.perf_counter()
    try:
        if getattr(_LOCAL, "key", None) != key:
            _LOCAL.key, _LOCAL.solver = None, None
            _LOCAL.solver, _LOCAL.key = CaseSolver(task.run, model), key
        result, solution = _LOCAL.solver.solve(task.run, warm=task.warm, guess=task.guess)
    except Exception as exc:  # a failing point is data; the sweep goes on
        reason = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return Outcome(task.position, f"error: {reason}", None, None, time.perf_counter() - t0)
    converged = all(m.status == "converged" for m in result.models.values())
    return Outcome(task.position, result.models[model].status, result, solution if converged else None,
                   time.perf_counter() - t0)


def _worker_process(model: str, inbox, outbox, worker: int) -> None:
    """A local worker. A terminal's Ctrl-C reaches the whole process group; the parent alone answers
    it (it stops handing out points and ends the workers), so the workers ignore SIGINT."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while (task := inbox.get()) is not None:
        outbox.put((worker, solve_task(task, model)))


def _died(positions: Sequence[int], emit: Callable[[Outcome], None]) -> None:
    for pos in positions:
        emit(Outcome(pos, "error: worker process died", None, None))


def execute_local(jobs: Sequence[Job], model: str, workers: int, emit: Callable[[Outcome], None]) -> None:
    """One worker: in this process. More: that many spawned processes, each handed its next point by
    the `Frontier` as it finishes one."""
    frontier = Frontier(jobs, model, workers)
    if workers <= 1:
        last = None
        while (task := frontier.next(last)) is not None:
            outcome = solve_task(task, model)
            frontier.record(outcome)
            emit(outcome)
            interrupt.raise_if_requested()
            last = outcome.position
        return
    ctx = mp.get_context("spawn")
    outbox = ctx.Queue()
    inboxes = [ctx.Queue() for _ in range(workers)]
    procs = [ctx.Process(target=_worker_process, args=(model, inboxes[i], outbox, i), daemon=True)
             for i in range(workers)]
    busy: dict[int, int] = {}  # worker -> the position it solves
    try:
        for proc in procs:
            proc.start()
        for i in range(workers):
            if (task := frontier.next()) is not None:
                inboxes[i].put(task)
                busy[i] = task.position
        while busy:
            interrupt.raise_if_requested()
            try:
                worker, outcome = outbox.get(timeout=0.5)
            except queue.Empty:
                for i in [i for i in busy if not procs[i].is_alive()]:
                    _died([busy.pop(i)], emit)
                if not busy and not frontier.exhausted:  # every worker is gone
                    _died(frontier.unassigned(), emit)
                continue
            frontier.record(outcome)
            emit(outcome)
            del busy[worker]
            if (task := frontier.next(outcome.position)) is not None:
                inboxes[worker].put(task)
                busy[worker] = task.position
    finally:
        for inbox in inboxes:
            inbox.cancel_join_thread()  # a dead worker's unread inbox must not hold this process at exit
            inbox.put(None)
        for proc in procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
                proc.join()


#: how long a Dask scheduler may take to answer before the sweep is refused [s]
SCHEDULER_TIMEOUT_S = 10


def connect(address: str):
    """A Dask client of the scheduler at `address`; InputError when none answers within
    SCHEDULER_TIMEOUT_S (before the sweep writes anything)."""
    from distributed import Client

    try:
        return Client(address, timeout=f"{SCHEDULER_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise InputError([Problem("--scheduler", "", f"the address of a running Dask scheduler, tcp://HOST:PORT "
                                  f"(none answered within {SCHEDULER_TIMEOUT_S} s: {exc})", value=address)]) from None


def execute_dask(jobs: Sequence[Job], model: str, client, workers: int | None,
                 emit: Callable[[Outcome], None]) -> None:
    """The points on an existing Dask cluster (`client`, from `connect`), `workers` at a time
    (default: its worker threads), each task handed out by the `Frontier` as another finishes, its
    start travelling with it. Each worker thread builds the NLP once."""
    from distributed import as_completed

    with client:
        slots = workers or max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info().get("workers", {}).values()))
        frontier = Frontier(jobs, model, slots)
        running = as_completed()
        positions = {}

        def submit(task: Task | None) -> None:
            if task is not None:
                future = client.submit(solve_task, task, model, pure=False,
                                       key=f"mltp-sweep-{task.run.sha256[:16]}-{task.position}")
                positions[future.key] = task.position
                running.add(future)

        for _ in range(slots):
            submit(frontier.next())
        while not running.is_empty():
            interrupt.raise_if_requested()
            if not running.has_ready():
                time.sleep(0.2)
                continue
            future = next(running)
            try:
                outcome = future.result()
            except Exception as exc:  # the worker died or the task could not run
                outcome = Outcome(positions[future.key], f"error: {type(exc).__name__}: {exc}", None, None)
            frontier.record(outcome)
            emit(outcome)
            submit(frontier.next(outcome.position))


# -------------------------------------------------------------------------------------- collect
@dataclass
class SweepResult:
    rows: list[dict]  # one per result in the folder, by parameter values: the summary columns, one per parameter
    sensitivities: dict[str, list[float]] = field(default_factory=dict)
    solved: int = 0
    skipped: int = 0
    figures: list[Path] = field(default_factory=list)
    parameters: list[str] = field(default_factory=list)  # this sweep's keys, then an earlier one's

    @property
    def converged(self) -> bool:
        return all(r["status"] == "converged" for r in self.rows)

    @property
    def best(self) -> int | None:
        """Index of the fastest converged row (None when none converged)."""
        times = [(r["lap_time_s"], i) for i, r in enumerate(self.rows) if r["status"] == "converged"]
        return min(times)[1] if times else None


def _row(job: Job, axes: Sequence[Axis], model: str, status: str | None) -> tuple[dict, dict]:
    """The summary row of a point and its sensitivities (from its file; `status` when it has none)."""
    params = {a.key: v for a, v in zip(axes, job.point.values)}
    if status is None and job.path.is_file():
        rows = [r for r in read_summary(job.path) if r["model"] == model]
        with h5py.File(job.path, "r") as f:
            sens = dict(f[model]["sensitivities"].attrs) if "sensitivities" in f[model] else {}
        return {**rows[0], **params}, {k: float(v) for k, v in sens.items()}
    empty = {k: "" for k in SWEEP_SUMMARY_KEYS}
    return {**empty, "file": "", "track": job.run.ribbon.name, "model": model, "status": status or "missing",
            "lap_time_s": float("nan"), **params}, {}


def write_summary(out_dir: Path, rows: list[dict], sensitivities: dict[str, list[float]],
                  keys: Sequence[str]) -> tuple[Path, Path]:
    """summary.csv (the `mltp summary --csv` columns plus one per parameter) and summary.h5
    (the same columns as datasets, and /sensitivities/<key>), both written atomically."""
    columns = [*SWEEP_SUMMARY_KEYS, *keys]
    csv_path, h5_path = out_dir / "summary.csv", out_dir / "summary.h5"
    with replacing(csv_path) as tmp, open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    with replacing(h5_path, suffix=".h5.tmp") as tmp, h5py.File(tmp, "w") as f:
        for col in columns:
            values = [r[col] for r in rows]
            if all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in values):
                f.create_dataset(col, data=np.array(values, dtype=float))
            else:
                f.create_dataset(col, data=[str(v) for v in values], dtype=h5py.string_dtype())
        f.attrs["parameters"] = list(keys)
        g = f.create_group("sensitivities")
        for key, values in sensitivities.items():
            g.create_dataset(key, data=np.array(values, dtype=float)).attrs["units"] = "s per unit of the parameter"
    return csv_path, h5_path


def _result(pairs: list[tuple[dict, dict]]) -> SweepResult:
    keys = sorted({k for _, s in pairs for k in s})
    sensitivities = {k: [s.get(k, float("nan")) for _, s in pairs] for k in keys}
    return SweepResult([r for r, _ in pairs], sensitivities)


def previous_parameters(out_dir: Path) -> list[str]:
    """The parameters of the summary already in `out_dir` (an earlier sweep into the same folder)."""
    try:
        with h5py.File(out_dir / "summary.h5", "r") as f:
            return [text(k) for k in f.attrs["parameters"]]
    except (OSError, KeyError):
        return []


def folder_rows(out_dir: Path, model: str, keys: Sequence[str], skip: set[Path]) -> list[tuple[dict, dict]]:
    """(row, sensitivities) of every other result file in `out_dir` with a `model` solution (an
    earlier sweep's points): the parameter values read from each file's stored config."""
    pairs = []
    for path in sorted(out_dir.glob("*.h5")):
        if path.name == "summary.h5" or path.name.startswith(".") or path.resolve() in skip:
            continue
        try:
            rows = [r for r in read_summary(path) if r["model"] == model]
            settings = file_settings(path)
            with h5py.File(path, "r") as f:
                group = f[model] if model in f else None
                sens = dict(group["sensitivities"].attrs) if group is not None and "sensitivities" in group else {}
        except (OSError, KeyError, ValueError):
            continue  # not an mltp result: it has no place in the summary
        if rows:
            params = {k: settings.get(k, "") for k in keys}
            pairs.append(({**rows[0], **params}, {k: float(v) for k, v in sens.items()}))
    return pairs


def _with_parameters(pairs: list[tuple[dict, dict]], jobs: Sequence[Job], keys: Sequence[str]) -> None:
    """Fill in the plan rows' values of the parameters only an earlier sweep varied."""
    for (row, _), job in zip(pairs, jobs):
        missing = [k for k in keys if k not in row]
        if missing:
            settings = file_settings(job.path) if job.path.is_file() else {}
            row.update({k: settings.get(k, "") for k in missing})


def _order(row: dict, keys: Sequence[str]) -> tuple:
    """Sort key: the parameter values, numbers before anything else."""
    out = []
    for k in keys:
        try:
            out.append((0, float(row[k]), ""))
        except (TypeError, ValueError):
            out.append((1, 0.0, str(row[k])))
    return tuple(out)


# ------------------------------------------------------------------------------------------ run
#: the most points of one sweep: each is a solve of seconds to minutes, so more is days of work
#: (and a plan of 1e8 points would not fit in memory)
MAX_POINTS = 10_000
PointCallback = Callable[[Outcome, int, int], None]  # (outcome, points finished, points to solve)


def check_plan(axes: Sequence[Axis], out_dir: Path, model: str) -> None:
    """What can be refused before any point is prepared: the model, the number of points, the folder."""
    if model not in ("dt", "aba"):
        raise InputError([Problem("--model", "", "dt or aba", value=model)])
    points = int(np.prod([len(a.values) for a in axes], dtype=float))
    if not 2 <= points <= MAX_POINTS:
        raise InputError([Problem("--set", ", ".join(a.key for a in axes),
                                  f"a sweep of 2 to {MAX_POINTS:,} points (for one value: mltp solve --set KEY=VALUE)",
                                  value=f"{points:,} points")])
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError([Problem(str(out_dir), "", "a folder for the sweep's files (this is a file)")])


def run_sweep(config: Path, axes: Sequence[Axis], out_dir: Path, *, model: str = "dt",
              base_overrides: Sequence[str] = (), workers: int | None = None, scheduler: str | None = None,
              on_point: PointCallback | None = None, plot: bool = True) -> SweepResult:
    """Plan, skip the points already solved, solve the rest, write the files, the summary and the plot.

    `workers`: local processes (default 1: this process), or with `scheduler` (a Dask address) the
    number of chains (default: one per Dask worker)."""
    from mltp.results.plots import plot_sweep, sweep_parameters

    check_plan(axes, out_dir, model)
    jobs = prepare(config, axes, out_dir, model=model, base_overrides=base_overrides)
    pending = [j for j in jobs if not j.done]
    client = connect(scheduler) if scheduler is not None and pending else None
    out_dir.mkdir(parents=True, exist_ok=True)  # only once every point's input is valid and the scheduler answers
    by_position = {j.point.position: j for j in pending}
    no_file: dict[int, str] = {}
    finished = 0

    def emit(outcome: Outcome) -> None:
        nonlocal finished
        job = by_position[outcome.position]
        if outcome.result is not None:
            write_result(job.path, outcome.result)
        else:
            no_file[outcome.position] = outcome.status
            job.path.unlink(missing_ok=True)  # a stale file of another config must not stand for it
        finished += 1
        if on_point is not None:
            on_point(outcome, finished, len(pending))

    if pending:
        if client is not None:
            execute_dask(pending, model, client, workers, emit)
        else:
            execute_local(pending, model, workers or 1, emit)
    keys = [a.key for a in axes]
    keys += [k for k in previous_parameters(out_dir) if k not in keys]
    pairs = [_row(job, axes, model, no_file.get(job.point.position)) for job in jobs]
    _with_parameters(pairs, jobs, keys)
    pairs += folder_rows(out_dir, model, keys, {j.path.resolve() for j in jobs})
    pairs.sort(key=lambda pair: _order(pair[0], keys))
    result = _result(pairs)
    result.solved, result.skipped, result.parameters = len(pending), len(jobs) - len(pending), keys
    write_summary(out_dir, result.rows, result.sensitivities, keys)
    plotted = sweep_parameters(keys, result.rows)
    if plot and plotted and any(r["status"] == "converged" for r in result.rows):
        result.figures = plot_sweep(result.rows, plotted, out_dir)
    return result
