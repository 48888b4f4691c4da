"""The sensor protocol, and the helpers every sensor model shares.

A sensor is one subclass of :class:`Sensor` in one module, registered once
(:func:`harness.fcc.sensors.register_sensor`). The class states what the rest of the harness
needs to know about it; one instance per run holds its state (noise stream, delivery queue,
bias steps, any error process). The suite (:class:`harness.fcc.sensors.SensorSuite`) builds
the instances, the scheduler samples each at its ``rate_hz``, and the navigator and the
telemetry row read the newest sample delivered by a given time.

Every sample is truth plus bias plus noise, then quantised (:func:`quantise`), and is
delivered ``latency_s`` after the instant it describes (``sample.t_s`` is that instant, not
the delivery time).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import fields, is_dataclass
from typing import Any, ClassVar

import numpy as np

from guidance.units import DEG2RAD, WGS84_A_M, WGS84_E2

#: Slack when comparing a delivery time with the clock: times are built from integer ticks,
#: so they agree to rounding error only.
TIME_EPS_S = 1e-9

#: Rows of standard-normal noise drawn per refill of a sensor's block (about 10 s of AHRS
#: samples at 100 Hz). A block of rows is the same sequence of numbers as drawing the rows one
#: by one from the same generator (numpy fills arrays in order), so the block size changes
#: only the speed, never the samples.
NOISE_BLOCK_ROWS = 1024

#: Telemetry column kinds of a sensor: floats only. A sensor's columns hold NaN until its
#: first sample (and where it has none), which an integer or boolean column of
#: :class:`harness.sim.logs.TelemetryWriter` cannot hold: NaN became -2**63 or True there, and
#: 35.0 m/s in an integer column was logged 34. A flag or a count is logged as 0.0 / 1.0 / n.
COLUMN_KINDS = ("f8",)


# -- parameter checks (for the params dataclasses' __post_init__) ---------------------------

def check_nonneg(owner: str, name: str, value: float, at_most: float = math.inf) -> None:
    """ValueError naming ``owner.name`` unless ``value`` is a finite number in [0, at_most]."""
    if not (isinstance(value, (int, float)) and math.isfinite(value)
            and 0.0 <= value <= at_most):
        bound = "" if math.isinf(at_most) else f" and <= {at_most:g}"
        raise ValueError(f"{owner}.{name} must be a finite number >= 0{bound}, got {value!r}")


def check_rate(owner: str, value: float) -> None:
    """ValueError naming ``owner.rate_hz`` unless ``value`` is a finite rate > 0 Hz."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ValueError(f"{owner}.rate_hz must be a finite number > 0, got {value!r}")


def check_finite(owner: str, name: str, value: float) -> None:
    """ValueError naming ``owner.name`` unless ``value`` is a finite number."""
    if not (isinstance(value, (int, float)) and math.isfinite(value)):
        raise ValueError(f"{owner}.{name} must be finite, got {value!r}")


#: Largest latency of a built-in sensor, s (real ones deliver within a fraction of a second).
MAX_LATENCY_S = 10.0
#: Largest error (noise, quantum, bias, bias step) a built-in sensor's measurement may carry,
#: by the unit the field is in: half a turn, 10 rad/s, 100 m/s, 1000 m/s², 10 km still make a
#: (bad) measurement; 1e300 made angles, positions and speeds that overflowed downstream.
MAX_ERROR = {"rad": math.pi, "rad_s": 10.0, "m_s": 100.0, "m_s2": 1000.0, "m": 1.0e4}


def max_error_for(field: str) -> float | None:
    """:data:`MAX_ERROR` for a field named with its unit (``phi_rad``, ``north_m``; the
    longest unit suffix wins), None for a field in another unit."""
    for unit in sorted(MAX_ERROR, key=len, reverse=True):
        if field.endswith("_" + unit):
            return MAX_ERROR[unit]
    return None


def check_magnitude(owner: str, name: str, value, at_most: float) -> None:
    """ValueError naming ``owner.name`` unless ``value`` (a number, or a tuple of them, as
    checked before) is at most ``at_most`` in magnitude: the bound of an error that still
    makes a measurement (1e300 made angles, positions and speeds that overflowed downstream)."""
    values = value if isinstance(value, tuple) else (value,)
    if not all(abs(v) <= at_most for v in values):
        raise ValueError(f"{owner}.{name} must be at most {at_most:g} in magnitude, "
                         f"got {value!r}")


