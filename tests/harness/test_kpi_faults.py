"""A user KPI that fails after a flight that completed: it raises, or returns what is not a
number. It costs only its own values (NaN, the reason in ``metrics_notes``); every other
metric is kept and run.json / metrics.json are finished. Before, the run's files stayed
'running' with no metrics.json (every built-in metric lost, and a sweep showed the flight as
an error), and a KPI returning True or "1.5" was gated as 1.0 / 1.5."""
from __future__ import annotations

import json
import math
import sys

import pytest

from harness import kpi
from harness.api import run_scenario

MODULE = '''
import math
from harness.kpi import kpi

# Each KPI fails on a flight only: the contract's own synthetic runs (harness.kpi.check_kpi,
# which a module's KPIs must pass when it is loaded) carry no scenario name, a flight does.
# So these stand for a KPI that passed the contract and still fails on a real log.
def _contract(df, run):
    if "name" in run.scenario:
        return None
    e = df[df["guidance_engaged"]] if len(df) else df
    return 0.0 if len(e) else math.nan

@kpi("k_raises", unit="", doc="raises", columns=["ye_m"])
def k_raises(df, run, settings):
    if (c := _contract(df, run)) is not None:
        return c
    raise ZeroDivisionError("my KPI bug")

@kpi("k_bool", unit="", doc="a bool", columns=["ye_m"])
def k_bool(df, run, settings):
    if (c := _contract(df, run)) is not None:
        return c
    return True

@kpi("k_text", unit="m", doc="a string", columns=["ye_m"])
def k_text(df, run, settings):
    if (c := _contract(df, run)) is not None:
        return c
    return "1.5"

@kpi("k_inf_m", unit="m", doc="infinite", columns=["ye_m"])
def k_inf_m(df, run, settings):
    if (c := _contract(df, run)) is not None:
        return c
    return float("inf")

@kpi("k_fine_m", unit="m", doc="a number", columns=["ye_m"])
def k_fine_m(df, run, settings):
    e = df[df["guidance_engaged"]]
    return float(e["ye_m"].abs().max()) if len(e) else math.nan

@kpi("k_column_m", unit="m", doc="reads a column the log lacks", columns=["ye_m", "ye_mm"])
def k_column_m(df, run, settings):
    if (c := _contract(df, run)) is not None:
        return c
    return 0.0

@kpi("k_undeclared_m", unit="m", doc="reads ye_m, declares only t_s", columns=["t_s"])
def k_undeclared_m(df, run, settings):
    if (c := _contract(df, run)) is not None:
        return c
    return float(df["ye_m"].abs().max())
'''
NAMES = ("k_raises", "k_bool", "k_text", "k_inf_m", "k_fine_m", "k_column_m", "k_undeclared_m")


