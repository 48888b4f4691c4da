"""Check 4: the HS-5645MG servo chain in JSBSim against the Appendix A servo model.

The JSBSim chain (aircraft/yak54/Systems/hs5645mg-servos.xml) is driven through
``fcs/elevator-cmd-rad`` with the airframe frozen (FGPropagate disabled: the servo does not
depend on it) and its output read on ``fcs/elevator-servo-pos-rad`` (servo shaft, +/-50 deg)
and ``fcs/elevator-pos-rad`` (surface, +/-25 deg stop).

The reference is the Appendix A model simulated here in continuous time with a fine fixed
step: 729/(s^2 + 48 s + 729), then rate limit 500 deg/s, dead zone +/-0.1 deg, transport
delay, saturation +/-50 deg (JSBSim's actuator order). Its delay is either the thesis's 23 ms
or the chain's effective delay at the JSBSim time step (:func:`effective_delay_s`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from harness.jsbsim.airframe import new_fdm
from harness.jsbsim.validation import appendix_a as ref

#: Delay written in the XML (seconds). JSBSim sizes the buffer as int(delay/dt) frames and
#: delays by one frame less.
XML_DELAY_S = 0.0301
SURFACE_LIMIT_RAD = math.radians(25.0)


def effective_delay_s(dt_s: float) -> float:
    """Transport delay the JSBSim chain applies at time step ``dt_s``."""
    return (int(XML_DELAY_S / dt_s) - 1) * dt_s


def run_jsbsim_servo(command_rad: np.ndarray, dt_s: float, surface: str = "elevator",
                     aircraft_dir=None):
    """Drive one servo with ``command_rad`` (one sample per frame, applied before each
    ``run()``); return (servo shaft, surface) position arrays, rad."""
    fdm = new_fdm(dt_s, aircraft_dir)
    fdm["ic/h-sl-ft"] = 1640.0
    fdm["ic/vt-fps"] = 115.0
    fdm.run_ic()
    fdm["simulation/models/FGPropagate/enabled"] = 0   # freeze the airframe
    pm = fdm.get_property_manager()
    cmd = pm.get_node(f"fcs/{surface}-cmd-rad")
    shaft = pm.get_node(f"fcs/{surface}-servo-pos-rad")
    pos = pm.get_node(f"fcs/{surface}-pos-rad")
    out_shaft = np.empty(len(command_rad))
    out_pos = np.empty(len(command_rad))
    for k, c in enumerate(command_rad):
        cmd.set_double_value(float(c))
        fdm.run()
        out_shaft[k] = shaft.get_double_value()
        out_pos[k] = pos.get_double_value()
    return out_shaft, out_pos


def _reference_undelayed(command, t_end_s: float, h_s: float):
    """Second-order part (RK4, step h_s), rate limit and dead zone on a fine grid."""
    wn2, two_zeta_wn = ref.SERVO_NUM[0], ref.SERVO_DEN[1]
    n = int(math.ceil(t_end_s / h_s)) + 2
    tt = np.arange(n) * h_s
    x = np.zeros(2)                # y, ydot

    def f(t, x):
        return np.array([x[1], wn2 * (command(t) - x[0]) - two_zeta_wn * x[1]])

    y = np.empty(n)
    for i, t in enumerate(tt):
        y[i] = x[0]
        k1 = f(t, x)
        k2 = f(t + h_s / 2, x + h_s / 2 * k1)
        k3 = f(t + h_s / 2, x + h_s / 2 * k2)
        k4 = f(t + h_s, x + h_s * k3)
        x = x + h_s / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    rl = np.empty(n)
    rl[0] = y[0]
    step = ref.SERVO_RATE_LIMIT_RAD_S * h_s
    for i in range(1, n):
        rl[i] = rl[i - 1] + np.clip(y[i] - rl[i - 1], -step, step)
    dz = np.sign(rl) * np.maximum(np.abs(rl) - ref.SERVO_DEAD_ZONE_RAD, 0.0)
    return tt, dz


def _delay_and_clip(t_s, tt, dz, delay_s):
    delayed = np.interp(np.asarray(t_s) - delay_s, tt, dz, left=0.0)
    return np.clip(delayed, -ref.SERVO_SATURATION_RAD, ref.SERVO_SATURATION_RAD)


def reference_servo(t_s: np.ndarray, command, delay_s: float = ref.SERVO_DELAY_S,
                    h_s: float = 1e-4) -> np.ndarray:
    """Appendix A servo model in continuous time (RK4 at step ``h_s`` for the second-order
    part, rate limit, dead zone, transport delay, saturation), sampled at ``t_s``.

    ``command`` is a function of time (s) returning rad.
    """
    tt, dz = _reference_undelayed(command, float(t_s[-1]), h_s)
    return _delay_and_clip(t_s, tt, dz, delay_s)


@dataclass(frozen=True, slots=True)
class StepMetrics:
    """Step-response figures of a surface trace: rise time 10-90 % of the final value (s),
    overshoot (% of final value), delay (s: last sample still at zero before it moves, after
    the command), final value (rad), peak rate (rad/s)."""

    rise_time_s: float
    overshoot_pct: float
    first_motion_s: float
    final_rad: float
    peak_rate_rad_s: float


def step_metrics(t_s: np.ndarray, y: np.ndarray, t_step_s: float) -> StepMetrics:
    final = float(y[-1])
    a = np.abs(y / final)
    t10 = float(np.interp(0.1, np.maximum.accumulate(a), t_s))
    t90 = float(np.interp(0.9, np.maximum.accumulate(a), t_s))
    moved = np.nonzero(np.abs(y) > 0.0)[0]
    first = float(t_s[moved[0]] - t_step_s) if moved.size else float("nan")
    over = max(0.0, (float(np.max(a)) - 1.0) * 100.0)
    rate = float(np.max(np.abs(np.diff(y)) / np.diff(t_s)))
    return StepMetrics(t90 - t10, over, first, final, rate)


def tf_step_figures():
    """Rise time (10-90 %) and overshoot of 729/(s^2+48s+729) alone, from scipy."""
    t = np.linspace(0.0, 1.0, 100001)
    _, y = signal.step((ref.SERVO_NUM, ref.SERVO_DEN), T=t)
    t10 = float(np.interp(0.1, np.maximum.accumulate(y), t))
    t90 = float(np.interp(0.9, np.maximum.accumulate(y), t))
    return t90 - t10, max(0.0, (float(y.max()) - 1.0) * 100.0)


def step_experiment(amplitude_rad: float, dt_s: float, duration_s: float = 0.6,
                    t_step_s: float = 0.05, aircraft_dir=None):
    """Step of ``amplitude_rad`` at ``t_step_s``: (t, JSBSim shaft, JSBSim surface,
    reference with effective delay, reference with 23 ms)."""
    n = int(round(duration_s / dt_s))
    # frame k: command applied at t = k dt, surface used by the airframe over [k dt, (k+1) dt]
    t = np.arange(n) * dt_s
    k_step = int(round(t_step_s / dt_s))
    cmd = np.where(np.arange(n) >= k_step, amplitude_rad, 0.0)
    shaft, pos = run_jsbsim_servo(cmd, dt_s, aircraft_dir=aircraft_dir)
    # JSBSim's command at frame k acts from t = k dt; Tustin sees it as a ramp over the frame
    # before, i.e. half a frame earlier on average than a continuous step.
    t_cmd = k_step * dt_s
    step = lambda tau: amplitude_rad if tau >= t_cmd - dt_s / 2 else 0.0
    ref_eff = reference_servo(t, step, effective_delay_s(dt_s))
    ref_thesis = reference_servo(t, step, ref.SERVO_DELAY_S)
    return t, shaft, pos, ref_eff, ref_thesis, t_cmd


SWEEP_HOLD_S = 1.0


def sweep_experiment(dt_s: float, rate_rad_s: float = math.radians(0.1),
                     span_rad: float = math.radians(0.5), aircraft_dir=None):
    """Hold -span for 1 s (servo settles), then ramp slowly to +span.

    Returns (t, command, JSBSim shaft, lagged command): for a ramp the second-order part
    lags by exactly 2 zeta / wn, so the chain's output is dead_zone(lagged command) with
    lagged command = command(t - effective delay - 2 zeta / wn).
    """
    n_hold = int(round(SWEEP_HOLD_S / dt_s))
    n = n_hold + int(round(2 * span_rad / rate_rad_s / dt_s))
    t = np.arange(n) * dt_s

    def command(tau):
        return np.clip(-span_rad + rate_rad_s * (np.asarray(tau) - SWEEP_HOLD_S),
                       -span_rad, span_rad)

    cmd = command(t)
    shaft, _ = run_jsbsim_servo(cmd, dt_s, aircraft_dir=aircraft_dir)
    lag = 2.0 * ref.SERVO_ZETA / ref.SERVO_WN_RAD_S
    lagged = command(t - effective_delay_s(dt_s) - lag)
    return t, cmd, shaft, lagged


def dead_zone_edges(lagged_rad: np.ndarray, out_rad: np.ndarray, t_s: np.ndarray):
    """Lagged command where the output leaves zero going up, and where it reaches zero
    coming up from below (the dead zone's upper and lower edges), rad."""
    after = t_s > SWEEP_HOLD_S + 0.2
    neg = np.nonzero(after & (out_rad < 0.0))[0]
    pos = np.nonzero(after & (out_rad > 0.0))[0]
    return float(lagged_rad[pos[0]]), float(lagged_rad[neg[-1]])


def estimate_delay_s(dt_s: float, amplitude_rad: float = math.radians(2.0),
                     resolution_s: float = 2.5e-4, aircraft_dir=None) -> float:
    """Transport delay of the JSBSim chain, found as the reference-model delay (on a grid of
    ``resolution_s``, 0 to 50 ms) that best fits the JSBSim step response."""
    t, shaft, _pos, _r, _r23, t_cmd = step_experiment(amplitude_rad, dt_s, duration_s=0.3,
                                                          aircraft_dir=aircraft_dir)
    step = lambda tau: amplitude_rad if tau >= t_cmd - dt_s / 2 else 0.0
    tt, dz = _reference_undelayed(step, float(t[-1]), 1e-4)
    delays = np.arange(0.0, 0.05 + resolution_s / 2, resolution_s)
    errors = [float(np.max(np.abs(shaft - _delay_and_clip(t, tt, dz, d)))) for d in delays]
    return float(delays[int(np.argmin(errors))])


def dead_zone_describing_gain(amplitude_rad: float,
                              half_width_rad: float = ref.SERVO_DEAD_ZONE_RAD) -> float:
    """Fundamental gain of a dead zone for a sine of ``amplitude_rad``."""
    r = half_width_rad / amplitude_rad
    return 1.0 - 2.0 / math.pi * (math.asin(r) + r * math.sqrt(1.0 - r * r))


#: The second-order part's transient decays as exp(-24 t): after 0.6 s it is below 1e-6.
SETTLE_S = 0.6


def frequency_response(omegas_rad_s, dt_s: float, amplitude_rad: float = math.radians(5.0),
                       cycles: int = 6, aircraft_dir=None):
    """Gain (ratio) and phase (rad) of the JSBSim chain's fundamental response to sines of
    ``amplitude_rad``: least-squares fit over ``cycles`` whole periods after the transient."""
    gains, phases = [], []
    for w in omegas_rad_s:
        period = 2 * math.pi / w
        t_start = max(2 * period, SETTLE_S)
        n_fit = int(round(cycles * period / dt_s))
        n = int(math.ceil(t_start / dt_s)) + n_fit
        t = np.arange(n) * dt_s
        shaft, _ = run_jsbsim_servo(amplitude_rad * np.sin(w * t), dt_s,
                                    aircraft_dir=aircraft_dir)
        tt, yy = t[-n_fit:], shaft[-n_fit:]
        m = np.column_stack([np.sin(w * tt), np.cos(w * tt), np.ones_like(tt)])
        (s, c, _), *_ = np.linalg.lstsq(m, yy, rcond=None)
        gains.append(math.hypot(s, c) / amplitude_rad)
        phases.append(math.atan2(c, s))
    return np.array(gains), np.unwrap(np.array(phases))


def reference_frequency_response(omegas_rad_s, delay_s: float, tustin_dt_s: float | None = None):
    """729/(s^2+48s+729) e^{-s delay}: gain ratio and phase rad (phase unwrapped).

    With ``tustin_dt_s`` the rational part is evaluated at the Tustin-warped frequency
    (2/dt) tan(w dt/2), which is exactly what JSBSim's discretised filter does at w."""
    w = np.asarray(omegas_rad_s, dtype=float)
    w_tf = w if tustin_dt_s is None else 2.0 / tustin_dt_s * np.tan(w * tustin_dt_s / 2.0)
    _, h = signal.freqs(ref.SERVO_NUM, ref.SERVO_DEN, worN=w_tf)
    h = h * np.exp(-1j * w * delay_s)
    return np.abs(h), np.unwrap(np.angle(h))
