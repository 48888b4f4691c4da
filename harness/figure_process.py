"""A run's figures drawn by a second process that starts with the flight.

``run-scenario`` spends about as long importing matplotlib and pandas for the figures and
loading matplotlib's fonts (≈0.6 s of CPU) as it takes to fly a one-minute run. Started
before the flight, a child process (``python -m harness.plots --serve``) does those imports on
another core while the flight flies, then draws the figures of the run directory it is sent,
with :func:`harness.plots.plot_run`: the same files as drawing them in the process.

The child ignores Ctrl-C (the flight handles it; an interrupted run still gets its figures)
and exits without drawing when its standard input closes (the run never started, or the
parent died). If the child cannot be started or fails, the caller draws the figures in its
own process, so an error in a figure is raised there as it always was.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

#: How long a child may take to draw one run's figures before it is given up, s.
DRAW_TIMEOUT_S = 120.0


class FigureProcess:
    """A started figure-drawing child process; :meth:`plot` once, or :meth:`cancel`."""

    def __init__(self) -> None:
        env = dict(os.environ)
        # the child imports this very package, wherever it was imported from
        root = str(Path(__file__).resolve().parents[1])
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"]
                                    if env.get("PYTHONPATH") else "")
        self._proc: subprocess.Popen | None = subprocess.Popen(
            [sys.executable, "-m", "harness.plots", "--serve"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)

    def plot(self, run_dir: Path) -> list[Path] | None:
        """The figure files the child drew for ``run_dir``; None if it failed (then the
        caller draws them itself)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return None
        try:
            out, _ = proc.communicate(f"{Path(run_dir).resolve()}\n", timeout=DRAW_TIMEOUT_S)
        except (OSError, subprocess.TimeoutExpired):
            proc.kill()
            proc.communicate()
            return None
        if proc.returncode != 0:
            return None
        return [Path(line) for line in out.splitlines() if line.strip()]

    def cancel(self) -> None:
        """Let the child go without drawing (safe to call twice, or after :meth:`plot`)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        try:
            proc.communicate("", timeout=10.0)      # end of input: it exits at once
        except (OSError, subprocess.TimeoutExpired):
            proc.kill()
            proc.communicate()


def start() -> FigureProcess | None:
    """A started :class:`FigureProcess`, or None where no child process can be started."""
    try:
        return FigureProcess()
    except OSError:
        return None
