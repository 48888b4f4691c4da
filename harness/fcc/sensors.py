"""Sensor models of the flight control computer (thesis Appendix A, "Sensors Block").

Three units flew on the YAK-54 (section 6.4, Appendix A Table 6):

* a MEMS AHRS with an integrated GPS that sends attitude, body rates and NED velocity at
  100 Hz and latitude, longitude and altitude at 4 Hz (Table 6);
* an RC-ALTPro3 barometric altimeter with MSL altitude and rate of climb at 10 Hz;
* a pitot-static airspeed, which the thesis does not specify (the circle flights used an
  open-loop throttle) but which the navigator needs to dead-reckon through a GPS outage.

Every sample is truth plus bias plus noise, then quantised, and is delivered ``latency_s``
after the instant it describes. Rates, noise, bias, quantisation and latency are parameters
(frozen dataclasses); :meth:`SensorParams.ideal` gives a suite with no error at all.

Where the thesis gives a number it is used, and the docstring says so: the update rates
(Table 6, section 6.4) and the altimeter's 0.1 m / 0.1 m/s resolution, read off the sample
sentence ``$RCALT,+00531,+023,490,+0351,+04907`` (53.1 m, 2.3 m/s, 490.7 m). The packet field
sizes of Table 6 (2 bytes for angles, rates and velocities, 4 bytes for latitude/longitude)
fix the quantisation steps once a full-scale range is chosen. Noise levels and latencies are
not in the thesis; the defaults are documented engineering values for a low-cost MEMS
AHRS/GPS of that era (a 2 m CEP GPS, a few tenths of a degree of attitude noise).

The GPS-aided NED velocity of the AHRS is lost during a GPS outage window
(:attr:`GpsParams.outages_s`): the AHRS then flags it invalid (``AhrsSample.velocity_valid``)
and the navigator has to dead-reckon without it. Isolated GPS dropouts
(:attr:`GpsParams.dropout_probability`) only lose that one fix; the AHRS coasts through them.

Randomness: one :class:`numpy.random.SeedSequence` is split, in a fixed order, into one
generator per sensor. Each sample draws the same numbers whether or not it is in an outage or
dropout, so a fault changes only what it should and the rest of the noise stays identical.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, fields, replace

import numpy as np

from guidance.units import DEG2RAD, WGS84_A_M, WGS84_E2, wrap_pi
from harness.messages import AhrsSample, AirspeedSample, AltimeterSample, GpsFix, Truth

#: Sensor names, in the order in which the seed is split (do not reorder: it changes noise).
SENSOR_NAMES = ("ahrs", "gps", "altimeter", "airspeed")

#: Slack when comparing a delivery time with the clock: times are built from integer ticks,
#: so they agree to rounding error only.
TIME_EPS_S = 1e-9

# Table 6: angles in 2 bytes. A signed 16-bit count over a full turn gives 2π/65536 rad.
_ANGLE_QUANTUM_RAD = 2.0 * math.pi / 65536.0
# Table 6: rates in 2 bytes; full scale ±300 °/s (a common MEMS gyro range) -> 600°/65536.
_RATE_QUANTUM_RAD_S = 600.0 * DEG2RAD / 65536.0
# Table 6: velocities in 2 bytes; 0.01 m/s per count covers ±327 m/s.
_VELOCITY_QUANTUM_M_S = 0.01
# Table 6: latitude/longitude in 4 bytes; 1e-7 degree per count (about 1.1 cm of latitude).
_LATLON_QUANTUM_DEG = 1e-7
# Table 6: altitude in 2 bytes; 0.1 m per count covers ±3276 m.
_GPS_ALT_QUANTUM_M = 0.1


def _check_nonneg(owner: str, name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{owner}.{name} must be a finite number >= 0, got {value!r}")


def _check_rate(owner: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ValueError(f"{owner}.rate_hz must be a finite number > 0, got {value!r}")


def _check_triple(owner: str, name: str, value) -> None:
    if (not isinstance(value, tuple) or len(value) != 3
            or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)):
        raise ValueError(f"{owner}.{name} must be a tuple of 3 finite numbers, got {value!r}")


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
        _check_rate("AhrsParams", self.rate_hz)
        for name in ("attitude_noise_std_rad", "heading_noise_std_rad", "rate_noise_std_rad_s",
                     "velocity_noise_std_m_s", "attitude_quantum_rad", "rate_quantum_rad_s",
                     "velocity_quantum_m_s", "latency_s"):
            _check_nonneg("AhrsParams", name, getattr(self, name))
        for name in ("attitude_bias_rad", "rate_bias_rad_s", "velocity_bias_m_s"):
            _check_triple("AhrsParams", name, getattr(self, name))


@dataclass(frozen=True, slots=True)
class GpsParams:
    """GPS position fixes (Appendix A Table 6: latitude, longitude, altitude at 4 Hz).

    Position error is a first-order Gauss-Markov process per axis (stationary standard
    deviation ``*_noise_std_m``, correlation time ``correlation_time_s``; 0 gives white noise),
    the usual model of GPS error that wanders slowly rather than jumping fix to fix.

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
        _check_rate("GpsParams", self.rate_hz)
        for name in ("horizontal_noise_std_m", "vertical_noise_std_m", "correlation_time_s",
                     "latency_s", "latlon_quantum_deg", "alt_quantum_m"):
            _check_nonneg("GpsParams", name, getattr(self, name))
        _check_triple("GpsParams", "bias_ned_m", self.bias_ned_m)
        if not isinstance(self.outages_s, tuple):
            raise ValueError(f"GpsParams.outages_s must be a tuple of (start_s, end_s) pairs, "
                             f"got {self.outages_s!r}")
        for window in self.outages_s:
            ok = (isinstance(window, tuple) and len(window) == 2
                  and all(isinstance(v, (int, float)) and math.isfinite(v) for v in window)
                  and 0.0 <= window[0] < window[1])
            if not ok:
                raise ValueError("GpsParams.outages_s: each window must be (start_s, end_s) with "
                                 f"0 <= start_s < end_s, got {window!r}")
        p = self.dropout_probability
        if not (isinstance(p, (int, float)) and 0.0 <= p <= 1.0):
            raise ValueError(f"GpsParams.dropout_probability must be in [0, 1], got {p!r}")

    def in_outage(self, t_s: float) -> bool:
        """True if ``t_s`` lies in one of the outage windows [start, end)."""
        return any(start <= t_s < end for start, end in self.outages_s)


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
        _check_rate("AltimeterParams", self.rate_hz)
        for name in ("noise_std_m", "quantum_m", "climb_rate_noise_std_m_s",
                     "climb_rate_quantum_m_s", "latency_s"):
            _check_nonneg("AltimeterParams", name, getattr(self, name))
        for name in ("bias_m", "climb_rate_bias_m_s"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"AltimeterParams.{name} must be finite")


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
        _check_rate("AirspeedParams", self.rate_hz)
        for name in ("noise_std_m_s", "quantum_m_s", "latency_s"):
            _check_nonneg("AirspeedParams", name, getattr(self, name))
        if not math.isfinite(self.bias_m_s):
            raise ValueError("AirspeedParams.bias_m_s must be finite")


