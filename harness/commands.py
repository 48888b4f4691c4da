"""The console scripts ``run-scenario``, ``run-sweep`` and ``thesis-report``.

Each installs the first handling of the stop signals (:func:`harness.stops.first_stop_raises`)
*before* it imports its command, then runs it. A Ctrl-C, ``kill`` or closed terminal during
the imports (half a second of pandas and pyarrow for a sweep) was Python's own traceback, and
a SIGTERM while ``run-scenario`` held its ``--out`` folder killed it with the claim left
behind. A stop that the command's own stretches do not handle (its runs, its files) now ends
it with one line on stderr and exit code 130; what it had written stays, marked as the
command marks it.
"""
from __future__ import annotations

import importlib
import sys
from collections.abc import Callable

from harness import stops

#: Exit code of a command stopped by a signal (as a shell reports 128 + SIGINT).
EXIT_STOPPED = 130


def _run(name: str, module: "str | Callable[[list[str] | None], int]",
         argv: list[str] | None) -> int:
    """The command's ``main(argv)`` (``module``: the module whose ``main`` it is, imported
    here, or that function itself); with ``argv`` None (the command itself) its stops are
    taken first (a caller in Python, with ``argv``, keeps its own handlers)."""
    if argv is None:
        stops.first_stop_raises()
    try:
        main = importlib.import_module(module).main if isinstance(module, str) else module
        return main(argv)
    except (KeyboardInterrupt, stops.StopRequested) as exc:
        stops.ignore_from_now()          # leaving: a second stop would only cut this line
        print(f"{name}: stopped by {stops.signal_name(exc)}", file=sys.stderr)
        return EXIT_STOPPED


def run_scenario(argv: list[str] | None = None) -> None:
    sys.exit(_run("run-scenario", "harness.cli", argv))


def run_sweep(argv: list[str] | None = None) -> None:
    sys.exit(_run("run-sweep", "harness.batch.cli", argv))


def thesis_report(argv: list[str] | None = None) -> None:
    sys.exit(_run("thesis-report", "harness.thesis.report", argv))
