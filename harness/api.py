"""Python API for notebooks: run a scenario, load a run directory.

>>> from harness.api import run_scenario, load_run
>>> res = run_scenario("straight_500m", plots=False)          # doctest: +SKIP
>>> run = load_run(res.out_dir)                               # doctest: +SKIP
>>> run.telemetry[["t_s", "ye_m"]].head()                     # doctest: +SKIP
"""
from __future__ import annotations

import json
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness import stops
from harness.sim import logs
from harness.sim.logs import TelemetryChecksumError
from harness.config.engine import path_argument, plain
from harness.config.scenario import Scenario, load_scenario, run_label

if TYPE_CHECKING:
    import pandas as pd

    from harness.figure_process import FigureProcess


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
    status : str
        run.json's status (``completed``, ``terminated``, ``interrupted``, ``error``,
        ``running`` while its process still flies it), or ``cut`` when run.json says
        ``running`` but its process is gone (SIGKILL, power loss).
    cut : bool
        True when the telemetry stops short because the run never closed its files (a cut
        or a failed run): it was read from the journal, up to its last whole batch.
    reason : str
        Why the run stopped ('' when completed); for a cut run, where it was cut.
    """

    telemetry: pd.DataFrame
    metrics: dict[str, Any]
    meta: dict[str, Any]
    path: Path
    status: str = "unknown"
    cut: bool = False
    reason: str = ""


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
                 on_progress: Callable[[float, float], None] | None = None,
                 command_line: Sequence[str] | None = None,
                 figure_process: bool | FigureProcess = False,
                 on_ctrl_c: str = "raise") -> RunResult:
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
    command_line : sequence of str, optional
        Recorded in run.json as ``command_line`` (default: this process's ``sys.argv``).
    figure_process : bool or FigureProcess
        Draw the figures in a child process started with the flight, or in the one given
        (:mod:`harness.figure_process`: its imports overlap the flight; ``run-scenario``
        starts it first of all). The same files either way; a child that fails is replaced
        by drawing here. The caller's process is let go when this returns.
    on_ctrl_c : {"raise", "return"}
        A run that Ctrl-C (SIGINT; in a notebook, "interrupt the kernel") stopped has its
        files written and marked ``interrupted`` either way; then ``"raise"`` raises
        KeyboardInterrupt, so that a loop of runs stops as the cell would (it used to go on
        to the next run), and ``"return"`` returns its :class:`RunResult`, as
        ``run-scenario`` does. A run stopped by SIGTERM or SIGHUP always returns.
    """
    out_dir = path_argument("run_scenario: out_dir", out_dir, optional=True)
    runs_dir = path_argument("run_scenario: runs_dir", runs_dir, optional=True)
    if overrides is not None and not isinstance(overrides, Mapping):
        raise TypeError("run_scenario: overrides is a mapping of dotted keys to values "
                        f"({{'guidance.params.k': 0.3}}), got {type(overrides).__name__}")
    if on_ctrl_c not in ("raise", "return"):
        raise ValueError(f"run_scenario: on_ctrl_c is 'raise' or 'return', got {on_ctrl_c!r}")
    if plots not in (True, False):       # (numpy's bools too)
        raise TypeError(f"run_scenario: plots is True or False, got {plots!r}")
    if seed is not None and overrides and "sim.seed" in overrides:
        raise ValueError(f"run_scenario: seed={seed!r} and overrides['sim.seed']="
                         f"{overrides['sim.seed']!r} both give the seed; give one")
    if on_progress is not None and not callable(on_progress):
        raise TypeError(f"run_scenario: on_progress is a function of (t_s, duration_s) or None, "
                        f"got {type(on_progress).__name__} {on_progress!r:.40}")
    if command_line is not None and not isinstance(command_line, (str, bytes)):
        command_line = list(command_line)      # (a generator would be used up by the check)
    if command_line is not None and (isinstance(command_line, (str, bytes)) or not all(
            isinstance(a, str) for a in command_line)):
        raise TypeError(f"run_scenario: command_line is a sequence of str (argv), got "
                        f"{command_line!r:.60}")
    # what run.json records of the call, before any folder is claimed: a value it could not
    # record (an array of numbers) left the folder claimed by this process for its lifetime
    provenance = {"overrides": {str(k): _plain_value(v) for k, v in (overrides or {}).items()},
                  "command_line": [str(a) for a in (sys.argv if command_line is None
                                                    else command_line)]}
    from harness.sim.runner import CTRL_C_REASON, Runner   # heavy: only when a run is made
    drawer = None
    if plots and figure_process is True:
        from harness import figure_process as fp
        drawer = fp.start()
    elif plots and figure_process:
        drawer = figure_process
    try:
        sc = prepare_scenario(name_or_path, seed=seed, overrides=overrides)
        # the KPIs' entry points before the flight, not after it: one that cannot be
        # imported is said before anything flies or any folder is made
        from harness.kpi import load_kpi_modules
        load_kpi_modules()
        if out_dir is None:
            out = logs.new_run_dir(run_label(sc), runs_dir)
        else:
            out = logs.prepare_out_dir(out_dir)
        try:
            # the figures start as soon as the telemetry is complete, beside the metrics
            outcome = Runner(sc, out, on_progress=on_progress, provenance=provenance,
                             on_telemetry=None if drawer is None else drawer.send).run()
        except BaseException as exc:
            stop = stops.in_chain(exc, (KeyboardInterrupt, stops.StopRequested))
            if stop is not None:     # a stop before the runner's own handlers: the record
                logs.mark_stopped(out, stops.signal_name(stop), claims=False)   # it began
            logs.release_out_dir(out)        # a run that never started leaves no claim behind
            raise
        figs: list[Path] | None = []
        if plots and outcome.rows:
            # the figures are the run's files too: a stop now (a second Ctrl-C after the
            # one that interrupted the run) would leave some drawn, some not, and the
            # command killed on its way out; drawing takes about a second
            with stops.ignored():
                figs = drawer.plot(out) if drawer is not None else None
                if figs is None:
                    from harness.plots import plot_run
                    figs = plot_run(out)
    finally:
        if drawer is not None:
            drawer.cancel()
    if (on_ctrl_c == "raise" and outcome.status == "interrupted"
            and outcome.reason == CTRL_C_REASON):
        raise KeyboardInterrupt(f"run interrupted at t = {outcome.sim_time_s:.2f} s; its files "
                                f"(status interrupted) are in {out}")
    return RunResult(out, outcome.status, outcome.reason, logs.metric_values(outcome.metrics),
                     sc, figs, outcome.wall_time_s)


