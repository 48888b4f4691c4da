"""The thesis's flight-test programme (chapters 4, 6, 7) against the thesis's numbers.

Every number, tolerance and known difference is in :mod:`harness.thesis.targets`. The fast
tests check the programme's bookkeeping and the independent computations the targets use;
the tests marked ``sweep`` fly the whole programme once (in parallel, as ``thesis-report``
does) and compare every target, every ordering claim, and the checkable causes of the known
differences.
"""
from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd
import pytest

from guidance.laws import SlidingSurface
from harness import kpi
from harness.thesis import oracles
from harness.thesis import programme as pg
from harness.thesis import targets as tt
from harness.api import prepare_scenario
from harness.config.scenario import SCENARIO_DIR, list_scenarios

G = 9.80665
#: KPIs the programme's targets use that are not KPIs of every run (harness/kpi/programme_kpis.py).
PROGRAMME_KEYS = {
    "vg_min_m_s", "vg_max_m_s", "max_chie_deg", "converged", "steady_ye_mean_abs_m",
    "last_leg_ye_max_m", "reach_time_s", "reach_ye_m", "reach_chie_deg",
    "chie_at_ye_m400_deg", "manoeuvre_peak_err_m", "steady_pos_err_m", "steady_angle_err_deg",
    "steady_s_max", "max_theta_ref_deg", "min_theta_ref_deg", "max_phi_ref_deg",
    "min_phi_ref_deg", "gps_return_ye_m", "gps_return_ze_m", "ze_recovery_s", "ye_recovery_s"}


# ------------------------------------------------------------------------------- fast tests

def test_programme_kpis_are_in_the_one_registry():
    # the report reads metrics.json only: every programme KPI is registered, so it is in
    # every run's metrics.json and a sweep can gate it
    from harness.batch import known_metrics
    assert PROGRAMME_KEYS <= set(kpi.names()) <= known_metrics()


def test_programme_flies_every_scenario_once_plus_variants():
    runs = pg.programme()
    labels = [r.label for r in runs]
    assert len(labels) == len(set(labels))
    files = {p.stem for p in SCENARIO_DIR.glob("*.toml")}
    assert {r.scenario for r in runs} == files
    assert {r.label for r in runs if r.label == r.scenario} == files
    for r in runs:       # every run, variants included, loads and validates
        prepare_scenario(r.scenario, overrides=dict(r.overrides))


def test_issue_scenarios_exist_with_a_thesis_section_and_description():
    have = dict(list_scenarios())
    for name in ("straight_108m", "straight_500m", "loiter_pattern", "sharp_turn_135",
                 "circle_800m_6_34", "circle_800m_park", "circle_800m_6_35",
                 "circle_400m_6_34", "circle_400m_park", "circle_400m_6_35",
                 "sim_vs_flight_straight", "sim_vs_flight_circle", "3d_nominal",
                 "3d_disturbance", "linear_l0003_1000m", "linear_l0002_1000m",
                 "linear_l00035_m800m", "linear_l00035_m1250m", "linear_l00035_m1500m",
                 "piecewise_m500m", "piecewise_m1000m", "piecewise_m1500m"):
        assert name in have, name
        assert "thesis" in have[name] and prepare_scenario(name).thesis_section


def test_every_target_names_a_scenario_and_a_metric_that_exist():
    files = {p.stem for p in SCENARIO_DIR.glob("*.toml")}
    for t in tt.ALL_TARGETS:
        assert t.scenario in files, t
        assert t.metric in kpi.names(), t          # one registry: gateable in sweeps too
        assert t.comparison in ("abs", "le", "ge") and t.kind in ("compare", "report")
        assert t.tolerance >= 0.0 and (t.reason or t.kind == "report"), t
        if not t.reproduced or t.kind == "report":
            assert t.difference, f"{t.scenario}:{t.metric} differs without a cause"
    for c in tt.ORDERING_CLAIMS:
        assert c.smaller in files and c.larger in files
        assert c.reproduced or c.difference


