"""Issue 10's lateral targets (seeds 1-3, default sensors, the yaw channel on by default), the
ArduPilot L1 baseline on the circles and the L1 reading of Park's law (docs/inner_loops.md,
"Lateral targets" and "The L1 reading of Park's law"). Long runs: ``pytest --sweeps``.

A target that is met is asserted as the issue states it. A target that is not met is pinned
at our own value (a band above it, so that getting worse fails) and asserted still missed, so
that closing it fails here too and the table in the docs is updated with it.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from guidance.laws.lateral import SmcLateralParams
from harness.api import run_scenario

pytestmark = pytest.mark.sweep

#: Band above a pinned, missed value: settle times are read on the 0.05 s telemetry grid with
#: GPS noise (seed to seed 0.1-0.4 s); steady bands move ~0.3 m with the noise.
PIN_SETTLE_S = 0.3
PIN_BAND_M = 0.5
#: Settle times with the GPS's noise off against (6.34)'s on-surface time: the KPI is read
#: on the navigation's 4 Hz fixes (0.05-0.15 s steps at the band's closing rate of 4 m/s).
SURFACE_TIME_TOL_S = 0.2
#: How much earlier the skidding turn (rudder at trim) settles than the surface's time
#: (measured 0.66-0.70 s on seeds 1-3 without GPS noise).
SKID_LEAD_MIN_S = 0.5
NOISE_FREE_GPS = {"sensors.gps.horizontal_noise_std_m": 0.0}

# (scenario, metric, seed, issue target (upper bound), pinned value if missed, or None)
LATERAL = [
    ("circle_800m_6_35", "steady_ye_max_m", 1, 5.0, None),        # 3.22 m
    ("circle_800m_6_35", "steady_ye_max_m", 2, 5.0, 5.47),        # missed: GPS noise on a soft law
    ("circle_800m_6_35", "steady_ye_max_m", 3, 5.0, None),        # 3.37 m
    ("circle_800m_6_35", "steady_ye_mean_abs_m", 1, 1.5, None),   # 0.29 m
    ("circle_800m_6_35", "steady_ye_mean_abs_m", 2, 1.5, None),   # 0.65 m
    ("circle_800m_6_35", "steady_ye_mean_abs_m", 3, 1.5, None),   # 0.50 m
    ("circle_400m_6_35", "steady_ye_max_m", 1, 7.0, None),        # 5.33 m
    ("circle_400m_6_35", "steady_ye_max_m", 2, 7.0, None),        # 5.93 m
    ("circle_400m_6_35", "steady_ye_max_m", 3, 7.0, None),        # 3.81 m
    # "must not get worse": 18.85 / 6.51 s (+0.5 s) were flown with the rudder at trim, the
    # skidding turn lagging (6.34)'s surface; the law's own on-surface time is 19.65 / 7.18 s
    ("straight_500m", "settle_time_10m_s", 1, 18.85 + 0.5, 19.51),
    ("straight_500m", "settle_time_10m_s", 2, 18.85 + 0.5, 19.65),
    ("straight_500m", "settle_time_10m_s", 3, 18.85 + 0.5, 19.45),
    ("straight_108m", "settle_time_10m_s", 1, 6.51 + 0.5, None),  # 6.95 s
    ("straight_108m", "settle_time_10m_s", 2, 6.51 + 0.5, 7.25),
    ("straight_108m", "settle_time_10m_s", 3, 6.51 + 0.5, 7.35),
    # the 3-D runs' lateral error after the first leg, and 3d_disturbance's steady position
    # error, with the scenarios' turn anticipation (mission.turn_lead_s 0.32 s; without it
    # 6.41 / 7.32 / 6.66 and 7.97 / 6.05 / 10.28 m, tests/harness/test_turn_lead.py): still
    # missed under the thesis's soft lateral gains by the GPS's wander (1.7 m, 60 s; with
    # its horizontal noise off both are met, test_turn_lead.py) on top of, in 3d_disturbance,
    # the 500 m recovery's overshoot (docs/inner_loops.md). The thesis-report pins hold the position
    # error only in the seed-spread band, and 3d_nominal's pinned steady_pos_err_m is the
    # first leg's start offset, which a lateral regression after it would not move: pinned
    # here per seed
    ("3d_nominal", "steady_ye_max_m", 1, 3.0, 4.35),
    ("3d_nominal", "steady_ye_max_m", 2, 3.0, 4.20),
    ("3d_nominal", "steady_ye_max_m", 3, 3.0, 4.19),
    ("3d_disturbance", "steady_pos_err_m", 1, 5.0, 5.48),
    ("3d_disturbance", "steady_pos_err_m", 2, 5.0, None),         # 3.50 m
    ("3d_disturbance", "steady_pos_err_m", 3, 5.0, 5.73),
]


def _metric(tmp_path, scenario, seed, metric, overrides=None):
    res = run_scenario(scenario, seed=seed, overrides=overrides or {}, plots=False,
                       out_dir=tmp_path / "run")
    assert res.status == "completed", res.reason
    return res.metrics[metric]


@pytest.mark.parametrize("scenario,metric,seed,target,pinned", LATERAL,
                         ids=[f"{s}-{m}-seed{n}" for s, m, n, _, _ in LATERAL])
def test_lateral_target(tmp_path, scenario, metric, seed, target, pinned):
    value = _metric(tmp_path, scenario, seed, metric)
    if pinned is None:
        assert value <= target
    else:
        band = PIN_SETTLE_S if metric.startswith("settle") else PIN_BAND_M
        assert value <= pinned + band               # not worse than our pinned value
        assert value > target                       # still missed: update the docs if not


@pytest.mark.parametrize("scenario", ["circle_800m_park", "circle_400m_park"])
def test_ardupilot_l1_holds_the_circles(tmp_path, scenario):
    """ArduPilot's loiter (defaults: period 17 s, damping 0.75): 1.4-1.7 m on both circles."""
    over = {"guidance.law": "ardupilot_l1", "guidance.params": {}}
    assert _metric(tmp_path, scenario, 1, "steady_ye_max_m", over) <= 2.0


