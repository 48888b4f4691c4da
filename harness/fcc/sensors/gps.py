"""GPS position fixes: latitude, longitude and altitude at 4 Hz (Appendix A Table 6).

Position error is a first-order Gauss-Markov process per axis (stationary standard deviation
``*_noise_std_m``, correlation time ``correlation_time_s``; 0 gives white noise), the usual
model of GPS error that wanders slowly rather than jumping fix to fix. Faults: outage windows
(no fix; the AHRS also loses its GPS-aided velocity, the section 7.5.3 disturbance) and
isolated dropouts (only that one fix is lost; the AHRS coasts through them).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from harness.fcc.sensors.base import (MAX_ERROR, MAX_LATENCY_S,
                                      Sensor, check_magnitude, check_nonneg,
                                      check_rate, check_triple, check_windows, in_windows,
                                      ned_offset_to_latlon, quantise)
from harness.messages import GpsFix

# Table 6: latitude/longitude in 4 bytes; 1e-7 degree per count (about 1.1 cm of latitude).
_LATLON_QUANTUM_DEG = 1e-7
#: Largest GPS noise standard deviation and bias per axis, m: 10 km is past any receiver's
#: error (1e300 m made latitudes of 1e294 deg, which the path manager then refused).
MAX_POSITION_ERROR_M = MAX_ERROR["m"]
# Table 6: altitude in 2 bytes; 0.1 m per count covers ±3276 m.
_GPS_ALT_QUANTUM_M = 0.1


@dataclass(frozen=True, slots=True)
class GpsParams:
    """GPS position fixes (Appendix A Table 6: latitude, longitude, altitude at 4 Hz).

    Attributes
    ----------
    rate_hz : float
        Update rate, Hz. 4 Hz per Table 6 and section 6.4.
    horizontal_noise_std_m : float
        1σ error per horizontal axis (north, east), m. Default 1.7 m: a 2 m CEP receiver
        (CEP = 1.1774 σ for a circular normal error).
    vertical_noise_std_m : float
        1σ vertical error, m. Default 3.4 m (twice horizontal, the usual VDOP/HDOP ratio).
    correlation_time_s : float
        Correlation time of the Gauss-Markov error, s; 0 makes it white. Default 60 s.
    bias_ned_m : tuple of 3 float
        Constant position bias (north, east, down), m.
    latency_s : float
        Delivery delay, s. Default 0.1 s (engineering value for a low-cost receiver).
    latlon_quantum_deg : float
        Latitude/longitude resolution, deg; default 1e-7 (4-byte field of Table 6).
    alt_quantum_m : float
        Altitude resolution, m; default 0.1 m (2-byte field of Table 6).
    outages_s : tuple of (start, end) pairs
        Windows [start, end) in s during which there is no fix (``GpsFix.valid`` False) and
        the AHRS loses its GPS-aided velocity (the section 7.5.3 disturbance).
    dropout_probability : float
        Probability that any one fix outside an outage is lost, 0..1.
    """

    rate_hz: float = 4.0
    horizontal_noise_std_m: float = 1.7
    vertical_noise_std_m: float = 3.4
    correlation_time_s: float = 60.0
    bias_ned_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    latency_s: float = 0.1
    latlon_quantum_deg: float = _LATLON_QUANTUM_DEG
    alt_quantum_m: float = _GPS_ALT_QUANTUM_M
    outages_s: tuple[tuple[float, float], ...] = ()
    dropout_probability: float = 0.0

    def __post_init__(self) -> None:
        check_rate("GpsParams", self.rate_hz)
        for name in ("horizontal_noise_std_m", "vertical_noise_std_m"):
            check_nonneg("GpsParams", name, getattr(self, name), at_most=MAX_POSITION_ERROR_M)
        for name in ("correlation_time_s", "latency_s", "latlon_quantum_deg", "alt_quantum_m"):
            check_nonneg("GpsParams", name, getattr(self, name))
        check_magnitude("GpsParams", "latency_s", self.latency_s, MAX_LATENCY_S)
        check_triple("GpsParams", "bias_ned_m", self.bias_ned_m)
        if not all(abs(b) <= MAX_POSITION_ERROR_M for b in self.bias_ned_m):
            raise ValueError(f"GpsParams.bias_ned_m must be within ±{MAX_POSITION_ERROR_M:g} m "
                             f"per axis, got {self.bias_ned_m!r}")
        check_windows("GpsParams", "outages_s", self.outages_s)
        p = self.dropout_probability
        if not (isinstance(p, (int, float)) and 0.0 <= p <= 1.0):
            raise ValueError(f"GpsParams.dropout_probability must be in [0, 1], got {p!r}")

    def in_outage(self, t_s: float) -> bool:
        """True if ``t_s`` lies in one of the outage windows [start, end)."""
        return in_windows(self.outages_s, t_s)


class Gps(Sensor):
    """GPS fixes. Each fix draws three normals (the Gauss-Markov driving noise, N, E, D) and
    one uniform (the dropout) from the sensor's stream, interleaved, whether or not the fix is
    lost (at 4 Hz not worth blocking); with no noise and no dropouts it draws nothing.

    Telemetry: ``gps_fix_t_s``, the time of the newest *valid* fix.
    """

    name = "gps"
    params_type = GpsParams
    noise_width = 0                     # draws from self.rng itself
    bias_fields = ("north_m", "east_m", "down_m")
    columns = (("gps_fix_t_s", "f8"),)

    def setup(self) -> None:
        g = self.params
        self._draws = self.noise_on()
        self._std = (g.horizontal_noise_std_m, g.horizontal_noise_std_m,
                     g.vertical_noise_std_m)
        self._a = (math.exp(-1.0 / (g.rate_hz * g.correlation_time_s))
                   if g.correlation_time_s > 0 else 0.0)
        self._error_ned_m: list[float] | None = None   # Gauss-Markov state, m

    def noise_on(self) -> bool:
        g = self.params
        return (g.horizontal_noise_std_m > 0.0 or g.vertical_noise_std_m > 0.0
                or g.dropout_probability > 0.0)

    def measure(self, truth) -> GpsFix:
        p = self.params
        t = truth.t_s
        if self._draws:
            rng = self.rng
            w = rng.standard_normal(3).tolist()
            u = rng.random()
        else:
            w, u = [0.0, 0.0, 0.0], 1.0
        std = self._std
        # First-order Gauss-Markov error, stationary std `std` (exact discretisation).
        gm = self._error_ned_m
        if gm is None:
            gm = [std[i] * w[i] for i in range(3)]
        else:
            a = self._a
            c = math.sqrt(1.0 - a * a)
            gm = [a * gm[i] + c * std[i] * w[i] for i in range(3)]
        self._error_ned_m = gm
        if (p.outages_s and in_windows(p.outages_s, t)) or u < p.dropout_probability:
            return GpsFix(t, math.nan, math.nan, math.nan, False)
        bias = p.bias_ned_m
        if self.stepped:
            b = self.bias_fields
            bias = tuple(self.bias(b[i], bias[i], t) for i in range(3))
        err = [gm[i] + bias[i] for i in range(3)]
        lat, lon = ned_offset_to_latlon(truth.lat_deg, truth.lon_deg, truth.alt_msl_m,
                                        err[0], err[1])
        return GpsFix(t, quantise(lat, p.latlon_quantum_deg),
                      quantise(lon, p.latlon_quantum_deg),
                      quantise(truth.alt_msl_m - err[2], p.alt_quantum_m), True)

    @classmethod
    def ideal_sample(cls, truth) -> dict:
        return dict(t_s=truth.t_s, lat_deg=truth.lat_deg, lon_deg=truth.lon_deg,
                    alt_msl_m=truth.alt_msl_m, valid=True)
