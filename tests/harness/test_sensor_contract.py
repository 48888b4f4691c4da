"""The sensor contract, run on every registered sensor and on the worked example of
docs/extending.md ("Your own sensor"), whose code is read from that page; and the example
flown from a scenario."""
from __future__ import annotations

import math
import re
import sys

import numpy as np
import pandas as pd
import pytest

from harness.config.scenario import ScenarioError, load_scenario
from harness.fcc.sensors import (BUILTIN_SENSORS, SensorParams, SensorSuite, registered,
                                 sensor_class, unregister_sensor)
from harness.config.engine import to_plain
from harness.sim.scheduler import Scheduler
from tests.harness.run_helpers import fly
from tests.harness.test_sensors import make_truth

from harness import resources

#: Module name the example is written under (on a tmp_path put on sys.path).
EXAMPLE_MODULE = "mybaro"
EXAMPLE_SENSOR = "baro2"
#: Base step of the contract's scheduler check, s (the scenarios' default).
DT_S = 0.005
#: Times are built from integer ticks; they agree to rounding only.
TIME_TOL_S = 1e-9


def example_source() -> str:
    """The first python block under '## Your own sensor' of docs/extending.md."""
    doc = (resources.docs_dir() / "extending.md").read_text()
    section = doc.split("## Your own sensor", 1)[1].split("\n## ", 1)[0]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m, "docs/extending.md: no python block under '## Your own sensor'"
    return m.group(1)


@pytest.fixture(scope="module")
def user_sensor(tmp_path_factory):
    """The documented example, importable as ``mybaro``; unregistered afterwards."""
    folder = tmp_path_factory.mktemp("plugin")
    (folder / f"{EXAMPLE_MODULE}.py").write_text(example_source())
    sys.path.insert(0, str(folder))
    try:
        assert SensorParams(plugins=(EXAMPLE_MODULE,)).names[-1] == EXAMPLE_SENSOR
        yield sys.modules[EXAMPLE_MODULE]
    finally:
        unregister_sensor(EXAMPLE_SENSOR)
        sys.modules.pop(EXAMPLE_MODULE, None)
        sys.path.remove(str(folder))


CONTRACT_SENSORS = tuple(dict.fromkeys(registered() + (EXAMPLE_SENSOR,)))


@pytest.fixture(params=CONTRACT_SENSORS)
def sensor_name(request, user_sensor):
    return request.param


def _suite(name, params=None, seed=1) -> SensorSuite:
    kw = {} if params is None else {name: params}
    plugins = () if name in BUILTIN_SENSORS else (EXAMPLE_MODULE,)
    return SensorSuite(SensorParams(plugins=plugins, **kw), np.random.SeedSequence(seed))


def _truth(t_s):
    # a slowly changing state, so that samples of different instants differ
    return make_truth(t_s, alt_msl_m=500.0 + 2.0 * t_s, phi_rad=0.1 + 0.01 * t_s,
                      tas_m_s=35.0 + 0.1 * t_s)


def _samples(suite, name, n):
    rate = suite.rates_hz[name]
    out = []
    for k in range(n):
        t = k / rate
        suite.sample(name, _truth(t))
        out.append(suite.latest(name, t + 10.0))
    return out


def test_contract_deterministic_for_a_seed(sensor_name):
    a = [repr(s) for s in _samples(_suite(sensor_name, seed=3), sensor_name, 60)]
    b = [repr(s) for s in _samples(_suite(sensor_name, seed=3), sensor_name, 60)]
    c = [repr(s) for s in _samples(_suite(sensor_name, seed=4), sensor_name, 60)]
    assert a == b
    assert a != c          # every sensor is noisy by default, so another seed shows


def test_contract_delivers_after_its_latency(sensor_name):
    s = _suite(sensor_name)
    latency = s.sensors[sensor_name].latency_s
    assert latency > 0.0                  # the defaults state a delay
    t0 = 1.0
    s.sample(sensor_name, _truth(t0))
    assert s.latest(sensor_name, t0 + latency - 1e-6) is None
    got = s.latest(sensor_name, t0 + latency)
    assert got is not None and got.t_s == t0     # time of validity, not of delivery


def test_contract_ideal_parameters_give_truth(sensor_name):
    cls = sensor_class(sensor_name)
    s = _suite(sensor_name, cls.ideal_params())
    for t in (0.0, 0.5, 3.25):
        tr = _truth(t)
        s.sample(sensor_name, tr)
        got = s.latest(sensor_name, t)     # no latency
        for field, want in cls.ideal_sample(tr).items():
            v = getattr(got, field)
            if isinstance(want, bool):
                assert v is want, field
            else:
                assert v == pytest.approx(want, rel=1e-12, abs=1e-12), field


