"""The sensors of one run: their parameters (:class:`SensorParams`), bias steps
(:class:`BiasStep`) and the suite that samples them (:class:`SensorSuite`).

Randomness: the run's sensors seed sequence is split, with ``SeedSequence.spawn``, into one
generator per sensor of the run, in the order of :attr:`SensorParams.names` (the built-ins
first, in registry order, then the user sensors in the order the scenario names them). A
child of ``spawn`` depends only on its index, so the built-ins' streams are the same whatever
user sensors fly beside them. Each sample draws the same numbers whether or not it is in an
outage or dropout, so a fault changes only what it should and the rest of the noise stays
identical.
"""
from __future__ import annotations

import math
from dataclasses import FrozenInstanceError, dataclass, replace

import numpy as np

from harness.fcc.sensors.base import TIME_EPS_S, max_error_for
from harness.fcc.sensors.registry import BUILTIN_SENSORS, load_plugin, registered, sensor_class


class SensorError(RuntimeError):
    """A sensor raised while it measured, delivered or logged a sample: the message names
    the sensor, its class and the simulated time; the sensor's own exception is the cause."""


class SensorOutputError(ValueError):
    """A sensor's ``telemetry`` returned other than one number per column it declares (a
    slice of the wrong length shifted every column after it)."""


def _where(sensor) -> str:
    cls = type(sensor)
    return f"sensor {sensor.name!r} ({cls.__module__}.{cls.__qualname__})"


@dataclass(frozen=True, slots=True)
class BiasStep:
    """A step in one sensor bias: from ``t_s`` on, the bias of ``sensor.field`` is ``value``.

    ``value`` replaces the configured bias (it is not added to it); units are those of the
    field (rad, rad/s, m/s or m). Valid fields are the sensor's ``bias_fields``
    (e.g. ``Ahrs.bias_fields``).
    """

    t_s: float
    sensor: str
    field: str
    value: float

    def __post_init__(self) -> None:
        names = registered()
        if self.sensor not in names:
            raise ValueError(f"BiasStep.sensor must be one of {sorted(names)}, "
                             f"got {self.sensor!r}")
        allowed = sensor_class(self.sensor).bias_fields
        if self.field not in allowed:
            raise ValueError(f"BiasStep.field for sensor {self.sensor!r} must be one of "
                             f"{list(allowed)}, got {self.field!r}")
        if not (math.isfinite(self.t_s) and self.t_s >= 0.0):
            raise ValueError(f"BiasStep.t_s must be a finite time >= 0 s, got {self.t_s!r}")
        if not math.isfinite(self.value):
            raise ValueError(f"BiasStep.value must be finite, got {self.value!r}")
        bound = max_error_for(self.field)
        if bound is not None and abs(self.value) > bound:
            # the bound of a static bias in those units (a 20 km GPS step flew; 1e7 m was a
            # latitude of 123 deg in the path manager); a field in other units: finite only
            raise ValueError(f"BiasStep.value for {self.sensor}.{self.field} must be at most "
                             f"{bound:g} in magnitude (the bound of a static bias in those "
                             f"units), got {self.value!r}")


#: Keys of the ``[sensors]`` table that are not sensors.
_OWN_KEYS = ("groundspeed_scale", "bias_steps", "plugins")
#: Accepted ``groundspeed_scale``: chapter 6 flies ±10 %; ×0.5 to ×2 is any ground-speed
#: error a test may want (1e300 reached the path manager as a latitude of 1e294 deg).
GROUNDSPEED_SCALE_RANGE = (0.5, 2.0)


