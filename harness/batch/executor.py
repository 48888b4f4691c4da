"""The one process executor of the project: sweeps (:mod:`harness.batch.cli`) and
``thesis-report`` (:mod:`harness.thesis.programme`) fly their runs through :func:`execute`.

Each worker process builds its own ``FGFDMExec`` (JSBSim instances cannot be pickled). The
parent hands each worker one job at a time over its own pipe, so it knows which run each
worker holds: a run that raises is recorded ``error``, one that kills its worker
``crashed`` (the exit code or signal is the reason), one over the wall-clock limit
``timeout``; the executor goes on with a fresh worker.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.log import run_log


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
    res = run_scenario(scenario, out_dir=out_dir, overrides=overrides, plots=plots)
    met = {k: v for k, v in res.metrics.items() if k != "status"}
    return {"status": res.status, "reason": res.reason, "wall_time_s": res.wall_time_s,
            "metrics": met, "figures": [Path(p).name for p in res.plots],
            "description": res.scenario.description,
            "thesis_section": res.scenario.thesis_section}


def _worker(conn, run_fn) -> None:
    """Worker process: receive (index, scenario, overrides, out_dir, options) jobs until None
    or EOF; each runs ``run_fn(scenario, overrides, out_dir, **options)``."""
    os.environ.setdefault("JSBSIM_DEBUG", "0")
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
        conn.send(("start", idx, None))     # the run's wall-clock limit counts from here
        t0 = time.perf_counter()
        stop = False
        try:
            with run_log(out_dir):           # this run's records, JSBSim's too, in run.log
                out = run_fn(scenario, overrides, out_dir, **options)
        except BaseException as exc:   # noqa: BLE001 - recorded, the sweep goes on
            where = traceback.extract_tb(exc.__traceback__)[-1:]
            at = f" [at {Path(where[0].filename).name}:{where[0].lineno}]" if where else ""
            out = {"status": "error", "reason": f"{type(exc).__name__}: {exc}{at}",
                   "wall_time_s": time.perf_counter() - t0, "metrics": {}}
            stop = isinstance(exc, (KeyboardInterrupt, SystemExit))
        conn.send(("done", idx, out))
        if stop:
            return


@dataclass
class _Slot:
    proc: Any
    conn: Any
    job: int | None = None
    started: float | None = None     # monotonic time the worker reported starting the job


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


def execute(jobs: Sequence[tuple], *, workers: int = 1,
            start_method: str = "spawn", run_timeout_s: float | None = None,
            run_fn: Callable[..., dict] = fly_run,
            on_done: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Run jobs ``(scenario, overrides, out_dir[, options])`` on ``workers`` processes.

    ``options`` (a dict, default empty) is passed to ``run_fn`` as keyword arguments (for
    :func:`fly_run`: ``plots``, ``kpi_modules``).

    The parent hands each worker one job at a time over its own pipe, so it always knows
    which job a worker holds. Each job's result is ``run_fn``'s dict, or a recorded failure:
    ``error`` (it raised), ``crashed`` (its worker died; the exit code or signal is the
    reason) or ``timeout`` (over ``run_timeout_s`` of wall time counted from when the worker
    starts the run, so a fresh worker's imports do not count; its worker is killed). A
    dead or killed worker is replaced, so the remaining jobs still run. ``run_fn`` must be
    importable by name (a module-level function) under ``spawn``.
    """
    from multiprocessing.connection import wait
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    if start_method not in mp.get_all_start_methods():
        raise ValueError(f"start method: expected one of {mp.get_all_start_methods()}, "
                         f"got {start_method!r}")
    ctx = mp.get_context(start_method)
    pending = list(range(len(jobs)))[::-1]          # pop() takes the first job
    done: dict[int, dict] = {}

    def new_slot() -> _Slot:
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(child, run_fn), daemon=True)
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

    slots: list[_Slot | None] = [new_slot() for _ in range(min(workers, len(jobs)))]
    try:
        while len(done) < len(jobs):
            for s in slots:
                if s is not None and s.job is None and pending:
                    idx = pending.pop()
                    sc, ov, out, *opt = jobs[idx]
                    s.job, s.started = idx, None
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
                try:
                    got_result = False
                    while s.conn.poll():
                        kind, idx, out = s.conn.recv()
                        if kind == "start":
                            s.started = time.monotonic()
                            continue
                        s.job = None
                        finish(idx, out)
                        got_result = True
                        break
                    if got_result:
                        if not s.proc.is_alive() or "KeyboardInterrupt" in out.get("reason", ""):
                            retire(k)
                        continue
                except (EOFError, OSError):
                    pass
                ran_s = 0.0 if s.started is None else now - s.started
                if not s.proc.is_alive():
                    s.proc.join()
                    finish(s.job, {"status": "crashed", "reason": (
                        f"worker process {_exit_text(s.proc.exitcode)} during the run"),
                        "wall_time_s": ran_s, "metrics": {}})
                    retire(k)
                elif (run_timeout_s is not None and s.started is not None
                      and now - s.started > run_timeout_s):
                    finish(s.job, {"status": "timeout", "reason": (
                        f"over the run_timeout_s = {run_timeout_s:g} s wall-clock limit; "
                        "worker killed"), "wall_time_s": now - s.started, "metrics": {}})
                    retire(k)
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