def test_chapter_6_and_7_scenarios_use_the_thesis_gains():
    # section 6.3.3 (6.34)/(6.35) and section 7.5.1
    p = prepare_scenario("circle_800m_6_35").guidance.params
    assert (p["c1"], p["c2"], p["k"], p["eps"], p["feedforward"]) == (0.7, 0.002, 0.21, 0.7, True)
    p = prepare_scenario("circle_400m_6_34").guidance.params
    assert (p["c1"], p["c2"], p["k"], p["eps"], p["feedforward"]) == (0.9, 0.012, 0.24, 0.7, False)
    for name in ("3d_nominal", "3d_disturbance"):
        p = prepare_scenario(name).guidance.params
        # the gains are the thesis's but eps2, the vertical boundary layer: 2.0 instead of
        # 0.4, the smallest change with 6 dB / 45 deg outer-loop margins (the scenario file,
        # tests/harness/test_nz_loop.py); roll_on_weight is how F_lat, F_vert become phi_req
        # ((7.19), a documented choice in the scenario file)
        assert p == dict(c1=0.7, c2=0.002, c3=0.17, c4=0.69, k_delta1=0.05, k1=0.02,
                         k_delta2=1.2, k2=0.5, eps1=0.7, eps2=2.0, roll_on_weight=True)
        # and the pitch loop is the thesis's Appendix B lag (1.5 s + 1.5) / (s + 0.05)
        lag = prepare_scenario(name).autopilot.loops.pitch.lag
        assert (tuple(lag.num), tuple(lag.den)) == ((1.5, 1.5), (1.0, 0.05))
    d = prepare_scenario("3d_disturbance")
    assert d.disturbances.wind_e_m_s == -4.0          # an east wind blows from the east
    assert d.sensors.gps.outages_s[-1][1] == tt.GPS_RETURN_S
    assert prepare_scenario("sharp_turn_135").guidance.phi_ref_limit_rad == pytest.approx(
        math.radians(30.0))
    assert prepare_scenario("sim_vs_flight_circle").faults.cy0 == -0.013


CHAPTER_4 = ("linear_l0003_1000m", "linear_l0002_1000m", "linear_l00035_m800m",
             "linear_l00035_m1250m", "linear_l00035_m1500m", "piecewise_m500m",
             "piecewise_m1000m", "piecewise_m1500m")


def test_chapter_4_scenarios_carry_a_continuous_course_error():
    # section 4.2.2: the thesis's chi_e is continuous (209 deg); the others keep the default
    from harness.sim.initial import build_mission
    for name in CHAPTER_4:
        sc = prepare_scenario(name)
        assert sc.mission.continuous_course_error and build_mission(sc).continuous_course_error
    assert not build_mission(prepare_scenario("straight_500m")).continuous_course_error


def test_sharp_turn_heading_change_is_135_deg():
    wps = prepare_scenario("sharp_turn_135").mission.waypoints
    c1 = math.atan2(wps[1].east_m - wps[0].east_m, wps[1].north_m - wps[0].north_m)
    c2 = math.atan2(wps[-1].east_m - wps[1].east_m, wps[-1].north_m - wps[1].north_m)
    assert math.degrees(c2 - c1) == pytest.approx(135.0, abs=0.01)


def test_on_surface_time_matches_the_small_angle_solution():
    # for c2 |y| << 1, sin(c1 atan(c2 y)) ~ c1 c2 y, so T = ln(y1/y0) / (V c1 c2) (4.2)
    c1, c2, v = 0.7, 1e-6, 35.0
    assert oracles.on_surface_time_s(500.0, 50.0, c1, c2, v) == pytest.approx(
        math.log(10.0) / (v * c1 * c2), rel=1e-6)


