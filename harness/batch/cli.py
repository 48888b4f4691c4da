"""``run-sweep``: fly every run of a sweep file in parallel, table the metrics, check the gates.

    run-sweep SWEEP_FILE [--workers N] [--out DIR] [--start-method spawn|fork]
              [--scheduler tcp://HOST:8786 | --cluster local]

:func:`run_sweep` flies the runs through the executor (:mod:`harness.batch.executor`) and
writes ``DIR/metrics.parquet`` (:mod:`harness.batch.table`), ``DIR/runs/<run_id>/`` (each
run's own directory), ``DIR/sweep.json`` (the expanded plan) and ``DIR/gates.json`` (every gate
failure, :mod:`harness.batch.gates`).
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from .executor import execute, fly_run
from .gates import GateFailure, evaluate_gates
from .schema import Sweep, load_sweep
from .table import GATES_FILE, METRICS_FILE, PLAN_FILE, metrics_table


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
    """

    out_dir: Path
    table: Any
    failures: list[GateFailure]
    wall_time_s: float

    @property
    def passed(self) -> bool:
        """True when no gate failed."""
        return not self.failures


def default_out_dir(sweep: Sweep) -> Path:
    """``runs/sweep-<name>-<YYYYmmdd-HHMMSS>[-N]`` under the working directory."""
    base = Path("runs") / f"sweep-{sweep.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    p, n = base, 1
    while p.exists():
        n += 1
        p = base.with_name(f"{base.name}-{n}")
    return p


def run_sweep(sweep: Sweep | str | Path, *, out_dir: str | Path | None = None,
              workers: int | None = None, start_method: str = "spawn",
              progress: bool = True,
              run_fn: Callable[..., dict] = fly_run,
              scheduler: str | None = None, cluster: str | None = None) -> SweepResult:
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
    scheduler, cluster : str, optional
        Fly on a Dask cluster instead (:mod:`harness.batch.dask_executor`): a running
        scheduler's address (``tcp://HOST:8786``), or ``cluster="local"`` to start a
        ``LocalCluster`` of ``workers`` processes.
    """
    sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
    out = Path(out_dir) if out_dir is not None else default_out_dir(sw)
    if (out / METRICS_FILE).exists() or (out / PLAN_FILE).exists():
        raise ValueError(f"--out {out}: already holds a sweep; choose a new directory "
                         "(sweeps are never overwritten)")
    (out / "runs").mkdir(parents=True, exist_ok=True)
    runs = sw.runs()
    n = workers if workers is not None else (os.cpu_count() or 1)
    plan = {"sweep": sw.name, "description": sw.description, "source": sw.source,
            "workers": n, "start_method": start_method, "run_timeout_s": sw.run_timeout_s,
            "kpi_modules": list(sw.kpi_modules),
            "gates": [asdict(g) for g in sw.gates], "runs": [r.to_json() for r in runs]}
    from harness.sim import logs
    plan["code_commit"] = logs.git_commit()
    plan["dask"] = {"scheduler": scheduler, "cluster": cluster} if scheduler or cluster else None
    logs.write_json(out / PLAN_FILE, plan)
    opts = {"kpi_modules": list(sw.kpi_modules)} if sw.kpi_modules else {}
    jobs = [(r.scenario, r.scenario_overrides, str(out / "runs" / r.run_id), opts)
            for r in runs]
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(jobs), desc=f"sweep {sw.name}", unit="run", file=sys.stderr)
    bad = {"n": 0}

    def on_done(i: int, res: dict) -> None:
        if res.get("status") != "completed":
            bad["n"] += 1
        if bar is not None:
            bar.set_postfix_str(f"not completed: {bad['n']}", refresh=False)
            bar.update(1)

    t0 = time.perf_counter()
    try:
        results = _engine(scheduler, cluster)(jobs, workers=n, start_method=start_method,
                                              run_timeout_s=sw.run_timeout_s, run_fn=run_fn,
                                              on_done=on_done)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    table, ov_keys = metrics_table(runs, results, out)
    table.to_parquet(out / METRICS_FILE, index=False)
    failures = evaluate_gates(table, sw.gates, ov_keys)
    logs.write_json(out / GATES_FILE, {
        "passed": not failures, "wall_time_s": wall, "runs": len(runs),
        "failures": [asdict(f) | {"overrides": dict(f.overrides)} for f in failures]})
    return SweepResult(out, table, failures, wall)


def _engine(scheduler: str | None, cluster: str | None) -> Callable[..., list[dict]]:
    """The local process executor, or the Dask one bound to its scheduler or cluster."""
    if scheduler is None and cluster is None:
        return execute
    from functools import partial

    from .dask_executor import execute as dask_execute
    return partial(dask_execute, scheduler=scheduler, cluster=cluster)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="run-sweep", description=(
        "Fly a sweep of scenarios in parallel; write DIR/metrics.parquet (one row per run), "
        "DIR/runs/<run>/ and DIR/gates.json; exit 1 when a KPI gate fails."))
    p.add_argument("sweep", help="sweep file, or a name in scenarios/sweeps/ (e.g. ci)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: the number of CPUs)")
    p.add_argument("--out", metavar="DIR", help="output directory (default: a new "
                   "runs/sweep-<name>-<YYYYmmdd-HHMMSS>)")
    p.add_argument("--start-method", default="spawn", choices=mp.get_all_start_methods(),
                   help="multiprocessing start method of the workers (default: spawn)")
    dask = p.add_mutually_exclusive_group()
    dask.add_argument("--scheduler", metavar="ADDRESS", help="fly on a Dask distributed "
                      "cluster: its scheduler's address, e.g. tcp://HOST:8786 (docs/sweeps.md)")
    dask.add_argument("--cluster", choices=["local"], help="start a Dask LocalCluster of "
                      "--workers processes and fly on it")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    from harness import log
    log.add_log_level_option(p)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``run-sweep``.

    Returns 0 when every gate passed, 1 when any failed (each failure printed: run, KPI,
    value, gate), 2 on bad input.
    """
    args = _parser().parse_args(argv)
    from harness import log
    log.configure(args.log_level)
    if args.workers is not None and args.workers < 1:
        print(f"run-sweep: error: --workers: expected an integer >= 1, got {args.workers}",
              file=sys.stderr)
        return 2
    try:
        sw = load_sweep(args.sweep)
        res = run_sweep(sw, out_dir=args.out, workers=args.workers,
                        start_method=args.start_method, progress=not args.no_progress,
                        scheduler=args.scheduler, cluster=args.cluster)
    except ValueError as exc:
        print(f"run-sweep: error: {exc}", file=sys.stderr)
        return 2
    t = res.table
    counts = t["status"].value_counts().to_dict()
    print(f"sweep {sw.name}: {len(t)} runs in {res.wall_time_s:.1f} s wall; "
          + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    for _, r in t[t["status"] != "completed"].iterrows():
        print(f"  run {r['run_id']}: {r['status']}: {r['reason']}")
    print(f"files {res.out_dir}/  (metrics.parquet, gates.json, sweep.json, runs/)")
    if res.failures:
        for f in res.failures:
            print(f.text())
        print(f"{len(res.failures)} gate failure(s) in {len({f.run_id for f in res.failures})} "
              f"run(s): FAIL")
        return 1
    print(f"all {len(sw.gates)} gates passed")
    return 0


if __name__ == "__main__":   # python -m harness.batch.cli
    sys.exit(main())
