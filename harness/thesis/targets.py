"""The thesis's flight numbers that our runs are compared with, and the tolerances, with reasons.

One place for every comparison with the thesis (extend it for the whole programme). Each
:class:`Target` names a scenario, a metric of :mod:`harness.kpi`, the thesis's value and
where it is printed, the tolerance and why that tolerance. Where our result differs from the
thesis and we know why, the target says so (``reproduced=False``), gives the cause and an
independent value that our result is checked against instead; the thesis number is still
reported beside ours.

The independent values come from :mod:`harness.thesis.oracles` (the laws on their own
sliding surfaces and equilibria); the constants the KPIs share (``REACH_S1``,
``STEADY_AFTER_LEG_S``, ``RECOVERY_FRACTION``) from :mod:`harness.kpi`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from harness.kpi import (RECOVERY_FRACTION, REACH_S1, S1_ACCURACY,  # noqa: F401 (re-exported)
                         STEADY_AFTER_LEG_S)
from harness.thesis.oracles import (circle_offset_no_ff_m, on_surface_roll_peak,  # noqa: F401
                                    on_surface_time_s, vertical_reach_length_m)


@dataclass(frozen=True)
class Target:
    """One number of the thesis to compare a run with.

    Attributes
    ----------
    scenario, metric : str
        Scenario name and key of ``metrics.json``.
    thesis_value : float
        The thesis's value (its unit is the metric's).
    source : str
        Where the thesis gives it.
    tolerance : float
        Accepted |ours − reference|, same unit.
    reason : str
        Why that tolerance.
    reproduced : bool
        False when our value is known to differ from the thesis's; then ``reference_value``
        (an independent computation) is what the test checks, and ``difference`` says why.
    reference_value : float or None
        Independent value for a non-reproduced target.
    difference : str
        Cause of the difference with the thesis.
    use_abs : bool
        Compare |ours| (for signed metrics such as ``ye_at_max_phi_ref_m``).
    """

    scenario: str
    metric: str
    thesis_value: float
    source: str
    tolerance: float
    reason: str
    reproduced: bool = True
    reference_value: float | None = None
    difference: str = ""
    use_abs: bool = False
    #: ``"abs"``: |ours − reference| <= tolerance; ``"le"`` / ``"ge"``: a bound the thesis
    #: states ("less than", "stays below"), ours <= reference + tolerance (>= − tolerance).
    comparison: str = "abs"
    #: ``"compare"`` (pass/fail) or ``"report"``: a number the thesis gives for something our
    #: scenario cannot share (e.g. a path it does not describe); shown beside ours, no verdict.
    kind: str = "compare"
    unit: str = ""
    #: For a known difference checked against an independent value: the precision of the
    #: thesis's own number (|ours − thesis| above it shows the difference is real); None
    #: uses ``tolerance``.
    thesis_tolerance: float | None = None

    def differs_from_thesis(self, ours: float) -> bool:
        """Whether ours is outside the thesis's number by more than its precision."""
        v = abs(ours) if self.use_abs else ours
        if not math.isfinite(v):
            return True
        if self.reference_value is None:
            return not self.check(ours)
        tol = self.tolerance if self.thesis_tolerance is None else self.thesis_tolerance
        return abs(v - self.thesis_value) > tol

    @property
    def unit_text(self) -> str:
        """The target's unit, or the one its metric name ends with ('' if none)."""
        if self.unit:
            return self.unit
        for suffix, unit in (("_m_s", "m/s"), ("_deg", "deg"), ("_s", "s"), ("_m", "m")):
            if self.metric.endswith(suffix):
                return unit
        return ""

    def reference(self) -> float:
        """The value our run is checked against (NaN: a known difference with no
        independent value; then :meth:`check` compares with the thesis's number)."""
        if self.reproduced or self.reference_value is None:
            return self.thesis_value
        return float(self.reference_value)

    def check(self, ours: float) -> bool:
        """Whether our value is within tolerance of the reference."""
        v = abs(ours) if self.use_abs else ours
        if not math.isfinite(v):
            return False
        ref = self.reference()
        if self.comparison == "le":
            return v <= ref + self.tolerance
        if self.comparison == "ge":
            return v >= ref - self.tolerance
        return abs(v - ref) <= self.tolerance

    def verdict(self, ours: float) -> str:
        """``pass``, ``FAIL``, ``differs: <cause>`` or ``reported: <why>`` for the report."""
        if self.kind == "report":
            return f"reported: {self.difference}" if self.difference else "reported"
        if self.reproduced:
            return "pass" if self.check(ours) else "FAIL"
        if self.reference_value is None:
            # a known difference: a value inside the thesis's tolerance means the targets
            # file is stale, and the report says so rather than hiding it
            return ("FAIL (listed as a difference but within tolerance of the thesis)"
                    if self.check(ours) else f"differs: {self.difference}")
        if not self.differs_from_thesis(ours):
            return "FAIL (listed as a difference but within the thesis's precision)"
        return (f"differs: {self.difference}" if self.check(ours)
                else "FAIL (differs from the thesis and from the independent value)")


_PEAK_35, _, _, _ = on_surface_roll_peak(0.9, 0.012, 0.24, 0.7, 35.0)
_PEAK_35_S1, _, _, _ = on_surface_roll_peak(0.9, 0.012, 0.24, 0.7, 35.0, s1_dev=S1_ACCURACY)

_SETTLE_REASON = ("the thesis reads the time off a figure ('~') and its ground speed varied "
                  "31-35 m/s (section 6.5): time on the surface scales with 1/Vg, so about "
                  "+/-6 %, plus half a second of reading")
