"""``run-sweep``: fly every run of a sweep file in parallel, table the metrics, check the gates.

    run-sweep SWEEP_FILE [--workers N] [--out DIR] [--start-method spawn|fork]
              [--scheduler tcp://HOST:8786 | --cluster local]

:func:`run_sweep` flies the runs through the executor (:mod:`harness.batch.executor`) and
writes ``DIR/metrics.parquet`` (:mod:`harness.batch.table`), ``DIR/runs/<run_id>/`` (each
run's own directory), ``DIR/sweep.json`` (the expanded plan) and ``DIR/gates.json`` (every gate
failure and every probabilistic verdict, :mod:`harness.batch.gates`), ``DIR/results.jsonl``
(each run's record as it finishes, :mod:`harness.batch.journal`) and ``DIR/report.html``
(:mod:`harness.batch.report`).

Ctrl-C, SIGTERM or SIGHUP stops the sweep: the runs in flight get SIGTERM and the sweep's
``run_grace_s`` to write their files, the table and gates.json of what finished are written
(the rest ``not run``) and ``run-sweep`` exits 130 with one line. ``run-sweep --resume DIR``
flies only the runs without a record and writes the table an uninterrupted sweep would have.
"""
from __future__ import annotations

import argparse
import contextlib
import inspect
import json
import math
import multiprocessing as mp
import os
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from harness import stops
from harness.config.engine import path_argument

from . import journal
from .executor import StopRequested, Stopped, execute, fly_run, stop_on_signals
from .gates import GateFailure, GateVerdict, evaluate_gates, evaluate_probabilistic
from .schema import Sweep, load_sweep
from .report import REPORT_FILE
from .table import GATES_FILE, METRICS_FILE, PLAN_FILE, metrics_table


#: Most local worker processes per core (``--workers``, and ``--cluster local``'s workers).
MAX_WORKERS_PER_CPU = 4
#: Run statuses that are not a flight's outcome but the harness's failure to give one (a
#: run that raised, a worker that died, a flight past its time limit): a sweep with any of
#: them fails, gates or no gates. ``terminated`` (the flight ended early: ground, envelope)
#: is an outcome and judged by the gates.
FAILED_RUN_STATUSES = ("error", "crashed", "timeout")


def failed_runs(table) -> list[str]:
    """Run ids of the table that gave no result: the harness, not the flight, failed
    (status ``error``, ``crashed`` or ``timeout``; :data:`FAILED_RUN_STATUSES`)."""
    return table.loc[table["status"].isin(FAILED_RUN_STATUSES), "run_id"].tolist()


@dataclass
class SweepResult:
    """What :func:`run_sweep` returns.

    Attributes
    ----------
    out_dir : Path
    table : DataFrame
        ``metrics.parquet``.
    failures : list of GateFailure
    wall_time_s : float
        Wall time of the flying, s; of a resumed sweep, its flights' together (as
        ``gates.json`` records it).
    verdicts : list of GateVerdict
        One per probabilistic gate (estimate, bound, n, verdict).
    stopped : str or None
        The signal that stopped the sweep (``SIGINT``, ``SIGTERM``, ``SIGHUP``); None when
        every run has a record.
    sweep : Sweep
    """

    out_dir: Path
    table: Any
    failures: list[GateFailure]
    wall_time_s: float
    verdicts: list[GateVerdict] = field(default_factory=list)
    stopped: str | None = None
    sweep: Sweep | None = None

    @property
    def failed_runs(self) -> list[str]:
        """Run ids that gave no result (:func:`failed_runs`)."""
        return [] if self.table is None else failed_runs(self.table)

    @property
    def passed(self) -> bool:
        """True when no gate failed, every probabilistic gate passed, nothing is missing and
        every run gave a result (a sweep without gates whose runs all failed passed)."""
        return (not self.failures and all(v.passed for v in self.verdicts)
                and self.stopped is None and not self.failed_runs)


