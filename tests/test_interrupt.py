"""Ctrl-C handling (`mltp.interrupt`): a SIGINT is recorded and raised at a safe point, never dropped."""
import os
import signal
import sys

import numpy as np
import pytest

from mltp import interrupt


class _SignalsWhileFinalised:
    """An object whose finaliser is running when SIGINT arrives (casadi's and h5py's objects have
    finalisers; the sweep's lost Ctrl-C)."""

    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        sum(range(1000))  # bytecode after the signal: Python runs its handler here, inside __del__


def test_python_drops_a_keyboard_interrupt_raised_in_a_finaliser(monkeypatch):
    """The failure mode `deferred` guards against: with Python's own handler the KeyboardInterrupt is
    raised inside __del__, handed to sys.unraisablehook ("Exception ignored") and lost."""
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    dropped = []
    monkeypatch.setattr(sys, "unraisablehook", dropped.append)
    _SignalsWhileFinalised()  # no KeyboardInterrupt reaches this frame
    assert [d.exc_type for d in dropped] == [KeyboardInterrupt]


def test_deferred_raises_a_ctrl_c_that_arrived_in_a_finaliser():
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred():
            _SignalsWhileFinalised()
            assert interrupt.requested()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_nested_deferral_raises_at_the_inner_end_and_a_new_block_starts_clean():
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred():
            with interrupt.deferred():
                os.kill(os.getpid(), signal.SIGINT)
            pytest.fail("the inner block must raise")
    with interrupt.deferred():
        assert not interrupt.requested()


def test_an_error_caused_by_the_interruption_is_reported_as_the_interruption():
    with pytest.raises(KeyboardInterrupt) as info:
        with interrupt.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            raise RuntimeError("compiler killed by the same Ctrl-C")
    assert isinstance(info.value.__cause__, RuntimeError)
    with pytest.raises(RuntimeError):
        with interrupt.deferred():
            raise RuntimeError("an error without Ctrl-C stays itself")


@pytest.mark.slow
def test_ctrl_c_during_ipopt_stops_it_at_the_next_iteration(car):
    """The solve (DT, 40 intervals, 22 iterations to converge uninterrupted) is stopped where the
    SIGINT came, and `solve` raises KeyboardInterrupt instead of returning a failed status."""
    from conftest import ROOT, TEST_SOLVER
    from mltp.config import load_track
    from mltp.ocp.collocation import collocation
    from mltp.ocp.settings import MeshSettings, ObjectiveSettings, StartSettings
    from mltp.ocp.solver import solve
    from mltp.ocp.transcription import transcribe
    from mltp.ocp.warmstart import cold_trajectory
    from mltp.vehicle import double_track

    ribbon = load_track(ROOT / "tracks" / "short.yaml")
    frames = ribbon.frames(np.linspace(0.0, ribbon.length, 41))
    model = double_track.build(car)
    tr = transcribe(model, frames, MeshSettings(nodes=40), StartSettings(speed=15.0), ObjectiveSettings(),
                    car.half_width, frames.length / 40 / 15.0)
    w0 = tr.pack(cold_trajectory(model, car, frames, collocation("radau", 3), 15.0))
    seen = []

    def progress(info):
        seen.append(info.iteration)
        if info.iteration == 3:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        solve(tr, w0, model.param_values, TEST_SOLVER, progress=progress)
    assert seen == [0, 1, 2, 3]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert solve(tr, w0, model.param_values, TEST_SOLVER).converged  # the next solve starts clean


def test_an_ignored_sigint_stays_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupt.deferred():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGINT)
        assert not interrupt.requested()
    finally:
        signal.signal(signal.SIGINT, previous)
