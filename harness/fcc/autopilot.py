"""Inner loops of the flight control computer (thesis Appendix B; Appendix A Table 7).

Channels, each with its rate (Table 7):

* **roll** (50 Hz, ``CONTROL()``): φ filter and lead compensator in the measured-φ path, lag
  compensator on the error, to aileron (Appendix B, "Lateral Dynamics", Fig. 12);
* **pitch** (50 Hz): θ filter and lead in the measured-θ path, lag on the error, to elevator
  (Appendix B, Fig. 6: "Filter_θ and Klead_θ are placed in measured θ path");
  or, with ``pitch_mode = "nz"`` and a law that gives a load factor (``nz_ref_g``), a
  pitch-rate damper inside an n_z PI loop with elevator feed-forward (:class:`NzLoopParams`);
* **altitude** (10 Hz, ``LONGCONT()``): lag controller and filter on the altitude error, to
  θ_ref (Appendix B, "Outer height Controller");
* **yaw** (50 Hz): washed-out yaw-rate damper plus aileron-to-rudder interconnect for turn
  coordination (the thesis gives no rudder law; see ``docs/inner_loops.md``);
* **airspeed** (50 Hz): fixed throttle (the circle flights, section 6.4.2) or a PI throttle
  loop on true airspeed.

Every compensator is data (:mod:`harness.fcc.filters`): a continuous transfer function
discretised at the loop rate by the bilinear (Tustin) transform and run as a
direct-form-II-transposed filter. Appendix B writes its compensators
in degrees in and degrees out; a linear compensator with equal input and output units has the
same coefficients in radians, so all signals here are radians.

Structure and signs
-------------------
With the filter and lead in the measured path, the loop's steady state is φ = φ_ref / K_m(0),
where K_m(0) is the DC gain of filter × lead (0.378 for roll, 0.447 for pitch): the thesis's
lead has unity gain at its centre frequency, not at DC. The reference is therefore scaled by
K_m(0) (computed from the transfer functions, ``reference_gain = "dc"``) so that a steady
reference gives a steady attitude equal to it (up to the lag's finite DC gain). Figure 6 and
Figure 12 are not in the text; this is our reading, stated in ``docs/inner_loops.md``.

Surface signs are those of the JSBSim model, checked on it (``tests/harness``): positive
``fcs/aileron-pos-rad`` rolls right (Clδa > 0), positive ``fcs/elevator-pos-rad`` pitches nose
down (Cmδe < 0, as the thesis's θ/δe whose DC gain is negative), positive
``fcs/rudder-pos-rad`` yaws nose left (Cnδr < 0). Hence ``surface_sign`` is +1 for roll and −1
for pitch: δe = δe_trim − Klag(e).

Start at trim
-------------
:class:`Autopilot` starts every filter in the steady state of the trim point, so at zero
error the outputs equal the trim surfaces and throttle (a bumpless start).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from guidance.units import DEG2RAD, G0_M_S2, RAD2DEG
from harness.fcc.filters import ContinuousTF, DiscreteFilter
from harness.messages import AutopilotReference, NavState, SurfaceCommand


@dataclass(frozen=True, slots=True)
class AttitudeLoopParams:
    """One attitude loop: filter and lead on the measurement, lag on the error.

    Attributes
    ----------
    filter, lead, lag : ContinuousTF
        Compensators, rad/rad (equivalently deg/deg).
    surface_sign : float
        +1 or −1: surface deflection (JSBSim convention) per unit of lag output.
    reference_gain : str or float
        ``"dc"``: scale the reference by the DC gain of filter × lead, so that a steady
        reference gives that attitude; or a number to use instead.
    """

    filter: ContinuousTF
    lead: ContinuousTF
    lag: ContinuousTF
    surface_sign: float
    reference_gain: str | float = "dc"

    def __post_init__(self) -> None:
        if self.surface_sign not in (1.0, -1.0):
            raise ValueError(f"AttitudeLoopParams.surface_sign must be +1 or -1, "
                             f"got {self.surface_sign!r}")
        for name in ("filter", "lead", "lag"):
            _check_compensator("AttitudeLoopParams", name, getattr(self, name))
        rg = self.reference_gain
        if not (rg == "dc" or (isinstance(rg, (int, float)) and math.isfinite(rg) and rg > 0)):
            raise ValueError(f"AttitudeLoopParams.reference_gain must be 'dc' or a number > 0, "
                             f"got {rg!r}")

    @property
    def reference_gain_value(self) -> float:
        """The reference scaling actually used."""
        if self.reference_gain == "dc":
            return self.filter.dc_gain * self.lead.dc_gain
        return float(self.reference_gain)


def thesis_roll_loop() -> AttitudeLoopParams:
    """Appendix B roll loop: Filter_φ = 4900/(s²+70s+4900), Klead_φ = (2.646s+20)/(s+52.92),
    Klag_φ = (s+1)/(s+0.1); positive aileron rolls right (surface_sign +1)."""
    return AttitudeLoopParams(filter=ContinuousTF((4900.0,), (1.0, 70.0, 4900.0)),
                              lead=ContinuousTF((2.646, 20.0), (1.0, 52.92)),
                              lag=ContinuousTF((1.0, 1.0), (1.0, 0.1)),
                              surface_sign=1.0)


def thesis_pitch_loop() -> AttitudeLoopParams:
    """Appendix B pitch loop: Filter_θ = 100²/(s²+120s+100²), Klead_θ = (2.236s+15)/(s+33.54),
    Klag_θ = (1.5s+1.5)/(s+0.05); positive elevator pitches nose down (surface_sign −1)."""
    return AttitudeLoopParams(filter=ContinuousTF((1.0e4,), (1.0, 120.0, 1.0e4)),
                              lead=ContinuousTF((2.236, 15.0), (1.0, 33.54)),
                              lag=ContinuousTF((1.5, 1.5), (1.0, 0.05)),
                              surface_sign=-1.0)


def retuned_roll_loop() -> AttitudeLoopParams:
    """Roll loop retuned for the JSBSim YAK-54 at 50 Hz: the thesis's filter and lead, lag
    gain 0.5 instead of 1, Klag_φ = 0.5(s+1)/(s+0.1). With the 25 ms servo delay and the
    AHRS latency the thesis's gain leaves 1.4-4.0 dB of gain margin over 30-40 m/s; 0.5 gives
    7.4-10 dB and 63-65° (``python3 -m harness.fcc.loop_report``; docs/inner_loops.md)."""
    thesis = thesis_roll_loop()
    return AttitudeLoopParams(filter=thesis.filter, lead=thesis.lead,
                              lag=ContinuousTF((0.5, 0.5), (1.0, 0.1)), surface_sign=1.0)


def retuned_pitch_loop() -> AttitudeLoopParams:
    """Pitch loop retuned for the JSBSim YAK-54: lag gain 1.2 instead of 1.5,
    Klag_θ = 1.2(s+1)/(s+0.05). The thesis's gain gives 5.2 dB at 40 m/s; 1.2 gives
    7.2-9.9 dB and ≥ 60° over 30-40 m/s."""
    thesis = thesis_pitch_loop()
    return AttitudeLoopParams(filter=thesis.filter, lead=thesis.lead,
                              lag=ContinuousTF((1.2, 1.2), (1.0, 0.05)), surface_sign=-1.0)


def _check_compensator(owner: str, name: str, tf: ContinuousTF) -> None:
    """ValueError naming ``owner.name`` unless the compensator is stable with a finite DC
    gain. The loops start in their steady state at the trim (the hand-over): a pole at s = 0
    has none (it was "DiscreteFilter.reset: no finite steady state", after the trim, naming
    no field), and one in the right half-plane diverges ("Singular matrix")."""
    poles = np.roots(np.asarray(tf.den, dtype=float))
    if not (np.all(np.isfinite(poles)) and np.all(poles.real < 0.0)):
        raise ValueError(
            f"{owner}.{name} must be stable with a finite DC gain (every pole of den in the "
            f"left half-plane, none at s = 0: the loop starts in its steady state at the "
            f"trim), got num {list(tf.num)}, den {list(tf.den)} (poles "
            f"{', '.join(f'{p:.4g}' for p in poles)})")


@dataclass(frozen=True, slots=True)
class AltitudeLoopParams:
    """Outer altitude loop: θ_ref = θ_trim + Klag_alt(Filter_alt(h_ref − h)).

    Attributes
    ----------
    lag, filter : ContinuousTF
        Appendix B: Klag_alt = (0.6s+0.06)/(s+0.01), Filter_alt = 8/(s+8), in degrees of θ_ref
        per unit of altitude error.
    error_unit_m : float
        Length of the altitude unit the thesis's gains are written in, m. Appendix B's plant
        models are in feet (0.3048); see ``docs/inner_loops.md`` for which reading was kept.
    """

    lag: ContinuousTF = field(default_factory=lambda: ContinuousTF((0.6, 0.06), (1.0, 0.01)))
    filter: ContinuousTF = field(default_factory=lambda: ContinuousTF((8.0,), (1.0, 8.0)))
    error_unit_m: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.error_unit_m) and self.error_unit_m > 0.0):
            raise ValueError(f"AltitudeLoopParams.error_unit_m must be > 0 m, "
                             f"got {self.error_unit_m!r}")
        for name in ("lag", "filter"):
            _check_compensator("AltitudeLoopParams", name, getattr(self, name))

    @property
    def rad_per_m(self) -> float:
        """Factor from altitude error in m to the lag/filter input (deg of θ per unit → rad)."""
        return DEG2RAD / self.error_unit_m


#: Airspeeds of the yaw channel's gain schedule, m/s (the cruise range of section 6.3).
YAW_SCHEDULE_TAS_M_S = (30.0, 35.0, 40.0)


@dataclass(frozen=True, slots=True)
class YawLoopParams:
    """Rudder channel (the thesis gives no rudder law; section 3.4 says the lateral inner loop
    "also issues commands to the vertical rudder"; design in ``docs/inner_loops.md``).

    ``mode = "coordinated"`` (default)::

        δr = δr_trim + K_ff(V)·r_turn + k_r(V)·washout(r) + k_ay(V)·∫a_y dt + k_ari·(δa − δa_trim)

    with r_turn = g sin φ_ref / V the body yaw rate of the commanded level turn
    (ψ̇ = g tan φ_ref / V resolved on body z), V the measured airspeed, and a_y the measured
    lateral specific force (IMU accelerometer). The feed-forward is the rudder of a steady
    turn with a_y = 0 (not β = 0: CYδr ≈ CYβ on this airframe, so β = 0 leaves most of the
    side force), from the linearised JSBSim model; the slow integrator trims what the model
    misses; the washed-out yaw damper damps the Dutch roll. Gains are interpolated linearly in
    V over ``schedule_tas_m_s`` (held at the ends).

    ``mode = "damper"``: washed-out yaw damper and interconnect only (the previous law).
    ``mode = "off"``: rudder at trim (the thesis's inner loops; the harness's behaviour before
    the yaw channel).

    Attributes
    ----------
    mode : {"coordinated", "damper", "off"}
    schedule_tas_m_s : tuple of float
        Airspeeds of the gain tables, m/s, increasing.
    yaw_damper_gain_rad_per_rad_s : tuple of float
        k_r per schedule point, rudder per unit of washed-out yaw rate, rad/(rad/s), applied
        with the sign that opposes the yaw rate (positive rudder yaws nose left on this model).
    washout_time_constant_s : float
        τ of the washout τs/(τs+1), s: steady turn rates pass without rudder.
    turn_feedforward_rad_per_rad_s : tuple of float
        K_ff per schedule point, rad of rudder per rad/s of body yaw rate in a steady
        coordinated turn (``harness.fcc.loop_analysis.turn_feedforward`` on the linear model).
    ay_integral_gain_rad_per_m_s : tuple of float
        k_ay per schedule point, rad of rudder per (m/s² · s) of lateral specific force.
    ay_integral_limit_rad : float
        Clamp of the integrator's rudder, rad.
    aileron_to_rudder : float
        Aileron-rudder interconnect, rad of rudder per rad of aileron (adverse-yaw
        compensation), 0 to disable.
    """

    mode: Literal["coordinated", "damper", "off"] = "coordinated"
    schedule_tas_m_s: tuple[float, ...] = YAW_SCHEDULE_TAS_M_S
    yaw_damper_gain_rad_per_rad_s: tuple[float, ...] = (0.09, 0.09, 0.07)
    washout_time_constant_s: float = 0.5
    turn_feedforward_rad_per_rad_s: tuple[float, ...] = (-0.291, -0.253, -0.223)
    ay_integral_gain_rad_per_m_s: tuple[float, ...] = (0.02, 0.02, 0.02)
    ay_integral_limit_rad: float = 5.0 * DEG2RAD
    aileron_to_rudder: float = 0.0

    def __post_init__(self) -> None:
        if self.mode not in ("coordinated", "damper", "off"):
            raise ValueError(f"YawLoopParams.mode must be 'coordinated', 'damper' or 'off', "
                             f"got {self.mode!r}")
        v = self.schedule_tas_m_s
        if not (len(v) >= 1 and all(math.isfinite(x) and x > 0 for x in v)
                and all(a < b for a, b in zip(v, v[1:]))):
            raise ValueError("YawLoopParams.schedule_tas_m_s must be increasing airspeeds > 0")
        for name in ("yaw_damper_gain_rad_per_rad_s", "turn_feedforward_rad_per_rad_s",
                     "ay_integral_gain_rad_per_m_s"):
            g = getattr(self, name)
            if isinstance(g, (int, float)):          # one number: the same at every point
                object.__setattr__(self, name, (float(g),) * len(v))
                g = getattr(self, name)
            if len(g) != len(v) or not all(math.isfinite(x) for x in g):
                raise ValueError(f"YawLoopParams.{name} must have one finite value per "
                                 f"schedule airspeed ({len(v)}), got {g!r}")
        if not math.isfinite(self.aileron_to_rudder):
            raise ValueError("YawLoopParams.aileron_to_rudder must be finite")
        if not (math.isfinite(self.washout_time_constant_s) and self.washout_time_constant_s > 0):
            raise ValueError("YawLoopParams.washout_time_constant_s must be > 0 s")
        if not (math.isfinite(self.ay_integral_limit_rad) and self.ay_integral_limit_rad >= 0):
            raise ValueError("YawLoopParams.ay_integral_limit_rad must be >= 0 rad")

    def gains(self, tas_m_s: float) -> tuple[float, float, float]:
        """(k_r, K_ff, k_ay) at airspeed ``tas_m_s`` (linear in V, held at the ends), the
        three tables looked up in one pass (:func:`_interp_tables`) at the 50 Hz rate."""
        return _interp_tables(tas_m_s, self.schedule_tas_m_s,
                              self.yaw_damper_gain_rad_per_rad_s,
                              self.turn_feedforward_rad_per_rad_s,
                              self.ay_integral_gain_rad_per_m_s)


def _interp_tables(x: float, xs: tuple[float, ...], *tables: tuple[float, ...]) -> tuple:
    """Piecewise-linear look-up of each of ``tables`` over the same ``xs``, held constant
    outside ``xs`` (NaN x: the middle); one search for the segment serves every table."""
    if not math.isfinite(x):
        x = xs[len(xs) // 2]
    if x <= xs[0]:
        return tuple([y[0] for y in tables])
    for i in range(len(xs) - 1):
        x1 = xs[i + 1]
        if x <= x1:
            dx, d = x - xs[i], x1 - xs[i]
            return tuple([y[i] + (y[i + 1] - y[i]) * dx / d for y in tables])
    return tuple([y[-1] for y in tables])


def _interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Piecewise-linear table look-up, held constant outside ``xs`` (NaN x: the middle)."""
    return _interp_tables(x, xs, ys)[0]


