"""The thesis's flight-test programme: every scenario file (chapters 4, 6, 7) plus the
variants the comparison needs (:data:`VARIANTS`), flown through the one executor of the
project (:func:`harness.batch.executor.execute`), so a run that raises, kills its worker or
hangs is recorded (``error``, ``crashed``, ``timeout``) exactly as in a sweep.

Each run's record carries its ``metrics.json``: every KPI of the :mod:`harness.kpi`
registry, the programme's own (reach points, the circles' standing offset, the 3-D runs'
manoeuvre, steady and recovery figures) included.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.batch.executor import execute
from harness.config.scenario import list_scenarios
from harness.sim.logs import RUN_FOLDER_FILES

#: Extra runs the comparison needs: (label, scenario, overrides, why).
VARIANTS: tuple[tuple[str, str, dict, str], ...] = (
    ("sim_vs_flight_straight_cy0_0", "sim_vs_flight_straight", {"faults.cy0": 0.0},
     "section 6.5 without its Cy0 = -0.013, to show what the coefficient changes"),
)


@dataclass(frozen=True)
class ProgrammeRun:
    """One run of the programme: a label (unique), its scenario and overrides."""

    label: str
    scenario: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    note: str = ""


def programme(only: Sequence[str] | None = None) -> list[ProgrammeRun]:
    """Every scenario file, then the variants; ``only`` keeps the labels (or scenarios) named."""
    runs = [ProgrammeRun(name, name, {}, desc) for name, desc in list_scenarios()]
    runs += [ProgrammeRun(lbl, sc, dict(ov), why) for lbl, sc, ov, why in VARIANTS]
    if only:
        want = set(only)
        unknown = want - {r.label for r in runs} - {r.scenario for r in runs}
        if unknown:
            raise ValueError(f"thesis-report --only: no run named {sorted(unknown)}; "
                             f"expected some of {[r.label for r in runs]}")
        runs = [r for r in runs if r.label in want or r.scenario in want]
    return runs


def record(run: ProgrammeRun, out_dir: str | Path, result: Mapping[str, Any]) -> dict[str, Any]:
    """The report's record of one run from the executor's result."""
    return {"label": run.label, "scenario": run.scenario, "overrides": dict(run.overrides),
            "note": run.note, "out_dir": str(out_dir),
            "status": result.get("status", "error"), "reason": result.get("reason", ""),
            "description": result.get("description", ""),
            "thesis_section": result.get("thesis_section", ""),
            "metrics": dict(result.get("metrics") or {}),
            "figures": list(result.get("figures") or []),
            "wall_time_s": float(result.get("wall_time_s", float("nan")))}


def run_programme(runs: Sequence[ProgrammeRun], out_dir: str | Path, workers: int | None = None,
                  plots: bool = True,
                  progress: Callable[[int, int, dict], None] | None = None, *,
                  run_timeout_s: float | None = None, kpi_modules: Sequence[str] = (),
                  start_method: str = "spawn") -> list[dict[str, Any]]:
    """Fly the runs on worker processes; records in programme order.

    Parameters
    ----------
    runs : sequence of ProgrammeRun
    out_dir : path
        ``out_dir/runs/<label>/`` receives each run (an earlier run of the same label there
        is replaced: its files, :data:`harness.sim.logs.RUN_FOLDER_FILES`; anything else
        in the folder is left).
    workers : int, optional
        Worker processes (default: the machine's cores, at most one per run).
    plots : bool
        Write each run's figures.
    progress : callable, optional
        ``progress(done, total, record)`` after each run.
    run_timeout_s : float, optional
        Wall-clock limit of one run, s (a run over it is recorded ``timeout``).
    kpi_modules : sequence of str
        The user's KPI modules, loaded in every worker (their KPIs land in the records).
    """
    import os
    out = Path(out_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    dirs = [out / "runs" / r.label for r in runs]
    for d in dirs:      # an earlier run there is replaced: its files, not anything else
        for name in RUN_FOLDER_FILES:
            if (d / name).is_file():
                (d / name).unlink()
    if not runs:
        return []
    n = max(1, min(workers or os.cpu_count() or 1, len(runs)))
    # longest first, so that the long 3-D and circle runs do not finish last
    order = sorted(range(len(runs)), key=lambda i: -_expected_cost(runs[i]))
    opts = {"plots": plots, "kpi_modules": list(kpi_modules)}
    jobs = [(runs[i].scenario, dict(runs[i].overrides), str(dirs[i]), opts) for i in order]
    done = {"n": 0}

    def on_done(j: int, res: dict) -> None:
        done["n"] += 1
        if progress is not None:
            i = order[j]
            progress(done["n"], len(runs), record(runs[i], dirs[i], res))

    results = execute(jobs, workers=n, start_method=start_method, run_timeout_s=run_timeout_s,
                      on_done=on_done)
    by_index = {i: res for i, res in zip(order, results)}
    return [record(runs[i], dirs[i], by_index[i]) for i in range(len(runs))]


def _expected_cost(run: ProgrammeRun) -> float:
    try:
        from harness.api import prepare_scenario
        return prepare_scenario(run.scenario, overrides=dict(run.overrides)).sim.duration_s
    except ValueError:
        return 0.0
