"""Check 4: the HS-5645MG chain in JSBSim equals the Appendix A servo model at every time
step the harness uses: small step, large (rate-limited) step, saturation and surface stop,
slow sweep through zero (dead zone), sines (Bode)."""
import math

import numpy as np
import pytest

from harness.jsbsim.validation import appendix_a as ref
from harness.jsbsim.validation.servo import (SURFACE_LIMIT_RAD, dead_zone_describing_gain,
                                      dead_zone_edges, effective_delay_s, estimate_delay_s,
                                      frequency_response, reference_frequency_response,
                                      run_jsbsim_servo, step_experiment, step_metrics,
                                      sweep_experiment, tf_step_figures)

DEG = math.pi / 180
DTS = (0.0025, 0.005, 0.01)


def tustin_tol(amplitude_rad, dt_s):
    """Tustin discretisation of the second-order part: errors of order (wn dt)^2/12 of the
    amplitude; we allow (wn dt)^2/4."""
    return amplitude_rad * (ref.SERVO_WN_RAD_S * dt_s) ** 2 / 4


@pytest.mark.parametrize("dt_s", DTS)
def test_small_step_follows_appendix_a_model(dt_s):
    amp = 2.0 * DEG            # well above the 0.1 deg dead zone, far below the rate limit
    t, shaft, pos, ref_eff, _r23, t_cmd = step_experiment(amp, dt_s)
    assert np.max(np.abs(shaft - ref_eff)) <= tustin_tol(amp, dt_s)
    assert np.array_equal(shaft, pos)                        # inside the surface stop
    got, want = step_metrics(t, shaft, t_cmd), step_metrics(t, ref_eff, t_cmd)
    assert got.rise_time_s == pytest.approx(want.rise_time_s, abs=dt_s)
    assert got.overshoot_pct == pytest.approx(want.overshoot_pct, abs=0.05)
    # final value: the step minus the dead zone (dead zone of +/-0.1 deg)
    # (0.55 s after the step the transient is down to ~exp(-24 x 0.55) = 2e-6 of it)
    assert got.final_rad == pytest.approx(amp - ref.SERVO_DEAD_ZONE_RAD, rel=1e-5)
    # the TF alone: zeta = 0.889 -> overshoot exp(-pi zeta/sqrt(1-zeta^2)) = 0.22 %
    rise, over = tf_step_figures()
    zeta = ref.SERVO_ZETA
    assert over == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                                 rel=1e-3)
    assert got.rise_time_s == pytest.approx(rise, rel=0.05)   # dead zone shortens it slightly


@pytest.mark.parametrize("dt_s", DTS)
def test_delay_is_23_ms_to_the_frame(dt_s):
    """The chain's transport delay, fitted from its step response, is the documented
    frame count; it is 23 ms rounded to whole frames (within 1.8 frames at 400 Hz: one XML
    delay in seconds cannot round the same way at every dt; README, 'Servo')."""
    assert estimate_delay_s(dt_s) == pytest.approx(effective_delay_s(dt_s), abs=2.5e-4)
    assert abs(effective_delay_s(dt_s) - ref.SERVO_DELAY_S) <= 0.0045 + 1e-12
    assert effective_delay_s(0.005) == pytest.approx(0.025)   # default rate: nearest frame


@pytest.mark.parametrize("dt_s", DTS)
def test_large_step_is_rate_limited(dt_s):
    amp = 48.0 * DEG           # unlimited, the TF would move at 514 deg/s
    t, shaft, pos, ref_eff, _r23, t_cmd = step_experiment(amp, dt_s)
    rates = np.abs(np.diff(shaft)) / dt_s
    assert rates.max() <= ref.SERVO_RATE_LIMIT_RAD_S * (1 + 1e-9)
    assert rates.max() >= ref.SERVO_RATE_LIMIT_RAD_S * (1 - 1e-9)     # the limit is reached
    assert np.max(np.abs(shaft - ref_eff)) <= tustin_tol(amp, dt_s)
    assert pos.max() == pytest.approx(SURFACE_LIMIT_RAD, abs=1e-12)   # surface stop 25 deg


