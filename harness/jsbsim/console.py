"""JSBSim's own messages, forwarded to the :mod:`logging` logger ``harness.jsbsim``.

JSBSim 1.3 hands each message to an ``FGLogger``: ``set_level`` starts a record, an optional
``file_location`` names the XML file and line, ``message`` adds text (possibly in pieces) and
``flush`` ends it. :class:`LoggingForwarder` assembles the record and logs it at the mapped
level (:data:`LEVELS`); what is shown is then decided by logging (:mod:`harness.log`).
"""
from __future__ import annotations

import logging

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


class LoggingForwarder(jsbsim.FGLogger):
    """An ``FGLogger`` that sends each JSBSim record to a :class:`logging.Logger`."""

    def __init__(self, logger: logging.Logger | None = None):
        super().__init__()
        self.logger = logger or logging.getLogger(JSBSIM_LOGGER)
        self._level = logging.INFO
        self._parts: list[str] = []
        self._where = ""

    def set_level(self, level) -> None:
        self._level = LEVELS.get(level, logging.INFO)
        self._parts = []
        self._where = ""

    def file_location(self, filename: str, line: int) -> None:
        self._where = f"{filename}:{line}: "

    def message(self, message: str) -> None:
        self._parts.append(message)

    def format(self, format) -> None:
        pass                              # colours and emphasis have no place in a log

    def flush(self) -> None:
        text = "".join(self._parts).strip()
        self._parts = []
        if text and self.logger.isEnabledFor(self._level):
            self.logger.log(self._level, "%s%s", self._where, text)


_forwarder: LoggingForwarder | None = None


def forward_jsbsim_messages() -> LoggingForwarder:
    """Install the forwarder as JSBSim's logger in this process (once) and return it."""
    global _forwarder
    if _forwarder is None:
        _forwarder = LoggingForwarder()
        jsbsim.set_logger(_forwarder)     # the module keeps the reference alive
    return _forwarder
