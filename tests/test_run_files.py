"""Nothing lost: a run's files under signals, hard kills and a second process, and what
run.json says about the code that flew.

Each case runs ``run-scenario`` in a subprocess, as a user would, and then reads the folder
back with :func:`harness.api.load_run`.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from harness.api import load_run
from harness.sim import logs

#: Long enough never to end by itself while a test waits for it.
LONG = ["--set", "sim.duration_s=3000", "--no-plots"]
#: Simulated time flown before a signal is sent, s (two journal batches).
FLOWN_S = 2 * logs.JOURNAL_PERIOD_S
#: Wall-clock limit for a subprocess to reach a state, s.
WAIT_S = 60.0


def _start(out: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "harness.cli", "straight_108m", "--out",
                             str(out), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})


def _wait_flown(proc: subprocess.Popen, out: Path, sim_s: float) -> dict:
    """Wait until run.json's heartbeat says ``sim_s`` were flown; return run.json."""
    deadline = time.time() + WAIT_S
    while time.time() < deadline:
        try:
            meta = json.loads((out / "run.json").read_text())
        except (OSError, ValueError):
            meta = {}
        if (meta.get("heartbeat") or {}).get("sim_time_s", 0.0) >= sim_s:
            return meta
        if proc.poll() is not None:
            pytest.fail(f"run ended early: {proc.returncode} {proc.stderr.read()}")
        time.sleep(0.05)
    proc.kill()
    pytest.fail("run did not get going")


@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGTERM], ids=["SIGHUP", "SIGTERM"])
def test_hangup_and_term_stop_the_run_with_complete_files(tmp_path, sig):
    # a closed terminal or a dropped SSH session used to leave a Parquet file without its
    # footer and run.json saying 'running'
    out = tmp_path / "run"
    proc = _start(out, *LONG)
    _wait_flown(proc, out, FLOWN_S)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=WAIT_S)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "interrupted" and signal.Signals(sig).name in meta["reason"]
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "run.json",
                                                     "telemetry.parquet"]
    run = load_run(out)                                     # the checksum is verified
    assert not run.cut and run.status == "interrupted"
    assert len(run.telemetry) == meta["telemetry_rows"] and run.telemetry["t_s"].iloc[-1] >= FLOWN_S


def test_sigkill_leaves_telemetry_readable_and_the_run_marked_cut(tmp_path):
    out = tmp_path / "run"
    proc = _start(out, *LONG)
    beat = _wait_flown(proc, out, FLOWN_S)["heartbeat"]
    proc.kill()
    proc.wait(timeout=WAIT_S)
    assert not (out / "telemetry.parquet").exists()
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "running"                      # the process never said otherwise
    run = load_run(out)
    assert run.cut and run.status == "cut"
    t = run.telemetry["t_s"].to_numpy()
    # every whole batch up to at least the heartbeat read was kept, in order, nothing more
    assert len(t) % round(logs.JOURNAL_PERIOD_S * 50) == 0
    assert t[-1] >= beat["sim_time_s"] and np.all(np.diff(t) > 0)
    assert f"cut at t = {t[-1]:.2f} s" in run.reason
    assert list(run.telemetry.columns) == meta["telemetry_columns"]
    assert run.telemetry["guidance_engaged"].dtype == bool


def test_a_cut_journal_keeps_its_whole_batches(tmp_path):
    # a kill in the middle of a batch: the journal ends inside it; what came before reads back
    cols = [("t_s", "f8"), ("leg", "i8"), ("guidance_engaged", "b1")]
    w = logs.TelemetryWriter(tmp_path / "telemetry.parquet", cols, journal_rows=10)
    for i in range(35):
        w.append((i * 0.02, i % 3, i % 2))
    w.flush()                                   # 4 batches: 10, 10, 10, 5 rows
    size = (tmp_path / logs.PARTIAL_TELEMETRY_FILE).stat().st_size
    w._fh.close()
    with open(tmp_path / logs.PARTIAL_TELEMETRY_FILE, "r+b") as fh:
        fh.truncate(size - 7)                   # the last batch cut short
    df = logs.read_partial_telemetry(tmp_path / logs.PARTIAL_TELEMETRY_FILE).to_pandas()
    assert len(df) == 30 and np.array_equal(df["t_s"].to_numpy(), np.arange(30) * 0.02)


