"""The one process executor of the project: sweeps (:mod:`harness.batch.cli`) and
``thesis-report`` (:mod:`harness.thesis.programme`) fly their runs through :func:`execute`.

Each worker process builds its own ``FGFDMExec`` (JSBSim instances cannot be pickled). The
parent hands each worker one job at a time over its own pipe, so it knows which run each
worker holds: a run that raises is recorded ``error``, one that kills its worker
``crashed`` (the exit code or signal is the reason), one over the wall-clock limit
``timeout`` (SIGTERM, ``grace_s`` to write its files as ``interrupted``, then SIGKILL); the
executor goes on with a fresh worker.

The executor interface (any executor, e.g. :mod:`harness.batch.dask_executor`, takes and
gives the same):

``execute(jobs, *, workers, start_method, run_timeout_s, run_fn, on_done, grace_s) -> list``
    ``jobs[i] = (scenario, overrides, out_dir[, options])``: what ``run_fn(scenario,
    overrides, out_dir, **options)`` flies (:func:`fly_run` by default; ``overrides`` are the
    scenario loader's, ``out_dir`` the run's folder, ``options`` e.g. ``plots``,
    ``kpi_modules``). Returns one *record* per job, in job order.
*record* (a dict)
    ``status`` (the runner's ``completed``/``terminated``/``interrupted``, or ``error``,
    ``crashed``, ``timeout``), ``reason`` (str), ``wall_time_s`` (float), ``metrics`` (dict
    of KPI values, empty when the run left none); from :func:`fly_run` also ``figures``,
    ``description``, ``thesis_section``. An executor may add keys (``dask_worker``).
``on_done(i, record)``
    Called in the caller's process as each job finishes, in completion order (the sweep
    journals each record there, which is what ``run-sweep --resume`` reads).
Stopping
    A :class:`KeyboardInterrupt` or :class:`StopRequested` (see :func:`stop_on_signals`)
    in the caller stops the runs in flight the way a timeout does (SIGTERM, ``grace_s``,
    SIGKILL) and raises :class:`Stopped`, whose ``results`` hold the finished records and
    None for every job not finished.
"""
from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import os
import signal
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness import stops
from harness.config.engine import overridden_note
from harness.log import run_log


#: Default time a run has, after SIGTERM, to write its files before it is killed, s.
GRACE_S = 10.0


#: Raised in the caller's main thread by SIGTERM or SIGHUP inside :func:`stop_on_signals`
#: (Ctrl-C raises :class:`KeyboardInterrupt`); the argument is the signal's name.
StopRequested = stops.StopRequested


class Stopped(Exception):
    """:func:`execute` was stopped (Ctrl-C, SIGTERM, SIGHUP) before every job finished.

    Attributes
    ----------
    results : list of dict or None
        The record of each finished job; None for a job that had not started or was in
        flight (stopped with SIGTERM; its folder holds what it wrote, ``interrupted``).
    cause : str
        ``SIGINT``, ``SIGTERM`` or ``SIGHUP``.
    """

    def __init__(self, results: list[dict | None], cause: str):
        super().__init__(f"stopped by {cause}")
        self.results, self.cause = results, cause


