"""Sensor models of the flight control computer (thesis Appendix A, "Sensors Block").

Three units flew on the YAK-54 (section 6.4, Appendix A Table 6): a MEMS AHRS with an
integrated GPS (attitude, body rates and NED velocity at 100 Hz, position at 4 Hz), an
RC-ALTPro3 barometric altimeter (10 Hz), and a pitot-static airspeed that the thesis does not
specify but the navigator needs to dead-reckon through a GPS outage.

One room per sensor, one protocol, one registry:

* :mod:`~harness.fcc.sensors.base` — the protocol (:class:`Sensor`) and shared helpers
  (:func:`quantise`, :class:`NoiseBlocks`, :data:`TIME_EPS_S`, tangent-plane lat/lon);
* :mod:`~harness.fcc.sensors.ahrs`, :mod:`~.gps`, :mod:`~.altimeter`, :mod:`~.airspeed`,
  :mod:`~.accelerometer` (the AHRS's accelerometer triad, body specific force) — one model each, with its parameter dataclass;
* :mod:`~harness.fcc.sensors.registry` — :func:`register_sensor`, the built-ins in seed order;
* :mod:`~harness.fcc.sensors.suite` — :class:`SensorParams`, :class:`BiasStep`,
  :class:`SensorSuite`.

Where the thesis gives a number it is used, and the docstring says so. Noise levels and
latencies are not in the thesis; the defaults are documented engineering values.
:meth:`SensorParams.ideal` gives a suite with no error at all. A user sensor:
``docs/extending.md``, "Your own sensor".
"""
from harness.fcc.sensors.accelerometer import Accelerometer, AccelerometerParams
from harness.fcc.sensors.ahrs import Ahrs, AhrsParams
from harness.fcc.sensors.airspeed import Airspeed, AirspeedParams
from harness.fcc.sensors.altimeter import Altimeter, AltimeterParams
from harness.fcc.sensors.base import (NOISE_BLOCK_ROWS, TIME_EPS_S, NoiseBlocks, Sensor,
                                      check_finite, check_nonneg, check_rate, check_triple,
                                      check_windows, in_windows, latlon_scale_m,
                                      latlon_to_ned_offset, ned_offset_to_latlon, quantise)
from harness.fcc.sensors.gps import Gps, GpsParams
from harness.fcc.sensors.registry import (BUILTIN_SENSORS, ENTRY_POINT_GROUP, load_plugin,
                                          register_sensor, registered, sensor_class,
                                          unregister_sensor)
from harness.fcc.sensors.suite import BiasStep, SensorParams, SensorSuite, with_rates

__all__ = [
    "Accelerometer", "AccelerometerParams", "Ahrs", "AhrsParams", "Airspeed", "AirspeedParams", "Altimeter", "AltimeterParams",
    "BUILTIN_SENSORS", "BiasStep", "ENTRY_POINT_GROUP", "Gps", "GpsParams", "NOISE_BLOCK_ROWS",
    "NoiseBlocks", "Sensor", "SensorParams", "SensorSuite", "TIME_EPS_S", "check_finite",
    "check_nonneg", "check_rate", "check_triple", "check_windows", "in_windows",
    "latlon_scale_m", "latlon_to_ned_offset", "load_plugin", "ned_offset_to_latlon",
    "quantise", "register_sensor", "registered", "sensor_class", "unregister_sensor",
    "with_rates",
]
