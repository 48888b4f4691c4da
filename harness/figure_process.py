"""A run's figures drawn by a second process that starts with the flight.

``run-scenario`` spends about as long importing matplotlib for the figures and drawing them
(≈1 s of CPU) as it takes to fly a one-minute run. A child process started before the flight
does the imports and a warm-up drawing (fonts, glyphs, the PNG writer) on another core while
the flight flies, then draws the figures of the run directory it is sent with
:func:`harness.plots.plot_run`: the same files, byte for byte, as drawing them in the process.
:func:`harness.api.run_scenario` sends the run as soon as its telemetry is complete
(:meth:`FigureProcess.send`), so the child draws while the command computes the metrics.

Where the operating system forks (Linux), the child is a fork of the command before its
flight (it starts with Python, numpy and the harness already imported); elsewhere it is
``python -m harness.plots --serve``. The child ignores Ctrl-C (the flight handles it, and an
interrupted run still gets its figures) and exits without drawing when its input closes (the
run never started, or the parent died). If the child cannot be started or fails, the caller
draws the figures in its own process, so an error in a figure is raised there as it always
was.
"""
from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

#: How long a child may take to draw one run's figures before it is given up, s.
DRAW_TIMEOUT_S = 120.0
#: How long a cancelled child may take to exit before it is killed, s.
EXIT_TIMEOUT_S = 10.0


def _can_fork() -> bool:
    # macOS: frameworks loaded before a fork are not fork-safe; there, a fresh interpreter
    return hasattr(os, "fork") and sys.platform.startswith("linux")


class FigureProcess:
    """A started figure-drawing child process; :meth:`plot` once, or :meth:`cancel`."""

    def __init__(self) -> None:
        self._pid: int | None = None
        self._proc: subprocess.Popen | None = None
        self._to_child: int | None = None
        self._from_child: int | None = None
        self._sent = False               # the run directory has gone to the child (send)
        if _can_fork():
            self._fork()
        else:
            self._spawn()

    # -- starting -------------------------------------------------------------------------
    def _fork(self) -> None:
        to_r, to_w = os.pipe()
        from_r, from_w = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:                                    # the child: never returns
            rc = 1
            try:
                os.close(to_w)
                os.close(from_r)
                null = os.open(os.devnull, os.O_RDWR)
                for fd in (0, 1, 2):                    # nothing of the child on the terminal
                    os.dup2(null, fd)
                signal.signal(signal.SIGTERM, signal.SIG_DFL)
                from harness import plots
                with os.fdopen(to_r, "r") as inp, os.fdopen(from_w, "w") as out:
                    rc = plots._serve(inp, out)
            except BaseException:
                rc = 1
            finally:
                os._exit(rc)
        os.close(to_r)
        os.close(from_w)
        self._pid, self._to_child, self._from_child = pid, to_w, from_r

    def _spawn(self) -> None:
        env = dict(os.environ)
        # the child imports this very package, wherever it was imported from
        root = str(Path(__file__).resolve().parents[1])
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"]
                                    if env.get("PYTHONPATH") else "")
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "harness.plots", "--serve"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)

    # -- talking to it --------------------------------------------------------------------
    def send(self, run_dir: Path) -> None:
        """Give the child ``run_dir`` now, so that it starts drawing while the caller goes on
        (the run's metrics); :meth:`plot` collects the files. Once only; a child that cannot
        be written to is left for :meth:`plot` to find failed."""
        if self._sent:
            return
        self._sent = True
        text = f"{Path(run_dir).resolve()}\n"
        try:
            if self._proc is not None and self._proc.stdin is not None:
                self._proc.stdin.write(text)
                self._proc.stdin.flush()
            elif self._to_child is not None:
                os.write(self._to_child, text.encode())
        except (OSError, ValueError):
            pass

    def _exchange(self, text: str, timeout_s: float) -> tuple[int | None, str]:
        """Send ``text`` (nothing if :meth:`send` has sent the run) and end the input; the
        child's exit code (None: given up) and output."""
        if self._sent:
            text = ""
        if self._proc is not None:
            proc, self._proc = self._proc, None
            try:
                out, _ = proc.communicate(text, timeout=timeout_s)
            except (OSError, subprocess.TimeoutExpired):
                proc.kill()
                proc.communicate()
                return None, ""
            return proc.returncode, out
        if self._pid is None:
            return None, ""
        pid, to_w, from_r = self._pid, self._to_child, self._from_child
        self._pid = self._to_child = self._from_child = None
        chunks: list[bytes] = []
        try:
            try:
                if text:
                    os.write(to_w, text.encode())
            finally:
                os.close(to_w)
            end = time.monotonic() + timeout_s
            while True:
                left = end - time.monotonic()
                if left <= 0 or not select.select([from_r], [], [], left)[0]:
                    raise TimeoutError
                b = os.read(from_r, 65536)
                if not b:
                    break
                chunks.append(b)
            os.close(from_r)
            from_r = None
            _, status = os.waitpid(pid, 0)
            return os.waitstatus_to_exitcode(status), b"".join(chunks).decode()
        except (OSError, TimeoutError):
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except OSError:
                pass
            return None, ""
        finally:
            if from_r is not None:
                os.close(from_r)

    def plot(self, run_dir: Path) -> list[Path] | None:
        """The figure files the child drew for ``run_dir`` (sent now, unless :meth:`send`
        sent it); None if it failed (then the caller draws them itself)."""
        rc, out = self._exchange(f"{Path(run_dir).resolve()}\n", DRAW_TIMEOUT_S)
        if rc != 0:
            return None
        return [Path(line) for line in out.splitlines() if line.strip()]

    def cancel(self) -> None:
        """Let the child go without drawing (safe to call twice, or after :meth:`plot`)."""
        self._exchange("", EXIT_TIMEOUT_S)


def start() -> FigureProcess | None:
    """A started :class:`FigureProcess`, or None where no child process can be started."""
    try:
        return FigureProcess()
    except OSError:
        return None
