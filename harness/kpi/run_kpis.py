"""The built-in KPIs of every run: lateral settle, peak roll reference, overshoot, steady
window, sliding variables, the lateral specific force; the vertical ones when the run has
vertical guidance.

Registration order is the order of ``metrics.json``."""
from __future__ import annotations

import math

import numpy as np

from guidance.units import G0_M_S2

from .measures import (_engaged, _max_abs, _rms, _since_engaged, engage_time_s, overshoot_m,
                       steady_window, undefined)
from .registry import is_vertical, kpi


_NAN1 = math.nan


@kpi("engage_time_s", unit="s", doc="run time at which guidance engaged",
     columns=("t_s",))
def _engage_time(df, run, st):
    return engage_time_s(df)


@kpi("settle_threshold_m", unit="m", doc="band of settle_time_10m_s (the scenario's "
     "metrics.settle_threshold_m, echoed)", columns=())
def _settle_threshold(df, run, st):
    return st.settle_threshold_m


@kpi("settle_time_10m_s", unit="s", doc="time after engagement until |ye| stays inside "
     "the settle band to the end, inside it for at least the scenario's metrics.settle_min_s "
     "(NaN: never settled, with the reason)", columns=("t_s", "ye_m"), steady=True)
def _settle_time(df, run, st):
    e = _engaged(df)
    return (_since_engaged(e, df, "ye_m", st.settle_threshold_m, st.settle_min_s) if len(e)
            else _NAN1)


@kpi({"max_abs_phi_ref_deg": ("deg", "largest |phi_ref| after engagement"),
      "ye_at_max_phi_ref_m": ("m", "signed ye at the first sample of the peak |phi_ref|")},
     columns=("ye_m", "phi_ref_rad"))
def _phi_peak(df, run, st):
    e = _engaged(df)
    phi_ref = np.abs(e["phi_ref_rad"].to_numpy(dtype=float))
    if not len(e) or not np.isfinite(phi_ref).any():
        return {"max_abs_phi_ref_deg": _NAN1, "ye_at_max_phi_ref_m": _NAN1}
    i = int(np.nanargmax(phi_ref))
    return {"max_abs_phi_ref_deg": math.degrees(float(phi_ref[i])),
            "ye_at_max_phi_ref_m": float(e["ye_m"].to_numpy(dtype=float)[i])}


@kpi("overshoot_m", unit="m", doc="largest ye on the far side of the path after its first "
     "crossing (0: never crossed)", columns=("ye_m",))
def _overshoot(df, run, st):
    e = _engaged(df)
    return overshoot_m(e["ye_m"].to_numpy(dtype=float)) if len(e) else _NAN1


@kpi({"steady_ye_rms_m": ("m", "rms ye over the steady window"),
      "steady_ye_max_m": ("m", "largest |ye| over the steady window")},
     columns=("t_s", "ye_m"), steady=True)
def _steady_ye(df, run, st):
    return _steady_rms_max(df, st, "ye_m", "steady_ye")


def _steady_rms_max(df, st, column: str, prefix: str) -> dict[str, float]:
    """``<prefix>_rms_m`` and ``<prefix>_max_m`` of ``column`` over the steady window."""
    if not len(_engaged(df)):
        return {f"{prefix}_rms_m": _NAN1, f"{prefix}_max_m": _NAN1}
    w = steady_window(df, st.steady_window_s)
    return {f"{prefix}_rms_m": _rms(w[column]), f"{prefix}_max_m": _max_abs(w[column])}


@kpi({"steady_true_ye_rms_m": ("m", "rms of the aircraft's true cross-track error over the "
                                 "steady window (steady_ye_* read the error guidance saw, "
                                 "through the navigation solution)"),
      "steady_true_ye_max_m": ("m", "largest |true cross-track error| over the steady window")},
     columns=("t_s", "true_ye_m"), steady=True)
def _steady_true_ye(df, run, st):
    return _steady_rms_max(df, st, "true_ye_m", "steady_true_ye")


@kpi("max_abs_s1", unit="", doc="largest |s1| (the lateral sliding variable) after "
     "engagement", columns=("s1",))
def _max_s1(df, run, st):
    e = _engaged(df)
    return _max_abs(e["s1"]) if len(e) and "s1" in e.columns else _NAN1


