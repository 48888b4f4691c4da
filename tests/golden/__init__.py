"""Golden telemetry: one short run of each law family, stored small, compared shape first.

As JSBSim's ``FindDifferences(ref, other, tol)`` golden CSVs do for whole runs, a short
flight of each law family -- straight (6.34), circle (6.35), 3-D MIMO (7.x) -- is stored as a
decimated subset of its telemetry (:data:`COLUMNS` every :data:`DECIMATE` rows: 5 Hz) in
``tests/golden/<case>.parquet``. :func:`compare` checks the shape, the column set and the
time index first (a truncated or resampled run fails there, not by luck of ``any``), then
every value with the named tolerance of its column (:data:`TOLERANCES`) and ``all``.

Regenerate (after a change meant to move the flight, e.g. an inner-loop retune)::

    python -m tests.golden --write
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

#: Folder of the golden files.
GOLDEN_DIR = Path(__file__).parent
#: The command that rewrites them (named by every failure).
REGENERATE = "python -m tests.golden --write"
#: Keep every this many telemetry rows (50 Hz -> 5 Hz): small files, every loop still seen.
DECIMATE = 10


@dataclass(frozen=True)
class Case:
    """One golden flight: a scenario flown for ``duration_s`` with its own seed."""

    name: str
    scenario: str
    duration_s: float
    why: str


#: One short run of each law family (~15 s of simulated flight each).
CASES: tuple[Case, ...] = (
    Case("straight", "straight_108m", 15.0, "(6.34) from 108 m: the reaching and sliding "
         "phase, the peak roll reference near ye = 55 m"),
    Case("circle", "circle_800m_6_35", 15.0, "(6.35) on the 800 m circle in a 5 m/s wind: the "
         "feed-forward bank and the yaw channel in a steady turn"),
    Case("3d", "3d_nominal", 15.0, "the 3-D MIMO law from 30 m off: both sliding variables, "
         "the pitch reference and the load-factor path"),
)

#: Columns kept: time, the guidance errors and sliding variables, the references, the
#: attitude, the surfaces commanded, position and speed, and the discrete state.
COLUMNS: tuple[str, ...] = (
    "t_s", "north_m", "east_m", "alt_m", "vg_m_s", "tas_m_s", "phi_rad", "theta_rad", "psi_rad",
    "ye_m", "chie_rad", "ze_m", "gammae_rad", "s1", "s2", "phi_ref_rad", "theta_ref_rad",
    "aileron_cmd_rad", "elevator_cmd_rad", "rudder_cmd_rad", "throttle_cmd", "leg",
    "guidance_engaged",
)

# Tolerances. On the platform that wrote the files the run is deterministic (one seed spawns
# every noise source; JSBSim is seeded) and the values are bit-identical. Another platform
# (libm, compiler, CPU) may round JSBSim's and numpy's transcendental functions differently in
# the last bit; a stable closed loop carries such an error a few decades at most over 15 s.
# The tolerances below are that allowance: far above 1e-16 relative, far below anything a
# change of the code could move (a millimetre, a thousandth of a degree).
#: Relative part of every float comparison.
REL_TOL = 1e-7
#: Absolute tolerance of a position or distance, m (10 micrometres).
DIST_ATOL_M = 1e-5
#: Absolute tolerance of a speed, m/s.
SPEED_ATOL_M_S = 1e-6
#: Absolute tolerance of an angle or angle command, rad (about 6e-6 deg).
ANGLE_ATOL_RAD = 1e-7
#: Absolute tolerance of a dimensionless quantity (sliding variables, throttle).
UNIT_ATOL = 1e-7
#: The time index is counted in integer ticks (scheduler): it must be equal, not close.
TIME_ATOL_S = 0.0


def _atol(col: str) -> float | None:
    """Absolute tolerance of a column; None: compared exactly (integers, flags, time)."""
    if col == "t_s":
        return TIME_ATOL_S
    if col in ("leg", "guidance_engaged"):
        return None
    if col.endswith("_rad"):
        return ANGLE_ATOL_RAD
    if col.endswith("_m_s"):
        return SPEED_ATOL_M_S
    if col.endswith("_m"):
        return DIST_ATOL_M
    return UNIT_ATOL


#: The tolerance of each column (None: exact).
TOLERANCES: Mapping[str, float | None] = {c: _atol(c) for c in COLUMNS}


def golden_path(case: Case) -> Path:
    return GOLDEN_DIR / f"{case.name}.parquet"


def fly(case: Case, out_dir: str | Path) -> pd.DataFrame:
    """The case's decimated telemetry (flown into ``out_dir``, no figures)."""
    from harness.api import run_scenario
    res = run_scenario(case.scenario, out_dir=Path(out_dir),
                       overrides={"sim.duration_s": case.duration_s}, plots=False)
    if res.status != "completed":
        raise RuntimeError(f"golden {case.name}: {case.scenario} ended {res.status}")
    df = pd.read_parquet(Path(out_dir) / "telemetry.parquet", columns=list(COLUMNS))
    return df.iloc[::DECIMATE].reset_index(drop=True)


def compare(golden: pd.DataFrame, got: pd.DataFrame, name: str = "") -> list[str]:
    """Differences of ``got`` from ``golden`` (empty: equal within :data:`TOLERANCES`).

    Shape, columns and the time index first: when they differ, the values are not compared.
    """
    where = f"golden {name}: " if name else ""
    hint = f" (if the change is meant, regenerate: {REGENERATE})"
    if list(got.columns) != list(golden.columns):
        return [f"{where}columns {list(got.columns)} != golden {list(golden.columns)}{hint}"]
    if got.shape != golden.shape:
        return [f"{where}shape {got.shape} != golden {golden.shape} (rows: a run cut short or "
                f"resampled){hint}"]
    t, t0 = got["t_s"].to_numpy(float), golden["t_s"].to_numpy(float)
    if not np.array_equal(t, t0):
        i = int(np.flatnonzero(t != t0)[0])
        return [f"{where}time index differs first at row {i}: {t[i]!r} != {t0[i]!r}{hint}"]
    out = []
    for c in COLUMNS[1:]:
        a, b = got[c].to_numpy(), golden[c].to_numpy()
        tol = TOLERANCES[c]
        if tol is None:
            bad = a != b
        else:
            a, b = a.astype(float), b.astype(float)
            nan_a, nan_b = np.isnan(a), np.isnan(b)
            close = np.isclose(a, b, rtol=REL_TOL, atol=tol, equal_nan=True)
            bad = ~close | (nan_a != nan_b)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            worst = (float(np.nanmax(np.abs(a.astype(float) - b.astype(float))))
                     if tol is not None else math.nan)
            out.append(f"{where}{c}: {int(bad.sum())} of {len(a)} rows differ, first at "
                       f"t = {t[i]:g} s ({a[i]!r} != golden {b[i]!r}; largest |diff| "
                       f"{worst:.3g}, tolerance {tol!r} + {REL_TOL:g} rel){hint}")
    return out


def write(out_root: str | Path) -> list[Path]:
    """Fly every case and write its golden file; returns the paths."""
    paths = []
    for case in CASES:
        df = fly(case, Path(out_root) / case.name)
        p = golden_path(case)
        df.to_parquet(p, index=False, compression="zstd")
        paths.append(p)
    return paths
