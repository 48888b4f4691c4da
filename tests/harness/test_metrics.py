"""Metrics on synthetic telemetry with answers worked out by hand."""
import math

import numpy as np
import pandas as pd
import pytest

from harness.kpi import compute_metrics, overshoot_m, settle_time_s

DEG = math.pi / 180.0


def _df(t, ye, phi_ref_deg=None, engaged=None, **extra):
    d = {"t_s": t, "ye_m": ye,
         "phi_ref_rad": (np.zeros_like(t) if phi_ref_deg is None
                         else np.asarray(phi_ref_deg) * DEG),
         "s1": np.zeros_like(t)}
    if engaged is not None:
        d["guidance_engaged"] = engaged
    d.update(extra)
    return pd.DataFrame(d)


def test_settle_time_last_crossing_of_the_band():
    t = np.arange(0.0, 10.0, 1.0)               # 0..9 s
    ye = np.array([100, 50, 20, 9, 11, 8, 5, 2, 1, 0.5])
    # last sample with |ye| >= 10 is t = 4 s; first after it is t = 5 s
    assert settle_time_s(t, ye, 10.0) == 5.0
    assert settle_time_s(t, np.full(10, 1.0), 10.0) == 0.0
    assert math.isnan(settle_time_s(t, np.full(10, 20.0), 10.0))   # never settles


def test_overshoot_far_side_after_first_crossing():
    assert overshoot_m(np.array([500, 200, 50, 3, -2, -7.5, -1, 0.5])) == 7.5
    assert overshoot_m(np.array([-100, -20, -1, 4, 2])) == 4.0
    assert overshoot_m(np.array([100, 50, 1, 0.2])) == 0.0                # never crosses


def test_compute_metrics_hand_example():
    t = np.arange(0.0, 9.0, 1.0)
    ye = np.array([np.nan, 108, 60, 30, 12, 5, -2, 1, -1])
    phi = np.array([0, 5, 20, 25, 10, 3, -2, 1, 0])
    eng = np.array([False] + [True] * 8)
    s1 = np.array([np.nan, 0.1, -0.3, 0.05, 0, 0, 0, 0, 0])
    m = compute_metrics(_df(t, ye, phi, eng, s1=s1), settle_threshold_m=10.0)
    assert m["engage_time_s"] == 1.0
    # |ye| >= 10 last at t = 4, settled from t = 5: 5 - 1 = 4 s after engagement
    assert m["settle_time_10m_s"] == 4.0
    assert m["max_abs_phi_ref_deg"] == pytest.approx(25.0)
    assert m["ye_at_max_phi_ref_m"] == 30.0
    assert m["overshoot_m"] == 2.0
    # last third of the engaged run 1..8 s: t >= 8 - 7/3 = 5.667 -> samples at 6, 7, 8
    assert m["steady_ye_rms_m"] == pytest.approx(math.sqrt((4 + 1 + 1) / 3))
    assert m["steady_ye_max_m"] == 2.0
    assert m["max_abs_s1"] == 0.3
    assert "max_abs_s2" not in m                           # no vertical guidance


def test_engage_time_from_the_lateral_step_and_window():
    t = np.arange(0.0, 2.0, 0.5)
    df = _df(t, np.array([20.0, 20.0, 5.0, 5.0]), engaged=np.array([False, True, True, True]),
             lat_guidance_t_s=np.array([0.0, 0.25, 0.25, 1.25]))
    m = compute_metrics(df, steady_window_s=(1.0, 1.5))
    assert m["engage_time_s"] == 0.25                       # the step, not the row
    assert m["settle_time_10m_s"] == 1.0 - 0.25
    assert m["steady_ye_max_m"] == 5.0


def test_vertical_metrics_when_s2_present():
    t = np.arange(0.0, 6.0, 1.0)
    ze = np.array([80.0, 40.0, 15, 6, -3, 1])
    df = _df(t, np.zeros(6), ze_m=ze, s2=np.array([0.5, 0.2, 0.1, 0, 0, 0]),
             theta_ref_rad=np.array([0, 10, 12, 4, -1, 0]) * DEG)
    m = compute_metrics(df)
    assert m["settle_time_ze_s"] == 3.0
    assert m["max_abs_ze_m"] == 80.0
    assert m["overshoot_ze_m"] == 3.0
    assert m["max_abs_s2"] == 0.5
    assert m["max_abs_theta_ref_deg"] == pytest.approx(12.0)


def test_never_engaged_gives_nan():
    t = np.arange(0.0, 3.0)
    m = compute_metrics(_df(t, np.ones(3), engaged=np.zeros(3, dtype=bool)))
    assert math.isnan(m["settle_time_10m_s"]) and math.isnan(m["engage_time_s"])
