"""The sweep's results table: ``metrics.parquet``, one row per run (run id, group, scenario,
status, reason, wall time, run folder, a Monte Carlo sweep's draw and variant, every override
as a column, every metric)."""
from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from harness.config.engine import path_argument

from .schema import RunSpec

#: Columns every metrics row has before the override and metric columns.
#: The metrics' notes (``metrics.json``'s ``metrics_notes``: why a metric is undefined),
#: kept as text in the table.
NOTES_COLUMN = "metrics_notes"
BASE_COLUMNS = ("run_id", "group", "scenario", "status", "reason", "wall_time_s", "run_dir")

#: Columns of a sweep with ``montecarlo`` blocks, after the base columns: the draw index
#: (the same for every variant flown on that draw) and the variant's name.
MC_COLUMNS = ("draw", "variant")

#: Columns that differ between two flights of the same sweep (not part of its result).
WALL_COLUMNS = ("wall_time_s",)

#: Largest integer every float64 holds exactly (2**53); an override column with larger
#: integers is stored as integers.
FLOAT_EXACT_INT = 2 ** 53

METRICS_FILE = "metrics.parquet"
PLAN_FILE = "sweep.json"
GATES_FILE = "gates.json"


def metrics_table(runs: Sequence[RunSpec], results: Sequence[dict], root: Path):
    """One row per run: base columns, every override (dotted key as column), every metric."""
    import pandas as pd
    ov_keys: list[str] = []
    for r in runs:
        for k in r.overrides:
            if k not in ov_keys:
                ov_keys.append(k)
    mc = any(r.draw is not None for r in runs)
    rows = []
    for r, res in zip(runs, results):
        row: dict[str, Any] = {
            "run_id": r.run_id, "group": r.group, "scenario": r.scenario,
            "status": res.get("status", "error"), "reason": res.get("reason", ""),
            "wall_time_s": float(res.get("wall_time_s", math.nan)),
            "run_dir": str(Path("runs") / r.run_id)}
        if mc:
            row["draw"] = -1 if r.draw is None else r.draw
            row["variant"] = r.variant
        for k in ov_keys:
            row[k] = r.overrides.get(k)
        for k, v in (res.get("metrics") or {}).items():
            if k not in row:
                row[k] = math.nan if v is None else v
        rows.append(row)
    df = pd.DataFrame(rows)
    for k in ov_keys:     # one Parquet type per override column
        raw = [row[k] for row in rows]            # as given (the frame made ints with None floats)
        vals = [v for v in raw if v is not None]
        if vals and all(isinstance(v, int) and not isinstance(v, bool) for v in vals) \
                and any(abs(v) > FLOAT_EXACT_INT for v in vals):
            # integers a float cannot hold exactly (a Monte Carlo draw's 63-bit sim.seed):
            # kept as integers, so that a run can be flown again from its row
            df[k] = pd.array(raw, dtype="Int64")
        elif vals and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                          for v in vals):
            df[k] = pd.array([math.nan if v is None else float(v) for v in raw],
                             dtype="float64")
        elif vals and all(isinstance(v, bool) for v in vals):
            df[k] = pd.array(raw, dtype="boolean")
        else:
            df[k] = [None if v is None else (v if isinstance(v, str) else json.dumps(v))
                     for v in raw]
    metric_cols = [c for c in df.columns if c not in BASE_COLUMNS and c not in ov_keys
                   and c not in MC_COLUMNS and c != NOTES_COLUMN]
    if NOTES_COLUMN in df.columns:   # text: why a metric is undefined (it became NaN here)
        df[NOTES_COLUMN] = [v if isinstance(v, str) else None for v in df[NOTES_COLUMN]]
    for c in metric_cols:
        df[c] = pd.to_numeric(df[c], errors="coerce")
    return df, ov_keys


def load_sweep_result(out_dir: str | Path):
    """``metrics.parquet`` of a sweep directory as a DataFrame (``run_dir`` made absolute)."""
    import pandas as pd
    p = path_argument("load_sweep_result: out_dir", out_dir)
    f = p / METRICS_FILE
    if not f.is_file():
        if p.exists() and not p.is_dir():
            raise ValueError(f"{p}: not a sweep directory (a file; expected the folder a sweep "
                             f"wrote, which holds {METRICS_FILE})")
        if not p.is_dir():
            raise ValueError(f"{p}: not a sweep directory (it does not exist)")
        if (p / PLAN_FILE).is_file():          # a sweep stopped before its table was written
            raise ValueError(f"{p}: the sweep has no {METRICS_FILE} yet; run-sweep --resume "
                             f"{p} writes it from its journal (and flies what is missing)")
        raise ValueError(f"{p}: not a sweep directory (no {METRICS_FILE})")
    try:
        df = pd.read_parquet(f)
    except Exception as exc:    # noqa: BLE001 - pyarrow's many kinds of "not Parquet"
        raise ValueError(f"{f}: not a readable Parquet table ({type(exc).__name__}: "
                         f"{exc})") from None
    missing = [c for c in ("run_id", "status", "run_dir") if c not in df.columns]
    if missing:
        raise ValueError(f"{f}: expected a sweep's table (columns run_id, status, run_dir, "
                         f"...), but it has no {', '.join(missing)}")
    df["run_dir"] = [str((p / d).resolve()) for d in df["run_dir"]]
    return df
