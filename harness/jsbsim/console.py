"""JSBSim's own messages, forwarded to the :mod:`logging` logger ``harness.jsbsim``.

JSBSim 1.3 hands each message to an ``FGLogger``: ``set_level`` starts a record, an optional
``file_location`` names the XML file and line, ``message`` adds text (possibly in pieces) and
``flush`` ends it. :class:`LoggingForwarder` assembles the record and logs it at the mapped
level (:data:`LEVELS`); what is shown is then decided by logging (:mod:`harness.log`).
"""
from __future__ import annotations

import logging
import threading

import jsbsim

from harness.log import JSBSIM_LOGGER

#: JSBSim level -> logging level. BULK (JSBSim's most verbose) is logged as DEBUG; STDOUT
#: (plain console output, e.g. the banner) as INFO.
LEVELS = {
    jsbsim.LogLevel.BULK: logging.DEBUG,
    jsbsim.LogLevel.DEBUG: logging.DEBUG,
    jsbsim.LogLevel.INFO: logging.INFO,
    jsbsim.LogLevel.WARN: logging.WARNING,
    jsbsim.LogLevel.ERROR: logging.ERROR,
    jsbsim.LogLevel.FATAL: logging.CRITICAL,
    jsbsim.LogLevel.STDOUT: logging.INFO,
}


class _Record(threading.local):
    """The record being assembled, one per thread: the one forwarder is JSBSim's logger in
    every thread (:func:`forward_jsbsim_messages`), and the level and pieces of one thread's
    record must not end up in another's."""

    def __init__(self) -> None:
        self.level = logging.INFO
        self.parts: list[str] = []
        self.where = ""


class LoggingForwarder(jsbsim.FGLogger):
    """An ``FGLogger`` that sends each JSBSim record to a :class:`logging.Logger`."""

    def __init__(self, logger: logging.Logger | None = None):
        super().__init__()
        self.logger = logger or logging.getLogger(JSBSIM_LOGGER)
        self._rec = _Record()

    def set_level(self, level) -> None:
        rec = self._rec
        rec.level = LEVELS.get(level, logging.INFO)
        rec.parts = []
        rec.where = ""

    def file_location(self, filename: str, line: int) -> None:
        self._rec.where = f"{filename}:{line}: "

    def message(self, message: str) -> None:
        self._rec.parts.append(message)

    def format(self, format) -> None:
        pass                              # colours and emphasis have no place in a log

    def flush(self) -> None:
        rec = self._rec
        text = "".join(rec.parts).strip()
        rec.parts = []
        if text and self.logger.isEnabledFor(rec.level):
            self.logger.log(rec.level, "%s%s", rec.where, text)


_forwarder: LoggingForwarder | None = None
_installed = threading.local()


def forward_jsbsim_messages() -> LoggingForwarder:
    """Install the forwarder as JSBSim's logger in this thread (once per thread) and return
    it. JSBSim's logger is per thread (``thread_local GlobalLogger`` in FGLog.cpp): installed
    only in the first thread that loaded a model, every other thread's JSBSim printed to the
    console (its banner, and each model's warnings on every load)."""
    global _forwarder
    if _forwarder is None:
        _forwarder = LoggingForwarder()
    if not getattr(_installed, "done", False):
        jsbsim.set_logger(_forwarder)     # the module keeps the reference alive
        _installed.done = True
    return _forwarder