@contextlib.contextmanager
def stop_on_signals() -> Iterator[Callable[[], None]]:
    """Within the block, Ctrl-C raises KeyboardInterrupt and SIGTERM and SIGHUP raise
    :class:`StopRequested` in the main thread, so :func:`execute` can stop cleanly.

    The first of them also sets all three to be ignored from then on: a second one (Ctrl-C
    pressed twice) cannot cut the stopping, the runs' last writes and the table of what
    finished. They stay ignored after the block, until the function the block yields is
    called (``run_sweep`` calls it once its files are written); without a stop the block's
    end puts the handlers back itself. Ctrl-C ignored on entry (a background job) stays
    ignored. A no-op off the main thread.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: None
        return
    old = {s: signal.getsignal(s) for s in stops.STOP_SIGNALS}
    sigs = [s for s in stops.STOP_SIGNALS
            if not (s == signal.SIGINT and old[s] is signal.SIG_IGN)]
    stopped: list[int] = []

    def _first(signum, frame):
        for s in sigs:
            signal.signal(s, signal.SIG_IGN)
        stopped.append(signum)
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise StopRequested(signal.Signals(signum).name)
    for s in sigs:
        signal.signal(s, _first)
    try:
        yield lambda: stops.restore(old)
    finally:
        if not stopped:
            stops.restore(old)


def fly_run(scenario: str, overrides: Mapping[str, Any], out_dir: str, *,
            plots: bool = False, kpi_modules: Sequence[str] = ()) -> dict[str, Any]:
    """Fly one run in this process; the default job of a worker (sweeps, ``thesis-report``).

    Parameters
    ----------
    scenario, overrides, out_dir
        What to fly and where its directory goes.
    plots : bool
        Write the run's figures.
    kpi_modules : sequence of str
        The user's KPI modules, imported first (:func:`harness.kpi.load_kpi_modules`).

    Returns ``{"status", "reason", "wall_time_s", "metrics", "figures", "description",
    "thesis_section"}``; ``metrics`` is ``metrics.json`` without its ``status``. An exception
    inside the run is the caller's to record (the worker records it as ``error``).
    """
    from harness.api import run_scenario
    from harness.kpi import load_kpi_modules
    load_kpi_modules(kpi_modules)
    res = run_scenario(scenario, out_dir=out_dir, overrides=overrides, plots=plots,
                       on_ctrl_c="return")
    met = {k: v for k, v in res.metrics.items() if k != "status"}
    return {"status": res.status, "reason": res.reason, "wall_time_s": res.wall_time_s,
            "metrics": met, "figures": [Path(p).name for p in res.plots],
            "description": res.scenario.description,
            "thesis_section": res.scenario.thesis_section}


def error_record(exc: BaseException, t0: float,
                 overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``error`` record of a run that raised: the exception and where it was raised.

    "Where" is the innermost frame of the exception's first cause: a law's own line for a
    law that raised (the harness re-raises it as a ``LawError`` from its step loop). A
    field the message names that the sweep set (``overrides``) is said to be the sweep's:
    the message names the scenario file, which does not hold that value."""
    first, seen = exc, {id(exc)}
    while first.__cause__ is not None and id(first.__cause__) not in seen:
        first = first.__cause__
        seen.add(id(first))
    where = traceback.extract_tb((first if first.__traceback__ is not None
                                  else exc).__traceback__)[-1:]
    at = f" [at {Path(where[0].filename).name}:{where[0].lineno}]" if where else ""
    at += overridden_note(str(exc), overrides, "the sweep")
    return {"status": "error", "reason": f"{type(exc).__name__}: {exc}{at}",
            "wall_time_s": time.perf_counter() - t0, "metrics": {}}


def _metrics_kept(run_dir: Path) -> dict[str, Any]:
    """The metrics of a run's ``metrics.json`` (without ``status``) as a completed run's
    record gives them (:func:`harness.sim.logs.read_metrics`: null as NaN, kinds checked);
    {} when it has none or it is damaged."""
    from harness.sim.logs import read_metrics
    try:
        met = read_metrics(run_dir)
    except (OSError, ValueError):
        return {}
    return {k: v for k, v in met.items() if k != "status"}


