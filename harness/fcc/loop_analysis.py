"""Analysis of the flight control computer's loops on the linearised and the nonlinear airframe.

:func:`loop_margins` evaluates a sampled-data loop in the frequency domain,
``L(jω) = C(e^{jωT}) · ZOH(jω) · e^{−jωτ} · G(jω)``, the usual approximation below the
Nyquist frequency; the loop models (attitude, altitude, airspeed, yaw, n_z, the vertical
guidance loop) are built on :func:`harness.jsbsim.linear_model.linearise`;
:func:`step_metrics` and :func:`damping_from_free_response` summarise time responses.
Closed-loop flights on the nonlinear JSBSim model are :mod:`harness.fcc.loop_flights`; the
tables and figures of ``docs/inner_loops.md`` are :mod:`harness.fcc.loop_report`
(``python -m harness.fcc.loop_report``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize

from guidance.units import DEG2RAD, G0_M_S2
from harness.fcc.sensors import AhrsParams, AirspeedParams, AltimeterParams
from harness.jsbsim.linear_model import (INPUT_NAMES, SERVO_DELAY_S, SERVO_DEN, SERVO_NUM,
                                         STATE_NAMES, LinearModel, linearise)  # noqa: F401


#: The rudder doublet the yaw channel is checked with: start 1 s, 0.15 s each side, 10° (5° and
#: 2° fly less damped than the linear model: the servo's ±0.1° dead zone), and its fit window:
#: 150 samples of 0.02 s from 1.35 s.
DOUBLET = (1.0, 0.15, 10.0 * DEG2RAD)
DOUBLET_FIT_FROM_S = 1.35
DOUBLET_FIT_SAMPLES = 150


def plant_response(model: LinearModel, omega: np.ndarray, out: str, inp: str,
                   closed=None) -> np.ndarray:
    """G(jω) from input ``inp`` to state ``out`` of ``A + B K`` (``closed`` = K or None)."""
    A = model.A if closed is None else model.A + model.B @ closed
    b = model.B[:, INPUT_NAMES.index(inp)]
    i = STATE_NAMES.index(out)
    eye = np.eye(A.shape[0])
    return np.array([np.linalg.solve(1j * w * eye - A, b)[i] for w in omega])


def servo_response(omega: np.ndarray, delay_s: float = SERVO_DELAY_S) -> np.ndarray:
    """HS-5645MG servo with its delay line, surface per command."""
    s = 1j * omega
    return np.polyval(SERVO_NUM, s) / np.polyval(SERVO_DEN, s) * np.exp(-s * delay_s)


def zoh_response(omega: np.ndarray, dt_s: float) -> np.ndarray:
    """Zero-order hold including the sampler's 1/T: (1 − e^{−jωT})/(jωT)."""
    x = 1j * omega * dt_s
    return np.where(np.abs(x) > 1e-12, (1.0 - np.exp(-x)) / np.where(x == 0, 1, x), 1.0)


@dataclass(frozen=True)
class Margins:
    """Stability margins of a loop L (closed loop L/(1+L)).

    Attributes
    ----------
    gain_margin_db : float
        At the first phase crossover (−180°) above the gain crossover; inf if none.
    phase_crossover_rad_s : float
    phase_margin_deg : float
        At the gain crossover |L| = 1 (the highest one).
    gain_crossover_rad_s : float
    """

    gain_margin_db: float
    phase_crossover_rad_s: float
    phase_margin_deg: float
    gain_crossover_rad_s: float