def test_contract_rate_honoured_on_the_tick_grid(sensor_name):
    s = _suite(sensor_name)
    rate = s.sensors[sensor_name].params.rate_hz
    assert s.rates_hz[sensor_name] == rate
    sched = Scheduler(DT_S, s.rates_hz)
    times = []
    for tick in range(sched.ticks(3.0) + 1):
        if sched.due(sensor_name, tick):
            t = tick * DT_S
            s.sample(sensor_name, _truth(t))
            got = s.latest(sensor_name, t + 10.0)
            times.append(got.t_s)
    assert np.allclose(np.diff(times), 1.0 / rate, atol=TIME_TOL_S, rtol=0)
    assert len(times) == int(round(3.0 * rate)) + 1


def test_contract_columns_filled(sensor_name):
    s = _suite(sensor_name)
    cls = sensor_class(sensor_name)
    values = s.telemetry(0.0)
    assert len(values) == len(s.columns) and all(math.isnan(v) for v in values)
    s.sample(sensor_name, _truth(0.0))
    values = s.telemetry(10.0)
    names = [c[0] for c in s.columns]
    mine = [values[names.index(c)] for c, _ in cls.columns]
    assert all(math.isfinite(v) for v in mine)
    assert mine[0] == 0.0        # the first column of every sensor: the sample's time


def test_spawn_keeps_the_builtin_streams():
    # SeedSequence.spawn(n) children depend only on their index: five streams (four
    # built-ins and a user sensor) start with the four that spawn(4) gave before.
    four = [np.random.default_rng(c).standard_normal(5).tolist()
            for c in np.random.SeedSequence(11).spawn(4)]
    five = [np.random.default_rng(c).standard_normal(5).tolist()
            for c in np.random.SeedSequence(11).spawn(5)]
    assert five[:4] == four


def test_builtin_samples_unchanged_by_a_user_sensor(user_sensor):
    base = SensorSuite(SensorParams(), np.random.SeedSequence(2))
    more = SensorSuite(SensorParams(plugins=(EXAMPLE_MODULE,)), np.random.SeedSequence(2))
    assert more.params.names == BUILTIN_SENSORS + (EXAMPLE_SENSOR,)
    for name in BUILTIN_SENSORS:
        assert [repr(x) for x in _samples(base, name, 40)] == \
               [repr(x) for x in _samples(more, name, 40)]


def test_user_sensor_stuck_fault_and_bias_step(user_sensor):
    p = user_sensor.Baro2Params(noise_std_m=0.5, quantum_m=0.0, latency_s=0.0,
                                stuck_from_s=1.0)
    from harness.fcc.sensors import BiasStep
    sp = SensorParams(plugins=(EXAMPLE_MODULE,), baro2=p,
                      bias_steps=(BiasStep(0.5, EXAMPLE_SENSOR, "alt_msl_m", 100.0),))
    s = SensorSuite(sp, np.random.SeedSequence(5))
    out = _samples(s, EXAMPLE_SENSOR, 40)              # 0 .. 1.95 s at 20 Hz
    err = [x.alt_msl_m - _truth(x.t_s).alt_msl_m for x in out]
    assert all(abs(e) < 5 * 0.5 for e in err[:10])     # before the step: noise only
    assert all(abs(e - 100.0) < 5 * 0.5 for e in err[10:20])
    stuck = [x.alt_msl_m for x in out if x.t_s >= 1.0]
    assert len(set(stuck)) == 1 and len(stuck) == 20   # frozen from 1.0 s on


