"""The run's figures drawn by a child process (run-scenario) are the in-process figures."""
from __future__ import annotations

import json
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


def test_figures_start_when_the_telemetry_closes_and_match_the_process(tmp_path, monkeypatch,
                                                                       how):
    """run_scenario sends the run to the child as soon as telemetry.parquet is complete
    (Runner's on_telemetry), before metrics.json exists and before run.json is final; the
    child's figures are still the in-process ones, byte for byte, and the run ends as usual."""
    seen = []
    send = figure_process.FigureProcess.send

    def spy(self, run_dir):
        seen.append(((run_dir / "telemetry.parquet").is_file(),
                     (run_dir / "metrics.json").exists()))
        send(self, run_dir)
    monkeypatch.setattr(figure_process.FigureProcess, "send", spy)
    ov = {"sim.duration_s": 6.0}
    child = run_scenario("straight_108m", out_dir=tmp_path / "a", overrides=ov,
                         figure_process=True)
    here = run_scenario("straight_108m", out_dir=tmp_path / "b", overrides=ov)
    assert seen == [(True, False)]                  # sent once, telemetry done, no metrics yet
    assert _figure_bytes(child.plots) == _figure_bytes(here.plots)
    assert [p.parent for p in child.plots] == [(tmp_path / "a").resolve()] * len(child.plots)
    meta = json.loads((tmp_path / "a" / "run.json").read_text())
    assert meta["status"] == "completed" and meta["telemetry_sha256"]
    assert child.metrics == here.metrics


def test_the_figures_and_the_flight_need_no_pandas(tmp_path):
    """A fresh interpreter flies a run to its complete telemetry, and another reads the run's
    figure columns, without importing pandas (Arrow's pa.array and to_numpy import it:
    0.2-0.35 s on each side of run-scenario); the metrics, which use it, come after."""
    fly_code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from harness.api import prepare_scenario\n"
        "from harness.sim.runner import Runner\n"
        "sc = prepare_scenario('straight_108m', overrides={'sim.duration_s': 3.0})\n"
        "out = Path(sys.argv[1]); out.mkdir()\n"
        "seen = []\n"
        "Runner(sc, out, on_telemetry=lambda d: seen.append('pandas' in sys.modules)).run()\n"
        "print(seen)\n")
    read_code = (
        "import sys\n"
        "from harness.plots import load_columns\n"
        "cols, meta = load_columns(sys.argv[1])\n"
        "print('pandas' in sys.modules, len(cols['t_s']), cols['guidance_engaged'].dtype)\n")
    run = str(tmp_path / "r")
    outs = [subprocess.run([sys.executable, "-c", code, run], capture_output=True, text=True,
                           timeout=120) for code in (fly_code, read_code)]
    assert all(o.returncode == 0 for o in outs), [o.stderr for o in outs]
    assert outs[0].stdout.split() == ["[False]"]
    assert outs[1].stdout.split() == ["False", "151", "bool"]


def test_a_failing_telemetry_listener_costs_the_run_nothing(tmp_path, caplog):
    """Runner(on_telemetry=...) that raises: logged, and the run still ends with its metrics
    and its final run.json."""
    from harness.api import prepare_scenario
    from harness.sim.runner import Runner

    def boom(run_dir):
        raise RuntimeError("listener broke")
    out = tmp_path / "run"
    out.mkdir()
    sc = prepare_scenario("straight_108m", overrides={"sim.duration_s": 2.0})
    with caplog.at_level("WARNING", logger="harness.sim.runner"):
        res = Runner(sc, out, on_telemetry=boom).run()
    assert res.status == "completed" and res.metrics["status"] == "completed"
    assert json.loads((out / "run.json").read_text())["status"] == "completed"
    assert "listener broke" in caplog.text