@dataclass(frozen=True, slots=True)
class AirspeedLoopParams:
    """Throttle loop: throttle = trim + kp·e + ki·∫e, e = V_ref − V (m/s), clamped 0..1.

    Attributes
    ----------
    kp_per_m_s : float
        Proportional gain, throttle per m/s.
    ki_per_m : float
        Integral gain, throttle per m (per m/s·s).
    throttle_min, throttle_max : float
        Throttle limits, normalised.
    """

    kp_per_m_s: float = 0.05
    ki_per_m: float = 0.01
    throttle_min: float = 0.0
    throttle_max: float = 1.0

    def __post_init__(self) -> None:
        if not (self.kp_per_m_s >= 0.0 and self.ki_per_m >= 0.0):
            raise ValueError("AirspeedLoopParams gains must be >= 0")
        if not (0.0 <= self.throttle_min < self.throttle_max <= 1.0):
            raise ValueError("AirspeedLoopParams needs 0 <= throttle_min < throttle_max <= 1")


#: Airspeeds of the load-factor loop's schedule, m/s (the cruise range of section 6.3).
NZ_SCHEDULE_TAS_M_S = (30.0, 35.0, 40.0)


@dataclass(frozen=True, slots=True)
class NzLoopParams:
    """Load-factor tracking (``InnerLoopParams.pitch_mode = "nz"``; design in
    ``docs/inner_loops.md``), 50 Hz, for the laws that give a required load factor
    (``GuidanceCommand.nz_ref_g``: (5.5), (7.5))::

        n_cmd = n_0 + k_c (n_law − n_0),         n_0 = cos γ / cos φ_ref
        q_ref = (g/V)(n_cmd − cos θ cos φ) + k_p e + k_i ∫e dt,   e = n_cmd − n_z
        δe    = δe_trim + K_δe(V)(n_cmd − 1) − k_q (q_ref − q)

    n_z is the navigation's load factor along −z body (IMU accelerometer), q the AHRS pitch
    rate. The first term of q_ref is the body pitch rate of a steady pull-up or level turn
    at n_cmd; K_δe(V) is the elevator per g of the lift/moment balance of a steady pull-up on
    the linear model (``harness.fcc.loop_analysis.elevator_per_g``); the integrator trims what
    the feed-forward misses. Positive elevator pitches nose down, so K_δe < 0 and the damper
    subtracts.

    ``command_gain`` k_c scales the law's demand about the weight-balancing load factor n_0:
    1 flies the law's load factor as it asks; below 1 it lowers the guidance loop's crossover
    (the analysis in ``docs/inner_loops.md``: the gains of section 7.5.1 put the vertical
    channel's crossover near 7.5 rad/s, which the servo, the delays, the 10 Hz hold and this
    loop cannot carry).

    Attributes
    ----------
    schedule_tas_m_s : tuple of float
        Airspeeds of the tables, m/s, increasing.
    elevator_per_g_rad : tuple of float
        K_δe per schedule point, rad of elevator per g of load factor above 1.
    pitch_rate_gain_rad_per_rad_s : float
        k_q, rad of elevator per rad/s of pitch-rate error.
    nz_kp_rad_s_per_g : float
        k_p, rad/s of pitch-rate reference per g of load-factor error.
    nz_ki_rad_s_per_g_s : float
        k_i, rad/s of pitch-rate reference per (g · s).
    integral_limit_rad_s : float
        Clamp of the integrator's pitch-rate reference, rad/s.
    command_gain : float
        k_c, 0 < k_c ≤ 1.
    nz_min_g, nz_max_g : float
        Limits of n_cmd, g (the 2 g structural limit of section 7.3.1).
    """

    schedule_tas_m_s: tuple[float, ...] = NZ_SCHEDULE_TAS_M_S
    elevator_per_g_rad: tuple[float, ...] = (-0.0634, -0.0466, -0.0357)
    pitch_rate_gain_rad_per_rad_s: float = 0.08
    nz_kp_rad_s_per_g: float = 0.1
    nz_ki_rad_s_per_g_s: float = 2.0
    integral_limit_rad_s: float = 0.5
    command_gain: float = 1.0
    nz_min_g: float = 0.0
    nz_max_g: float = 2.0

    def __post_init__(self) -> None:
        v = self.schedule_tas_m_s
        if not (len(v) >= 1 and all(math.isfinite(x) and x > 0 for x in v)
                and all(a < b for a, b in zip(v, v[1:]))):
            raise ValueError("NzLoopParams.schedule_tas_m_s must be increasing airspeeds > 0")
        g = self.elevator_per_g_rad
        if isinstance(g, (int, float)):
            object.__setattr__(self, "elevator_per_g_rad", (float(g),) * len(v))
            g = self.elevator_per_g_rad
        if len(g) != len(v) or not all(math.isfinite(x) for x in g):
            raise ValueError(f"NzLoopParams.elevator_per_g_rad must have one finite value per "
                             f"schedule airspeed ({len(v)}), got {g!r}")
        for name in ("pitch_rate_gain_rad_per_rad_s", "nz_kp_rad_s_per_g",
                     "nz_ki_rad_s_per_g_s", "integral_limit_rad_s"):
            x = getattr(self, name)
            if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= 0.0):
                raise ValueError(f"NzLoopParams.{name} must be a finite number >= 0, got {x!r}")
        if not (isinstance(self.command_gain, (int, float)) and 0.0 < self.command_gain <= 1.0):
            raise ValueError(f"NzLoopParams.command_gain must be within (0, 1], "
                             f"got {self.command_gain!r}")
        # two checks, so that the error names the field at fault (-1 <= min < 1 < max <= 4)
        if not (isinstance(self.nz_min_g, (int, float)) and -1.0 <= self.nz_min_g < 1.0):
            raise ValueError(f"NzLoopParams.nz_min_g must be within [-1, 1) g (below level "
                             f"flight's 1 g), got {self.nz_min_g!r}")
        if not (isinstance(self.nz_max_g, (int, float)) and 1.0 < self.nz_max_g <= 4.0):
            raise ValueError(f"NzLoopParams.nz_max_g must be within (1, 4] g (above level "
                             f"flight's 1 g), got {self.nz_max_g!r}")


