"""Ctrl-C as a request, honoured at safe points.

Python's own SIGINT handler raises KeyboardInterrupt wherever the main thread happens to be. Raised
inside a finaliser (a `__del__`, a weakref callback: casadi's and h5py's objects have them) it is
printed as "Exception ignored" and dropped, and a sweep then went on to its last point and exited 0.
Inside casadi it becomes a failed solve. `deferred()` replaces the handler by one that only records
the request; `raise_if_requested()` turns the request into KeyboardInterrupt in ordinary control
flow: IPOPT's iteration callback stops the solve, and the end of each solve, each finished sweep
point and the end of `deferred()` raise it. The handler belongs to the main thread; in other
threads, and where SIGINT is ignored, `deferred()` changes nothing.
"""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

_requested = threading.Event()
_depth = 0  # nesting of deferred() in the main thread


def requested() -> bool:
    """Whether Ctrl-C was pressed since the outermost `deferred()` was entered."""
    return _requested.is_set()


def raise_if_requested() -> None:
    if _requested.is_set():
        raise KeyboardInterrupt


@contextmanager
def deferred():
    """SIGINT only records the request while the block runs; at its end the request is raised as
    KeyboardInterrupt, also in place of an error the interruption caused (a compiler killed by the
    same Ctrl-C). The outermost block starts with no request."""
    global _depth
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        yield  # a process that ignores SIGINT (a sweep's worker) keeps ignoring it
        return
    if _depth == 0:
        _requested.clear()
    previous = signal.signal(signal.SIGINT, lambda signum, frame: _requested.set())
    _depth += 1
    try:
        yield
    except Exception as exc:
        if _requested.is_set():
            raise KeyboardInterrupt from exc
        raise
    finally:
        _depth -= 1
        signal.signal(signal.SIGINT, previous)
    raise_if_requested()
