"""The Dask engine of ``run-sweep`` (harness/batch/dask_executor.py).

The fast tests fly stand-in jobs through a task's child process (no cluster) and check the
folder transport and the CLI's options. The ``sweep`` tests start a real ``dask scheduler``
and two ``dask worker`` processes on loopback, SIGKILL one worker while it flies a run, and
compare the metrics table with the local executor's for the same sweep file: identical but
for the wall-time column, value for value. ``--cluster local`` is flown end to end too.
"""
from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: Wall-clock limit of the stand-in "hang" job, s (a child's imports do not count in it).
HANG_TIMEOUT_S = 3.0
#: Grace after SIGTERM in the stand-in tests, s.
GRACE_S = 1.0
#: Longest a sweep test waits for its cluster or its sweep, s.
CLUSTER_START_LIMIT_S = 90.0
SWEEP_LIMIT_S = 300.0
#: Time the cluster's processes get after SIGTERM before SIGKILL, s.
STOP_GRACE_S = 5.0
ROOT = Path(__file__).resolve().parents[2]

#: 8 runs of straight_108m (4 offsets x 2 ground-speed errors), a few seconds each.
SWEEP_TOML = """\
name = "dask_check"
description = "Local and Dask engines must give the same table"
run_timeout_s = 150.0
[[grids]]
name = "g"
scenarios = ["straight_108m"]
[grids.set]
"sim.duration_s" = 25.0
[grids.params]
"initial.ye_m" = [108.0, -108.0, 60.0, -60.0]
"sensors.groundspeed_scale" = [0.9, 1.1]
"""
N_RUNS = 8


def job_mixed(scenario, overrides, out_dir):
    """Stand-in run (imported by name in the child): behaves as ``overrides['do']`` says."""
    do = overrides["do"]
    if do == "raise":
        raise RuntimeError("boom in the law")
    if do == "crash":
        os.kill(os.getpid(), signal.SIGKILL)
    if do == "hang":
        time.sleep(60.0)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    (Path(out_dir) / "metrics.json").write_text('{"x": 1.0}')
    return {"status": "completed", "reason": "", "wall_time_s": 0.0, "metrics": {"x": 1.0}}


@pytest.fixture
def importable_tests(monkeypatch):
    """Children import this module by name: put the checkout on their path."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))


# ------------------------------------------------------------------------------ fast, no cluster
def test_child_records_error_crash_and_timeout_and_goes_on(tmp_path, importable_tests):
    from harness.batch import dask_executor as de
    got = []
    for i, do in enumerate(["ok", "raise", "crash", "hang", "ok"]):
        got.append(de.run_in_child(job_mixed, "s", {"do": do}, str(tmp_path / f"r{i}"), {},
                                   HANG_TIMEOUT_S, grace_s=GRACE_S))
    assert [r["status"] for r in got] == ["completed", "error", "crashed", "timeout",
                                          "completed"]
    assert "RuntimeError: boom in the law [at test_dask_sweep.py:" in got[1]["reason"]
    assert got[2]["reason"] == "worker process killed by signal SIGKILL during the run"
    # the local executor's record, word for word; the hung stand-in takes the SIGTERM as a
    # stop, as the runner does (the worker used to be killed by it)
    assert got[3]["reason"] == (
        "over the run_timeout_s = 3 s wall-clock limit; SIGTERM, then 1 s of grace: the run "
        "wrote its files (interrupted)")
    assert HANG_TIMEOUT_S <= got[3]["wall_time_s"] < HANG_TIMEOUT_S + GRACE_S + 5.0
    assert (tmp_path / "r4" / "metrics.json").is_file()

    # a stopped sweep (Ctrl-C at the client): the run in flight gets SIGTERM, none begins
    import threading
    box = {}
    t = threading.Thread(target=lambda: box.update(r=de.run_in_child(
        job_mixed, "s", {"do": "hang"}, str(tmp_path / "r5"), {}, None, token="sw1")))
    t.start()
    deadline = time.monotonic() + 60.0
    while not de._flying.get("sw1") and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    assert de.stop_sweep("sw1") == 1
    t.join(timeout=30.0)
    assert box["r"]["status"] == "interrupted" and "stopped" in box["r"]["reason"]
    after = de.run_in_child(job_mixed, "s", {"do": "ok"}, str(tmp_path / "r6"), {}, None,
                            token="sw1")
    assert after["reason"] == "the sweep was stopped before this run began"
    assert not (tmp_path / "r6").exists()
    de._drop_child()


def test_run_folder_travels_as_bytes_and_replaces_a_partial_copy(tmp_path):
    from harness.batch.dask_executor import pack_folder, unpack_folder
    src = tmp_path / "w" / "run"
    (src / "figures").mkdir(parents=True)
    (src / "run.json").write_text("{}")
    (src / "figures" / "a.png").write_bytes(b"\x89PNG")
    dest = tmp_path / "out" / "runs" / "0000-g"
    dest.mkdir(parents=True)
    (dest / "stale.txt").write_text("from an earlier attempt")
    unpack_folder(pack_folder(src), dest)
    assert sorted(str(p.relative_to(dest)) for p in dest.rglob("*")) == [
        "figures", "figures/a.png", "run.json"]
    assert (dest / "figures" / "a.png").read_bytes() == b"\x89PNG"
    assert [p.name for p in dest.parent.iterdir()] == ["0000-g"]     # no temporary left


def test_scheduler_and_cluster_options(tmp_path, capsys, monkeypatch):
    from harness.batch import cli, dask_executor
    f = tmp_path / "s.toml"
    f.write_text(SWEEP_TOML)
    with pytest.raises(SystemExit):
        cli.main([str(f), "--scheduler", "tcp://127.0.0.1:1", "--cluster", "local"])
    assert "not allowed with argument" in capsys.readouterr().err
    monkeypatch.setattr(dask_executor, "CONNECT_TIMEOUT_S", 2.0)
    rc = cli.main([str(f), "--scheduler", f"tcp://127.0.0.1:{_free_port()}",
                   "--out", str(tmp_path / "o"), "--no-progress"])
    assert rc == 2
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()      # reached before anything is written
    for bad in ("0", "-3", "nan", "soon"):
        with pytest.raises(SystemExit):
            cli.main([str(f), "--cluster", "local", "--worker-wait-s", bad])
        assert "--worker-wait-s: expected a time in seconds > 0" in capsys.readouterr().err


# ------------------------------------------------------------------------------ real clusters
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs: list[subprocess.Popen]) -> None:
    """SIGTERM each process group (worker, its nanny's children, their run processes), then
    SIGKILL what is left."""
    for p in procs:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + STOP_GRACE_S
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait()


@pytest.fixture
def dask_cluster(tmp_path):
    """A real scheduler and two workers (one process, one thread each) on loopback."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    dask = [sys.executable, "-m", "dask"]
    procs: list[subprocess.Popen] = []
    logs = []

    def start(args, name):
        fh = open(tmp_path / f"{name}.log", "w")
        logs.append(fh)
        procs.append(subprocess.Popen(dask + args, stdout=fh, stderr=subprocess.STDOUT,
                                      env=env, cwd=tmp_path, start_new_session=True))

    try:
        start(["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
              "scheduler")
        for k in range(2):
            start(["worker", addr, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                   "--name", f"w{k}", "--host", "127.0.0.1"], f"worker{k}")
        from distributed import Client
        with Client(addr, timeout=CLUSTER_START_LIMIT_S) as c:
            c.wait_for_workers(2, timeout=CLUSTER_START_LIMIT_S)
        yield addr
    finally:
        _stop(procs)
        for fh in logs:
            fh.close()


@pytest.fixture
def dask_scheduler_alone(tmp_path):
    """A real scheduler on loopback, no worker."""
    port = _free_port()
    fh = open(tmp_path / "scheduler.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1",
                             "--port", str(port), "--no-dashboard"], stdout=fh,
                            stderr=subprocess.STDOUT, cwd=tmp_path, start_new_session=True)
    addr = f"tcp://127.0.0.1:{port}"
    try:
        from distributed import Client
        with Client(addr, timeout=CLUSTER_START_LIMIT_S):
            pass
        yield addr
    finally:
        _stop([proc])
        fh.close()


#: --worker-wait-s of the test below, s.
NO_WORKER_WAIT_S = 4.0


def test_a_cluster_without_workers_is_said_and_stops_the_sweep_resumable(
        dask_scheduler_alone, tmp_path):
    # Dask holds tasks until a worker joins: the sweep waited without a word, for ever
    import json

    import pandas as pd
    f = tmp_path / "s.toml"
    f.write_text(SWEEP_TOML)
    out = tmp_path / "o"
    t0 = time.monotonic()
    r = subprocess.run([str(Path(sys.executable).with_name("run-sweep")), str(f), "--scheduler",
                        dask_scheduler_alone, "--out", str(out), "--no-progress", "--no-report",
                        "--worker-wait-s", str(NO_WORKER_WAIT_S)],
                       capture_output=True, text=True, timeout=SWEEP_LIMIT_S)
    took = time.monotonic() - t0
    assert r.returncode == 130, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    assert (f"has no worker: {N_RUNS} run(s) wait for one (start workers with: dask worker "
            f"{dask_scheduler_alone}") in r.stderr
    assert f"stopped by no Dask worker for {NO_WORKER_WAIT_S:g} s" in r.stderr
    assert took >= NO_WORKER_WAIT_S
    gates = json.loads((out / "gates.json").read_text())
    assert gates["stopped_by"].startswith("no Dask worker") and gates["not_run"] == N_RUNS
    assert (pd.read_parquet(out / "metrics.parquet")["status"] == "not run").all()
    assert (out / "sweep.json").is_file()       # what --resume flies the runs from


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    f = tmp_path_factory.mktemp("sweep") / "dask_check.toml"
    f.write_text(SWEEP_TOML)
    return f


@pytest.fixture(scope="module")
def local_reference(sweep_file):
    """The sweep flown by the local process executor, 2 workers."""
    from harness.batch import run_sweep
    out = sweep_file.parent / "local"
    res = run_sweep(sweep_file, out_dir=out, workers=2, progress=False)
    assert (res.table["status"] == "completed").all(), res.table[["run_id", "reason"]]
    return out


def _assert_same_sweep(ref: Path, got: Path) -> None:
    """Same table (shape, index, columns, then every value exactly) but for wall time; same
    files in every run folder; one run's telemetry value for value."""
    import pandas as pd
    a = pd.read_parquet(ref / "metrics.parquet")
    b = pd.read_parquet(got / "metrics.parquet")
    assert a.shape == b.shape == (N_RUNS, a.shape[1])
    assert list(a.columns) == list(b.columns)
    assert a["run_id"].tolist() == b["run_id"].tolist()
    assert {"settle_time_10m_s", "steady_ye_max_m", "initial.ye_m"} <= set(a.columns)
    same = [c for c in a.columns if "wall" not in c]
    assert len(same) == len(a.columns) - 1          # only wall_time_s is left out
    pd.testing.assert_frame_equal(a[same], b[same], check_exact=True)
    for rid in a["run_id"]:
        assert (sorted(p.name for p in (ref / "runs" / rid).iterdir())
                == sorted(p.name for p in (got / "runs" / rid).iterdir())), rid
    rid = a["run_id"].iloc[-1]
    pd.testing.assert_frame_equal(pd.read_parquet(ref / "runs" / rid / "telemetry.parquet"),
                                  pd.read_parquet(got / "runs" / rid / "telemetry.parquet"),
                                  check_exact=True)


def _executing(dask_worker=None):
    return [ts.key for ts in dask_worker.state.executing]


@pytest.mark.sweep
def test_killed_worker_loses_nothing_and_table_matches_local(dask_cluster, sweep_file,
                                                             local_reference, tmp_path):
    from distributed import Client
    out = tmp_path / "dask"
    sweep = subprocess.Popen(
        [str(Path(sys.executable).with_name("run-sweep")), str(sweep_file), "--scheduler",
         dask_cluster, "--out", str(out), "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    victim = None
    try:
        with Client(dask_cluster, timeout=30) as c:
            deadline = time.monotonic() + SWEEP_LIMIT_S
            # once one run is back, both workers' run processes are warm and mid-flight
            while not (out / "runs").is_dir() or not any(
                    p.is_dir() and not p.name.startswith(".") for p in (out / "runs").iterdir()):
                assert sweep.poll() is None and time.monotonic() < deadline, sweep.stderr.read()
                time.sleep(0.1)
            while victim is None:
                assert sweep.poll() is None and time.monotonic() < deadline
                for w, keys in c.run(_executing).items():
                    if keys:
                        pid = c.run(os.getpid, workers=[w])[w]
                        os.kill(pid, signal.SIGKILL)     # the worker, while it flies keys
                        victim = (w, [k.rsplit("-", 2)[0] for k in keys])
                        break
                time.sleep(0.05)
        stdout, stderr = sweep.communicate(timeout=SWEEP_LIMIT_S)
    finally:
        if sweep.poll() is None:
            os.killpg(sweep.pid, signal.SIGKILL)
            sweep.wait()
    print(f"\nkilled worker {victim[0]} while it flew {victim[1]}\n{stderr}{stdout}")
    assert sweep.returncode == 0, stderr
    # the runs the dead worker held (the one it flew, and any queued on it) ran elsewhere
    rerun = re.findall(r"run (\S+): its Dask worker was lost while holding it", stderr)
    assert rerun and set(rerun) <= {f"{k:04d}-g-straight_108m" for k in range(N_RUNS)}
    _assert_same_sweep(local_reference, out)
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")]


@pytest.mark.sweep
def test_local_cluster_end_to_end_matches_local(sweep_file, local_reference, tmp_path):
    from harness.batch import cli
    out = tmp_path / "lc"
    rc = cli.main([str(sweep_file), "--cluster", "local", "--workers", "2", "--out", str(out),
                   "--no-progress"])
    assert rc == 0
    _assert_same_sweep(local_reference, out)
    import json
    assert json.loads((out / "sweep.json").read_text())["dask"] == {"scheduler": None,
                                                                    "cluster": "local"}


#: Runs long enough (about 4 s of wall each) to be in flight when the scheduler dies.
LONG_SWEEP_TOML = """\
name = "dask_loss"
[defaults]
"sim.duration_s" = 600.0
[[grids]]
name = "g"
scenarios = ["straight_108m"]
[grids.params]
"sim.seed" = [1, 2, 3, 4]
"""


@pytest.mark.sweep
def test_a_lost_scheduler_stops_the_sweep_resumable(dask_cluster, tmp_path):
    # the scheduler SIGKILLed while runs fly: the runs were recorded 'crashed', so that no
    # --resume could fly them and the table said 'complete', with Dask's tracebacks after
    # the summary; now the sweep stops as Ctrl-C stops it (exit 130, what finished kept,
    # the rest 'not run') and --resume flies the rest on another cluster
    import pandas as pd
    from distributed import Client
    f = tmp_path / "loss.toml"
    f.write_text(LONG_SWEEP_TOML)
    out = tmp_path / "lost"
    run_sweep_cmd = str(Path(sys.executable).with_name("run-sweep"))
    sweep = subprocess.Popen([run_sweep_cmd, str(f), "--scheduler", dask_cluster, "--out",
                              str(out), "--no-progress", "--no-report"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        with Client(dask_cluster, timeout=30) as c:
            deadline = time.monotonic() + SWEEP_LIMIT_S
            while not any(c.run(_executing).values()):      # runs in flight
                assert sweep.poll() is None and time.monotonic() < deadline
                time.sleep(0.1)
            pid = c.run_on_scheduler(os.getpid)
        os.kill(pid, signal.SIGKILL)
        stdout, stderr = sweep.communicate(timeout=SWEEP_LIMIT_S)
    finally:
        if sweep.poll() is None:
            os.killpg(sweep.pid, signal.SIGKILL)
            sweep.wait()
    assert sweep.returncode == 130, (stdout, stderr)
    assert "Traceback" not in stderr, stderr
    assert "run-sweep: stopped by the loss of the Dask scheduler" in stderr
    t = pd.read_parquet(out / "metrics.parquet")
    assert set(t["status"]) <= {"completed", "not run"} and (t["status"] == "not run").any()
    r = subprocess.run([run_sweep_cmd, "--resume", str(out), "--cluster", "local",
                        "--workers", "2", "--no-progress", "--no-report"],
                       capture_output=True, text=True, timeout=SWEEP_LIMIT_S)
    assert r.returncode == 0, r.stderr
    assert (pd.read_parquet(out / "metrics.parquet")["status"] == "completed").all()
