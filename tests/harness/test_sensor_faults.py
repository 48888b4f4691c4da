"""A user sensor that breaks its contract in flight: it raises, its ``telemetry`` returns the
wrong number of values or a value that is not a number, its parameters' check raises
TypeError. The error names the sensor, its class and the time; the run's files keep what was
flown. Before: a traceback naming neither, numpy's "could not broadcast (72,) into (73,)",
and two sensors wrong by +1 and -1 shifted every column between them without a word."""
import json
import sys

import pytest

from harness.api import load_run, run_scenario
from harness.fcc.sensors.suite import SensorError, SensorOutputError

#: Two-column sensors at 20 Hz; each breaks on its 21st sample (t = 1.00 s) as named.
SENSORS = '''
from dataclasses import dataclass
from harness.fcc.sensors import Sensor, register_sensor

@dataclass(frozen=True, slots=True)
class Par:
    rate_hz: float = 20.0
    latency_s: float = 0.0
    def __post_init__(self):
        if self.rate_hz > 50:
            raise TypeError("rate_hz above 50 Hz")

@dataclass(frozen=True, slots=True)
class Samp:
    t_s: float
    alt_msl_m: float

class _Faulty(Sensor):
    params_type = Par
    noise_width = 0
    bias_fields = ()
    fault = ""
    def setup(self):
        self.n = 0
    def measure(self, truth):
        self.n += 1
        if self.n > 20 and self.fault == "raise":
            raise RuntimeError("sensor bug")
        return Samp(truth.t_s, truth.alt_msl_m)
    def telemetry(self, s):
        if s.t_s < 1.0 - 1e-9 or self.fault == "raise":
            return (s.t_s, s.alt_msl_m)
        return {"short": (s.t_s,), "long": (s.t_s, s.alt_msl_m, 0.0),
                "text": (s.t_s, "high"), "bare": s.alt_msl_m}[self.fault]

# Fraise, Fshort, Flong, Ftext, Fbare: one class each (a scenario names them module:Class)
for _fault in ("raise", "short", "long", "text", "bare"):
    _name = "f" + _fault
    globals()[_name.capitalize()] = register_sensor(type(_name.capitalize(), (_Faulty,), {
        "name": _name, "fault": _fault, "__module__": __name__,
        "columns": ((f"{_name}_t_s", "f8"), (f"{_name}_alt_msl_m", "f8"))}))
'''
DURATION = {"sim.duration_s": 3.0}
FAULT_T_S = 1.0


@pytest.fixture
def sensor_module(tmp_path, monkeypatch):
    (tmp_path / "faultysensors.py").write_text(SENSORS)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "faultysensors"
    from harness.fcc.sensors.registry import unregister_sensor
    for n in ("fraise", "fshort", "flong", "ftext", "fbare"):
        unregister_sensor(n)
    sys.modules.pop("faultysensors", None)


def _fly(tmp_path, module, *names, **extra):
    return run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False, overrides={
        **DURATION, "sensors.plugins": [f"{module}:{n.capitalize()}" for n in names], **extra})


def _kept_until_fault(tmp_path):
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert meta["status"] == "error"
    t = load_run(tmp_path / "run").telemetry["t_s"]
    assert t.iloc[-1] == pytest.approx(FAULT_T_S - 0.02)     # the 50 Hz rows before it
    return meta


def test_a_sensor_that_raises_is_named_with_its_time(sensor_module, tmp_path):
    with pytest.raises(SensorError) as info:
        _fly(tmp_path, sensor_module, "fraise")
    assert str(info.value) == (f"sensor 'fraise' (faultysensors.Fraise) raised at t = "
                               f"{FAULT_T_S:.2f} s measuring: RuntimeError: sensor bug")
    assert isinstance(info.value.__cause__, RuntimeError)
    _kept_until_fault(tmp_path)


@pytest.mark.parametrize("names, said", [
    (["fshort"], "sensor 'fshort' (faultysensors.Fshort): telemetry() must return a tuple of "
                 "one value per column it declares (2: fshort_t_s, fshort_alt_msl_m), got 1 "
                 "value(s) at t = 1.00 s"),
    # a bare number was "raised ... TypeError: object of type 'float' has no len()", exit 3
    (["fbare"], "sensor 'fbare' (faultysensors.Fbare): telemetry() must return a tuple of "
                "one value per column it declares (2: fbare_t_s, fbare_alt_msl_m), got float "),
    # -1 and +1 in the same row: the row's length was right and every column between the
    # two sensors moved by one
    (["fshort", "flong"], "sensor 'fshort' (faultysensors.Fshort): telemetry() must return"),
    # the telemetry writer's "telemetry column ...: expected a number" named no sensor
    (["ftext"], "sensor 'ftext' (faultysensors.Ftext): telemetry() must return numbers, got "
                "str 'high' for its column 'ftext_alt_msl_m' at t = 1.00 s"),
], ids=["short", "bare-number", "short-and-long", "not-a-number"])
def test_sensor_telemetry_outside_its_columns_is_said_naming_them(sensor_module, tmp_path,
                                                                  names, said):
    with pytest.raises(ValueError) as info:
        _fly(tmp_path, sensor_module, *names)
    assert said in str(info.value)
    assert isinstance(info.value, SensorOutputError)
    _kept_until_fault(tmp_path)