def test_circle_offset_balances_the_law():
    y = oracles.circle_offset_no_ff_m(800.0, 35.0, 0.9, 0.012, 0.24, 0.7)
    s = 0.9 * math.atan(0.012 * y)
    assert 0.24 * s / (s + 0.7) == pytest.approx(35.0 ** 2 / (G * (800.0 + y)), rel=1e-9)
    # more speed, more offset; a law too weak for the circle has no equilibrium
    assert oracles.circle_offset_no_ff_m(800.0, 30.0, 0.9, 0.012, 0.24, 0.7) < y
    assert math.isnan(oracles.circle_offset_no_ff_m(100.0, 40.0, 0.9, 0.012, 0.05, 0.7))


def test_reach_point_unwraps_the_course_error():
    # a course error that passes 180 deg: wrapped it jumps, unwrapped it reaches 200 deg
    chi = np.radians(np.linspace(150.0, 250.0, 101))
    wrapped = np.angle(np.exp(1j * chi))
    lam = 0.0035
    ye = -np.radians(200.0) / lam * np.ones_like(chi)      # on the surface at 200 deg
    t, y, c = kpi.reach_point(np.arange(101.0), ye, wrapped, lam, s1_max=0.01)
    assert c == pytest.approx(200.0, abs=1.0) and y == pytest.approx(ye[0])


def test_target_verdicts():
    ok = tt.Target("x", "m", 10.0, "src", 1.0, "r")
    assert ok.verdict(10.5) == "pass" and ok.verdict(12.0) == "FAIL"
    assert ok.verdict(math.nan) == "FAIL"
    le = tt.Target("x", "m", 1.0, "src", 0.0, "r", comparison="le")
    assert le.check(0.5) and not le.check(1.5)
    known = tt.Target("x", "m", 10.0, "src", 1.0, "r", reproduced=False, difference="why")
    assert known.verdict(20.0) == "differs: why"
    assert known.verdict(10.2).startswith("FAIL")      # a stale difference is not hidden
    ind = tt.Target("x", "m", 10.0, "src", 1.0, "r", reproduced=False, reference_value=20.0,
                    difference="why")
    assert ind.verdict(20.5) == "differs: why" and ind.verdict(15.0).startswith("FAIL")
    assert ind.verdict(10.5).startswith("FAIL")         # back at the thesis: stale
    wide = tt.Target("x", "m", 10.0, "src", 15.0, "r", reproduced=False, reference_value=20.0,
                     difference="why", thesis_tolerance=2.0)
    assert wide.differs_from_thesis(20.0) and not wide.differs_from_thesis(11.0)
    rep = tt.Target("x", "m", 10.0, "src", 0.0, "", kind="report", difference="path")
    assert rep.verdict(99.0) == "reported: path"


def _frame(t, **cols):
    n = len(t)
    base = dict(t_s=t, guidance_engaged=np.ones(n, bool), ye_m=np.zeros(n),
                chie_rad=np.zeros(n), ze_m=np.zeros(n), gammae_rad=np.zeros(n),
                s1=np.zeros(n), s2=np.zeros(n), leg=np.zeros(n, int), vg_m_s=np.full(n, 35.0),
                phi_ref_rad=np.zeros(n), theta_ref_rad=np.zeros(n), lat_guidance_t_s=t)
    base.update(cols)
    return pd.DataFrame(base)


