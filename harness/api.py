"""Python API for notebooks: run a scenario, load a run directory.

>>> from harness.api import run_scenario, load_run
>>> res = run_scenario("straight_500m", plots=False)          # doctest: +SKIP
>>> run = load_run(res.out_dir)                               # doctest: +SKIP
>>> run.telemetry[["t_s", "ye_m"]].head()                     # doctest: +SKIP
"""
from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from harness.sim import logs
from harness.config.scenario import Scenario, load_scenario, run_label


@dataclass
class RunResult:
    """What :func:`run_scenario` returns.

    Attributes
    ----------
    out_dir : Path
        The run directory (telemetry.parquet, run.json, metrics.json, plots).
    status : str
        ``completed``, ``terminated`` or ``interrupted``.
    reason : str
        Why a run was terminated or interrupted ('' when completed).
    metrics : dict
        Contents of metrics.json, as :func:`load_run` reads them back (an undefined metric
        is NaN in both).
    scenario : Scenario
        The scenario as run (after overrides and seed).
    plots : list of Path
        Figure files written.
    wall_time_s : float
        Wall-clock time of the run, s.
    """

    out_dir: Path
    status: str
    reason: str
    metrics: dict[str, Any]
    scenario: Scenario
    plots: list[Path] = field(default_factory=list)
    wall_time_s: float = 0.0

    def load(self) -> "Run":
        """The run's files, as :func:`load_run` gives them."""
        return load_run(self.out_dir)


@dataclass
class Run:
    """A run directory loaded into memory.

    Attributes
    ----------
    telemetry : DataFrame
        One row per telemetry tick (SI, radians, unit suffix in every column name).
    metrics : dict
        metrics.json (``null`` read as NaN; numbers as Python floats).
    meta : dict
        run.json: scenario as run, seed, status, code commit, versions, wall time.
    path : Path
    """

    telemetry: pd.DataFrame
    metrics: dict[str, Any]
    meta: dict[str, Any]
    path: Path


def prepare_scenario(name_or_path: str | Path, *, seed: int | None = None,
                     overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Load and validate a scenario with ``--set``-style overrides and an optional seed."""
    ov = dict(overrides or {})
    if seed is not None:
        ov["sim.seed"] = seed
    return load_scenario(name_or_path, ov)


def run_scenario(name_or_path: str | Path, *, out_dir: str | Path | None = None,
                 seed: int | None = None, overrides: Mapping[str, Any] | None = None,
                 plots: bool = True, runs_dir: str | Path | None = None,
                 on_progress: Callable[[float, float], None] | None = None) -> RunResult:
    """Fly a scenario and write its run directory.

    Parameters
    ----------
    name_or_path : str or Path
        Scenario name in ``scenarios/`` or a path to a TOML file.
    out_dir : path, optional
        Run directory to write (created; must not already hold a run). Default: a new
        ``runs/<scenario>-<law>-<YYYYmmdd-HHMMSS>[-N]`` under ``runs_dir`` (default ``./runs``).
    seed : int, optional
        Replaces ``sim.seed``.
    overrides : mapping, optional
        Dotted key -> value, validated like the file (``{"guidance.params.k": 0.3}``).
    plots : bool
        Write the figure set.
    """
    from harness.sim.runner import Runner   # heavy imports only when a run is made
    sc = prepare_scenario(name_or_path, seed=seed, overrides=overrides)
    if out_dir is None:
        out = logs.new_run_dir(run_label(sc), None if runs_dir is None else Path(runs_dir))
    else:
        out = logs.prepare_out_dir(Path(out_dir))
    outcome = Runner(sc, out, on_progress=on_progress).run()
    figs: list[Path] = []
    if plots and outcome.rows:
        from harness.plots import plot_run
        figs = plot_run(out)
    return RunResult(out, outcome.status, outcome.reason, logs.metric_values(outcome.metrics),
                     sc, figs, outcome.wall_time_s)


def load_run(run_dir: str | Path) -> Run:
    """Load a run directory (telemetry, metrics, metadata)."""
    p = Path(run_dir)
    tel = p / logs.TELEMETRY_FILE
    if not tel.is_file():
        raise ValueError(f"{p}: not a run directory (no {logs.TELEMETRY_FILE})")
    meta = json.loads((p / logs.RUN_FILE).read_text()) if (p / logs.RUN_FILE).is_file() else {}
    met = logs.read_metrics(p)
    return Run(pd.read_parquet(tel), met, meta, p)