def check_errors(owner: str, params, names) -> None:
    """:func:`check_magnitude` of each field in ``names`` against :data:`MAX_ERROR` of the
    unit its name ends in (:func:`max_error_for`), and ``latency_s`` against
    :data:`MAX_LATENCY_S`: the one table every built-in sensor's bounds and the bias steps
    read (each sensor had written the bound of each of its fields again)."""
    for name in names:
        bound = MAX_LATENCY_S if name == "latency_s" else max_error_for(name)
        if bound is None:
            raise ValueError(f"{owner}.{name}: no error bound for its unit (MAX_ERROR)")
        check_magnitude(owner, name, getattr(params, name), bound)


def check_triple(owner: str, name: str, value) -> None:
    """ValueError naming ``owner.name`` unless ``value`` is a tuple of 3 finite numbers."""
    if (not isinstance(value, tuple) or len(value) != 3
            or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)):
        raise ValueError(f"{owner}.{name} must be a tuple of 3 finite numbers, got {value!r}")


def check_windows(owner: str, name: str, value) -> None:
    """ValueError unless ``value`` is a tuple of (start_s, end_s) with 0 <= start < end."""
    if not isinstance(value, tuple):
        raise ValueError(f"{owner}.{name} must be a tuple of (start_s, end_s) pairs, "
                         f"got {value!r}")
    for window in value:
        ok = (isinstance(window, tuple) and len(window) == 2
              and all(isinstance(v, (int, float)) and math.isfinite(v) for v in window)
              and 0.0 <= window[0] < window[1])
        if not ok:
            raise ValueError(f"{owner}.{name}: each window must be (start_s, end_s) with "
                             f"0 <= start_s < end_s, got {window!r}")


def in_windows(windows, t_s: float) -> bool:
    """True if ``t_s`` lies in one of the windows [start, end) (outages, faults)."""
    for start, end in windows:
        if start <= t_s < end:
            return True
    return False


# -- output resolution and noise --------------------------------------------------------------

def quantise(x: float, q: float) -> float:
    """``x`` rounded to a multiple of ``q`` (half to even); ``q = 0`` or non-finite ``x``: ``x``."""
    if q > 0.0:
        try:
            return q * round(x / q)
        except (ValueError, OverflowError):   # NaN or inf: nothing to round
            return x
    return x