_PEAK_REASON = (f"on the surface (6.34) gives {_PEAK_35:.1f} deg at 35 m/s; a run within the "
                f"design's sliding accuracy |s1| <= {S1_ACCURACY} (section 6.3.3) can sit up "
                f"to {_PEAK_35_S1 - _PEAK_35:.1f} deg above it")
_YE_PEAK_REASON = ("the on-surface effort is flat: within 2 % of its maximum from ye = 50 to "
                   "71 m (Fig. 6.10), so sensor noise moves the sample of the peak across "
                   "that band")

TARGETS: tuple[Target, ...] = (
    # ---- section 6.4.1.2, large track error: 500 m
    Target("straight_500m", "settle_time_10m_s", 19.0, "section 6.4.1.2, Fig. 6.16",
           2.0, _SETTLE_REASON),
    Target("straight_500m", "overshoot_m", 0.0, "section 6.4.1.2 ('no overshoot')",
           3.0, "default GPS noise is 1.7 m (1 sigma) per axis with a 60 s correlation time: "
           "a crossing of less than ~2 sigma is the sensor's, not the law's"),
    Target("straight_500m", "ye_at_max_phi_ref_m", 55.0, "section 6.4.1.2; Fig. 6.10",
           15.0, _YE_PEAK_REASON, use_abs=True),
    Target("straight_500m", "max_abs_phi_ref_deg", 35.0, "section 6.4.1.2, Fig. 6.18",
           _PEAK_35_S1 - _PEAK_35 + 0.5, _PEAK_REASON + " (+0.5 deg for sensor noise)",
           reproduced=False, reference_value=_PEAK_35,
           difference=(f"(6.34) cannot command 35 deg on or near its surface at 35 m/s: its "
                       f"maximum there is {_PEAK_35:.1f} deg (Fig. 6.10 is that curve, and "
                       "the thesis's own 108 m flight peaks at 25 deg). 35 deg needs "
                       "u = tan 35 deg = 0.70, i.e. Vg = 42.6 m/s on the surface or a run "
                       "far off it; the flight's ground speed or its distance from the "
                       "surface at that moment is not given, so the 35 deg is reported, not "
                       "matched")),
    # ---- section 6.4.1.1, small track error: 108 m
    Target("straight_108m", "settle_time_10m_s", 6.5, "section 6.4.1.1, Fig. 6.13",
           1.0, _SETTLE_REASON),
    Target("straight_108m", "max_abs_phi_ref_deg", 25.0, "section 6.4.1.1, Fig. 6.15",
           _PEAK_35_S1 - _PEAK_35 + 0.5, _PEAK_REASON + " (+0.5 deg for sensor noise)"),
    Target("straight_108m", "ye_at_max_phi_ref_m", 55.0, "section 6.4.1.1; Fig. 6.10",
           15.0, _YE_PEAK_REASON, use_abs=True),
)



# ============================================================================================
# The whole flight-test programme (chapters 4, 6 and 7): numbers, tolerances, reasons.
# Every metric named here is a KPI of the harness.kpi registry (in metrics.json of each run;
# the programme's own are in harness/kpi/programme_kpis.py), so sweeps can gate them too.
# ============================================================================================

#: Reading precision of a time the thesis gives as "~X s" off a figure, s.
READ_S = 0.5
#: What the thesis's "approximately X" is read to hold: X within 10 %.
APPROX_REL = 0.1
#: Chapter 4 gives no speed. The YAK-54 cruises at 30-40 m/s (section 6.3); a time spent
#: sliding scales with 1/V, so a time at the thesis's unknown speed lies within
#: 35/30 - 1 = +16.7 % (and 1 - 35/40 = -12.5 %) of ours at 35 m/s; the larger side is used.
SPEED_REL = 35.0 / 30.0 - 1.0
#: Half the rounding of a distance the text gives to tens of metres ("~450 m"), m.
ROUND_M = 25.0
#: Half the rounding of an angle the text gives to whole degrees, deg.
ROUND_DEG = 0.5
#: 3d_disturbance: time of the GPS return, s (section 7.5.3).
GPS_RETURN_S = 200.0
#: Windless dead-reckoning drift in 3d_disturbance's 5 s outage: 4 m/s x 5 s, m.
OUTAGE_DRIFT_M = 20.0


_L4_SETTLE = (f"time read off Fig. 4.4 (+/-{READ_S} s) at a speed chapter 4 does not give: "
              f"the YAK-54's 30-40 m/s cruise moves a sliding time by up to "
              f"{100 * SPEED_REL:.1f} % of ours at 35 m/s")
_L4_REACH_YE = (f"the reach instant is |s1| <= {REACH_S1} (section 6.3.3's accuracy), which "
                f"moves ye by {REACH_S1}/lambda = {REACH_S1 / 0.0035:.0f} m along the surface, "
                f"plus {ROUND_M:.0f} m for the text's rounding")
_L4_REACH_CHI = (f"the reach instant |s1| <= {REACH_S1} rad moves chi_e by "
                 f"{math.degrees(REACH_S1):.1f} deg, plus {ROUND_DEG} deg of rounding")
_L4_START = ("the text gives neither the initial heading nor the speed of the chapter-4 runs; "
             "they start flying straight at the line (chi_e(0) = 90 deg) at 35 m/s, the start "
             "whose -800 m reach point matches the thesis's")
