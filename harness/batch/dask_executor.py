"""Sweeps on a Dask distributed cluster: ``run-sweep --scheduler tcp://HOST:8786`` and
``run-sweep --cluster local``, with the jobs and result records of the local process executor
(:func:`harness.batch.executor.execute`), so :mod:`harness.batch.cli` can use either.

Each job is one Dask task, :func:`fly_on_worker`. It flies its run in a child process of the
Dask worker (one per worker thread, kept from one task to the next; it builds its own
``FGFDMExec``, which cannot be pickled), inside a worker-local temporary directory, and returns
the run's folder as tar bytes beside the result dict. Only the client writes the folder into
``--out``: no shared filesystem is assumed, and a task that Dask runs twice (the tasks of a
lost worker are rescheduled on the others) writes nothing twice. The child process is what
lets the task stop a hung flight at the run's wall-clock limit (SIGTERM, a grace, then
SIGKILL: ``timeout``) and keeps a crash inside JSBSim from taking the Dask worker with it
(``crashed``).

Workers import the installed package (the same version as the client): only the job's
arguments travel, and ``run_fn`` travels by name, so it must be importable on the workers.
POSIX only (the child's pipes are passed as file descriptors).
"""
from __future__ import annotations

import io
import logging
import math
import os
import shutil
import signal
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from harness import stops

from .executor import (GRACE_S, Stopped, StopRequested, _exit_text, _timeout_record,
                       error_record, fly_run, run_job)

log = logging.getLogger(__name__)

#: Values of ``cluster`` that start a cluster here (``LocalCluster``, processes).
CLUSTERS = ("local",)
#: Dask re-runs a task that raised this many times (a lost worker's tasks are rescheduled
#: whatever this is, up to ``distributed.scheduler.allowed-failures`` lost workers per task).
DEFAULT_RETRIES = 2
#: Seconds to reach the scheduler before giving up with a ValueError (Dask's own default,
#: 30 s, kept a mistyped address waiting half a minute).
CONNECT_TIMEOUT_S = 10.0
#: How much longer than :data:`CONNECT_TIMEOUT_S` the scheduler probe waits for Dask's own
#: verdict before it says that nothing answered.
PROBE_GRACE_S = 5.0
#: Default of ``worker_wait_s`` (``run-sweep --worker-wait-s``): how long a sweep waits on a
#: cluster with no worker before it stops (what finished kept, resumable), s.
WORKER_WAIT_S = 600.0
#: While a cluster has no worker, the sweep says so this often, s (the first time at once).
NO_WORKER_WARN_EVERY_S = 60.0
#: How often the sweep asks the scheduler how many workers it has, s.
WORKER_POLL_S = 2.0
#: A child process that has not begun its run this long after the job was sent is stopped, s
#: (its imports take 1-2 s; this only catches a child that hangs before flying).
CHILD_START_LIMIT_S = 300.0
#: Name of a run's folder inside the task's temporary directory.
_RUN_DIR = "run"

_local = threading.local()      # per worker thread: its child process, kept between tasks


# ----------------------------------------------------------------------------- child process
def _watch_parent(parent_pid: int) -> None:
    """Exit the child when its Dask worker is gone (killed mid-run), so no run outlives it."""
    while True:
        time.sleep(0.5)
        if os.getppid() != parent_pid:
            os._exit(1)


def _child_main(job_fd: int, result_fd: int) -> None:
    """Child process: receive ``(run_fn, scenario, overrides, out_dir, options, log_level)``
    jobs until None or EOF; answer ``("start", None)`` then ``("done", result)`` for each."""
    from multiprocessing.connection import Connection

    from harness.log import ENV_LEVEL
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    jobs = Connection(job_fd, writable=False)
    results = Connection(result_fd, readable=False)
    while True:
        t0 = time.perf_counter()
        try:
            job = jobs.recv()
        except (EOFError, OSError):
            return
        except BaseException as exc:   # noqa: BLE001 - e.g. run_fn not importable here
            results.send(("done", error_record(exc, t0)))
            continue
        if job is None:
            return
        run_fn, scenario, overrides, out_dir, options, log_level = job
        if log_level:
            os.environ[ENV_LEVEL] = log_level
        results.send(("start", None))     # the run's wall-clock limit counts from here
        out, stop = run_job(run_fn, scenario, overrides, out_dir, options)
        results.send(("done", out))
        if stop:
            return