def default_out_dir(sweep: Sweep) -> Path:
    """``runs/sweep-<name>-<YYYYmmdd-HHMMSS>[-N]`` under the working directory."""
    base = Path("runs") / f"sweep-{sweep.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    p, n = base, 1
    while p.exists():
        n += 1
        p = base.with_name(f"{base.name}-{n}")
    return p


def _completed_run(d: Path) -> bool:
    """Whether ``d`` holds a run whose run.json says it completed."""
    try:
        from harness.sim.logs import RUN_FILE
        return json.loads((d / RUN_FILE).read_text()).get("status") == "completed"
    except (OSError, ValueError, AttributeError):
        return False


def _holds_a_sweep(out: Path) -> bool:
    return any((out / f).exists() for f in (METRICS_FILE, PLAN_FILE, journal.JOURNAL_FILE,
                                             GATES_FILE, REPORT_FILE))


def _holds_a_sweep_error(out: Path) -> ValueError:
    if not any((out / f).exists() for f in (METRICS_FILE, PLAN_FILE, journal.JOURNAL_FILE)):
        # a user's gates.json or report.html: it was overwritten without a word
        f = next(f for f in (GATES_FILE, REPORT_FILE) if (out / f).exists())
        return ValueError(f"--out {out}: already holds {f}, a file a sweep writes; choose a "
                          "new directory (nothing is overwritten)")
    return ValueError(f"--out {out}: already holds a sweep; choose a new directory (sweeps "
                      "are never overwritten; run-sweep --resume DIR finishes a stopped one)")


def run_sweep(sweep: Sweep | str | Path, *, out_dir: str | Path | None = None,
              workers: int | None = None, start_method: str = "spawn",
              progress: bool = True, resume: bool = False, report: bool = True,
              run_fn: Callable[..., dict] = fly_run,
              scheduler: str | None = None, cluster: str | None = None,
              worker_wait_s: float | None = None) -> SweepResult:
    """Fly every run of a sweep and evaluate its gates.

    Parameters
    ----------
    sweep : Sweep or path
        A loaded sweep or a sweep file name/path.
    out_dir : path, optional
        Directory to write (must not already hold a sweep). Default :func:`default_out_dir`.
    workers : int, optional
        Worker processes; default: the machine's CPU count.
    start_method : {"spawn", "fork", "forkserver"}
        :mod:`multiprocessing` start method of the workers.
    progress : bool
        Show a tqdm progress bar (on stderr).
    run_fn : callable
        ``(scenario, overrides, out_dir, **options) -> dict``; :func:`fly_run` unless testing
        the sweep machinery itself.
    resume : bool
        ``out_dir`` is an earlier, stopped sweep: fly only its runs without a record (the
        sweep is rebuilt from its ``sweep.json``; ``sweep`` may be None).
    report : bool
        Write ``report.html`` (:mod:`harness.batch.report`).
    scheduler, cluster : str, optional
        Fly on a Dask cluster instead (:mod:`harness.batch.dask_executor`): a running
        scheduler's address (``tcp://HOST:8786``), or ``cluster="local"`` to start a
        ``LocalCluster`` of ``workers`` processes. A scheduler is reached once before anything
        is written (a wrong address leaves no sweep folder).
    worker_wait_s : float, optional
        On a Dask cluster, how long it may have no worker before the sweep stops (resumable),
        s; default :data:`~harness.batch.dask_executor.WORKER_WAIT_S`.
    """
    out_dir = path_argument("run_sweep: out_dir", out_dir, optional=True)
    with contextlib.ExitStack() as held:      # the sweep folder's lock, while it flies
        return _run_sweep(sweep, held, out_dir=out_dir, workers=workers,
                          start_method=start_method, progress=progress, resume=resume,
                          report=report, run_fn=run_fn, scheduler=scheduler, cluster=cluster,
                          worker_wait_s=worker_wait_s)