def test_user_sensor_table_validated_with_its_field_names(user_sensor):
    base = {"sensors.plugins": [EXAMPLE_MODULE]}
    with pytest.raises(ScenarioError, match=r"'sensors\.baro2\.nosie_std_m'.*unknown key"):
        load_scenario("straight_108m", {**base, "sensors.baro2.nosie_std_m": 1.0})
    with pytest.raises(ScenarioError, match=r"'sensors\.baro2(\.noise_std_m)?'.*Baro2Params\.noise_std_m"):
        load_scenario("straight_108m", {**base, "sensors.baro2.noise_std_m": -1.0})
    with pytest.raises(ScenarioError, match=r"'sensors\.baro2\.rate_hz'.*divides the base rate"):
        load_scenario("straight_108m", {**base, "sensors.baro2.rate_hz": 30.0})
    with pytest.raises(ScenarioError, match=r"'sensors\.plugins\.0'.*nosuchmodule"):
        load_scenario("straight_108m", {"sensors.plugins": ["nosuchmodule"]})
    sc = load_scenario("straight_108m", {**base, "sensors.baro2.bias_m": 1.5})
    assert sc.sensors.baro2.bias_m == 1.5
    assert to_plain(sc)["sensors"]["baro2"]["bias_m"] == 1.5
    # registered but not named by this scenario: it does not fly
    assert EXAMPLE_SENSOR not in load_scenario("straight_108m").sensors.names


#: Flown case: 100 s of straight_108m; the example at 20 Hz with 0.5 m noise and a 2 m bias,
#: a bias step to 5 m at 90 s.
FLOWN_S = 100.0
RATE_HZ, LATENCY_S, STD_M, BIAS_M, STEP_T_S, STEP_M = 20.0, 0.04, 0.5, 2.0, 90.0, 5.0


def test_user_sensor_flies_from_a_scenario(user_sensor, tmp_path):
    ov = {"sensors.plugins": [EXAMPLE_MODULE], "sensors.baro2.rate_hz": RATE_HZ,
          "sensors.baro2.latency_s": LATENCY_S, "sensors.baro2.noise_std_m": STD_M,
          "sensors.baro2.bias_m": BIAS_M, "sensors.baro2.quantum_m": 0.0,
          "sensors.bias_steps": [{"t_s": STEP_T_S, "sensor": EXAMPLE_SENSOR,
                                  "field": "alt_msl_m", "value": STEP_M}]}
    with_it, res = fly(tmp_path / "with", duration_s=FLOWN_S, **{
        k.replace(".", "__"): v for k, v in ov.items()})
    without, _ = fly(tmp_path / "without", duration_s=FLOWN_S)
    assert res.status == "completed"
    a, b = without.telemetry, with_it.telemetry
    # shape and index first: the same rows, the example's columns appended
    assert list(b.columns) == list(a.columns) + ["baro2_sample_t_s", "baro2_alt_msl_m"]
    assert len(a) == len(b) and a["t_s"].equals(b["t_s"])
    # then values: every other column identical (the built-ins' streams did not move)
    differ = [c for c in a.columns if not a[c].equals(b[c])]
    assert differ == []

    # its rate and latency: at row time t the newest sample is the last k/20 s <= t - 0.04 s
    t = b["t_s"].to_numpy()
    ts = b["baro2_sample_t_s"].to_numpy()
    seen = ~np.isnan(ts)
    expected = np.floor((t[seen] - LATENCY_S) * RATE_HZ + 1e-6) / RATE_HZ
    assert np.allclose(ts[seen], expected, atol=TIME_TOL_S, rtol=0)
    assert np.isnan(ts[t < LATENCY_S - TIME_TOL_S]).all()
    assert np.allclose(np.diff(np.unique(ts[seen])), 1.0 / RATE_HZ, atol=TIME_TOL_S, rtol=0)

    # its noise against the truth at the instant each sample describes (rows exist on the
    # 50 Hz grid, so every second 20 Hz sample has its truth row)
    samples = b[["baro2_sample_t_s", "baro2_alt_msl_m"]].dropna().drop_duplicates()
    truth = b[["t_s", "alt_m"]]
    m = samples.merge(truth, left_on="baro2_sample_t_s", right_on="t_s")
    err = (m["baro2_alt_msl_m"] - m["alt_m"]).to_numpy()
    before = err[m["t_s"].to_numpy() < STEP_T_S - TIME_TOL_S]
    after = err[m["t_s"].to_numpy() >= STEP_T_S - TIME_TOL_S]
    n = len(before)
    assert n > 850
    # the sample std of n normal draws has relative standard error 1/sqrt(2(n-1)) (the
    # chi-square spread); accept 5 of those (about 12 % here): a noise 11x too large, or
    # none, fails
    assert abs(before.std(ddof=1) / STD_M - 1.0) < 5.0 / math.sqrt(2 * (n - 1))
    # the mean has standard error sigma/sqrt(n); accept 5 of those
    assert abs(before.mean() - BIAS_M) < 5.0 * STD_M / math.sqrt(n)
    assert abs(after.mean() - STEP_M) < 5.0 * STD_M / math.sqrt(len(after))