#: Fields of each sensor that a :class:`BiasStep` may change.
BIAS_FIELDS: dict[str, tuple[str, ...]] = {
    "ahrs": ("phi_rad", "theta_rad", "psi_rad", "p_rad_s", "q_rad_s", "r_rad_s",
             "v_north_m_s", "v_east_m_s", "v_down_m_s"),
    "gps": ("north_m", "east_m", "down_m"),
    "altimeter": ("alt_msl_m", "climb_rate_m_s"),
    "airspeed": ("tas_m_s",),
}


@dataclass(frozen=True, slots=True)
class BiasStep:
    """A step in one sensor bias: from ``t_s`` on, the bias of ``sensor.field`` is ``value``.

    ``value`` replaces the configured bias (it is not added to it); units are those of the
    field (rad, rad/s, m/s or m). Valid fields are listed in :data:`BIAS_FIELDS`.
    """

    t_s: float
    sensor: str
    field: str
    value: float

    def __post_init__(self) -> None:
        if self.sensor not in BIAS_FIELDS:
            raise ValueError(f"BiasStep.sensor must be one of {sorted(BIAS_FIELDS)}, "
                             f"got {self.sensor!r}")
        if self.field not in BIAS_FIELDS[self.sensor]:
            raise ValueError(f"BiasStep.field for sensor {self.sensor!r} must be one of "
                             f"{list(BIAS_FIELDS[self.sensor])}, got {self.field!r}")
        if not (math.isfinite(self.t_s) and self.t_s >= 0.0):
            raise ValueError(f"BiasStep.t_s must be a finite time >= 0 s, got {self.t_s!r}")
        if not math.isfinite(self.value):
            raise ValueError(f"BiasStep.value must be finite, got {self.value!r}")