def test_3d_gps_return_metrics_on_a_hand_made_log():
    # errors 0 until the GPS returns at 200 s, then 500 m / -80 m decaying with time
    # constants 20 s and 5 s: first within 10 % at 20 ln 10 and 5 ln 10 s after the return
    t = np.arange(0.0, 400.0, 0.1)
    after = np.clip(t - 200.0, 0.0, None)
    on = t >= 200.0
    ye = np.where(on, 500.0 * np.exp(-after / 20.0), 0.0)
    ze = np.where(on, -80.0 * np.exp(-after / 5.0), 0.0)
    df = _frame(t, ye_m=ye, ze_m=ze)
    # no law name: vertical from the finite s2, the GPS return from the scenario's outage
    meta = {"scenario": {"sensors": {"gps": {"outages_s": [[195.0, 200.0]]}}, "metrics": {}}}
    m = kpi.compute_metrics(df, meta=meta)
    assert m["gps_return_ye_m"] == pytest.approx(500.0)
    assert m["gps_return_ze_m"] == pytest.approx(-80.0)
    assert m["ye_recovery_s"] == pytest.approx(20.0 * math.log(10.0), abs=0.11)
    assert m["ze_recovery_s"] == pytest.approx(5.0 * math.log(10.0), abs=0.11)
    # steady: after both recoveries (and 20 s after the last leg change: none here)
    assert m["steady_pos_err_m"] == pytest.approx(500.0 * math.exp(-math.log(10.0)), rel=0.01)


def test_vertical_reaching_rate_after_the_gps_return_on_a_hand_made_log():
    # s2 near 0 until the GPS returns at 200 s, then 0.3 exp(-0.25 (t - 200)) on the 10 Hz
    # guidance ticks, held between them on the 50 Hz log: the fit from the peak to 10 % of
    # it (ln 10 / 0.25 = 9.2 s later) gives 0.25 /s
    t = np.round(np.arange(0.0, 300.0, 0.02), 2)
    tick = np.floor(t * 10.0) / 10.0
    s2 = np.where(t >= 200.0, 0.3 * np.exp(-0.25 * np.clip(tick - 200.0, 0.0, None)), 0.001)
    meta = {"scenario": {"sensors": {"gps": {"outages_s": [[195.0, 200.0]]}}, "metrics": {}}}
    m = kpi.compute_metrics(_frame(t, s2=s2), meta=meta)
    # the 10 Hz hold delays every sample of the fit alike, so the slope is kept: exact to
    # about 1e-4 (measured 5.5e-5), held to 1e-3
    assert m["s2_reaching_rate_per_s"] == pytest.approx(0.25, rel=1e-3)
    # half the rate: half the value (the KPI reads the reaching gain, not a threshold time)
    s2_slow = np.where(t >= 200.0, 0.3 * np.exp(-0.125 * np.clip(tick - 200.0, 0.0, None)),
                       0.001)
    m2 = kpi.compute_metrics(_frame(t, s2=s2_slow), meta=meta)
    assert m2["s2_reaching_rate_per_s"] == pytest.approx(0.125, rel=1e-3)
    # no GPS outage: undefined, with the reason
    m3 = kpi.compute_metrics(_frame(t, s2=s2), meta={"scenario": {"metrics": {}}})
    assert math.isnan(m3["s2_reaching_rate_per_s"])
    assert "s2_reaching_rate_per_s: the scenario has no GPS outage" in m3[kpi.NOTES_KEY]
    # |s2| that never falls to 10 % of its peak: undefined
    m4 = kpi.compute_metrics(_frame(t, s2=np.where(t >= 200.0, 0.3, 0.001)), meta=meta)
    assert math.isnan(m4["s2_reaching_rate_per_s"])


def test_piecewise_crossing_metric_on_a_hand_made_log():
    t = np.arange(0.0, 100.0, 0.5)
    ye = -1000.0 + 10.0 * t                       # crosses -400 m at t = 60 s
    chi = np.where(t < 60.0, 1.4, 1.4 - 0.01 * (t - 60.0))
    # the law's declared surface (run.json's law.sliding_surface), as smc_piecewise declares it
    surf = SlidingSurface.linear(0.0035, ye_lim_m=400.0, chie_lim_rad=1.4)
    meta = {"scenario": {"metrics": {}}, "law_params": {"lam_per_m": 0.0035, "ye_lim_m": 400.0},
            "law": {"sliding_surface": surf.to_dict()}}
    m = kpi.compute_metrics(_frame(t, ye_m=ye, chie_rad=chi), meta=meta)
    assert m["chie_at_ye_m400_deg"] == pytest.approx(math.degrees(1.4))
    assert m["max_chie_deg"] == pytest.approx(math.degrees(1.4))
    assert m["converged"] == 1.0                  # ends at -5 m, inside the 10 m band
    assert "reach_time_s" not in m                # not the linear surface everywhere


