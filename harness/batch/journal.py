"""The sweep's journal: ``DIR/results.jsonl``, one line per finished run, appended (and
fsync'ed) as each run finishes, so that a sweep stopped by Ctrl-C, SIGTERM or even SIGKILL
keeps every record it got, and ``run-sweep --resume DIR`` flies only what is missing.

A line is ``{"run_id": ..., "record": {...}}`` with the executor's record (see
:mod:`harness.batch.executor`); JSON keeps Python floats exactly (``repr`` round trip) and
writes NaN as ``NaN``. The table of a sweep is always built from its journal, so an
uninterrupted sweep and a stopped-and-resumed one go through the same path and give the same
``metrics.parquet`` (wall times aside).
"""
from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import socket
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .schema import RunSpec, Sweep, SweepError, sweep_from_dict

JOURNAL_FILE = "results.jsonl"

#: Where --resume moves the folder of a run that a stop interrupted, before flying it again.
INTERRUPTED_DIR = "interrupted"

#: Status of a run a stopped sweep did not finish (it had not started, or was stopped).
NOT_RUN = "not run"

#: The lock a sweep holds on its folder while it flies (``flock``: the system releases it
#: when the process ends, however it ends, so it is never stale). Holds who holds it.
LOCK_FILE = ".run-sweep.lock"


@contextlib.contextmanager
def sweep_lock(out: Path):
    """Hold ``out``'s :data:`LOCK_FILE` while the block runs; ValueError at once if another
    process holds it. A second ``run-sweep --resume`` of a sweep still flying (or two sweeps
    given one ``--out``) flew the same runs twice, moved the other's in-flight folders away
    and recorded its completed runs as errors."""
    path = Path(out) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise ValueError(f"--out {out}: expected a folder that can be written "
                         f"({exc.strerror or exc})") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.pread(fd, 200, 0).decode(errors="replace").strip()
        os.close(fd)
        raise ValueError(f"{out}: another run-sweep ({holder or 'a process'}) is flying this "
                         "sweep now; wait for it to end, or stop it (Ctrl-C), then run-sweep "
                         f"--resume {out}") from None
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)         # releases the lock; the file stays (removing it would race)


def _plain(v: Any) -> Any:
    """A record made JSON-safe (numpy scalars to Python numbers, tuples to lists)."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        return v.item()
    return v


def append(out_dir: Path, run_id: str, record: Mapping[str, Any]) -> None:
    """Append one finished run's record to the journal and flush it to disk.

    A last line cut by a kill is ended first, so that the record does not join it (and go
    unread with it, :func:`read` skipping the joined line) when ``--resume`` carries on."""
    line = json.dumps({"run_id": run_id, "record": _plain(record)}, allow_nan=True)
    with open(Path(out_dir) / JOURNAL_FILE, "ab+") as f:
        if f.tell() > 0:
            f.seek(-1, os.SEEK_END)
            if f.read(1) != b"\n":
                line = "\n" + line
        f.write((line + "\n").encode("utf-8"))
        f.flush()
        os.fsync(f.fileno())


def read(out_dir: Path) -> dict[str, dict]:
    """Every journalled record by run id (the last one of a run wins); a line cut by a kill
    (not JSON, or not UTF-8) is skipped; a JSON line that is not a run record is an error
    naming the file and the line."""
    p = Path(out_dir) / JOURNAL_FILE
    out: dict[str, dict] = {}
    if not p.is_file():
        return out
    for i, raw in enumerate(p.read_bytes().split(b"\n"), 1):
        try:
            d = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            # a line a kill cut (mid-character too), which later records follow once
            # --resume carries on: skipped, as its run has no record and flies again
            continue
        why = _record_problem(d)
        if why:
            raise SweepError(f"{p}: line {i}: expected {{\"run_id\": str, \"record\": "
                             f"{{\"status\": str, \"metrics\": {{name: number}}, ...}}}}, "
                             f"got {why}")
        out[d["run_id"]] = d["record"]
    return out


def _record_problem(d) -> str:
    """What is wrong with one journal line's record, '' if nothing."""
    if not isinstance(d, dict):
        return f"a JSON {type(d).__name__}"
    if not isinstance(d.get("run_id"), str):
        return f"run_id {d.get('run_id')!r}"
    rec = d.get("record")
    if not isinstance(rec, dict):
        return f"record {rec!r}"[:80]
    if not isinstance(rec.get("status"), str):
        return f"status {rec.get('status')!r}"
    metrics = rec.get("metrics", {})
    if not isinstance(metrics, dict) or not all(
            v is None or isinstance(v, (int, float, str)) for v in metrics.values()):
        return f"metrics {metrics!r}"[:80]
    return ""