class SensorParams:
    """All sensor parameters of one run: one parameter object per sensor that flies.

    The built-in sensors always fly; a user sensor flies when it is given here by name
    (``SensorParams(baro2=Baro2Params())``), provided by one of ``plugins``, or (in a scenario)
    has a ``[sensors.<name>]`` table. Read a sensor's parameters as an attribute
    (``params.gps``) or by name (``params["gps"]``).

    Parameters
    ----------
    groundspeed_scale : float
        Factor on the measured horizontal velocity (AHRS v_north, v_east), hence on the
        measured ground speed: 1.1 is the +10 % error V̂g ≈ 1.1 Vg assumed in (6.17)/(6.20).
    bias_steps : tuple of BiasStep
        Bias changes during the run (on sensors that fly).
    plugins : tuple of str
        User sensor modules, ``"module"`` or ``"module:Class"``
        (:func:`harness.fcc.sensors.load_plugin`), imported before anything else is checked;
        the sensors they provide fly (default parameters unless given).
    **sensors
        Parameters by sensor name (``ahrs=AhrsParams(...)``); a sensor not given gets its
        ``params_type()`` defaults.
    """

    __slots__ = ("_by_name", "groundspeed_scale", "bias_steps", "plugins")

    def __init__(self, *, groundspeed_scale: float = 1.0, bias_steps: tuple = (),
                 plugins: tuple[str, ...] = (), **sensors) -> None:
        if not (isinstance(plugins, tuple) and all(isinstance(p, str) for p in plugins)):
            raise ValueError("SensorParams.plugins must be a tuple of 'module' or "
                             f"'module:Class' strings, got {plugins!r}")
        order = list(BUILTIN_SENSORS)
        for spec in plugins:
            order += [n for n in load_plugin(spec) if n not in order]
        order += [n for n in sensors if n not in order]
        by_name = {}
        for name in order:
            cls = sensor_class(name)                      # ValueError: unknown sensor
            p = sensors.get(name)
            if p is None:
                p = cls.params_type()
            elif not isinstance(p, cls.params_type):
                raise ValueError(f"SensorParams.{name} must be {cls.params_type.__name__}, "
                                 f"got {type(p).__name__}")
            by_name[name] = p
        g = groundspeed_scale
        if not (isinstance(g, (int, float)) and math.isfinite(g) and g > 0.0):
            raise ValueError(f"SensorParams.groundspeed_scale must be > 0, got {g!r}")
        if not isinstance(bias_steps, tuple) or not all(
                isinstance(b, BiasStep) for b in bias_steps):
            raise ValueError("SensorParams.bias_steps must be a tuple of BiasStep")
        for b in bias_steps:
            if b.sensor not in by_name:
                raise ValueError(f"SensorParams.bias_steps: sensor {b.sensor!r} does not fly "
                                 f"in this run (sensors: {list(by_name)})")
        for k, v in (("_by_name", by_name), ("groundspeed_scale", g),
                     ("bias_steps", bias_steps), ("plugins", plugins)):
            object.__setattr__(self, k, v)

    # -- access ---------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """Sensors of the run, in seed-stream order (built-ins first)."""
        return tuple(self._by_name)

    def __getattr__(self, name: str):
        try:
            return object.__getattribute__(self, "_by_name")[name]
        except KeyError:
            raise AttributeError(f"SensorParams has no sensor {name!r} (sensors of this run: "
                                 f"{list(self._by_name)})") from None

    def __getitem__(self, name: str):
        return self._by_name[name]

    def get(self, name: str, default=None):
        """Parameters of sensor ``name``, or ``default`` if it does not fly."""
        return self._by_name.get(name, default)

    def items(self):
        """(name, params) of every sensor of the run, in seed-stream order."""
        return self._by_name.items()

    def columns(self) -> tuple[tuple[str, str], ...]:
        """Telemetry columns of the run's sensors (``Sensor.columns``), in :attr:`names` order."""
        return tuple(c for n in self._by_name for c in sensor_class(n).columns)

    def rates_hz(self) -> dict[str, float]:
        """Update rate of every sensor of the run, Hz."""
        return {n: p.rate_hz for n, p in self._by_name.items()}

    def replace(self, **changes) -> "SensorParams":
        """A copy with some sensors' parameters or the own fields changed."""
        kw = {k: getattr(self, k) for k in _OWN_KEYS}
        kw.update(self._by_name)
        kw.update(changes)
        return SensorParams(**kw)

    # -- value semantics ------------------------------------------------------------------
    def _key(self) -> tuple:
        return (tuple(self._by_name.items()), self.groundspeed_scale, self.bias_steps,
                self.plugins)

    def __eq__(self, other) -> bool:
        return type(other) is SensorParams and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        body = ", ".join(f"{k}={v!r}" for k, v in self.config_table().items())
        return f"SensorParams({body})"

    def __setattr__(self, name, value):
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name):
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __reduce__(self):
        # rebuilt through __init__, which imports the plugins first (a sweep worker process)
        return (_rebuild, (self.plugins, self.groundspeed_scale, self.bias_steps,
                           dict(self._by_name)))

    # -- configuration --------------------------------------------------------------------
    def config_table(self) -> dict:
        """The ``[sensors]`` table this was built from, as objects (for ``to_plain``)."""
        return {**self._by_name, "groundspeed_scale": self.groundspeed_scale,
                "bias_steps": self.bias_steps, "plugins": self.plugins}

    @classmethod
    def from_config(cls, raw: dict, path: str, ctx, base: "SensorParams | None" = None
                    ) -> "SensorParams":
        """Build from a scenario's ``[sensors]`` table with the config engine.

        ``plugins`` are imported first, so that ``[sensors.<name>]`` is accepted for every
        registered sensor; each sensor table is built into its ``params_type`` by the engine
        (unknown keys refused, ``*_deg`` spellings of ``*_rad`` fields), and every error names
        ``<path>.<name>.<field>``.
        """
        from harness.config import engine
        p = lambda k: f"{path}.{k}" if path else k           # noqa: E731
        plugins = engine.convert(tuple[str, ...], raw.get("plugins", []), p("plugins"), ctx)
        for i, spec in enumerate(plugins):
            try:
                load_plugin(spec)
            except (ImportError, AttributeError, ValueError, TypeError) as exc:
                ctx.fail(p(f"plugins.{i}"), "a module (or module:Class) providing a "
                         "harness.fcc.sensors.Sensor", f"{spec!r} ({type(exc).__name__}: {exc})")
        known = registered()
        unknown = sorted(set(raw) - set(known) - set(_OWN_KEYS))
        if unknown:
            ctx.fail(p(unknown[0]), f"a known key (one of {', '.join(sorted(_OWN_KEYS))} or "
                     f"a sensor: {', '.join(known)})", f"unknown key {unknown[0]!r}")
        kw: dict = {"plugins": plugins}
        if base is not None:
            kw.update(base._by_name, groundspeed_scale=base.groundspeed_scale,
                      bias_steps=base.bias_steps)
        for key, value in raw.items():
            if key == "plugins":
                continue
            if key == "groundspeed_scale":
                kw[key] = engine.convert(float, value, p(key), ctx)
                lo, hi = GROUNDSPEED_SCALE_RANGE
                if not lo <= kw[key] <= hi:
                    ctx.fail(p(key), f"a scale in [{lo:g}, {hi:g}] (1 = no error)",
                             f"{kw[key]!r}")
            elif key == "bias_steps":
                kw[key] = engine.convert(tuple[BiasStep, ...], value, p(key), ctx)
            else:
                params_type = sensor_class(key).params_type
                if not isinstance(value, dict):
                    ctx.fail(p(key), f"a table ([{p(key)}])", f"{type(value).__name__} {value!r}")
                kw[key] = engine.build(params_type, value, p(key), ctx,
                                       kw.get(key) if base is not None else None)
        try:
            return cls(**kw)
        except (ValueError, TypeError) as exc:
            got = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            ctx.fail(path or "<top level>", "values the component accepts", got)

    @classmethod
    def ideal(cls, *, plugins: tuple[str, ...] = (), **rates_hz: float) -> "SensorParams":
        """Sensors with no noise, bias, quantisation or latency (truth at the update rates).

        Keyword arguments ``ahrs=``, ``gps=``, ... override rates, Hz.
        """
        names = cls(plugins=plugins).names
        unknown = set(rates_hz) - set(names)
        if unknown:
            raise ValueError(f"SensorParams.ideal: unknown sensor(s) {sorted(unknown)}")
        return cls(plugins=plugins, **{n: sensor_class(n).ideal_params(rates_hz.get(n))
                                       for n in names})