class _Child:
    """A child process of this Dask worker that flies runs, with its two pipes.

    ``term_at`` is when it was sent SIGTERM (a timeout, or the sweep stopped: ``stopped``).
    """

    def __init__(self) -> None:
        from multiprocessing.connection import Connection
        job_r, job_w = os.pipe()
        res_r, res_w = os.pipe()
        code = ("from harness.batch.dask_executor import _child_main; "
                f"_child_main({job_r}, {res_w})")
        try:
            # stdout to /dev/null: JSBSim's C++ chatter; stderr stays the worker's log. Its own
            # session: a Ctrl-C at the client's terminal does not reach the run
            self.proc = subprocess.Popen([sys.executable, "-c", code], pass_fds=(job_r, res_w),
                                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                         start_new_session=True)
        finally:
            os.close(job_r)
            os.close(res_w)
        self.jobs = Connection(job_w, readable=False)
        self.results = Connection(res_r, writable=False)
        self.term_at: float | None = None
        self.stopped = False

    def alive(self) -> bool:
        return self.proc.poll() is None

    def terminate(self) -> None:
        """SIGTERM: the runner writes its files and returns ``interrupted``."""
        if self.term_at is None:
            self.term_at = time.monotonic()
        try:
            self.proc.terminate()
        except OSError:
            pass

    def close(self) -> None:
        """SIGKILL if still running, and close the pipes."""
        if self.alive():
            self.proc.kill()
        self.proc.wait()
        for c in (self.jobs, self.results):
            try:
                c.close()
            except OSError:
                pass


_flying: dict[str, set[_Child]] = {}     # sweep token -> the children flying its runs
_stopped: set[str] = set()               # sweep tokens stopped (Ctrl-C, SIGTERM at the client)
_flying_lock = threading.Lock()


def stop_sweep(token: str) -> int:
    """On a worker (``client.run``): start no more runs of sweep ``token`` and SIGTERM the
    children flying its runs; returns how many were flying."""
    with _flying_lock:
        _stopped.add(token)
        children = list(_flying.get(token, ()))
    for c in children:
        c.stopped = True
        c.terminate()
    return len(children)


def _thread_child() -> _Child:
    child = getattr(_local, "child", None)
    if child is None or not child.alive():
        child = _local.child = _Child()
    return child


def _drop_child() -> None:
    child = getattr(_local, "child", None)
    _local.child = None
    if child is not None:
        child.close()


def _not_run(reason: str) -> dict[str, Any]:
    return {"status": "interrupted", "reason": reason, "wall_time_s": 0.0, "metrics": {}}


def run_in_child(run_fn: Callable[..., dict], scenario: str, overrides: Mapping[str, Any],
                 out_dir: str, options: Mapping[str, Any], run_timeout_s: float | None,
                 log_level: str | None = None, grace_s: float = GRACE_S,
                 token: str | None = None) -> dict[str, Any]:
    """Fly one run in this thread's child process and return the local executor's record.

    ``run_fn``'s dict, or ``error`` (it raised), ``crashed`` (the child died; the exit code
    or signal is the reason; a fresh child flies the next run) or ``timeout`` (over
    ``run_timeout_s`` of wall time counted from when the child begins the run: SIGTERM,
    ``grace_s`` to write its files, then SIGKILL; the record is the local executor's). A run
    of a sweep ``token`` that :func:`stop_sweep` stopped is ``interrupted``.
    """
    if token is not None and token in _stopped:
        return _not_run("the sweep was stopped before this run began")
    job = (run_fn, scenario, dict(overrides), out_dir, dict(options), log_level)
    child = _thread_child()
    try:
        child.jobs.send(job)
    except OSError:                  # it died since the last run: a fresh one
        _drop_child()
        child = _thread_child()
        child.jobs.send(job)
    with _flying_lock:
        if token is not None and token in _stopped:
            child.stopped = True
            child.terminate()
        _flying.setdefault(token or "", set()).add(child)
    try:
        return _await_run(child, run_timeout_s, grace_s)
    finally:
        with _flying_lock:
            mine = _flying.get(token or "", set())
            mine.discard(child)
            if not mine:
                _flying.pop(token or "", None)