def test_two_runs_given_the_same_out_at_once(tmp_path):
    out = tmp_path / "run"
    # 20 s of flight (about a second of wall time): the two overlap whichever starts first
    procs = [_start(out, "--set", "sim.duration_s=20", "--no-plots") for _ in range(2)]
    results = [p.communicate(timeout=WAIT_S) + (p.returncode,) for p in procs]
    codes = sorted(r[2] for r in results)
    assert codes == [0, 2], results
    err = next(r[1] for r in results if r[2] == 2).strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert f"--out {out}: already holds run.json" in err
    run = load_run(out)
    assert run.status == "completed" and len(run.telemetry) == 1001
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "run.json",
                                                     "telemetry.parquet"]


def test_run_json_records_how_the_run_was_asked_for(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "harness.cli", "straight_108m", "--out",
                        str(out), "--set", "sim.duration_s=2", "--set",
                        "guidance.params.k=0.3", "--no-plots"], capture_output=True,
                       text=True, timeout=WAIT_S)
    assert r.returncode == 0, r.stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["overrides"] == {"sim.duration_s": 2, "guidance.params.k": 0.3}
    assert meta["command_line"] == ["run-scenario", "straight_108m", "--out", str(out),
                                    "--set", "sim.duration_s=2", "--set",
                                    "guidance.params.k=0.3", "--no-plots"]
    assert meta["telemetry_sha256"] == logs.file_sha256(out / "telemetry.parquet")
    root = Path(logs.__file__).resolve().parents[2]
    if not (root / ".git").exists():
        assert meta["code_dirty"] is None and "no git checkout" in meta["code_changes"]
        return
    assert meta["code_dirty"] == (meta["code_changes_count"] > 0)
    assert len(meta["code_changes"]) == min(meta["code_changes_count"], logs.MAX_LISTED_CHANGES)


def test_code_state_sees_a_local_edit(tmp_path):
    # code_commit alone showed a clean commit after a local edit
    def git(*a):
        subprocess.run(["git", *a], cwd=tmp_path, check=True, capture_output=True)
    git("init", "-q")
    (tmp_path / "law.py").write_text("K = 1\n")
    git("add", "law.py")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "law")
    assert logs.code_state(tmp_path) == {"code_dirty": False, "code_changes": [],
                                         "code_changes_count": 0}
    (tmp_path / "law.py").write_text("K = 2\n")
    (tmp_path / "new.py").write_text("")
    st = logs.code_state(tmp_path)
    assert st["code_dirty"] is True and st["code_changes_count"] == 2
    assert sorted(st["code_changes"]) == [" M law.py", "?? new.py"]


def test_an_installed_copy_says_it_has_no_checkout(monkeypatch):
    from harness import resources
    monkeypatch.setattr(resources, "source_checkout", lambda: None)
    st = logs.code_state()
    assert st["code_dirty"] is None and "no git checkout" in st["code_changes"]


@pytest.mark.parametrize("theirs", ["metrics.json", "roll.png"])
def test_out_holding_a_file_the_run_writes_is_refused_untouched(tmp_path, theirs):
    # a user's metrics.json or roll.png beside their notes was overwritten without a word
    from harness.api import run_scenario
    out = tmp_path / "mine"
    out.mkdir()
    (out / theirs).write_text("the user's")
    (out / "notes.txt").write_text("kept")
    with pytest.raises(ValueError, match=f"already holds {theirs}, a file the run writes"):
        run_scenario("straight_108m", out_dir=out, plots=True,
                     overrides={"sim.duration_s": 2.0})
    assert (out / theirs).read_text() == "the user's"
    assert sorted(p.name for p in out.iterdir()) == sorted([theirs, "notes.txt"])


def test_a_claim_left_by_a_killed_set_up_does_not_lock_the_folder(tmp_path):
    # killed between claiming --out and flying, the claim (run.json running/claimed) made the
    # folder refused for ever ("already holds run.json") and read as no run at all
    import json

    from harness.api import load_run, run_scenario
    out = tmp_path / "run"
    out.mkdir()
    dead = {"pid": 2 ** 22 + 12345, "host": logs.process_info()["host"],
            "boot_id": logs.process_info()["boot_id"]}
    (out / "run.json").write_text(json.dumps({"status": "running", "reason": "claimed",
                                              "process": dead}))
    res = run_scenario("straight_108m", out_dir=out, plots=False,
                       overrides={"sim.duration_s": 2.0})
    assert res.status == "completed" and load_run(out).status == "completed"
    # a claim whose process lives, or a run that has telemetry, still refuses the folder
    live = tmp_path / "live"
    live.mkdir()
    (live / "run.json").write_text(json.dumps({"status": "running", "reason": "claimed",
                                               "process": logs.process_info()}))
    with pytest.raises(ValueError, match="already holds run.json"):
        run_scenario("straight_108m", out_dir=live, plots=False,
                     overrides={"sim.duration_s": 2.0})
