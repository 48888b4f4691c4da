"""Metrics on synthetic telemetry with answers worked out by hand."""
import math

import numpy as np
import pandas as pd
import pytest

from harness.kpi import NOTES_KEY, SETTLE_MIN_S, compute_metrics, overshoot_m, settle_time_s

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
    # (a 9 s example: no minimum time inside the band, see test_false_convergence_*)
    m = compute_metrics(_df(t, ye, phi, eng, s1=s1), settle_threshold_m=10.0, settle_min_s=0.0)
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
    m = compute_metrics(df, steady_window_s=(1.0, 1.5), settle_min_s=0.0)
    assert m["engage_time_s"] == 0.25                       # the step, not the row
    assert m["settle_time_10m_s"] == 1.0 - 0.25
    assert m["steady_ye_max_m"] == 5.0


def test_a_run_inside_the_band_from_its_engagement_settled_at_it():
    # the engagement step (0.25 s) falls between telemetry ticks (0, 0.5 s): a run never
    # outside the band read 0.5 - 0.25 s; it settled at the engagement, 0 s after it
    t = np.arange(0.0, 2.0, 0.5)
    df = _df(t, np.array([20.0, 5.0, 5.0, 5.0]), engaged=np.array([False, True, True, True]),
             lat_guidance_t_s=np.array([0.0, 0.25, 0.25, 1.25]))
    m = compute_metrics(df, settle_min_s=0.0)
    assert m["engage_time_s"] == 0.25 and m["settle_time_10m_s"] == 0.0


def test_vertical_metrics_when_s2_present():
    t = np.arange(0.0, 6.0, 1.0)
    ze = np.array([80.0, 40.0, 15, 6, -3, 1])
    df = _df(t, np.zeros(6), ze_m=ze, s2=np.array([0.5, 0.2, 0.1, 0, 0, 0]),
             theta_ref_rad=np.array([0, 10, 12, 4, -1, 0]) * DEG)
    m = compute_metrics(df, settle_min_s=0.0)
    assert m["settle_time_ze_s"] == 3.0
    assert m["max_abs_ze_m"] == 80.0
    assert m["overshoot_ze_m"] == 3.0
    assert m["max_abs_s2"] == 0.5
    assert m["max_abs_theta_ref_deg"] == pytest.approx(12.0)


def test_never_engaged_gives_nan():
    t = np.arange(0.0, 3.0)
    m = compute_metrics(_df(t, np.ones(3), engaged=np.zeros(3, dtype=bool)))
    assert math.isnan(m["settle_time_10m_s"]) and math.isnan(m["engage_time_s"])


# ---- false convergence: inside the band at the end is not enough ---------------------------

#: A limit cycle of +/-13 m with a 40 s period (the 3-D runs' vertical cycle after a large
#: transient) sampled at 10 Hz for 120 s: it passes through the 10 m band every half period.
CYCLE_AMPLITUDE_M, CYCLE_PERIOD_S = 13.0, 40.0


def _cycle(t_end_s: float) -> pd.DataFrame:
    t = np.arange(0.0, t_end_s + 1e-9, 0.1)
    return _df(t, CYCLE_AMPLITUDE_M * np.sin(2 * math.pi * t / CYCLE_PERIOD_S))


def test_false_convergence_a_cycle_ending_inside_the_band_is_not_settled():
    # ends at 118 s: |ye| = 13 |sin(2 pi 118/40)| = 4.0 m, inside the band since
    # asin(10/13)/(2 pi) x 40 = 5.6 s before the end of a half period -> 4.3 s inside
    df = _cycle(118.0)
    assert abs(df["ye_m"].iloc[-1]) < 10.0
    old = settle_time_s(df["t_s"], df["ye_m"], 10.0)           # the old rule: "settled"
    assert 110.0 < old < 118.0
    m = compute_metrics(df)
    assert math.isnan(m["settle_time_10m_s"])
    assert "settle_time_10m_s: inside the 10 m band only for the last" in m[NOTES_KEY]
    assert f"settle_min_s = {SETTLE_MIN_S:g} s" in m[NOTES_KEY]


def test_settled_well_before_the_end_keeps_its_value():
    # 100 m decaying with a 5 s time constant, 60 s run: inside 10 m from 5 ln 10 = 11.5 s,
    # i.e. 48 s before the end, far more than settle_min_s: the old and new values agree
    t = np.arange(0.0, 60.0 + 1e-9, 0.1)
    df = _df(t, 100.0 * np.exp(-t / 5.0))
    m = compute_metrics(df)
    assert m["settle_time_10m_s"] == settle_time_s(t, df["ye_m"], 10.0)
    assert m["settle_time_10m_s"] == pytest.approx(5.0 * math.log(10.0), abs=0.1)
    assert "settle_time_10m_s" not in m.get(NOTES_KEY, "")


def test_settle_min_s_comes_from_the_scenario():
    df = _cycle(118.0)
    meta = {"scenario": {"metrics": {"settle_min_s": 1.0}}}
    assert compute_metrics(df, meta=meta)["settle_time_10m_s"] > 110.0   # 4.3 s >= 1 s


def test_never_settled_says_why():
    t = np.arange(0.0, 30.0, 0.5)
    m = compute_metrics(_df(t, np.full_like(t, 50.0)))
    assert math.isnan(m["settle_time_10m_s"])
    assert "settle_time_10m_s: outside the 10 m band at the end of the run" in m[NOTES_KEY]


# ---- a run that did not complete has no steady window --------------------------------------

STEADY_NAMES = ("settle_time_10m_s", "steady_ye_rms_m", "steady_ye_max_m",
                "steady_ye_mean_abs_m", "converged")