def test_park_l1_reading_on_the_800_m_circle(tmp_path):
    """The reading: L1 = 500 m gives the thesis's ~3 m band on the 800 m circle (2.97 m)."""
    value = _metric(tmp_path, "circle_800m_park", 1, "steady_ye_max_m",
                    {"guidance.params.l1_m": 500.0})
    assert value == pytest.approx(3.0, abs=PIN_BAND_M)


def on_surface_settle_time_s(ye0_m: float, band_m: float, vg_m_s: float,
                             p: SmcLateralParams) -> float:
    """Time for (6.34) to bring ye from ``ye0_m`` to ``band_m`` on its own sliding surface
    s1 = 0: χe = −c1 atan(c2 ye), ẏe = Vg sin χe, so T = ∫ dy / (Vg sin(c1 atan(c2 y))), s."""
    y = np.linspace(band_m, ye0_m, 20001)
    return float(np.trapezoid(1.0 / (vg_m_s * np.sin(p.c1 * np.arctan(p.c2 * y))), y))


def test_coordinated_straight_500m_settles_at_the_laws_own_surface_time(tmp_path):
    """Why the straight run settles later with the yaw channel (docs/inner_loops.md, "Why the
    straight runs settle later"): with the GPS's noise off, the coordinated aircraft follows
    (6.34)'s sliding surface and settles at the surface's own time from 500 m (19.65 s at
    35 m/s; flown 19.65 s); with the rudder at trim the turn skids (a_y ≈ −0.02 g: 4 % less
    course rate per degree of bank), χe stays steeper than the surface and the run settles
    0.7 s earlier (18.95 s), which is where the pre-yaw-channel 18.85 s comes from."""
    t_surface = on_surface_settle_time_s(500.0, 10.0, 35.0, SmcLateralParams())
    assert t_surface == pytest.approx(19.65, abs=0.01)
    coordinated = _metric(tmp_path / "coordinated", "straight_500m", 1, "settle_time_10m_s",
                          NOISE_FREE_GPS)
    off = _metric(tmp_path / "off", "straight_500m", 1, "settle_time_10m_s",
                  {**NOISE_FREE_GPS, "autopilot.loops.yaw.mode": "off"})
    assert math.isfinite(coordinated) and math.isfinite(off)
    assert coordinated == pytest.approx(t_surface, abs=SURFACE_TIME_TOL_S)
    assert off <= t_surface - SKID_LEAD_MIN_S
