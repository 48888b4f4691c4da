"""Diagnostics through the standard :mod:`logging` module, and the CLIs' ``--log-level``.

Loggers are named after the modules (``harness.…``); JSBSim's own messages arrive on
``harness.jsbsim`` (see :mod:`harness.jsbsim.console`) at the level JSBSim gave them. That
logger is quiet below ERROR unless asked: every load of the YAK-54 has JSBSim say twice that the
``direct`` thruster's location and orientation are used instead of the engine's, which is
expected. ``--log-level info`` (or ``debug``) shows those, JSBSim's banner included;
in Python, ``logging.getLogger("harness.jsbsim").setLevel("INFO")`` does the same.

Sweep and ``thesis-report`` workers write their records, from the same level up, to the run's
``run.log`` (:func:`run_log`), so the parent's progress display stays clean and nothing is
lost to ``/dev/null``. The level reaches the workers in :data:`ENV_LEVEL`.
"""
from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
from collections.abc import Iterator
from pathlib import Path

#: Values of ``--log-level`` (the standard level names).
LOG_LEVELS = ("debug", "info", "warning", "error", "critical")
DEFAULT_LEVEL = "warning"
#: Environment variable that carries the level to worker processes.
ENV_LEVEL = "HARNESS_LOG_LEVEL"
#: Logger of JSBSim's own messages.
JSBSIM_LOGGER = "harness.jsbsim"
#: Its level unless configured: JSBSim's warnings are expected model-load notes (see above).
JSBSIM_DEFAULT_LEVEL = logging.ERROR
RUN_LOG_FILE = "run.log"
FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"
STDERR_FORMAT = "%(levelname)s %(name)s: %(message)s"

if logging.getLogger(JSBSIM_LOGGER).level == logging.NOTSET:
    logging.getLogger(JSBSIM_LOGGER).setLevel(JSBSIM_DEFAULT_LEVEL)


def add_log_level_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--log-level`` to a CLI's parser."""
    parser.add_argument("--log-level", choices=LOG_LEVELS, default=DEFAULT_LEVEL,
                        help="diagnostics on stderr from this level up (default warning; "
                             "info or debug also show JSBSim's own messages)")


def folder_option(value: str) -> str:
    """argparse ``type`` of the CLIs' folder options (``--out``, ``--resume``, ...): any path
    but an empty one (``--out ""`` was the current folder, written into)."""
    if not value.strip():
        raise argparse.ArgumentTypeError("expected a folder path, got an empty one")
    return value


def _level(name: str) -> int:
    if name not in LOG_LEVELS:
        raise ValueError(f"log level: expected one of {LOG_LEVELS}, got {name!r}")
    return getattr(logging, name.upper())


def _apply(level: int) -> None:
    logging.getLogger().setLevel(level)
    logging.getLogger(JSBSIM_LOGGER).setLevel(
        level if level <= logging.INFO else max(level, JSBSIM_DEFAULT_LEVEL))


class _StderrHandler(logging.StreamHandler):
    """The handler :func:`configure` installs (one, however often it is called)."""


def configure(level: str = DEFAULT_LEVEL) -> None:
    """A CLI's logging: records from ``level`` up to stderr; workers inherit the level."""
    lv = _level(level)
    root = logging.getLogger()
    for h in [h for h in root.handlers if isinstance(h, _StderrHandler)]:
        root.removeHandler(h)
    handler = _StderrHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(STDERR_FORMAT))
    root.addHandler(handler)
    _apply(lv)
    os.environ[ENV_LEVEL] = level


@contextlib.contextmanager
def run_log(out_dir: str | Path) -> Iterator[None]:
    """While the block runs, this process's records go to ``out_dir/run.log`` (created at the
    first record), from the level in :data:`ENV_LEVEL` (default warning) up."""
    lv = _level(os.environ.get(ENV_LEVEL, DEFAULT_LEVEL))
    root = logging.getLogger()
    path = Path(out_dir) / RUN_LOG_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    handler = logging.FileHandler(path, delay=True)
    handler.setFormatter(logging.Formatter(FORMAT))
    before = root.level, logging.getLogger(JSBSIM_LOGGER).level
    root.addHandler(handler)
    _apply(lv)
    try:
        yield
    finally:
        root.removeHandler(handler)
        handler.close()
        root.setLevel(before[0])
        logging.getLogger(JSBSIM_LOGGER).setLevel(before[1])


class ProgressLine:
    """One line on a terminal's stderr, rewritten in place (``\\r``) by :meth:`draw`, ended by
    :meth:`close`; nothing at all when ``stream`` is not a terminal (a log file or a pipe gets
    no carriage returns; :attr:`on` says which). ``after_s``: how long the work runs before
    the line may appear, so that quick work says nothing."""

    def __init__(self, stream=None, after_s: float = 2.0, clock=None, tty: bool | None = None):
        import time
        self.stream = sys.stderr if stream is None else stream
        self.after_s = after_s
        self.clock = clock or time.monotonic
        self.t0 = self.clock()
        self.on = (bool(getattr(self.stream, "isatty", lambda: False)()) if tty is None
                   else tty)
        self.shown = False

    def draw(self, text: str) -> None:
        self.stream.write("\r" + text)
        self.stream.flush()
        self.shown = True

    def close(self, last: str | None = None) -> None:
        """End the line (with ``last`` drawn first, if given) when one was shown."""
        if self.shown:
            self.stream.write(("\r" + last if last else "") + "\n")
            self.stream.flush()
            self.shown = False