@pytest.mark.parametrize("status", ["terminated", "interrupted", "error"])
def test_a_run_that_did_not_complete_has_no_steady_kpis(status):
    t = np.arange(0.0, 60.0, 0.1)
    df = _df(t, 30.0 * np.exp(-t / 5.0), phi_ref_deg=np.full_like(t, 12.0))
    done = compute_metrics(df)
    cut = compute_metrics(df, status=status)
    for k in STEADY_NAMES:
        assert math.isfinite(done[k]), k
        assert math.isnan(cut[k]), k
        assert f"{k}: run {status}: no steady state" in cut[NOTES_KEY]
    # what happened before the end is still measured
    assert cut["max_abs_phi_ref_deg"] == pytest.approx(12.0)
    assert cut["overshoot_m"] == done["overshoot_m"]


@pytest.mark.sweep
def test_false_convergence_of_a_limit_cycling_vertical_run(tmp_path):
    """3d_nominal cut to 100 s, seed 5, on the pitch-attitude loop with the thesis's vertical
    boundary layer (pitch_mode "theta", eps2 0.4: the 3-D scenarios' setting before the n_z
    loop and the eps2 retune, which stop the cycle): ze limit-cycles and passes into the
    10 m band 8.5 s before the end. The old rule scored it settled at ~91 s; now it has no
    settle time, and says why."""
    from harness.api import run_scenario
    res = run_scenario("3d_nominal", out_dir=tmp_path / "run", seed=5,
                       overrides={"sim.duration_s": 100.0,
                                  "autopilot.loops.pitch_mode": "theta",
                                  "guidance.params.eps2": 0.4}, plots=False)
    assert res.status == "completed"
    assert math.isnan(res.metrics["settle_time_ze_s"])
    assert ("settle_time_ze_s: inside the 10 m band only for the last"
            in res.metrics[NOTES_KEY])
    df = pd.read_parquet(tmp_path / "run" / "telemetry.parquet", columns=["t_s", "ze_m"])
    assert settle_time_s(df["t_s"], df["ze_m"], 10.0) > 85.0      # the old rule's "settled"


def test_lateral_specific_force_in_g_peak_and_steady_window():
    # a turn entry with a side-force spike of 0.05 g at t = 3 s, then a steady bank whose
    # a_y settles to +/-0.002 g; the steady window is the last third of the engaged run
    g = 9.80665
    t = np.arange(0.0, 10.0, 1.0)
    ay_g = np.array([0.3, 0.0, 0.01, -0.05, 0.02, 0.004, 0.003, -0.002, 0.002, 0.001])
    eng = np.array([False] + [True] * 9)
    m = compute_metrics(_df(t, np.zeros(10), engaged=eng, ay_m_s2=ay_g * g))
    assert m["max_abs_ay_g"] == pytest.approx(0.05)        # the 0.3 g before engagement is out
    # engaged 1..9 s: last third t >= 9 - 8/3 = 6.33 -> samples at 7, 8, 9
    assert m["steady_ay_max_g"] == pytest.approx(0.002)
    cut = compute_metrics(_df(t, np.zeros(10), engaged=eng, ay_m_s2=ay_g * g),
                          status="terminated")
    assert cut["max_abs_ay_g"] == pytest.approx(0.05)      # a peak before the end is kept
    assert math.isnan(cut["steady_ay_max_g"])


def test_airspeed_error_against_the_logged_reference():
    # a 35 m/s reference (tas_ref_m_s, as the runner logs it): a pull-up slows the aircraft
    # to 31.5 m/s after engagement; the 20 m/s before engagement is out
    t = np.arange(0.0, 6.0, 1.0)
    tas = np.array([20.0, 35.0, 34.0, 31.5, 33.0, 35.2])
    eng = np.array([False] + [True] * 5)
    m = compute_metrics(_df(t, np.zeros(6), engaged=eng, tas_m_s=tas,
                            tas_ref_m_s=np.full(6, 35.0)))
    assert m["max_abs_tas_err_m_s"] == pytest.approx(3.5)
    # a reference stepped before engagement is a constant one for the KPI
    ref = np.array([30.0, 30.0, 30.0, 30.0, 30.0, 30.0])
    ref[0] = 35.0
    m2 = compute_metrics(_df(t, np.zeros(6), engaged=eng, tas_m_s=tas, tas_ref_m_s=ref))
    assert m2["max_abs_tas_err_m_s"] == pytest.approx(5.2)
    # no reference to judge against: NaN, with the reason in the notes
    for bad, why in ((np.full(6, np.nan), "the throttle is fixed"),
                     (np.array([35.0, 35.0, 35.0, 30.0, 30.0, 30.0]),
                      "the airspeed reference steps")):
        mb = compute_metrics(_df(t, np.zeros(6), engaged=eng, tas_m_s=tas, tas_ref_m_s=bad))
        assert math.isnan(mb["max_abs_tas_err_m_s"]) and why in mb[NOTES_KEY]


def test_notes_are_written_and_read_by_one_pair_of_functions():
    # a reason may itself hold "; " and ": " (a KPI's exception text); the gates and
    # same_output read the notes back with split_notes, compute_metrics writes join_notes
    from harness.kpi.registry import join_notes, split_notes
    notes = {"settle_time_10m_s": "outside the 10 m band at the end of the run",
             "my_kpi": "the KPI (m.f) failed: KeyError: 'x'; see its columns: ye_m"}
    assert split_notes(join_notes(notes)) == notes
    assert split_notes(None) == {} and split_notes(math.nan) == {} and split_notes("") == {}
