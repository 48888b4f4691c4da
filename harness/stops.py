"""What a stop signal may interrupt: Ctrl-C, ``kill`` (SIGTERM) and a closed terminal (SIGHUP).

A run or a sweep stops on the first of them and then writes what it has: the telemetry, run.json
and metrics.json, a sweep's table, gates and report, a run's figures. A second signal while
those are written (Ctrl-C pressed twice is the common case) must not cut them, so each writer
marks the stretch where it must not be cut:

* :func:`held`: a short stretch that must be whole (a journal batch written *and* counted);
  a signal that arrives is raised again at its end, to the handler that was in place.
* :func:`ignored`: a stretch after the stop (closing the files, drawing the figures, writing
  the table); a signal that arrives is dropped.
* :func:`ignore_from_now`: a command whose files are all written and which only prints and
  leaves; a signal then would only turn its exit code into -SIGINT during the interpreter's
  tear-down.
* :func:`ctrl_c_once`: a command's Ctrl-C raises once; every later one is dropped, also in
  the stretches between the marked ones (a run's result returned, its summary printed).

Python runs signal handlers in the main thread only, so off it each of these does nothing.
"""
from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

#: The signals a run or a sweep stops on.
STOP_SIGNALS: tuple[int, ...] = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP")
                                      if hasattr(signal, n))


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def restore(previous: dict) -> None:
    """Put back the handlers of ``previous`` (signal: handler, as ``signal.signal`` returned
    them); one that was not set from Python (None) is left as it is."""
    for sig, handler in previous.items():
        if handler is not None:                 # None: a handler not set from Python
            signal.signal(sig, handler)


@contextlib.contextmanager
def held() -> Iterator[None]:
    """Hold back the stop signals for the block; one that arrives meanwhile is raised again
    when the block ends, to the handler that was in place (its exception, e.g.
    KeyboardInterrupt, comes from there).

    The handlers are swapped, not the signal mask: a signal sent to the process goes to any
    thread that does not block it (pyarrow runs its own), and the main thread then runs the
    Python handler at once.
    """
    if not _main_thread():
        yield
        return
    arrived: list[int] = []
    previous = {sig: signal.signal(sig, lambda signum, frame: arrived.append(signum))
                for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        restore(previous)
        for signum in dict.fromkeys(arrived):
            signal.raise_signal(signum)


@contextlib.contextmanager
def ignored(signals: tuple[int, ...] = STOP_SIGNALS) -> Iterator[None]:
    """Ignore ``signals`` (the stop signals) for the block, then put back the handlers that
    were there. A process started inside the block inherits the ignoring: the sweep's
    workers are started under ``ignored((signal.SIGINT,))``, so that a terminal's Ctrl-C to
    the process group reaches only the parent, and not their imports with a traceback."""
    if not _main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, signal.SIG_IGN) for sig in signals}
    try:
        yield
    finally:
        restore(previous)


def ignore_from_now() -> None:
    """Ignore the stop signals for the rest of the process (a command about to leave)."""
    if _main_thread():
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)


def ctrl_c_once() -> None:
    """A command's Ctrl-C: the first raises KeyboardInterrupt (the run stops and writes what
    it has), every later one is dropped wherever it lands. :func:`held` and :func:`ignored`
    put this handler back after their stretch, so it holds between them too: in returning
    the run's result and printing its summary a second Ctrl-C met Python's own handler, and
    the command left with a traceback and -SIGINT after the files were all written."""
    if not _main_thread():
        return
    pressed: list[int] = []

    def handler(signum, frame):
        if pressed:
            return
        pressed.append(signum)
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
