"""Batch runs: sweep files (:mod:`.schema`), the one process executor (:mod:`.executor`),
KPI gates (:mod:`.gates`), the metrics table (:mod:`.table`) and ``run-sweep`` (:mod:`.cli`);
Monte Carlo draws (:mod:`.dispersions`), their statistics (:mod:`.stats`), the journal that
``--resume`` reads (:mod:`.journal`) and ``report.html`` (:mod:`.report`).

The public API::

    from harness.batch import load_sweep, sweep_from_dict, run_sweep, load_sweep_result
"""
from .cli import SweepResult, default_out_dir, main, run_sweep
from .dispersions import DISTRIBUTIONS, SAMPLERS, Dispersion
from .executor import StopRequested, Stopped, execute, fly_run, stop_on_signals
from .gates import Gate, GateFailure, GateVerdict, evaluate_gates, evaluate_probabilistic
from .report import write_report
from .schema import (DERIVED_KEYS, RUN_STATUSES, SWEEP_DIR, Grid, RunSpec, Sweep, SweepError,
                     expand_derived, known_metrics, load_sweep, resolve_sweep_path,
                     sweep_from_dict)
from .table import (BASE_COLUMNS, GATES_FILE, MC_COLUMNS, METRICS_FILE, PLAN_FILE,
                    load_sweep_result, metrics_table)

__all__ = ["load_sweep", "sweep_from_dict", "run_sweep", "load_sweep_result", "SweepResult",
           "Sweep", "Grid", "Gate", "RunSpec", "SweepError", "GateFailure", "evaluate_gates",
           "execute", "fly_run", "metrics_table", "known_metrics", "expand_derived",
           "resolve_sweep_path", "default_out_dir", "main", "DERIVED_KEYS", "RUN_STATUSES",
           "SWEEP_DIR", "BASE_COLUMNS", "METRICS_FILE", "PLAN_FILE", "GATES_FILE",
           "Dispersion", "DISTRIBUTIONS", "SAMPLERS", "GateVerdict", "evaluate_probabilistic",
           "Stopped", "StopRequested", "stop_on_signals", "write_report", "MC_COLUMNS"]
