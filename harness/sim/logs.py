"""Run directories and their files: ``telemetry.parquet``, ``run.json``, ``metrics.json``.

Telemetry is written incrementally: while the run flies, rows go to a journal
(``telemetry.partial.arrows``, an Arrow IPC stream) one batch every
:data:`JOURNAL_PERIOD_S` simulated seconds; when the run ends, however it ends (completed,
terminated, interrupted by Ctrl-C, SIGTERM or SIGHUP, or an exception in the loop), the
journal becomes ``telemetry.parquet`` and is deleted, and ``run.json`` records the file's
sha256. ``run.json`` is written when the run starts (status ``running``, with the process that
flies it), rewritten at journal batches at most every :data:`HEARTBEAT_MIN_INTERVAL_S` of
wall time (``heartbeat``: simulated time and rows written) and when the run ends, each time
atomically (temporary file + rename), so a run directory always says how far its run got
(to within half a second of its flight). A hard kill (SIGKILL, power loss) leaves the
journal, readable up to its last whole batch, and a ``run.json`` that says ``running`` for a
process that no longer exists: :func:`harness.api.load_run` reads that as a run cut at the
journal's last row.

The same rows give the same bytes: the writer adds no timestamps and fixes the schema, the
compression, the encoding and the row-group size. Columns are written without dictionary
encoding: telemetry values rarely repeat, so the dictionary pass cost half the write time and
made the file larger (a 215 s run: 3.57 MB with dictionaries, 2.87 MB without).
"""
from __future__ import annotations

import datetime as _dt
import errno
import functools
import hashlib
import json
import math
import os
import platform
import re
import socket
import subprocess
import time
from collections.abc import Callable, Iterable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from harness import resources, stops

#: Rows per Parquet row group: 50 s of 50 Hz telemetry.
CHUNK_ROWS = 2500
#: Simulated time between two journal batches (and run.json heartbeats), s: what a hard
#: kill can lose at most.
JOURNAL_PERIOD_S = 5.0
#: Rows per journal batch when the caller gives none: 5 s of 50 Hz telemetry.
JOURNAL_ROWS = 250
#: Least wall time between two ``run.json`` heartbeats, s (the first batch's is always
#: written): a monitor sees the run's progress twice a second; the journal is written at
#: every batch regardless.
HEARTBEAT_MIN_INTERVAL_S = 0.5
#: Least wall time between two fsyncs of the journal, s (a power cut loses at most this).
FSYNC_MIN_INTERVAL_S = 1.0
TELEMETRY_FILE = "telemetry.parquet"
#: The telemetry journal of a run that has not ended (or was cut): an Arrow IPC stream.
PARTIAL_TELEMETRY_FILE = "telemetry.partial.arrows"
RUN_FILE = "run.json"
METRICS_FILE = "metrics.json"
#: The figures :func:`harness.plots.plot_run` draws into a run directory.
RUN_FIGURES = ("ground_track.png", "errors.png", "phase_portrait.png", "roll.png",
               "vertical.png")
#: Every file the harness writes into a run directory (a sweep's or a report's worker adds
#: ``run.log``): what may be removed to replace a run, and nothing else there.
RUN_FOLDER_FILES = (RUN_FILE, METRICS_FILE, TELEMETRY_FILE, PARTIAL_TELEMETRY_FILE,
                    "run.log") + RUN_FIGURES
#: Default parent of run directories (relative to the working directory).
DEFAULT_RUNS_DIR = Path("runs")

_ARROW_TYPES = {"f8": pa.float64(), "i8": pa.int64(), "b1": pa.bool_()}
#: The journal is not compressed. It lives only while the run flies (the Parquet file is
#: zstd), and telemetry barely compresses: on straight_500m's rows LZ4 made the journal 1.55x
#: smaller (1.1 MB against 1.7 MB per simulated minute) for 6.6 us of CPU per row written,
#: about a third of the harness's cost over raw JSBSim stepping (zstd: 8 us). Uncompressed, a
#: 3600 s run's journal is about 100 MB until its Parquet file replaces it.
_IPC_OPTIONS = pa.ipc.IpcWriteOptions(compression=None)


class TelemetryChecksumError(ValueError):
    """``telemetry.parquet`` does not have the sha256 its run.json recorded."""


class TelemetryValueError(ValueError):
    """A telemetry row holds a value that is not a number: ``column`` is its column,
    ``got`` what it held (for the caller to name whoever gave it)."""

    def __init__(self, message: str, column: str, got: str) -> None:
        super().__init__(message)
        self.column, self.got = column, got