def loop_margins(loop, omega_min: float = 1e-3, omega_max: float | None = None,
                 n: int = 4000) -> Margins:
    """Gain and phase margins of ``loop(omega) -> L(jω)`` (vectorised callable)."""
    if omega_max is None:
        omega_max = 1e3
    w = np.logspace(math.log10(omega_min), math.log10(omega_max), n)
    L = loop(w)
    mag = np.abs(L)
    phase = np.unwrap(np.angle(L))
    # Gain crossover: the highest frequency where |L| passes 1.
    idx = np.nonzero(np.diff(np.sign(mag - 1.0)))[0]
    if len(idx):
        k = idx[-1]
        wc = optimize.brentq(lambda x: abs(loop(np.array([x]))[0]) - 1.0, w[k], w[k + 1])
        ph = np.angle(loop(np.array([wc]))[0], deg=True)
        pm = (ph + 180.0) % 360.0
        pm = pm - 360.0 if pm > 180.0 else pm
    else:
        wc, pm = math.nan, math.inf
    # Phase crossover: the unwrapped phase through −180° + 360° m where |L| < 1, the first
    # above wc. The boundary crossed is the one between the two grid phases, whichever the
    # direction (taking floor() of the later point picked −540° for a falling phase, so
    # brentq had no sign change and the crossover stayed on a grid point).
    ph_deg = np.degrees(phase)
    branch = np.floor((ph_deg + 180.0) / 360.0)
    cross = np.nonzero(np.diff(branch))[0]
    gm, wp = math.inf, math.nan
    for k in cross:
        if math.isfinite(wc) and w[k + 1] < wc:
            continue
        target = 360.0 * max(branch[k], branch[k + 1]) - 180.0
        ref_deg = ph_deg[k]

        def f(x, ref_deg=ref_deg, target=target):
            # the loop's own phase at x, on the branch continuous with the grid point w[k]
            d = np.angle(loop(np.array([x]))[0], deg=True) - ref_deg
            return ref_deg + (d + 180.0) % 360.0 - 180.0 - target
        wp = optimize.brentq(f, w[k], w[k + 1], xtol=1e-12, rtol=1e-13)
        gm = -20.0 * math.log10(abs(loop(np.array([wp]))[0]))
        break
    return Margins(gain_margin_db=gm, phase_crossover_rad_s=wp, phase_margin_deg=pm,
                   gain_crossover_rad_s=wc)


@dataclass(frozen=True)
class StepMetrics:
    """Step-response summary.

    Attributes
    ----------
    rise_time_s : float
        10 % to 90 % of the final value.
    overshoot_pct : float
        Peak above the final value, % of the final value.
    settling_time_s : float
        Last time the response is outside ±5 % of the final value.
    final_value : float
        Mean over the last 10 % of the record.
    """

    rise_time_s: float
    overshoot_pct: float
    settling_time_s: float
    final_value: float


def step_metrics(t_s: np.ndarray, y: np.ndarray, y0: float = 0.0) -> StepMetrics:
    """Metrics of a step response ``y(t)`` starting from ``y0``."""
    t_s = np.asarray(t_s)
    y = np.asarray(y) - y0
    final = float(np.mean(y[int(0.9 * len(y)):]))
    if final == 0.0:
        raise ValueError("step_metrics: final value is zero")
    yn = y / final
    t10 = t_s[np.argmax(yn >= 0.1)]
    t90 = t_s[np.argmax(yn >= 0.9)]
    outside = np.nonzero(np.abs(yn - 1.0) > 0.05)[0]
    settle = float(t_s[outside[-1]]) if len(outside) else 0.0
    return StepMetrics(rise_time_s=float(t90 - t10),
                       overshoot_pct=float(max(0.0, (yn.max() - 1.0) * 100.0)),
                       settling_time_s=settle, final_value=final + y0)


