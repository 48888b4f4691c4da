"""Run directories, incremental Parquet writer, JSON files."""
import datetime as dt
import json
import math
import os
import re
import signal
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from harness.sim import logs


def test_run_dirs_never_overwrite(tmp_path):
    now = dt.datetime(2024, 5, 1, 12, 0, 0)
    a = logs.new_run_dir("s", tmp_path, now)
    b = logs.new_run_dir("s", tmp_path, now)
    c = logs.new_run_dir("s", tmp_path, now)
    assert [p.name for p in (a, b, c)] == ["s-20240501-120000", "s-20240501-120000-1",
                                          "s-20240501-120000-2"]


def test_out_dir_with_a_run_is_refused(tmp_path):
    (tmp_path / logs.RUN_FILE).write_text("{}")
    with pytest.raises(ValueError, match="already holds run.json.*nothing is overwritten"):
        logs.prepare_out_dir(tmp_path)


def test_writer_round_trip_across_row_groups(tmp_path):
    cols = [("t_s", "f8"), ("leg", "i8"), ("guidance_engaged", "b1")]
    w = logs.TelemetryWriter(tmp_path / "t.parquet", cols)
    n = logs.CHUNK_ROWS * 2 + 17
    for i in range(n):
        w.append((i * 0.02, i % 3, i % 2))
    w.close()
    w.close()                                    # idempotent
    df = pd.read_parquet(tmp_path / "t.parquet")
    # shape and index first, then every value (a truncated or reordered file must fail)
    assert len(df) == n == w.rows
    assert list(df.columns) == ["t_s", "leg", "guidance_engaged"]
    assert df.index.equals(pd.RangeIndex(n))
    assert df["leg"].dtype == np.int64 and df["guidance_engaged"].dtype == bool
    i = np.arange(n)
    assert np.array_equal(df["t_s"].to_numpy(), i * 0.02)       # the same doubles, bit for bit
    assert np.array_equal(df["leg"].to_numpy(), i % 3)
    assert np.array_equal(df["guidance_engaged"].to_numpy(), (i % 2).astype(bool))


class _SignalAfterWrite:
    """A journal stream whose write_batch sends this process ``signum`` as the batch is on
    its way: the moment a stop lands between the write and the counting of the batch."""

    def __init__(self, stream, signum):
        self._stream, self._signum, self.sent = stream, signum, False

    def write_batch(self, batch):
        self._stream.write_batch(batch)
        if not self.sent:
            self.sent = True
            os.kill(os.getpid(), self._signum)

    def close(self):
        self._stream.close()


class _Stopped(Exception):
    pass


def _raise_stopped(signum, frame):
    raise _Stopped(signum)


@pytest.mark.parametrize("signum,stop", [(signal.SIGINT, KeyboardInterrupt),
                                         (signal.SIGTERM, _Stopped)], ids=["SIGINT", "SIGTERM"])
def test_a_stop_during_a_journal_write_neither_loses_nor_repeats_rows(tmp_path, signum, stop):
    """A stop delivered right after the journal took a batch (Ctrl-C; SIGTERM through a
    handler that raises, as the runner's does): before the fix the batch was in the journal
    and still buffered, so close() wrote it twice (20 rows for the 10 counted)."""
    cols = [("t_s", "f8")]
    w = logs.TelemetryWriter(tmp_path / "t.parquet", cols, journal_rows=10)
    w._stream = stream = _SignalAfterWrite(w._stream, signum)
    old = signal.signal(signal.SIGTERM, _raise_stopped)
    try:
        with pytest.raises(stop):
            for i in range(25):
                w.append((float(i),))
    finally:
        signal.signal(signal.SIGTERM, old)
    assert stream.sent
    w.close()
    t = pd.read_parquet(tmp_path / "t.parquet")["t_s"].to_numpy()
    # the interrupt lands after the first batch is counted: rows 0-9 once, and nothing else
    assert w.rows == len(t) == 10
    assert np.array_equal(t, np.arange(10.0))


def test_json_nan_becomes_null(tmp_path):
    logs.write_json(tmp_path / "m.json", {"a": math.nan, "b": [1.0, math.inf], "c": np.float64(2)})
    assert json.loads((tmp_path / "m.json").read_text()) == {"a": None, "b": [1.0, None], "c": 2.0}


