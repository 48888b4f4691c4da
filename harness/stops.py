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
* :func:`first_stop_raises`: a command's first stop signal raises (Ctrl-C KeyboardInterrupt,
  SIGTERM and SIGHUP :class:`StopRequested`) and every later one is dropped, also in the
  stretches between the marked ones (a run's result returned, its summary printed: a second
  Ctrl-C there met Python's own handler, and the command left with a traceback and -SIGINT
  after its files were all written). The console scripts (:mod:`harness.commands`) install
  it before they import their command, so that a stop in the imports is one line too;
  :func:`held` and :func:`ignored` put it back after their stretch.
* :func:`blocked`: a process started inside the block does not take the terminal's Ctrl-C
  through its start-up (it inherits the blocked mask and unblocks it once it ignores it); a
  Ctrl-C meanwhile waits and reaches this process at the block's end.

Python runs signal handlers in the main thread only, so off it each of these does nothing.
"""
from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator

class StopRequested(BaseException):
    """Raised by SIGTERM or SIGHUP where a command stops on them (Ctrl-C raises
    KeyboardInterrupt); the argument is the signal's name."""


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
    were there; one that arrives meanwhile is dropped. A process started inside the block
    inherits the ignoring (to start one that must not take a Ctrl-C, :func:`blocked`, which
    drops nothing)."""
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


def once(stop: "Callable[[int], BaseException]") -> "Callable[[int, object], None]":
    """A signal handler that raises ``stop(signum)`` for the first signal it gets and drops
    every later one (whichever of the signals it is installed for): a command, or a run,
    that is already stopping must not be cut short in its handling of the first."""
    pressed: list[int] = []

    def handler(signum, frame):
        if pressed:
            return
        pressed.append(signum)
        raise stop(signum)
    return handler


def signal_name(stop: BaseException) -> str:
    """The name of the signal a stop came from: ``SIGINT`` for KeyboardInterrupt, the name a
    :class:`StopRequested` (or the runner's ``RunInterrupted``) carries."""
    if isinstance(stop, KeyboardInterrupt):
        return "SIGINT"
    return str(stop.args[0]) if stop.args else type(stop).__name__


def first_stop_raises(signals: tuple[int, ...] = STOP_SIGNALS) -> dict:
    """A command's stops before its own handling: the first Ctrl-C raises KeyboardInterrupt,
    the first SIGTERM or SIGHUP :class:`StopRequested`; every later one is dropped (the
    command is already stopping). A Ctrl-C ignored on entry (a background job) stays
    ignored. Returns the handlers replaced (for :func:`restore`); off the main thread,
    nothing is done and ``{}`` returned."""
    if not _main_thread():
        return {}
    handler = once(lambda signum: KeyboardInterrupt() if signum == signal.SIGINT
                   else StopRequested(signal.Signals(signum).name))
    return {sig: signal.signal(sig, handler) for sig in signals
            if not (sig == signal.SIGINT and signal.getsignal(sig) is signal.SIG_IGN)}


@contextlib.contextmanager
def blocked(signals: tuple[int, ...] = (signal.SIGINT,)) -> Iterator[None]:
    """Block ``signals`` in this thread for the block (the signal mask; threads and processes
    started inside inherit it), then put the mask back: one that arrived meanwhile is
    delivered then. A worker started inside must ignore, then unblock, them itself
    (:func:`unblock`); the way CPython starts its own multiprocessing resource tracker."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    # multiprocessing's resource tracker, started by the first process a block starts,
    # *unblocks* SIGINT and SIGTERM in the thread that starts it (CPython 3.11's
    # resource_tracker.ensure_running): started first, outside the mask, it leaves it alone
    from multiprocessing import resource_tracker
    resource_tracker.ensure_running()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def unblock(signals: tuple[int, ...] = (signal.SIGINT,)) -> None:
    """Unblock ``signals`` in this thread (a worker started under :func:`blocked`, once it
    ignores them: a Ctrl-C that waited is then dropped)."""
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, signals)


def in_chain(exc: BaseException, kinds: tuple[type[BaseException], ...]
             ) -> BaseException | None:
    """The first exception of ``kinds`` among ``exc`` and its causes and contexts, or None: a
    stop raised inside an import, a class being built or a callback from C++ comes out
    wrapped in another error, and is still a stop."""
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, kinds):
            return e
        e = e.__cause__ or e.__context__
    return None