#: Where section 4.2.2's unstable sliding ends: on s1 = chi_e + lambda ye = 0 with
#: lambda |ye| > pi, ye_dot = -Vg sin(lambda ye) (4.5) drives ye away from the line until
#: sin vanishes again, at lambda |ye| = 2 pi (chi_e = 360 deg: parallel to the path), m.
#: Needs the continuous chi_e the chapter-4 scenarios set (mission.continuous_course_error).
L4_UNSTABLE_END_YE_M = -2.0 * math.pi / 0.0035
_L4_UNSTABLE = ("a bound: after the reach, unstable sliding moves ye away from the line, so "
                "chi_e = -lambda ye on the surface climbs past the reach value (towards "
                f"360 deg at ye = {L4_UNSTABLE_END_YE_M:.0f} m, where (4.5) stops it)")
#: Side-force factor of the checkable cause of the (6.35) circle offset (aero/uncertainty/CY).
CIRCLE_CAUSE_CY_FACTOR = 0.0
_CIRCLE_FF = ("with the yaw channel on (issue 10: turn coordination to a_y = 0) the standing "
              "offset of the uncoordinated turn is gone (|mean| 0.29 / 0.65 / 0.50 m, seeds "
              "1-3) and the band is 3.22 / 5.47 / 3.37 m: seed 2 stays 0.5 m outside. (6.35) "
              "is soft near the path (k c1 c2 / eps = 4.2e-4 per m of ye, about 42 m per "
              "degree of roll-tracking error) and the band is read on the measured ye, which "
              "carries the GPS's 1.7 m (1 sigma, 60 s) error. Without the yaw channel "
              "(autopilot.loops.yaw.mode = 'off') the run sits outside the circle by about "
              "10 m (800 m) and 13 m (400 m): the side force CYbeta beta of the skidding turn "
              "(faults.aero_factors.CY = 0 removes most of it, test_cause_circle_6_35_is_the_"
              "side_force)")
_PARK_L1 = ("the thesis does not give the L1 it flew; with L1 = 150 m "
            "(guidance.laws.ParkL1Params) Park's law is far stiffer near the path "
            "(2 V^2 / (g L1^2) = 0.011 per m) than (6.35) and holds a few metres. The L1 "
            "reading (docs/inner_loops.md): the 800 m flight's ~3 m is read at L1 = 500 m; "
            "there the 400 m circle holds 4.9-6.9 m, and no L1 below 2R gives ~20 m "
            "(11.4 m at 700 m, at the edge of convergence)")
_S2_NOISE = ("|s2| carries the height's noise through the steep vertical surface s2 = gamma_e "
             "- c3 atan(c4 ze): near the path c3 c4 = 0.117 rad per metre of ze, so the "
             "altimeter's 0.3 m (1 sigma, 3d_nominal) or the GPS altitude's error "
             "(3d_disturbance) is some 0.04 rad of s2; with every sensor's noise off "
             "3d_nominal's steady maximum is 0.012 (seed 1), about the thesis's 0.01. The "
             "vertical channel flies the n_z loop at command gain 0.25 with eps2 2.0 (6 dB / "
             "45 deg outer-loop margins, docs/inner_loops.md; the thesis's eps2 0.4 cannot be "
             "flown with them)")
_NOM_ANGLE = ("the steady maximum is chi_e on the first leg, 20 s after engagement, where the "
              "30 m start offset is still sliding onto s1 = 0 (the window of "
              "steady_pos_err_m): 1.2 deg with every sensor's noise off (seed 1); gamma_e "
              "stays below ~0.8 deg (0.1 deg noise-free)")
_NOM_STEADY = ("the steady window starts 20 s after engagement, on the first leg, where the "
               "30 m start offset is still reaching and sliding onto s1 = 0 (near the path "
               "c1 c2 Vg = 0.049 /s, a 20 s time constant): the steady maximum is there "
               "(test_cause_3d_nominal_steady_error_is_the_start_offset); after the first leg "
               "change it is 4.2-4.4 m lateral and 1.5-1.7 m vertical (seeds 1-3). With the "
               "thesis's path manager (mission.turn_lead_s 0) each 400 m arc entry lets chi_e "
               "reach ~3 deg in the roll-in, which the thesis's lateral gains take out slowly "
               "(reaching kDelta1/eps1 + k1 = 0.091 /s, sliding c1 c2 Vg = 0.049 /s): 6.4-7.3 m; "
               "the scenario's 0.32 s turn anticipation (the roll loop's lag) removes most of "
               "it, and what is left is the GPS's wander (1.7 m, 60 s) through the same soft "
               "gains (2.2-2.5 m with the GPS's horizontal noise off, test_with_the_gps_noise_off_the_3d_lateral_targets_are_met); "
               "the vertical error is the height's noise (" + _S2_NOISE[:58] + "...)")
_NOM_PEAK = ("the largest is at the first leg change (29 s), where the 30 m start offset has "
             "not yet slid in: 12.5-15.5 m of ye (seeds 1-3; c1 c2 Vg = 0.049 /s near the path, "
             "a 20 s time constant); from the second manoeuvre on the peaks are 1.5-7.5 m "
             "lateral and 0.9-3.2 m vertical, the thesis's ~5 m")