@pytest.mark.parametrize("record", [{}, {"a": 1, "b": {"c": [1.0, {"x": math.nan}], "d": "two\nlines"},
                                     "heartbeat": {"old": 1}}])
def test_heartbeat_record_writes_the_bytes_of_write_json(tmp_path, record):
    # run.json at each journal batch: the record rendered once, the heartbeat appended
    beat = {"sim_time_s": 5.0, "telemetry_rows": 250, "at": "now", "n": [1, np.float64(2.5)]}
    logs.HeartbeatRecord(tmp_path / "a.json", record).write(beat)
    logs.write_json(tmp_path / "b.json", {**{k: v for k, v in record.items() if k != "heartbeat"},
                                         "heartbeat": beat})
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_git_commit_outside_repo(tmp_path):
    assert logs.git_commit(tmp_path) == "unknown"


def test_git_commit_of_the_checkout():
    """Inside a git checkout the code's commit is its HEAD (read here with another git
    command); only an installed copy outside git may say 'unknown'."""
    root = Path(logs.__file__).resolve().parents[2]
    if not (root / ".git").exists():
        assert logs.git_commit() == "unknown"
        return

    def head():
        return subprocess.run(["git", "log", "-1", "--format=%H"], cwd=root,
                              capture_output=True, text=True, check=True).stdout.strip()
    before = head()
    got = logs.git_commit()
    after = head()                      # the shared checkout may gain a commit meanwhile
    assert re.fullmatch(r"[0-9a-f]{40}", got) and got in (before, after)


def test_journal_batches_hold_the_arrays_pa_array_gives():
    """TelemetryWriter builds its Arrow arrays from the numpy buffers (pa.array imports pandas);
    they hold the same values, types and validity as pa.array of the same columns: floats with
    NaN and infinities, negative integers, booleans, over a block whose length is not a
    multiple of 8 (the bit-packed booleans' padding)."""
    import math

    import numpy as np
    import pyarrow as pa

    from harness.sim.logs import TelemetryWriter

    rng = np.random.default_rng(7)
    block = np.column_stack([rng.normal(size=13), rng.integers(-3, 9, 13).astype(float),
                             (rng.random(13) > 0.5).astype(float)])
    block[2, 0], block[5, 0], block[9, 0] = math.nan, math.inf, -math.inf
    w = TelemetryWriter.__new__(TelemetryWriter)          # _batch only: no files
    w.kinds = ["f8", "i8", "b1"]
    w.schema = pa.schema([("x_m", pa.float64()), ("leg", pa.int64()), ("ok", pa.bool_())])
    got = w._batch(block)
    want = [pa.array(block[:, 0]), pa.array(block[:, 1].astype(np.int64)),
            pa.array(block[:, 2] != 0.0)]
    got.validate(full=True)
    for a, b in zip(got.columns, want):
        assert a.type == b.type and a.null_count == b.null_count == 0
        assert a.to_pylist()[:2] == b.to_pylist()[:2]
        np.testing.assert_array_equal(a.to_numpy(zero_copy_only=False),
                                      b.to_numpy(zero_copy_only=False))


def test_code_state_leaves_the_checkouts_index_alone(tmp_path):
    # a plain `git status` rewrites a stale index under .git/index.lock: a run killed
    # meanwhile left the lock, and the user's next commit failed. Seen: a stale index (a
    # tracked file touched) is rewritten by `git status`, and must not be by code_state
    import os
    import subprocess
    import time
    from harness.sim.logs import code_state
    git = ["git", "-c", "user.email=t@t", "-c", "user.name=t"]
    subprocess.run([*git, "init", "-q"], cwd=tmp_path, check=True)
    (tmp_path / "f.py").write_text("a = 1\n")
    subprocess.run([*git, "add", "f.py"], cwd=tmp_path, check=True)
    subprocess.run([*git, "commit", "-qm", "x"], cwd=tmp_path, check=True)
    index = tmp_path / ".git" / "index"
    future = time.time() + 5.0          # the file's stat no longer matches the index
    os.utime(tmp_path / "f.py", (future, future))
    before = index.stat().st_mtime_ns, index.read_bytes()
    assert code_state(tmp_path)["code_dirty"] is False
    assert (index.stat().st_mtime_ns, index.read_bytes()) == before
    # the check can fail: git's own refresh does rewrite it
    subprocess.run(["git", "status", "--porcelain"], cwd=tmp_path, check=True,
                   capture_output=True)
    assert index.read_bytes() != before[1]