def run_job(run_fn, scenario, overrides, out_dir, options) -> tuple[dict, bool]:
    """Fly one job in this worker process, its records (JSBSim's too) in its ``run.log``.

    Returns ``(record, stop)``: ``run_fn``'s record, or :func:`error_record` if it raised;
    ``stop`` is True when the worker must end after it (KeyboardInterrupt, SystemExit).
    The local workers and the Dask engine's run processes both fly their jobs through here.
    """
    t0 = time.perf_counter()
    # SIGTERM (the sweep stopping the run, or its time limit) and SIGHUP (the terminal) killed
    # a worker still setting the run up, before the runner takes them: its folder was left
    # empty or with only the claim. Here they raise, and the folder is marked (below)
    previous = stops.first_stop_raises((signal.SIGTERM, signal.SIGHUP))
    try:
        with run_log(out_dir):
            try:
                return run_fn(scenario, overrides, out_dir, **options), False
            except Exception as exc:
                from harness.sim.logs import RUN_FILE
                rec = error_record(exc, t0, overrides)
                if (Path(out_dir) / RUN_FILE).exists():
                    # the whole traceback (a law's own frames too) in the run's run.log: the
                    # table's reason is one line, and a sweep has no terminal to print it on
                    logging.getLogger(__name__).error("the run stopped with an error: %s",
                                                      rec["reason"], exc_info=exc)
                else:
                    # raised before the run claimed its folder (a KPI module this worker
                    # cannot import, a scenario it cannot load): the folder says why, in
                    # its run.log, instead of being left empty
                    logging.getLogger(__name__).error("the run did not start: %s",
                                                      rec["reason"])
                raise
    except BaseException as exc:   # noqa: BLE001 - recorded, the sweep goes on
        # a stop raised inside an import or a class being built comes out wrapped
        # ("RuntimeError: Error calling __set_name__ ...", a TypeError from ssl's enums): it
        # was recorded as the run's error, which --resume never flies again
        stop = stops.in_chain(exc, (KeyboardInterrupt, StopRequested))
        if stop is None:
            rec = error_record(exc, t0, overrides)
            # the run's own metrics.json, written up to the error (a law that raised after
            # 5 s still has its engagement, its peak bank…): the table's row is that file's,
            # as a terminated run's is, not a row of NaN beside it
            rec["metrics"] = _metrics_kept(Path(out_dir))
            return rec, isinstance(exc, SystemExit)
        from harness.sim import logs
        reason = logs.mark_stopped(Path(out_dir), stops.signal_name(stop))
        return {"status": "interrupted", "reason": reason,
                "wall_time_s": time.perf_counter() - t0, "metrics": {}}, True
    finally:
        stops.restore(previous)


def _worker(conn, run_fn) -> None:
    """Worker process: receive (index, scenario, overrides, out_dir, options) jobs until None
    or EOF; each runs ``run_fn(scenario, overrides, out_dir, **options)``."""
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    # Ctrl-C reaches the whole process group: the parent alone decides, and stops a run
    # with SIGTERM (the runner then writes its files as interrupted)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    stops.unblock((signal.SIGINT,))   # started under stops.blocked: a waiting Ctrl-C drops
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)              # keep JSBSim's C++ chatter off the progress bar
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        idx, scenario, overrides, out_dir, options = job
        try:
            conn.send(("start", idx, None))     # the run's wall-clock limit counts from here
            out, stop = run_job(run_fn, scenario, overrides, out_dir, options)
            conn.send(("done", idx, out))
        except (BrokenPipeError, ConnectionError, EOFError):
            # the sweep is gone (killed): the run's files say what it flew; no one to tell,
            # and a traceback on the terminal the sweep left would be noise
            return
        if stop:
            return


@dataclass
class _Slot:
    proc: Any
    conn: Any
    job: int | None = None
    started: float | None = None     # monotonic time the worker reported starting the job
    term_at: float | None = None     # monotonic time SIGTERM was sent (timeout or stop)