@kpi("settle_time_ze_s", unit="s", doc="time after engagement until |ze| stays inside the "
     "settle band to the end (for at least metrics.settle_min_s)", columns=("t_s", "ze_m"),
     when=is_vertical, steady=True)
def _settle_ze(df, run, st):
    e = _engaged(df)
    return (_since_engaged(e, df, "ze_m", st.settle_threshold_m, st.settle_min_s) if len(e)
            else _NAN1)


@kpi("max_abs_ze_m", unit="m", doc="largest |ze| after engagement", columns=("ze_m",),
     when=is_vertical)
def _max_ze(df, run, st):
    return _max_abs(_engaged(df)["ze_m"])


@kpi("overshoot_ze_m", unit="m", doc="largest ze on the far side of the path after its "
     "first crossing", columns=("ze_m",), when=is_vertical)
def _overshoot_ze(df, run, st):
    e = _engaged(df)
    return overshoot_m(e["ze_m"].to_numpy(dtype=float)) if len(e) else _NAN1


@kpi({"steady_ze_rms_m": ("m", "rms ze over the steady window"),
      "steady_ze_max_m": ("m", "largest |ze| over the steady window")},
     columns=("t_s", "ze_m"), when=is_vertical, steady=True)
def _steady_ze(df, run, st):
    if not len(_engaged(df)):
        return {"steady_ze_rms_m": _NAN1, "steady_ze_max_m": _NAN1}
    w = steady_window(df, st.steady_window_s)
    return {"steady_ze_rms_m": _rms(w["ze_m"]), "steady_ze_max_m": _max_abs(w["ze_m"])}


@kpi("max_abs_s2", unit="", doc="largest |s2| (the vertical sliding variable) after "
     "engagement", columns=("s2",), when=is_vertical)
def _max_s2(df, run, st):
    e = _engaged(df)
    return _max_abs(e["s2"]) if "s2" in e.columns else _NAN1


@kpi("max_abs_theta_ref_deg", unit="deg", doc="largest |theta_ref| after engagement",
     columns=("theta_ref_rad",), when=is_vertical)
def _max_theta(df, run, st):
    e = _engaged(df)
    return (math.degrees(_max_abs(e["theta_ref_rad"])) if "theta_ref_rad" in e.columns
            else _NAN1)


@kpi({"max_abs_ay_g": ("g", "largest |a_y| after engagement: the aircraft's true body lateral "
                       "specific force (ay_m_s2) in g; the yaw channel flies turns at a_y = 0 "
                       "(harness.fcc.autopilot), so this is the worst side force of the "
                       "run's turn entries, exits and wind"),
      "steady_ay_max_g": ("g", "largest |a_y| (true body lateral specific force, g) over the "
                          "steady window: the autopilot's requirement is |a_y| < 0.01 g in a "
                          "steady bank (tests/harness/test_yaw_channel.py)")},
     columns=("t_s", "ay_m_s2"), steady=("steady_ay_max_g",))
def _ay(df, run, st):
    e = _engaged(df)
    if not len(e):
        return {"max_abs_ay_g": _NAN1, "steady_ay_max_g": _NAN1}
    w = steady_window(df, st.steady_window_s)
    return {"max_abs_ay_g": _max_abs(e["ay_m_s2"]) / G0_M_S2,
            "steady_ay_max_g": _max_abs(w["ay_m_s2"]) / G0_M_S2}


@kpi("max_abs_tas_err_m_s", unit="m/s", doc="largest |TAS - TAS_ref| after engagement: the "
     "true airspeed (tas_m_s) against the throttle loop's reference as flown (tas_ref_m_s); how "
     "far a manoeuvre takes the aircraft off the speed the guidance design assumes (NaN: a "
     "fixed throttle, or a reference that steps, whose steps would be counted as errors)",
     columns=("t_s", "tas_m_s", "tas_ref_m_s"))
def _tas_err(df, run, st):
    e = _engaged(df)
    if not len(e):
        return _NAN1
    ref = e["tas_ref_m_s"].to_numpy(dtype=float)
    if not np.isfinite(ref).any():
        return undefined("the throttle is fixed (autopilot.throttle_mode): no airspeed reference")
    if np.nanmax(ref) != np.nanmin(ref):
        return undefined("the airspeed reference steps (autopilot.tas_schedule)")
    return _max_abs(e["tas_m_s"].to_numpy(dtype=float) - ref)
