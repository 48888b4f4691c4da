"""KPIs of the thesis's flight-test programme (chapters 4, 6, 7): ground speed, course
error, convergence, standing offset, reach points, the 3-D manoeuvre, steady and GPS-return
figures. They branch on what the run has (vertical guidance, the law's parameters, the
scenario's GPS outages), never on a law's name."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from guidance.units import RAD2DEG

from .measures import (CONVERGED_BAND_M, REACH_S1, RECOVERY_FRACTION, STEADY_AFTER_LEG_S,
                       _engaged_rows, _finite_max, _finite_min, engage_time_s,
                       leg_change_times, reach_point, steady_window, undefined)
from .registry import RunInfo, is_vertical, kpi

_NAN1 = math.nan



@kpi({"vg_min_m_s": ("m/s", "lowest truth ground speed after engagement"),
      "vg_max_m_s": ("m/s", "highest truth ground speed after engagement")},
     columns=("vg_m_s",))
def _vg(df, run, st):
    e = _engaged_rows(df)
    return {"vg_min_m_s": _finite_min(e["vg_m_s"]), "vg_max_m_s": _finite_max(e["vg_m_s"])}


@kpi("max_chie_deg", unit="deg", doc="largest |chi_e| along the unwrapped course error "
     "(a course error past 180 deg stays past it, Fig. 4.8)", columns=("chie_rad",))
def _max_chie(df, run, st):
    e = _engaged_rows(df)
    if not len(e):
        return _NAN1
    return _finite_max(np.abs(np.unwrap(e["chie_rad"].to_numpy(dtype=float)))) * RAD2DEG


@kpi("converged", unit="", doc=f"1 if |ye| at the end of the run is below "
     f"{CONVERGED_BAND_M:g} m, else 0 (NaN: the run did not complete)", columns=("ye_m",),
     steady=True)
def _converged(df, run, st):
    e = _engaged_rows(df)
    if not len(e):
        return _NAN1
    return 1.0 if abs(float(e["ye_m"].to_numpy(dtype=float)[-1])) < CONVERGED_BAND_M else 0.0


@kpi("steady_ye_mean_abs_m", unit="m", doc="|mean ye| over the steady window (a standing "
     "offset)", columns=("t_s", "ye_m"), steady=True)
def _steady_mean(df, run, st):
    if not len(_engaged_rows(df)):
        return _NAN1
    w = steady_window(df, st.steady_window_s)
    return abs(float(w["ye_m"].mean())) if len(w) else _NAN1


@kpi("last_leg_ye_max_m", unit="m", doc=f"largest |ye| on the last leg from "
     f"{STEADY_AFTER_LEG_S:g} s after its start", columns=("t_s", "ye_m", "leg"),
     steady=True)
def _last_leg(df, run, st):
    e = _engaged_rows(df)
    if not len(e):
        return _NAN1
    t = e["t_s"].to_numpy(dtype=float)
    ye = e["ye_m"].to_numpy(dtype=float)
    legs = leg_change_times(e)
    last = legs[-1] if len(legs) else t[0]
    leg = e["leg"].to_numpy()
    sel = (leg == leg[-1]) & (t >= last + STEADY_AFTER_LEG_S)
    return _finite_max(np.abs(ye[sel])) if sel.any() else _NAN1


def has_linear_surface(run: RunInfo) -> bool:
    """``when`` of the reach KPIs: the law declares the linear surface s1 = χe + λ ye (4.1),
    everywhere (no outer parts)."""
    s = run.surface
    return s is not None and s.form == "linear" and not math.isfinite(s.ye_lim_m)


@kpi({"reach_time_s": ("s", f"time after engagement until |chi_e + lambda ye| <= {REACH_S1} "
                       "(the linear surface (4.4) reached)"),
      "reach_ye_m": ("m", "ye at the reach point"),
      "reach_chie_deg": ("deg", "unwrapped chi_e at the reach point")},
     columns=("t_s", "ye_m", "chie_rad"), when=has_linear_surface)
def _reach(df, run, st):
    nan = {"reach_time_s": _NAN1, "reach_ye_m": _NAN1, "reach_chie_deg": _NAN1}
    e = _engaged_rows(df)
    if not len(e):
        return nan
    rp = reach_point(e["t_s"].to_numpy(dtype=float), e["ye_m"].to_numpy(dtype=float),
                     e["chie_rad"].to_numpy(dtype=float),
                     float(run.surface.c1 * run.surface.c2_per_m))   # λ of (4.1): c1 = 1
    if rp is None:
        return nan
    return {"reach_time_s": rp[0] - engage_time_s(df), "reach_ye_m": rp[1],
            "reach_chie_deg": rp[2]}


def has_outer_limit(run: RunInfo) -> bool:
    """``when`` of ``chie_at_ye_m400_deg``: the declared surface has outer parts beyond its
    ``ye_lim_m`` (the piece-wise linear surface (4.26))."""
    return run.surface is not None and math.isfinite(run.surface.ye_lim_m)


@kpi("chie_at_ye_m400_deg", unit="deg", doc="unwrapped chi_e where ye first crosses "
     "-ye_lim_m (400 m in section 4.3.4) from a start beyond it", columns=("ye_m", "chie_rad"),
     when=has_outer_limit)
def _chie_at_lim(df, run, st):
    e = _engaged_rows(df)
    if not len(e):
        return _NAN1
    ye = e["ye_m"].to_numpy(dtype=float)
    chi_u = np.unwrap(e["chie_rad"].to_numpy(dtype=float))
    lim = float(run.surface.ye_lim_m)
    cross = np.flatnonzero(ye >= -lim)
    return float(chi_u[cross[0]] * RAD2DEG) if ye[0] < -lim and len(cross) else _NAN1


_3D = {
    "manoeuvre_peak_err_m": ("m", f"largest max(|ye|, |ze|) in the {STEADY_AFTER_LEG_S:g} s "
                             "after each leg change (outside a GPS outage's return)"),
    "steady_pos_err_m": ("m", f"largest max(|ye|, |ze|) from {STEADY_AFTER_LEG_S:g} s after "
                         "each leg change (and after the GPS-return recoveries)"),
    "steady_angle_err_deg": ("deg", "largest max(|chi_e|, |gamma_e|) over the same steady "
                             "rows"),
    "steady_s_max": ("", "largest max(|s1|, |s2|) over the same steady rows"),
    "max_theta_ref_deg": ("deg", "highest theta_ref after engagement"),
    "min_theta_ref_deg": ("deg", "lowest theta_ref after engagement"),
    "max_phi_ref_deg": ("deg", "highest (signed) phi_ref after engagement"),
    "min_phi_ref_deg": ("deg", "lowest (signed) phi_ref after engagement"),
}


_GPS_RETURN = {
    "gps_return_ye_m": ("m", "ye at the GPS return (largest |ye| in the 2 s after the "
                        "scenario's last GPS outage ends; NaN: no outage)"),
    "gps_return_ze_m": ("m", "ze at the GPS return (same window)"),
    "ye_recovery_s": ("s", f"time after the GPS return until |ye| <= {RECOVERY_FRACTION:.0%} "
                      "of its value there"),
    "ze_recovery_s": ("s", f"time after the GPS return until |ze| <= {RECOVERY_FRACTION:.0%} "
                      "of its value there"),
}


def _gps_return_s(run: RunInfo) -> float:
    """End of the scenario's last GPS outage, s (NaN: none)."""
    outages = ((run.scenario.get("sensors") or {}).get("gps") or {}).get("outages_s") or []
    return max((w[1] for w in outages), default=math.nan)