_DIST_STEADY = ("the steady window opens 20 s after the last leg change once both recoveries "
                "are done (t >= ~290 s): there the 500 m lateral recovery has just crossed the "
                "path and overshoots by 3.5-5.7 m (seeds 1-3, with the scenario's 0.32 s turn "
                "anticipation; 6-10 m without it), which the thesis's lateral gains close "
                "slowly (sliding c1 c2 Vg = 0.049 /s, a 20 s time constant), and the GPS's "
                "1.7 m (60 s) wander adds to it: 2.9-3.7 m with the GPS's horizontal noise off "
                "(test_with_the_gps_noise_off_the_3d_lateral_targets_are_met); |ze| stays within "
                "~2.3 m")
_DIST_PHI = ("the thesis's 35 deg comes from the MIMO coupling of phi_req = atan2(F_lat, "
             "F_vert): recovering from 80 m above, F_vert falls towards the n = 0 floor and "
             "phi_req runs to the limit (checked: the same run with roll_on_weight = false "
             "reaches 35 deg within the vertical recovery, test_cause_3d_disturbance_phi_peak_"
             "is_the_atan2_coupling); our scenarios use (7.19)'s weight-referenced phi_req, "
             "whose peak is the lateral demand alone")
#: Standing offsets of (6.34) without feed-forward on the 800 m and 400 m circles, m, by Vg.
_EQ800 = {v: circle_offset_no_ff_m(800.0, v, 0.9, 0.012, 0.24, 0.7) for v in (30, 35, 40)}
_EQ400 = {v: circle_offset_no_ff_m(400.0, v, 0.9, 0.012, 0.24, 0.7) for v in (30, 35, 40)}
_T_SURF_500 = on_surface_time_s(500.0, RECOVERY_FRACTION * 500.0, 0.7, 0.002, 35.0)
_LAT_RECOVERY = (f"on its own surface (c1 0.7, c2 0.002) at 35 m/s the law needs "
                 f"{_T_SURF_500:.0f} s just to slide from 500 m to "
                 f"{RECOVERY_FRACTION * 500:.0f} m (an independent integral); the thesis's "
                 f"~40 s is shorter than its surface allows at the YAK-54's speed")
#: On-surface time of the vertical surface s2 = γe − c3 atan(c4 ze) (5.5), same integral.
_T_SURF_80 = on_surface_time_s(80.0, RECOVERY_FRACTION * 80.0, 0.17, 0.69, 35.0)
_3D_PATH = ("the thesis's 3-D path is not given; ours (3d_nominal.toml) climbs at 5.7 deg "
            "and turns on 400 m arcs, so its pitch and roll references are its own")

