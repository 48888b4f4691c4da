"""Run directories and their files: ``telemetry.parquet``, ``run.json``, ``metrics.json``.

Telemetry is written incrementally: rows are buffered in a preallocated array and flushed as
Parquet row groups every :data:`CHUNK_ROWS` rows, and the file is closed (its footer written)
however the run ends: completed, terminated, interrupted by Ctrl-C or SIGTERM, or an exception
in the loop. ``run.json`` is written when the run starts (status ``running``) and rewritten
when it ends, each time atomically (temporary file + rename), so a run directory always says
how far its run got. Only a hard kill (SIGKILL, power loss) leaves a Parquet file without its
footer; ``run.json`` then still says ``running``.

The same rows give the same bytes: the writer adds no timestamps and fixes the schema, the
compression, the encoding and the row-group size. Columns are written without dictionary
encoding: telemetry values rarely repeat, so the dictionary pass cost half the write time and
made the file larger (a 215 s run: 3.57 MB with dictionaries, 2.87 MB without).
"""
from __future__ import annotations

import datetime as _dt
import functools
import json
import math
import os
import platform
import subprocess
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from harness import resources

#: Rows per Parquet row group (and per flush): 50 s of 50 Hz telemetry.
CHUNK_ROWS = 2500
TELEMETRY_FILE = "telemetry.parquet"
RUN_FILE = "run.json"
METRICS_FILE = "metrics.json"
#: Default parent of run directories (relative to the working directory).
DEFAULT_RUNS_DIR = Path("runs")

_ARROW_TYPES = {"f8": pa.float64(), "i8": pa.int64(), "b1": pa.bool_()}


class TelemetryWriter:
    """Incremental Parquet writer for fixed columns.

    Parameters
    ----------
    path : Path
        File to write.
    columns : sequence of (name, kind)
        Column names in order and their kind: ``"f8"`` float, ``"i8"`` integer, ``"b1"`` bool.
        Every name must end in a unit suffix or be a known unitless name (checked by the caller).
    """

    def __init__(self, path: Path, columns: Sequence[tuple[str, str]]):
        for name, kind in columns:
            if kind not in _ARROW_TYPES:
                raise ValueError(f"telemetry column {name!r}: kind must be one of "
                                 f"{sorted(_ARROW_TYPES)}, got {kind!r}")
        self.path = Path(path)
        self.names = [c[0] for c in columns]
        self.kinds = [c[1] for c in columns]
        self.schema = pa.schema([(n, _ARROW_TYPES[k]) for n, k in columns])
        self._buf = np.empty((CHUNK_ROWS, len(columns)), dtype=float)
        self._n = 0
        self.rows = 0
        self._writer = pq.ParquetWriter(str(self.path), self.schema, compression="zstd",
                                        use_dictionary=False, write_statistics=True)

    def append(self, row: Sequence[float]) -> None:
        """Add one row (values in column order; booleans and integers as numbers)."""
        self._buf[self._n] = row
        self._n += 1
        if self._n == CHUNK_ROWS:
            self.flush()

    def flush(self) -> None:
        """Write buffered rows as one row group."""
        if self._n == 0 or self._writer is None:
            return
        block = self._buf[: self._n]
        arrays = []
        for j, kind in enumerate(self.kinds):
            col = block[:, j]
            if kind == "f8":
                arrays.append(pa.array(col, type=pa.float64()))
            elif kind == "i8":
                arrays.append(pa.array(col.astype(np.int64), type=pa.int64()))
            else:
                arrays.append(pa.array(col != 0.0, type=pa.bool_()))
        self._writer.write_table(pa.Table.from_arrays(arrays, schema=self.schema),
                                 row_group_size=CHUNK_ROWS)
        self.rows += self._n
        self._n = 0

    def close(self) -> None:
        """Flush and write the footer (safe to call twice)."""
        if self._writer is None:
            return
        try:
            self.flush()
        finally:
            self._writer.close()
            self._writer = None


def new_run_dir(scenario_name: str, parent: Path | None = None,
                now: _dt.datetime | None = None) -> Path:
    """Create ``parent/<scenario>-<YYYYmmdd-HHMMSS>[-N]``, never reusing an existing name."""
    parent = Path(DEFAULT_RUNS_DIR if parent is None else parent)
    parent.mkdir(parents=True, exist_ok=True)
    stamp = (now or _dt.datetime.now()).strftime("%Y%m%d-%H%M%S")
    base = f"{scenario_name}-{stamp}"
    for n in range(0, 10000):
        cand = parent / (base if n == 0 else f"{base}-{n}")
        try:
            cand.mkdir()
            return cand
        except FileExistsError:
            continue
    raise RuntimeError(f"could not create a new run directory under {parent}")


def prepare_out_dir(out_dir: Path) -> Path:
    """Use ``out_dir`` as given (``--out``): create it; refuse one that already holds a run."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for f in (TELEMETRY_FILE, RUN_FILE):
        if (out_dir / f).exists():
            raise ValueError(f"--out {out_dir}: already holds {f}; choose a new directory "
                             "(runs are never overwritten)")
    return out_dir


def _json_safe(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return _json_safe(obj.item())
    return obj


def write_json(path: Path, data: dict) -> None:
    """Write JSON atomically (NaN/inf become null)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as fh:
        json.dump(_json_safe(data), fh, indent=2, sort_keys=False, allow_nan=False)
        fh.write("\n")
    os.replace(tmp, path)


def metric_values(metrics: dict[str, Any]) -> dict[str, Any]:
    """Metrics as ``metrics.json`` gives them back, so that a run's result and its directory
    agree: every number a Python ``float`` or ``int`` (no numpy scalars), an undefined or
    non-finite value NaN (the file's ``null``), other values (``status``) as they are."""
    out = {}
    for k, v in metrics.items():
        if isinstance(v, (np.floating, np.integer, np.bool_)):
            v = v.item()
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            v = math.nan
        out[str(k)] = v
    return out


def read_metrics(run_dir: Path) -> dict[str, Any]:
    """``metrics.json`` of a run directory through :func:`metric_values` (``{}`` if absent)."""
    path = Path(run_dir) / METRICS_FILE
    return metric_values(json.loads(path.read_text())) if path.is_file() else {}


def git_commit(repo: Path | None = None) -> str:
    """``git rev-parse HEAD`` of the code, or ``'unknown'`` outside a git checkout.

    With no ``repo``, the code's own checkout; an installed wheel has none, and says
    ``'installed yak54-smc-harness <version> (no git checkout)'`` instead: asking git from
    ``site-packages`` would give the commit of whatever repository holds the virtualenv.
    """
    if repo is None:
        repo = resources.source_checkout()
        if repo is None:
            return (f"installed {resources.DISTRIBUTION} {resources.installed_version()} "
                    f"(no git checkout)")
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"


def versions() -> dict[str, str]:
    """Versions of this package, JSBSim and the numerical stack (a new dict each call)."""
    return dict(_versions())


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str], ...]:
    # looked up once per process: the metadata scan took 17-30 ms, paid on every run of a
    # sweep worker, and installed versions do not change while a process runs
    out = [("python", platform.python_version())]
    for dist in ("yak54-smc-harness", "jsbsim", "numpy", "pandas", "pyarrow", "scipy"):
        try:
            out.append((dist, metadata.version(dist)))
        except metadata.PackageNotFoundError:
            out.append((dist, "unknown"))
    return tuple(out)