def _run_sweep(sweep, held: contextlib.ExitStack, *, out_dir, workers, start_method, progress,
               resume, report, run_fn, scheduler, cluster, worker_wait_s) -> SweepResult:
    """:func:`run_sweep`, its folder locked in ``held`` (:func:`journal.sweep_lock`) before
    anything in it is read for a resume or checked for a new sweep."""
    if scheduler is not None:       # unreachable: said before a folder or plan is written
        from .dask_executor import probe_scheduler
        probe_scheduler(scheduler)
    old_plan: dict | None = None
    if resume:
        if out_dir is None:
            raise ValueError("--resume: expected the folder of an earlier sweep")
        out = Path(out_dir)
        # a folder that is no sweep, a damaged plan or journal: said before the lock,
        # the folder untouched; then read again, locked (a resume that ended meanwhile
        # added its records and its note); the runs are the plan's either way
        sw, runs, _ = journal.load_plan(out, PLAN_FILE)
        journal.read(out)
        held.enter_context(journal.sweep_lock(out))
        old_plan = journal.read_plan(out, PLAN_FILE)
        records = journal.read(out)
        finished_unrecorded = []
        for r in runs:                    # a stopped run's folder: kept aside, flown again
            if r.run_id not in records:
                if _completed_run(out / "runs" / r.run_id):
                    finished_unrecorded.append(r.run_id)
                journal.set_aside(out, r.run_id)
        if finished_unrecorded:           # a journal damaged or deleted by hand: said
            print(f"run-sweep: {len(finished_unrecorded)} run(s) had completed but have no "
                  f"line in {journal.JOURNAL_FILE} (e.g. {finished_unrecorded[0]}): flown "
                  f"again; their folders are kept in {out / journal.INTERRUPTED_DIR}",
                  file=sys.stderr)
    else:
        sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
        out = Path(out_dir) if out_dir is not None else default_out_dir(sw)
        if _holds_a_sweep(out):
            raise _holds_a_sweep_error(out)
        try:
            (out / "runs").mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            from harness.sim.logs import describe_os_error
            raise ValueError(f"--out {out}: expected a folder that can be written "
                             f"({describe_os_error(exc)})") from None
        held.enter_context(journal.sweep_lock(out))
        if _holds_a_sweep(out):           # again, locked: two sweeps given one --out at once
            raise _holds_a_sweep_error(out)
        runs = sw.runs()
        records = {}
    n = workers if workers is not None else (os.cpu_count() or 1)
    plan = {"sweep": sw.name, "description": sw.description, "source": sw.source,
            "workers": n, "start_method": start_method, "run_timeout_s": sw.run_timeout_s,
            "kpi_modules": list(sw.kpi_modules),
            "gates": [asdict(g) for g in sw.gates], "runs": [r.to_json() for r in runs]}
    from harness.sim import logs
    plan["code_commit"] = logs.git_commit()
    plan["dask"] = {"scheduler": scheduler, "cluster": cluster} if scheduler or cluster else None
    plan["run_grace_s"] = sw.run_grace_s
    plan["sweep_table"] = sw.raw           # what --resume rebuilds the sweep from
    if old_plan is not None:               # resumed: the first plan stays, with a note
        plan = dict(old_plan, resumed=[*old_plan.get("resumed", []), {
            "at": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "workers": n,
            "code_commit": plan["code_commit"],
            "runs_left": sum(r.run_id not in records for r in runs)}])
    logs.write_json(out / PLAN_FILE, plan)
    opts = {"kpi_modules": list(sw.kpi_modules)} if sw.kpi_modules else {}
    todo = [r for r in runs if r.run_id not in records]
    jobs = [(r.scenario, r.scenario_overrides, str(out / "runs" / r.run_id), opts)
            for r in todo]
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(jobs), desc=f"sweep {sw.name}", unit="run", file=sys.stderr)
    bad = {"n": 0}

    def on_done(i: int, res: dict) -> None:
        journal.append(out, todo[i].run_id, res)
        if res.get("status") != "completed":
            bad["n"] += 1
        if bar is not None:
            bar.set_postfix_str(f"not completed: {bad['n']}", refresh=False)
            bar.update(1)

    # a resumed sweep's wall time is its flights' together (a resume of a finished sweep
    # wrote its own ~0 s over the whole sweep's)
    earlier_s = _earlier_wall_s(out) if resume else 0.0
    if resume and not jobs:
        print(f"run-sweep: every run of {out} has a record: nothing to fly; the table and "
              "gates are evaluated again", file=sys.stderr)
    t0 = time.perf_counter()
    stopped: Stopped | None = None
    # SIGTERM/SIGHUP stop it as Ctrl-C does; after the first, the others are ignored until
    # the table is written (a second Ctrl-C cut the table and said that no run had flown)
    with stop_on_signals() as restore_signals:
        try:
            if jobs:
                _call(_engine(scheduler, cluster, worker_wait_s), jobs, workers=n,
                      start_method=start_method, run_timeout_s=sw.run_timeout_s, run_fn=run_fn,
                      on_done=on_done, grace_s=sw.run_grace_s)
        except Stopped as exc:
            stopped = exc
        except (KeyboardInterrupt, StopRequested) as exc:
            # after the executor returned, every run recorded (closing the bar, leaving it):
            # the stop keeps its word, and the table of what finished is still written (it
            # was lost, and the command said that no run had flown)
            stopped = Stopped([], stops.signal_name(exc))
        finally:
            if bar is not None:
                bar.close()
    wall = earlier_s + (time.perf_counter() - t0)
    try:
        with stops.ignored():
            return _finish(sw, runs, out, wall, None if stopped is None else stopped.cause,
                           report)
    finally:
        restore_signals()