def _await_run(child: _Child, run_timeout_s: float | None, grace_s: float) -> dict[str, Any]:
    sent = time.monotonic()
    started: float | None = None
    while True:
        got, eof = None, False
        try:
            if child.results.poll(0.2):
                got = child.results.recv()
        except (EOFError, OSError):
            eof = True
        now = time.monotonic()
        if got is not None and got[0] == "start":
            started = now
            continue
        ran_s = 0.0 if started is None else now - started
        timed_out = child.term_at is not None and not child.stopped
        if got is not None:
            out = got[1]
            reason = out.get("reason") or ""
            if child.term_at is not None or "KeyboardInterrupt" in reason or (
                    "SystemExit" in reason):
                _drop_child()               # SIGTERMed: a fresh child for the next run
            if timed_out:
                return _timeout_record(out, run_timeout_s, grace_s, ran_s,
                                       f"the run wrote its files ({out.get('status')})")
            return out
        if eof or not child.alive():
            try:
                child.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                pass
            code = child.proc.poll()
            _drop_child()
            if timed_out:
                return _timeout_record(None, run_timeout_s, grace_s, ran_s,
                                       f"the worker ended ({_exit_text(code)}) before the "
                                       "run wrote its files")
            if child.stopped:
                return _not_run(f"the sweep was stopped; run process {_exit_text(code)}")
            return {"status": "crashed", "reason": (
                f"worker process {_exit_text(code)} during the run"),
                "wall_time_s": ran_s, "metrics": {}}
        if child.term_at is not None:
            if now - child.term_at > grace_s:
                _drop_child()
                if timed_out:
                    return _timeout_record(None, run_timeout_s, grace_s, ran_s,
                                           "still running, worker killed")
                return _not_run("the sweep was stopped; run process killed")
        elif run_timeout_s is not None and started is not None and ran_s > run_timeout_s:
            child.terminate()
        elif started is None and now - sent > CHILD_START_LIMIT_S:
            _drop_child()
            return {"status": "crashed", "reason": (
                f"the run process did not begin the run within {CHILD_START_LIMIT_S:g} s"),
                "wall_time_s": 0.0, "metrics": {}}


# ----------------------------------------------------------------------------- the task
def pack_folder(folder: Path) -> bytes:
    """A run's folder as an uncompressed tar (its Parquet files are already compressed);
    empty bytes when the run wrote nothing."""
    if not folder.is_dir() or not any(folder.iterdir()):
        return b""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        for p in sorted(folder.iterdir()):
            tar.add(p, arcname=p.name)
    return buf.getvalue()