@dataclass(frozen=True, slots=True)
class SensorParams:
    """All sensor parameters of one run.

    Attributes
    ----------
    ahrs, gps, altimeter, airspeed
        Per-sensor parameters.
    groundspeed_scale : float
        Factor on the measured horizontal velocity (AHRS v_north, v_east), hence on the
        measured ground speed: 1.1 is the +10 % error V̂g ≈ 1.1 Vg assumed in (6.17)/(6.20).
    bias_steps : tuple of BiasStep
        Bias changes during the run.
    """

    ahrs: AhrsParams = field(default_factory=AhrsParams)
    gps: GpsParams = field(default_factory=GpsParams)
    altimeter: AltimeterParams = field(default_factory=AltimeterParams)
    airspeed: AirspeedParams = field(default_factory=AirspeedParams)
    groundspeed_scale: float = 1.0
    bias_steps: tuple[BiasStep, ...] = ()

    def __post_init__(self) -> None:
        g = self.groundspeed_scale
        if not (isinstance(g, (int, float)) and math.isfinite(g) and g > 0.0):
            raise ValueError(f"SensorParams.groundspeed_scale must be > 0, got {g!r}")
        if not isinstance(self.bias_steps, tuple) or not all(
                isinstance(b, BiasStep) for b in self.bias_steps):
            raise ValueError("SensorParams.bias_steps must be a tuple of BiasStep")

    @classmethod
    def ideal(cls, **rates_hz: float) -> "SensorParams":
        """Sensors with no noise, bias, quantisation or latency (truth at the update rates).

        Keyword arguments ``ahrs=``, ``gps=``, ``altimeter=``, ``airspeed=`` override rates, Hz.
        """
        unknown = set(rates_hz) - set(SENSOR_NAMES)
        if unknown:
            raise ValueError(f"SensorParams.ideal: unknown sensor(s) {sorted(unknown)}")
        zero = {}
        for name, cls_ in (("ahrs", AhrsParams), ("gps", GpsParams),
                           ("altimeter", AltimeterParams), ("airspeed", AirspeedParams)):
            kw = {f.name: 0.0 for f in fields(cls_)
                  if f.name != "rate_hz" and isinstance(f.default, float)}
            if name in rates_hz:
                kw["rate_hz"] = rates_hz[name]
            zero[name] = cls_(**kw)
        return cls(**zero)


def _radii_m(lat_deg: float, alt_m: float) -> tuple[float, float]:
    """Meridian and prime-vertical radii of curvature (plus altitude) at ``lat_deg``, m."""
    s = math.sin(lat_deg * DEG2RAD)
    w = math.sqrt(1.0 - WGS84_E2 * s * s)
    r_n = WGS84_A_M / w
    r_m = WGS84_A_M * (1.0 - WGS84_E2) / (w * w * w)
    return r_m + alt_m, r_n + alt_m


