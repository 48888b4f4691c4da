"""Sweep files, grid expansion, failure recording and KPI gates (harness/batch/).

The machinery tests use stand-in jobs (module-level functions, so ``spawn`` workers can import
them) that return, raise, kill their process or hang; one small real sweep on JSBSim checks
that a deliberately worsened law fails a gate and that a terminated run is recorded.
"""
from __future__ import annotations

import math
import os
import signal
import time
from pathlib import Path

import pandas as pd
import pytest

from harness import batch as sw
from harness.thesis.targets import TARGETS

#: Wall-clock limit of the stand-in "hang" job in the timeout test, s: long enough that
#: spawning a worker (a few seconds of imports on a loaded machine) never trips it falsely.
HANG_TIMEOUT_S = 3.0


def _sweep(**raw) -> sw.Sweep:
    base = {"name": "t", "scenarios": ["straight_108m"]}
    base.update(raw)
    return sw.sweep_from_dict(base, file="t.toml")


# ------------------------------------------------------------------------------ format
def test_grid_is_full_factorial_and_zip_is_paired():
    s = _sweep(scenarios=[], grids=[
        {"name": "g", "scenarios": ["straight_108m", "straight_500m"],
         "params": {"initial.ye_m": [100.0, -100.0, 300.0],
                    "sensors.groundspeed_scale": [0.9, 1.1]},
         "set": {"sim.duration_s": 5.0}},
        {"name": "z", "scenarios": ["straight_500m"], "mode": "zip",
         "params": {"initial.ye_m": [100.0, -100.0], "sensors.groundspeed_scale": [0.9, 1.1]}},
    ])
    runs = s.runs()
    g = [r for r in runs if r.group == "g"]
    z = [r for r in runs if r.group == "z"]
    assert len(g) == 2 * 3 * 2          # scenarios x ye x scale
    assert len(z) == 2                  # paired, not 2 x 2
    assert [(r.overrides["initial.ye_m"], r.overrides["sensors.groundspeed_scale"])
            for r in z] == [(100.0, 0.9), (-100.0, 1.1)]
    combos = {(r.scenario, r.overrides["initial.ye_m"], r.overrides["sensors.groundspeed_scale"])
              for r in g}
    assert len(combos) == 12
    assert all(r.overrides["sim.duration_s"] == 5.0 for r in g)
    assert len({r.run_id for r in runs}) == len(runs)


def test_listed_scenarios_run_once_with_defaults():
    s = _sweep(scenarios=["straight_108m", "straight_500m"], defaults={"sim.seed": 7})
    runs = s.runs()
    assert [(r.group, r.scenario) for r in runs] == [("scenarios", "straight_108m"),
                                                     ("scenarios", "straight_500m")]
    assert all(r.scenario_overrides == {"sim.seed": 7} for r in runs)


def test_wind_speed_and_direction_become_ned_components():
    # meteorological: a wind FROM the east (90 deg) moves the air west: wind_e = -speed
    ov = sw.expand_derived({"wind.speed_m_s": 4.0, "wind.from_deg": 90.0})
    assert ov["disturbances.wind_e_m_s"] == pytest.approx(-4.0)
    assert ov["disturbances.wind_n_m_s"] == pytest.approx(0.0, abs=1e-12)
    ov = sw.expand_derived({"wind.speed_m_s": 10.0, "wind.from_deg": 225.0})   # from SW
    assert ov["disturbances.wind_n_m_s"] == pytest.approx(10.0 / math.sqrt(2))
    assert ov["disturbances.wind_e_m_s"] == pytest.approx(10.0 / math.sqrt(2))
    assert "wind.speed_m_s" not in ov