@pytest.fixture
def faulty_kpis(tmp_path, monkeypatch):
    (tmp_path / "faultykpis.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    kpi.load_kpi_modules(["faultykpis"])
    yield
    for n in NAMES:
        if n in kpi.names():
            kpi.unregister_kpi(n)
    sys.modules.pop("faultykpis", None)


def test_a_failing_kpi_costs_only_its_own_values(faulty_kpis, tmp_path):
    out = tmp_path / "run"
    res = run_scenario("straight_108m", out_dir=out, plots=False,
                       overrides={"sim.duration_s": 4.0})
    assert res.status == "completed"
    meta = json.loads((out / "run.json").read_text())
    metrics = json.loads((out / "metrics.json").read_text())
    assert meta["status"] == metrics["status"] == "completed" and "metrics_error" not in meta
    # the built-ins and the sound user KPI are there
    assert math.isfinite(metrics["max_abs_phi_ref_deg"])
    # computed from the run's own telemetry, independently of the KPI machinery
    from harness.api import load_run
    tel = load_run(out).telemetry
    assert metrics["k_fine_m"] == float(tel["ye_m"][tel["guidance_engaged"]].abs().max())
    # the failing ones are null, each with its reason
    for n in ("k_raises", "k_bool", "k_text", "k_column_m", "k_undeclared_m"):
        assert metrics[n] is None, n
    notes = metrics["metrics_notes"]
    assert "k_raises: the KPI (faultykpis.k_raises) failed: ZeroDivisionError: my KPI bug" in notes
    assert "k_bool: the KPI (faultykpis.k_bool) failed: ValueError: KPI k_bool (faultykpis): " \
           "expected a number (or None), got bool True" in notes
    assert "got str '1.5'" in notes
    assert "k_column_m: a column it reads is not in the log (ye_mm)" in notes
    # ye_m is read for k_fine_m (and built-ins): a KPI that does not declare it used to get
    # it anyway, and to fail only in a process where no other KPI declared it
    assert ("k_undeclared_m: the KPI (faultykpis.k_undeclared_m) failed: KeyError: 'ye_m' (a "
            "column it does not declare: add 'ye_m' to its columns=, which are ['t_s'])") in notes
    # an infinite value is null in the file, like NaN, and said
    assert metrics["k_inf_m"] is None
    assert "k_inf_m: the KPI returned inf" in notes


def test_numbers_of_every_kind_are_still_numbers():
    # the refusal is of bool and str; Python and numpy numbers and None are as before
    import numpy as np
    from harness.kpi.registry import _as_float
    assert _as_float(3) == 3.0 and _as_float(np.float32(0.5)) == 0.5
    assert _as_float(np.int64(7)) == 7.0 and math.isnan(_as_float(None))
    for bad in (True, np.bool_(True), "1.5", [1.0], np.array([1.0])):
        with pytest.raises(ValueError, match="expected a number"):
            _as_float(bad, "k", "m")


def test_metrics_that_cannot_be_computed_still_finish_the_run_files(tmp_path, monkeypatch):
    # anything but a KPI failing there (the telemetry unreadable, the registry broken): the
    # run's files are finished, the failure recorded, and then it is raised
    import harness.kpi as kpi_pkg

    def broken(path, **kw):
        raise RuntimeError("cannot read the telemetry")
    monkeypatch.setattr(kpi_pkg, "metrics_of_telemetry_file", broken)
    out = tmp_path / "run"
    with pytest.raises(RuntimeError, match="cannot read the telemetry"):
        run_scenario("straight_108m", out_dir=out, plots=False,
                     overrides={"sim.duration_s": 2.0})
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "completed" and meta["telemetry_rows"] == 2 * 50 + 1   # 50 Hz
    assert meta["metrics_error"] == "RuntimeError: cannot read the telemetry"
    assert json.loads((out / "metrics.json").read_text()) == {"status": "completed"}


@pytest.mark.parametrize("fn, got", [(lambda df, ctx: 0.0, "<lambda>(df, ctx)"),
                                     (lambda df, run, settings, extra: 0.0,
                                      "<lambda>(df, run, settings, extra)"),
                                     (3.0, "float 3.0")])
def test_a_kpi_of_the_wrong_signature_is_refused_when_registered(fn, got):
    # it was registered, then failed at the end of every run ("takes 2 positional arguments")
    with pytest.raises(ValueError) as exc:
        kpi.kpi("k_signature_m", unit="m", doc="wrong signature", columns=["ye_m"])(fn)
    assert "expected a function of (df, run, settings), got " + got in str(exc.value)
    assert "k_signature_m" not in kpi.names()


def test_the_kpi_contract_catches_an_undeclared_column_and_says_assertionerror():
    # check_kpi's frame held ye_m whatever the KPI declared, so this passed; and a KPI that
    # raised came out of the contract as its own exception, not the documented AssertionError
    @kpi.kpi("k_undeclared2_m", unit="m", doc="reads ye_m, declares only t_s", columns=["t_s"])
    def k_undeclared2_m(df, run, settings):
        return float(df["ye_m"].abs().max())
    try:
        spec = next(s for s in kpi.all_kpis() if "k_undeclared2_m" in s.names)
        with pytest.raises(AssertionError, match=r"k_undeclared2_m .*raised on the contract's "
                                                 r"run: KeyError: 'ye_m'"):
            kpi.check_kpi(spec)
    finally:
        kpi.unregister_kpi("k_undeclared2_m")


BREAKS_CONTRACT = '''
from harness.kpi import kpi

@kpi("k_sound_m", unit="m", doc="a sound KPI beside the broken one", columns=["ye_m"])
def k_sound_m(df, run, settings):
    e = df[df["guidance_engaged"]]
    return float(e["ye_m"].abs().max()) if len(e) else float("nan")

@kpi("k_int_m", unit="m", doc="returns 0 on an empty log, not NaN", columns=["ye_m"])
def k_int_m(df, run, settings):
    return len(df)
'''


def test_a_module_whose_kpi_breaks_the_contract_is_refused_when_loaded(tmp_path, monkeypatch):
    # it was loaded, flown and gated: the contract ran only in the project's own tests
    (tmp_path / "brokenkpis.py").write_text(BREAKS_CONTRACT)
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        with pytest.raises(ValueError) as exc:
            kpi.load_kpi_modules(["brokenkpis"])
        assert str(exc.value).startswith("KPI module 'brokenkpis': KPI k_int_m (brokenkpis): "
                                         "k_int_m = 0.0 on an empty log, expected NaN")
        # refused: none of its KPIs left registered, and the corrected file loads afresh
        assert "k_int_m" not in kpi.names() and "k_sound_m" not in kpi.names()
        (tmp_path / "brokenkpis.py").write_text(BREAKS_CONTRACT.replace(
            "return len(df)", "e = df[df['guidance_engaged']]\n    "
            "return float(len(e)) if len(e) else float('nan')"))
        kpi.load_kpi_modules(["brokenkpis"])
        assert {"k_int_m", "k_sound_m"} <= set(kpi.names())
    finally:
        for n in ("k_sound_m", "k_int_m"):
            if n in kpi.names():
                kpi.unregister_kpi(n)
        sys.modules.pop("brokenkpis", None)


def test_run_scenario_with_a_kpi_module_that_breaks_the_contract_is_one_line_exit_2(tmp_path):
    import os
    import subprocess
    (tmp_path / "brokenkpis.py").write_text(BREAKS_CONTRACT)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(tmp_path)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    r = subprocess.run([sys.executable, "-c", "from harness.commands import run_scenario; "
                        "run_scenario()", "straight_108m", "--kpi-module", "brokenkpis",
                        "--out", str(tmp_path / "run"), "--no-plots"],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "k_int_m = 0.0 on an empty log" in r.stderr
    assert not (tmp_path / "run").exists()       # refused before a folder was made


def test_a_gate_on_a_kpi_that_failed_says_why_it_has_no_value(faulty_kpis, tmp_path):
    # it printed "k_raises = nan" and the reason, in metrics_notes, was lost from the table
    from harness import batch
    sweep = batch.sweep_from_dict({
        "name": "why", "kpi_modules": ["faultykpis"], "scenarios": ["straight_108m"],
        "defaults": {"sim.duration_s": 4.0},
        "gates": [{"name": "bounded", "metric": "k_raises", "max": 1.0, "reason": "a bound"}]},
        file="why.toml")
    res = batch.run_sweep(sweep, out_dir=tmp_path / "out", workers=1, progress=False,
                          report=False)
    (f,) = res.failures
    assert ("k_raises = nan (the KPI (faultykpis.k_raises) failed: ZeroDivisionError: my KPI "
            "bug), gate k_raises <= 1") in f.text()
    assert "k_bool: the KPI" in res.table["metrics_notes"].iloc[0]       # text, kept
    gates = json.loads((res.out_dir / "gates.json").read_text())
    assert gates["failures"][0]["note"].endswith("ZeroDivisionError: my KPI bug")
