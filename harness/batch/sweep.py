"""Batch sweeps: many runs of the scenarios, in parallel, one row of metrics per run, KPI gates.

    run-sweep SWEEP_FILE [--workers N] [--out DIR] [--start-method spawn|fork]

A sweep file (TOML, documented in ``docs/sweeps.md``) lists scenarios flown as their files
say, parameter grids over any scenario field by dotted path (full-factorial ``grid`` or paired
``zip``), and KPI gates. :func:`load_sweep` validates it the way scenarios are validated:
unknown keys and bad values raise :class:`SweepError` (a ``ValueError``) naming the file and
the field, and every expanded run is loaded through :func:`harness.api.prepare_scenario`
before anything flies, so a bad override names the sweep file, the grid and the run.

:func:`run_sweep` flies the runs in worker processes (each builds its own ``FGFDMExec``; JSBSim
instances cannot be pickled). The parent knows which run each worker holds, so a run that
raises (``error``), kills its worker (``crashed``) or exceeds the wall-clock limit
(``timeout``) is recorded with its reason and the sweep goes on with a fresh worker. It
writes ``DIR/metrics.parquet`` (one row per run: run id, group, scenario, every override as a
column, status, reason, every metric), ``DIR/runs/<run_id>/`` (each run's own directory),
``DIR/sweep.json`` (the expanded plan) and ``DIR/gates.json`` (every gate failure).

Extra keys a grid may sweep besides scenario fields (:data:`DERIVED_KEYS`):
``wind.speed_m_s`` and ``wind.from_deg`` give a steady horizontal wind by speed and the
meteorological direction it blows *from* (deg clockwise from north), turned into
``disturbances.wind_n_m_s = -speed cos(from)`` and ``disturbances.wind_e_m_s = -speed sin(from)``.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import multiprocessing as mp
import os
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NoReturn

from harness import resources
from harness.config.scenario import read_toml

#: Folder of the sweep files shipped with the project (see harness.resources).
SWEEP_DIR = resources.sweep_dir()

#: Statuses a run can end with: the runner's own, plus the sweep's for a run it had to stop.
RUN_STATUSES = ("completed", "terminated", "interrupted", "error", "crashed", "timeout")

#: Sweep-only keys that expand to scenario fields (see the module docstring).
DERIVED_KEYS = ("wind.speed_m_s", "wind.from_deg")

#: Columns every metrics row has before the override and metric columns.
BASE_COLUMNS = ("run_id", "group", "scenario", "status", "reason", "wall_time_s", "run_dir")

_GRID_MODES = ("grid", "zip")


class SweepError(ValueError):
    """A sweep file is invalid; the message names the file, the field and what was expected."""


# --------------------------------------------------------------------------------------------
# Schema
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Grid:
    """A block of runs: each scenario × each combination of parameter values.

    Attributes
    ----------
    name : str
        Group name of the block's runs (gates select by it).
    scenarios : tuple of str
        Scenario names (or paths) the block flies.
    mode : {"grid", "zip"}
        ``grid``: full factorial over ``params``; ``zip``: the i-th values of every list
        together (all lists the same length).
    params : tuple of (dotted key, tuple of values)
        Swept fields in file order.
    fixed : tuple of (dotted key, value)
        Overrides applied to every run of the block (the ``set`` table).
    """

    name: str
    scenarios: tuple[str, ...]
    mode: str = "grid"
    params: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    fixed: tuple[tuple[str, Any], ...] = ()

    def combinations(self) -> list[dict[str, Any]]:
        """The swept values of each run, in order (one empty dict when nothing is swept)."""
        keys = [k for k, _ in self.params]
        lists = [v for _, v in self.params]
        if not keys:
            return [{}]
        rows = itertools.product(*lists) if self.mode == "grid" else zip(*lists)
        return [dict(zip(keys, r)) for r in rows]


@dataclass(frozen=True)
class Gate:
    """A KPI gate: every selected run must satisfy it.

    Attributes
    ----------
    name : str
    metric : str
        A key of ``metrics.json`` (see :mod:`harness.kpi`) or ``status``.
    reason : str
        Why the bound is what it is (required: a gate without a reason is rejected).
    max, min : float or None
        Bounds on the metric (inclusive). A NaN or missing metric fails a bounded gate
        (e.g. a run that never settled has no settle time).
    allowed : tuple of str
        For ``metric = "status"``: the statuses that pass.
    groups, scenarios : tuple of str
        Which runs the gate applies to: group names and scenario names; an empty tuple
        matches all. Both given: a run must match both.
    except_scenarios : tuple of str
        Scenarios the gate never applies to (e.g. a run that exists to show an instability).
    use_abs : bool
        Gate |metric| (for signed metrics).
    """

    name: str
    metric: str
    reason: str
    max: float | None = None
    min: float | None = None
    allowed: tuple[str, ...] = ()
    groups: tuple[str, ...] = ()
    scenarios: tuple[str, ...] = ()
    use_abs: bool = False
    except_scenarios: tuple[str, ...] = ()

    def applies(self, group: str, scenario: str) -> bool:
        """Whether the gate selects a run of this group and scenario."""
        return ((not self.groups or group in self.groups)
                and (not self.scenarios or scenario in self.scenarios)
                and scenario not in self.except_scenarios)

    def bound_text(self) -> str:
        """The gate as a readable inequality."""
        m = f"|{self.metric}|" if self.use_abs else self.metric
        if self.metric == "status":
            return f"status in {list(self.allowed)}"
        parts = []
        if self.min is not None:
            parts.append(f"{self.min:g} <=")
        parts.append(m)
        if self.max is not None:
            parts.append(f"<= {self.max:g}")
        return " ".join(parts)

    def check(self, row: Mapping[str, Any]) -> tuple[bool, Any]:
        """(passed, value) for one metrics row."""
        if self.metric == "status":
            v = row.get("status")
            return v in self.allowed, v
        v = row.get(self.metric)
        try:
            x = float(v)
        except (TypeError, ValueError):
            return False, v
        if not math.isfinite(x):
            return False, x
        if self.use_abs:
            x = abs(x)
        ok = (self.max is None or x <= self.max) and (self.min is None or x >= self.min)
        return ok, float(v)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: what to fly and where its directory goes."""

    run_id: str
    group: str
    scenario: str
    overrides: Mapping[str, Any]          # as written in the sweep file (derived keys kept)
    scenario_overrides: Mapping[str, Any]  # what the scenario loader gets

    def to_json(self) -> dict:
        return {"run_id": self.run_id, "group": self.group, "scenario": self.scenario,
                "overrides": dict(self.overrides),
                "scenario_overrides": dict(self.scenario_overrides)}


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file.

    Attributes
    ----------
    name, description : str
    scenarios : tuple of str
        Flown once each as their files say (group ``"scenarios"``), with ``defaults``.
    grids : tuple of Grid
    gates : tuple of Gate
    defaults : tuple of (dotted key, value)
        Overrides applied to every run first (a grid's ``set`` and values come after).
    run_timeout_s : float or None
        Wall-clock limit of one run, s; a run over it is stopped and recorded ``timeout``.
    source : str
        The file it came from.
    """

    name: str
    description: str = ""
    scenarios: tuple[str, ...] = ()
    grids: tuple[Grid, ...] = ()
    gates: tuple[Gate, ...] = ()
    defaults: tuple[tuple[str, Any], ...] = ()
    run_timeout_s: float | None = None
    source: str = ""

    def runs(self) -> list[RunSpec]:
        """Every run, in order: the listed scenarios, then each grid's runs."""
        out: list[RunSpec] = []
        blocks = [("scenarios", self.scenarios, [{}], ())]
        blocks += [(g.name, g.scenarios, g.combinations(), g.fixed) for g in self.grids]
        for group, scenarios, combos, fixed in blocks:
            for sc in scenarios:
                for combo in combos:
                    ov = {**dict(self.defaults), **dict(fixed), **combo}
                    rid = f"{len(out):04d}-{group}-{Path(sc).stem}"
                    out.append(RunSpec(rid, group, sc, ov, expand_derived(ov)))
        return out


def expand_derived(overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Overrides for the scenario loader: the :data:`DERIVED_KEYS` turned into scenario fields.

    ``wind.speed_m_s`` (m/s, ≥ 0) and ``wind.from_deg`` (deg clockwise from north, the
    direction the wind blows from) must come together; they set
    ``disturbances.wind_n_m_s = −speed·cos(from)`` and ``disturbances.wind_e_m_s =
    −speed·sin(from)`` (the air moves away from where it comes from).
    """
    out = {k: v for k, v in overrides.items() if k not in DERIVED_KEYS}
    has = [k in overrides for k in DERIVED_KEYS]
    if any(has):
        if not all(has):
            missing = [k for k, h in zip(DERIVED_KEYS, has) if not h]
            raise SweepError(f"'{missing[0]}': expected it together with "
                             f"{', '.join(DERIVED_KEYS)}")
        for k in ("disturbances.wind_n_m_s", "disturbances.wind_e_m_s"):
            if k in out:
                raise SweepError(f"'{k}': expected either wind.speed_m_s/wind.from_deg or "
                                 f"{k}, not both")
        spd, frm = overrides["wind.speed_m_s"], overrides["wind.from_deg"]
        for k, v in (("wind.speed_m_s", spd), ("wind.from_deg", frm)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise SweepError(f"'{k}': expected a finite number, got {v!r}")
        if spd < 0:
            raise SweepError(f"'wind.speed_m_s': expected a speed >= 0 m/s, got {spd!r}")
        a = math.radians(frm)
        out["disturbances.wind_n_m_s"] = -spd * math.cos(a)
        out["disturbances.wind_e_m_s"] = -spd * math.sin(a)
    return out


# --------------------------------------------------------------------------------------------
# Loader
# --------------------------------------------------------------------------------------------

class _Ctx:
    def __init__(self, file: str):
        self.file = file

    def fail(self, where: str, expected: str, got: Any) -> NoReturn:
        raise SweepError(f"{self.file}: field '{where}': expected {expected}, got {got}")


def _desc(v: Any) -> str:
    return f"{type(v).__name__} {v!r}"


def _keys(tab: Mapping, allowed: Sequence[str], required: Sequence[str], where: str,
          ctx: _Ctx) -> None:
    for k in tab:
        if k not in allowed:
            ctx.fail(f"{where}{k}", f"a known key (one of {', '.join(allowed)})",
                     f"unknown key {k!r}")
    for k in required:
        if k not in tab:
            ctx.fail(f"{where}{k}", "a value (this field is required)", "nothing")


def _str(v: Any, where: str, ctx: _Ctx, *, nonempty: bool = True) -> str:
    if not isinstance(v, str) or (nonempty and not v.strip()):
        ctx.fail(where, "a non-empty string" if nonempty else "a string", _desc(v))
    return v


def _str_list(v: Any, where: str, ctx: _Ctx) -> tuple[str, ...]:
    if not isinstance(v, list):
        ctx.fail(where, "an array of strings", _desc(v))
    return tuple(_str(x, f"{where}.{i}", ctx) for i, x in enumerate(v))


def _number(v: Any, where: str, ctx: _Ctx) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        ctx.fail(where, "a finite number", _desc(v))
    return float(v)


def _dotted(k: str, where: str, ctx: _Ctx) -> str:
    if not k or any(not p for p in k.split(".")):
        ctx.fail(where, "a dotted scenario field such as initial.ye_m", repr(k))
    return k


def _value(v: Any, where: str, ctx: _Ctx) -> Any:
    if isinstance(v, dict):
        ctx.fail(where, "a number, boolean, string or array", "a table")
    if isinstance(v, float) and not math.isfinite(v):
        ctx.fail(where, "a finite number", repr(v))
    return v


def _overrides(tab: Any, where: str, ctx: _Ctx) -> tuple[tuple[str, Any], ...]:
    if not isinstance(tab, dict):
        ctx.fail(where, "a table of dotted key = value", _desc(tab))
    return tuple((_dotted(k, f"{where}.{k}", ctx), _value(v, f"{where}.{k}", ctx))
                 for k, v in tab.items())


def _grid(tab: Any, i: int, ctx: _Ctx) -> Grid:
    w = f"grids.{i}"
    if not isinstance(tab, dict):
        ctx.fail(w, "a table ([[grids]])", _desc(tab))
    _keys(tab, ("name", "scenarios", "mode", "params", "set"), ("name", "scenarios"),
          f"{w}.", ctx)
    name = _str(tab["name"], f"{w}.name", ctx)
    if not name.replace("_", "").replace("-", "").isalnum():
        ctx.fail(f"{w}.name", "a name of letters, digits, '_' and '-'", repr(name))
    scen = _str_list(tab["scenarios"], f"{w}.scenarios", ctx)
    if not scen:
        ctx.fail(f"{w}.scenarios", "at least one scenario", "an empty array")
    mode = tab.get("mode", "grid")
    if mode not in _GRID_MODES:
        ctx.fail(f"{w}.mode", f"one of {', '.join(map(repr, _GRID_MODES))}", _desc(mode))
    params_raw = tab.get("params", {})
    if not isinstance(params_raw, dict):
        ctx.fail(f"{w}.params", "a table of dotted key = [values]", _desc(params_raw))
    params = []
    for k, vals in params_raw.items():
        pw = f"{w}.params.{k}"
        _dotted(k, pw, ctx)
        if not isinstance(vals, list) or not vals:
            ctx.fail(pw, "a non-empty array of values", _desc(vals))
        params.append((k, tuple(_value(v, f"{pw}.{j}", ctx) for j, v in enumerate(vals))))
    if mode == "zip" and params:
        n = {len(v) for _, v in params}
        if len(n) > 1:
            lens = ", ".join(f"{k}: {len(v)}" for k, v in params)
            ctx.fail(f"{w}.params", "arrays of one length in mode 'zip'", f"lengths {lens}")
    fixed = _overrides(tab.get("set", {}), f"{w}.set", ctx)
    clash = sorted(set(dict(fixed)) & {k for k, _ in params})
    if clash:
        ctx.fail(f"{w}.set.{clash[0]}", "a key in either set or params, not both", "both")
    return Grid(name, scen, mode, tuple(params), fixed)


def _targets_bound(tab: Mapping, w: str, ctx: _Ctx, metric: str) -> float:
    """``max_from_target``: reference + tolerance of a :mod:`harness.thesis.targets` target."""
    from harness.thesis.targets import TARGETS
    sc = _str(tab["max_from_target"], f"{w}.max_from_target", ctx)
    for t in TARGETS:
        if t.scenario == sc and t.metric == metric:
            return t.reference() + t.tolerance
    have = sorted({f"{t.scenario}:{t.metric}" for t in TARGETS})
    ctx.fail(f"{w}.max_from_target", f"a scenario with a target for {metric!r} in "
             f"harness/thesis/targets.py (have {', '.join(have)})", repr(sc))


def _gate(tab: Any, i: int, ctx: _Ctx, metrics_known: set[str] | None) -> Gate:
    w = f"gates.{i}"
    if not isinstance(tab, dict):
        ctx.fail(w, "a table ([[gates]])", _desc(tab))
    _keys(tab, ("name", "metric", "reason", "max", "min", "max_from_target", "allowed",
                "groups", "scenarios", "except_scenarios", "use_abs"), ("name", "metric", "reason"),
          f"{w}.", ctx)
    name = _str(tab["name"], f"{w}.name", ctx)
    metric = _str(tab["metric"], f"{w}.metric", ctx)
    if metrics_known is not None and metric != "status" and metric not in metrics_known:
        ctx.fail(f"{w}.metric", f"'status' or a metric of harness.kpi "
                 f"({', '.join(sorted(metrics_known))})", repr(metric))
    reason = _str(tab["reason"], f"{w}.reason", ctx)
    use_abs = tab.get("use_abs", False)
    if not isinstance(use_abs, bool):
        ctx.fail(f"{w}.use_abs", "true or false", _desc(use_abs))
    groups = _str_list(tab.get("groups", []), f"{w}.groups", ctx)
    scen = tuple(Path(s).stem for s in _str_list(tab.get("scenarios", []), f"{w}.scenarios",
                                                 ctx))
    exc = tuple(Path(s).stem for s in _str_list(tab.get("except_scenarios", []),
                                                f"{w}.except_scenarios", ctx))
    if metric == "status":
        for k in ("max", "min", "max_from_target", "use_abs"):
            if k in tab:
                ctx.fail(f"{w}.{k}", "no numeric bound on 'status' (use allowed)", "a bound")
        if "allowed" not in tab:
            ctx.fail(f"{w}.allowed", "the statuses that pass, e.g. [\"completed\"]", "nothing")
        allowed = _str_list(tab["allowed"], f"{w}.allowed", ctx)
        bad = [s for s in allowed if s not in RUN_STATUSES]
        if bad or not allowed:
            ctx.fail(f"{w}.allowed", f"statuses among {', '.join(RUN_STATUSES)}",
                     repr(list(allowed)))
        return Gate(name, metric, reason, allowed=allowed, groups=groups, scenarios=scen,
                    except_scenarios=exc)
    if "allowed" in tab:
        ctx.fail(f"{w}.allowed", "allowed only with metric = 'status'", "allowed")
    if "max" in tab and "max_from_target" in tab:
        ctx.fail(f"{w}.max", "either max or max_from_target, not both", "both")
    hi = _number(tab["max"], f"{w}.max", ctx) if "max" in tab else None
    if "max_from_target" in tab:
        hi = _targets_bound(tab, w, ctx, metric)
    lo = _number(tab["min"], f"{w}.min", ctx) if "min" in tab else None
    if hi is None and lo is None:
        ctx.fail(f"{w}.max", "a bound: max, min or max_from_target", "none")
    if hi is not None and lo is not None and lo > hi:
        ctx.fail(f"{w}.min", f"min <= max ({hi:g})", repr(lo))
    return Gate(name, metric, reason, max=hi, min=lo, groups=groups, scenarios=scen,
                use_abs=use_abs, except_scenarios=exc)


def known_metrics() -> set[str]:
    """Every metric name :func:`harness.kpi.compute_metrics` can write (vertical included)."""
    import numpy as np
    import pandas as pd

    from harness.kpi import compute_metrics
    t = np.arange(0.0, 3.0, 0.5)
    df = pd.DataFrame({"t_s": t, "ye_m": t, "chie_rad": t, "ze_m": t, "s1": t, "s2": t,
                       "phi_ref_rad": t, "theta_ref_rad": t})
    return set(compute_metrics(df, vertical=True)) | {"wall_time_s"}


def sweep_from_dict(raw: Mapping[str, Any], *, file: str = "<dict>",
                    check_runs: bool = True) -> Sweep:
    """Validate a raw table (as parsed from TOML) into a :class:`Sweep`.

    With ``check_runs`` every expanded run is loaded through the scenario loader, so a bad
    scenario name, field or value fails here, before anything flies.
    """
    ctx = _Ctx(file)
    _keys(raw, ("name", "description", "scenarios", "grids", "gates", "defaults",
                "run_timeout_s"), ("name",), "", ctx)
    name = _str(raw["name"], "name", ctx)
    desc = _str(raw.get("description", ""), "description", ctx, nonempty=False)
    scen = _str_list(raw.get("scenarios", []), "scenarios", ctx)
    grids_raw = raw.get("grids", [])
    if not isinstance(grids_raw, list):
        ctx.fail("grids", "an array of tables ([[grids]])", _desc(grids_raw))
    grids = tuple(_grid(g, i, ctx) for i, g in enumerate(grids_raw))
    names = [g.name for g in grids]
    for i, n in enumerate(names):
        if n == "scenarios" or n in names[:i]:
            ctx.fail(f"grids.{i}.name", "a grid name used once (and not 'scenarios')", repr(n))
    gates_raw = raw.get("gates", [])
    if not isinstance(gates_raw, list):
        ctx.fail("gates", "an array of tables ([[gates]])", _desc(gates_raw))
    km = known_metrics()
    gates = tuple(_gate(g, i, ctx, km) for i, g in enumerate(gates_raw))
    gnames = [g.name for g in gates]
    for i, n in enumerate(gnames):
        if n in gnames[:i]:
            ctx.fail(f"gates.{i}.name", "a gate name used once", repr(n))
    all_groups = {"scenarios", *names}
    all_scen = {Path(s).stem for s in scen} | {Path(s).stem for g in grids for s in g.scenarios}
    for i, g in enumerate(gates):
        for j, gr in enumerate(g.groups):
            if gr not in all_groups:
                ctx.fail(f"gates.{i}.groups.{j}", f"a group of this sweep "
                         f"({', '.join(sorted(all_groups))})", repr(gr))
        for key, names_ in (("scenarios", g.scenarios), ("except_scenarios", g.except_scenarios)):
            for j, s in enumerate(names_):
                if s not in all_scen:
                    ctx.fail(f"gates.{i}.{key}.{j}", f"a scenario of this sweep "
                             f"({', '.join(sorted(all_scen))})", repr(s))
    defaults = _overrides(raw.get("defaults", {}), "defaults", ctx)
    timeout = raw.get("run_timeout_s")
    if timeout is not None and (_number(timeout, "run_timeout_s", ctx) <= 0):
        ctx.fail("run_timeout_s", "a wall-clock limit > 0 s", repr(timeout))
    sw = Sweep(name, desc, scen, grids, gates, defaults,
               None if timeout is None else float(timeout), file)
    runs = sw.runs()
    if not runs:
        ctx.fail("scenarios", "at least one run (scenarios or grids)", "none")
    if check_runs:
        _check_runs(sw, runs)
    return sw


def _check_runs(sw: Sweep, runs: Sequence[RunSpec]) -> None:
    """Load every run's scenario with its overrides; fail naming the sweep file and the run."""
    from harness.api import prepare_scenario
    where = {"scenarios": "scenarios"}
    where.update({g.name: f"grids.{i} ({g.name})" for i, g in enumerate(sw.grids)})
    for r in runs:
        try:
            prepare_scenario(r.scenario, overrides=expand_derived(r.overrides))
        except ValueError as exc:
            ov = ", ".join(f"{k}={v!r}" for k, v in r.overrides.items()) or "no overrides"
            raise SweepError(f"{sw.source}: field '{where[r.group]}': run {r.run_id} "
                             f"({r.scenario}; {ov}): {exc}") from None


def resolve_sweep_path(name_or_path: str | Path) -> Path:
    """An existing file, or a name in ``scenarios/sweeps/`` (``.toml`` optional)."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    cand = SWEEP_DIR / (p.name if p.suffix == ".toml" else f"{p.name}.toml")
    if cand.is_file():
        return cand
    raise SweepError(f"{name_or_path}: no such sweep file (looked for {p} and {cand})")


def load_sweep(name_or_path: str | Path, *, check_runs: bool = True) -> Sweep:
    """Load and validate a sweep file (see :func:`sweep_from_dict`)."""
    path = resolve_sweep_path(name_or_path)
    raw = read_toml(path, SweepError)
    return sweep_from_dict(raw, file=str(path), check_runs=check_runs)


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------

def fly_run(scenario: str, overrides: Mapping[str, Any], out_dir: str) -> dict[str, Any]:
    """Fly one run in this process; the default job of a sweep worker.

    Returns ``{"status", "reason", "wall_time_s", "metrics"}``. An exception inside the run
    is the caller's to record (the worker records it as ``error``).
    """
    from harness.api import run_scenario
    res = run_scenario(scenario, out_dir=out_dir, overrides=overrides, plots=False)
    met = {k: v for k, v in res.metrics.items() if k != "status"}
    return {"status": res.status, "reason": res.reason, "wall_time_s": res.wall_time_s,
            "metrics": met}


def _worker(conn, run_fn) -> None:
    """Worker process: receive (index, scenario, overrides, out_dir) jobs until None or EOF."""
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
        idx, scenario, overrides, out_dir = job
        conn.send(("start", idx, None))     # the run's wall-clock limit counts from here
        t0 = time.perf_counter()
        stop = False
        try:
            out = run_fn(scenario, overrides, out_dir)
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


def execute(jobs: Sequence[tuple[str, Mapping[str, Any], str]], *, workers: int = 1,
            start_method: str = "spawn", run_timeout_s: float | None = None,
            run_fn: Callable[[str, Mapping[str, Any], str], dict] = fly_run,
            on_done: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Run jobs ``(scenario, overrides, out_dir)`` on ``workers`` processes.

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
                    sc, ov, out = jobs[idx]
                    s.job, s.started = idx, None
                    try:
                        s.conn.send((idx, sc, dict(ov), str(out)))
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


# --------------------------------------------------------------------------------------------
# Results and gates
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class GateFailure:
    """One run that failed one gate."""

    gate: str
    run_id: str
    scenario: str
    group: str
    metric: str
    value: Any
    bound: str
    reason: str
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def text(self) -> str:
        v = f"{self.value:.4g}" if isinstance(self.value, float) else repr(self.value)
        ov = ", ".join(f"{k}={x!r}" for k, x in self.overrides.items())
        return (f"GATE FAILED {self.gate}: run {self.run_id} ({self.scenario}"
                + (f"; {ov}" if ov else "") + f"): {self.metric} = {v}, gate {self.bound}"
                f" -- {self.reason}")


def evaluate_gates(table, gates: Sequence[Gate], override_keys: Sequence[str] = ()
                   ) -> list[GateFailure]:
    """Every (gate, run) pair that fails, in gate order then run order.

    ``table`` is the metrics DataFrame (or a sequence of row mappings).
    """
    rows = table.to_dict("records") if hasattr(table, "to_dict") else list(table)
    out = []
    for g in gates:
        for r in rows:
            if not g.applies(r["group"], Path(r["scenario"]).stem):
                continue
            ok, v = g.check(r)
            if not ok:
                ov = {k: r[k] for k in override_keys if k in r and _present(r[k])}
                out.append(GateFailure(g.name, r["run_id"], r["scenario"], r["group"],
                                       g.metric, v, g.bound_text(), g.reason, ov))
    return out


def _present(v: Any) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v))


def metrics_table(runs: Sequence[RunSpec], results: Sequence[dict], root: Path):
    """One row per run: base columns, every override (dotted key as column), every metric."""
    import pandas as pd
    ov_keys: list[str] = []
    for r in runs:
        for k in r.overrides:
            if k not in ov_keys:
                ov_keys.append(k)
    rows = []
    for r, res in zip(runs, results):
        row: dict[str, Any] = {
            "run_id": r.run_id, "group": r.group, "scenario": r.scenario,
            "status": res.get("status", "error"), "reason": res.get("reason", ""),
            "wall_time_s": float(res.get("wall_time_s", math.nan)),
            "run_dir": str(Path("runs") / r.run_id)}
        for k in ov_keys:
            row[k] = r.overrides.get(k)
        for k, v in (res.get("metrics") or {}).items():
            if k not in row:
                row[k] = math.nan if v is None else v
        rows.append(row)
    df = pd.DataFrame(rows)
    for k in ov_keys:     # one Parquet type per override column
        vals = [v for v in df[k] if v is not None]
        if vals and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            df[k] = pd.array([math.nan if v is None else float(v) for v in df[k]],
                             dtype="float64")
        elif vals and all(isinstance(v, bool) for v in vals):
            df[k] = pd.array(list(df[k]), dtype="boolean")
        else:
            df[k] = [None if v is None else (v if isinstance(v, str) else json.dumps(v))
                     for v in df[k]]
    metric_cols = [c for c in df.columns if c not in BASE_COLUMNS and c not in ov_keys]
    for c in metric_cols:
        df[c] = pd.to_numeric(df[c], errors="coerce")
    return df, ov_keys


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


METRICS_FILE = "metrics.parquet"
PLAN_FILE = "sweep.json"
GATES_FILE = "gates.json"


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
              run_fn: Callable[[str, Mapping[str, Any], str], dict] = fly_run) -> SweepResult:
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
        ``(scenario, overrides, out_dir) -> dict``; :func:`fly_run` unless testing the sweep
        machinery itself.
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
            "gates": [asdict(g) for g in sw.gates], "runs": [r.to_json() for r in runs]}
    from harness.sim import logs
    plan["code_commit"] = logs.git_commit()
    logs.write_json(out / PLAN_FILE, plan)
    jobs = [(r.scenario, r.scenario_overrides, str(out / "runs" / r.run_id)) for r in runs]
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
        results = execute(jobs, workers=n, start_method=start_method,
                          run_timeout_s=sw.run_timeout_s, run_fn=run_fn, on_done=on_done)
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


def load_sweep_result(out_dir: str | Path):
    """``metrics.parquet`` of a sweep directory as a DataFrame (``run_dir`` made absolute)."""
    import pandas as pd
    p = Path(out_dir)
    f = p / METRICS_FILE
    if not f.is_file():
        raise ValueError(f"{p}: not a sweep directory (no {METRICS_FILE})")
    df = pd.read_parquet(f)
    df["run_dir"] = [str(p / d) for d in df["run_dir"]]
    return df


# --------------------------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------------------------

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
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``run-sweep``.

    Returns 0 when every gate passed, 1 when any failed (each failure printed: run, KPI,
    value, gate), 2 on bad input.
    """
    args = _parser().parse_args(argv)
    if args.workers is not None and args.workers < 1:
        print(f"run-sweep: error: --workers: expected an integer >= 1, got {args.workers}",
              file=sys.stderr)
        return 2
    try:
        sw = load_sweep(args.sweep)
        res = run_sweep(sw, out_dir=args.out, workers=args.workers,
                        start_method=args.start_method, progress=not args.no_progress)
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


if __name__ == "__main__":   # python -m harness.batch.sweep
    sys.exit(main())
