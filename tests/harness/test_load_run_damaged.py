"""load_run (what a notebook opens) on run folders that are damaged, killed early or not a
run at all: a clear ValueError naming the file and what was expected, or the run read as
far as it goes with its status and reason saying what happened -- never a bare
AttributeError or JSONDecodeError, never a dead run shown as 'running', never a skipped
checksum kept quiet. The files are never changed."""
import hashlib
import json
import os
import shutil

import re

import pytest

from harness import api
from harness.api import load_run, run_scenario
from harness.sim import logs

#: A pid no process has (Linux pids stay below 2**22).
DEAD_PID = 2 ** 22 + 12345
#: Rows of the base run: 2 s of 50 Hz telemetry, both ends.
ROWS = 2 * 50 + 1


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    d = tmp_path_factory.mktemp("base") / "run"
    res = run_scenario("straight_108m", out_dir=d, plots=False, overrides={"sim.duration_s": 2.0})
    assert res.status == "completed"
    return d


def _copy(base, tmp_path, name="run"):
    d = tmp_path / name
    shutil.copytree(base, d)
    return d


def _digest(d):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in d.iterdir()}


@pytest.mark.parametrize("file, text, said", [
    (logs.RUN_FILE, "[1, 2, 3]", "run.json: expected a JSON object (the run's record), got a "
                                 "JSON list"),
    (logs.METRICS_FILE, '{"status": "compl', "metrics.json: not readable JSON"),
    (logs.METRICS_FILE, "[1]", "metrics.json: expected a JSON object of metric -> value, got "
                               "a JSON list"),
    # a string metric was handed to the notebook as the metric's value
    (logs.METRICS_FILE, '{"status": "completed", "settle_time_10m_s": "abc"}',
     "metrics.json: field 'settle_time_10m_s': expected a number or null (a metric), got str "
     "'abc'"),
    (logs.METRICS_FILE, '{"status": 5}', "metrics.json: field 'status': expected a JSON string, "
                                         "got int 5"),
    # these three were an AttributeError / TypeError from inside load_run
    (logs.RUN_FILE, '{"status": "running", "process": 5}', "run.json: field 'process': "
                                                           "expected a JSON object, got int 5"),
    (logs.RUN_FILE, '{"status": "completed", "telemetry_sha256": 5}',
     "run.json: field 'telemetry_sha256': expected a JSON string, got int 5"),
    (logs.RUN_FILE, '{"status": "completed", "telemetry_columns": 5}',
     "run.json: field 'telemetry_columns': expected a JSON array, got int 5"),
    # read as the status '5'
    (logs.RUN_FILE, '{"status": 5}', "run.json: field 'status': expected a JSON string, got "
                                     "int 5"),
], ids=["run.json a list", "metrics.json cut", "metrics.json a list", "metric a string",
        "status a number", "process not an object",
        "sha256 not a string", "columns not an array", "run status a number"])
def test_a_record_of_the_wrong_shape_is_named(base, tmp_path, file, text, said):
    d = _copy(base, tmp_path)
    (d / file).write_text(text)
    snap = _digest(d)
    with pytest.raises(ValueError) as info:
        load_run(d)
    assert str(d / file) in str(info.value) and said in str(info.value)
    assert _digest(d) == snap


def test_no_checksum_to_verify_is_said(base, tmp_path):
    d = _copy(base, tmp_path)
    (d / logs.RUN_FILE).unlink()
    run = load_run(d)
    assert run.status == "unknown" and len(run.telemetry) == ROWS
    assert run.reason == "telemetry.parquet not verified: there is no run.json"


def test_a_run_killed_after_closing_its_telemetry_is_cut_not_running(base, tmp_path):
    # killed between telemetry.parquet's rename and the final run.json: 'running', a dead pid
    d = _copy(base, tmp_path)
    meta = json.loads((d / logs.RUN_FILE).read_text())
    meta.update(status="running", reason="", process={**meta["process"], "pid": DEAD_PID})
    meta.pop("telemetry_sha256", None)
    (d / logs.RUN_FILE).write_text(json.dumps(meta))
    run = load_run(d)
    assert run.status == "cut" and len(run.telemetry) == ROWS
    assert run.reason.startswith(f"run.json says 'running' but its process (pid {DEAD_PID} on")
    assert "after telemetry.parquet was written" in run.reason
    assert "telemetry.parquet not verified: run.json records no telemetry_sha256" in run.reason


def test_a_run_killed_before_its_first_journal_batch_reads_as_cut_and_empty(base, tmp_path):
    # a kill in the first 5 s of flight leaves a 0-byte journal beside the claim's run.json
    d = _copy(base, tmp_path)
    meta = json.loads((d / logs.RUN_FILE).read_text())
    for f in (logs.TELEMETRY_FILE, logs.METRICS_FILE):
        (d / f).unlink()
    (d / logs.PARTIAL_TELEMETRY_FILE).write_bytes(b"")
    (d / logs.RUN_FILE).write_text(json.dumps({
        "status": "running", "reason": "", "telemetry_columns": meta["telemetry_columns"],
        "process": {**meta["process"], "pid": DEAD_PID}}))
    run = load_run(d)
    assert run.cut and run.status == "cut" and len(run.telemetry) == 0
    assert list(run.telemetry.columns) == meta["telemetry_columns"]
    assert run.reason.startswith("cut at t = 0.00 s: run.json says 'running'")