def _exit_text(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        import signal
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _timeout_record(out: dict | None, limit_s: float, grace_s: float, wall_s: float,
                    how: str) -> dict:
    """A ``timeout`` record; ``out`` is what the run returned in its grace period (its
    metrics kept), None when it was killed or died without."""
    rec = {"status": "timeout", "wall_time_s": wall_s, "metrics": {}}
    if out is not None:
        rec.update({k: v for k, v in out.items() if k not in ("status", "reason")})
    rec["reason"] = (f"over the run_timeout_s = {limit_s:g} s wall-clock limit; SIGTERM, "
                     f"then {grace_s:g} s of grace: {how}")
    return rec


def execute(jobs: Sequence[tuple], *, workers: int = 1,
            start_method: str = "spawn", run_timeout_s: float | None = None,
            run_fn: Callable[..., dict] = fly_run,
            on_done: Callable[[int, dict], None] | None = None,
            grace_s: float = GRACE_S) -> list[dict]:
    """Run jobs ``(scenario, overrides, out_dir[, options])`` on ``workers`` processes.

    ``options`` (a dict, default empty) is passed to ``run_fn`` as keyword arguments (for
    :func:`fly_run`: ``plots``, ``kpi_modules``). The records are described in the module
    docstring (the executor interface).

    The parent hands each worker one job at a time over its own pipe, so it always knows
    which job a worker holds. Each job's result is ``run_fn``'s dict, or a recorded failure:
    ``error`` (it raised), ``crashed`` (its worker died; the exit code or signal is the
    reason) or ``timeout`` (over ``run_timeout_s`` of wall time counted from when the worker
    starts the run, so a fresh worker's imports do not count). A run over its limit gets
    SIGTERM and ``grace_s`` seconds to write its files (the runner records it
    ``interrupted``; its metrics are kept in the record), then SIGKILL. A dead or stopped
    worker is replaced, so the remaining jobs still run. ``run_fn`` must be importable by
    name (a module-level function) under ``spawn``.

    Raises
    ------
    Stopped
        On KeyboardInterrupt or :class:`StopRequested` in the caller: the runs in flight
        get SIGTERM, ``grace_s``, then SIGKILL; ``Stopped.results`` holds what finished.
    """
    from multiprocessing.connection import wait
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    if start_method not in mp.get_all_start_methods():
        raise ValueError(f"start method: expected one of {mp.get_all_start_methods()}, "
                         f"got {start_method!r}")
    if grace_s < 0:
        raise ValueError(f"grace_s: expected a time >= 0 s, got {grace_s!r}")
    ctx = mp.get_context(start_method)
    pending = list(range(len(jobs)))[::-1]          # pop() takes the first job
    done: dict[int, dict] = {}

    def new_slot() -> _Slot:
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(child, run_fn), daemon=True)
        # the terminal's Ctrl-C reaches the whole process group: the worker must not take it
        # in its start-up (a traceback from its imports); blocked, not ignored, so that one
        # pressed meanwhile still stops the sweep (ignored, it was dropped: the sweep ran on)
        # and held: a stop that lands inside p.start() (another thread took the signal)
        # cut the child's start-up data short ("EOFError: Ran out of input" on the
        # terminal); it is raised once the child has what it needs
        with stops.held(), stops.blocked((signal.SIGINT,)):
            p.start()
        child.close()
        return _Slot(p, parent)

    def finish(idx: int, out: dict) -> None:
        done[idx] = out
        if on_done is not None:
            on_done(idx, out)

    def retire(k: int) -> None:
        s = slots[k]
        s.conn.close()
        if s.proc.is_alive():
            s.proc.kill()
        s.proc.join()
        slots[k] = new_slot() if pending else None

    def receive(s: _Slot) -> dict | None:
        """The finished job's record from the slot's pipe, or None (noting a start)."""
        try:
            while s.conn.poll():
                kind, _, out = s.conn.recv()
                if kind == "start":
                    s.started = time.monotonic()
                    continue
                return out
        except (EOFError, OSError):
            pass
        return None

    def terminate(s: _Slot) -> None:
        s.term_at = time.monotonic()
        try:
            s.proc.terminate()          # SIGTERM: the runner writes its files, interrupted
        except OSError:
            pass

    slots: list[_Slot | None] = [new_slot() for _ in range(min(workers, len(jobs)))]
    try:
        while len(done) < len(jobs):
            for s in slots:
                if s is not None and s.job is None and pending:
                    idx = pending.pop()
                    sc, ov, out, *opt = jobs[idx]
                    s.job, s.started, s.term_at = idx, None, None
                    try:
                        s.conn.send((idx, sc, dict(ov), str(out), dict(opt[0]) if opt else {}))
                    except OSError:       # worker already gone: the loop below records it
                        pass
            busy = [s for s in slots if s is not None and s.job is not None]
            if not busy:
                break
            wait([s.conn for s in busy] + [s.proc.sentinel for s in busy], timeout=0.5)
            now = time.monotonic()
            for k, s in enumerate(slots):
                if s is None or s.job is None:
                    continue
                ran_s = 0.0 if s.started is None else now - s.started
                out = receive(s)
                if out is not None:
                    idx, s.job = s.job, None
                    if s.term_at is not None:       # a timed-out run that wrote its files
                        finish(idx, _timeout_record(out, run_timeout_s, grace_s, ran_s,
                                                    "the run wrote its files "
                                                    f"({out.get('status')})"))
                        retire(k)
                        continue
                    finish(idx, out)
                    if not s.proc.is_alive() or "KeyboardInterrupt" in out.get("reason", ""):
                        retire(k)
                    continue
                if not s.proc.is_alive():
                    s.proc.join()
                    if s.term_at is not None:
                        finish(s.job, _timeout_record(None, run_timeout_s, grace_s, ran_s,
                                                      "the worker ended "
                                                      f"({_exit_text(s.proc.exitcode)}) "
                                                      "before the run wrote its files"))
                    else:
                        finish(s.job, {"status": "crashed", "reason": (
                            f"worker process {_exit_text(s.proc.exitcode)} during the run"),
                            "wall_time_s": ran_s, "metrics": {}})
                    retire(k)
                elif s.term_at is not None:
                    if now - s.term_at > grace_s:
                        finish(s.job, _timeout_record(None, run_timeout_s, grace_s, ran_s,
                                                      "still running, worker killed"))
                        retire(k)
                elif (run_timeout_s is not None and s.started is not None
                      and now - s.started > run_timeout_s):
                    terminate(s)
    except (KeyboardInterrupt, StopRequested) as exc:
        with stops.ignored():      # a second stop signal must not cut the runs' last writes
            _stop_in_flight(slots, grace_s, receive, finish)
        raise Stopped([done.get(i) for i in range(len(jobs))], stops.signal_name(exc)) \
            from None
    finally:
        for s in slots:
            if s is None:
                continue
            try:
                s.conn.send(None)
            except OSError:
                pass
        for s in slots:
            if s is None:
                continue
            s.proc.join(timeout=5)
            if s.proc.is_alive():
                s.proc.kill()
                s.proc.join()
            s.conn.close()
    return [done[i] for i in range(len(jobs))]


def _stop_in_flight(slots: Sequence[_Slot | None], grace_s: float,
                    receive: Callable[[_Slot], dict | None],
                    finish: Callable[[int, dict], None]) -> None:
    """SIGTERM every worker holding a run, wait up to ``grace_s`` for them to write their
    files, then SIGKILL. A run that finished on its own meanwhile (not ``interrupted``) is
    recorded; one the SIGTERM interrupted is not (it has not run to its end)."""
    busy = [s for s in slots if s is not None and s.job is not None]
    for s in busy:
        try:
            s.proc.terminate()
        except OSError:
            pass
    deadline = time.monotonic() + grace_s
    while busy and time.monotonic() < deadline:
        for s in list(busy):
            out = receive(s)
            if out is not None:
                if out.get("status") != "interrupted":
                    finish(s.job, out)
                s.job = None
                busy.remove(s)
            elif not s.proc.is_alive():
                s.job = None
                busy.remove(s)
        time.sleep(0.05)
    for s in slots:
        if s is not None and s.proc.is_alive():
            s.proc.kill()