def _earlier_wall_s(out: Path) -> float:
    """The wall time an earlier flight of the sweep in ``out`` recorded in its gates.json, s
    (0 without a readable one: a sweep killed before its table)."""
    try:
        v = json.loads((out / GATES_FILE).read_text()).get("wall_time_s")
    except (OSError, ValueError, AttributeError):
        return 0.0
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 else 0.0


def _call(fn: Callable[..., list[dict]], *args: Any, **kwargs: Any) -> list[dict]:
    """Call an executor with the keyword arguments it takes (``grace_s`` is the local
    executor's; every executor takes the rest of the interface)."""
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        params = {}
    if not any(p.kind is p.VAR_KEYWORD for p in params.values()):
        kwargs = {k: v for k, v in kwargs.items() if k in params or k != "grace_s"}
    return fn(*args, **kwargs)


def _finish(sw: Sweep, runs: list, out: Path, wall: float, stopped: str | None,
            report: bool) -> SweepResult:
    """Table every run from the journal (``not run`` where none), evaluate the gates and
    write metrics.parquet, gates.json and report.html."""
    from harness.sim import logs
    records = journal.read(out)
    in_flight = {r.run_id for r in runs
                 if r.run_id not in records and (out / "runs" / r.run_id).exists()}
    results = journal.results_in_order(runs, records, in_flight, stopped or "")
    table, ov_keys = metrics_table(runs, results, out)
    table.to_parquet(out / METRICS_FILE, index=False)
    failures = evaluate_gates(table, sw.gates, ov_keys)
    if sw.thesis_targets:
        from .thesis_gate import evaluate_thesis_targets
        failures += evaluate_thesis_targets(table)
    verdicts = evaluate_probabilistic(table, sw.gates)
    missing = int((table["status"] == journal.NOT_RUN).sum())
    failed = failed_runs(table)
    logs.write_json(out / GATES_FILE, {
        "passed": (not failures and all(v.passed for v in verdicts) and not missing
                   and not failed),
        "complete": not missing, "stopped_by": stopped, "not_run": missing,
        "failed_runs": failed,
        "wall_time_s": wall, "runs": len(runs),
        "failures": [asdict(f) | {"overrides": dict(f.overrides)} for f in failures],
        "probabilistic": [v.to_json() for v in verdicts]})
    res = SweepResult(out, table, failures, wall, verdicts, stopped, sw)
    if report:
        from .report import write_report
        write_report(out, sw, table, verdicts)
    return res