def latlon_scale_m(lat_deg: float, alt_m: float) -> tuple[float, float]:
    """Metres per radian of latitude and of longitude at ``lat_deg``, ``alt_m`` (tangent plane).

    Returns
    -------
    (float, float)
        Meridian radius plus altitude, m/rad, and (prime-vertical radius plus altitude) times
        cos(latitude), m/rad: the divisors of :func:`ned_offset_to_latlon`.
    """
    r_m, r_n = _radii_m(lat_deg, alt_m)
    return r_m, r_n * math.cos(lat_deg * DEG2RAD)


def ned_offset_to_latlon(lat_deg: float, lon_deg: float, alt_m: float,
                         d_north_m: float, d_east_m: float) -> tuple[float, float]:
    """Latitude/longitude, deg, of a small north/east offset (m) from a point (tangent plane)."""
    r_lat, r_lon = latlon_scale_m(lat_deg, alt_m)
    return lat_deg + d_north_m / r_lat / DEG2RAD, lon_deg + d_east_m / r_lon / DEG2RAD


def latlon_to_ned_offset(lat0_deg: float, lon0_deg: float, alt_m: float,
                         lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """North/east offset, m, of (lat, lon) from (lat0, lon0) on the tangent plane."""
    r_m, r_n = _radii_m(lat0_deg, alt_m)
    return ((lat_deg - lat0_deg) * DEG2RAD * r_m,
            (lon_deg - lon0_deg) * DEG2RAD * r_n * math.cos(lat0_deg * DEG2RAD))


def _quantise(x: float, q: float) -> float:
    """``x`` rounded to a multiple of ``q`` (half to even); ``q = 0`` or non-finite ``x``: ``x``."""
    if q > 0.0:
        try:
            return q * round(x / q)
        except (ValueError, OverflowError):   # NaN or inf: nothing to round
            return x
    return x


#: Rows of standard-normal noise drawn per refill of a sensor's block (about 10 s of AHRS
#: samples at 100 Hz). A block of rows is the same sequence of numbers as drawing the rows one
#: by one from the same generator (numpy fills arrays in order), so the block size changes
#: only the speed, never the samples.
NOISE_BLOCK_ROWS = 1024


class _NoiseBlocks:
    """Rows of ``width`` standard-normal draws from one generator, drawn a block at a time.

    ``rows`` is False when the sensor has no noise at all: then nothing is drawn and every
    row is zeros (a zero standard deviation times any draw adds nothing).
    """

    __slots__ = ("_rng", "_width", "_rows", "_i", "_zero")

    def __init__(self, rng: np.random.Generator, width: int, draws: bool) -> None:
        self._rng = rng
        self._width = width
        self._rows: list = []
        self._i = 0
        self._zero = None if draws else [0.0] * width

    def next_row(self) -> list[float]:
        """The next row of draws (Python floats)."""
        if self._zero is not None:
            return self._zero
        i = self._i
        rows = self._rows
        if i == len(rows):
            rows = self._rows = self._rng.standard_normal(
                (NOISE_BLOCK_ROWS, self._width)).tolist()
            i = 0
        self._i = i + 1
        return rows[i]


class SensorSuite:
    """The sensors of one run: the scheduler samples them, the navigator reads them.

    Parameters
    ----------
    params : SensorParams
        Sensor parameters.
    seed : numpy.random.SeedSequence
        Source of every random number of the suite; split into one stream per sensor in the
        order of :data:`SENSOR_NAMES`.

    Attributes
    ----------
    rates_hz : dict of str to float
        Update rate of each sensor, Hz; the scheduler calls :meth:`sample` at these rates.

    Notes
    -----
    Noise is drawn in blocks (:data:`NOISE_BLOCK_ROWS`); a sensor whose noise is all zero
    draws nothing. An AHRS sample is stored as its truth and noise and turned into an
    :class:`AhrsSample` only when :meth:`latest` delivers it (at 100 Hz sampling and 50 Hz
    reading, half the packets are never read); the result is the same either way, because
    the sample depends only on its own truth, noise and time.
    """

    def __init__(self, params: SensorParams, seed: np.random.SeedSequence) -> None:
        if not isinstance(params, SensorParams):
            raise ValueError(f"SensorSuite needs SensorParams, got {type(params).__name__}")
        if not isinstance(seed, np.random.SeedSequence):
            raise ValueError("SensorSuite seed must be a numpy.random.SeedSequence, "
                             f"got {type(seed).__name__}")
        self.params = params
        self._per = {"ahrs": params.ahrs, "gps": params.gps,
                     "altimeter": params.altimeter, "airspeed": params.airspeed}
        self.rates_hz: dict[str, float] = {n: self._per[n].rate_hz for n in SENSOR_NAMES}
        self._rng = dict(zip(SENSOR_NAMES, (np.random.default_rng(s) for s in seed.spawn(4))))
        # Samples waiting for delivery: (delivery time, sample), oldest first. The AHRS queue
        # holds (delivery time, raw) with raw = (t, φ, θ, ψ, p, q, r, vN, vE, vD, noise row).
        self._queues: dict[str, deque] = {n: deque() for n in SENSOR_NAMES}
        self._delivered: dict[str, object] = {n: None for n in SENSOR_NAMES}
        # Bias steps per (sensor, field), sorted by time.
        self._steps: dict[tuple[str, str], list[BiasStep]] = {}
        for step in sorted(params.bias_steps, key=lambda b: b.t_s):
            self._steps.setdefault((step.sensor, step.field), []).append(step)
        self._stepped = {n: any(k[0] == n for k in self._steps) for n in SENSOR_NAMES}
        self._gps_error_ned_m: list[float] | None = None  # Gauss-Markov state, m
        a, g, h, v = params.ahrs, params.gps, params.altimeter, params.airspeed
        self._noise = {
            "ahrs": _NoiseBlocks(self._rng["ahrs"], 9, any(
                x > 0.0 for x in (a.attitude_noise_std_rad, a.heading_noise_std_rad,
                                  a.rate_noise_std_rad_s, a.velocity_noise_std_m_s))),
            "altimeter": _NoiseBlocks(self._rng["altimeter"], 2, any(
                x > 0.0 for x in (h.noise_std_m, h.climb_rate_noise_std_m_s))),
            "airspeed": _NoiseBlocks(self._rng["airspeed"], 1, v.noise_std_m_s > 0.0),
        }
        # GPS draws three normals and one uniform per fix, interleaved (4 Hz: not blocked);
        # with no noise and no dropouts it draws nothing.
        self._gps_draws = (g.horizontal_noise_std_m > 0.0 or g.vertical_noise_std_m > 0.0
                           or g.dropout_probability > 0.0)
        self._gps_std = (g.horizontal_noise_std_m, g.horizontal_noise_std_m,
                         g.vertical_noise_std_m)
        self._gps_a = (math.exp(-1.0 / (g.rate_hz * g.correlation_time_s))
                       if g.correlation_time_s > 0 else 0.0)
        self._ahrs_latency_s = a.latency_s
        self._outages = g.outages_s

    # -- bias ---------------------------------------------------------------------------
    def _bias(self, sensor: str, name: str, base: float, t_s: float) -> float:
        steps = self._steps.get((sensor, name))
        if not steps:
            return base
        value = base
        for step in steps:
            if step.t_s <= t_s + TIME_EPS_S:
                value = step.value
            else:
                break
        return value

    def _in_outage(self, t_s: float) -> bool:
        for start, end in self._outages:
            if start <= t_s < end:
                return True
        return False

    # -- sampling -----------------------------------------------------------------------
    def sample(self, name: str, truth: Truth) -> None:
        """Measure ``truth`` with sensor ``name``; the sample is delivered after its latency.

        Parameters
        ----------
        name : str
            One of ``"ahrs"``, ``"gps"``, ``"altimeter"``, ``"airspeed"``.
        truth : Truth
            True state at the sampling instant (``truth.t_s``).
        """
        if name == "ahrs":
            self.sample_ahrs(truth.t_s, truth.phi_rad, truth.theta_rad, truth.psi_rad,
                             truth.p_rad_s, truth.q_rad_s, truth.r_rad_s,
                             truth.v_north_m_s, truth.v_east_m_s, truth.v_down_m_s)
            return
        if name == "gps":
            sample = self._sample_gps(truth)
        elif name == "altimeter":
            sample = self._sample_altimeter(truth)
        elif name == "airspeed":
            sample = self._sample_airspeed(truth)
        else:
            raise ValueError(f"unknown sensor {name!r}; expected one of {list(SENSOR_NAMES)}")
        self._queues[name].append((truth.t_s + self._per[name].latency_s, sample))

    def sample_ahrs(self, t_s: float, phi_rad: float, theta_rad: float, psi_rad: float,
                    p_rad_s: float, q_rad_s: float, r_rad_s: float, v_north_m_s: float,
                    v_east_m_s: float, v_down_m_s: float) -> None:
        """``sample("ahrs", truth)`` from just the truth the AHRS measures (the hot path).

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
        self._queues["ahrs"].append((t_s + self._ahrs_latency_s, (
            t_s, phi_rad, theta_rad, psi_rad, p_rad_s, q_rad_s, r_rad_s,
            v_north_m_s, v_east_m_s, v_down_m_s, self._noise["ahrs"].next_row())))

    def latest(self, name: str, t_s: float):
        """Newest sample of sensor ``name`` delivered by ``t_s`` (after latency), or None.

        Returns
        -------
        AhrsSample, GpsFix, AltimeterSample, AirspeedSample or None
            ``sample.t_s`` is the instant the sample describes, not its delivery time.
        """
        queue = self._queues.get(name)
        if queue is None:
            raise ValueError(f"unknown sensor {name!r}; expected one of {list(SENSOR_NAMES)}")
        limit = t_s + TIME_EPS_S
        if queue and queue[0][0] <= limit:
            item = queue.popleft()[1]
            while queue and queue[0][0] <= limit:
                item = queue.popleft()[1]
            self._delivered[name] = self._ahrs_sample(*item) if name == "ahrs" else item
        return self._delivered[name]

    def _ahrs_sample(self, t: float, phi_t: float, theta_t: float, psi_t: float,
                     p_t: float, q_t: float, r_t: float, vn_t: float, ve_t: float,
                     vd_t: float, n: list[float]) -> AhrsSample:
        """The AHRS packet for truth sampled at ``t`` with noise row ``n``."""
        p = self.params.ahrs
        att_b = p.attitude_bias_rad
        rate_b = p.rate_bias_rad_s
        vel_b = p.velocity_bias_m_s
        if self._stepped["ahrs"]:
            b = BIAS_FIELDS["ahrs"]
            att_b = tuple(self._bias("ahrs", b[i], att_b[i], t) for i in range(3))
            rate_b = tuple(self._bias("ahrs", b[3 + i], rate_b[i], t) for i in range(3))
            vel_b = tuple(self._bias("ahrs", b[6 + i], vel_b[i], t) for i in range(3))
        qa, qr, qv = p.attitude_quantum_rad, p.rate_quantum_rad_s, p.velocity_quantum_m_s
        sa, sr, sv = p.attitude_noise_std_rad, p.rate_noise_std_rad_s, p.velocity_noise_std_m_s
        phi = phi_t + att_b[0] + sa * n[0]
        theta = theta_t + att_b[1] + sa * n[1]
        psi = psi_t + att_b[2] + p.heading_noise_std_rad * n[2]
        velocity_valid = not (self._outages and self._in_outage(t))
        if velocity_valid:
            gs = self.params.groundspeed_scale
            vn = _quantise(vn_t * gs + vel_b[0] + sv * n[6], qv)
            ve = _quantise(ve_t * gs + vel_b[1] + sv * n[7], qv)
            vd = _quantise(vd_t + vel_b[2] + sv * n[8], qv)
        else:
            vn = ve = vd = math.nan
        return AhrsSample(
            t,
            _quantise(wrap_pi(phi), qa),
            _quantise(theta, qa),
            wrap_pi(_quantise(wrap_pi(psi), qa)),
            _quantise(p_t + rate_b[0] + sr * n[3], qr),
            _quantise(q_t + rate_b[1] + sr * n[4], qr),
            _quantise(r_t + rate_b[2] + sr * n[5], qr),
            vn, ve, vd, velocity_valid)

    def _sample_gps(self, truth: Truth) -> GpsFix:
        p = self.params.gps
        t = truth.t_s
        if self._gps_draws:
            rng = self._rng["gps"]
            w = rng.standard_normal(3).tolist()
            u = rng.random()
        else:
            w, u = [0.0, 0.0, 0.0], 1.0
        std = self._gps_std
        # First-order Gauss-Markov error, stationary std `std` (exact discretisation).
        gm = self._gps_error_ned_m
        if gm is None:
            gm = [std[i] * w[i] for i in range(3)]
        else:
            a = self._gps_a
            c = math.sqrt(1.0 - a * a)
            gm = [a * gm[i] + c * std[i] * w[i] for i in range(3)]
        self._gps_error_ned_m = gm
        if (self._outages and self._in_outage(t)) or u < p.dropout_probability:
            return GpsFix(t, math.nan, math.nan, math.nan, False)
        bias = p.bias_ned_m
        if self._stepped["gps"]:
            b = BIAS_FIELDS["gps"]
            bias = tuple(self._bias("gps", b[i], bias[i], t) for i in range(3))
        err = [gm[i] + bias[i] for i in range(3)]
        lat, lon = ned_offset_to_latlon(truth.lat_deg, truth.lon_deg, truth.alt_msl_m,
                                        err[0], err[1])
        return GpsFix(t, _quantise(lat, p.latlon_quantum_deg),
                      _quantise(lon, p.latlon_quantum_deg),
                      _quantise(truth.alt_msl_m - err[2], p.alt_quantum_m), True)

    def _sample_altimeter(self, truth: Truth) -> AltimeterSample:
        p = self.params.altimeter
        t = truth.t_s
        n = self._noise["altimeter"].next_row()
        bias, roc_bias = p.bias_m, p.climb_rate_bias_m_s
        if self._stepped["altimeter"]:
            bias = self._bias("altimeter", "alt_msl_m", bias, t)
            roc_bias = self._bias("altimeter", "climb_rate_m_s", roc_bias, t)
        alt = truth.alt_msl_m + bias + p.noise_std_m * n[0]
        roc = truth.climb_rate_m_s + roc_bias + p.climb_rate_noise_std_m_s * n[1]
        return AltimeterSample(t, _quantise(alt, p.quantum_m),
                               _quantise(roc, p.climb_rate_quantum_m_s))

    def _sample_airspeed(self, truth: Truth) -> AirspeedSample:
        p = self.params.airspeed
        t = truth.t_s
        n = self._noise["airspeed"].next_row()[0]
        bias = p.bias_m_s
        if self._stepped["airspeed"]:
            bias = self._bias("airspeed", "tas_m_s", bias, t)
        tas = truth.tas_m_s + bias + p.noise_std_m_s * n
        return AirspeedSample(t, _quantise(tas, p.quantum_m_s))


def with_rates(params: SensorParams, **rates_hz: float) -> SensorParams:
    """Copy of ``params`` with the update rate of some sensors changed (Hz)."""
    unknown = set(rates_hz) - set(SENSOR_NAMES)
    if unknown:
        raise ValueError(f"with_rates: unknown sensor(s) {sorted(unknown)}")
    return replace(params, **{n: replace(getattr(params, n), rate_hz=r)
                              for n, r in rates_hz.items()})
