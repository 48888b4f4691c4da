"""IMU accelerometer: body-axis specific force at the CG, 100 Hz.

The thesis's AHRS (Appendix A, Table 6) is a MEMS unit whose packet carries attitude, rates
and velocity; its accelerometers are inside it but their output is not in the packet. This
sensor is that triad read out at the packet rate, for the inner loops that need it (turn
coordination to a_y = 0, the load-factor loop). Truth is JSBSim's specific force
(:meth:`harness.jsbsim.adapter.JSBSimIO.specific_force_body_m_s2`), body x forward, y right,
z down: level flight reads az ≈ −g.

Defaults and their source
-------------------------
* rate 100 Hz, latency 10 ms: the AHRS packet of Table 6 (one packet every 10 ms), as the
  AHRS sensor;
* noise 0.02 m/s² (1σ, ≈ 2 mg): engineering value for a MEMS accelerometer of that class
  (≈ 200–300 µg/√Hz over a ≈ 50 Hz output bandwidth);
* resolution 16 g / 65536 ≈ 0.0024 m/s²: a 2-byte field over ±8 g full scale, the field size
  Table 6 uses for the AHRS's other quantities;
* bias 0 (calibrated on the ground); a residual bias is set per axis (``bias_m_s2``) or
  stepped (``BiasStep``);
* faults: ``outages_s`` windows deliver an invalid sample (NaN), the same random numbers
  drawn as without them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from guidance.units import G0_M_S2
from harness.fcc.sensors.base import (Sensor, check_errors, check_nonneg, check_rate,
                                      check_triple, check_windows, in_windows, quantise)
from harness.messages import AccelSample

#: 2-byte field over ±8 g (see module docstring).
_ACCEL_QUANTUM_M_S2 = 16.0 * G0_M_S2 / 65536.0


@dataclass(frozen=True, slots=True)
class AccelerometerParams:
    """IMU accelerometer triad (module docstring gives each default's source).

    Attributes
    ----------
    rate_hz : float
        Output rate, Hz (100, the AHRS packet rate of Table 6).
    noise_std_m_s2 : float
        White noise on each axis, m/s² (1σ). Default 0.02 (engineering value).
    bias_m_s2 : tuple of 3 float
        Constant bias on (ax, ay, az), m/s².
    quantum_m_s2 : float
        Output resolution, m/s²; 0 disables. Default 16 g / 65536.
    latency_s : float
        Delivery delay, s. Default 0.01 (one packet period).
    outages_s : tuple of (start_s, end_s)
        Windows in which the sample is invalid (NaN).
    """

    rate_hz: float = 100.0
    noise_std_m_s2: float = 0.02
    bias_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quantum_m_s2: float = _ACCEL_QUANTUM_M_S2
    latency_s: float = 0.01
    outages_s: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        check_rate("AccelerometerParams", self.rate_hz)
        for name in ("noise_std_m_s2", "quantum_m_s2", "latency_s"):
            check_nonneg("AccelerometerParams", name, getattr(self, name))
        check_triple("AccelerometerParams", "bias_m_s2", self.bias_m_s2)
        check_errors("AccelerometerParams", self,
                     ("noise_std_m_s2", "quantum_m_s2", "bias_m_s2", "latency_s"))
        check_windows("AccelerometerParams", "outages_s", self.outages_s)


class Accelerometer(Sensor):
    """Body specific force: truth + bias + white noise, quantised; NaN in an outage."""

    name = "accel"
    params_type = AccelerometerParams
    noise_width = 3
    bias_fields = ("ax_m_s2", "ay_m_s2", "az_m_s2")
    columns = (("accel_sample_t_s", "f8"), ("accel_ax_m_s2", "f8"), ("accel_ay_m_s2", "f8"),
               ("accel_az_m_s2", "f8"))

    def noise_on(self) -> bool:
        return self.params.noise_std_m_s2 > 0.0

    def setup(self) -> None:
        self._next_row = self.noise.next_row

    def measure(self, truth) -> tuple:
        return (truth.t_s, truth.ax_m_s2, truth.ay_m_s2, truth.az_m_s2, self._next_row())

    def sample_fields(self, t_s: float, ax_m_s2: float, ay_m_s2: float, az_m_s2: float) -> None:
        """:meth:`sample` from just the truth the accelerometer measures (the 100 Hz hot path).

        Parameters
        ----------
        t_s : float
            Sampling instant, s.
        ax_m_s2, ay_m_s2, az_m_s2 : float
            True body specific force, m/s² (x forward, y right, z down).
        """
        self.queue.append((t_s + self.latency_s, (t_s, ax_m_s2, ay_m_s2, az_m_s2,
                                                  self._next_row())))

    def deliver(self, item: tuple) -> AccelSample:
        """The sample of a queued (truth, noise row) item. Built only when read, as the
        AHRS packet (at 100 Hz sampling and 50 Hz reading half are never read): a sample
        depends only on its own truth, noise row and time, so the values are the same."""
        t, ax_t, ay_t, az_t, n = item
        p = self.params
        b = p.bias_m_s2
        if self.stepped:
            b = tuple(self.bias(f, b[i], t) for i, f in enumerate(self.bias_fields))
        if p.outages_s and in_windows(p.outages_s, t):
            return AccelSample(t, math.nan, math.nan, math.nan, False)
        q, s = p.quantum_m_s2, p.noise_std_m_s2
        return AccelSample(t, quantise(ax_t + b[0] + s * n[0], q),
                           quantise(ay_t + b[1] + s * n[1], q),
                           quantise(az_t + b[2] + s * n[2], q), True)

    def telemetry(self, sample) -> tuple | None:
        if not sample.valid:
            return None
        return (sample.t_s, sample.ax_m_s2, sample.ay_m_s2, sample.az_m_s2)

    @classmethod
    def ideal_sample(cls, truth) -> dict:
        return dict(t_s=truth.t_s, ax_m_s2=truth.ax_m_s2, ay_m_s2=truth.ay_m_s2,
                    az_m_s2=truth.az_m_s2, valid=True)