#: Sensors that break the telemetry layout when the run is set up.
LAYOUT = '''
from dataclasses import dataclass
from harness.fcc.sensors import Sensor

@dataclass(frozen=True, slots=True)
class Par:
    rate_hz: float = 10.0
    latency_s: float = 0.0

class _Base(Sensor):
    params_type = Par
    def measure(self, truth):
        return (truth.t_s, truth.tas_m_s)
    def telemetry(self, s):
        return s

class Dup(_Base):
    name = "dup"
    columns = (("dup_t_s", "f8"), ("tas_m_s", "f8"))

class Twin(_Base):
    name = "twin"
    columns = (("twin_t_s", "f8"), ("dup_t_s", "f8"))

class Count(_Base):
    name = "count"
    columns = (("count_t_s", "f8"), ("count_n", "i8"))
'''


@pytest.fixture
def layout_module(tmp_path, monkeypatch):
    (tmp_path / "layoutsensors.py").write_text(LAYOUT)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "layoutsensors"
    from harness.fcc.sensors.registry import unregister_sensor
    for n in ("dup", "twin", "count"):
        try:
            unregister_sensor(n)
        except (KeyError, ValueError):
            pass
    sys.modules.pop("layoutsensors", None)


@pytest.mark.parametrize("names, said", [
    (["Dup"], "sensor 'dup' declares 'tas_m_s', already a flight column"),
    (["Dup", "Twin"], "sensor 'twin' declares 'dup_t_s', already a column of sensor 'dup'"),
    # NaN before the first sample became -2**63 in an integer column (True in a boolean one)
    (["Count"], "layoutsensors.Count.columns must be a non-empty tuple of (name, kind) with "
                "kind in ('f8',)"),
], ids=["flight-column", "two-sensors", "integer-column"])
def test_a_sensor_column_layout_that_cannot_be_logged_is_refused_naming_it(
        layout_module, tmp_path, names, said):
    from harness.config.scenario import ScenarioError
    with pytest.raises(ScenarioError) as info:
        run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False, overrides={
            **DURATION, "sensors.plugins": [f"{layout_module}:{n}" for n in names]})
    assert said in str(info.value)
    assert "'sensors.plugins" in str(info.value)
    # the folder the run would have written is not left behind, empty
    assert not (tmp_path / "run").exists()


def test_a_refused_run_removes_only_a_folder_it_made_and_only_empty(layout_module, tmp_path):
    from harness.config.scenario import ScenarioError
    bad = {**DURATION, "sensors.plugins": [f"{layout_module}:Dup"]}
    runs = tmp_path / "runs"
    with pytest.raises(ScenarioError):          # a default-named run folder under runs_dir
        run_scenario("straight_108m", runs_dir=runs, plots=False, overrides=bad)
    assert list(runs.iterdir()) == []
    mine = tmp_path / "mine"                    # a folder that was there before stays
    mine.mkdir()
    (mine / "notes.txt").write_text("the user's")
    with pytest.raises(ScenarioError):
        run_scenario("straight_108m", out_dir=mine, plots=False, overrides=bad)
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ScenarioError):
        run_scenario("straight_108m", out_dir=empty, plots=False, overrides=bad)
    assert empty.is_dir() and list(empty.iterdir()) == []


def test_a_sensor_parameter_check_raising_typeerror_names_the_table(sensor_module, tmp_path):
    from harness.config.scenario import ScenarioError
    with pytest.raises(ScenarioError) as info:
        _fly(tmp_path, sensor_module, "fraise", **{"sensors.fraise.rate_hz": 100.0})
    assert ("field 'sensors.fraise': expected values the component accepts, got TypeError: "
            "rate_hz above 50 Hz") in str(info.value)


@pytest.mark.parametrize("sensor, field, value, bound", [
    ("gps", "north_m", 20000.0, "10000"),            # flew; 1e7 m a latitude of 123 deg
    ("ahrs", "phi_rad", 100.0, "3.14159"),
    ("airspeed", "tas_m_s", 1e6, "100"),
    ("ahrs", "p_rad_s", -11.0, "10"),
])
def test_a_bias_step_beyond_what_a_static_bias_may_be_is_refused(sensor, field, value, bound):
    from harness.config.scenario import ScenarioError, load_scenario
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight_108m", {"sensors.bias_steps": [
            {"t_s": 1.0, "sensor": sensor, "field": field, "value": value}]})
    assert f"BiasStep.value for {sensor}.{field} must be at most {bound} in magnitude" \
        in str(info.value)
