"""Run metrics: pure functions of the telemetry DataFrame.

All metrics use the errors as guidance saw them (columns ``ye_m``, ``chie_rad``, ``ze_m``,
``s1``, ``s2``), from the instant guidance engaged (first row with ``guidance_engaged`` true;
the first row if the column is absent). Times are seconds since engagement unless the name
says otherwise. A metric that has nothing to measure is NaN (``null`` in ``metrics.json``).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

#: Fraction of the engaged run that the default steady-state window covers (its last third).
STEADY_FRACTION = 1.0 / 3.0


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


def settle_time_s(t_s: np.ndarray, err: np.ndarray, threshold: float) -> float:
    """Time from ``t_s[0]`` until ``|err|`` stays below ``threshold`` to the end, s.

    It is the time of the first sample after the last one with ``|err| >= threshold``
    (0 if none is, NaN if the last sample is not below: it never settled).
    """
    t_s = np.asarray(t_s, dtype=float)
    bad = ~(np.abs(np.asarray(err, dtype=float)) < threshold)   # NaN counts as not settled
    if len(t_s) == 0 or bad[-1]:
        return math.nan
    if not bad.any():
        return 0.0
    last_bad = int(np.flatnonzero(bad)[-1])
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


def _max_abs(x) -> float:
    a = np.abs(np.asarray(x, dtype=float))
    a = a[np.isfinite(a)]
    return float(a.max()) if len(a) else math.nan


def _rms(x) -> float:
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    return float(np.sqrt(np.mean(a * a))) if len(a) else math.nan


def compute_metrics(df: pd.DataFrame, *, settle_threshold_m: float = 10.0,
                    steady_window_s: Sequence[float] | None = None,
                    vertical: bool | None = None) -> dict[str, float]:
    """Metrics of one run.

    Parameters
    ----------
    df : DataFrame
        Telemetry with at least ``t_s``, ``ye_m``, ``phi_ref_rad`` (and ``s1``, ``ze_m``,
        ``s2``, ``theta_ref_rad``, ``guidance_engaged`` when present).
    settle_threshold_m : float
        Band of ``settle_time_10m_s``, m (10 m in the thesis's flights).
    steady_window_s : [start, end] or None
        Steady-state window in run time, s; None is the last third of the engaged run.
    vertical : bool or None
        Whether to add the vertical metrics; None adds them when ``s2`` has finite values.

    Returns
    -------
    dict
        ``settle_time_10m_s`` (s after engagement until |ye| stays below the band),
        ``max_abs_phi_ref_deg``, ``ye_at_max_phi_ref_m`` (signed ye at the first sample of
        the peak |φ_ref|), ``overshoot_m``, ``steady_ye_rms_m``, ``steady_ye_max_m``,
        ``max_abs_s1``, ``engage_time_s``; with ``vertical``: ``settle_time_ze_s``
        (same band on ze), ``max_abs_ze_m``, ``overshoot_ze_m``, ``steady_ze_rms_m``,
        ``steady_ze_max_m``, ``max_abs_s2``, ``max_abs_theta_ref_deg``.
    """
    e = _engaged(df)
    out: dict[str, float] = {"engage_time_s": engage_time_s(df),
                             "settle_threshold_m": float(settle_threshold_m)}
    if len(e) == 0:
        keys = ["settle_time_10m_s", "max_abs_phi_ref_deg", "ye_at_max_phi_ref_m",
                "overshoot_m", "steady_ye_rms_m", "steady_ye_max_m", "max_abs_s1"]
        out.update({k: math.nan for k in keys})
        return out
    t = e["t_s"].to_numpy(dtype=float)
    t0 = out["engage_time_s"]
    ye = e["ye_m"].to_numpy(dtype=float)
    # settle_time_s counts from t[0]; shift to the engagement instant
    out["settle_time_10m_s"] = settle_time_s(t, ye, settle_threshold_m) + (t[0] - t0)
    phi_ref = np.abs(e["phi_ref_rad"].to_numpy(dtype=float))
    if np.isfinite(phi_ref).any():
        i = int(np.nanargmax(phi_ref))
        out["max_abs_phi_ref_deg"] = math.degrees(float(phi_ref[i]))
        out["ye_at_max_phi_ref_m"] = float(ye[i])
    else:
        out["max_abs_phi_ref_deg"] = out["ye_at_max_phi_ref_m"] = math.nan
    out["overshoot_m"] = overshoot_m(ye)
    st = steady_window(df, steady_window_s)
    out["steady_ye_rms_m"] = _rms(st["ye_m"])
    out["steady_ye_max_m"] = _max_abs(st["ye_m"])
    out["max_abs_s1"] = _max_abs(e["s1"]) if "s1" in e.columns else math.nan
    if vertical is None:
        vertical = "s2" in e.columns and bool(np.isfinite(e["s2"].to_numpy(dtype=float)).any())
    if vertical:
        ze = e["ze_m"].to_numpy(dtype=float)
        out["settle_time_ze_s"] = settle_time_s(t, ze, settle_threshold_m) + (t[0] - t0)
        out["max_abs_ze_m"] = _max_abs(ze)
        out["overshoot_ze_m"] = overshoot_m(ze)
        out["steady_ze_rms_m"] = _rms(st["ze_m"])
        out["steady_ze_max_m"] = _max_abs(st["ze_m"])
        out["max_abs_s2"] = _max_abs(e["s2"]) if "s2" in e.columns else math.nan
        out["max_abs_theta_ref_deg"] = (math.degrees(_max_abs(e["theta_ref_rad"]))
                                        if "theta_ref_rad" in e.columns else math.nan)
    return out