@pytest.mark.parametrize("dt_s", DTS)
def test_saturation_and_surface_stop(dt_s):
    _t, shaft, pos, _r, _r23, _tc = step_experiment(-70.0 * DEG, dt_s)
    assert shaft.min() == pytest.approx(-ref.SERVO_SATURATION_RAD, abs=1e-12)   # servo 50 deg
    assert pos.min() == pytest.approx(-SURFACE_LIMIT_RAD, abs=1e-12)


@pytest.mark.parametrize("dt_s", DTS)
def test_slow_sweep_shows_the_dead_zone(dt_s):
    t, _cmd, shaft, lagged = sweep_experiment(dt_s)
    up, low = dead_zone_edges(lagged, shaft, t)
    resolution = 0.1 * DEG * dt_s + 1e-12     # ramp rate 0.1 deg/s times one frame
    assert up == pytest.approx(ref.SERVO_DEAD_ZONE_RAD, abs=2 * resolution)
    assert low == pytest.approx(-ref.SERVO_DEAD_ZONE_RAD, abs=2 * resolution)
    # outside the dead zone the output is the lagged command less 0.1 deg, exactly
    keep = (t > 2.0) & (np.abs(lagged) > 0.12 * DEG)
    dz = np.sign(lagged) * np.maximum(np.abs(lagged) - ref.SERVO_DEAD_ZONE_RAD, 0.0)
    assert np.max(np.abs(shaft[keep] - dz[keep])) < 1e-9 * DEG


@pytest.mark.parametrize("dt_s", DTS)
def test_sines_match_the_transfer_function(dt_s):
    """Fundamental of the response to 5 deg sines against 729/(s^2+48s+729) e^{-s tau} at the
    Tustin-warped frequency, times the dead zone's describing-function gain at the filter's
    output amplitude. Remaining error: the sampled dead zone's harmonics folding back
    (w dt up to 1 rad): gain 1 %, phase 0.5 deg."""
    amp = 5.0 * DEG
    w = np.array([1.0, 5.0, 27.0, 60.0, 100.0])
    g, ph = frequency_response(w, dt_s, amp)
    gr, pr = reference_frequency_response(w, effective_delay_s(dt_s), tustin_dt_s=dt_s)
    n = np.array([dead_zone_describing_gain(amp * x) for x in gr])
    assert np.max(np.abs(g / (gr * n) - 1.0)) < 0.01
    assert np.max(np.abs(ph - pr)) < 0.5 * DEG


def test_all_three_surfaces_have_the_same_chain():
    cmd = np.where(np.arange(100) >= 10, 3.0 * DEG, 0.0)
    outs = [run_jsbsim_servo(cmd, 0.005, s)[1] for s in ("aileron", "elevator", "rudder")]
    assert np.array_equal(outs[0], outs[1]) and np.array_equal(outs[1], outs[2])


@pytest.mark.parametrize("fail,expected", [("fail_zero", 0.0), ("fail_hardover", 25.0)])
def test_actuator_failure_properties(fail, expected):
    """fcs/<surface>-actuator/malfunction/{fail_zero, fail_hardover, fail_stuck} (README)."""
    from harness.jsbsim.airframe import new_fdm
    fdm = new_fdm(0.005)
    fdm.run_ic()
    fdm["simulation/models/FGPropagate/enabled"] = 0
    fdm["fcs/aileron-cmd-rad"] = 3.0 * DEG
    for _ in range(100):
        fdm.run()
    fdm[f"fcs/aileron-actuator/malfunction/{fail}"] = 1
    for _ in range(100):
        fdm.run()
    assert fdm["fcs/aileron-pos-rad"] == pytest.approx(expected * DEG, abs=1e-12)
    fdm[f"fcs/aileron-actuator/malfunction/{fail}"] = 0
    fdm["fcs/aileron-actuator/malfunction/fail_stuck"] = 1
    held = fdm["fcs/aileron-pos-rad"]
    fdm["fcs/aileron-cmd-rad"] = -5.0 * DEG
    for _ in range(100):
        fdm.run()
    assert fdm["fcs/aileron-pos-rad"] == held