PROGRAMME_TARGETS: tuple[Target, ...] = (
    # ---- section 4.2.1: linear surface, 1000 m
    Target("linear_l0003_1000m", "settle_time_10m_s", 65.0, "section 4.2.1, Fig. 4.4",
           SPEED_REL * 65.0 + READ_S, _L4_SETTLE, unit="s"),
    Target("linear_l0002_1000m", "settle_time_10m_s", 85.0, "section 4.2.1, Fig. 4.4",
           SPEED_REL * 85.0 + READ_S, _L4_SETTLE, unit="s"),
    # ---- section 4.2.2: linear surface, lambda 0.0035
    Target("linear_l00035_m800m", "reach_ye_m", -450.0, "section 4.2.2, Fig. 4.8",
           REACH_S1 / 0.0035 + ROUND_M, _L4_REACH_YE, unit="m"),
    Target("linear_l00035_m800m", "reach_chie_deg", 89.0, "section 4.2.2, Fig. 4.8",
           math.degrees(REACH_S1) + ROUND_DEG, _L4_REACH_CHI, unit="deg"),
    Target("linear_l00035_m800m", "reach_time_s", 15.0, "section 4.2.2",
           SPEED_REL * 15.0 + READ_S, _L4_SETTLE, reproduced=False,
           difference=_L4_START + "; closing 350 m in 15 s is a mean 23 m/s towards the "
           "line, so the thesis's run started less directly or slower", unit="s"),
    Target("linear_l00035_m800m", "converged", 1.0, "section 4.2.2 ('converges to zero')",
           0.0, "a yes/no outcome: |ye| < 10 m at the end of the run", unit=""),
    Target("linear_l00035_m1250m", "reach_time_s", 21.0, "section 4.2.2",
           SPEED_REL * 21.0 + READ_S, _L4_SETTLE, unit="s"),
    Target("linear_l00035_m1250m", "reach_ye_m", -750.0, "section 4.2.2, Fig. 4.8",
           REACH_S1 / 0.0035 + ROUND_M, _L4_REACH_YE, reproduced=False,
           difference=_L4_START + "; where the turn from the start meets the surface moves "
           "with both", unit="m"),
    Target("linear_l00035_m1250m", "reach_chie_deg", 146.0, "section 4.2.2, Fig. 4.8",
           math.degrees(REACH_S1) + ROUND_DEG, _L4_REACH_CHI, reproduced=False,
           difference=_L4_START + "; on the surface chi_e = lambda |ye|, so this follows "
           "the reach ye", unit="deg"),
    Target("linear_l00035_m1250m", "max_chie_deg", 90.0, "section 4.2.2 ('opposite to the "
           "desired direction until chi_e reaches 90 deg')", 0.0,
           "a bound: the run must fly away from WP[i+1] (chi_e > 90 deg) at some point",
           comparison="ge", unit="deg"),
    Target("linear_l00035_m1250m", "converged", 1.0, "section 4.2.2 ('reduces to zero "
           "ultimately')", 0.0, "a yes/no outcome: |ye| < 10 m at the end of the run"),
    Target("linear_l00035_m1500m", "reach_ye_m", -1065.0, "section 4.2.2, Fig. 4.8",
           REACH_S1 / 0.0035 + ROUND_M, _L4_REACH_YE, reproduced=False,
           difference=_L4_START, unit="m"),
    Target("linear_l00035_m1500m", "reach_chie_deg", 209.0, "section 4.2.2, Fig. 4.8",
           math.degrees(REACH_S1) + ROUND_DEG, _L4_REACH_CHI, reproduced=False,
           difference=_L4_START, unit="deg"),
    Target("linear_l00035_m1500m", "converged", 0.0, "section 4.2.2 ('unstable sliding')",
           0.0, "a yes/no outcome: |ye| < 10 m at the end of the run"),
    Target("linear_l00035_m1500m", "max_chie_deg", 209.0, "section 4.2.2 ('reaches the "
           "sliding surface at chi_e ~ 209 deg, and thereafter unstable sliding started')",
           0.0, _L4_UNSTABLE, comparison="ge", unit="deg"),
    # ---- section 4.3.4: piece-wise linear surface
    Target("piecewise_m500m", "max_chie_deg", math.degrees(1.4), "section 4.3.4 ('attracted "
           "towards the central linear part')", math.degrees(REACH_S1),
           "a bound: chi_e never climbs to the horizontal part chi_e = 1.4 rad (within the "
           "sliding accuracy)", comparison="le", unit="deg"),
    Target("piecewise_m1000m", "chie_at_ye_m400_deg", 80.2, "section 4.3.4, Fig. 4.13",
           math.degrees(REACH_S1) + ROUND_DEG, "sliding on chi_e = 1.4 rad within the "
           f"sliding accuracy |s1| <= {REACH_S1} (section 6.3.3)", unit="deg"),
    Target("piecewise_m1500m", "chie_at_ye_m400_deg", 80.2, "section 4.3.4, Fig. 4.13",
           math.degrees(REACH_S1) + ROUND_DEG, "sliding on chi_e = 1.4 rad within the "
           f"sliding accuracy |s1| <= {REACH_S1} (section 6.3.3)", unit="deg"),
    *(Target(f"piecewise_m{y}m", "max_chie_deg", 90.0, "section 4.3.4 ('chi_e remains less "
             "than pi/2')", 0.0, "a bound the thesis states", comparison="le", unit="deg")
      for y in (500, 1000, 1500)),
    # ---- section 6.4.1.3-4
    Target("loiter_pattern", "max_abs_phi_ref_deg", 35.0, "section 6.4.1.3, Fig. 6.20",
           1.0, "the 35 deg roll limit is what the thesis read ('approximately'); 1 deg of "
           "reading", unit="deg"),
    Target("sharp_turn_135", "max_abs_phi_ref_deg", 30.0, "section 6.4.1.4 ('saturated at "
           "30 deg')", 0.01, "a bound: the limit must hold (0.01 deg of rounding)",
           comparison="le", unit="deg"),
    Target("sharp_turn_135", "last_leg_ye_max_m", 10.0, "section 6.4.1.4 ('the following "
           "remains very good' on WP2-WP3)", 0.0, "the thesis gives no number; 'very good' "
           "is read as inside the 10 m band its straight-path flights settle to "
           "(section 6.4.1), from 20 s after the last leg change", comparison="le", unit="m"),
    # ---- section 6.4.2: circles (steady band = max |ye| over the scenario's steady window)
    Target("circle_800m_6_34", "steady_ye_mean_abs_m", 55.0, "section 6.4.2, Fig. 6.26",
           _EQ800[35] - _EQ800[30],
           "the equilibrium moves with Vg; the 5 m/s wind sweeps Vg over 30-40 m/s "
           f"({_EQ800[30]:.0f}-{_EQ800[40]:.0f} m). The tolerance is the smaller side, "
           f"35 -> 30 m/s ({_EQ800[35] - _EQ800[30]:.0f} m): the larger one "
           f"({_EQ800[40] - _EQ800[35]:.0f} m) exceeds the value itself and would pass a run "
           "sitting on the circle. The band keeps the lap mean of the convex equilibrium, at "
           f"most ({_EQ800[30]:.0f} + {_EQ800[40]:.0f}) / 2 = "
           f"{(_EQ800[30] + _EQ800[40]) / 2:.0f} m", reproduced=False,
           reference_value=_EQ800[35],
           difference="(6.34) on a circle balances the missing feed-forward with k sat(s1) "
           "only at a standing offset (docs/thesis-readings.md); the independent value is that "
           f"equilibrium in still air at 35 m/s ({_EQ800[35]:.0f} m); the thesis's 55 m is "
           f"the equilibrium at about 30 m/s ({_EQ800[30]:.0f} m)", unit="m",
           thesis_tolerance=0.25 * 55.0),
    # closed by the yaw channel (issue 10): 3.22 / 5.47 / 3.37 / 3.56 / 3.79 m on seeds 1-5
    # (the scenario's own seed is 1); seed 2 leaves the tolerance, seeds 1 and 3-5 hold it
    Target("circle_800m_6_35", "steady_ye_max_m", 2.0, "section 6.4.2, Fig. 6.26",
           3.0, "GPS noise (1.7 m 1-sigma) plus 1 m of reading", unit="m"),
    Target("circle_800m_park", "steady_ye_max_m", 3.0, "section 6.4.2 ('within a 3 m band')",
           0.0, "a bound the thesis states", comparison="le", unit="m"),
    Target("circle_400m_6_34", "steady_ye_mean_abs_m", 80.0, "section 6.4.2, Fig. 6.29",
           max(_EQ400[35] - _EQ400[30], _EQ400[40] - _EQ400[35])
           if math.isfinite(_EQ400[40]) else _EQ400[35],
           "as for 800 m: the equilibrium over 30-40 m/s", reproduced=False,
           reference_value=_EQ400[35],
           difference="on a 400 m circle (6.34) balances only far outside: "
           f"{_EQ400[35]:.0f} m in still air at 35 m/s ({_EQ400[30]:.0f} m at 30 m/s); the "
           "flight's 80 m is not what its equations give", unit="m",
           thesis_tolerance=0.25 * 80.0),
    # closed by the yaw channel (issue 10): 5.33 / 5.93 / 3.81 m on seeds 1-3
    Target("circle_400m_6_35", "steady_ye_max_m", 5.0, "section 6.4.2, Fig. 6.29",
           3.0, "GPS noise (1.7 m 1-sigma) plus 1 m of reading", unit="m"),
    Target("circle_400m_park", "steady_ye_max_m", 20.0, "section 6.4.2, Fig. 6.29",
           5.0, "a quarter of the value: read off a plot ('~20 m')", reproduced=False,
           difference=_PARK_L1, unit="m"),
    # ---- section 6.5: simulation against flight with Cy0 = -0.013
    Target("sim_vs_flight_straight", "vg_min_m_s", 31.0, "section 6.5, Fig. 6.32", 0.0, "",
           kind="report", difference="the flight's wind and throttle are not given; ours "
           "flies still air at 35 m/s airspeed", unit="m/s"),
    Target("sim_vs_flight_straight", "vg_max_m_s", 35.0, "section 6.5, Fig. 6.32", 0.0, "",
           kind="report", difference="as vg_min", unit="m/s"),
    # ---- section 7.5.2: 3-D nominal
    Target("3d_nominal", "manoeuvre_peak_err_m", 5.0, "section 7.5.2, Fig. 7.10",
           2.5, "half the value: '~5 m' read off a plot", reproduced=False,
           difference=_NOM_PEAK, unit="m"),
    Target("3d_nominal", "steady_pos_err_m", 1.0, "section 7.5.2 ('generally less than 1 m')",
           0.0, "a bound the thesis states", comparison="le", reproduced=False,
           difference=_NOM_STEADY, unit="m"),
    Target("3d_nominal", "steady_angle_err_deg", 0.5, "section 7.5.2 ('less than 0.5 "
           "degree')", 0.0, "a bound the thesis states", comparison="le", reproduced=False,
           difference=_NOM_ANGLE, unit="deg"),
    Target("3d_nominal", "steady_s_max", 0.01, "section 7.5.2, Fig. 7.11", 0.0,
           "a bound the thesis states", comparison="le", reproduced=False,
           difference=_S2_NOISE),
    Target("3d_nominal", "max_theta_ref_deg", 12.0, "section 7.5.2, Fig. 7.12", 0.0, "",
           kind="report", difference=_3D_PATH, unit="deg"),
    Target("3d_nominal", "min_theta_ref_deg", -4.0, "section 7.5.2, Fig. 7.12", 0.0, "",
           kind="report", difference=_3D_PATH, unit="deg"),
    Target("3d_nominal", "min_phi_ref_deg", -20.0, "section 7.5.2, Fig. 7.12", 0.0, "",
           kind="report", difference=_3D_PATH, unit="deg"),
    Target("3d_nominal", "max_phi_ref_deg", 25.0, "section 7.5.2, Fig. 7.12", 0.0, "",
           kind="report", difference=_3D_PATH, unit="deg"),
    # ---- section 7.5.3: 3-D with wind and GPS outage
    Target("3d_disturbance", "gps_return_ye_m", 500.0, "section 7.5.3, Fig. 7.14",
           OUTAGE_DRIFT_M + ROUND_M, "the scenario's fed-in error (500 m) less the windless "
           f"dead-reckoning drift of its 5 s outage ({OUTAGE_DRIFT_M:.0f} m), plus rounding",
           use_abs=True, unit="m"),
    Target("3d_disturbance", "gps_return_ze_m", 80.0, "section 7.5.3, Fig. 7.14",
           5.0, "the fed-in 80 m; the vertical dead reckoning of the 5 s outage and the GPS "
           "noise move it by a few metres", use_abs=True, unit="m"),
    Target("3d_disturbance", "ze_recovery_s", 12.0, "section 7.5.3 ('approximately 12 s')",
           APPROX_REL * 12.0 + READ_S, f"recovery is the first time |ze| <= "
           f"{RECOVERY_FRACTION:.0%} of its value at the GPS return; 'approximately 12 s' "
           f"read as 10 %, +/-{READ_S} s of reading (the precision this target was held to "
           f"when it was listed as a difference). It is {_T_SURF_80:.1f} s on the surface "
           "alone (c3 0.17, c4 0.69, an independent integral at 35 m/s); with the scenario's "
           "eps2 2.0 (the outer-loop margin retune, K = 1.1 /s) a reaching phase is part of "
           "the 80 m recovery; with the thesis's eps2 0.4 (K = 3.5 /s) it flew in 9.4-9.7 s, "
           "close to the surface's own time (the difference this target listed until eps2 "
           "changed)", unit="s"),
    Target("3d_disturbance", "ye_recovery_s", 40.0, "section 7.5.3 ('approximately 40 s')",
           SPEED_REL * _T_SURF_500, "the reference is the on-surface time (independent "
           "integral at 35 m/s); the reaching phase adds to it, the 30-40 m/s speed range "
           "moves it", reproduced=False, reference_value=_T_SURF_500,
           difference=_LAT_RECOVERY, comparison="ge", unit="s",
           thesis_tolerance=APPROX_REL * 40.0 + READ_S),
    Target("3d_disturbance", "steady_pos_err_m", 3.0, "section 7.5.3 ('less than 3 m')",
           0.0, "a bound the thesis states", comparison="le", reproduced=False,
           difference=_DIST_STEADY, unit="m"),
    Target("3d_disturbance", "steady_s_max", 0.03, "section 7.5.3, Fig. 7.15", 0.0,
           "a bound the thesis states", comparison="le", reproduced=False,
           difference=_S2_NOISE),
    Target("3d_disturbance", "max_theta_ref_deg", 14.0, "section 7.5.3, Fig. 7.16", 0.0, "",
           kind="report", difference=_3D_PATH, unit="deg"),
    Target("3d_disturbance", "max_abs_phi_ref_deg", 35.0, "section 7.5.3, Fig. 7.16",
           1.0, "the 35 deg roll limit; 1 deg of reading", reproduced=False,
           difference=_DIST_PHI, unit="deg"),
)