class NoiseBlocks:
    """Rows of ``width`` standard-normal draws from one generator, drawn a block at a time.

    ``draws`` is False when the sensor has no noise at all: then nothing is drawn and every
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


# -- tangent-plane latitude/longitude ---------------------------------------------------------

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


# -- the protocol -----------------------------------------------------------------------------

class Sensor:
    """Base class of every sensor model: subclass it, set the class attributes, write
    :meth:`measure`, register the class once.

    Class attributes (set in every subclass)
    ----------------------------------------
    name : str
        Registry key, and everywhere the sensor is named: the scenario table
        ``[sensors.<name>]``, the scheduler block, ``BiasStep.sensor``, ``suite.latest(name)``.
    params_type : type
        A frozen dataclass of the sensor's parameters, every field with a default (so that a
        scenario may omit the table). It must have ``rate_hz`` (Hz) and ``latency_s`` (s);
        units in every field name (a ``*_rad`` field is also written ``*_deg`` in a scenario).
        Its ``__post_init__`` raises ``ValueError`` naming the field for a bad value.
    noise_width : int
        Standard-normal draws per sample that :meth:`measure` takes from ``self.noise`` (a
        :class:`NoiseBlocks`); 0 if the sensor draws from ``self.rng`` itself, or not at all.
    bias_fields : tuple of str
        Output fields whose bias a :class:`~harness.fcc.sensors.BiasStep` may set.
    columns : tuple of (str, str)
        Telemetry columns (name, kind ``"f8"``: floats, NaN before the first sample; a flag
        or a count as 0.0 / 1.0 / n), filled by :meth:`telemetry`.
        Default: ``(("<name>_sample_t_s", "f8"),)``, the time of the newest sample.

    Methods to write
    ----------------
    measure(truth) -> item
        The measurement of ``truth`` (a :class:`harness.messages.Truth`) at ``truth.t_s``:
        bias (:meth:`bias`), noise, quantisation (:func:`quantise`) and faults (an invalid or
        NaN sample in a fault window, a dropout, ...). Draw the same random numbers whether or
        not a fault hides the sample, so that a fault changes only what it should.

    Methods to override if needed
    -----------------------------
    setup()
        Extra state (an error process, constants) after ``params``, ``rng``, ``noise`` exist.
    deliver(item) -> sample
        Turns what :meth:`measure` queued into the delivered sample (default: unchanged); a
        fast sensor may queue raw numbers and build the message only when it is read.
    telemetry(sample) -> tuple or None
        Values of :attr:`columns` for the newest delivered sample, None to keep the previous
        ones (default: ``(sample.t_s,)``, or None if ``sample.valid`` is False).
    noise_on() -> bool
        False if the parameters give no noise at all (nothing is then drawn; default True).
    ideal_params(rate_hz=None) -> params
        Parameters with no noise, bias, quantisation, latency or faults (default: every float
        field with a float default set to 0 except ``rate_hz``).
    ideal_sample(truth) -> dict
        What an error-free sensor reports for ``truth`` (the contract test compares
        :meth:`measure` under :meth:`ideal_params` with it).

    Parameters (of the constructor; the suite calls it)
    ---------------------------------------------------
    params : params_type
    rng : numpy.random.Generator
        The sensor's own stream (see :class:`~harness.fcc.sensors.SensorSuite`).
    bias_steps : sequence of BiasStep
        The steps of this sensor, any order.
    run_params : SensorParams
        All sensor parameters of the run, for the couplings between sensors (the AHRS loses
        its GPS-aided velocity in a GPS outage; ``groundspeed_scale``).
    """

    name: ClassVar[str] = ""
    params_type: ClassVar[type] = object
    noise_width: ClassVar[int] = 0
    bias_fields: ClassVar[tuple[str, ...]] = ()
    columns: ClassVar[tuple[tuple[str, str], ...]] = ()

    def __init_subclass__(cls, **kw) -> None:
        super().__init_subclass__(**kw)
        if cls.name and "columns" not in cls.__dict__:
            cls.columns = ((f"{cls.name}_sample_t_s", "f8"),)

    def __init__(self, params, rng: np.random.Generator, bias_steps=(), run_params=None):
        if not isinstance(params, self.params_type):
            raise ValueError(f"sensor {self.name!r} needs {self.params_type.__name__}, "
                             f"got {type(params).__name__}")
        self.params = params
        self.rng = rng
        self.rate_hz: float = params.rate_hz
        self.latency_s: float = params.latency_s
        self.run_params = run_params
        self.noise = (NoiseBlocks(rng, self.noise_width, self.noise_on())
                      if self.noise_width > 0 else None)
        steps: dict[str, list] = {}
        for step in sorted(bias_steps, key=lambda b: b.t_s):
            steps.setdefault(step.field, []).append(step)
        self._steps = steps
        #: True if any bias step applies to this sensor (the fast path skips :meth:`bias`).
        self.stepped: bool = bool(steps)
        # Samples waiting for delivery: (delivery time, item), oldest first.
        self.queue: deque = deque()
        self.delivered: Any = None
        self.setup()

    # -- to override ----------------------------------------------------------------------
    def setup(self) -> None:
        """Extra per-run state; called at the end of the constructor."""

    def measure(self, truth):
        """The measurement of ``truth`` at ``truth.t_s`` (queued, delivered after latency)."""
        raise NotImplementedError(f"sensor {self.name!r} must implement measure(truth)")

    def deliver(self, item):
        """The delivered sample for a queued item (default: the item itself)."""
        return item

    def telemetry(self, sample) -> tuple | None:
        """Values of :attr:`columns` for the newest delivered ``sample``; None keeps the last."""
        if not getattr(sample, "valid", True):
            return None
        return (sample.t_s,)

    def noise_on(self) -> bool:
        """False if the parameters give no noise (then nothing is drawn)."""
        return True

    @classmethod
    def ideal_params(cls, rate_hz: float | None = None):
        """Parameters with no error at all, at ``rate_hz`` (default: the default rate)."""
        kw = {f.name: 0.0 for f in fields(cls.params_type)
              if f.name != "rate_hz" and isinstance(f.default, float)}
        if rate_hz is not None:
            kw["rate_hz"] = rate_hz
        return cls.params_type(**kw)

    @classmethod
    def ideal_sample(cls, truth) -> dict:
        """Field -> value an error-free sensor reports for ``truth`` (for the contract test)."""
        raise NotImplementedError(f"sensor {cls.name!r} does not state its ideal sample")

    # -- provided -------------------------------------------------------------------------
    def bias(self, field: str, base: float, t_s: float) -> float:
        """The bias of output ``field`` at ``t_s``: ``base``, or the last step at or before it."""
        steps = self._steps.get(field)
        if not steps:
            return base
        value = base
        for step in steps:
            if step.t_s <= t_s + TIME_EPS_S:
                value = step.value
            else:
                break
        return value

    def sample(self, truth) -> None:
        """Measure ``truth``; the result is delivered ``latency_s`` after ``truth.t_s``."""
        self.queue.append((truth.t_s + self.latency_s, self.measure(truth)))

    def latest(self, t_s: float):
        """Newest sample delivered by ``t_s`` (after latency), or None before the first."""
        queue = self.queue
        limit = t_s + TIME_EPS_S
        if queue and queue[0][0] <= limit:
            item = queue.popleft()[1]
            while queue and queue[0][0] <= limit:
                item = queue.popleft()[1]
            self.delivered = self.deliver(item)
        return self.delivered


#: Names a sensor may not take: the scheduler's other blocks share its name space.
RESERVED_NAMES = frozenset({"lateral", "longitudinal", "inner", "telemetry",
                            "groundspeed_scale", "bias_steps", "plugins"})


def check_sensor_class(cls) -> None:
    """ValueError naming what is wrong if ``cls`` does not state the sensor protocol."""
    if not (isinstance(cls, type) and issubclass(cls, Sensor)):
        raise ValueError(f"a sensor must be a subclass of harness.fcc.sensors.Sensor, got {cls!r}")
    where = f"{cls.__module__}.{cls.__qualname__}"
    name = cls.name
    if not (isinstance(name, str) and name.isidentifier() and name.islower()):
        raise ValueError(f"{where}.name must be a lower-case identifier, got {name!r}")
    if name in RESERVED_NAMES:
        raise ValueError(f"{where}.name {name!r} is reserved (one of {sorted(RESERVED_NAMES)})")
    pt = cls.params_type
    if not (isinstance(pt, type) and is_dataclass(pt)):
        raise ValueError(f"{where}.params_type must be a dataclass, got {pt!r}")
    try:
        default = pt()
    except Exception as exc:
        raise ValueError(f"{where}.params_type() must build with defaults: {exc}") from None
    for attr in ("rate_hz", "latency_s"):
        if not hasattr(default, attr):
            raise ValueError(f"{where}.params_type needs a field {attr!r}")
    if not (isinstance(cls.noise_width, int) and cls.noise_width >= 0):
        raise ValueError(f"{where}.noise_width must be an integer >= 0, got {cls.noise_width!r}")
    if not (isinstance(cls.bias_fields, tuple)
            and all(isinstance(f, str) for f in cls.bias_fields)):
        raise ValueError(f"{where}.bias_fields must be a tuple of str, got {cls.bias_fields!r}")
    cols = cls.columns
    if not (isinstance(cols, tuple) and cols and all(
            isinstance(c, tuple) and len(c) == 2 and isinstance(c[0], str)
            and c[0].isidentifier() and c[1] in COLUMN_KINDS for c in cols)):
        raise ValueError(f"{where}.columns must be a non-empty tuple of (name, kind) with kind "
                         f"in {COLUMN_KINDS} (a sensor's column holds NaN before its first "
                         f"sample: log a flag or a count as a float), got {cols!r}")
    if cls.measure is Sensor.measure:
        raise ValueError(f"{where} must implement measure(truth)")