def test_a_journal_read_without_a_reason_has_no_stray_separator(base, tmp_path):
    d = _copy(base, tmp_path)
    os.rename(d / logs.TELEMETRY_FILE, d / "t.parquet")
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pq.read_table(d / "t.parquet")
    with pa.OSFile(str(d / logs.PARTIAL_TELEMETRY_FILE), "wb") as sink:
        with pa.ipc.new_stream(sink, table.schema) as w:
            w.write_table(table)
    (d / "t.parquet").unlink()
    (d / logs.RUN_FILE).unlink()
    run = load_run(d)
    assert run.reason == "telemetry read from telemetry.partial.arrows up to its last whole " \
                         f"batch ({ROWS} rows, to t = 2.00 s)"


@pytest.mark.parametrize("what", ["missing", "file"])
def test_a_path_that_is_no_folder_says_so(tmp_path, what):
    p = tmp_path / "x"
    if what == "file":
        p.write_text("")
    with pytest.raises(ValueError, match="it does not exist" if what == "missing"
                       else "a file, not a folder"):
        load_run(p)


@pytest.mark.parametrize("case, said", [
    ("missing", "not a sweep directory (it does not exist)"),
    # the table's own file given: it said "it does not exist"
    ("a file", "not a sweep directory (a file; expected the folder a sweep wrote, which holds "
               "metrics.parquet)"),
    ("plan only", "the sweep has no metrics.parquet yet; run-sweep --resume"),
    ("foreign table", "expected a sweep's table (columns run_id, status, run_dir, ...), but "
                      "it has no run_id, status, run_dir"),
    ("not parquet", "metrics.parquet: not a readable Parquet table"),
])
def test_load_sweep_result_says_what_the_folder_is(tmp_path, case, said):
    # a foreign table was a KeyError 'run_dir'; a sweep stopped before its table, "not a
    # sweep directory"
    import pandas as pd
    from harness.batch import load_sweep_result
    d = tmp_path / "sw"
    if case == "a file":
        d.write_text("x")
    elif case != "missing":
        d.mkdir()
    if case == "plan only":
        (d / "sweep.json").write_text("{}")
    elif case == "foreign table":
        pd.DataFrame({"a": [1.0]}).to_parquet(d / "metrics.parquet")
    elif case == "not parquet":
        (d / "metrics.parquet").write_bytes(b"not parquet")
    with pytest.raises(ValueError, match=None) as info:
        load_sweep_result(d)
    assert said in str(info.value)


def test_a_damaged_parquet_file_read_unverified_is_named(base, tmp_path):
    # with verify=False (or no checksum recorded) it was pyarrow's bare ArrowInvalid
    d = _copy(base, tmp_path)
    tel = d / logs.TELEMETRY_FILE
    tel.write_bytes(b"not parquet at all" * 10)
    snap = _digest(d)
    with pytest.raises(ValueError) as info:
        load_run(d, verify=False)
    assert str(tel) in str(info.value) and "not a readable Parquet file" in str(info.value)
    assert _digest(d) == snap


# ---- arguments of the wrong type: a TypeError naming the argument, before anything is
# read or made (Python's own "expected str, bytes or os.PathLike object" named neither)
@pytest.mark.parametrize("call, says", [
    (lambda: api.load_run(5), "load_run: run_dir is a folder's path"),
    (lambda: api.load_run(None), "load_run: run_dir is a folder's path"),
    (lambda: api.run_scenario(None), "scenario is a name in"),
    (lambda: api.run_scenario(5, plots=False), "got int 5"),
    (lambda: api.run_scenario("straight_108m", out_dir=3), "run_scenario: out_dir is a folder's"),
    (lambda: api.run_scenario("straight_108m", runs_dir=[]), "run_scenario: runs_dir"),
    (lambda: api.run_scenario("straight_108m", overrides=["sim.seed=2"]),
     "overrides is a mapping"),
    (lambda: api.run_scenario("straight_108m", plots="no"), "plots is True or False"),
    (lambda: api.run_scenario("straight_108m", on_progress=5), "on_progress is a function"),
    # a str was recorded as its letters, ['a', 'b', 'c']
    (lambda: api.run_scenario("straight_108m", command_line="abc"),
     "command_line is a sequence of str"),
])
def test_arguments_of_the_wrong_type_are_named(call, says, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(TypeError, match=re.escape(says)):
        call()
    assert not any(tmp_path.iterdir())          # nothing made


def test_sweep_arguments_of_the_wrong_type_are_named(tmp_path, monkeypatch):
    from harness.batch.cli import run_sweep
    from harness.batch.table import load_sweep_result
    monkeypatch.chdir(tmp_path)
    for call, says in [(lambda: run_sweep(None), "sweep is a name in"),
                       (lambda: run_sweep(5), "got int 5"),
                       (lambda: run_sweep("ci", out_dir=4), "run_sweep: out_dir is a folder's"),
                       (lambda: load_sweep_result(None), "load_sweep_result: out_dir")]:
        with pytest.raises(TypeError, match=re.escape(says)):
            call()
    assert not any(tmp_path.iterdir())


def test_seed_given_twice_is_refused(tmp_path, monkeypatch):
    # seed=5 flew and run.json recorded overrides {'sim.seed': 4} beside it
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=re.escape("seed=5 and overrides['sim.seed']=4 both "
                                                   "give the seed; give one")):
        api.run_scenario("straight_108m", seed=5, overrides={"sim.seed": 4})
    assert not any(tmp_path.iterdir())