# ---- section 7.3.1, Table 7.1: one flight per row (scenarios/lon_*.toml), law (5.5) with the
# row's best (c3, c4) and the reaching gains of section 7.5.1, the n_z loop unscaled.

def table_7_1_scenario(z0_m: float, gammap_deg: float) -> str:
    """Scenario name of a Table 7.1 row: ``lon_<p|m><|z0|>m_gp<m?><|gp|>`` (p above zero)."""
    side = "m" if z0_m < 0 else "p"
    gp = ("m" if gammap_deg < 0 else "") + f"{abs(gammap_deg):g}"
    return f"lon_{side}{abs(z0_m):g}m_gp{gp}"


#: Issue 10's bound on the length flown, as a fraction of the (7.12) design length.
DESIGN_LENGTH_TOL = 0.15
#: Issue 10's bound on |ze| after convergence, m.
STEADY_ZE_BOUND_M = 2.0
#: Reaching gains of section 7.5.1 the scenarios fly (kDelta2, k2, eps2) and Table 7.1's speed.
_GAINS_7_5_1 = (1.2, 0.5, 0.4)
_V_TABLE_M_S = 35.0
#: Rows the issue's bounds are not met on, with the cause (measured on seeds 1-5).
_LENGTH_MISSED = {(100.0, -10.0)}
_STEADY_MISSED = {(200.0, 10.0)}