class TelemetryWriter:
    """Incremental telemetry writer for fixed columns: a journal while the run flies, one
    Parquet file when it ends.

    Rows are buffered and appended every ``journal_rows`` rows as one record batch of an
    Arrow IPC stream (:data:`PARTIAL_TELEMETRY_FILE`), flushed to the operating system each
    time (and to the disk at most every :data:`FSYNC_MIN_INTERVAL_S` of wall time), so that a
    process killed at any point leaves every batch but the one being written readable
    (:func:`read_partial_telemetry`). :meth:`close` converts the journal into ``path`` with
    the fixed Parquet settings (row groups of :data:`CHUNK_ROWS`), through a temporary file
    and a rename, records its sha256, and deletes the journal.

    Parameters
    ----------
    path : Path
        Parquet file to write (normally ``<run>/telemetry.parquet``).
    columns : sequence of (name, kind)
        Column names in order and their kind: ``"f8"`` float, ``"i8"`` integer, ``"b1"`` bool.
        Every name must end in a unit suffix or be a known unitless name (checked by the caller).
    journal_rows : int
        Rows per journal batch: the most a hard kill can lose.
    on_flush : callable, optional
        Called as ``on_flush(rows)`` after each journal batch reached the operating system
        (the runner's heartbeat in ``run.json``).
    """

    def __init__(self, path: Path, columns: Sequence[tuple[str, str]],
                 journal_rows: int = JOURNAL_ROWS,
                 on_flush: Callable[[int], None] | None = None):
        for name, kind in columns:
            if kind not in _ARROW_TYPES:
                raise ValueError(f"telemetry column {name!r}: kind must be one of "
                                 f"{sorted(_ARROW_TYPES)}, got {kind!r}")
        if journal_rows < 1:
            raise ValueError(f"journal_rows must be >= 1, got {journal_rows}")
        self.path = Path(path)
        self.journal_path = self.path.with_name(PARTIAL_TELEMETRY_FILE)
        self.names = [c[0] for c in columns]
        self.kinds = [c[1] for c in columns]
        self.schema = pa.schema([(n, _ARROW_TYPES[k]) for n, k in columns])
        self.on_flush = on_flush
        self._buf = np.empty((journal_rows, len(columns)), dtype=float)
        self._n = 0
        self.rows = 0
        #: sha256 (hex) of the Parquet file once :meth:`close` wrote it, else None.
        self.sha256: str | None = None
        #: True once the Parquet file is complete.
        self.complete = False
        self._good_bytes = 0         # journal length up to the end of its last whole batch
        self._last_sync = time.monotonic()
        try:
            self._fh = open(self.journal_path, "xb", buffering=0)
            self._stream = pa.ipc.new_stream(self._fh, self.schema, options=_IPC_OPTIONS)
            self._good_bytes = self._fh.tell()
        except (OSError, pa.ArrowException) as exc:
            self._abandon()
            raise _path_error(exc, self.journal_path) from None

    def append(self, row: Sequence[float]) -> None:
        """Add one row (values in column order; booleans and integers as numbers).

        A row of the wrong length, or with a value that is not a number, raises ValueError
        naming the column (numpy's own message names neither)."""
        try:
            self._buf[self._n] = row
        except (ValueError, TypeError):
            raise self._row_error(row) from None
        self._n += 1
        if self._n == len(self._buf):
            self.flush()

    def _row_error(self, row: Sequence[Any]) -> ValueError:
        if len(row) != len(self.names):
            return ValueError(f"telemetry row: {len(row)} values for the {len(self.names)} "
                              f"columns")
        for name, v in zip(self.names, row):
            try:
                float(v)
            except (ValueError, TypeError):
                got = f"{type(v).__name__} {v!r:.40}"
                return TelemetryValueError(f"telemetry column {name!r}: expected a number, "
                                           f"got {got}", name, got)
        return ValueError("telemetry row: not a row of numbers")

    def _batch(self, block: np.ndarray) -> pa.RecordBatch:
        # Arrow arrays straight from the numpy buffers (no nulls: NaN stays a float NaN, as
        # pa.array(col) gives), not through pa.array, which imports pandas to ask whether
        # the column is one of its types: 0.2 s in the middle of a flight that needs none
        n = len(block)
        arrays = []
        cols = block.T.copy()      # one transposing copy: each column then contiguous
        for j, kind in enumerate(self.kinds):
            col = cols[j]
            if kind == "f8":
                arrays.append(pa.Array.from_buffers(pa.float64(), n, [None, pa.py_buffer(col)]))
            elif kind == "i8":
                data = col.astype(np.int64)
                arrays.append(pa.Array.from_buffers(pa.int64(), n, [None, pa.py_buffer(data)]))
            else:
                bits = np.packbits(col != 0.0, bitorder="little")
                arrays.append(pa.Array.from_buffers(pa.bool_(), n, [None, pa.py_buffer(bits)]))
        return pa.RecordBatch.from_arrays(arrays, schema=self.schema)

    def flush(self) -> None:
        """Append the buffered rows to the journal as one batch.

        A stop signal (Ctrl-C, SIGTERM, SIGHUP) is held back from the write to the counting
        of the batch: delivered in between, its exception left the rows both in the journal
        and still buffered, and :meth:`close` wrote them a second time (telemetry with a
        batch repeated, and more rows than ``run.json`` counted).
        """
        if self._n == 0 or self._stream is None:
            return
        batch = self._batch(self._buf[: self._n])
        with stops.held():
            try:
                self._stream.write_batch(batch)
                if time.monotonic() - self._last_sync >= FSYNC_MIN_INTERVAL_S:
                    os.fsync(self._fh.fileno())   # a power cut loses at most this interval
                    self._last_sync = time.monotonic()
            except (OSError, pa.ArrowException) as exc:
                self._abandon()
                raise _path_error(exc, self.journal_path) from None
            self._good_bytes = self._fh.tell()
            self.rows += self._n
            self._n = 0
        if self.on_flush is not None:
            self.on_flush(self.rows)

    def _abandon(self) -> None:
        """After a failed write: cut the journal back to its last whole batch and close it
        (truncating needs no free space, so a full disk keeps what was written)."""
        fh, self._fh, self._stream = getattr(self, "_fh", None), None, None
        if fh is not None:
            try:
                os.ftruncate(fh.fileno(), self._good_bytes)
            except OSError:
                pass
            try:
                fh.close()
            except OSError:
                pass

    def close(self) -> None:
        """Flush, write ``path`` from the journal and delete the journal (safe to call twice).

        If writing fails (a full disk), the journal is kept as it was, no temporary file is
        left and the error is raised, naming the file.
        """
        if self._stream is None:
            return
        self.flush()
        try:
            self._stream.close()         # the end-of-stream marker
            self._fh.close()
        except (OSError, pa.ArrowException) as exc:
            self._abandon()
            raise _path_error(exc, self.journal_path) from None
        self._stream = self._fh = None
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            with pa.memory_map(str(self.journal_path)) as src, \
                    pq.ParquetWriter(str(tmp), self.schema, compression="zstd",
                                     use_dictionary=False, write_statistics=True) as pw:
                pending: list[pa.RecordBatch] = []
                n_pending = 0
                for batch in pa.ipc.open_stream(src):
                    pending.append(batch)
                    n_pending += batch.num_rows
                    if n_pending >= CHUNK_ROWS:   # whole row groups of CHUNK_ROWS, as before
                        table = pa.Table.from_batches(pending, schema=self.schema)
                        whole = (n_pending // CHUNK_ROWS) * CHUNK_ROWS
                        pw.write_table(table.slice(0, whole), row_group_size=CHUNK_ROWS)
                        pending = table.slice(whole).to_batches()
                        n_pending -= whole
                if n_pending:
                    pw.write_table(pa.Table.from_batches(pending, schema=self.schema),
                                   row_group_size=CHUNK_ROWS)
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
            sha = file_sha256(tmp)
            os.replace(tmp, self.path)
        except (OSError, pa.ArrowException) as exc:
            _unlink_quietly(tmp)
            raise _path_error(exc, self.path) from None
        self.sha256 = sha
        self.complete = True
        _unlink_quietly(self.journal_path)


def _unlink_quietly(path: Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _path_error(exc: BaseException, path: Path) -> OSError:
    """``exc`` as an :class:`OSError` that names ``path`` and keeps the errno (pyarrow's I/O
    errors give it only in their text: '... [errno 28] No space left on device')."""
    if isinstance(exc, OSError) and exc.errno is not None:
        return OSError(exc.errno, exc.strerror or os.strerror(exc.errno), str(path))
    m = re.search(r"errno (\d+)", str(exc), flags=re.IGNORECASE)
    if m:
        code = int(m.group(1))
        return OSError(code, os.strerror(code), str(path))
    return OSError(errno.EIO, f"{type(exc).__name__}: {exc}", str(path))


def describe_os_error(exc: OSError) -> str:
    """One line for a user: the path first, then what went wrong."""
    if exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or exc}"
    return str(exc)


def read_partial_telemetry(path: Path) -> pa.Table:
    """The whole batches of a telemetry journal (:data:`PARTIAL_TELEMETRY_FILE`), as far as
    they go: a journal cut inside a batch (a hard kill, a full disk) ends before that batch."""
    batches = []
    with open(path, "rb") as fh:
        try:
            reader = pa.ipc.open_stream(fh)
        except (pa.ArrowInvalid, OSError) as exc:
            raise ValueError(f"{path}: not a telemetry journal ({exc})") from None
        schema = reader.schema
        while True:
            try:
                batches.append(reader.read_next_batch())
            except StopIteration:
                break
            except (pa.ArrowInvalid, OSError):   # the batch being written when it stopped
                break
    return pa.Table.from_batches(batches, schema=schema)


def file_sha256(path: Path) -> str:
    """sha256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _dir_error(label: str, path: Path, exc: OSError) -> ValueError:
    """One line for a run directory that cannot be made or written: the path and why."""
    why = exc.strerror or str(exc)
    if exc.errno in (errno.ENOTDIR, errno.EEXIST):
        # name the file in the way: the path itself or the first of its parents
        for q in (path, *path.parents):
            if q.exists() and not q.is_dir():
                why = (f"{q} is a file, not a directory" if q == path
                       else f"{q} is a file, so nothing can be created under it")
                break
    return ValueError(f"{label} {path}: cannot create the run directory: {why}")


def new_run_dir(scenario_name: str, parent: Path | None = None,
                now: _dt.datetime | None = None) -> Path:
    """Create ``parent/<scenario_name>-<YYYYmmdd-HHMMSS>[-N]``, never reusing an existing name
    (the API names runs ``<scenario>-<law>``: :func:`harness.config.scenario.run_label`)."""
    parent = Path(DEFAULT_RUNS_DIR if parent is None else parent)
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _dir_error("runs folder", parent, exc) from None
    stamp = (now or _dt.datetime.now()).strftime("%Y%m%d-%H%M%S")
    base = f"{scenario_name}-{stamp}"
    for n in range(0, 10000):
        cand = parent / (base if n == 0 else f"{base}-{n}")
        try:
            cand.mkdir()
            _MADE_DIRS.add(cand.resolve())
            return cand
        except FileExistsError:
            continue
        except OSError as exc:
            raise _dir_error("run directory", cand, exc) from None
    raise RuntimeError(f"could not create a new run directory under {parent}")


def prepare_out_dir(out_dir: Path) -> Path:
    """Use ``out_dir`` as given (``--out``): create it and claim it; refuse one that already
    holds a run.

    The claim is ``run.json`` created with ``O_EXCL`` (status ``running``, this process), so
    of two processes given the same folder at once exactly one gets it; the run replaces the
    claim with its own ``run.json``, and :func:`release_out_dir` removes a claim whose run
    never started.
    """
    out_dir = Path(out_dir)
    try:
        existed = out_dir.is_dir()
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _dir_error("--out", out_dir, exc) from None
    if not existed:
        _MADE_DIRS.add(out_dir.resolve())
    _drop_stale_claim(out_dir)
    # a file the run writes (a user's metrics.json or roll.png was overwritten without a
    # word); anything else in the folder stays beside the run, and run.log is appended to
    for f in RUN_FOLDER_FILES:
        if f != "run.log" and (out_dir / f).exists():
            raise ValueError(f"--out {out_dir}: already holds {f}, a file the run writes; "
                             "choose a new directory (nothing is overwritten)")
    claim = json.dumps({"status": "running", "reason": "claimed", "process": process_info()})
    with stops.held():     # created and written whole: a stop between left a 0-byte run.json
        return _write_claim(out_dir, claim)


def _write_claim(out_dir: Path, claim: str) -> Path:
    try:
        fd = os.open(out_dir / RUN_FILE, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        raise ValueError(f"--out {out_dir}: already holds {RUN_FILE} (another run claimed "
                         "it first); choose a new directory (runs are never overwritten)") \
            from None
    except OSError as exc:
        raise _dir_error("--out", out_dir, exc) from None
    try:
        os.write(fd, claim.encode() + b"\n")
    except OSError as exc:
        os.close(fd)
        _unlink_quietly(out_dir / RUN_FILE)
        raise _dir_error("--out", out_dir, exc) from None
    os.close(fd)
    return out_dir


#: Age after which an empty run.json is a claim whose process was killed between creating and
#: writing it, s (a live one is written within microseconds).
STALE_EMPTY_CLAIM_S = 60.0


def _drop_stale_claim(out_dir: Path) -> None:
    """Remove a claim (run.json ``running``/``claimed``, :func:`prepare_out_dir`) whose
    process is gone and whose run never started (no telemetry, no journal, no metrics): a run
    killed in its set-up. Its folder was refused for ever ("already holds run.json") and
    read as no run at all."""
    path = out_dir / RUN_FILE
    meta = _record(path)
    if meta is None or any((out_dir / f).exists()
                           for f in (TELEMETRY_FILE, PARTIAL_TELEMETRY_FILE, METRICS_FILE)):
        return
    if not meta:
        # a claim created and never written (killed in between: SIGKILL cannot be held); a
        # fresh one may be another process's, between its create and its write
        try:
            stale = time.time() - path.stat().st_mtime > STALE_EMPTY_CLAIM_S
        except OSError:
            return
    else:
        stale = _is_claim(meta) and process_alive(meta.get("process")) is False
    if stale:
        _unlink_quietly(path)


def _record(path: Path) -> dict[str, Any] | None:
    """A run.json as a dict: ``{}`` when it is missing or empty (a claim cut short), None
    when it cannot be read or is not a JSON object."""
    try:
        text = path.read_text() if path.is_file() else ""
        meta = json.loads(text) if text.strip() else {}
    except (OSError, ValueError):
        return None
    return meta if isinstance(meta, dict) else None


def _is_claim(meta: dict[str, Any]) -> bool:
    """``meta`` is a claim (:func:`prepare_out_dir`): ``running``, reason ``claimed``."""
    return meta.get("status") == "running" and meta.get("reason") == "claimed"


def _this_process(meta: dict[str, Any]) -> bool:
    return (meta.get("process") or {}).get("pid") == os.getpid()


def mark_stopped(out_dir: Path, sig: str, *, claims: bool = True) -> str:
    """Mark a run stopped by ``sig`` before its runner took the signal: run.json
    ``interrupted`` where it is missing or empty, is this process's claim, or still says
    ``running`` for this process (a stop between the runner's first record and its own
    handlers: the folder read as 'cut', or was left with only the claim). A record of the
    run's own end is left as it is. ``claims=False``: a missing, empty or claim-only run.json
    is left to :func:`release_out_dir`. Returns the reason recorded (or found)."""
    reason = f"stopped by {sig} before its flight began (set-up)"
    path = out_dir / RUN_FILE
    meta = _record(path)
    if meta is None:
        return reason                # a record this cannot read: left as it is
    if meta and not (meta.get("status") == "running" and _this_process(meta)):
        return str(meta.get("reason") or reason)   # the run's own record (it took the stop)
    if not claims and (not meta or _is_claim(meta)):
        return reason
    with stops.ignored():
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
            meta.update(status="interrupted", reason=reason,
                        telemetry_rows=meta.get("telemetry_rows", 0),
                        process=process_info(), finished_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
            meta.pop("heartbeat", None)
            write_json(path, meta)
        except OSError:
            pass
    return reason


def release_out_dir(out_dir: Path) -> None:
    """Remove this process's claim on ``out_dir`` (a run that never started), and the folder
    itself if this process created it and it is empty now (a folder that was there before,
    or holds anything, stays)."""
    path = Path(out_dir) / RUN_FILE
    meta = _record(path)
    if meta and _is_claim(meta) and _this_process(meta):
        _unlink_quietly(path)
    made = Path(out_dir).resolve()
    if made in _MADE_DIRS:
        _MADE_DIRS.discard(made)
        try:
            made.rmdir()             # only if empty: never what another writer put there
        except OSError:
            pass


#: Run folders this process created (:func:`new_run_dir`, :func:`prepare_out_dir`): the only
#: ones :func:`release_out_dir` may remove, and only when empty.
_MADE_DIRS: set[Path] = set()


@functools.lru_cache(maxsize=1)
def _boot_id() -> str | None:
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip()
    except OSError:
        return None


def process_info() -> dict[str, Any]:
    """The process writing a run: pid, host and (Linux) boot id, which tell a run still flying
    from one whose process was killed or whose machine was switched off."""
    return {"pid": os.getpid(), "host": socket.gethostname(), "boot_id": _boot_id()}


def process_alive(proc: dict[str, Any] | None) -> bool | None:
    """Whether the process of :func:`process_info` still runs; None when this machine cannot
    tell (another host, or no pid recorded)."""
    if not proc or not isinstance(proc.get("pid"), int):
        return None
    if proc.get("host") != socket.gethostname():
        return None
    if proc.get("boot_id") and _boot_id() and proc["boot_id"] != _boot_id():
        return False                       # the machine was restarted since
    try:
        os.kill(proc["pid"], 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return None
    return True


def _json_safe(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return _json_safe(obj.item())
    return obj


def write_json(path: Path, data: dict) -> None:
    """Write JSON atomically (NaN/inf become null); on failure no temporary file is left and
    the file is as it was."""
    _write_text(Path(path), _render(data) + "\n")


def _render(data: Any) -> str:
    return json.dumps(_json_safe(data), indent=2, sort_keys=False, allow_nan=False)


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:     # a full disk's write error names no file: name this one
        _unlink_quietly(tmp)
        raise _path_error(exc, path) from None


class HeartbeatRecord:
    """A record rewritten often with only its last entry changing (``run.json`` and its
    ``heartbeat`` at every journal batch): the rest is rendered once.

    :meth:`write` gives the same bytes as ``write_json(path, {**record, key: value})``;
    rendering the whole record each time, through the indented (pure-Python) JSON encoder,
    cost 3 ms a beat, more than the journal batch it reports. ``record`` must not change
    while the object is in use.

    Parameters
    ----------
    path : Path
        File to write (atomically, as :func:`write_json`).
    record : dict
        Everything but ``key`` (an entry ``key`` already in it is left out).
    key : str
        Name of the entry that changes, written last.
    """

    def __init__(self, path: Path, record: dict, key: str = "heartbeat") -> None:
        self.path = Path(path)
        rest = {k: v for k, v in record.items() if k != key}
        head = _render(rest)[:-2] + ",\n" if rest else "{\n"
        self._head = head + "  " + json.dumps(key) + ": "

    def write(self, value: Any) -> None:
        """Write the record with ``key`` set to ``value``."""
        # an entry of the top level is indented by one more level (JSON strings hold no
        # raw newline, so every newline here is indentation)
        _write_text(self.path, self._head + _render(value).replace("\n", "\n  ") + "\n}\n")


def write_final_json(path: Path, data: dict) -> None:
    """:func:`write_json`, and on a full disk, overwrite the file in place in compact form.

    The compact text of a run's final record is shorter than the indented one written at its
    start, so it fits in the blocks the file already holds: a run that stopped because the
    disk filled up still ends with a ``run.json`` that says so, not ``running``.
    """
    try:
        write_json(path, data)
        return
    except OSError as exc:
        if exc.errno not in (errno.ENOSPC, errno.EDQUOT):
            raise
        first = exc
    text = (json.dumps(_json_safe(data), separators=(",", ":"), allow_nan=False) + "\n").encode()
    try:
        if not Path(path).is_file() or len(text) > Path(path).stat().st_size:
            raise first
        with open(path, "r+b") as fh:
            fh.write(text)
            fh.truncate()
    except OSError:
        raise first from None


def metric_values(metrics: dict[str, Any]) -> dict[str, Any]:
    """Metrics as ``metrics.json`` gives them back, so that a run's result and its directory
    agree: every number a Python ``float`` or ``int`` (no numpy scalars), an undefined or
    non-finite value NaN (the file's ``null``), other values (``status``) as they are."""
    out = {}
    for k, v in metrics.items():
        if isinstance(v, (np.floating, np.integer, np.bool_)):
            v = v.item()
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            v = math.nan
        out[str(k)] = v
    return out


def read_metrics(run_dir: Path) -> dict[str, Any]:
    """``metrics.json`` of a run directory through :func:`metric_values` (``{}`` if absent)."""
    path = Path(run_dir) / METRICS_FILE
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not readable JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object of metric -> value, got a JSON "
                         f"{type(data).__name__}")
    # the file's text fields are its status and the notes; every other value is a metric:
    # a number or null (a string there was handed to the notebook as the metric's value)
    from harness.kpi.registry import NOTES_KEY
    for k, v in data.items():
        if k in ("status", NOTES_KEY):
            if not isinstance(v, str):
                raise ValueError(f"{path}: field {k!r}: expected a JSON string, got "
                                 f"{type(v).__name__} {v!r:.40}")
        elif v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise ValueError(f"{path}: field {k!r}: expected a number or null (a metric), "
                             f"got {type(v).__name__} {v!r:.40}")
    return metric_values(data)


def git_commit(repo: Path | None = None) -> str:
    """``git rev-parse HEAD`` of the code, or ``'unknown'`` outside a git checkout.

    With no ``repo``, the code's own checkout; an installed wheel has none, and says
    ``'installed yak54-smc-harness <version> (no git checkout)'`` instead: asking git from
    ``site-packages`` would give the commit of whatever repository holds the virtualenv.
    """
    if repo is None:
        repo = resources.source_checkout()
        if repo is None:
            return (f"installed {resources.DISTRIBUTION} {resources.installed_version()} "
                    f"(no git checkout)")
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"


#: At most this many modified files are listed in run.json (the count is always there).
MAX_LISTED_CHANGES = 50


#: Top-level packages of the project: a module outside them is the user's.
OWN_PACKAGES = ("harness", "guidance")


def user_code(modules: Iterable[str]) -> dict[str, dict[str, Any]]:
    """run.json's ``user_code``: for each module of the user's among ``modules`` (a law, a
    sensor plug-in, a KPI module: any outside :data:`OWN_PACKAGES`), the file it was
    imported from and its sha256, so that the code that flew can be told from an edited
    copy (the project's own code is ``code_commit`` and ``code_changes``)."""
    import sys
    out: dict[str, dict[str, Any]] = {}
    for name in sorted(set(modules)):
        if not name or name.split(".")[0] in OWN_PACKAGES or name == "__main__":
            continue
        mod = sys.modules.get(name)
        path = getattr(mod, "__file__", None)
        rec: dict[str, Any] = {"file": path, "sha256": None}
        if path:
            try:
                rec["sha256"] = file_sha256(Path(path))
            except OSError:
                pass
        out[name] = rec
    return out


def code_state(repo: Path | None = None) -> dict[str, Any]:
    """Whether the code's working tree differs from ``code_commit``: ``code_dirty`` (True,
    False, or None when it cannot be told), ``code_changes`` (``git status --porcelain``
    lines: tracked files modified, added or deleted, and untracked files that are not
    ignored; at most :data:`MAX_LISTED_CHANGES`) and ``code_changes_count``.

    An installed wheel has no checkout: ``code_dirty`` is None and ``code_changes`` says so,
    as :func:`git_commit` does.
    """
    if repo is None:
        repo = resources.source_checkout()
        if repo is None:
            return {"code_dirty": None, "code_changes": (
                f"installed {resources.DISTRIBUTION} {resources.installed_version()} "
                "(no git checkout)"), "code_changes_count": None}
    try:
        # --no-optional-locks: a plain `git status` refreshes the index under .git/index.lock;
        # a run killed meanwhile (SIGKILL, a sweep's time limit) left the lock behind, and
        # the user's next commit in the checkout failed ("index.lock: File exists"), as did
        # one made while a sweep's runs were starting
        out = subprocess.run(["git", "--no-optional-locks", "status", "--porcelain", "--", "."],
                             cwd=repo, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        out = None
    if out is None or out.returncode != 0:
        return {"code_dirty": None, "code_changes": "unknown (git status failed)",
                "code_changes_count": None}
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    return {"code_dirty": bool(lines), "code_changes": lines[:MAX_LISTED_CHANGES],
            "code_changes_count": len(lines)}


def versions() -> dict[str, str]:
    """Versions of this package, JSBSim and the numerical stack (a new dict each call)."""
    return dict(_versions())


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str], ...]:
    # looked up once per process: the metadata scan took 17-30 ms, paid on every run of a
    # sweep worker, and installed versions do not change while a process runs
    out = [("python", platform.python_version())]
    for dist in ("yak54-smc-harness", "jsbsim", "numpy", "pandas", "pyarrow", "scipy"):
        try:
            out.append((dist, metadata.version(dist)))
        except metadata.PackageNotFoundError:
            out.append((dist, "unknown"))
    return tuple(out)
