"""Measures the KPIs are made of: pure functions of telemetry arrays and frames,
and the constants the thesis programme's KPIs share (targets import them from here)."""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from guidance.units import RAD2DEG
from harness.config.kpi_defaults import SETTLE_MIN_S  # noqa: F401  (re-exported)

#: Fraction of the engaged run that the default steady-state window covers (its last third).
STEADY_FRACTION = 1.0 / 3.0
#: |s1| the thesis designs the straight law to keep near the origin (section 6.3.3, "sliding
#: accuracy of 0.1"); a run "reaches" a sliding surface when it is this close.
S1_ACCURACY = 0.1
#: A run "reaches" the surface when |s1| <= this (the sliding accuracy, section 6.3.3).
REACH_S1 = S1_ACCURACY
#: Band of the ``converged`` outcome: |ye| at the end of the run below this, m (the 10 m band
#: of the thesis's straight-path flights, section 6.4.1).
CONVERGED_BAND_M = 10.0
#: Where a run settles after each manoeuvre start, s: errors are "steady" this long after
#: the latest leg change (the thesis's 3-D path changes "every few seconds").
STEADY_AFTER_LEG_S = 20.0
#: A recovery "to zero" read off a plot scaled by the initial error: within 10 % of it.
RECOVERY_FRACTION = 0.10
#: Statuses of a run whose end is the end of the scenario; any other (terminated,
#: interrupted, error, ...) has no steady window and no settle time.
COMPLETED = "completed"


class Undefined(float):
    """NaN that carries the reason it is undefined (``metrics_notes`` of ``metrics.json``)."""

    reason: str

    def __new__(cls, reason: str) -> "Undefined":
        v = super().__new__(cls, math.nan)
        v.reason = reason
        return v


def undefined(reason: str) -> float:
    """A KPI value that is NaN for a stated reason (recorded in ``metrics_notes``)."""
    return Undefined(reason)

# --------------------------------------------------------------------------------------------
# Helpers (pure functions of arrays)
# --------------------------------------------------------------------------------------------

def _engaged(df: pd.DataFrame) -> pd.DataFrame:
    """Rows from guidance engagement on."""
    if len(df) == 0:
        return df
    if "guidance_engaged" in df.columns:
        on = df["guidance_engaged"].to_numpy(dtype=bool)
        if not on.any():
            return df.iloc[0:0]
        return df.iloc[int(np.argmax(on)):]
    return df