def _reach_ratio(z0: float, gp: float, c3: float, c4: float) -> float:
    from guidance.design.longitudinal import designed_length_m
    return (vertical_reach_length_m(z0, math.radians(gp), c3, c4, *_GAINS_7_5_1, _V_TABLE_M_S)
            / designed_length_m(z0, c3, c4))


_LEN_SRC = "section 7.3.1, Table 7.1 and (7.12): the design's own length"
_LEN_REASON = ("issue 10's bound: the flown length within 15 % of the (7.12) length. (7.12) "
               "starts on the surface; the flights start parallel to the path (gamma_e = 0), so "
               "the reaching phase adds to it")
_STEADY_SRC = ("issue 10's bound (section 7.3.1 ends (7.12) at |z| = 1 m and gives no steady "
               "figure; the 3-D runs of section 7.5.2 hold < 1 m)")
_STEADY_REASON = ("a bound: the 1 m end point of (7.12) plus about 1 m for the barometric "
                  "altimeter the vertical error is read on")
_CYCLE = ("the law's load factor through the n_z loop at command gain 1 (the setting that flies "
          "the lengths) cycles between the loop's 0 and 2 g clamps near the path, period "
          "about 4 s and +/-1.5 m (the outer loop of (5.5)'s near-path PD has no phase margin "
          "at the gains of section 7.5.1, docs/inner_loops.md); read on the barometric "
          "altimeter (up to ~2 m of its own error) the cycle peaks at 2.0-2.5 m on this row "
          "(seeds 1-5: 2.45, 2.26, 2.18, 1.96, 2.32 m)")


#: The structural bound of the Table 7.1 designs, g (section 7.3.1; (7.14)-(7.16)).
STRUCTURAL_NZ_MAX_G = 2.0
_NZ_SRC = ("section 7.3.1: 'a maximum allowable structural loading of 2 g', the bound of the "
           "load factor (7.14)-(7.16) every Table 7.1 design is computed under")
_NZ_CYCLE = ("after reaching, the vertical channel does not settle: the law's load factor "
             "through the n_z loop at command gain 1 flips between its 0 and 2 g clamps, "
             "period about 4 s, and the loop overshoots both ways, so the true load factor "
             "swings between about -0.6 and +2.6 g for the rest of the flight while |ze| stays "
             "within 1-2.5 m (seed 1 of (200, 10): -0.59..+2.59 g over the last 30 s; 7-9.5 s "
             "of each flight above 2.4 g). The outer loop of (5.5)'s near-path PD has no "
             "phase margin at the gains of section 7.5.1 through this loop "
             "(docs/inner_loops.md, 'Outer loop'); a command gain below 1 narrows the swing "
             "(0.5: +0.1..+1.9 g; 0.3: +0.5..+1.5 g) but lengthens the flights (ratio up to "
             "1.27 and 1.43 on (100, 0)) and does not remove the cycle. At command gain 1 no "
             "boundary layer gives every pair a margin (on the altimeter's height, 30-40 m/s: "
             "phase margin -97..-30 deg at eps 0.4 on every pair, up to +32 deg at eps 10 on the "
             "flattest, still -68..-33 on (0.22, 0.75); test_at_command_gain_1_no_table_pair_"
             "has_an_outer_loop_phase_margin): flown at eps 10 the rows whose pair gets a margin "
             "keep n_z within 0.4-1.6 g, the others still cycle, and the lengths grow to "
             "1.08-1.23 (seed 1). The length ratios of "
             "these rows are therefore flown with the structural bound exceeded after reaching")


