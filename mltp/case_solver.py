"""A case's NLPs built once and re-solved for other setups of the same case: the sweeps'
solver (`mltp.sweeps`), each point started from a neighbour's solution."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from mltp.config import LoadedRun
from mltp.ocp.collocation import Collocation, collocation
from mltp.ocp.sensitivity import envelope_sensitivities
from mltp.ocp.solver import Solver
from mltp.ocp.transcription import Trajectory, Transcription
from mltp.ocp.warmstart import cold_trajectory, resample
from mltp.pipeline import build_multibody, check_model, model_result, setup_vector
from mltp.results.result import SolveResult
from mltp.strategy.continuation import mesh_frames, multibody_start
from mltp.strategy.stage import (Progress, StageOutput, solve_from, solve_or_retry_cold, start_multipliers,
                                 start_vector, transcribe_stage)
from mltp.vehicle import double_track
from mltp.vehicle.model import VehicleModel


@dataclass
class WarmStart:
    """A solution of a `CaseSolver`'s NLP, primal and dual (scaled NLP vectors)."""

    w: np.ndarray
    lam_w: np.ndarray
    lam_g: np.ndarray


Starts = dict[str, WarmStart]  # model name -> its solution, as a `CaseSolver` passes it on
Guesses = dict[str, tuple[Trajectory, np.ndarray, Collocation]]  # model name -> a solved trajectory


def models_solved(model: str) -> tuple[str, ...]:
    """The models a case with `model` solves, in order: the multibody stands on the double-track."""
    return ("dt", "aba") if model == "aba" else ("dt",)


@dataclass
class _KeptNLP:
    model: VehicleModel
    tr: Transcription
    solver: Solver


class CaseSolver:
    """One run's NLPs on its mesh (the double-track's, and the multibody's for model "aba"), built once
    and re-solved for other setups of the same case.

    Runs given to `solve` must differ from the run it was built from only in the setup parameters
    (`SETUP_PARAMETERS`, which enter the NLP as p); the sweep planner guarantees that.
    """

    def __init__(self, run: LoadedRun, model: str = "dt"):
        check_model(run, model)
        self.settings = run.settings
        self.frames = mesh_frames(run)
        self.colloc = collocation(run.settings.mesh.scheme, run.settings.mesh.degree)
        self.nlps: dict[str, _KeptNLP] = {}
        for name in models_solved(model):
            vehicle = double_track.build(run.car) if name == "dt" else build_multibody(run)
            tr = transcribe_stage(vehicle, run.car, self.frames, run.settings)
            self.nlps[name] = _KeptNLP(vehicle, tr, Solver(tr, run.settings.solver))

    def solve(self, run: LoadedRun, *, warm: Starts | None = None, guess: Guesses | None = None,
              source: str = "", progress: Progress | None = None) -> tuple[SolveResult, Starts]:
        """Solve `run`'s setup; each model from `warm[name]` (primal and dual), else from `guess[name]`
        resampled (primal), else cold: the double-track from its quasi-steady guess, the multibody
        from the double-track solution just found, mapped (`dt_to_aba`) through `multibody_start`."""
        p = setup_vector(run.car)
        result = SolveResult(config_yaml=run.resolved_yaml, config_sha256=run.sha256, track=self.frames)
        solutions: Starts = {}
        dt_traj = None
        for name, kept in self.nlps.items():
            t0 = time.perf_counter()
            report = None if progress is None else (lambda it, name=name: progress(name, it))
            info, projection, level, dual_start = {"coarse_iterations": 0, "coarse_nodes": 0}, None, None, None
            if warm is not None and name in warm:
                start = warm[name]
                out = kept.solver.solve(start.w, p, lam_w0=start.lam_w, lam_g0=start.lam_g, progress=report)
                first_try = None
            else:
                mapped = name == "aba" and (guess is None or name not in guess)
                if guess is not None and name in guess:
                    traj, s_old, col_old = guess[name]
                    trajectory = resample(traj, s_old, col_old, self.frames.s, self.colloc)
                elif name == "aba":
                    trajectory, info, level = multibody_start(run, self.frames, self.nlps["dt"].model, dt_traj,
                                                              kept.model, p, progress)
                else:
                    trajectory = cold_trajectory(kept.model, run.car, self.frames, self.colloc,
                                                 self.settings.start.speed)
                w0, projection = start_vector(kept.tr, kept.solver, trajectory, p, project=mapped)
                duals, dual_start = start_multipliers(kept.tr, kept.solver, w0, p, level)
                out, first_try = solve_or_retry_cold(
                    solve_from(kept.solver, w0, p, duals, False, report, mapped), name == "aba")
            stage = StageOutput(kept.tr, out, kept.tr.unpack(out.w), first_try, projection, dual_start)
            if name == "dt":
                dt_traj = stage.traj
            sens = envelope_sensitivities(out.lam_p, run.run.sensitivities, kept.model.param_names)
            result.models[name] = model_result(
                kept.model, stage, p, time.perf_counter() - t0, info, self.settings, source, sens)
            solutions[name] = WarmStart(out.w, out.lam_w, out.lam_g)
        return result, solutions