def discretise_zoh(A: np.ndarray, B: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of x' = A x + B u."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = linalg.expm(M * dt_s)
    return E[:n, :n], E[:n, n:]


# ---------------------------------------------------------------------------------------
# The autopilot's loops on a linear model
# ---------------------------------------------------------------------------------------

#: Measurement delays of the default sensors, from their parameter defaults
#: (harness.fcc.sensors: AHRS 10 ms, altimeter 50 ms, airspeed 20 ms).
AHRS_LATENCY_S = AhrsParams().latency_s
ALTIMETER_LATENCY_S = AltimeterParams().latency_s
AIRSPEED_LATENCY_S = AirspeedParams().latency_s


def attitude_loop(model: LinearModel, loop, out: str, inp: str, dt_s: float,
                  sensor_delay_s: float = AHRS_LATENCY_S):
    """Loop transfer and closed-loop responses of one attitude loop (roll or pitch).

    Parameters
    ----------
    loop : harness.fcc.autopilot.AttitudeLoopParams
    out, inp : str
        State and input names (``"phi_rad"``/``"aileron_rad"`` or ``"theta_rad"``/
        ``"elevator_rad"``).

    Returns
    -------
    L, T, U : callables of ω (rad/s)
        Loop transfer broken at the servo command, reference→attitude, and
        reference→surface command.
    """
    from harness.fcc.filters import DiscreteFilter
    f = DiscreteFilter.from_continuous(loop.filter, dt_s)
    lead = DiscreteFilter.from_continuous(loop.lead, dt_s)
    lag = DiscreteFilter.from_continuous(loop.lag, dt_s)

    def L(w):
        G = plant_response(model, w, out, inp)
        return (loop.surface_sign * lag.response(w, dt_s) * f.response(w, dt_s)
                * lead.response(w, dt_s) * np.exp(-1j * w * sensor_delay_s)
                * zoh_response(w, dt_s) * servo_response(w) * G)

    def U(w):
        fwd = loop.reference_gain_value * loop.surface_sign * lag.response(w, dt_s)
        return fwd / (1.0 + L(w))

    def T(w):
        return U(w) * zoh_response(w, dt_s) * servo_response(w) * plant_response(model, w, out, inp)

    return L, T, U


def altitude_loop(model: LinearModel, params, inner_dt_s: float, outer_dt_s: float,
                  sensor_delay_s: float = ALTIMETER_LATENCY_S):
    """Loop transfer of the altitude loop around the closed pitch loop, broken at h."""
    from harness.fcc.filters import DiscreteFilter
    a = params.altitude
    f = DiscreteFilter.from_continuous(a.filter, outer_dt_s)
    lag = DiscreteFilter.from_continuous(a.lag, outer_dt_s)
    _, _, U = attitude_loop(model, params.pitch, "theta_rad", "elevator_rad", inner_dt_s)

    def L(w):
        h_per_theta_ref = (U(w) * zoh_response(w, inner_dt_s) * servo_response(w)
                           * plant_response(model, w, "h_m", "elevator_rad"))
        return (f.response(w, outer_dt_s) * lag.response(w, outer_dt_s) * a.rad_per_m
                * zoh_response(w, outer_dt_s) * h_per_theta_ref
                * np.exp(-1j * w * sensor_delay_s))
    return L


def airspeed_loop(model: LinearModel, params, dt_s: float,
                  sensor_delay_s: float = AIRSPEED_LATENCY_S):
    """Loop transfer of the PI throttle loop (pitch loop open, elevator at trim)."""
    a = params.airspeed

    def L(w):
        z = np.exp(1j * w * dt_s)
        # Forward-Euler accumulation as in Autopilot: integral += e dt, used the same step.
        pi = a.kp_per_m_s + a.ki_per_m * dt_s * z / (z - 1.0)
        return (pi * zoh_response(w, dt_s) * np.exp(-1j * w * sensor_delay_s)
                * plant_response(model, w, "V_m_s", "throttle_norm"))
    return L


def ay_response(model: LinearModel, omega: np.ndarray, inp: str) -> np.ndarray:
    """Lateral specific force a_y (body y, m/s²) per unit of input ``inp``:
    a_y = V (β̇ + r cos α − p sin α) − g cos θ sin φ, linearised about the trim."""
    tr = model.trim
    v, al, th = tr.tas_m_s, tr.alpha_rad, tr.theta_rad
    G = {n: plant_response(model, omega, n, inp) for n in ("beta_rad", "p_rad_s", "r_rad_s",
                                                            "phi_rad")}
    return (v * (1j * omega * G["beta_rad"] + math.cos(al) * G["r_rad_s"]
                 - math.sin(al) * G["p_rad_s"]) - G0_M_S2 * math.cos(th) * G["phi_rad"])


def turn_feedforward(model: LinearModel) -> float:
    """Rudder of a steady level turn with a_y = 0, rad per rad/s of body yaw rate.

    Solves ṗ = ṙ = 0 and a_y = 0 for (β, δa, δr) at r = 1 rad/s, p = 0 and φ = V r / g (the
    small-angle coordinated bank); other states at trim.
    """
    A, B = model.A, model.B
    i = {n: STATE_NAMES.index(n) for n in ("beta_rad", "phi_rad", "p_rad_s", "r_rad_s")}
    ja, jr = INPUT_NAMES.index("aileron_rad"), INPUT_NAMES.index("rudder_rad")
    tr = model.trim
    v, al, th = tr.tas_m_s, tr.alpha_rad, tr.theta_rad
    r0, phi0 = 1.0, tr.tas_m_s / G0_M_S2
    b, f, p_, r = i["beta_rad"], i["phi_rad"], i["p_rad_s"], i["r_rad_s"]
    # a_y = V (Ȧβ row) + V cos α r − g cos θ φ, in the unknowns and the given states
    ay_x = v * A[b] + np.eye(A.shape[0])[r] * v * math.cos(al) - np.eye(A.shape[0])[f] * G0_M_S2 * math.cos(th)
    ay_u = v * B[b]
    M = np.array([[A[p_, b], B[p_, ja], B[p_, jr]],
                  [A[r, b], B[r, ja], B[r, jr]],
                  [ay_x[b], ay_u[ja], ay_u[jr]]])
    rhs = -np.array([A[p_, f] * phi0 + A[p_, r] * r0,
                     A[r, f] * phi0 + A[r, r] * r0,
                     ay_x[f] * phi0 + ay_x[r] * r0])
    return float(np.linalg.solve(M, rhs)[2])


def yaw_loop(model: LinearModel, params, dt_s: float, sensor_delay_s: float = AHRS_LATENCY_S,
             accel_delay_s: float | None = None):
    """Loop transfer of the coordinated yaw channel, broken at the rudder command, with the
    roll loop closed (aileron from ``params.roll``); gains at the model's trim airspeed.

    δr_cmd = k_r·W(r) + k_ay/s·a_y (sampled at ``dt_s``, hold, servo with its delay line);
    returned with the negative-feedback sign, L = −(k_r W G_r + k_ay I G_ay).
    """
    from harness.fcc.filters import DiscreteFilter
    accel_delay_s = sensor_delay_s if accel_delay_s is None else accel_delay_s
    y = params.yaw
    k_r, _, k_ay = y.gains(model.trim.tas_m_s)
    if y.mode != "coordinated":
        k_ay = 0.0
    tau = y.washout_time_constant_s
    from harness.fcc.filters import ContinuousTF
    wo = DiscreteFilter.from_continuous(ContinuousTF((tau, 0.0), (tau, 1.0)), dt_s)
    roll_L, _, _ = attitude_loop(model, params.roll, "phi_rad", "aileron_rad", dt_s,
                                 sensor_delay_s)

    def L(w):
        w = np.asarray(w, dtype=float)
        act = zoh_response(w, dt_s) * servo_response(w)
        # roll loop closed: δa = K_phi φ, with K_phi = roll_L / G_phi_da
        g_phi_da = plant_response(model, w, "phi_rad", "aileron_rad")
        k_phi = -roll_L(w) / g_phi_da
        g_phi_dr = plant_response(model, w, "phi_rad", "rudder_rad")
        phi = act * g_phi_dr / (1.0 - g_phi_da * k_phi)
        r = (plant_response(model, w, "r_rad_s", "aileron_rad") * k_phi * phi
             + plant_response(model, w, "r_rad_s", "rudder_rad") * act)
        ay = ay_response(model, w, "aileron_rad") * k_phi * phi + ay_response(model, w, "rudder_rad") * act
        z = np.exp(1j * w * dt_s)
        integ = dt_s * z / (z - 1.0)      # forward accumulation, as Autopilot
        return -(k_r * wo.response(w, dt_s) * r * np.exp(-1j * w * sensor_delay_s)
                 + k_ay * integ * ay * np.exp(-1j * w * accel_delay_s))
    return L


def lateral_closed_loop(model: LinearModel, params, dt_s: float = 0.02,
                        sensor_delay_s: float = AHRS_LATENCY_S, n_pade: int = 2):
    """The linearised lateral dynamics with the roll loop and the yaw channel of ``params``
    closed, as :func:`dutch_roll` describes it, with one input ``dr_ext`` (rad, added to the
    rudder command: a doublet) and outputs ``phi``, ``r``, ``ay``, ``beta`` (python-control
    ``InterconnectedSystem``)."""
    import control as ct
    lat = [STATE_NAMES.index(n) for n in ("beta_rad", "phi_rad", "p_rad_s", "r_rad_s")]
    ja, jr = INPUT_NAMES.index("aileron_rad"), INPUT_NAMES.index("rudder_rad")
    tr = model.trim
    v, al, th = tr.tas_m_s, tr.alpha_rad, tr.theta_rad
    A = model.A[np.ix_(lat, lat)]
    B = model.B[np.ix_(lat, [ja, jr])]
    c_ay = v * A[0] + np.array([0.0, -G0_M_S2 * math.cos(th), -v * math.sin(al), v * math.cos(al)])
    C = np.vstack([[0, 1, 0, 0], [0, 0, 0, 1], c_ay, [1, 0, 0, 0]])
    D = np.vstack([[0, 0], [0, 0], v * B[0], [0, 0]])
    plant = ct.ss(A, B, C, D, inputs=["da", "dr"], outputs=["phi", "r", "ay", "beta"], name="plant")
    delay = SERVO_DELAY_S + sensor_delay_s + 0.5 * dt_s
    n, d = ct.pade(delay, n_pade)

    def act(name):
        return ct.ss(ct.tf(n, d) * ct.tf(SERVO_NUM, SERVO_DEN), inputs=name + "_cmd",
                     outputs=name, name="act_" + name)
    rl = params.roll
    roll = ct.ss(-rl.surface_sign * ct.tf(rl.lag.num, rl.lag.den) * ct.tf(rl.filter.num, rl.filter.den)
                 * ct.tf(rl.lead.num, rl.lead.den), inputs="phi", outputs="da_cmd", name="roll")
    blocks = [plant, act("da"), act("dr"), roll,
              ct.summing_junction(inputs=["dr_law", "dr_ext"], output="dr_cmd",
                                  name="doublet")]
    y = params.yaw
    if y.mode == "off":
        blocks.append(ct.ss([], [], [], [[0.0]], inputs="r", outputs="dr_law", name="yaw"))
    else:
        k_r, _, k_ay = y.gains(v)
        tau = y.washout_time_constant_s
        yd = ct.tf([k_r * tau, 0.0], [tau, 1.0])
        yi = ct.tf([k_ay if y.mode == "coordinated" else 0.0], [1.0, 0.0])
        blocks += [ct.ss(yd, inputs="r", outputs="u_r", name="yd"),
                   ct.ss(yi, inputs="ay", outputs="u_ay", name="yi"),
                   ct.summing_junction(inputs=["u_r", "u_ay"], output="dr_law", name="sum")]
    return ct.interconnect(blocks, inputs=["dr_ext"], outputs=["phi", "r", "ay", "beta"])


def nz_response(model: LinearModel, omega: np.ndarray, inp: str = "elevator_rad") -> np.ndarray:
    """Load factor along −z body (g) per unit of input ``inp``:
    n_z = −a_z / g, a_z = V (α̇ − q) − g cos θ cos φ, linearised about the trim
    (Δn_z = (V/g)(q − α̇) − sin θ Δθ)."""
    tr = model.trim
    v, th = tr.tas_m_s, tr.theta_rad
    g_q = plant_response(model, omega, "q_rad_s", inp)
    g_a = plant_response(model, omega, "alpha_rad", inp)
    g_t = plant_response(model, omega, "theta_rad", inp)
    return v / G0_M_S2 * (g_q - 1j * omega * g_a) - math.sin(th) * g_t


def elevator_per_g(model: LinearModel) -> float:
    """Elevator of a steady symmetric pull-up, rad per g of load factor above 1 (the lift and
    pitching-moment balance α̇ = q̇ = 0 at q = g/V per g, airspeed and θ at trim)."""
    A, B = model.A, model.B
    ia, iq = STATE_NAMES.index("alpha_rad"), STATE_NAMES.index("q_rad_s")
    je = INPUT_NAMES.index("elevator_rad")
    q = G0_M_S2 / model.trim.tas_m_s
    M = np.array([[A[ia, ia], B[ia, je]], [A[iq, ia], B[iq, je]]])
    rhs = -np.array([A[ia, iq] * q, A[iq, iq] * q])
    return float(np.linalg.solve(M, rhs)[1])


def nz_loop(model: LinearModel, params, dt_s: float, sensor_delay_s: float = AHRS_LATENCY_S,
            accel_delay_s: float | None = None):
    """The load-factor loop of ``params.nz`` (``pitch_mode = "nz"``) on a linear model, gains
    at the model's trim airspeed.

    Returns
    -------
    L_q, L, T : callables of ω (rad/s)
        The pitch-rate damper alone and the whole loop (damper and n_z PI), each broken at
        the elevator command (negative-feedback sign); T is n_cmd → n_z with the elevator
        feed-forward (the pitch-rate feed-forward (g/V)·n_cmd included).
    """
    from harness.fcc.autopilot import _interp
    z = params.nz
    accel_delay_s = sensor_delay_s if accel_delay_s is None else accel_delay_s
    kq, kp, ki = z.pitch_rate_gain_rad_per_rad_s, z.nz_kp_rad_s_per_g, z.nz_ki_rad_s_per_g_s
    v = model.trim.tas_m_s
    k_de = _interp(v, z.schedule_tas_m_s, z.elevator_per_g_rad)

    def act(w):
        return zoh_response(w, dt_s) * servo_response(w)

    def pi(w):
        zz = np.exp(1j * w * dt_s)
        return kp + ki * dt_s * zz / (zz - 1.0)     # forward accumulation, as Autopilot

    def L_q(w):
        return (-kq * plant_response(model, w, "q_rad_s", "elevator_rad")
                * np.exp(-1j * w * sensor_delay_s) * act(w))

    def L(w):
        return -kq * (plant_response(model, w, "q_rad_s", "elevator_rad")
                      * np.exp(-1j * w * sensor_delay_s)
                      + pi(w) * nz_response(model, w) * np.exp(-1j * w * accel_delay_s)) * act(w)

    def T(w):
        # δe_cmd = (K_δe − k_q (g/V + PI)) n_cmd − [loop feedback]
        fwd = k_de - kq * (G0_M_S2 / v + pi(w))
        return fwd * act(w) * nz_response(model, w) / (1.0 + L(w))
    return L_q, L, T


def measurement_response(omega: np.ndarray, delay_s: float, hold_dt_s: float = 0.0) -> np.ndarray:
    """A measurement path: its delivery delay and, for ``hold_dt_s`` > 0, the sample-and-hold
    of a sensor sampling every ``hold_dt_s`` (:func:`zoh_response`; 0: no hold)."""
    omega = np.asarray(omega, dtype=float)
    out = np.exp(-1j * omega * delay_s)
    return out * zoh_response(omega, hold_dt_s) if hold_dt_s > 0.0 else out


def vertical_feedback_paths(altitude_source: str = "altimeter",
                            altimeter: AltimeterParams | None = None,
                            ahrs: AhrsParams | None = None) -> dict[str, float]:
    """Delays and holds of the height and climb-rate paths the law (5.5)/(7.5) is fed, as
    the navigation forms them (:mod:`harness.fcc.navigation`, the runner's
    ``MeasuredMotion``), for :func:`vertical_guidance_loop`'s keyword arguments.

    * ḣ: the law's γ, hence γe = γ − γp and ḣ = V γe, is ``atan2(−v_D, Vg)`` of the AHRS's
      GPS-aided velocity (100 Hz, 10 ms) whatever the altitude source (the altimeter's rate
      of climb, ``NavState.climb_rate_m_s``, reaches no law or loop). All blocks run on
      one time grid from t = 0, so at a law tick the newest AHRS packet is exactly its
      latency old: a pure delay, no hold.
    * h, ``"altimeter"``: the altimeter's altitude, sampled at its ``rate_hz``, delivered
      ``latency_s`` later and held: the latency and the altimeter's sample-and-hold (mean age
      ``latency_s`` + T/2; at a 10 Hz law, in phase with the 10 Hz altimeter, the age is
      exactly 0.1 s = 50 ms + T/2 at every tick, the same phase).
    * h, ``"gps"``: the 4 Hz fix carried forward by integrating the AHRS v_D (latency
      compensated through the displacement history), so between fixes h follows the AHRS
      velocity: the AHRS latency, as ``nav_delay_s`` had it (the navigator's end-point
      Euler sum at 50 Hz takes back about T/2 = 10 ms of it; kept, the conservative side).
    """
    altimeter = AltimeterParams() if altimeter is None else altimeter
    ahrs = AhrsParams() if ahrs is None else ahrs
    paths = dict(hdot_delay_s=ahrs.latency_s, hdot_hold_dt_s=0.0)
    if altitude_source == "altimeter":
        paths.update(h_delay_s=altimeter.latency_s, h_hold_dt_s=1.0 / altimeter.rate_hz)
    elif altitude_source == "gps":
        paths.update(h_delay_s=ahrs.latency_s, h_hold_dt_s=0.0)
    else:
        raise ValueError(f"vertical_feedback_paths: altitude_source must be 'altimeter' or "
                         f"'gps', got {altitude_source!r}")
    return paths


def vertical_guidance_loop(model: LinearModel, params, c3: float, c4: float, k_delta: float,
                           k_prop: float, eps: float, command_gain: float = 1.0,
                           inner_dt_s: float = 0.02, outer_dt_s: float = 0.1,
                           nav_delay_s: float = AHRS_LATENCY_S, *,
                           h_delay_s: float | None = None, h_hold_dt_s: float = 0.0,
                           hdot_delay_s: float | None = None, hdot_hold_dt_s: float = 0.0):
    """Outer loop of the vertical sliding-mode law (5.5)/(7.5) near the path, around the
    closed load-factor loop, broken at the altitude (level path, φ = 0).

    Near s2 = 0 and z = 0 with |s2| < ε the law is linear: with że = −V γe and h = −z,
    Δn = −(1/g)[(c3c4 V + K) ḣ + K c3c4 V h], K = kΔ/ε + k, a PD on the height error;
    ``command_gain`` k_c scales it (:class:`~harness.fcc.autopilot.NzLoopParams`). The law
    runs at ``outer_dt_s`` (zero-order hold) on the navigation's position and velocity
    (``nav_delay_s``); h per n_cmd is the closed n_z loop on the linear model.

    The height and the climb rate may reach the law by different paths
    (:func:`vertical_feedback_paths`): ``h_delay_s`` / ``hdot_delay_s`` (default
    ``nav_delay_s``) delay each, and ``h_hold_dt_s`` / ``hdot_hold_dt_s`` > 0 add the
    sample-and-hold of a sensor sampling at that period (:func:`measurement_response`).
    With the defaults the loop is the single-delay one above.
    """
    v = model.trim.tas_m_s
    K = k_delta / eps + k_prop
    cc = c3 * c4
    _, _, T = nz_loop(model, params, inner_dt_s)
    h_delay_s = nav_delay_s if h_delay_s is None else h_delay_s
    hdot_delay_s = nav_delay_s if hdot_delay_s is None else hdot_delay_s

    def L(w):
        # h per n_z: ḧ = g Δn_z at the path (the lift's vertical acceleration), through the
        # model: h/δe over n_z/δe
        h_per_nz = (plant_response(model, w, "h_m", "elevator_rad")
                    / nz_response(model, w))
        pd = command_gain * ((cc * v + K) * 1j * w
                             * measurement_response(w, hdot_delay_s, hdot_hold_dt_s)
                             + K * cc * v * measurement_response(w, h_delay_s, h_hold_dt_s)
                             ) / G0_M_S2
        return pd * zoh_response(w, outer_dt_s) * T(w) * h_per_nz
    return L


def dutch_roll(model: LinearModel, params, dt_s: float = 0.02,
               sensor_delay_s: float = AHRS_LATENCY_S, n_pade: int = 2) -> tuple[float, float]:
    """Dutch-roll ωn (rad/s) and ζ of the lateral dynamics with the roll loop and the yaw
    channel of ``params`` closed (continuous approximation: each loop's servo, its delay
    line, the sensor latency and half a sample of hold as an ``n_pade`` Padé delay; the
    feed-forward does not act, φ_ref = 0). Needs python-control (the ``test`` extra).
    """
    cl = lateral_closed_loop(model, params, dt_s, sensor_delay_s, n_pade)
    ev, vec = np.linalg.eig(cl.A)
    # The Dutch roll: of the modes oscillating at 4-20 rad/s (open loop 5.7-7.7 here; the
    # washout and roll-loop modes are slower, the servos faster), the one whose eigenvector
    # is most sideslip (the airframe's states come first; β is state 0).
    best, pair = -1.0, None
    for e, x in zip(ev, vec.T):
        if 4.0 < e.imag < 20.0:
            share = abs(x[0]) / np.linalg.norm(x[:4] * np.array([1.0, 1.0, 0.1, 1.0]))
            if share > best:
                best, pair = share, e
    return float(abs(pair)), float(-pair.real / abs(pair))


def linear_doublet_damping(model: LinearModel, params,
                           doublet: tuple[float, float, float] = DOUBLET,
                           fit_from_s: float = DOUBLET_FIT_FROM_S,
                           fit_samples: int = DOUBLET_FIT_SAMPLES,
                           dt_s: float = 0.02) -> tuple[float, float]:
    """ωn (rad/s) and ζ of the β response to a rudder doublet ``(start_s, half_width_s,
    amplitude_rad)`` on :func:`lateral_closed_loop`, fitted by
    :func:`damping_from_free_response` over the same window as a flown doublet
    (``fit_samples`` samples of ``dt_s`` from ``fit_from_s``).

    This is the linearised prediction a flown doublet is compared with: with the yaw channel
    closed the sideslip response is a sum of several modes (the damped Dutch roll at
    10-13 rad/s, a washout/sideslip mode near 3.5 rad/s, the roll loop's), so the fitted ζ of
    one damped sinusoid differs from the ζ of any single eigenvalue of :func:`dutch_roll`.
    """
    import control as ct
    t0, half, amp = doublet
    t = np.arange(0.0, fit_from_s + (fit_samples + 1) * dt_s, dt_s)
    u = np.where((t >= t0) & (t < t0 + half), amp,
                 np.where((t >= t0 + half) & (t < t0 + 2 * half), -amp, 0.0))
    beta = ct.forced_response(lateral_closed_loop(model, params, dt_s), t, u).outputs[3]
    keep = t >= fit_from_s - 1e-9
    return damping_from_free_response(t[keep][:fit_samples], beta[keep][:fit_samples])


def all_margins(model: LinearModel, params, inner_dt_s: float = 0.02,
                outer_dt_s: float = 0.1) -> dict[str, Margins]:
    """Margins of the roll, pitch, altitude and airspeed loops of ``params`` on ``model``."""
    nyq_in = 0.999 * math.pi / inner_dt_s
    nyq_out = 0.999 * math.pi / outer_dt_s
    roll_L, _, _ = attitude_loop(model, params.roll, "phi_rad", "aileron_rad", inner_dt_s)
    pitch_L, _, _ = attitude_loop(model, params.pitch, "theta_rad", "elevator_rad", inner_dt_s)
    return {
        "roll": loop_margins(roll_L, omega_max=nyq_in),
        "pitch": loop_margins(pitch_L, omega_max=nyq_in),
        "altitude": loop_margins(altitude_loop(model, params, inner_dt_s, outer_dt_s),
                                 omega_max=nyq_out),
        "airspeed": loop_margins(airspeed_loop(model, params, inner_dt_s), omega_max=nyq_in),
    }


def damping_from_free_response(t_s: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """ωn (rad/s) and ζ of a damped oscillation fitted to a free response
    ``y = c + A e^{−ζ ωn t} sin(ωn √(1−ζ²) t + ϕ) + b t`` (least squares, scipy)."""
    t = np.asarray(t_s) - t_s[0]
    y = np.asarray(y)

    def model(t, c, b, amp, zeta, wn, ph):
        wd = wn * math.sqrt(max(1.0 - zeta * zeta, 1e-9))
        return c + b * t + amp * np.exp(-zeta * wn * t) * np.sin(wd * t + ph)
    best = None
    for wn0 in (5.0, 7.0, 9.0, 11.0):
        for z0 in (0.3, 0.5, 0.7):
            try:
                p, _ = optimize.curve_fit(model, t, y, p0=(y[-1], 0.0, np.ptp(y), z0, wn0, 0.0),
                                          bounds=([-np.inf, -np.inf, -np.inf, 0.01, 1.0, -10],
                                                  [np.inf, np.inf, np.inf, 0.99, 30.0, 10]),
                                          maxfev=20000)
            except RuntimeError:
                continue
            res = float(np.sum((model(t, *p) - y) ** 2))
            if best is None or res < best[0]:
                best = (res, p)
    if best is None:
        raise ValueError("damping_from_free_response: no fit")
    return float(best[1][4]), float(best[1][3])