def _table_7_1_targets() -> tuple[Target, ...]:
    from guidance.design.longitudinal import TABLE_7_1
    out = []
    for z0, gp, (c3, c4), _length, _ in TABLE_7_1:
        sc = table_7_1_scenario(z0, gp)
        if (z0, gp) in _LENGTH_MISSED:
            ref = _reach_ratio(z0, gp, c3, c4)
            out.append(Target(
                sc, "design_length_ratio", 1.0, _LEN_SRC, 0.04,
                "the 6-DoF against the point mass (harness.thesis.oracles."
                "vertical_reach_length_m): the point mass flies 35 m/s throughout, the 6-DoF "
                "slows to 27-31 m/s in the pull-ups and speeds up in the dives (measured), which "
                "moves the turn radius V^2 / (g dn) of the reaching phase; over the twelve rows "
                "the 6-DoF is within -0.036..+0.028 of the point mass (seeds 1-5)",
                reproduced=False, reference_value=ref, thesis_tolerance=DESIGN_LENGTH_TOL,
                difference=(f"the 15 % bound cannot be met from a start parallel to the path: "
                            f"the row's pair asks for gamma_e = c3 atan(c4 z0) = "
                            f"{math.degrees(c3 * math.atan(c4 * z0)):.0f} deg at once, and "
                            f"turning onto the surface at no more than 2 g costs length that "
                            f"(7.12), integrated on the surface, does not count. Law (5.5) on "
                            f"the design model (3.25) with an ideal lift response (the "
                            f"independent value) flies {ref:.3f} x the (7.12) length; the "
                            f"other rows' pairs ask for less at the start"), unit=""))
        else:
            out.append(Target(sc, "design_length_ratio", 1.0, _LEN_SRC, DESIGN_LENGTH_TOL,
                              _LEN_REASON, comparison="le", unit=""))
        if (z0, gp) in _STEADY_MISSED:
            out.append(Target(sc, "steady_ze_after_reach_max_m", STEADY_ZE_BOUND_M, _STEADY_SRC,
                              0.0, _STEADY_REASON, comparison="le", reproduced=False,
                              difference=_CYCLE, unit="m"))
        else:
            out.append(Target(sc, "steady_ze_after_reach_max_m", STEADY_ZE_BOUND_M, _STEADY_SRC,
                              0.0, _STEADY_REASON, comparison="le", unit="m"))
        out.append(Target(sc, "steady_nz_max_g", STRUCTURAL_NZ_MAX_G, _NZ_SRC, 0.0,
                          "a bound the thesis states", comparison="le", reproduced=False,
                          difference=_NZ_CYCLE, unit="g"))
    return tuple(out)


PROGRAMME_TARGETS = PROGRAMME_TARGETS + _table_7_1_targets()


@dataclass(frozen=True)
class OrderingClaim:
    """A claim that one scenario's metric is smaller than another's (e.g. the circle laws).

    Attributes
    ----------
    name : str
        Short label for the report.
    smaller, larger : str
        Scenario names; the claim is ``metric(smaller) < metric(larger)``.
    metric : str
    source : str
    reproduced : bool
    difference : str
        Why ours does not keep the order, when it does not.
    """

    name: str
    smaller: str
    larger: str
    metric: str
    source: str
    reproduced: bool = True
    difference: str = ""

    def holds(self, a: float, b: float) -> bool:
        """Whether ``a`` (of ``smaller``) < ``b`` (of ``larger``), both finite."""
        return math.isfinite(a) and math.isfinite(b) and a < b


_ORDER_SRC = "section 6.4.2 ((6.35) < Park < (6.34), the key claim)"
ORDERING_CLAIMS: tuple[OrderingClaim, ...] = tuple(
    c for r in (800, 400) for c in (
        OrderingClaim(f"{r} m: (6.35) < (6.34)", f"circle_{r}m_6_35", f"circle_{r}m_6_34",
                      "steady_ye_max_m", _ORDER_SRC),
        OrderingClaim(f"{r} m: Park < (6.34)", f"circle_{r}m_park", f"circle_{r}m_6_34",
                      "steady_ye_max_m", _ORDER_SRC),
        OrderingClaim(f"{r} m: (6.35) < Park", f"circle_{r}m_6_35", f"circle_{r}m_park",
                      "steady_ye_max_m", _ORDER_SRC, reproduced=False,
                      difference=_CIRCLE_FF + "; " + _PARK_L1),
    )) + (
    OrderingClaim("lambda 0.003 settles faster than 0.002", "linear_l0003_1000m",
                  "linear_l0002_1000m", "settle_time_10m_s", "section 4.2.1"),
)

#: Every target of the programme (the straight-path ones above and the rest).
ALL_TARGETS: tuple[Target, ...] = TARGETS + PROGRAMME_TARGETS


def targets_for(scenario: str) -> tuple[Target, ...]:
    """The targets of one scenario."""
    return tuple(t for t in ALL_TARGETS if t.scenario == scenario)