def _engine(scheduler: str | None, cluster: str | None,
            worker_wait_s: float | None = None) -> Callable[..., list[dict]]:
    """The local process executor, or the Dask one bound to its scheduler or cluster."""
    if scheduler is None and cluster is None:
        return execute
    from functools import partial

    from .dask_executor import WORKER_WAIT_S
    from .dask_executor import execute as dask_execute
    return partial(dask_execute, scheduler=scheduler, cluster=cluster,
                   worker_wait_s=WORKER_WAIT_S if worker_wait_s is None else worker_wait_s)


def _positive_s(text: str) -> float:
    """An argparse type: a finite time > 0 s."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a time in seconds > 0, got {text!r}")
    return v


def _parser() -> argparse.ArgumentParser:
    from harness import log
    p = argparse.ArgumentParser(prog="run-sweep", description=(
        "Fly a sweep of scenarios in parallel; write DIR/metrics.parquet (one row per run), "
        "DIR/runs/<run>/ and DIR/gates.json; exit 1 when a KPI gate fails."))
    p.add_argument("sweep", nargs="?",
                   help="sweep file, or a name in scenarios/sweeps/ (e.g. ci)")
    p.add_argument("--resume", metavar="DIR", type=log.folder_option, help="finish a stopped sweep: fly only the runs "
                   "of DIR without a record (the sweep is read from DIR/sweep.json)")
    p.add_argument("--no-report", action="store_true", help="no DIR/report.html")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: the number of CPUs)")
    p.add_argument("--out", metavar="DIR", type=log.folder_option, help="output directory (default: a new "
                   "runs/sweep-<name>-<YYYYmmdd-HHMMSS>)")
    p.add_argument("--start-method", default="spawn", choices=mp.get_all_start_methods(),
                   help="multiprocessing start method of the workers (default: spawn)")
    dask = p.add_mutually_exclusive_group()
    dask.add_argument("--scheduler", metavar="ADDRESS", help="fly on a Dask distributed "
                      "cluster: its scheduler's address, e.g. tcp://HOST:8786 (docs/sweeps.md)")
    dask.add_argument("--cluster", choices=["local"], help="start a Dask LocalCluster of "
                      "--workers processes and fly on it")
    p.add_argument("--worker-wait-s", metavar="SECONDS", type=_positive_s, default=None,
                   help="on a Dask cluster: how long it may have no worker before the sweep "
                   "stops, keeping what finished (--resume flies the rest); meanwhile a "
                   "warning says so every minute (default: 600)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    log.add_log_level_option(p)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``run-sweep``.

    Returns 0 when every gate passed, 1 when any failed (each failure printed: run, KPI,
    value, gate; each probabilistic gate's line is printed either way), 2 on bad input, 130
    when stopped by Ctrl-C, SIGTERM or SIGHUP (one line; the table of what finished is
    written).
    """
    _DONE.clear()
    try:
        code = _main(argv)
    except (KeyboardInterrupt, StopRequested) as exc:   # outside the runs' own handling
        name = stops.signal_name(exc)
        if _DONE:       # it said "before any run was flown" after every file was written
            print(f"run-sweep: stopped by {name} after the sweep's files were written "
                  f"({_DONE[0].out_dir})", file=sys.stderr)
        else:
            print(f"run-sweep: stopped by {name} before any run was flown", file=sys.stderr)
        code = 130
    if argv is None:
        # the command: everything is written, and a stop during the interpreter's tear-down
        # (pandas and pyarrow loaded: 0.1-0.3 s) would only turn the exit code into -SIGINT
        stops.ignore_from_now()
    return code