def test_linear_reach_point_on_a_hand_made_log():
    # chi_e = 90 deg flying at the line from -800 m at 35 m/s: s1 = pi/2 + lam ye climbs
    # from -1.23 and enters |s1| <= 0.1 at s1 = -0.1, ye = -(pi/2 + 0.1) / lam = -477 m,
    # i.e. t = (800 + ye) / 35 s after the start
    lam, v = 0.0035, 35.0
    t = np.arange(0.0, 40.0, 0.1)
    ye = -800.0 + v * t
    meta = {"scenario": {"metrics": {}}, "law_params": {"lam_per_m": lam, "k": 0.7},
            "law": {"sliding_surface": SlidingSurface.linear(lam).to_dict()}}
    m = kpi.compute_metrics(_frame(t, ye_m=ye, chie_rad=np.full_like(t, math.pi / 2)),
                            meta=meta)
    y_reach = -(math.pi / 2 + kpi.REACH_S1) / lam
    assert m["reach_ye_m"] == pytest.approx(y_reach, abs=v * 0.1)
    assert m["reach_time_s"] == pytest.approx((800.0 + y_reach) / v, abs=0.1)
    assert m["reach_chie_deg"] == pytest.approx(90.0)
    assert "chie_at_ye_m400_deg" not in m          # no outer parts


# ------------------------------------------------------------------------------- the flights

@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The whole programme, flown once on the machine's cores (as thesis-report does)."""
    out = tmp_path_factory.mktemp("programme")
    records = pg.run_programme(pg.programme(), out, workers=os.cpu_count(), plots=False)
    return {r["label"]: r for r in records}


def _ours(flown, t):
    v = flown[t.scenario]["metrics"].get(t.metric)
    return math.nan if v is None else float(v)


@pytest.mark.sweep
def test_every_run_completes(flown):
    bad = {k: (r["status"], r["reason"]) for k, r in flown.items() if r["status"] != "completed"}
    assert not bad


@pytest.mark.sweep
@pytest.mark.parametrize("target", [t for t in tt.ALL_TARGETS if t.kind == "compare"
                                    and not t.scenario.startswith("straight_")],
                         ids=lambda t: f"{t.scenario}:{t.metric}")
def test_programme_against_thesis(flown, target):
    """straight_108m/500m are compared in test_thesis_straight.py (same targets)."""
    ours = _ours(flown, target)
    why = (f"{target.scenario} {target.metric}: ours {ours:.4g}, thesis {target.thesis_value:g} "
           f"({target.source}), tolerance {target.tolerance:.3g}: {target.reason}")
    if target.reproduced:
        assert target.check(ours), why
        return
    # a known difference must be real: outside the thesis's own precision ...
    assert target.differs_from_thesis(ours), "listed as a difference but matches: " + why
    # ... and, when there is an independent value, ours must agree with that
    if target.reference_value is not None:
        assert target.check(ours), why + f"; independent value {target.reference_value:.4g}"


@pytest.mark.sweep
@pytest.mark.parametrize("claim", tt.ORDERING_CLAIMS, ids=lambda c: c.name)
def test_ordering_claims(flown, claim):
    a = flown[claim.smaller]["metrics"][claim.metric]
    b = flown[claim.larger]["metrics"][claim.metric]
    assert claim.holds(a, b) == claim.reproduced, (claim.name, a, b, claim.difference)


# --------------------------------------------------------- the causes of known differences

