"""The run's figures drawn by a child process (run-scenario) are the in-process figures."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from harness import figure_process
from harness.api import run_scenario
from harness.plots import plot_run

from .run_helpers import fly


def _figure_bytes(paths):
    return {p.name: p.read_bytes() for p in paths}


@pytest.fixture(params=["fork", "spawn"])
def how(request, monkeypatch):
    """Both ways of starting the child: a fork of this process, or a fresh interpreter."""
    if request.param == "fork" and not figure_process._can_fork():
        pytest.skip("no fork here")
    if request.param == "spawn":
        monkeypatch.setattr(figure_process, "_can_fork", lambda: False)
    return request.param


def _child_pid(drawer) -> int:
    return drawer._pid if drawer._pid is not None else drawer._proc.pid


def test_the_child_draws_the_same_files_as_the_process(tmp_path, how):
    fly(tmp_path / "a", duration_s=6.0)
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    here = plot_run(tmp_path / "a")
    drawer = figure_process.start()
    assert drawer is not None
    there = drawer.plot(tmp_path / "b")
    assert there is not None and [p.name for p in there] == [p.name for p in here]
    assert all(p.parent == (tmp_path / "b").resolve() for p in there)
    assert _figure_bytes(there) == _figure_bytes(here)      # byte for byte
    assert len(here) >= 3                                   # track, errors, roll (+ portrait)


def test_a_cancelled_child_exits_and_draws_nothing(tmp_path, how):
    fly(tmp_path, duration_s=4.0)
    drawer = figure_process.start()
    pid = _child_pid(drawer)
    drawer.cancel()
    with pytest.raises(ProcessLookupError):                 # gone, and reaped
        os.kill(pid, 0)
    assert not list(tmp_path.glob("*.png"))
    drawer.cancel()                                         # twice is harmless
    assert drawer.plot(tmp_path) is None                    # nothing left to ask


def test_a_failing_child_gives_none_and_the_caller_draws(tmp_path, monkeypatch, how):
    drawer = figure_process.start()
    assert drawer.plot(tmp_path / "not_a_run") is None      # the child exited non-zero
    # run_scenario then draws in its own process: the run still has its figures
    monkeypatch.setattr(figure_process.FigureProcess, "plot", lambda self, d: None)
    res = run_scenario("straight_108m", out_dir=tmp_path / "run",
                       overrides={"sim.duration_s": 4.0}, figure_process=True)
    assert {p.name for p in res.plots} >= {"ground_track.png", "errors.png", "roll.png"}
    assert all(p.is_file() for p in res.plots)


def test_the_serve_mode_refuses_other_arguments():
    out = subprocess.run([sys.executable, "-m", "harness.plots"], capture_output=True,
                         text=True)
    assert out.returncode == 2 and "--serve" in out.stderr