def unpack_folder(blob: bytes, dest: Path) -> None:
    """Write a packed run folder to ``dest``, replacing any earlier copy as a whole."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.incoming-", dir=dest.parent))
    try:
        with tarfile.open(fileobj=io.BytesIO(blob), mode="r:") as tar:
            tar.extractall(tmp, filter="data")
        if dest.exists():
            shutil.rmtree(dest)
        tmp.rename(dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def fly_on_worker(run_fn: Callable[..., dict], scenario: str, overrides: Mapping[str, Any],
                  options: Mapping[str, Any], run_timeout_s: float | None,
                  log_level: str | None = None, grace_s: float = GRACE_S,
                  token: str | None = None) -> dict[str, Any]:
    """The Dask task of one run: fly it in a worker-local temporary folder (:func:`run_in_child`)
    and return ``{"result": record, "folder": tar bytes, "worker": address}``.

    Idempotent: it writes nothing outside its own temporary folder, which it removes.
    """
    tmp = Path(tempfile.mkdtemp(prefix="yak54-run-"))
    try:
        run_dir = tmp / _RUN_DIR
        out = run_in_child(run_fn, scenario, overrides, str(run_dir), options, run_timeout_s,
                           log_level, grace_s, token)
        blob = pack_folder(run_dir)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    try:
        from distributed import get_worker
        where = get_worker().address
    except (ImportError, ValueError):
        where = f"pid {os.getpid()}"
    return {"result": out, "folder": blob, "worker": where}


# ----------------------------------------------------------------------------- the client
def _client(scheduler: str | None, cluster: str | None, workers: int):
    """A connected ``distributed.Client`` and the cluster started here (or None)."""
    from distributed import Client
    if cluster is not None:
        from distributed import LocalCluster
        # the cluster's processes (and its event-loop thread, which starts them) are made
        # with Ctrl-C blocked: the terminal's Ctrl-C reaches the whole process group, and
        # each nanny and worker printed its KeyboardInterrupt traceback, the workers died,
        # and the stop took 15 s; the sweep (this thread) still takes it at once
        with stops.blocked((signal.SIGINT,)):
            made = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                dashboard_address=None,
                                silence_logs=logging.getLogger("distributed").level)
        try:
            return Client(made), made
        except BaseException:
            made.close()
            raise
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT_S), None
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"--scheduler {scheduler}: cannot reach the Dask scheduler within "
                         f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: {exc})") from exc


def _need_dask() -> None:
    """ValueError naming the extra to install when Dask distributed is not importable."""
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        raise ValueError("--scheduler / --cluster need Dask: pip install "
                         "'yak54-smc-harness[dask]' (dask[distributed])") from exc


def probe_scheduler(address: str) -> None:
    """Connect to the scheduler at ``address`` and disconnect: ValueError naming
    ``--scheduler`` if it cannot be reached within :data:`CONNECT_TIMEOUT_S`. A sweep calls
    it before it writes anything, so that a wrong address leaves no sweep folder behind."""
    check_scheduler_address(address)
    _need_dask()
    dask_log = logging.getLogger("distributed")
    level = dask_log.level
    dask_log.setLevel(max(logging.WARNING, logging.getLogger().getEffectiveLevel()))
    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            client, _ = _client(address, None, 1)
            client.close()
        except BaseException as exc:     # noqa: BLE001 - said below, on the caller's thread
            box["error"] = exc
        box["done"] = True
    # Dask's own timeout covers the TCP connect, not its handshake: a port that accepts and
    # never answers (an HTTP server: the dashboard's 8787 for the scheduler's 8786) held
    # the sweep for ever, and one that answers with other bytes was a numpy MemoryError
    # traceback from Dask's frame reader; both are "not a Dask scheduler", one line, exit 2
    worker = threading.Thread(target=connect, name="dask-scheduler-probe", daemon=True)
    try:
        worker.start()
        worker.join(CONNECT_TIMEOUT_S + PROBE_GRACE_S)
    finally:
        dask_log.setLevel(level)
    exc = box.get("error")
    if not box.get("done"):
        raise ValueError(f"--scheduler {address}: something listens there but no Dask "
                         f"scheduler answered within {CONNECT_TIMEOUT_S + PROBE_GRACE_S:g} s "
                         "(is it the dashboard's port, 8787, instead of the scheduler's?)")
    if isinstance(exc, (ValueError, KeyboardInterrupt, SystemExit)):
        raise exc                        # (ValueError: _client's own "cannot reach")
    if exc is not None:
        raise ValueError(f"--scheduler {address}: not a Dask scheduler, or one that could not "
                         f"be spoken to ({type(exc).__name__}: {str(exc)[:120]})") from None


class _WorkerWatch(threading.Thread):
    """Watches a cluster's workers while a sweep waits for its runs.

    With no worker, Dask holds the tasks until one joins, and the sweep used to wait without
    a word. This says so at once and every :data:`NO_WORKER_WARN_EVERY_S`, and after
    ``limit_s`` with none cancels the runs not finished: the sweep then stops as on a lost
    scheduler (what finished kept, the rest ``not run``, resumable), with :attr:`gave_up`
    set so the stop names its cause.
    """

    def __init__(self, client, address: str, pending: Callable[[], list],
                 limit_s: float | None) -> None:
        super().__init__(name="dask-worker-watch", daemon=True)
        self.client, self.address, self.pending, self.limit_s = client, address, pending, limit_s
        self.gave_up = False
        self._end = threading.Event()

    def stop(self) -> None:
        self._end.set()
        self.join(timeout=WORKER_POLL_S + 5.0)

    def run(self) -> None:
        since: float | None = None
        said = -math.inf
        while not self._end.wait(WORKER_POLL_S):
            try:
                n = len(self.client.nthreads())
            except Exception:   # noqa: BLE001 - a lost scheduler is the sweep's to say
                continue
            now = time.monotonic()
            if n:
                if since is not None:
                    log.warning("the Dask cluster has %d worker(s) again", n)
                since = None
                continue
            since = now if since is None else since
            left = len(self.pending())
            if now - said >= NO_WORKER_WARN_EVERY_S:
                said = now
                tail = (f"; the sweep stops in {self.limit_s - (now - since):.0f} s without "
                        "one" if self.limit_s is not None else "")
                log.warning("the Dask cluster at %s has no worker: %d run(s) wait for one "
                            "(start workers with: dask worker %s; Ctrl-C stops the sweep, "
                            "--resume continues)%s", self.address, left, self.address, tail)
            if self.limit_s is not None and now - since >= self.limit_s:
                self.gave_up = True
                try:
                    self.client.cancel(self.pending())
                except Exception as exc:   # noqa: BLE001
                    log.warning("could not cancel the waiting runs: %s", exc)
                return


#: The address schemes a scheduler is reached by from here (Dask's tcp and tls).
SCHEDULER_SCHEMES = ("tcp", "tls")


def check_scheduler_address(address: str) -> str:
    """``address`` if it is a scheduler address (``[tcp|tls://]HOST:PORT``, port 1-65535),
    else ValueError naming ``--scheduler`` and what was expected."""
    from distributed.comm.addressing import parse_address, parse_host_port
    expected = (f"--scheduler {address!r}: expected a Dask scheduler address "
                f"[tcp://|tls://]HOST:PORT, e.g. tcp://127.0.0.1:8786")
    try:
        scheme, loc = parse_address(address)
        if scheme not in SCHEDULER_SCHEMES:
            raise ValueError(f"scheme {scheme!r} is not one of {list(SCHEDULER_SCHEMES)}")
        host, port = parse_host_port(loc)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{expected} ({exc})") from None
    if not host or not 1 <= int(port) <= 65535:
        raise ValueError(f"{expected} (host {host!r}, port {port}: a port is 1-65535)")
    return address


def execute(jobs: Sequence[tuple], *, workers: int = 1, start_method: str = "spawn",
            run_timeout_s: float | None = None, run_fn: Callable[..., dict] = fly_run,
            on_done: Callable[[int, dict], None] | None = None,
            grace_s: float = GRACE_S, scheduler: str | None = None,
            cluster: str | None = None, retries: int = DEFAULT_RETRIES,
            worker_wait_s: float | None = WORKER_WAIT_S) -> list[dict]:
    """Run jobs ``(scenario, overrides, out_dir[, options])`` on a Dask cluster.

    The interface of :func:`harness.batch.executor.execute`, plus where to run.

    Parameters
    ----------
    jobs, run_timeout_s, run_fn, on_done, grace_s
        As the local executor's; ``out_dir`` is on the client, which alone writes it.
        A timed-out run gets SIGTERM, ``grace_s`` to write its files, then SIGKILL.
    workers : int
        Worker processes of the cluster started here (``cluster="local"``); a scheduler's
        workers are its own.
    start_method : str
        Unused (the Dask workers' children are started with :mod:`subprocess`); accepted so
        that callers pass the same arguments to either executor.
    scheduler : str, optional
        Address of a running scheduler, e.g. ``tcp://10.0.0.5:8786``.
    cluster : {"local"}, optional
        Start a ``distributed.LocalCluster`` of ``workers`` processes, one thread each.
    retries : int
        Dask's ``retries=`` of each task (a task that raised; the tasks of a lost worker are
        rescheduled by Dask in any case).
    worker_wait_s : float or None
        How long the cluster may have no worker at all before the sweep stops, s (None:
        without end). Meanwhile a warning says so every minute; the stop is
        :class:`~harness.batch.executor.Stopped`, as on a lost scheduler.

    Returns the records in job order, each with ``dask_worker`` (where it ran). A task that
    Dask gave up on (it lost more workers than ``distributed.scheduler.allowed-failures``)
    is recorded ``crashed``. Runs whose worker was lost and that ran again elsewhere are
    logged as a warning.

    On KeyboardInterrupt or :class:`~harness.batch.executor.StopRequested` in the caller, as
    the local executor: no more runs begin, the runs in flight get SIGTERM (their folders
    come back with what they wrote, ``interrupted``), ``grace_s`` to finish, and
    :class:`~harness.batch.executor.Stopped` is raised with the finished records.
    """
    if grace_s < 0:
        raise ValueError(f"grace_s: expected a time >= 0 s, got {grace_s!r}")
    if (scheduler is None) == (cluster is None):
        raise ValueError("Dask executor: give exactly one of a scheduler address or "
                         f"cluster='local' (got scheduler={scheduler!r}, cluster={cluster!r})")
    if cluster is not None and cluster not in CLUSTERS:
        raise ValueError(f"--cluster: expected one of {CLUSTERS}, got {cluster!r}")
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    if worker_wait_s is not None and not (isinstance(worker_wait_s, (int, float))
                                          and worker_wait_s > 0):
        raise ValueError(f"--worker-wait-s: expected a time > 0 s, got {worker_wait_s!r}")
    _need_dask()
    from distributed import as_completed

    from harness.log import ENV_LEVEL
    level = os.environ.get(ENV_LEVEL)
    # Dask's own loggers say INFO about every worker and connection: from WARNING up (a lost
    # worker), or from the level asked for if lower (--log-level info)
    dask_log = logging.getLogger("distributed")
    dask_level = dask_log.level
    dask_log.setLevel(max(logging.WARNING, logging.getLogger().getEffectiveLevel()))
    lost_filter = _ConnectionLossFilter()
    client_log = logging.getLogger("distributed.client")
    client_log.addFilter(lost_filter)
    try:
        # a LocalCluster of more workers than runs starts processes that never fly
        client, made = _client(scheduler, cluster, max(1, min(workers, len(jobs))))
    except BaseException:
        dask_log.setLevel(dask_level)
        client_log.removeFilter(lost_filter)
        raise
    token = uuid.uuid4().hex[:8]
    futures: dict[Any, int] = {}
    done: dict[int, dict] = {}
    watch = _WorkerWatch(client, scheduler or client.scheduler.address,
                         lambda: [f for f, i in list(futures.items()) if i not in done],
                         worker_wait_s)
    try:
        for idx, (sc, ov, out, *opt) in enumerate(jobs):
            fut = client.submit(fly_on_worker, run_fn, sc, dict(ov),
                                dict(opt[0]) if opt else {}, run_timeout_s, level, grace_s,
                                token, key=f"{Path(out).name}-{idx}-{token}",
                                retries=retries, pure=False)
            futures[fut] = idx
        watch.start()
        try:
            for fut in as_completed(list(futures)):
                idx = futures[fut]
                res = _collect(fut, Path(jobs[idx][2]))
                done[idx] = res
                if on_done is not None:
                    on_done(idx, res)
        except (KeyboardInterrupt, StopRequested) as exc:
            with stops.ignored():   # a second stop signal must not cut the runs' last writes
                _stop_in_flight(client, token, futures, jobs, done, grace_s, on_done)
            raise Stopped([done.get(i) for i in range(len(jobs))],
                          stops.signal_name(exc)) from None
        except SchedulerLost as exc:
            # no scheduler to stop anything on: what finished is kept, the rest is 'not run'
            # (run-sweep --resume flies it on a cluster that is back), as after a Ctrl-C;
            # Dask's own tracebacks about the closed connection are then ours to say, once
            import re
            why = re.search(r"reason: ([\w-]+)", str(exc))
            if watch.gave_up:
                cause = f"no Dask worker for {worker_wait_s:g} s (--worker-wait-s)"
            else:
                cause = ("the loss of the Dask scheduler"
                         + (f" ({why.group(1)})" if why else ""))
            raise Stopped([done.get(i) for i in range(len(jobs))], cause) from None
        _log_rescheduled(client, {f.key: futures[f] for f in futures}, jobs)
    finally:
        if watch.is_alive():
            watch.stop()
        for fut in futures:
            if not fut.done():
                fut.cancel()
        client.close()
        if made is not None:
            made.close()
        dask_log.setLevel(dask_level)
        client_log.removeFilter(lost_filter)
    return [done[i] for i in range(len(jobs))]


class _ConnectionLossFilter(logging.Filter):
    """Dask's client logs the scheduler's lost connection as ERROR tracebacks (the reset,
    then each failed reconnect). The sweep says it once, in one line, and then stops as a
    Ctrl-C would (:class:`SchedulerLost`); this filter keeps the tracebacks off the
    terminal and says that the client waits for the scheduler meanwhile."""

    def __init__(self) -> None:
        super().__init__()
        self.said = False

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        text = record.getMessage().lower()
        lost = (record.levelno >= logging.ERROR and (
            isinstance(exc, OSError) or type(exc).__name__ in ("CommClosedError",
                                                                "CancelledError")
            or "reconnect" in text or "connection" in text))
        if not lost:
            return True
        if not self.said:
            self.said = True
            log.warning("the connection to the Dask scheduler was lost; the client waits "
                        "for it to come back (Ctrl-C stops the sweep, --resume continues)")
        return False


class SchedulerLost(Exception):
    """A run's task was cancelled by the cluster, not by the sweep: the scheduler's
    connection was lost (its reason, e.g. ``scheduler-connection-lost``)."""


def _cancelled(exc: BaseException) -> bool:
    """Whether ``exc`` is a task's cancellation (Dask's ``FutureCancelledError`` is a
    ``CancelledError`` in the versions that have it)."""
    import asyncio
    import concurrent.futures
    return (isinstance(exc, (asyncio.CancelledError, concurrent.futures.CancelledError))
            or type(exc).__name__ == "FutureCancelledError")


def _collect(fut, out_dir: Path) -> dict:
    """A finished task's record, its run folder written to ``out_dir``. A task the cluster
    cancelled raises :class:`SchedulerLost`: the run did not fail, it was never let finish
    (recorded 'crashed', every run of a sweep whose scheduler died could not be resumed)."""
    try:
        got = fut.result()
    except Exception as exc:   # noqa: BLE001 - recorded, the sweep goes on
        if _cancelled(exc):
            raise SchedulerLost(" ".join(str(exc).split()) or type(exc).__name__) from None
        return {"status": "crashed", "reason": (
            f"Dask gave the run up: {type(exc).__name__}: {exc}"),
            "wall_time_s": math.nan, "metrics": {}}
    if got["folder"]:
        unpack_folder(got["folder"], out_dir)
    return dict(got["result"], dask_worker=got["worker"])


def _stop_in_flight(client, token: str, futures: Mapping[Any, int], jobs: Sequence[tuple],
                    done: dict[int, dict], grace_s: float,
                    on_done: Callable[[int, dict], None] | None) -> None:
    """Stop sweep ``token`` on every worker (:func:`stop_sweep`), wait up to ``grace_s`` (and
    a few seconds for the folders to travel) for the runs in flight. A run that finished on
    its own meanwhile is recorded; an interrupted one is not, but its folder is written."""
    from distributed import wait
    try:
        client.run(stop_sweep, token)
    except Exception as exc:   # noqa: BLE001 - the runs then end on their own
        log.warning("could not stop the runs on the Dask workers: %s", exc)
    left = [f for f, i in futures.items() if i not in done]
    try:
        wait(left, timeout=grace_s + 5.0)
    except Exception:   # noqa: BLE001 - dask's TimeoutError: what is not back is not run
        pass
    for fut in left:
        if fut.status != "finished":
            continue
        idx = futures[fut]
        res = _collect(fut, Path(jobs[idx][2]))
        if res.get("status") != "interrupted":
            done[idx] = res
            if on_done is not None:
                on_done(idx, res)


def _log_rescheduled(client, keys: Mapping[str, int], jobs: Sequence[tuple]) -> None:
    """Warn about every run whose worker was lost while it held it (Dask ran it again)."""
    def lost_workers(dask_scheduler=None, keys=()):    # runs on the scheduler, by value
        tasks = dask_scheduler.tasks
        return {k: tasks[k].suspicious for k in keys if k in tasks and tasks[k].suspicious}

    try:
        lost = client.run_on_scheduler(lost_workers, keys=list(keys))
    except Exception as exc:   # noqa: BLE001 - informative only
        log.debug("could not ask the scheduler which runs were rescheduled: %s", exc)
        return
    for k, n in sorted(lost.items(), key=lambda kv: keys[kv[0]]):
        log.warning("run %s: its Dask worker was lost while holding it (%d time(s)); it ran "
                    "again on another worker", Path(jobs[keys[k]][2]).name, n)