def _continuous_linear_run(y0_m, chie0_rad, wrap, lam=0.0035, v=35.0, k=0.7, eps=0.3,
                           tau_s=0.5, t_end_s=300.0, dt_s=0.01):
    """(3.16)/(3.17) with law (4.4) and a first-order roll lag, χe continuous or wrapped.

    An independent integration (not the guidance library) of what section 4.2.2 describes.
    Returns the final (ye, χe).
    """
    y, chi, phi = y0_m, chie0_rad, 0.0
    lim = math.radians(35.0)
    for _ in range(int(round(t_end_s / dt_s))):
        ce = math.remainder(chi, 2 * math.pi) if wrap else chi
        s = ce + lam * y
        u = -lam * v * v / G * math.sin(ce) - k * s / (abs(s) + eps)
        phi += dt_s * (max(-lim, min(lim, math.atan(u))) - phi) / tau_s
        y += dt_s * v * math.sin(chi)
        chi += dt_s * G * math.tan(phi) / v
    return y, chi


@pytest.mark.sweep
def test_linear_1500m_slides_unstably_to_where_4_5_stops_it(flown, tmp_path):
    """Section 4.2.2's -1500 m run reaches the surface beyond 180 deg and then slides away
    from the line. With χe continuous (the chapter-4 scenarios' mission option) the flown
    run ends where (4.5) stops that sliding, ye = -2π/λ with χe = 360 deg, as the
    independent integration does; the same scenario with a wrapped χe loops once and
    converges (what the option removes)."""
    lam = 0.0035                                    # the scenario's lambda_1
    end = tt.L4_UNSTABLE_END_YE_M
    rec = flown["linear_l00035_m1500m"]
    assert rec["status"] == "completed"             # well inside the divergence limit
    df = load_run_dir(rec["out_dir"]).telemetry
    df = df[df["guidance_engaged"]]
    # on the surface within the sliding accuracy |s1| <= REACH_S1 (section 6.3.3)
    assert df["ye_m"].iloc[-1] == pytest.approx(end, abs=tt.REACH_S1 / lam)
    assert df["chie_rad"].iloc[-1] == pytest.approx(2 * math.pi, abs=tt.REACH_S1)
    assert rec["metrics"]["reach_chie_deg"] > 180.0   # reached where (4.5) diverges
    y_cont, chi_cont = _continuous_linear_run(-1500.0, math.pi / 2, wrap=False)
    assert y_cont == pytest.approx(end, abs=1.0) and chi_cont == pytest.approx(2 * math.pi,
                                                                               abs=1e-3)
    # the wrapped course error: the law's s1 jumps by -2 pi at 180 deg, the aircraft turns
    # a full circle and converges, in our flight and in the independent integration
    wrapped = _fly("linear_l00035_m1500m", tmp_path, {"mission.continuous_course_error": False})
    w = wrapped.telemetry[wrapped.telemetry["guidance_engaged"]]
    assert abs(w["ye_m"].iloc[-1]) < kpi.CONVERGED_BAND_M
    assert np.degrees(np.abs(np.unwrap(w["chie_rad"].to_numpy()))).max() > 360.0
    assert abs(_continuous_linear_run(-1500.0, math.pi / 2, wrap=True)[0]) < 1.0
    # for -800 / -1250 m, where chi_e never passes 180 deg, the integration converges
    for y0 in (-800.0, -1250.0):
        assert abs(_continuous_linear_run(y0, math.pi / 2, wrap=False)[0]) < 1.0


@pytest.mark.sweep
def test_cause_circle_6_35_offset_is_standing_not_periodic(flown, tmp_path):
    """Without the yaw channel (``autopilot.loops.yaw.mode = "off"``, the rudder at trim) the
    (6.35) circles' error is a standing offset outside the circle (|mean| larger than half the
    peak-to-peak), which is what a steady bank shortfall against a weak correction gives, not
    the periodic error a wind would. With the yaw channel (default) it is gone: |mean| <= 1.5 m
    (issue 10; tests/harness/test_lateral_targets.py)."""
    from harness.kpi import steady_window
    for name in ("circle_800m_6_35", "circle_400m_6_35"):
        run = _fly(name, tmp_path, {"autopilot.loops.yaw.mode": "off"})
        st = steady_window(run.telemetry, run.meta["scenario"]["metrics"]["steady_window_s"])
        ye = st["ye_m"].to_numpy()
        assert ye.mean() < 0.0                             # outside a clockwise circle
        assert abs(ye.mean()) > 0.5 * (ye.max() - ye.min()), name


