"""AHRS: attitude, body rates and GPS-aided NED velocity at 100 Hz (Appendix A Table 6).

A MEMS AHRS with an integrated GPS flew on the YAK-54 (section 6.4); it sends a 36-byte packet
every 10 ms. The packet field sizes of Table 6 (2 bytes for angles, rates and velocities) fix
the quantisation steps once a full-scale range is chosen. Noise levels and the latency are not
in the thesis: the defaults are documented engineering values for a low-cost MEMS AHRS of that
era (a few tenths of a degree of attitude noise).

The GPS-aided velocity is lost during a GPS outage window (``GpsParams.outages_s``): the
packet then flags it invalid (``AhrsSample.velocity_valid``) and carries NaN, and the
navigator dead-reckons without it. ``SensorParams.groundspeed_scale`` multiplies the measured
horizontal velocity (the +10 % ground-speed error of (6.17)/(6.20)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from guidance.units import DEG2RAD, wrap_pi
from harness.fcc.sensors.base import (Sensor, check_errors, check_nonneg, check_rate,
                                      check_triple, in_windows, quantise)
from harness.messages import AhrsSample

# Table 6: angles in 2 bytes. A signed 16-bit count over a full turn gives 2π/65536 rad.
_ANGLE_QUANTUM_RAD = 2.0 * math.pi / 65536.0
# Table 6: rates in 2 bytes; full scale ±300 °/s (a common MEMS gyro range) -> 600°/65536.
_RATE_QUANTUM_RAD_S = 600.0 * DEG2RAD / 65536.0
# Table 6: velocities in 2 bytes; 0.01 m/s per count covers ±327 m/s.
_VELOCITY_QUANTUM_M_S = 0.01


@dataclass(frozen=True, slots=True)
class AhrsParams:
    """AHRS model: attitude, body rates and GPS-aided NED velocity (Appendix A Table 6).

    Attributes
    ----------
    rate_hz : float
        Update rate, Hz. 100 Hz per Table 6 ("36 bytes packet sent every 10 msec").
    attitude_noise_std_rad : float
        White noise on roll and pitch, rad (1σ). Default 0.2° (engineering value).
    heading_noise_std_rad : float
        White noise on yaw (magnetic heading), rad (1σ). Default 0.5° (engineering value).
    rate_noise_std_rad_s : float
        White noise on p, q, r, rad/s (1σ). Default 0.1 °/s (engineering value).
    velocity_noise_std_m_s : float
        White noise on each NED velocity component, m/s (1σ). Default 0.1 m/s.
    attitude_bias_rad : tuple of 3 float
        Constant bias on (φ, θ, ψ), rad.
    rate_bias_rad_s : tuple of 3 float
        Constant bias on (p, q, r), rad/s.
    velocity_bias_m_s : tuple of 3 float
        Constant bias on (v_north, v_east, v_down), m/s.
    attitude_quantum_rad, rate_quantum_rad_s, velocity_quantum_m_s : float
        Output resolution; 0 disables. Defaults from the 2-byte fields of Table 6:
        2π/65536 rad, 600°/s/65536 (±300 °/s range) and 0.01 m/s.
    latency_s : float
        Delay from the instant a packet describes to its delivery, s. Default 0.01 s (one
        packet period; engineering value).
    """

    rate_hz: float = 100.0
    attitude_noise_std_rad: float = 0.2 * DEG2RAD
    heading_noise_std_rad: float = 0.5 * DEG2RAD
    rate_noise_std_rad_s: float = 0.1 * DEG2RAD
    velocity_noise_std_m_s: float = 0.1
    attitude_bias_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate_bias_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity_bias_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    attitude_quantum_rad: float = _ANGLE_QUANTUM_RAD
    rate_quantum_rad_s: float = _RATE_QUANTUM_RAD_S
    velocity_quantum_m_s: float = _VELOCITY_QUANTUM_M_S
    latency_s: float = 0.01

    def __post_init__(self) -> None:
        check_rate("AhrsParams", self.rate_hz)
        for name in ("attitude_noise_std_rad", "heading_noise_std_rad", "rate_noise_std_rad_s",
                     "velocity_noise_std_m_s", "attitude_quantum_rad", "rate_quantum_rad_s",
                     "velocity_quantum_m_s", "latency_s"):
            check_nonneg("AhrsParams", name, getattr(self, name))
        for name in ("attitude_bias_rad", "rate_bias_rad_s", "velocity_bias_m_s"):
            check_triple("AhrsParams", name, getattr(self, name))
        check_errors("AhrsParams", self, (
            "attitude_noise_std_rad", "heading_noise_std_rad", "attitude_quantum_rad",
            "attitude_bias_rad", "rate_noise_std_rad_s", "rate_quantum_rad_s", "rate_bias_rad_s",
            "velocity_noise_std_m_s", "velocity_quantum_m_s", "velocity_bias_m_s", "latency_s"))


class Ahrs(Sensor):
    """The AHRS packet. Samples are queued as truth plus a noise row and turned into an
    :class:`~harness.messages.AhrsSample` only when read (at 100 Hz sampling and 50 Hz reading
    half the packets are never read); the result is the same either way, because a packet
    depends only on its own truth, noise and time.
    """

    name = "ahrs"
    params_type = AhrsParams
    #: noise row: φ, θ, ψ, p, q, r, vN, vE, vD
    noise_width = 9
    bias_fields = ("phi_rad", "theta_rad", "psi_rad", "p_rad_s", "q_rad_s", "r_rad_s",
                   "v_north_m_s", "v_east_m_s", "v_down_m_s")

    def noise_on(self) -> bool:
        a = self.params
        return any(x > 0.0 for x in (a.attitude_noise_std_rad, a.heading_noise_std_rad,
                                     a.rate_noise_std_rad_s, a.velocity_noise_std_m_s))

    def setup(self) -> None:
        run = self.run_params
        gps = run.get("gps") if run is not None else None
        self._outages = getattr(gps, "outages_s", ())
        self._gs = run.groundspeed_scale if run is not None else 1.0
        self._next_row = self.noise.next_row

    def measure(self, truth) -> tuple:
        return (truth.t_s, truth.phi_rad, truth.theta_rad, truth.psi_rad,
                truth.p_rad_s, truth.q_rad_s, truth.r_rad_s,
                truth.v_north_m_s, truth.v_east_m_s, truth.v_down_m_s, self._next_row())

    def sample_fields(self, t_s: float, phi_rad: float, theta_rad: float, psi_rad: float,
                      p_rad_s: float, q_rad_s: float, r_rad_s: float, v_north_m_s: float,
                      v_east_m_s: float, v_down_m_s: float) -> None:
        """:meth:`sample` from just the truth the AHRS measures (the 100 Hz hot path).

        Parameters
        ----------
        t_s : float
            Sampling instant, s.
        phi_rad, theta_rad, psi_rad : float
            True Euler angles, rad.
        p_rad_s, q_rad_s, r_rad_s : float
            True body rates, rad/s.
        v_north_m_s, v_east_m_s, v_down_m_s : float
            True inertial velocity, NED, m/s.
        """
        self.queue.append((t_s + self.latency_s, (
            t_s, phi_rad, theta_rad, psi_rad, p_rad_s, q_rad_s, r_rad_s,
            v_north_m_s, v_east_m_s, v_down_m_s, self._next_row())))

    def deliver(self, item: tuple) -> AhrsSample:
        t, phi_t, theta_t, psi_t, p_t, q_t, r_t, vn_t, ve_t, vd_t, n = item
        p = self.params
        att_b = p.attitude_bias_rad
        rate_b = p.rate_bias_rad_s
        vel_b = p.velocity_bias_m_s
        if self.stepped:
            b = self.bias_fields
            att_b = tuple(self.bias(b[i], att_b[i], t) for i in range(3))
            rate_b = tuple(self.bias(b[3 + i], rate_b[i], t) for i in range(3))
            vel_b = tuple(self.bias(b[6 + i], vel_b[i], t) for i in range(3))
        qa, qr, qv = p.attitude_quantum_rad, p.rate_quantum_rad_s, p.velocity_quantum_m_s
        sa, sr, sv = p.attitude_noise_std_rad, p.rate_noise_std_rad_s, p.velocity_noise_std_m_s
        phi = phi_t + att_b[0] + sa * n[0]
        theta = theta_t + att_b[1] + sa * n[1]
        psi = psi_t + att_b[2] + p.heading_noise_std_rad * n[2]
        velocity_valid = not (self._outages and in_windows(self._outages, t))
        p_m = p_t + rate_b[0] + sr * n[3]
        q_m = q_t + rate_b[1] + sr * n[4]
        r_m = r_t + rate_b[2] + sr * n[5]
        phi = wrap_pi(phi)
        psi = wrap_pi(psi)
        if velocity_valid:
            gs = self._gs
            vn = vn_t * gs + vel_b[0] + sv * n[6]
            ve = ve_t * gs + vel_b[1] + sv * n[7]
            vd = vd_t + vel_b[2] + sv * n[8]
        if qa > 0.0 and qr > 0.0 and qv > 0.0:
            # quantise() written out (the 100 Hz hot path): the same q·round(x/q), and
            # quantise() itself wherever a value is not finite (round raises there)
            try:
                out = (qa * round(phi / qa), qa * round(theta / qa),
                       wrap_pi(qa * round(psi / qa)), qr * round(p_m / qr),
                       qr * round(q_m / qr), qr * round(r_m / qr))
                if velocity_valid:
                    vel = (qv * round(vn / qv), qv * round(ve / qv), qv * round(vd / qv))
            except (ValueError, OverflowError):
                out = None
            if out is not None:
                if not velocity_valid:
                    vel = (math.nan, math.nan, math.nan)
                return AhrsSample(t, *out, *vel, velocity_valid)
        if velocity_valid:
            vn, ve, vd = quantise(vn, qv), quantise(ve, qv), quantise(vd, qv)
        else:
            vn = ve = vd = math.nan
        return AhrsSample(
            t,
            quantise(phi, qa),
            quantise(theta, qa),
            wrap_pi(quantise(psi, qa)),
            quantise(p_m, qr),
            quantise(q_m, qr),
            quantise(r_m, qr),
            vn, ve, vd, velocity_valid)

    @classmethod
    def ideal_sample(cls, truth) -> dict:
        return dict(t_s=truth.t_s, phi_rad=wrap_pi(truth.phi_rad), theta_rad=truth.theta_rad,
                    psi_rad=wrap_pi(truth.psi_rad), p_rad_s=truth.p_rad_s,
                    q_rad_s=truth.q_rad_s, r_rad_s=truth.r_rad_s,
                    v_north_m_s=truth.v_north_m_s, v_east_m_s=truth.v_east_m_s,
                    v_down_m_s=truth.v_down_m_s, velocity_valid=True)