@pytest.mark.parametrize("raw, match", [
    ({"bogus": 1}, r"t\.toml: field 'bogus': expected a known key"),
    ({"grids": [{"name": "g", "scenarios": ["straight_108m"], "sweep": {}}]},
     r"field 'grids\.0\.sweep': expected a known key"),
    ({"grids": [{"name": "g", "scenarios": ["straight_108m"], "mode": "latin"}]},
     r"field 'grids\.0\.mode': expected one of 'grid', 'zip'"),
    ({"grids": [{"name": "g", "scenarios": ["straight_108m"], "mode": "zip",
                 "params": {"initial.ye_m": [1.0, 2.0], "sim.seed": [1]}}]},
     r"field 'grids\.0\.params': expected arrays of one length"),
    ({"grids": [{"name": "g", "scenarios": ["straight_108m"],
                 "params": {"initial.ye_m": []}}]},
     r"field 'grids\.0\.params\.initial\.ye_m': expected a non-empty array"),
    ({"gates": [{"name": "x", "metric": "settle_time_10m_s", "max": 1.0}]},
     r"field 'gates\.0\.reason': expected a value"),
    ({"gates": [{"name": "x", "metric": "settle_time_10s", "max": 1.0, "reason": "r"}]},
     r"field 'gates\.0\.metric': expected 'status' or a metric"),
    ({"gates": [{"name": "x", "metric": "overshoot_m", "reason": "r"}]},
     r"field 'gates\.0\.max': expected a bound"),
    ({"gates": [{"name": "x", "metric": "status", "allowed": ["fine"], "reason": "r"}]},
     r"field 'gates\.0\.allowed': expected statuses among"),
    ({"gates": [{"name": "x", "metric": "overshoot_m", "max": 1.0, "reason": "r",
                 "groups": ["nope"]}]},
     r"field 'gates\.0\.groups\.0': expected a group of this sweep"),
    ({"gates": [{"name": "x", "metric": "overshoot_m", "reason": "r",
                 "max_from_target": "loiter_nowhere"}]},
     r"field 'gates\.0\.max_from_target': expected a scenario with a target"),
    ({"run_timeout_s": -1.0}, r"field 'run_timeout_s': expected a wall-clock limit > 0"),
])
def test_bad_sweep_fields_raise_naming_the_field(raw, match):
    with pytest.raises(ValueError, match=match):
        _sweep(**raw)


def test_bad_override_names_sweep_grid_run_and_scenario_field():
    with pytest.raises(ValueError) as ei:
        _sweep(grids=[{"name": "fast", "scenarios": ["straight_108m"],
                       "params": {"initial.tas_m_s": [35.0, 500.0]}}])
    msg = str(ei.value)
    assert "t.toml: field 'grids.0 (fast)'" in msg
    assert "initial.tas_m_s=500.0" in msg           # which run
    assert "field 'initial.tas_m_s'" in msg         # the scenario loader's own message
    with pytest.raises(ValueError, match=r"field 'initial\.ye_typo': expected a known key"):
        _sweep(grids=[{"name": "g", "scenarios": ["straight_108m"],
                       "params": {"initial.ye_typo": [1.0]}}])
    with pytest.raises(ValueError, match=r"'wind\.from_deg': expected it together"):
        _sweep(grids=[{"name": "g", "scenarios": ["straight_108m"],
                       "params": {"wind.speed_m_s": [5.0]}}])
    with pytest.raises(ValueError, match=r"no such scenario file"):
        _sweep(scenarios=["no_such_scenario"])


def test_zip_grid_switches_law_and_its_parameter_table_together():
    # a table value replaces the whole table: park_l1 gets only l1_m (the c1, c2, k, eps,
    # feedforward of circle_800m_6_35's (6.35) would be unknown keys to it and fail the load)
    from harness.api import prepare_scenario
    s = _sweep(scenarios=[], grids=[{
        "name": "laws", "scenarios": ["circle_800m_6_35"], "mode": "zip",
        "params": {"guidance.law": ["smc_lateral", "park_l1"],
                   "guidance.params": [{"c1": 0.9, "c2": 0.012, "k": 0.24, "eps": 0.7},
                                       {"l1_m": 100.0}]}}])
    runs = s.runs()
    assert [r.overrides["guidance.law"] for r in runs] == ["smc_lateral", "park_l1"]
    got = [prepare_scenario(r.scenario, overrides=r.scenario_overrides).guidance for r in runs]
    assert (got[0].law, dict(got[0].params)) == ("smc_lateral", {"c1": 0.9, "c2": 0.012,
                                                                 "k": 0.24, "eps": 0.7})
    assert (got[1].law, dict(got[1].params)) == ("park_l1", {"l1_m": 100.0})
    df, keys = sw.metrics_table(runs, [job_ok("", {}, "")] * 2, Path("."))
    assert df["guidance.params"].tolist() == ['{"c1": 0.9, "c2": 0.012, "k": 0.24, "eps": 0.7}',
                                              '{"l1_m": 100.0}']
    with pytest.raises(ValueError, match=r"field 'grids\.0\.params\.guidance\.params\.0\.c1': "
                       r"expected a finite number"):
        _sweep(grids=[{"name": "g", "scenarios": ["straight_108m"],
                       "params": {"guidance.params": [{"c1": math.nan}]}}])