@pytest.mark.sweep
def test_cause_3d_vertical_channel_limit_cycles(flown):
    """The 3-D differences come from the vertical channel's limit cycle: |s2| stays far above
    the thesis's 0.01 on the long straight legs of the nominal run."""
    from harness.api import load_run
    run = load_run(flown["3d_nominal"]["out_dir"])
    df = run.telemetry[run.telemetry["guidance_engaged"]]
    leg = df.loc[(df["t_s"] - 220.0).abs().idxmin(), "leg"]     # the 4 km northbound leg
    straight = df[(df["leg"] == leg) & (df["t_s"] > 190.0)]
    assert straight["t_s"].max() - straight["t_s"].min() > 60.0
    assert np.abs(straight["s2"]).max() > 10 * 0.01


#: |φ_ref| that counts as "at the 35 deg roll limit" (the limit less 1 deg of reading).
PHI_AT_LIMIT_DEG = 34.0
#: The side force removed must take away most of the (6.35) standing offset: what is left is
#: below this fraction of the nominal mean offset (measured 0.17 at 800 m, 0.33 at 400 m).
CY_OFFSET_LEFT_MAX = 0.4


def _fly(name, tmp_path, overrides):
    from harness.api import load_run, run_scenario
    res = run_scenario(name, overrides=overrides, plots=False, out_dir=tmp_path / name)
    return load_run(res.out_dir)


@pytest.mark.sweep
def test_cause_circle_6_35_is_the_side_force(flown, tmp_path):
    """The (6.35) offset of the uncoordinated turn (yaw channel off, the rudder at trim) is its
    side force: with CY = 0 most of the mean offset goes, and the 400 m circle's band meets
    the thesis's, which the uncoordinated turn does not. The yaw channel (default) removes the
    same side force by coordinating the turn (a_y = 0)."""
    from harness.kpi import steady_window
    off = {"autopilot.loops.yaw.mode": "off"}
    for name in ("circle_800m_6_35", "circle_400m_6_35"):
        target = next(t for t in tt.ALL_TARGETS
                      if t.scenario == name and t.metric == "steady_ye_max_m")
        nominal = _fly(name, tmp_path / "off", off)
        cy0 = _fly(name, tmp_path, {**off, "faults.aero_factors.CY": tt.CIRCLE_CAUSE_CY_FACTOR})
        win = nominal.meta["scenario"]["metrics"]["steady_window_s"]
        m_nom = steady_window(nominal.telemetry, win)["ye_m"].mean()
        m_cy0 = steady_window(cy0.telemetry, win)["ye_m"].mean()
        assert abs(m_cy0) < CY_OFFSET_LEFT_MAX * abs(m_nom), (name, m_nom, m_cy0)
        assert not target.check(nominal.metrics["steady_ye_max_m"])
        if name == "circle_400m_6_35":
            assert target.check(cy0.metrics["steady_ye_max_m"]), cy0.metrics["steady_ye_max_m"]


def load_run_dir(d):
    from harness.api import load_run
    return load_run(d)


