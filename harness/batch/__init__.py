"""Batch runs: sweep files (:mod:`.schema`), the one process executor (:mod:`.executor`),
KPI gates (:mod:`.gates`), the metrics table (:mod:`.table`) and ``run-sweep`` (:mod:`.cli`).

The public API::

    from harness.batch import load_sweep, sweep_from_dict, run_sweep, load_sweep_result
"""
from .cli import SweepResult, default_out_dir, main, run_sweep
from .executor import execute, fly_run
from .gates import Gate, GateFailure, evaluate_gates
from .schema import (DERIVED_KEYS, RUN_STATUSES, SWEEP_DIR, Grid, RunSpec, Sweep, SweepError,
                     expand_derived, known_metrics, load_sweep, resolve_sweep_path,
                     sweep_from_dict)
from .table import (BASE_COLUMNS, GATES_FILE, METRICS_FILE, PLAN_FILE, load_sweep_result,
                    metrics_table)

__all__ = ["load_sweep", "sweep_from_dict", "run_sweep", "load_sweep_result", "SweepResult",
           "Sweep", "Grid", "Gate", "RunSpec", "SweepError", "GateFailure", "evaluate_gates",
           "execute", "fly_run", "metrics_table", "known_metrics", "expand_derived",
           "resolve_sweep_path", "default_out_dir", "main", "DERIVED_KEYS", "RUN_STATUSES",
           "SWEEP_DIR", "BASE_COLUMNS", "METRICS_FILE", "PLAN_FILE", "GATES_FILE"]