def _rebuild(plugins, groundspeed_scale, bias_steps, by_name) -> SensorParams:
    return SensorParams(plugins=plugins, groundspeed_scale=groundspeed_scale,
                        bias_steps=bias_steps, **by_name)


def with_rates(params: SensorParams, **rates_hz: float) -> SensorParams:
    """Copy of ``params`` with the update rate of some sensors changed (Hz)."""
    unknown = set(rates_hz) - set(params.names)
    if unknown:
        raise ValueError(f"with_rates: unknown sensor(s) {sorted(unknown)}")
    return params.replace(**{n: replace(params[n], rate_hz=r) for n, r in rates_hz.items()})


class SensorSuite:
    """The sensors of one run: the scheduler samples them, the navigator reads them.

    Parameters
    ----------
    params : SensorParams
        Sensor parameters; every sensor in ``params.names`` flies.
    seed : numpy.random.SeedSequence
        Source of every random number of the suite; split into one stream per sensor in the
        order of ``params.names`` (see the module docstring).

    Attributes
    ----------
    rates_hz : dict of str to float
        Update rate of each sensor, Hz; the scheduler calls :meth:`sample` at these rates.
    columns : tuple of (str, str)
        Telemetry columns of every sensor, in ``params.names`` order (:meth:`telemetry`).
    sensors : dict of str to Sensor
        The sensor instances.

    Notes
    -----
    Noise is drawn in blocks (:data:`~harness.fcc.sensors.base.NOISE_BLOCK_ROWS`); a sensor
    whose noise is all zero draws nothing.
    """

    def __init__(self, params: SensorParams, seed: np.random.SeedSequence) -> None:
        if not isinstance(params, SensorParams):
            raise ValueError(f"SensorSuite needs SensorParams, got {type(params).__name__}")
        if not isinstance(seed, np.random.SeedSequence):
            raise ValueError("SensorSuite seed must be a numpy.random.SeedSequence, "
                             f"got {type(seed).__name__}")
        self.params = params
        names = params.names
        steps: dict[str, list] = {n: [] for n in names}
        for b in params.bias_steps:
            steps[b.sensor].append(b)
        streams = seed.spawn(len(names))
        self.sensors = {n: sensor_class(n)(params[n], np.random.default_rng(s), steps[n], params)
                        for n, s in zip(names, streams)}
        self.rates_hz: dict[str, float] = {n: s.rate_hz for n, s in self.sensors.items()}
        self._sample = {n: s.sample for n, s in self.sensors.items()}
        #: ``sample("ahrs", truth)`` from the AHRS's truth only (the runner's 100 Hz hot path)
        self.sample_ahrs = self.sensors["ahrs"].sample_fields
        self._imu_fields = (self.sample_ahrs, self.sensors["accel"].sample_fields)
        self.columns = params.columns()
        seen: set[str] = set()
        for c, _ in self.columns:
            if c in seen:
                raise ValueError(f"telemetry column {c!r} is declared by two sensors")
            seen.add(c)
        self._tel = [math.nan] * len(self.columns)
        self._tel_slots = []
        self._tel_seen: list = [None] * len(self.sensors)
        i = 0
        for s in self.sensors.values():
            self._tel_slots.append((s, i, i + len(s.columns)))
            i += len(s.columns)

    def _unknown(self, name: str) -> ValueError:
        return ValueError(f"unknown sensor {name!r}; expected one of {list(self.sensors)}")

    def sample(self, name: str, truth) -> None:
        """Measure ``truth`` with sensor ``name``; the sample is delivered after its latency.

        Parameters
        ----------
        name : str
            A sensor of the run (``"ahrs"``, ``"gps"``, ``"altimeter"``, ``"airspeed"``, ...).
        truth : Truth
            True state at the sampling instant (``truth.t_s``).
        """
        try:
            fn = self._sample[name]
        except KeyError:
            raise self._unknown(name) from None
        try:
            fn(truth)
        except Exception as exc:
            raise SensorError(f"{_where(self.sensors[name])} raised at t = {truth.t_s:.2f} s "
                              f"measuring: {type(exc).__name__}: {exc}") from exc

    def sample_imu(self, t_s: float, phi_rad: float, theta_rad: float, psi_rad: float,
                   p_rad_s: float, q_rad_s: float, r_rad_s: float, v_north_m_s: float,
                   v_east_m_s: float, v_down_m_s: float, ax_m_s2: float, ay_m_s2: float,
                   az_m_s2: float) -> None:
        """``sample("ahrs", truth)`` and ``sample("accel", truth)`` from just the truth they
        measure (the runner's 100 Hz hot path; the values of
        :meth:`harness.jsbsim.adapter.JSBSimIO.imu_truth`, in its order and units)."""
        ahrs, accel = self._imu_fields
        ahrs(t_s, phi_rad, theta_rad, psi_rad, p_rad_s, q_rad_s, r_rad_s, v_north_m_s,
             v_east_m_s, v_down_m_s)
        accel(t_s, ax_m_s2, ay_m_s2, az_m_s2)

    def latest(self, name: str, t_s: float):
        """Newest sample of sensor ``name`` delivered by ``t_s`` (after latency), or None.

        Returns
        -------
        AhrsSample, GpsFix, AltimeterSample, AirspeedSample, a user sensor's sample or None
            ``sample.t_s`` is the instant the sample describes, not its delivery time.
        """
        try:
            sensor = self.sensors[name]
        except KeyError:
            raise self._unknown(name) from None
        queue = sensor.queue
        if queue and queue[0][0] <= t_s + TIME_EPS_S:   # something new (else: no call)
            return sensor.latest(t_s)
        return sensor.delivered

    def telemetry(self, t_s: float) -> list:
        """Values of :attr:`columns` from each sensor's newest sample delivered by ``t_s``.

        A sensor with no sample yet, or whose ``telemetry`` returns None (GPS: an invalid
        fix), keeps its previous values (NaN before the first). The list is reused: copy it.
        """
        out = self._tel
        seen = self._tel_seen
        limit = t_s + TIME_EPS_S
        for k, (sensor, i, j) in enumerate(self._tel_slots):
            queue = sensor.queue
            try:
                s = sensor.latest(t_s) if queue and queue[0][0] <= limit else sensor.delivered
                if s is not seen[k]:                 # a sample not logged yet
                    seen[k] = s
                    v = sensor.telemetry(s)
                    if v is not None:
                        # one value per column (a value that is not a number is named by
                        # the telemetry writer)
                        if type(v) is not tuple and not isinstance(v, (tuple, list)):
                            raise self._telemetry_length_error(
                                sensor, f"{type(v).__name__} {v!r:.40} (not a tuple)", t_s)
                        if len(v) != j - i:
                            raise self._telemetry_length_error(sensor, f"{len(v)} value(s)",
                                                               t_s)
                        out[i:j] = v
            except SensorOutputError:
                raise
            except Exception as exc:
                raise SensorError(f"{_where(sensor)} raised at t = {t_s:.2f} s delivering or "
                                  f"logging a sample: {type(exc).__name__}: {exc}") from exc
        return out

    @staticmethod
    def _telemetry_length_error(sensor, got: str, t_s: float) -> "SensorOutputError":
        """``got``: how many values ``telemetry()`` returned, or what it returned if that was
        not a tuple or list (a bare number for a one-column sensor)."""
        cols = [c[0] for c in sensor.columns]
        return SensorOutputError(
            f"{_where(sensor)}: telemetry() must return a tuple of one value per column it "
            f"declares ({len(cols)}: {', '.join(cols)}), got {got} at t = {t_s:.2f} s")

    def value_error(self, column: str, got: str, t_s: float) -> "SensorOutputError | None":
        """The error for a value that is not a number in ``column`` of a sensor (None: no
        sensor has that column), naming the sensor and the time."""
        for sensor, _, _ in self._tel_slots:
            if any(c[0] == column for c in sensor.columns):
                return SensorOutputError(
                    f"{_where(sensor)}: telemetry() must return numbers, got {got} for its "
                    f"column {column!r} at t = {t_s:.2f} s")
        return None

    def telemetry_last(self) -> list:
        """The values :meth:`telemetry` returned last (NaN before the first call)."""
        return self._tel
