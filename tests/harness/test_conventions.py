"""Conventions shared by every output: heading/course angles in (−π, π], and the same metric
values from a run's result and from its directory."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from harness.api import load_run, run_scenario
from harness.sim import logs

#: Headings and courses of the telemetry (harness.sim.telemetry's docstring).
ANGLE_COLUMNS = ("psi_rad", "chi_rad", "chip_rad", "nav_psi_rad", "nav_chi_rad")
#: In still air and wings level, heading and course differ by the sideslip only: a few
#: degrees at most on the straight leg (the test is about a 2π offset, 360 deg).
CRAB_TOL_RAD = math.radians(5.0)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    # straight_108m flies north (χp = 0) from the right of the path, so its heading
    # crosses 0: JSBSim's ψ reads just under 2π there, χ just under 0. Flown without the
    # yaw channel: coordinated, the course closes on 0 from one side (max χ −0.002 rad) and
    # only the heading would cross.
    out = tmp_path_factory.mktemp("conv") / "run"
    return run_scenario("straight_108m", out_dir=out, plots=False,
                        overrides={"sim.duration_s": 20.0, "autopilot.loops.yaw.mode": "off"})


def test_heading_and_course_angles_share_one_range(straight):
    tel = load_run(straight.out_dir).telemetry
    for c in ANGLE_COLUMNS:
        v = tel[c].to_numpy(float)
        v = v[np.isfinite(v)]
        assert v.size, c
        assert np.all((v > -math.pi) & (v <= math.pi)), (c, v.min(), v.max())
    # the run must cross north, or the check above proves nothing about the wrap
    assert (tel["chi_rad"] < 0).any() and (tel["chi_rad"] > 0).any()
    # heading next to course without any wrap: ψ − χ is the crab angle, not ±2π
    assert np.max(np.abs(tel["psi_rad"] - tel["chi_rad"])) < CRAB_TOL_RAD
    assert np.max(np.abs(tel["nav_psi_rad"] - tel["chi_rad"])) < CRAB_TOL_RAD


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def test_run_result_and_run_directory_give_the_same_metrics(tmp_path):
    # 4 s is before straight_108m settles within 10 m (about 6.5 s): settle_time_10m_s is
    # undefined, NaN in the run and null in metrics.json
    res = run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False,
                       overrides={"sim.duration_s": 4.0})
    got, back = res.metrics, load_run(res.out_dir).metrics
    assert set(got) == set(back)
    differ = {k: (got[k], back[k]) for k in got if not _same(got[k], back[k])}
    assert not differ
    # the file says null where the run had NaN: both sides read it as a float NaN
    raw = json.loads((res.out_dir / logs.METRICS_FILE).read_text())
    nulls = [k for k, v in raw.items() if v is None]
    assert "settle_time_10m_s" in nulls
    assert all(isinstance(got[k], float) and math.isnan(got[k]) for k in nulls)
    assert not any(isinstance(v, np.generic) for v in got.values())


def test_metric_values_normalises_numpy_and_non_finite():
    m = logs.metric_values({"a": np.float64(1.5), "b": None, "c": math.inf, "d": np.int64(3),
                            "status": "completed", "e": np.nan})
    assert m["a"] == 1.5 and type(m["a"]) is float
    assert math.isnan(m["b"]) and math.isnan(m["c"]) and math.isnan(m["e"])
    assert m["d"] == 3 and type(m["d"]) is int and m["status"] == "completed"