#: Largest |θ_ref| limit accepted, rad: 60° is past any attitude this airframe can hold in
#: trimmed flight (α_max 20° + the trim's |γ| ≤ 15°) with room for aerobatic references.
THETA_REF_LIMIT_RAD = 60.0 * DEG2RAD


@dataclass(frozen=True, slots=True)
class InnerLoopParams:
    """All inner-loop parameters and command limits.

    Attributes
    ----------
    roll, pitch : AttitudeLoopParams
        Default: :func:`retuned_roll_loop` and :func:`retuned_pitch_loop` (the thesis's
        are :func:`thesis_roll_loop` and :func:`thesis_pitch_loop`).
    altitude : AltitudeLoopParams
    yaw : YawLoopParams
    airspeed : AirspeedLoopParams
    pitch_mode : {"theta", "nz"}
        ``"theta"`` (default): the law's θ_ref through the pitch-attitude loop (the thesis's
        setting, section 7.5: θ_ref = α_req + γ). ``"nz"``: when the law gives a load factor
        (``nz_ref_g``), the load-factor loop :attr:`nz` flies it; otherwise (and before
        guidance engages) the pitch-attitude loop.
    nz : NzLoopParams
    phi_ref_max_rad : float
        Roll-reference limit, rad (35° in the thesis, section 6.3).
    theta_ref_min_rad, theta_ref_max_rad : float
        Pitch-reference limits, rad (with ``theta_ref_limits = "fixed"``; −15° / +20°, the
        harness's setting before issue 10).
    theta_ref_limits : {"fixed", "envelope"}
        ``"fixed"`` (default): the two fields above. ``"envelope"``: the harness replaces
        them, and the vertical law's own ``theta_min_rad`` / ``theta_max_rad`` unless the
        scenario sets those, by γmin + α(n_min) and γmax + α(n_max) of section 7.3.1 on the
        airframe's lift curve (:func:`harness.config.scenario.theta_ref_limits_rad`,
        :func:`guidance.design.longitudinal.theta_ref_limits`; docs/inner_loops.md).
    aileron_limit_rad, elevator_limit_rad, rudder_limit_rad : float
        Command limits, rad (the YAK-54 model's surface stops are ±25°).
    """

    roll: AttitudeLoopParams = field(default_factory=retuned_roll_loop)
    pitch: AttitudeLoopParams = field(default_factory=retuned_pitch_loop)
    altitude: AltitudeLoopParams = field(default_factory=AltitudeLoopParams)
    yaw: YawLoopParams = field(default_factory=YawLoopParams)
    airspeed: AirspeedLoopParams = field(default_factory=AirspeedLoopParams)
    pitch_mode: Literal["theta", "nz"] = "theta"
    nz: NzLoopParams = field(default_factory=NzLoopParams)
    phi_ref_max_rad: float = 35.0 * DEG2RAD
    theta_ref_min_rad: float = -15.0 * DEG2RAD
    theta_ref_max_rad: float = 20.0 * DEG2RAD
    theta_ref_limits: Literal["fixed", "envelope"] = "fixed"
    aileron_limit_rad: float = 25.0 * DEG2RAD
    elevator_limit_rad: float = 25.0 * DEG2RAD
    rudder_limit_rad: float = 25.0 * DEG2RAD

    def __post_init__(self) -> None:
        # a bank limit at or past 90 deg, or a surface command limit past 90 deg, limits
        # nothing a surface or a turn can do (the YAK-54's stops are at 25 deg)
        for name, closed in (("phi_ref_max_rad", False), ("aileron_limit_rad", True),
                             ("elevator_limit_rad", True), ("rudder_limit_rad", True)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 < v
                    and (v <= math.pi / 2 if closed else v < math.pi / 2)):
                raise ValueError(f"InnerLoopParams.{name} must be an angle within "
                                 f"(0, 90{']' if closed else ')'} deg, got {v * RAD2DEG:.6g} deg")
        for name, lo, hi in (("theta_ref_min_rad", -THETA_REF_LIMIT_RAD, 0.0),
                             ("theta_ref_max_rad", 0.0, THETA_REF_LIMIT_RAD)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and lo <= v <= hi):
                raise ValueError(f"InnerLoopParams.{name} must be within [{lo * RAD2DEG:g}, "
                                 f"{hi * RAD2DEG:g}] deg, got {v * RAD2DEG:.6g} deg")
        if not (self.theta_ref_min_rad < self.theta_ref_max_rad):
            raise ValueError("InnerLoopParams: theta_ref_min_rad must be < theta_ref_max_rad")
        if self.theta_ref_limits not in ("fixed", "envelope"):
            raise ValueError(f"InnerLoopParams.theta_ref_limits must be 'fixed' or 'envelope', "
                             f"got {self.theta_ref_limits!r}")
        if self.pitch_mode not in ("theta", "nz"):
            raise ValueError(f"InnerLoopParams.pitch_mode must be 'theta' or 'nz', "
                             f"got {self.pitch_mode!r}")