def test_load_sweep_from_file_and_bad_toml(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('name = "s"\nscenarios = ["straight_108m"]\n')
    assert sw.load_sweep(f).runs()[0].scenario == "straight_108m"
    f.write_text('name = "s"\nscenarios = [\n')
    with pytest.raises(ValueError, match=r"s\.toml: not valid TOML"):
        sw.load_sweep(f)
    with pytest.raises(ValueError, match=r"no such sweep file"):
        sw.load_sweep(tmp_path / "missing.toml")


def test_max_from_target_is_reference_plus_tolerance():
    s = _sweep(gates=[{"name": "x", "metric": "settle_time_10m_s", "reason": "r",
                       "max_from_target": "straight_108m"}])
    t = next(t for t in TARGETS if t.scenario == "straight_108m"
             and t.metric == "settle_time_10m_s")
    assert s.gates[0].max == pytest.approx(t.reference() + t.tolerance)


# ------------------------------------------------------------------------------ gates
def _row(run_id, group="g", scenario="a", status="completed", **metrics):
    return {"run_id": run_id, "group": group, "scenario": scenario, "status": status,
            **metrics}


def test_gate_evaluation_bounds_nan_status_and_selection():
    gates = [
        sw.Gate("settle", "settle_time_10m_s", "r", max=10.0, groups=("g",)),
        sw.Gate("band", "ye_at_max_phi_ref_m", "r", min=40.0, max=70.0, use_abs=True),
        sw.Gate("done", "status", "r", allowed=("completed",), except_scenarios=("unstable",)),
    ]
    rows = [
        _row("ok", settle_time_10m_s=9.99, ye_at_max_phi_ref_m=-55.0),
        _row("slow", settle_time_10m_s=10.01, ye_at_max_phi_ref_m=55.0),
        _row("never", settle_time_10m_s=math.nan, ye_at_max_phi_ref_m=55.0),
        _row("other", group="h", settle_time_10m_s=99.0, ye_at_max_phi_ref_m=80.0),
        _row("term", status="terminated", settle_time_10m_s=1.0, ye_at_max_phi_ref_m=50.0),
        _row("shown", scenario="unstable", status="terminated", settle_time_10m_s=1.0,
             ye_at_max_phi_ref_m=50.0),
        _row("nometric", settle_time_10m_s=1.0),
    ]
    fails = {(f.gate, f.run_id) for f in sw.evaluate_gates(rows, gates)}
    assert fails == {("settle", "slow"), ("settle", "never"),     # NaN = never settled: fails
                     ("band", "other"), ("band", "nometric"),     # missing metric fails
                     ("done", "term"),                            # "shown" is excepted
                     # a run that did not complete fails every bounded gate, whatever its
                     # metric says (a crash is not a steady band) ...
                     ("settle", "term"), ("band", "term"), ("settle", "shown"),
                     ("band", "shown")}
    # ... unless the gate says that status is accepted
    lenient = sw.Gate("band", "ye_at_max_phi_ref_m", "r", min=40.0, max=70.0, use_abs=True,
                      allow_status=("completed", "terminated"))
    assert {f.run_id for f in sw.evaluate_gates(rows, [lenient])} == {"other", "nometric"}
    f = next(f for f in sw.evaluate_gates(rows, gates) if f.run_id == "term"
             and f.gate == "settle")
    # it read "settle_time_10m_s = 'run terminated', gate ... (run completed)": a status
    # shown as the KPI's value, and the gate's condition as if the run had completed
    assert ("no settle_time_10m_s: the run ended 'terminated', gate settle_time_10m_s <= 10 "
            "(of a run that completed)") in f.text()
    f = next(f for f in sw.evaluate_gates(rows, gates) if f.run_id == "slow")
    assert "run slow" in f.text() and "settle_time_10m_s = 10.01" in f.text()
    assert "settle_time_10m_s <= 10" in f.text()


# ------------------------------------------------------------------------------ failure recording
def job_ok(scenario, overrides, out_dir):
    return {"status": "completed", "reason": "", "wall_time_s": 0.0,
            "metrics": {"settle_time_10m_s": float(overrides.get("x", 0.0))}}


def job_mixed(scenario, overrides, out_dir):
    """Stand-in run: behaves as ``overrides['do']`` says."""
    do = overrides["do"]
    if do == "raise":
        raise RuntimeError("boom in the law")
    if do == "crash":
        os.kill(os.getpid(), signal.SIGKILL)
    if do == "exit":
        os._exit(3)
    if do == "hang":
        time.sleep(60.0)
    return job_ok(scenario, {"x": 1.0}, out_dir)


@pytest.mark.parametrize("method", ["spawn", "fork"])
def test_failed_crashed_and_hung_runs_are_recorded_and_the_sweep_goes_on(method):
    order = ["ok", "raise", "crash", "ok", "exit", "hang", "ok"]
    jobs = [("s", {"do": d}, "/nonexistent") for d in order]
    res = sw.execute(jobs, workers=2, start_method=method, run_timeout_s=HANG_TIMEOUT_S,
                     run_fn=job_mixed)
    status = [r["status"] for r in res]
    assert status == ["completed", "error", "crashed", "completed", "crashed", "timeout",
                      "completed"]
    assert "RuntimeError: boom in the law" in res[1]["reason"]
    assert "SIGKILL" in res[2]["reason"]
    assert "exit code 3" in res[4]["reason"]
    assert "run_timeout_s = 3 s" in res[5]["reason"]


def test_metrics_table_one_row_per_run_with_override_columns(tmp_path):
    s = _sweep(scenarios=["straight_108m"], grids=[
        {"name": "g", "scenarios": ["straight_108m"],
         "params": {"initial.ye_m": [100.0, -100.0], "initial.chie_on_sliding_surface": [True]}}])
    runs = s.runs()
    results = [job_ok("", {"x": 2.0}, ""), {"status": "crashed", "reason": "r",
                                            "wall_time_s": 1.0, "metrics": {}},
               job_ok("", {"x": 3.0}, "")]
    df, keys = sw.metrics_table(runs, results, tmp_path)
    assert keys == ["initial.ye_m", "initial.chie_on_sliding_surface"]
    assert len(df) == 3 and list(df.columns[:7]) == list(sw.BASE_COLUMNS)
    assert df["status"].tolist() == ["completed", "crashed", "completed"]
    assert math.isnan(df["initial.ye_m"][0]) and df["initial.ye_m"][2] == -100.0
    assert math.isnan(df["settle_time_10m_s"][1])
    df.to_parquet(tmp_path / "m.parquet")              # one Parquet type per column
    back = pd.read_parquet(tmp_path / "m.parquet")
    assert back["initial.ye_m"].dtype == "float64"


def test_a_monte_carlo_seed_survives_the_table(tmp_path):
    # 63-bit seeds (harness.batch.dispersions) are not float64-exact: 6586938710592341641
    # would come back as ...2016 and re-flying the row would fly another run
    s = _sweep(scenarios=["straight_108m"], grids=[
        {"name": "g", "scenarios": ["straight_108m"],
         "params": {"sim.seed": [6586938710592341641, 3], "initial.ye_m": [100, 200]}}])
    runs = s.runs()
    df, _ = sw.metrics_table(runs, [job_ok("", {"x": 1.0}, "")] * len(runs), tmp_path)
    df.to_parquet(tmp_path / "m.parquet")
    back = pd.read_parquet(tmp_path / "m.parquet")
    want = [r.overrides.get("sim.seed") for r in runs]
    got = [None if pd.isna(v) else int(v) for v in back["sim.seed"]]
    assert got == want and 6586938710592341641 in got
    assert back["initial.ye_m"].dtype == "float64"       # small integers stay plain numbers


# ------------------------------------------------------------------------------ real runs
#: A c2 four times too small: on its own surface (6.34) then needs 46 s from 500 m and
#: 17 s from 108 m (integral of dy / (Vg sin(c1 atan(c2 y))) from 10 m, Vg 35 m/s), far
#: outside the 108 m settle gate of thesis_targets.py (6.5 s + 1 s).
WORSE_C2 = 0.003


def test_real_sweep_worsened_law_fails_gate_and_termination_is_recorded(tmp_path, capsys):
    f = tmp_path / "small.toml"
    f.write_text(f'''
name = "small"
scenarios = ["straight_108m"]
[defaults]
"sim.duration_s" = 14.0
"metrics.settle_min_s" = 5.0     # a 14 s run: settled at ~6.5 s, then inside for >= 5 s
[[grids]]
name = "worse"
scenarios = ["straight_108m"]
[grids.params]
"guidance.params.c2" = [{WORSE_C2}]
[[grids]]
name = "tight_limit"
scenarios = ["straight_108m"]
[grids.params]
"limits.ye_max_m" = [50.0]        # the run starts at 108 m: terminated at engagement
[[gates]]
name = "settle_108"
metric = "settle_time_10m_s"
groups = ["scenarios", "worse"]
max_from_target = "straight_108m"
reason = "thesis 6.5 s + tolerance"
[[gates]]
name = "no_run_terminated"
metric = "status"
allowed = ["completed"]
reason = "no run may terminate"
''')
    out = tmp_path / "out"
    rc = sw.main([str(f), "--workers", "2", "--out", str(out), "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 1
    df = sw.load_sweep_result(out)
    assert len(df) == 3
    assert df["status"].tolist() == ["completed", "completed", "terminated"]
    assert "divergence" in df["reason"][2]
    nominal, worse = df["settle_time_10m_s"][0], df["settle_time_10m_s"][1]
    gate_max = sw.load_sweep(f).gates[0].max
    assert nominal <= gate_max
    assert math.isnan(worse) or worse > gate_max
    assert "GATE FAILED settle_108: run 0001-worse-straight_108m" in text
    assert "guidance.params.c2=0.003" in text
    assert "GATE FAILED no_run_terminated: run 0002-tight_limit-straight_108m" in text
    assert "run 0000" not in text.split("files")[1]        # the nominal run passes
    for d in df["run_dir"]:
        assert (Path(d) / "telemetry.parquet").is_file() and (Path(d) / "run.json").is_file()
    assert (out / "gates.json").is_file() and (out / "sweep.json").is_file()
    with pytest.raises(ValueError, match="already holds a sweep"):
        sw.run_sweep(sw.load_sweep(f), out_dir=out, progress=False)


def test_real_runs_under_fork(tmp_path):
    s = _sweep(scenarios=["straight_108m"], defaults={"sim.duration_s": 3.0})
    res = sw.run_sweep(s, out_dir=tmp_path / "o", workers=1, start_method="fork",
                       progress=False)
    assert res.table["status"].tolist() == ["completed"]
    assert res.passed


def test_a_record_appended_after_a_line_cut_by_a_kill_is_kept(tmp_path):
    """SIGKILL inside a journal write leaves a last line without its newline; the next
    record (``--resume`` carrying on) must start a line of its own, not join the cut one
    and be skipped with it."""
    from harness.batch import journal
    journal.append(tmp_path, "a", {"status": "completed", "metrics": {"x": 1.0}})
    with open(tmp_path / journal.JOURNAL_FILE, "a", encoding="utf-8") as f:
        f.write('{"run_id": "b", "record": {"sta')            # the kill
    journal.append(tmp_path, "c", {"status": "completed", "metrics": {"x": math.nan}})
    got = journal.read(tmp_path)
    assert sorted(got) == ["a", "c"]
    assert got["a"]["metrics"]["x"] == 1.0 and math.isnan(got["c"]["metrics"]["x"])
    lines = (tmp_path / journal.JOURNAL_FILE).read_text(encoding="utf-8").splitlines()
    assert len(lines) == 3 and lines[1].endswith('"sta')    # the cut line kept as it was


def test_a_gate_failure_without_a_value_always_says_why():
    # a gate on a KPI that no run computes (it does not apply to them) failed every run with
    # "= None" and an empty reason
    from harness.batch.gates import Gate, evaluate_gates
    rows = [{"run_id": "0000", "group": "g", "scenario": "s.toml", "status": "completed",
             "settle_time_10m_s": math.nan, "max_abs_ze_m": None, "steady_ye_max_m": 3.0,
             "metrics_notes": "settle_time_10m_s: outside the 10 m band at the end of the run"},
            {"run_id": "0001", "group": "g", "scenario": "s.toml", "status": "completed",
             "settle_time_10m_s": 7.0, "max_abs_ze_m": None, "steady_ye_max_m": math.nan,
             "metrics_notes": None}]
    gates = [Gate("ze", "max_abs_ze_m", "r", max=2.0),
             Gate("settle", "settle_time_10m_s", "r", max=8.0),
             Gate("band", "steady_ye_max_m", "r", max=10.0)]
    notes = {(f.gate, f.run_id): f.note for f in evaluate_gates(rows, gates)}
    assert notes[("ze", "0000")] == notes[("ze", "0001")] == (
        "no run of the sweep has this KPI: it does not apply to these runs (see "
        "harness.kpi.describe())")
    assert notes[("settle", "0000")] == "outside the 10 m band at the end of the run"
    assert ("settle", "0001") not in notes                               # 7 s passes
    assert notes[("band", "0001")] == "no value, and no reason recorded"


def test_a_sweep_built_in_a_notebook_takes_numpy_values():
    # list(np.arange(3)) as a grid's values was "expected an integer, got int64" per run
    import numpy as np
    from harness.batch import sweep_from_dict
    sw = sweep_from_dict({"name": "np", "defaults": {"sim.duration_s": np.float64(2.0)},
                          "grids": [{"name": "seeds", "scenarios": ["straight_108m"],
                                     "params": {"sim.seed": np.arange(1, 4),
                                                "initial.ye_m": list(np.linspace(50, 70, 3))}}]})
    runs = [r for r in sw.runs() if r.group == "seeds"]
    assert len(runs) == 9                  # a grid: every combination
    assert {(r.overrides["sim.seed"], r.overrides["initial.ye_m"]) for r in runs} == {
        (s, y) for s in (1, 2, 3) for y in (50.0, 60.0, 70.0)}
    assert all(type(r.overrides["sim.seed"]) is int for r in runs)


def test_a_stop_right_after_the_last_run_still_writes_the_table(tmp_path, monkeypatch):
    # a Ctrl-C that landed after the executor returned (closing the progress bar) left no
    # table and gates, and the command said "stopped by SIGINT before any run was flown"
    import harness.batch.cli as cli
    real = cli._call

    def executor_then_ctrl_c(*a, **kw):
        out = real(*a, **kw)
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "_call", executor_then_ctrl_c)
    s = _sweep(scenarios=["straight_108m"], defaults={"sim.duration_s": 3.0})
    res = sw.run_sweep(s, out_dir=tmp_path / "o", workers=1, start_method="fork",
                       progress=False, report=False)
    assert res.stopped == "SIGINT"
    assert res.table["status"].tolist() == ["completed"]        # what finished, tabled
    assert (tmp_path / "o" / "metrics.parquet").is_file()
    assert (tmp_path / "o" / "gates.json").is_file()


@pytest.mark.parametrize("theirs", ["gates.json", "report.html"])
def test_a_new_sweep_does_not_overwrite_a_users_file_it_would_write(tmp_path, theirs):
    out = tmp_path / "o"
    out.mkdir()
    (out / theirs).write_text("the user's")
    s = _sweep(scenarios=["straight_108m"], defaults={"sim.duration_s": 3.0})
    with pytest.raises(ValueError, match=f"already holds {theirs}, a file a sweep writes"):
        sw.run_sweep(s, out_dir=out, workers=1, progress=False)
    assert (out / theirs).read_text() == "the user's"
    assert sorted(p.name for p in out.iterdir()) == [theirs]


def test_a_sweep_of_more_runs_than_can_be_checked_is_refused_before_it_is_built():
    # a 200 x 200 x 200 grid was expanded and checked in silence (8 million runs, ~80 min)
    import time as _t
    t0 = _t.perf_counter()
    with pytest.raises(sw.SweepError, match=r"field 'grids\.0': expected a sweep of at most "
                                            r"1,000,000 runs .*got 8,000,001 runs "
                                            r"\(8,000,000 in grid 'big'\)"):
        _sweep(grids=[{"name": "big", "scenarios": ["straight_108m"], "params": {
            "initial.ye_m": list(range(200)), "initial.along_track_m": list(range(200)),
            "sim.seed": list(range(200))}}])
    assert _t.perf_counter() - t0 < 5.0
    ok = _sweep(grids=[{"name": "g", "scenarios": ["straight_108m", "straight_500m"],
                        "params": {"initial.ye_m": [1.0, 2.0], "sim.seed": [1, 2, 3]}}])
    assert sum(g.count() for g in ok.grids) + len(ok.scenarios) == len(ok.runs()) == 13


@pytest.mark.parametrize("claimed", [False, True], ids=["empty-folder", "claimed-folder"])
def test_a_worker_stopped_in_a_runs_set_up_marks_its_folder(tmp_path, claimed):
    # SIGTERM (the sweep stopping it) or SIGHUP (the terminal) killed a worker still setting
    # the run up: its folder was left empty, or with only the claim (run.json
    # running/claimed for a process gone), 3 of 14 SIGHUPs to a 6-run sweep
    import json

    from harness.batch.executor import run_job
    from harness.sim import logs

    def set_up_then_stopped(scenario, overrides, out_dir):
        if claimed:
            logs.prepare_out_dir(Path(out_dir))
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5.0)                       # (the signal lands here)
        raise AssertionError("not stopped")
    before = signal.getsignal(signal.SIGTERM)
    out = tmp_path / "run"
    rec, stop = run_job(set_up_then_stopped, "s", {}, str(out), {})
    assert signal.getsignal(signal.SIGTERM) is before          # put back
    assert stop and rec["status"] == "interrupted"
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "interrupted"
    assert meta["reason"] == rec["reason"] == "stopped by SIGTERM before its flight began (set-up)"


def test_a_stop_wrapped_by_an_import_or_a_class_is_a_stop_not_the_runs_error(tmp_path):
    # a Ctrl-C raised while a class was built came out as "RuntimeError: Error calling
    # __set_name__ ...": recorded as the run's error, which --resume never flew again
    import json

    from harness.batch.executor import run_job

    def set_up_stopped_inside_a_class(scenario, overrides, out_dir):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ki:
            raise RuntimeError("Error calling __set_name__ on 'Field' instance") from ki
    rec, stop = run_job(set_up_stopped_inside_a_class, "s", {}, str(tmp_path / "run"), {})
    assert stop and rec["status"] == "interrupted"
    assert rec["reason"] == "stopped by SIGINT before its flight began (set-up)"
    assert json.loads((tmp_path / "run" / "run.json").read_text())["status"] == "interrupted"


def test_an_empty_run_json_left_by_a_kill_is_dropped_only_when_old(tmp_path):
    # a claim created and never written (killed between the two) locked the folder; a fresh
    # one may be another process's, between its create and its write
    from harness.sim import logs
    d = tmp_path / "run"
    d.mkdir()
    (d / "run.json").write_text("")
    with pytest.raises(ValueError, match="already holds run.json"):
        logs.prepare_out_dir(d)                                  # fresh: not ours to drop
    old = time.time() - logs.STALE_EMPTY_CLAIM_S - 5
    os.utime(d / "run.json", (old, old))
    assert logs.prepare_out_dir(d) == d                          # stale: dropped, claimed


def test_checking_a_large_sweep_says_how_far_it_is_on_a_terminal(monkeypatch):
    # a sweep of up to 1,000,000 runs was checked for minutes without a word
    import io
    from harness.batch import schema

    class Tty(io.StringIO):
        def isatty(self):
            return True
    for stream, said in ((Tty(), True), (io.StringIO(), False)):
        monkeypatch.setattr("sys.stderr", stream)
        monkeypatch.setattr(schema, "CHECK_PROGRESS_S", 0.0)
        shown = schema._CheckProgress(1000)
        for i in range(1000):
            shown(i)
        shown.close()
        text = stream.getvalue()
        if said:
            assert "\rchecking the sweep's runs before any flies: 512 of 1,000" in text
            assert text.endswith("1,000 of 1,000, done\n")
        else:
            assert text == ""                  # not a terminal: nothing


def test_thesis_targets_turn_a_report_fail_into_a_sweep_gate_failure():
    # a sweep's own scenario run, judged as thesis-report judges it (targets.py: the thesis's
    # 25 deg peak bank on straight_108m, tolerance +4.6 deg; settle 6.5 +- 1 s)
    from harness.batch.thesis_gate import evaluate_thesis_targets
    from harness.thesis.targets import targets_for
    t = {x.metric: x for x in targets_for("straight_108m")}["max_abs_phi_ref_deg"]
    bound = t.thesis_value + t.tolerance

    def row(phi):
        return {"run_id": "0001", "group": "scenarios", "scenario": "straight_108m",
                "status": "completed", "reason": "", "settle_time_10m_s": 6.95,
                "max_abs_phi_ref_deg": phi, "ye_at_max_phi_ref_m": 63.5}
    assert evaluate_thesis_targets([row(bound - 0.1)]) == []
    (f,) = evaluate_thesis_targets([row(bound + 0.1)])
    assert (f.gate, f.run_id, f.metric) == ("thesis_targets", "0001", "max_abs_phi_ref_deg")
    assert "FAIL" in f.bound and f.text().startswith("GATE FAILED thesis_targets: run 0001")
    # a grid run of the same scenario is not the report's run: not judged
    assert evaluate_thesis_targets([{**row(bound + 5.0), "group": "ye_100"}]) == []
    # a run that did not complete fails its 'run status' row
    (f,) = evaluate_thesis_targets([{**row(bound - 0.1), "status": "terminated"}])
    assert f.metric == "run status"


def test_thesis_targets_judge_only_the_shipped_files_as_they_are(tmp_path):
    # a user's own file of a shipped name is not the flight the targets describe, and
    # [defaults] would change the scenario runs the targets judge
    import shutil
    from harness import batch
    from harness.batch.thesis_gate import evaluate_thesis_targets
    from harness.config.scenario import SCENARIO_DIR
    with pytest.raises(batch.SweepError, match="field 'thesis_targets': expected no "
                                               r"\[defaults\]"):
        batch.sweep_from_dict({"name": "x", "scenarios": ["straight_108m"],
                               "thesis_targets": True, "defaults": {"sim.duration_s": 5.0}},
                              file="x.toml")
    own = tmp_path / "straight_108m.toml"
    shutil.copy(SCENARIO_DIR / "straight_108m.toml", own)
    row = {"run_id": "0001", "group": "scenarios", "scenario": str(own), "status": "completed",
           "reason": "", "max_abs_phi_ref_deg": 80.0}
    assert evaluate_thesis_targets([row]) == []
    assert evaluate_thesis_targets([{**row, "scenario": "straight_108m"}])   # the shipped one