@kpi({**_3D, **_GPS_RETURN}, columns=("t_s", "leg", "ye_m", "ze_m", "chie_rad", "gammae_rad",
                                      "s1", "s2", "theta_ref_rad", "phi_ref_rad"),
     when=is_vertical, steady=("steady_pos_err_m", "steady_angle_err_deg", "steady_s_max"))
def _manoeuvres_3d(df, run, st):
    out = {k: _NAN1 for k in (*_3D, *_GPS_RETURN)}
    e = _engaged_rows(df)
    if len(e):
        t = e["t_s"].to_numpy(dtype=float)
        out.update(_metrics_3d(e, t, leg_change_times(e), _gps_return_s(run)))
    return out


def _steady_rows_3d(t: np.ndarray, legs: np.ndarray, t_ret: float, ye: np.ndarray,
                    ze: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
    """The steady rows of the 3-D figures (from STEADY_AFTER_LEG_S after each leg change,
    and after both recoveries from a GPS return), and the GPS-return figures of the errors
    ``ye``, ``ze`` guidance saw (empty without a return in the log)."""
    out: dict[str, float] = {}
    since = np.full_like(t, np.inf)
    for tk in legs:
        since = np.where(t >= tk, t - tk, since)
    since = np.where(np.isinf(since), t - t[0], since)
    steady = since >= STEADY_AFTER_LEG_S
    if math.isfinite(t_ret):
        i_ret = np.flatnonzero(t >= t_ret)
        if len(i_ret):
            j = (t >= t_ret) & (t < t_ret + 2.0)      # the first fix and the step after it
            ky = int(np.nanargmax(np.abs(np.where(j, ye, np.nan))))
            kz = int(np.nanargmax(np.abs(np.where(j, ze, np.nan))))
            out["gps_return_ye_m"], out["gps_return_ze_m"] = float(ye[ky]), float(ze[kz])
            rec = {}
            for name, err, k in (("ye", ye, ky), ("ze", ze, kz)):
                ok = np.flatnonzero((t > t[k]) &
                                    (np.abs(err) <= RECOVERY_FRACTION * abs(err[k])))
                rec[name] = float(t[ok[0]] - t_ret) if len(ok) else math.nan
            out["ye_recovery_s"], out["ze_recovery_s"] = rec["ye"], rec["ze"]
            both = max(rec.values())
            steady &= t >= t_ret + (both if math.isfinite(both) else np.inf)
    return steady, out


@kpi("s2_reaching_rate_per_s", unit="1/s", doc="flown reaching rate of the vertical sliding "
     "variable after the GPS return: minus the least-squares slope of ln|s2| against time from "
     "the largest |s2| in the 2 s after the scenario's last GPS outage ends until |s2| first "
     f"falls to {RECOVERY_FRACTION:.0%} of it (the reaching law s2' = -k s2 inside the "
     "boundary layer gives k; NaN: no outage, or |s2| never falls that far)",
     columns=("t_s", "s2"), when=is_vertical)
def _s2_reaching_rate(df, run, st):
    e = _engaged_rows(df)
    t_ret = _gps_return_s(run)
    if not math.isfinite(t_ret):
        return undefined("the scenario has no GPS outage")
    t = e["t_s"].to_numpy(dtype=float)
    s2 = np.abs(e["s2"].to_numpy(dtype=float))
    j = (t >= t_ret) & (t < t_ret + 2.0)
    if not (j & np.isfinite(s2)).any():
        return undefined("no s2 in the 2 s after the GPS return")
    k = int(np.nanargmax(np.where(j, s2, np.nan)))
    done = np.flatnonzero((t > t[k]) & (s2 <= RECOVERY_FRACTION * s2[k]))
    if not len(done):
        return undefined(f"|s2| never fell to {RECOVERY_FRACTION:.0%} of its "
                         f"{s2[k]:.3g} at the GPS return")
    tt, ss = t[k:done[0] + 1], s2[k:done[0] + 1]
    ok = np.isfinite(ss) & (ss > 0.0)
    if ok.sum() < 3:
        return undefined("fewer than 3 samples of s2 between the GPS return and its recovery")
    return float(-np.polyfit(tt[ok], np.log(ss[ok]), 1)[0])


@kpi("steady_true_pos_err_m", unit="m", doc="largest max(|true_ye|, |true_ze|), the "
     "aircraft's true errors, over the rows of steady_pos_err_m (which reads the errors "
     "guidance saw, through the navigation solution)",
     columns=("t_s", "leg", "ye_m", "ze_m", "true_ye_m", "true_ze_m"), when=is_vertical,
     steady=True)
def _true_3d(df, run, st):
    e = _engaged_rows(df)
    if not len(e):
        return _NAN1
    t = e["t_s"].to_numpy(dtype=float)
    steady, _ = _steady_rows_3d(t, leg_change_times(e), _gps_return_s(run),
                                e["ye_m"].to_numpy(dtype=float),
                                e["ze_m"].to_numpy(dtype=float))
    pos = np.maximum(np.abs(e["true_ye_m"].to_numpy(dtype=float)),
                     np.abs(e["true_ze_m"].to_numpy(dtype=float)))
    return _finite_max(pos[steady]) if steady.any() else _NAN1


def _metrics_3d(e: pd.DataFrame, t: np.ndarray, legs: np.ndarray,
                t_ret: float) -> dict[str, float]:
    """The 3-D runs' manoeuvre, steady and GPS-return figures (section 7.5)."""
    ye = e["ye_m"].to_numpy(dtype=float)
    ze = e["ze_m"].to_numpy(dtype=float)
    pos = np.maximum(np.abs(ye), np.abs(ze))
    ang = np.maximum(np.abs(e["chie_rad"].to_numpy(dtype=float)),
                     np.abs(e["gammae_rad"].to_numpy(dtype=float))) * RAD2DEG
    sm = np.maximum(np.abs(e["s1"].to_numpy(dtype=float)), np.abs(e["s2"].to_numpy(dtype=float)))
    out: dict[str, float] = {}
    # peaks in the window after each leg change (a manoeuvre start), outside the GPS event
    peaks = []
    for tk in legs:
        w = (t >= tk) & (t < tk + STEADY_AFTER_LEG_S)
        if math.isfinite(t_ret) and tk + STEADY_AFTER_LEG_S > t_ret - 5.0:
            continue
        if w.any():
            peaks.append(_finite_max(pos[w]))
    out["manoeuvre_peak_err_m"] = max(peaks) if peaks else math.nan
    steady, ret = _steady_rows_3d(t, legs, t_ret, ye, ze)
    out.update(ret)
    out["steady_pos_err_m"] = _finite_max(pos[steady]) if steady.any() else math.nan
    out["steady_angle_err_deg"] = _finite_max(ang[steady]) if steady.any() else math.nan
    out["steady_s_max"] = _finite_max(sm[steady]) if steady.any() else math.nan
    th = e["theta_ref_rad"].to_numpy(dtype=float) * RAD2DEG
    ph = e["phi_ref_rad"].to_numpy(dtype=float) * RAD2DEG
    out["max_theta_ref_deg"], out["min_theta_ref_deg"] = _finite_max(th), _finite_min(th)
    out["max_phi_ref_deg"], out["min_phi_ref_deg"] = _finite_max(ph), _finite_min(ph)
    return out


# ---- section 7.3.1, Table 7.1: the vertical surface flown against its design length (7.12)

#: |ze| at which (7.12)'s integral ends, m ("close to zero (say within 1 m)", section 5.4.2).
DESIGN_END_ZE_M = 1.0


def has_vertical_surface_on_one_leg(run: RunInfo) -> bool:
    """``when`` of the Table 7.1 KPIs: the law declares the vertical surface s2 of (5.5) and
    the mission is one straight leg (two waypoints, no loiter), the path of Fig. 5.9."""
    m = run.scenario.get("mission") or {}
    return (run.vertical_surface is not None and len(m.get("waypoints") or ()) == 2
            and not m.get("loiter"))


_LEN = {
    "design_length_m": ("m", "(7.12) length |integral dz / sin(c3 atan(c4 z))| from the ze at "
                        f"engagement to |z| = {DESIGN_END_ZE_M:g} m, for the law's declared "
                        "(c3, c4) (guidance.design.longitudinal.designed_length_m)"),
    "flown_length_m": ("m", "arc length of the flown (truth) trajectory, integral of "
                       "Vg / cos(gamma) dt, from engagement to the first "
                       f"|ze| <= {DESIGN_END_ZE_M:g} m, the end point of (7.12)"),
    "design_length_ratio": ("", "flown_length_m / design_length_m (1: the design's length)"),
    "steady_ze_after_reach_max_m": ("m", f"largest |ze| from {STEADY_AFTER_LEG_S:g} s after "
                                    f"the first |ze| <= {DESIGN_END_ZE_M:g} m to the end of "
                                    "the run"),
    "steady_nz_max_g": ("g", "largest true load factor (nz_g) over the same window as "
                        "steady_ze_after_reach_max_m: against the 2 g structural bound of "
                        "section 7.3.1, which a small |ze| can hide when the vertical channel "
                        "limit-cycles"),
    "steady_nz_min_g": ("g", "smallest true load factor (nz_g) over the same window"),
}


@kpi(_LEN, columns=("t_s", "ze_m", "vg_m_s", "gamma_rad", "nz_g"),
     when=has_vertical_surface_on_one_leg,
     steady=("steady_ze_after_reach_max_m", "steady_nz_max_g", "steady_nz_min_g"))
def _design_length(df, run, st):
    """(7.12) is ``∫ dz / sin γe`` on the surface, and |dz / sin γe| = V dt = ds: the length
    the aircraft flies along its own trajectory (not the distance along the path, which
    would be ``∫ cot γe dz``). So the flown length is the arc length of the truth trajectory,
    ∫ Vg / cos γ dt (Vg the horizontal ground speed, γ the flight-path angle; trapezoids on
    the 50 Hz log), from engagement until ze, as guidance saw it, first reaches the same 1 m
    end point."""
    from guidance.design.longitudinal import designed_length_m
    out = {k: _NAN1 for k in _LEN}
    e = _engaged_rows(df)
    if not len(e):
        return out
    ze = e["ze_m"].to_numpy(dtype=float)
    z0 = float(ze[0])
    if not (math.isfinite(z0) and abs(z0) > DESIGN_END_ZE_M):
        return out
    vs = run.vertical_surface
    out["design_length_m"] = designed_length_m(z0, vs.c3, vs.c4_per_m, z_end_m=DESIGN_END_ZE_M)
    hit = np.flatnonzero(np.abs(ze) <= DESIGN_END_ZE_M)
    if not len(hit):
        return out
    k = int(hit[0])
    t = e["t_s"].to_numpy(dtype=float)
    speed = e["vg_m_s"].to_numpy(dtype=float) / np.cos(e["gamma_rad"].to_numpy(dtype=float))
    out["flown_length_m"] = float(np.trapezoid(speed[:k + 1], t[:k + 1]))
    out["design_length_ratio"] = out["flown_length_m"] / out["design_length_m"]
    after = t >= t[k] + STEADY_AFTER_LEG_S
    if after.any():
        out["steady_ze_after_reach_max_m"] = _finite_max(np.abs(ze[after]))
        nz = e["nz_g"].to_numpy(dtype=float)[after]
        out["steady_nz_max_g"] = _finite_max(nz)
        out["steady_nz_min_g"] = _finite_min(nz)
    return out
