"""Pitot-static true airspeed (not specified in the thesis: the circle flights used an
open-loop throttle; the navigator needs it to dead-reckon through a GPS outage). Engineering
defaults throughout.
"""
from __future__ import annotations

from dataclasses import dataclass

from harness.fcc.sensors.base import (Sensor, check_errors, check_finite, check_nonneg,
                                      check_rate, quantise)
from harness.messages import AirspeedSample


@dataclass(frozen=True, slots=True)
class AirspeedParams:
    """Pitot-static true airspeed (not specified in the thesis; engineering defaults).

    Attributes
    ----------
    rate_hz : float
        Update rate, Hz. Default 50 Hz (read with the inner loops).
    noise_std_m_s : float
        White noise, m/s (1σ). Default 0.3 m/s.
    bias_m_s : float
        Bias, m/s.
    quantum_m_s : float
        Resolution, m/s; default 0.1 m/s.
    latency_s : float
        Delivery delay, s. Default 0.02 s.
    """

    rate_hz: float = 50.0
    noise_std_m_s: float = 0.3
    bias_m_s: float = 0.0
    quantum_m_s: float = 0.1
    latency_s: float = 0.02

    def __post_init__(self) -> None:
        check_rate("AirspeedParams", self.rate_hz)
        for name in ("noise_std_m_s", "quantum_m_s", "latency_s"):
            check_nonneg("AirspeedParams", name, getattr(self, name))
        check_finite("AirspeedParams", "bias_m_s", self.bias_m_s)
        check_errors("AirspeedParams", self,
                     ("noise_std_m_s", "quantum_m_s", "bias_m_s", "latency_s"))


class Airspeed(Sensor):
    """True airspeed: truth + bias + white noise, quantised."""

    name = "airspeed"
    params_type = AirspeedParams
    noise_width = 1
    bias_fields = ("tas_m_s",)

    def noise_on(self) -> bool:
        return self.params.noise_std_m_s > 0.0

    def measure(self, truth) -> AirspeedSample:
        p = self.params
        t = truth.t_s
        n = self.noise.next_row()[0]
        bias = p.bias_m_s
        if self.stepped:
            bias = self.bias("tas_m_s", bias, t)
        tas = truth.tas_m_s + bias + p.noise_std_m_s * n
        return AirspeedSample(t, quantise(tas, p.quantum_m_s))

    @classmethod
    def ideal_sample(cls, truth) -> dict:
        return dict(t_s=truth.t_s, tas_m_s=truth.tas_m_s)