def not_run(reason: str) -> dict:
    """The record of a run that a stopped sweep did not finish."""
    return {"status": NOT_RUN, "reason": reason, "wall_time_s": math.nan, "metrics": {}}


def results_in_order(runs: Sequence[RunSpec], records: Mapping[str, dict],
                     in_flight: set[str] = frozenset(), cause: str = "") -> list[dict]:
    """One record per run, in plan order; a run without one is ``not run``."""
    out = []
    for r in runs:
        if r.run_id in records:
            out.append(records[r.run_id])
        elif r.run_id in in_flight:
            out.append(not_run(f"the sweep was stopped ({cause}) while it flew; its folder "
                               "holds what it wrote; --resume flies it again"))
        else:
            out.append(not_run(f"the sweep was stopped ({cause}) before it started"
                               if cause else "not flown yet"))
    return out


def read_plan(out_dir: Path, plan_file: str) -> dict:
    """The plan (``sweep.json``) of an earlier ``run-sweep`` folder, as JSON; SweepError
    for a folder without one or one that is not a JSON object."""
    p = Path(out_dir) / plan_file
    if not p.is_file():
        raise SweepError(f"--resume {out_dir}: not a sweep folder (no {plan_file})")
    try:
        plan = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SweepError(f"--resume {p}: unreadable ({exc})") from None
    if not isinstance(plan, dict):
        raise SweepError(f"--resume {p}: expected a JSON object (a sweep's plan), got a JSON "
                         f"{type(plan).__name__}")
    return plan


def load_plan(out_dir: Path, plan_file: str) -> tuple[Sweep, list[RunSpec], dict]:
    """The sweep of an earlier ``run-sweep`` folder, rebuilt from the table its
    ``sweep.json`` kept (not from the file, which may have changed since), and its runs,
    checked against the plan's."""
    p = Path(out_dir) / plan_file
    plan = read_plan(out_dir, plan_file)
    raw = plan.get("sweep_table")
    if not isinstance(raw, dict):
        raise SweepError(f"--resume {p}: written by a version without resume "
                         "(no sweep_table); fly the sweep again into a new folder")
    plan_runs = plan.get("runs", [])
    if not (isinstance(plan_runs, list) and all(
            isinstance(r, dict) and {"run_id", "scenario", "overrides"} <= set(r)
            for r in plan_runs)):
        raise SweepError(f"--resume {p}: field 'runs': expected a list of "
                         "{run_id, scenario, overrides} objects, got "
                         f"{json.dumps(plan_runs)[:60]}")
    sw = sweep_from_dict(raw, file=f"{p} (sweep_table of {plan.get('source', '?')})",
                         check_runs=False)
    runs = sw.runs()
    planned = [(r["run_id"], r["scenario"], r["overrides"]) for r in plan_runs]
    got = [(r.run_id, r.scenario, _plain(dict(r.overrides))) for r in runs]
    if planned != got:
        diff = next((i for i, (a, b) in enumerate(zip(planned, got)) if a != b),
                    min(len(planned), len(got)))
        which = (f"run {planned[diff][0]} of the plan" if diff < len(planned)
                 else f"run {got[diff][0]}, not in the plan")
        raise SweepError(f"--resume {p}: the sweep's runs no longer expand to the plan "
                         f"({len(got)} runs for the plan's {len(planned)}; the first to differ: "
                         f"{which}), so sweep.json was edited or another version of the code "
                         "expands it; fly it again into a new folder")
    from dataclasses import asdict
    gates = json.loads(json.dumps(_plain([asdict(g) for g in sw.gates])))
    if gates != plan.get("gates"):
        raise SweepError(f"--resume {p}: the gates of its sweep_table are not the plan's "
                         "'gates' (sweep.json was edited?); fly it again into a new folder")
    return sw, runs, plan


def set_aside(out_dir: Path, run_id: str) -> Path | None:
    """Move the folder a stopped run left (``runs/<id>``) to ``interrupted/<id>[-N]`` so the
    run can fly again into a fresh one; nothing is deleted. Returns the new place."""
    src = Path(out_dir) / "runs" / run_id
    if not src.exists():
        return None
    dst_dir = Path(out_dir) / INTERRUPTED_DIR
    dst_dir.mkdir(exist_ok=True)
    dst, n = dst_dir / run_id, 1
    while dst.exists():
        n += 1
        dst = dst_dir / f"{run_id}-{n}"
    src.rename(dst)
    return dst