def test_an_override_run_json_must_record_is_taken_before_the_folder_is_claimed(tmp_path):
    # an array value failed to be recorded after the folder was claimed: the claim stayed,
    # and a second try into the same folder was refused for the life of the kernel
    import numpy as np
    out = tmp_path / "run"
    res = api.run_scenario("straight_108m", out_dir=out, plots=False, overrides={
        "sim.duration_s": 2.0, "sensors.gps.outages_s": np.array([[1.0, 1.5]])})
    assert res.status == "completed"
    meta = json.loads((out / "run.json").read_text())
    assert meta["overrides"]["sensors.gps.outages_s"] == [[1.0, 1.5]]


def test_a_home_folder_path_is_expanded(tmp_path, monkeypatch):
    # '~/x' made a folder named '~' in the working directory, and the run ended 'error'
    # when pyarrow (which does expand it) wrote the telemetry elsewhere
    home, work = tmp_path / "home", tmp_path / "work"
    home.mkdir(), work.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(work)
    res = api.run_scenario("straight_108m", out_dir="~/run", plots=False,
                           overrides={"sim.duration_s": 1.0})
    assert res.status == "completed" and res.out_dir == home / "run"
    assert not (work / "~").exists()
    assert len(load_run("~/run").telemetry) == 51


def test_a_run_whose_telemetry_was_deleted_says_so(base, tmp_path):
    # it said "not a run directory (no telemetry.parquet)" beside its run.json
    d = _copy(base, tmp_path)
    (d / logs.TELEMETRY_FILE).unlink()
    with pytest.raises(ValueError, match=re.escape("the run's telemetry.parquet is missing (its "
                                                   "run.json says 'completed'; moved or "
                                                   "deleted after the run)")):
        load_run(d)


def test_a_sweep_folder_given_to_load_run_points_to_load_sweep_result(tmp_path):
    d = tmp_path / "sw"
    (d / "runs").mkdir(parents=True)
    with pytest.raises(ValueError, match="a sweep's folder: read it with "
                                         "harness.batch.load_sweep_result"):
        load_run(d)


def test_a_run_without_its_metrics_file_says_so(base, tmp_path):
    # metrics was {} with nothing said
    d = _copy(base, tmp_path)
    (d / logs.METRICS_FILE).unlink()
    run = load_run(d)
    assert run.metrics == {} and "no metrics.json (deleted after the run?)" in run.reason


def _ctrl_c_at_1_s(t_s, duration_s):
    """on_progress that presses Ctrl-C once the flight is 1 s in (a wall-clock timer could
    land it before the run has taken its handlers, on a loaded machine)."""
    import signal
    if t_s >= 1.0:
        signal.raise_signal(signal.SIGINT)


def test_ctrl_c_in_a_loop_of_runs_stops_the_loop_and_keeps_the_runs_files(tmp_path):
    # a notebook's "interrupt the kernel" stopped only the run in flight: run_scenario
    # returned 'interrupted' and the loop flew the next runs to the end
    flown = []
    with pytest.raises(KeyboardInterrupt, match="run interrupted at t = 1.00 s; its files "
                                                r"\(status interrupted\) are in"):
        for i in range(3):
            flown.append(run_scenario("straight_108m", out_dir=tmp_path / f"r{i}",
                                      plots=False, overrides={"sim.duration_s": 30.0},
                                      on_progress=_ctrl_c_at_1_s))
    assert flown == [] and not (tmp_path / "r1").exists()
    run = load_run(tmp_path / "r0")
    assert run.status == "interrupted" and run.reason.startswith("keyboard interrupt (SIGINT)")
    assert len(run.telemetry) == 51                      # 0 to 1 s at 50 Hz


def test_on_ctrl_c_return_gives_the_interrupted_result(tmp_path):
    res = run_scenario("straight_108m", out_dir=tmp_path / "r", plots=False,
                       overrides={"sim.duration_s": 30.0}, on_ctrl_c="return",
                       on_progress=_ctrl_c_at_1_s)
    assert (res.status, res.reason) == ("interrupted", "keyboard interrupt (SIGINT)")