def _plain_value(v: Any) -> Any:
    """An override's value as JSON can hold it (anything else as its text)."""
    v = plain(v)                          # numpy scalars and arrays: the values they hold
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    if isinstance(v, Mapping):
        return {str(k): _plain_value(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain_value(x) for x in v]
    return str(v)


def load_run(run_dir: str | Path, *, verify: bool = True) -> Run:
    """Load a run directory (telemetry, metrics, metadata).

    Parameters
    ----------
    run_dir : path
    verify : bool
        Check ``telemetry.parquet`` against the sha256 its run.json recorded and raise
        :class:`TelemetryChecksumError` if they differ (``False``: read it anyway).

    A run that never closed its files (killed, power loss, a full disk) has no
    ``telemetry.parquet``: its journal is read up to its last whole batch, ``cut`` is True,
    and ``status`` is ``cut`` when run.json still says ``running`` for a process that is gone.
    """
    p = path_argument("load_run: run_dir", run_dir)
    if not p.is_dir():
        raise ValueError(f"{p}: not a run directory ("
                         + ("it does not exist" if not p.exists() else "a file, not a folder")
                         + ")")
    tel = p / logs.TELEMETRY_FILE
    partial = p / logs.PARTIAL_TELEMETRY_FILE
    meta: dict[str, Any] = {}
    if (p / logs.RUN_FILE).is_file():
        try:
            meta = json.loads((p / logs.RUN_FILE).read_text())
        except (ValueError, UnicodeDecodeError) as exc:
            raise ValueError(f"{p / logs.RUN_FILE}: not readable JSON ({exc})") from None
        if not isinstance(meta, dict):
            raise ValueError(f"{p / logs.RUN_FILE}: expected a JSON object (the run's record), "
                             f"got a JSON {type(meta).__name__}")
    for key, kind in (("process", dict), ("telemetry_sha256", str), ("telemetry_columns", list),
                      ("status", str), ("reason", str)):
        if key in meta and meta[key] is not None and not isinstance(meta[key], kind):
            raise ValueError(f"{p / logs.RUN_FILE}: field {key!r}: expected a JSON "
                             f"{ {dict: 'object', str: 'string', list: 'array'}[kind] }, got "
                             f"{type(meta[key]).__name__} {meta[key]!r:.40}")
    status, reason, cut = str(meta.get("status", "unknown")), str(meta.get("reason", "")), False
    notes: list[str] = []

    def gone() -> bool:      # run.json says 'running' for a process that no longer exists
        return status == "running" and logs.process_alive(meta.get("process")) is False

    def whose() -> str:
        proc = meta.get("process") or {}
        return (f"run.json says 'running' but its process (pid {proc.get('pid')} on "
                f"{proc.get('host')}) is gone (killed, or the machine stopped)")
    import pandas as pd   # here: a run flown through this module needs no pandas
    if tel.is_file():
        want = meta.get("telemetry_sha256")
        if verify and want:
            got = logs.file_sha256(tel)
            if got != want:
                raise TelemetryChecksumError(
                    f"{tel}: sha256 {got[:16]}... does not match run.json's telemetry_sha256 "
                    f"{want[:16]}...: the file was changed or damaged after the run "
                    "(load_run(..., verify=False) reads it anyway)")
        elif verify:       # said, not skipped in silence
            notes.append(f"{logs.TELEMETRY_FILE} not verified: "
                         + ("there is no run.json" if not meta else
                            "run.json records no telemetry_sha256"))
        try:
            df = pd.read_parquet(tel)
        except Exception as exc:      # noqa: BLE001 - pyarrow's ArrowInvalid, OSError, ...
            raise ValueError(f"{tel}: not a readable Parquet file ({type(exc).__name__}: "
                             f"{str(exc)[:160]}); the file was damaged after the run") from None
        if gone():         # killed after the telemetry was closed, before run.json was
            status = "cut"
            notes.insert(0, f"{whose()} after {logs.TELEMETRY_FILE} was written")
    elif partial.is_file():
        if partial.stat().st_size == 0:     # killed before its first batch was written
            df = pd.DataFrame(columns=[str(c) for c in meta.get("telemetry_columns", [])])
        else:
            df = logs.read_partial_telemetry(partial).to_pandas()
        cut = True
        t_last = float(df["t_s"].iloc[-1]) if len(df) and "t_s" in df else 0.0
        if gone():
            status = "cut"
            reason = (f"cut at t = {t_last:.2f} s: {whose()}; telemetry read from "
                      f"{logs.PARTIAL_TELEMETRY_FILE} up to its last whole batch "
                      f"({len(df)} rows)")
        elif status != "running":
            notes.append(f"telemetry read from {logs.PARTIAL_TELEMETRY_FILE} up to its last "
                         f"whole batch ({len(df)} rows, to t = {t_last:.2f} s)")
    elif meta:     # its record is here, its telemetry is not: not "not a run directory"
        raise ValueError(f"{p}: the run's {logs.TELEMETRY_FILE} is missing (its "
                         f"{logs.RUN_FILE} says {status!r}; moved or deleted after the run)")
    else:
        from harness.batch.table import METRICS_FILE as SWEEP_TABLE
        raise ValueError(f"{p}: not a run directory (no {logs.TELEMETRY_FILE})" + (
            f"; a sweep's folder: read it with harness.batch.load_sweep_result, and a run of "
            f"it with load_run({p / 'runs'}/<run_id>)" if (p / SWEEP_TABLE).is_file()
            or (p / "runs").is_dir() else ""))
    if status in ("completed", "terminated") and not (p / logs.METRICS_FILE).is_file():
        notes.append(f"no {logs.METRICS_FILE} (deleted after the run?): metrics is empty")
    if status == "running" and cut:
        notes.append(f"still flying (its process is alive): telemetry read from "
                     f"{logs.PARTIAL_TELEMETRY_FILE} so far ({len(df)} rows)")
    reason = "; ".join(x for x in (reason, *notes) if x)
    met = logs.read_metrics(p)
    return Run(df, met, meta, p, status=status, cut=cut, reason=reason)