class TrimPoint(Protocol):
    """What the autopilot reads of a trim result (``harness.jsbsim.airframe.TrimResult``)."""

    aileron_rad: float
    elevator_rad: float
    rudder_rad: float
    throttle_norm: float
    theta_rad: float
    alt_msl_m: float


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


class Autopilot:
    """Roll, pitch, yaw, altitude and airspeed loops around a trim point.

    Parameters
    ----------
    params : InnerLoopParams
        Gains, transfer functions and limits.
    trim : TrimPoint
        Trim surfaces (rad, JSBSim sign), throttle (0..1), pitch angle (rad) and altitude MSL
        (m) at hand-over.
    inner_dt_s : float
        Step of :meth:`update_inner`, s (50 Hz per Table 7).
    outer_dt_s : float
        Step of :meth:`update_outer`, s (10 Hz per Table 7).
    """

    def __init__(self, params: InnerLoopParams, trim: TrimPoint, inner_dt_s: float = 0.02,
                 outer_dt_s: float = 0.1) -> None:
        if not isinstance(params, InnerLoopParams):
            raise ValueError(f"Autopilot needs InnerLoopParams, got {type(params).__name__}")
        for name in ("inner_dt_s", "outer_dt_s"):
            v = locals()[name]
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f"Autopilot.{name} must be > 0 s, got {v!r}")
        self.params = params
        self.inner_dt_s = float(inner_dt_s)
        self.outer_dt_s = float(outer_dt_s)
        self.trim_aileron_rad = float(trim.aileron_rad)
        self.trim_elevator_rad = float(trim.elevator_rad)
        self.trim_rudder_rad = float(trim.rudder_rad)
        self.trim_throttle = float(trim.throttle_norm)
        self.trim_theta_rad = float(trim.theta_rad)
        self.trim_alt_m = float(trim.alt_msl_m)

        d = DiscreteFilter.from_continuous
        p = params
        self._phi_filter = d(p.roll.filter, inner_dt_s)
        self._phi_lead = d(p.roll.lead, inner_dt_s)
        self._phi_lag = d(p.roll.lag, inner_dt_s)
        self._phi_ref_gain = p.roll.reference_gain_value
        self._theta_filter = d(p.pitch.filter, inner_dt_s)
        self._theta_lead = d(p.pitch.lead, inner_dt_s)
        self._theta_lag = d(p.pitch.lag, inner_dt_s)
        self._theta_ref_gain = p.pitch.reference_gain_value
        self._alt_filter = d(p.altitude.filter, outer_dt_s)
        self._alt_lag = d(p.altitude.lag, outer_dt_s)
        tau = p.yaw.washout_time_constant_s
        self._washout = d(ContinuousTF((tau, 0.0), (tau, 1.0)), inner_dt_s)
        self._yaw_mode = p.yaw.mode
        self._nz_mode = p.pitch_mode == "nz"
        self.nz_cmd_g = math.nan             # load factor flown by the n_z loop, g (NaN: θ loop)
        self._nz_integral_rad_s = 0.0
        self._ay_integral_rad = 0.0          # rudder from the a_y integrator, rad
        self._airspeed_integral = 0.0
        self._alt_loop_active = False
        self._consts = (p.phi_ref_max_rad, p.aileron_limit_rad, p.elevator_limit_rad,
                        p.rudder_limit_rad, p.roll.surface_sign, p.pitch.surface_sign,
                        p.yaw.aileron_to_rudder)
        self.theta_ref_rad = self.trim_theta_rad
        self.last_command = SurfaceCommand(self.trim_aileron_rad, self.trim_elevator_rad,
                                           self.trim_rudder_rad, self.trim_throttle)
        self.reset(phi_rad=0.0, theta_rad=self.trim_theta_rad)

    def reset(self, phi_rad: float, theta_rad: float) -> None:
        """Steady state at the given attitude with zero error (outputs equal trim)."""
        # Measured paths carry the attitude; the lag inputs (errors) are zero.
        self._phi_lead.reset(self._phi_filter.reset(phi_rad))
        self._phi_lag.reset(0.0)
        self._theta_lead.reset(self._theta_filter.reset(theta_rad))
        self._theta_lag.reset(0.0)
        self._alt_filter.reset(0.0)
        self._alt_lag.reset(0.0)
        self._washout.reset(0.0)
        self._ay_integral_rad = 0.0
        self._airspeed_integral = 0.0
        self._nz_integral_rad_s = 0.0
        self.nz_cmd_g = math.nan
        self.theta_ref_rad = theta_rad

    # -- outer (10 Hz) ------------------------------------------------------------------
    def update_outer(self, ref: AutopilotReference, nav: NavState) -> float:
        """Pitch reference θ_ref, rad, for the next inner steps.

        The given ``ref.theta_ref_rad`` (limited) when it is not NaN; otherwise the altitude
        loop of Appendix B on ``ref.alt_ref_m`` (the trim altitude when that is NaN too). A
        NaN measured altitude holds the previous θ_ref.

        With ``pitch_mode = "nz"`` a finite ``ref.nz_ref_g`` sets the load factor the inner
        steps fly (:attr:`nz_cmd_g`, after the command gain and limits); NaN returns to the
        pitch-attitude loop.
        """
        p = self.params
        if self._nz_mode:
            self.nz_cmd_g = self._nz_command(ref, nav)
        if not math.isnan(ref.theta_ref_rad):
            theta_ref = ref.theta_ref_rad
            self._alt_loop_active = False
        else:
            alt_ref = self.trim_alt_m if math.isnan(ref.alt_ref_m) else ref.alt_ref_m
            err = (alt_ref - nav.alt_msl_m) * p.altitude.rad_per_m
            if not math.isfinite(err):
                return self.theta_ref_rad
            if not self._alt_loop_active:
                # Bumpless entry: filter steady at the present error, lag holding the
                # present θ_ref (the next step then returns exactly that).
                f0 = self._alt_filter.reset(err)
                self._alt_lag.set_output(f0, self.theta_ref_rad - self.trim_theta_rad)
                self._alt_loop_active = True
            theta_ref = self.trim_theta_rad + self._alt_lag.step(self._alt_filter.step(err))
        self.theta_ref_rad = _clip(theta_ref, p.theta_ref_min_rad, p.theta_ref_max_rad)
        return self.theta_ref_rad

    def _nz_command(self, ref: AutopilotReference, nav: NavState) -> float:
        """n_cmd = n_0 + k_c (n_law − n_0), n_0 = cos γ / cos φ_ref, limited; NaN if none."""
        n_law = ref.nz_ref_g
        if not math.isfinite(n_law):
            if math.isfinite(self.nz_cmd_g):           # back to the θ loop: start it level
                self._theta_lag.reset(0.0)
            return math.nan
        z = self.params.nz
        if z.command_gain != 1.0:
            gamma = nav.gamma_rad if math.isfinite(nav.gamma_rad) else 0.0
            n0 = math.cos(gamma) / math.cos(ref.phi_ref_rad)
            n_law = n0 + z.command_gain * (n_law - n0)
        return _clip(n_law, z.nz_min_g, z.nz_max_g)

    def _elevator_nz(self, nav: NavState, phi: float, theta: float) -> float:
        """Elevator of the load-factor loop, rad (:class:`NzLoopParams`), or NaN when the
        measured load factor or pitch rate is missing."""
        n_cmd, nz, q = self.nz_cmd_g, nav.nz_g, nav.q_rad_s
        if not (math.isfinite(nz) and math.isfinite(q)):
            return math.nan
        z = self.params.nz
        tas = nav.tas_m_s
        v = tas if math.isfinite(tas) and tas > 1.0 else z.schedule_tas_m_s[
            len(z.schedule_tas_m_s) // 2]
        err = n_cmd - nz
        q_ff = G0_M_S2 / v * (n_cmd - math.cos(theta) * math.cos(phi))
        trial = _clip(self._nz_integral_rad_s + z.nz_ki_rad_s_per_g_s * err * self.inner_dt_s,
                      -z.integral_limit_rad_s, z.integral_limit_rad_s)
        q_ref = q_ff + z.nz_kp_rad_s_per_g * err + trial
        de = (self.trim_elevator_rad
              + _interp(tas, z.schedule_tas_m_s, z.elevator_per_g_rad) * (n_cmd - 1.0)
              - z.pitch_rate_gain_rad_per_rad_s * (q_ref - q))
        lim = self.params.elevator_limit_rad
        # conditional integration: hold the integrator while the elevator is on its stop
        # and the error would drive it further (more pull: more negative elevator)
        if not ((de < -lim and err > 0.0) or (de > lim and err < 0.0)):
            self._nz_integral_rad_s = trial
        return de

    # -- inner (50 Hz) ------------------------------------------------------------------
    def update_inner(self, ref: AutopilotReference, nav: NavState) -> SurfaceCommand:
        """Surface and throttle commands from the references and the navigation state.

        θ_ref is the latest :meth:`update_outer` output. If the attitude, rates or (with the
        airspeed loop) airspeed are NaN, the previous command is held and no state advances.
        """
        phi, theta, r = nav.phi_rad, nav.theta_rad, nav.r_rad_s
        if not (math.isfinite(phi) and math.isfinite(theta) and math.isfinite(r)):
            return self.last_command
        # limits, signs and gains unpacked once in __init__ (same values as self.params)
        phi_max, ail_max, elev_max, rud_max, roll_sign, pitch_sign, k_ari = self._consts
        x = ref.phi_ref_rad
        phi_ref = -phi_max if x < -phi_max else phi_max if x > phi_max else x

        # Roll: e = K_m(0) φ_ref − Klead(Filter(φ)); δa = δa_trim + sign·Klag(e).
        phi_m = self._phi_lead.step(self._phi_filter.step(phi))
        da = self.trim_aileron_rad + roll_sign * self._phi_lag.step(
            self._phi_ref_gain * phi_ref - phi_m)
        da = -ail_max if da < -ail_max else ail_max if da > ail_max else da

        # Pitch: e = K_m(0) (θ_ref) − Klead(Filter(θ)); δe = δe_trim + sign·Klag(e).
        theta_m = self._theta_lead.step(self._theta_filter.step(theta))
        de = math.nan
        if self._nz_mode and self.nz_cmd_g == self.nz_cmd_g:
            # load-factor loop (NzLoopParams); the θ loop's measured path keeps running
            de = self._elevator_nz(nav, phi, theta)
        if de != de:
            de = self.trim_elevator_rad + pitch_sign * self._theta_lag.step(
                self._theta_ref_gain * self.theta_ref_rad - theta_m)
        de = -elev_max if de < -elev_max else elev_max if de > elev_max else de

        # Yaw: positive rudder yaws nose left here, so +k·r opposes the yaw rate.
        dr = self._rudder(phi_ref, r, da, nav, k_ari, rud_max)

        # Throttle: fixed, or PI on airspeed with a clamped (conditional) integrator.
        if not math.isnan(ref.throttle_fixed):
            thr = _clip(ref.throttle_fixed, 0.0, 1.0)
        elif not math.isnan(ref.tas_ref_m_s) and math.isfinite(nav.tas_m_s):
            a = self.params.airspeed
            err = ref.tas_ref_m_s - nav.tas_m_s
            trial = self._airspeed_integral + err * self.inner_dt_s
            raw = self.trim_throttle + a.kp_per_m_s * err + a.ki_per_m * trial
            winding_up = (raw > a.throttle_max and err > 0.0) or (raw < a.throttle_min and err < 0.0)
            if not winding_up:
                self._airspeed_integral = trial
            thr = _clip(self.trim_throttle + a.kp_per_m_s * err
                        + a.ki_per_m * self._airspeed_integral, a.throttle_min, a.throttle_max)
        else:
            thr = self.last_command.throttle_norm
        self.last_command = SurfaceCommand(da, de, dr, thr)
        return self.last_command

    def _rudder(self, phi_ref: float, r: float, da: float, nav: NavState, k_ari: float,
                rud_max: float) -> float:
        """Rudder command, rad (:class:`YawLoopParams`)."""
        mode = self._yaw_mode
        if mode == "off":
            return self.trim_rudder_rad
        washed = self._washout.step(r)
        ari = k_ari * (da - self.trim_aileron_rad)
        if mode == "damper":
            dr = self.trim_rudder_rad + self.params.yaw.gains(nav.tas_m_s)[0] * washed + ari
        else:
            tas = nav.tas_m_s
            k_r_v, k_ff, k_ay = self.params.yaw.gains(tas)
            v = tas if math.isfinite(tas) and tas > 1.0 else self.params.yaw.schedule_tas_m_s[
                len(self.params.yaw.schedule_tas_m_s) // 2]
            r_turn = G0_M_S2 * math.sin(phi_ref) / v
            ay = nav.ay_m_s2
            if math.isfinite(ay):
                # Slow a_y integrator: a_y responds to rudder first with the fin's own side
                # force (same sign) and then, through β, the other way (a non-minimum-phase
                # zero); the integrator acts on the second, steady part. Clamped.
                lim = self.params.yaw.ay_integral_limit_rad
                self._ay_integral_rad = _clip(self._ay_integral_rad + k_ay * ay * self.inner_dt_s,
                                              -lim, lim)
            dr = self.trim_rudder_rad + k_ff * r_turn + k_r_v * washed + self._ay_integral_rad + ari
        return -rud_max if dr < -rud_max else rud_max if dr > rud_max else dr
