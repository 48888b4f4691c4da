"""The thesis's targets as a sweep gate (``thesis_targets = true`` in a sweep file).

``thesis-report`` judges every run of the programme against its targets in
:mod:`harness.thesis.targets` (the thesis's number and tolerance) and our pinned band of each
known difference (``harness/thesis/pins.json``). The CI sweep flies the same scenario files
but gated only some of those targets: a regression that turned a report verdict to FAIL (the
roll loop's lead gain halved: straight_108m's peak bank 29.0 -> 30.6 deg against the thesis's
25 deg + 4.6) passed every CI gate. With this option each run of the sweep's ``scenarios``
(the files as they are, the report's runs) is compared as the report compares it, and every
FAIL row, and every ordering claim the runs decide that FAILs, is a :class:`GateFailure`.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from .gates import GateFailure

#: The gate name of a thesis-target failure.
GATE = "thesis_targets"


class _Shown(str):
    """The report's own text of a value ('30.6 deg'), shown as it is, not quoted."""

    def __repr__(self) -> str:
        return str(self)


#: Columns of a sweep table that are not the run's metrics.
_RUN_COLUMNS = ("run_id", "group", "scenario", "status", "reason", "run_dir", "wall_time_s",
                "variant", "draw", "metrics_notes")


def _shipped(scenario: str) -> bool:
    """Whether ``scenario`` (as a sweep names it) is the shipped file of its name: a user's
    own ``my/straight_108m.toml`` is not the flight the thesis's targets describe."""
    from harness.config.scenario import SCENARIO_DIR, resolve_scenario_path
    stem = Path(scenario).stem
    try:
        return (resolve_scenario_path(scenario).resolve()
                == (SCENARIO_DIR / f"{stem}.toml").resolve())
    except ValueError:
        return False


def records(table) -> list[dict[str, Any]]:
    """The ``scenarios`` runs of a sweep table that fly a shipped scenario file, as the
    report's records (label = scenario)."""
    rows = table.to_dict("records") if hasattr(table, "to_dict") else list(table)
    out = []
    for r in rows:
        if (r.get("group") != "scenarios" or r.get("status") == "not run"
                or not _shipped(str(r["scenario"]))):
            continue
        stem = Path(str(r["scenario"])).stem
        metrics = {k: (None if isinstance(v, float) and math.isnan(v) else v)
                   for k, v in r.items() if k not in _RUN_COLUMNS}
        out.append({"label": stem, "scenario": stem, "status": r.get("status"),
                    "reason": r.get("reason", "") or "", "metrics": metrics,
                    "run_id": r.get("run_id", "")})
    return out


def evaluate_thesis_targets(table) -> list[GateFailure]:
    """Every report row of the table's ``scenarios`` runs whose verdict is FAIL."""
    from harness.thesis.compare import compare, compare_orderings
    recs = records(table)
    by_label = {r["label"]: r for r in recs}
    out = []
    for label, rows in compare(recs).items():
        rec = by_label[label]
        for row in rows:
            if row.verdict.startswith("FAIL"):
                band = f", our pinned band {row.pinned}" if row.pinned not in ("-", "") else ""
                out.append(GateFailure(
                    GATE, rec["run_id"], rec["scenario"], "scenarios", row.quantity,
                    _Shown(row.ours), f"thesis {row.thesis} ({row.source}), tolerance "
                    f"{row.tolerance}{band}: {row.verdict}", row.reason))
    for row in compare_orderings(recs):
        if row.verdict.startswith("FAIL"):
            out.append(GateFailure(GATE, "-", row.quantity, "scenarios", row.quantity,
                                   _Shown(row.ours), f"ordering ({row.source}): {row.verdict}",
                                   row.reason))
    return out