def _engaged_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The engaged rows (every row with ``guidance_engaged`` true; all rows without it)."""
    return df[df["guidance_engaged"]] if "guidance_engaged" in df.columns else df


def engage_time_s(df: pd.DataFrame) -> float:
    """Run time at which guidance engaged, s (NaN if it never did).

    The time of the lateral-guidance step that engaged (``lat_guidance_t_s`` of the first
    engaged row) when the log has it, since that step need not fall on a telemetry tick;
    else the first engaged row's ``t_s``.
    """
    e = _engaged(df)
    if not len(e):
        return math.nan
    if "lat_guidance_t_s" in e.columns and math.isfinite(e["lat_guidance_t_s"].iloc[0]):
        return float(e["lat_guidance_t_s"].iloc[0])
    return float(e["t_s"].iloc[0])


def settle_time_s(t_s: np.ndarray, err: np.ndarray, threshold: float,
                  min_inside_s: float = 0.0) -> float:
    """Time from ``t_s[0]`` until ``|err|`` stays below ``threshold`` to the end, s.

    It is the time of the first sample after the last one with ``|err| >= threshold``
    (0 if none is). It is undefined (NaN, with the reason: :func:`undefined`) when the last
    sample is not below (it never settled) or when the run is inside the band for less than
    ``min_inside_s`` before its last sample (it entered the band at the end and has not shown
    that it stays: a limit cycle caught on its way through the band).
    """
    t_s = np.asarray(t_s, dtype=float)
    bad = ~(np.abs(np.asarray(err, dtype=float)) < threshold)   # NaN counts as not settled
    if len(t_s) == 0:
        return math.nan
    if bad[-1]:
        return undefined(f"outside the {threshold:g} m band at the end of the run")
    if not bad.any():
        return 0.0
    last_bad = int(np.flatnonzero(bad)[-1])
    inside = float(t_s[-1] - t_s[last_bad + 1])
    if inside < min_inside_s:
        return undefined(f"inside the {threshold:g} m band only for the last {inside:.1f} s "
                         f"of the run (settle_min_s = {min_inside_s:g} s): not settled")
    return float(t_s[last_bad + 1] - t_s[0])


def overshoot_m(err: np.ndarray) -> float:
    """Largest excursion on the far side of the path after the first crossing, m (≥ 0).

    The near side is the sign of the first non-zero error; 0 if the path is never crossed.
    """
    e = np.asarray(err, dtype=float)
    e = e[np.isfinite(e)]
    nz = np.flatnonzero(e != 0.0)
    if len(nz) == 0:
        return 0.0
    side = math.copysign(1.0, e[nz[0]])
    far = side * e < 0.0
    if not far.any():
        return 0.0
    return float(np.max(-side * e[int(np.argmax(far)):]))


def steady_window(df: pd.DataFrame, window_s: Sequence[float] | None) -> pd.DataFrame:
    """Rows of the steady-state window: ``[start, end]`` s of run time, or the last third of
    the engaged run when ``window_s`` is None."""
    e = _engaged(df)
    if len(e) == 0:
        return e
    t = e["t_s"].to_numpy()
    if window_s is None:
        t1 = t[-1]
        t0 = t1 - STEADY_FRACTION * (t1 - t[0])
    else:
        t0, t1 = window_s
    return e[(t >= t0) & (t <= t1)]


def reach_point(t_s, ye_m, chie_rad, lam_per_m: float, s1_max: float = REACH_S1):
    """First sample where the linear surface |χe + λ ye| <= ``s1_max`` (χe unwrapped), or None.

    χe is unwrapped along the run so that a course error beyond 180° stays beyond it, as
    the thesis's phase portraits show it (Fig. 4.8: 209°). Returns (t_s, ye_m, chie_deg).
    """
    chi = np.unwrap(np.asarray(chie_rad, dtype=float))
    ye = np.asarray(ye_m, dtype=float)
    hit = np.flatnonzero(np.abs(chi + lam_per_m * ye) <= s1_max)
    if not len(hit):
        return None
    i = int(hit[0])
    return float(t_s[i]), float(ye[i]), float(chi[i] * RAD2DEG)


def leg_change_times(e: pd.DataFrame) -> np.ndarray:
    """Run times at which the active segment changed (rows of ``e``), s."""
    leg = e["leg"].to_numpy()
    idx = np.flatnonzero(np.diff(leg) != 0) + 1
    return e["t_s"].to_numpy()[idx]


def _max_abs(x) -> float:
    a = np.abs(np.asarray(x, dtype=float))
    a = a[np.isfinite(a)]
    return float(a.max()) if len(a) else math.nan


def _rms(x) -> float:
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    return float(np.sqrt(np.mean(a * a))) if len(a) else math.nan


def _finite_max(a) -> float:
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    return float(a.max()) if len(a) else math.nan


def _finite_min(a) -> float:
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    return float(a.min()) if len(a) else math.nan


def _since_engaged(e: pd.DataFrame, df: pd.DataFrame, col: str, threshold: float,
                   min_inside_s: float = 0.0) -> float:
    """Settle time of ``col`` counted from the engagement instant, s (see
    :func:`settle_time_s`; an undefined one keeps its reason). A run inside the band at
    every engaged sample settled at the engagement: 0, not the engagement's offset to the
    first telemetry tick after it (it read 0.01 s)."""
    t = e["t_s"].to_numpy(dtype=float)
    v = settle_time_s(t, e[col].to_numpy(dtype=float), threshold, min_inside_s)
    return v if math.isnan(v) or v == 0.0 else v + (t[0] - engage_time_s(df))