@pytest.mark.sweep
def test_cause_3d_nominal_steady_error_is_the_start_offset(flown):
    """The nominal run's steady maximum is on the first leg (the 30 m start offset still
    sliding), and after the first leg change the steady error is several times smaller."""
    run = load_run_dir(flown["3d_nominal"]["out_dir"])
    df = run.telemetry[run.telemetry["guidance_engaged"]]
    t = df["t_s"].to_numpy()
    leg = df["leg"].to_numpy()
    pos = np.maximum(np.abs(df["ye_m"].to_numpy()), np.abs(df["ze_m"].to_numpy()))
    changes = t[1:][leg[1:] != leg[:-1]]
    since = np.full_like(t, np.inf)
    for tk in changes:
        since = np.where(t >= tk, t - tk, since)
    first = np.isinf(since) & (t >= t[0] + tt.STEADY_AFTER_LEG_S)
    later = np.isfinite(since) & (since >= tt.STEADY_AFTER_LEG_S)
    steady_max = flown["3d_nominal"]["metrics"]["steady_pos_err_m"]
    assert pos[first].max() == pytest.approx(steady_max)
    assert pos[later].max() < 0.7 * steady_max


@pytest.mark.sweep
def test_cause_3d_disturbance_phi_peak_is_the_atan2_coupling(flown, tmp_path):
    """With phi_req = atan2(F_lat, F_vert) the vertical recovery from 80 m above drives the
    roll reference to the 35 deg limit, as in the thesis; the weight-referenced phi_req our
    scenario flies does not go there."""
    ours = load_run_dir(flown["3d_disturbance"]["out_dir"])
    assert np.degrees(np.abs(ours.telemetry["phi_ref_rad"])).max() < PHI_AT_LIMIT_DEG
    run = _fly("3d_disturbance", tmp_path, {"guidance.params.roll_on_weight": False})
    df = run.telemetry
    rec = flown["3d_disturbance"]["metrics"]["ze_recovery_s"]
    w = (df["t_s"] >= tt.GPS_RETURN_S) & (df["t_s"] <= tt.GPS_RETURN_S + rec + 5.0)
    assert np.degrees(np.abs(df.loc[w, "phi_ref_rad"])).max() >= PHI_AT_LIMIT_DEG


def test_a_seed_inside_the_tolerance_within_a_straddling_band_still_differs():
    # lon_p200m_gp10: steady |ze| <= 2 m against seeds 1.96-2.45 m; seed 4 (1.96) was
    # "FAIL (listed as a difference but within tolerance)", a seed change turning CI red
    from harness.thesis import pins as tp
    from harness.thesis.compare import pinned_verdict
    t = tt.Target("lon_x", "ze_m", 0.0, "src", 2.0, "r", comparison="le", reproduced=False,
                  difference="the relay cycle")
    vals = {1: 2.45, 2: 2.26, 3: 2.18, 4: 1.96, 5: 2.32}
    lo, hi, m = tp.band(list(vals.values()), 2.0)
    straddling = {("lon_x", "ze_m"): tp.Pin("lon_x", "ze_m", vals, lo, hi, m)}
    v, _ = pinned_verdict(t, 1.96, t.verdict(1.96), straddling)
    assert v.startswith("differs: the relay cycle (this run is within the thesis's tolerance")
    assert pinned_verdict(t, 2.45, t.verdict(2.45), straddling)[0] == "differs: the relay cycle"
    # a fix past the seeds' spread towards the thesis is stale though the band (its low end
    # below 0 m) still holds it: the difference is closed and the targets file must say so
    assert straddling[("lon_x", "ze_m")].holds(1.5)
    assert pinned_verdict(t, 1.5, t.verdict(1.5), straddling)[0].startswith(
        "FAIL (listed as a difference but within tolerance")
    # every seed within the tolerance: the difference is closed, the file stale
    inside = {("lon_x", "ze_m"): tp.Pin("lon_x", "ze_m", {1: 0.5, 2: 0.6}, 0.4, 0.7, 0.1)}
    assert pinned_verdict(t, 0.55, t.verdict(0.55), inside)[0].startswith(
        "FAIL (listed as a difference but within tolerance")
    # out of the band: a regression, whatever the tolerance says
    assert pinned_verdict(t, 9.0, t.verdict(9.0), straddling)[0].startswith(
        "FAIL (a known difference, but ours is above our pinned band")