def _main(argv: list[str] | None) -> int:
    args = _parser().parse_args(argv)
    from harness import log
    log.configure(args.log_level)
    if args.workers is not None and args.workers < 1:
        print(f"run-sweep: error: --workers: expected an integer >= 1, got {args.workers}",
              file=sys.stderr)
        return 2
    most = MAX_WORKERS_PER_CPU * (os.cpu_count() or 1)
    if args.workers is not None and args.workers > most and args.scheduler is None:
        # each local worker is a process of ~160 MB flying on a core: 1000 on 2 cores kept
        # starting processes for minutes and filled the terminal with their tracebacks
        print(f"run-sweep: error: --workers {args.workers}: expected at most {most} "
              f"({MAX_WORKERS_PER_CPU} per core of this machine's {os.cpu_count() or 1}) for "
              "processes started here; a larger cluster is --scheduler tcp://HOST:PORT",
              file=sys.stderr)
        return 2
    if (args.sweep is None) == (args.resume is None):
        print("run-sweep: error: expected a sweep file, or --resume DIR (not both)",
              file=sys.stderr)
        return 2
    if args.resume is not None and args.out is not None:
        print("run-sweep: error: --out: --resume writes into DIR itself", file=sys.stderr)
        return 2
    if args.scheduler is not None:
        from .dask_executor import check_scheduler_address
        try:         # before anything loads or flies
            check_scheduler_address(args.scheduler)
        except ValueError as exc:
            print(f"run-sweep: error: {exc}", file=sys.stderr)
            return 2
    try:
        if args.resume is not None:
            res = run_sweep(None, out_dir=args.resume, workers=args.workers,
                            start_method=args.start_method, progress=not args.no_progress,
                            resume=True, report=not args.no_report,
                            scheduler=args.scheduler, cluster=args.cluster,
                            worker_wait_s=args.worker_wait_s)
            return _summary(res)
        sw = load_sweep(args.sweep)
        res = run_sweep(sw, out_dir=args.out, report=not args.no_report, workers=args.workers,
                        start_method=args.start_method, progress=not args.no_progress,
                        scheduler=args.scheduler, cluster=args.cluster,
                        worker_wait_s=args.worker_wait_s)
    except ValueError as exc:
        print(f"run-sweep: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"run-sweep: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    return _summary(res)


#: The sweep whose files are written (its result), once :func:`run_sweep` has returned: what
#: :func:`main` says of a stop after it.
_DONE: list = []


def _summary(res: SweepResult) -> int:
    """:func:`_print_summary` with the stop signals ignored: the files are written, so a
    stop now would only cut the summary (and leave by a KeyboardInterrupt)."""
    _DONE.append(res)
    with stops.ignored():
        return _print_summary(res)


def _print_summary(res: SweepResult) -> int:
    """Print the sweep's summary; the exit code (0 passed, 1 a gate failed, 130 stopped)."""
    sw, t = res.sweep, res.table
    if res.stopped is not None:
        done = int((t["status"] != journal.NOT_RUN).sum())
        print(f"run-sweep: stopped by {res.stopped}: {done} of {len(t)} runs finished, "
              f"{len(t) - done} not run; {res.out_dir}/metrics.parquet and gates.json hold "
              f"what finished; run-sweep --resume {res.out_dir} flies the rest",
              file=sys.stderr)
        return 130
    counts = t["status"].value_counts().to_dict()
    print(f"sweep {sw.name}: {len(t)} runs in {res.wall_time_s:.1f} s wall; "
          + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    for _, r in t[t["status"] != "completed"].iterrows():
        print(f"  run {r['run_id']}: {r['status']}: {r['reason']}")
    rep = " report.html," if (res.out_dir / "report.html").is_file() else ""
    print(f"files {res.out_dir}/  (metrics.parquet, gates.json,{rep} sweep.json, runs/)")
    for v in res.verdicts:
        print(v.text())
    bad_v = [v for v in res.verdicts if not v.passed]
    failed = res.failed_runs
    if res.failures or bad_v or failed:
        for f in res.failures:
            print(f.text())
        if res.failures:
            print(f"{len(res.failures)} gate failure(s) in "
                  f"{len({f.run_id for f in res.failures})} run(s): FAIL")
        if bad_v:
            print(f"{len(bad_v)} probabilistic gate(s) failed: FAIL")
        if failed:
            print(f"{len(failed)} run(s) gave no result ({'/'.join(FAILED_RUN_STATUSES)}; "
                  f"listed above): FAIL")
        return 1
    print(f"all {len(sw.gates)} gates passed")
    return 0


if __name__ == "__main__":   # python -m harness.batch.cli
    sys.exit(main())
