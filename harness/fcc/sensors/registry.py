"""The one registry of sensor models: name -> :class:`~harness.fcc.sensors.base.Sensor` class.

The built-in sensors are registered here, in this fixed order (their seed streams are spawned
in it: never reorder, it changes every noise sample). To add a built-in sensor, write its
module beside the others and add one line below; a user sensor is registered from outside the
package, by :func:`register_sensor` in its own module, named in a scenario
(``[sensors] plugins = ["mypkg.mysensor"]``), or by an entry point of the group
:data:`ENTRY_POINT_GROUP` (``docs/extending.md``, "Your own sensor").
"""
from __future__ import annotations

import importlib
from importlib import metadata

from harness.fcc.sensors.accelerometer import Accelerometer
from harness.fcc.sensors.ahrs import Ahrs
from harness.fcc.sensors.airspeed import Airspeed
from harness.fcc.sensors.altimeter import Altimeter
from harness.fcc.sensors.base import Sensor, check_sensor_class
from harness.fcc.sensors.gps import Gps

#: Entry-point group through which an installed distribution registers sensors: each entry
#: point names a Sensor class (``mybaro = "mypkg.baro:Baro2"``).
ENTRY_POINT_GROUP = "yak54_harness.sensors"

_REGISTRY: dict[str, type[Sensor]] = {}
_entry_points_loaded = False


def register_sensor(cls: type[Sensor]) -> type[Sensor]:
    """Register a sensor class under ``cls.name`` (usable as a class decorator).

    Registering the same class again does nothing (a module imported twice, or re-executed
    under the same module and class name, is the same sensor). A name that another sensor
    already has is refused: a user sensor cannot replace a built-in (the navigator reads the
    built-ins by name and type; see ``docs/extending.md``).

    Raises
    ------
    ValueError
        If ``cls`` does not state the protocol (:func:`~harness.fcc.sensors.base.
        check_sensor_class`) or its name is taken.
    """
    check_sensor_class(cls)
    old = _REGISTRY.get(cls.name)
    if old is not None and old is not cls:
        same = (old.__module__, old.__qualname__) == (cls.__module__, cls.__qualname__)
        if not same or old in _BUILTINS:
            raise ValueError(f"sensor name {cls.name!r} is taken by {old.__module__}."
                             f"{old.__qualname__}; give {cls.__module__}.{cls.__qualname__} "
                             f"another name")
    _REGISTRY[cls.name] = cls
    return cls


def unregister_sensor(name: str) -> None:
    """Remove a user sensor (tests); the built-ins cannot be removed."""
    if name in BUILTIN_SENSORS:
        raise ValueError(f"sensor {name!r} is built in and cannot be unregistered")
    _REGISTRY.pop(name, None)


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            register_sensor(ep.load())
        except Exception as exc:
            raise ValueError(f"entry point {ep.name!r} = {ep.value!r} of group "
                             f"{ENTRY_POINT_GROUP!r}: {type(exc).__name__}: {exc}") from None


def registered() -> tuple[str, ...]:
    """Names of every registered sensor, built-ins first, in registration order."""
    _load_entry_points()
    return tuple(_REGISTRY)


def sensor_class(name: str) -> type[Sensor]:
    """The class registered under ``name``; ValueError naming the known sensors if none."""
    cls = _REGISTRY.get(name)
    if cls is None:
        _load_entry_points()
        cls = _REGISTRY.get(name)
    if cls is None:
        raise ValueError(f"unknown sensor {name!r}; expected one of {list(_REGISTRY)}")
    return cls


def load_plugin(spec: str) -> tuple[str, ...]:
    """Import a user sensor module and return the names of the sensors it provides.

    Parameters
    ----------
    spec : str
        ``"module:Class"`` (the class is registered here), or ``"module"`` (the module calls
        :func:`register_sensor` itself when imported; every sensor class defined in it that is
        registered is provided).

    Raises
    ------
    ImportError, AttributeError, ValueError
        The module cannot be imported, has no such class, or provides no sensor.
    """
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"a plugin is 'module' or 'module:Class', got {spec!r}")
    mod_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(mod_name)
    except (Exception, SystemExit) as exc:    # noqa: BLE001 - the user's module, one line
        from guidance.laws.registry import import_failure
        raise ImportError(import_failure(exc, mod_name)) from None
    if attr:
        cls = getattr(module, attr)
        register_sensor(cls)
        return (cls.name,)
    names = tuple(n for n, c in _REGISTRY.items() if c.__module__ == module.__name__)
    if not names:
        raise ValueError(f"module {mod_name!r} registers no sensor (call "
                         f"harness.fcc.sensors.register_sensor, or name 'module:Class')")
    return names


# -- the built-ins, in seed-stream order (never reorder) ---------------------------------------
_BUILTINS = (Ahrs, Gps, Altimeter, Airspeed, Accelerometer)   # accelerometer added last
for _cls in _BUILTINS:
    register_sensor(_cls)
#: Names of the built-in sensors, in the order their seed streams are spawned.
BUILTIN_SENSORS: tuple[str, ...] = tuple(c.name for c in _BUILTINS)
