"""RC-ALTPro3 barometric altimeter: MSL altitude and rate of climb at 10 Hz (Appendix A).

The 0.1 m / 0.1 m/s resolution is read off the sample sentence
``$RCALT,+00531,+023,490,+0351,+04907`` (53.1 m, 2.3 m/s, 490.7 m); the noise levels and the
latency are engineering values (the thesis gives none).
"""
from __future__ import annotations

from dataclasses import dataclass

from harness.fcc.sensors.base import (Sensor, check_errors, check_finite, check_nonneg,
                                      check_rate, quantise)
from harness.messages import AltimeterSample


@dataclass(frozen=True, slots=True)
class AltimeterParams:
    """RC-ALTPro3 barometric altimeter (Appendix A, "Sensors Block"; section 6.4).

    Attributes
    ----------
    rate_hz : float
        10 Hz per Appendix A ("The alt-pro3 outputs data at 10 Hz").
    noise_std_m : float
        White altitude noise, m (1σ). Default 0.3 m (engineering value).
    bias_m : float
        Altitude bias, m (e.g. a wrong pressure setting).
    quantum_m : float
        Altitude resolution; 0.1 m from the sample sentence (``+04907`` = 490.7 m).
    climb_rate_noise_std_m_s : float
        White rate-of-climb noise, m/s (1σ). Default 0.2 m/s (engineering value).
    climb_rate_bias_m_s : float
        Rate-of-climb bias, m/s.
    climb_rate_quantum_m_s : float
        Rate-of-climb resolution; 0.1 m/s from the sample sentence (``+023`` = 2.3 m/s).
    latency_s : float
        Delivery delay, s. Default 0.05 s (engineering value: half an output period).
    """

    rate_hz: float = 10.0
    noise_std_m: float = 0.3
    bias_m: float = 0.0
    quantum_m: float = 0.1
    climb_rate_noise_std_m_s: float = 0.2
    climb_rate_bias_m_s: float = 0.0
    climb_rate_quantum_m_s: float = 0.1
    latency_s: float = 0.05

    def __post_init__(self) -> None:
        check_rate("AltimeterParams", self.rate_hz)
        for name in ("noise_std_m", "quantum_m", "climb_rate_noise_std_m_s",
                     "climb_rate_quantum_m_s", "latency_s"):
            check_nonneg("AltimeterParams", name, getattr(self, name))
        for name in ("bias_m", "climb_rate_bias_m_s"):
            check_finite("AltimeterParams", name, getattr(self, name))
        check_errors("AltimeterParams", self, (
            "noise_std_m", "quantum_m", "bias_m", "climb_rate_noise_std_m_s",
            "climb_rate_quantum_m_s", "climb_rate_bias_m_s", "latency_s"))


class Altimeter(Sensor):
    """Barometric altitude and rate of climb: truth + bias + white noise, quantised."""

    name = "altimeter"
    params_type = AltimeterParams
    noise_width = 2                     # altitude, rate of climb
    bias_fields = ("alt_msl_m", "climb_rate_m_s")

    def noise_on(self) -> bool:
        h = self.params
        return h.noise_std_m > 0.0 or h.climb_rate_noise_std_m_s > 0.0

    def measure(self, truth) -> AltimeterSample:
        p = self.params
        t = truth.t_s
        n = self.noise.next_row()
        bias, roc_bias = p.bias_m, p.climb_rate_bias_m_s
        if self.stepped:
            bias = self.bias("alt_msl_m", bias, t)
            roc_bias = self.bias("climb_rate_m_s", roc_bias, t)
        alt = truth.alt_msl_m + bias + p.noise_std_m * n[0]
        roc = truth.climb_rate_m_s + roc_bias + p.climb_rate_noise_std_m_s * n[1]
        return AltimeterSample(t, quantise(alt, p.quantum_m),
                               quantise(roc, p.climb_rate_quantum_m_s))

    @classmethod
    def ideal_sample(cls, truth) -> dict:
        return dict(t_s=truth.t_s, alt_msl_m=truth.alt_msl_m,
                    climb_rate_m_s=truth.climb_rate_m_s)
