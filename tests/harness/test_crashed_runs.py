"""A run that did not complete has no steady window, and a gate on it fails unless the gate
says otherwise (issue 9, "Crashed flights pass gates")."""
from __future__ import annotations

import math

import pytest

from harness import batch as sw
from harness.api import run_scenario
from harness.kpi import NOTES_KEY

#: An 80 m/s vertical gust 4.9 s into straight_108m: the load factor leaves [-2, 4] g at
#: 5.1 s. Before the fix its "steady" |ye| max (the last third of 5 s of reaching) was 34 m,
#: so a gate steady_ye_max_m <= 40 passed a crash.
GUST = {"disturbances.gusts": [{"start_s": 4.9, "rise_s": 1.0, "steady_s": 1.0,
                                "fall_s": 1.0, "magnitude_m_s": 80.0, "down": 1.0}]}
#: The issue's band gate.
BAND_M = 40.0
#: straight_108m's peak roll command is the law's ~25-29 deg; the 35 deg limit bounds it.
PHI_LIMIT_DEG = 35.0


@pytest.fixture(scope="module")
def gust_run(tmp_path_factory):
    res = run_scenario("straight_108m", out_dir=tmp_path_factory.mktemp("gust") / "run",
                       overrides=GUST, plots=False)
    assert res.status == "terminated" and "load factor" in res.reason, res.reason
    assert "at t = 5.1" in res.reason
    return res


def _row(res):
    return {"run_id": "gust", "group": "g", "scenario": "straight_108m",
            "status": res.status, **res.metrics}


def test_a_crashed_run_has_no_steady_kpis(gust_run):
    m = gust_run.metrics
    for k in ("steady_ye_max_m", "steady_ye_rms_m", "steady_ye_mean_abs_m",
              "settle_time_10m_s", "converged"):
        assert math.isnan(m[k]), (k, m[k])
        assert f"{k}: run terminated: no steady state" in m[NOTES_KEY]
    assert math.isfinite(m["max_abs_phi_ref_deg"])          # what it flew is still measured


def test_a_gate_on_a_crashed_run_fails(gust_run):
    band = sw.Gate("band", "steady_ye_max_m", "the 10 m band's gate of the issue", max=BAND_M)
    f = sw.evaluate_gates([_row(gust_run)], [band])
    assert [x.gate for x in f] == ["band"]
    assert "the run ended 'terminated'" in f[0].text()
    # a gate on something a crash still has fails as well, unless the gate allows the status
    phi = sw.Gate("phi", "max_abs_phi_ref_deg", "the roll limit", max=PHI_LIMIT_DEG)
    assert [x.gate for x in sw.evaluate_gates([_row(gust_run)], [phi])] == ["phi"]
    lenient = sw.Gate("phi", "max_abs_phi_ref_deg", "the roll limit", max=PHI_LIMIT_DEG,
                      allow_status=("completed", "terminated"))
    assert sw.evaluate_gates([_row(gust_run)], [lenient]) == []


def test_allow_status_in_a_sweep_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('''
name = "s"
scenarios = ["straight_108m"]
[[gates]]
name = "phi"
metric = "max_abs_phi_ref_deg"
max = 35.0
allow_status = ["terminated"]
reason = "the roll limit holds even in a run a gust ends"
''')
    g = sw.load_sweep(f).gates[0]
    assert g.allow_status == ("completed", "terminated")
    f.write_text(f.read_text().replace('["terminated"]', '["crashd"]'))
    with pytest.raises(ValueError, match="gates.0.allow_status"):
        sw.load_sweep(f)


def test_a_diverged_start_has_no_steady_rms(tmp_path):
    # --set initial.ye_m=1e6: the run ends on divergence at 0.26 s; its "steady rms" was
    # 987 944 m (the start offset itself), now it has none
    res = run_scenario("straight_108m", out_dir=tmp_path / "run",
                       overrides={"initial.ye_m": 1e6}, plots=False)
    assert res.status == "terminated" and "divergence" in res.reason
    assert math.isnan(res.metrics["steady_ye_rms_m"])


def _raises_before_the_run(scenario, overrides, out_dir):
    raise ValueError("KPI module 'mykpis': cannot import it: ImportError: not on this worker")


def test_a_run_that_fails_before_it_starts_says_why_in_its_folder(tmp_path):
    # a KPI module the worker cannot import: the journal said why, the run's folder was empty
    from harness.batch.executor import run_job
    out = tmp_path / "runs" / "0000-g"
    rec, stop = run_job(_raises_before_the_run, "straight_108m", {}, str(out), {})
    assert rec["status"] == "error" and not stop
    assert "not on this worker" in rec["reason"]
    log_text = (out / "run.log").read_text()
    assert "ERROR" in log_text and "the run did not start: ValueError: KPI module 'mykpis'" \
        in log_text
    assert sorted(p.name for p in out.iterdir()) == ["run.log"]
