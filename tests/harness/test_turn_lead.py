"""The 3-D scenarios' turn anticipation (``[mission] turn_lead_s``, docs/inner_loops.md
"Turn anticipation"): its value is the roll loop's lag over the roll-in, flown on JSBSim, and
it is what takes the 3-D runs' lateral error after the first leg from 6-7 m down to ~4 m."""
from __future__ import annotations

import math

import numpy as np
import pytest

from harness.api import run_scenario
from harness.config.scenario import load_scenario
from harness.fcc.autopilot import InnerLoopParams
from harness.fcc.loop_flights import nonlinear_step

#: How far the scenarios' lead may sit from the flown lag: it is the lag rounded to 0.01 s.
LEAD_TOL_S = 0.01


def roll_in_lag_s(tas_m_s: float, phi_ref_rad: float = math.radians(17.5)) -> float:
    """Course-rate time lost while rolling into a bank: ∫(1 − φ/φ_ref) dt from the step to
    the first time φ reaches φ_ref, s (a turn's χ̇ follows φ, so χ̇p·lag is the course
    error a feed-forward switched at the arc's start leaves). A 17.5° step is the 400 m
    arcs' bank at 35 m/s."""
    run = nonlinear_step(InnerLoopParams(), "roll", phi_ref_rad, duration_s=2.0,
                         tas_m_s=tas_m_s)
    y = (run.y - run.y0) / run.step
    first = int(np.argmax(y >= 1.0))
    assert first > 0, "the roll response never reached its reference"
    return float(np.sum(1.0 - y[:first]) * np.mean(np.diff(run.t_s)))


@pytest.mark.parametrize("scenario", ["3d_nominal", "3d_disturbance"])
def test_turn_lead_is_the_roll_loops_lag_at_the_scenarios_speed(scenario):
    sc = load_scenario(scenario)
    lag = roll_in_lag_s(sc.initial.tas_m_s)
    assert lag == pytest.approx(0.315, abs=0.005)          # flown 0.3150 s at 35 m/s
    assert sc.mission.turn_lead_s == pytest.approx(lag, abs=LEAD_TOL_S)


def test_roll_in_lag_falls_with_airspeed():
    """Over the cruise range the lag is 0.35 / 0.32 / 0.29 s (the roll loop is faster with
    dynamic pressure): one lead of 0.32 s is within 0.035 s of it from 30 to 40 m/s."""
    lags = [roll_in_lag_s(v) for v in (30.0, 35.0, 40.0)]
    assert lags[0] > lags[1] > lags[2]
    assert lags == pytest.approx([0.350, 0.315, 0.288], abs=0.005)


@pytest.mark.sweep
def test_thesis_path_manager_leaves_the_arc_entry_errors(tmp_path):
    """The thesis's path manager (lead 0) on seed 1: 6.41 m after the first leg, pinned with
    the lateral targets' band; the scenario's own lead flies 4.35 m there (pinned per seed in
    tests/harness/test_lateral_targets.py, not flown again here)."""
    from tests.harness.test_lateral_targets import LATERAL, PIN_BAND_M
    with_lead = next(p for s, m, n, _, p in LATERAL
                     if (s, m, n) == ("3d_nominal", "steady_ye_max_m", 1))
    res = run_scenario("3d_nominal", seed=1, plots=False, out_dir=tmp_path / "run",
                       overrides={"mission.turn_lead_s": 0.0})
    assert res.status == "completed", res.reason
    without = res.metrics["steady_ye_max_m"]
    assert without == pytest.approx(6.41, abs=PIN_BAND_M)
    assert without - with_lead > 1.5


#: The GPS's horizontal noise off, every other sensor as the scenarios fly them.
GPS_NOISE_OFF = {"sensors.gps.horizontal_noise_std_m": 0.0}


@pytest.mark.sweep
@pytest.mark.parametrize("scenario,metric,target,seed", [
    ("3d_nominal", "steady_ye_max_m", 3.0, s) for s in (1, 2, 3)] + [
    ("3d_disturbance", "steady_pos_err_m", 5.0, s) for s in (1, 2, 3)])
def test_with_the_gps_noise_off_the_3d_lateral_targets_are_met(tmp_path, scenario, metric,
                                                               target, seed):
    """The cause of the 3-D lateral misses (tests/harness/test_lateral_targets.py): with the
    turn anticipation, what is left over the targets is the GPS's 1.7 m (60 s) wander. With
    its horizontal noise off: 2.48 / 2.39 / 2.24 m and 2.93 / 3.21 / 3.69 m (seeds 1-3)."""
    res = run_scenario(scenario, seed=seed, plots=False, out_dir=tmp_path / "run",
                       overrides=GPS_NOISE_OFF)
    assert res.status == "completed", res.reason
    assert res.metrics[metric] <= target
