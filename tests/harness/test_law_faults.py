"""A guidance law that breaks its contract in flight: it raises, returns something other
than a GuidanceCommand, or a NaN bank reference. The run stops there, says which law, what
and when, and keeps what it had flown (telemetry, run.json, metrics.json); nothing is put in
the law's place. Before, a NaN bank reference went through the roll limit as full right bank
(min(limit, nan) is the limit) and the run 'completed' with a verdict; a wrong type was an
AttributeError inside the runner, and a law's ValueError read as bad input."""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from harness.api import load_run, run_scenario
from harness.sim.runner import LawError, LawOutputError

#: The laws: each flies wings level for its first BREAK_AFTER calls, then breaks. A vertical
#: law that gives no theta_ref and no nz_ref is the documented fallback to the altitude hold
#: (GuidanceCommand's NaN fields), not a fault.
LAWS = '''
import math
from dataclasses import dataclass
from guidance.laws import law
from guidance.laws.params import Checked, param
from guidance.messages import GuidanceCommand

BREAK_AFTER = 8
_calls = {}

@dataclass(frozen=True)
class P(Checked):
    phi_max_rad: float = param(math.radians(35.0), 0.0, math.radians(80.0), lo_open=True)

def _late(name):
    _calls[name] = _calls.get(name, 0) + 1
    return _calls[name] > BREAK_AFTER

@law(P, axes={"lateral"}, equation="NaN bank after 8 calls")
def nan_bank(e, m, p):
    return GuidanceCommand(phi_ref_rad=math.nan if _late("nan") else 0.0)

@law(P, axes={"lateral"}, equation="a float after 8 calls")
def float_out(e, m, p):
    return 0.3 if _late("float") else GuidanceCommand(phi_ref_rad=0.0)

@law(P, axes={"lateral"}, equation="raises after 8 calls")
def raises(e, m, p):
    if _late("raises"):
        raise ValueError("the law's own bug")
    return GuidanceCommand(phi_ref_rad=0.0)

@law(P, axes={"lateral"}, equation="an infinite bank after 8 calls")
def inf_bank(e, m, p):
    return GuidanceCommand(phi_ref_rad=math.inf if _late("inf") else 0.0)

@law(P, axes={"lateral"}, equation="a bank as text after 8 calls")
def text_bank(e, m, p):
    return GuidanceCommand(phi_ref_rad="0.1" if _late("text") else 0.0)

@law(P, axes={"lateral"}, equation="a bank as a 1-element array after 8 calls")
def array_bank(e, m, p):
    import numpy as np
    return GuidanceCommand(phi_ref_rad=np.array([0.1]) if _late("array") else 0.0)

@law(P, axes={"lateral", "longitudinal"}, equation="an infinite theta_ref after 8 calls")
def inf_theta(e, m, p):
    return GuidanceCommand(phi_ref_rad=0.0, theta_ref_rad=-math.inf if _late("th") else 0.0)

@law(P, axes={"lateral"}, equation="50 rad of bank after 8 calls (a law in degrees)")
def huge_bank(e, m, p):
    return GuidanceCommand(phi_ref_rad=50.0 if _late("huge") else 0.0)

@law(P, axes={"longitudinal"}, equation="no vertical reference: the altitude hold flies")
def no_vertical(e, m, p):
    return GuidanceCommand()

def _memory_none(e, m, p, dt_s):
    return None if _late("mem_none") else p

def _memory_raises(e, m, p, dt_s):
    if _late("mem_raises"):
        raise ZeroDivisionError("the memory's own bug")
    return p

@law(P, axes={"lateral"}, equation="a memory that returns None after 8 calls",
     memory=_memory_none)
def memory_none(e, m, p):
    return GuidanceCommand(phi_ref_rad=0.0)

@law(P, axes={"lateral"}, equation="a memory that raises after 8 calls",
     memory=_memory_raises)
def memory_raises(e, m, p):
    return GuidanceCommand(phi_ref_rad=0.0)
'''
#: The 9th call of the 4 Hz lateral law: its first is at t = 0.25 s, the first lateral tick
#: with a complete navigation solution (the first GPS fix), so 0.25 + 8 * 0.25 s.
BREAK_T_S = 2.25
SET = {"sim.duration_s": 6.0, "guidance.params": {}, "initial.chie_deg": 0.0,
       "initial.chie_on_sliding_surface": False}


@pytest.fixture
def laws(tmp_path, monkeypatch):
    d = tmp_path / "laws"
    d.mkdir()
    (d / "badlaws.py").write_text(LAWS)
    monkeypatch.syspath_prepend(str(d))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(d)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    yield d
    sys.modules.pop("badlaws", None)


def _kept(out, reason_part):
    """The run's files say error, with the reason, and hold the telemetry up to the fault."""
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "error" and reason_part in meta["reason"]
    run = load_run(out)
    t = run.telemetry["t_s"].to_numpy()
    # the last 50 Hz telemetry row before the fault (the fault's tick writes none)
    assert t[-1] == pytest.approx(0.02 * math.floor(BREAK_T_S / 0.02), abs=1e-9)
    assert json.loads((out / "metrics.json").read_text())["status"] == "error"
    return run


@pytest.mark.parametrize("law, got", [
    ("nan_bank", "returning phi_ref_rad = nan"),
    ("float_out", "returning float 0.3"),
    # inf went through the roll limit as full bank; text and an array were a TypeError
    # traceback from inside the runner or the roll loop
    ("inf_bank", "returning phi_ref_rad = inf"),
    ("text_bank", "returning phi_ref_rad = str '0.1'"),
    ("array_bank", "returning phi_ref_rad = ndarray array([0.1])")])
def test_a_law_output_outside_the_contract_stops_the_run_naming_law_and_time(
        laws, tmp_path, law, got):
    out = tmp_path / "run"
    with pytest.raises(LawOutputError) as info:
        run_scenario("straight_108m", out_dir=out, plots=False,
                     overrides={**SET, "guidance.law": f"badlaws:{law}"})
    msg = str(info.value)
    assert "straight_108m.toml: field 'guidance.law'" in msg
    assert f"'badlaws:{law}' {got} at t = {BREAK_T_S:.2f} s" in msg and str(out) in msg
    run = _kept(out, got)
    # up to the fault the law flew wings level: no full bank was put in its place
    assert run.telemetry["phi_ref_rad"].abs().max() == 0.0


def test_an_infinite_theta_ref_stops_the_run_and_nan_stays_the_fallback(laws, tmp_path):
    # -inf went through the theta_ref limit as full nose-down; NaN is the altitude loop's
    out = tmp_path / "run"
    with pytest.raises(LawOutputError) as info:
        run_scenario("straight_108m", out_dir=out, plots=False,
                     overrides={**SET, "guidance.law": "badlaws:inf_theta"})
    assert "'badlaws:inf_theta' returning theta_ref_rad = -inf at t = " in str(info.value)
    assert "theta_ref_rad is a finite number, or NaN for the harness's own loop" in str(
        info.value)
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "error" and "theta_ref_rad = -inf" in meta["reason"]


def test_a_law_that_raises_is_named_with_its_time_and_its_own_traceback(laws, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(LawError) as info:
        run_scenario("straight_108m", out_dir=out, plots=False,
                     overrides={**SET, "guidance.law": "badlaws:raises"})
    assert str(info.value) == (f"the guidance law 'badlaws:raises' raised at t = "
                               f"{BREAK_T_S:.2f} s: ValueError: the law's own bug")
    assert isinstance(info.value.__cause__, ValueError)      # the law's traceback is kept
    assert not isinstance(info.value, ValueError)            # not read as bad input
    _kept(out, "LawError: the guidance law 'badlaws:raises' raised")


def test_a_memory_that_returns_no_parameters_is_named_not_blamed_on_the_law(laws, tmp_path):
    # before, the law was then called with None and its AttributeError read as the law's
    out = tmp_path / "run"
    with pytest.raises(LawOutputError) as info:
        run_scenario("straight_108m", out_dir=out, plots=False,
                     overrides={**SET, "guidance.law": "badlaws:memory_none"})
    msg = str(info.value)
    assert "expected a law whose memory function returns its parameters (P, " in msg
    assert f"'badlaws:memory_none''s memory returning NoneType None at t = {BREAK_T_S:.2f} s" \
        in msg
    _kept(out, "memory returning NoneType None")


def test_a_memory_that_raises_is_named_as_the_memory(laws, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(LawError) as info:
        run_scenario("straight_108m", out_dir=out, plots=False,
                     overrides={**SET, "guidance.law": "badlaws:memory_raises"})
    assert str(info.value) == (f"the memory function of the guidance law "
                               f"'badlaws:memory_raises' raised at t = {BREAK_T_S:.2f} s: "
                               f"ZeroDivisionError: the memory's own bug")
    assert isinstance(info.value.__cause__, ZeroDivisionError)
    _kept(out, "memory function of the guidance law")


def test_a_vertical_law_without_a_vertical_reference_is_the_documented_fallback(laws, tmp_path):
    res = run_scenario("straight_108m", out_dir=tmp_path / "run", plots=False,
                       overrides={**SET, "guidance.law": "badlaws:no_vertical"})
    assert res.status == "completed"
    run = load_run(tmp_path / "run")
    assert run.telemetry["theta_ref_rad"].notna().all()       # the altitude hold's


def _cli_with_law(law: str, out, cwd):
    """run-scenario straight_108m flying ``badlaws:<law>`` from the course it starts on."""
    return subprocess.run([sys.executable, "-m", "harness.cli", "straight_108m", "--no-plots",
                           "--out", str(out), "--set", f'guidance.law="badlaws:{law}"',
                           "--set", "guidance.params={}", "--set", "initial.chie_deg=0",
                           "--set", "initial.chie_on_sliding_surface=false"],
                          cwd=cwd, capture_output=True, text=True, timeout=120)


def test_the_cli_says_it_in_one_line_exit_2_and_keeps_the_files(laws, tmp_path):
    out = tmp_path / "cli"
    r = _cli_with_law("nan_bank", out, tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert "field 'guidance.law'" in r.stderr and "phi_ref_rad = nan" in r.stderr
    _kept(out, "phi_ref_rad = nan")


def test_the_cli_shows_a_raising_laws_own_traceback_then_one_line_exit_3(laws, tmp_path):
    # it was Python's own traceback through the harness and exit 1, the code of 'terminated'
    out = tmp_path / "cli"
    r = _cli_with_law("raises", out, tmp_path)
    from harness.cli import EXIT_BLOCK_ERROR
    assert r.returncode == EXIT_BLOCK_ERROR == 3, r.stderr
    lines = r.stderr.strip().splitlines()
    assert "badlaws.py" in r.stderr and "ValueError: the law's own bug" in r.stderr
    assert lines[-1] == (f"run-scenario: error: the guidance law 'badlaws:raises' raised at "
                         f"t = {BREAK_T_S:.2f} s: ValueError: the law's own bug (its traceback "
                         f"above; the run's files, status error, are in {out})")
    assert "LawError" not in r.stderr                 # not the harness's own traceback
    _kept(out, "LawError: the guidance law 'badlaws:raises' raised")


def test_a_sweep_whose_runs_gave_no_result_fails_without_gates(laws, tmp_path):
    # every run ended 'error' (its law raised) and the sweep has no gates: it used to end
    # "all 0 gates passed", exit 0
    f = tmp_path / "broken.toml"
    f.write_text('name = "broken"\nscenarios = ["straight_108m"]\n'
                 '[defaults]\n"sim.duration_s" = 4.0\n"guidance.law" = "badlaws:raises"\n'
                 '"guidance.params" = {}\n"initial.chie_deg" = 0.0\n'
                 '"initial.chie_on_sliding_surface" = false\n'
                 '[[grids]]\nname = "seeds"\nscenarios = ["straight_108m"]\n'
                 '[grids.params]\n"sim.seed" = [1, 2]\n')
    out = tmp_path / "sweep"
    r = subprocess.run([sys.executable, "-m", "harness.batch", str(f), "--workers", "1",
                        "--no-progress", "--no-report", "--out", str(out)],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 1, (r.stdout, r.stderr)
    # three runs: the file's own scenario and the grid's two seeds
    assert "error 3" in r.stdout and "3 run(s) gave no result" in r.stdout
    assert "LawError: the guidance law 'badlaws:raises' raised at t = 2.25 s" in r.stdout
    gates = json.loads((out / "gates.json").read_text())
    assert gates["passed"] is False and len(gates["failed_runs"]) == 3
    # where: the law's own line, not the step loop's re-raise (it said [at runner.py:NNN]);
    # the whole traceback, the law's frames too, in each run's run.log (a sweep has no
    # terminal to print it on; the table's reason is one line)
    line = next(i for i, t in enumerate(LAWS.splitlines(), 1) if "raise ValueError" in t)
    assert f"bug [at badlaws.py:{line}]" in r.stdout
    runs = sorted(p for p in (out / "runs").iterdir() if p.is_dir())
    assert len(runs) == 3
    for d in runs:
        log = (d / "run.log").read_text()
        assert "Traceback (most recent call last)" in log and 'badlaws.py", line' in log
        assert "ValueError: the law's own bug" in log
    # the table's row of an error run is its own metrics.json (its values up to the
    # error, and why the steady ones are null), as a terminated run's is; it was all NaN
    # (the law's call count is its module's: the worker's first run breaks at 2.25 s, the
    # next ones at their first call, before anything engaged)
    from harness.batch.table import load_sweep_result
    table = load_sweep_result(out)
    assert (table["engage_time_s"] == 0.25).sum() == 1
    for _, row in table.iterrows():
        met = json.loads((Path(row["run_dir"]) / "metrics.json").read_text())
        assert row["status"] == met["status"] == "error"
        for k, v in met.items():
            if k in table.columns and k != "status":
                assert (v is None and (row[k] is None or row[k] != row[k])) or row[k] == v, k
        assert "run error: no steady state" in row["metrics_notes"]


#: User modules that fail when imported: (module source, what the one line must say).
BROKEN_MODULES = {
    "synbad": ("def f(:\n", "importing 'synbad' raised SyntaxError: invalid syntax "
                             "[at synbad.py:1]"),
    "namebad": ("x = undefined_name\n", "importing 'namebad' raised NameError: name "
                                        "'undefined_name' is not defined [at namebad.py:1]"),
    "depbad": ("import not_installed_dep_xyz\n", "it imports 'not_installed_dep_xyz', which "
                                                 "cannot be imported"),
    # the command ended with the module's exit code and nothing said
    "exitbad": ("import sys\nsys.exit(7)\n", "importing 'exitbad' called sys.exit(7)"),
}


@pytest.mark.parametrize("mod", sorted(BROKEN_MODULES))
@pytest.mark.parametrize("as_what", ["law", "sensor", "kpi"])
def test_a_user_module_that_fails_to_import_is_one_line_naming_why(mod, as_what, tmp_path):
    # a SyntaxError or NameError was a traceback (only ImportError was caught), and a module
    # whose own import failed was said to be missing from PYTHONPATH
    src, said = BROKEN_MODULES[mod]
    (tmp_path / f"{mod}.py").write_text(src)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(tmp_path)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    sets = {"law": ["--set", f'guidance.law="{mod}:f"', "--set", "guidance.params={}"],
            "sensor": ["--set", f'sensors.plugins=["{mod}"]'],
            "kpi": ["--kpi-module", mod]}[as_what]
    r = subprocess.run([sys.executable, "-m", "harness.cli", "straight_108m", "--no-plots",
                        "--out", str(tmp_path / "run"), *sets], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    field = {"law": "field 'guidance.law'", "sensor": "field 'sensors.plugins.0'",
             "kpi": f"--kpi-module: KPI module {mod!r}: cannot import it"}[as_what]
    assert field in r.stderr and said in r.stderr
    assert not (tmp_path / "run").exists()


def test_a_bank_command_held_to_the_limit_is_recorded_and_a_wild_one_said(laws, tmp_path,
                                                                          caplog):
    # 50 rad (a law in degrees) was flown as the 35 deg limit without a word: telemetry logs
    # the limited reference, max_abs_phi_ref_deg read 35.0
    import logging
    out = tmp_path / "run"
    with caplog.at_level(logging.WARNING, logger="harness.sim.runner"):
        res = run_scenario("straight_108m", out_dir=out, plots=False,
                           overrides={**SET, "guidance.law": "badlaws:huge_bank"})
    assert res.status == "completed"
    lo = json.loads((out / "run.json").read_text())["law_output"]
    # calls 9.. of the 4 Hz law in 6 s: from t = 2.25 s to 6.0 s
    assert lo["bank_commands_limited"] == 16 and lo["largest_bank_command_rad"] == 50.0
    assert lo["phi_ref_limit_rad"] == pytest.approx(math.radians(35.0))
    assert "commanded a bank of 50 rad (2865 deg)" in caplog.text
    assert "a law in degrees?" in caplog.text
    # a law held within the limit has nothing to record
    ok = run_scenario("straight_108m", out_dir=tmp_path / "ok", plots=False,
                      overrides={"sim.duration_s": 6.0})
    lo = json.loads((tmp_path / "ok" / "run.json").read_text())["law_output"]
    assert (lo["bank_commands_limited"], lo["largest_bank_command_rad"]) == (0, None)
    assert ok.status == "completed"


def test_run_json_names_the_file_and_sha256_of_the_users_law(laws, tmp_path):
    # the user's modules were recorded by name only: an edited law left no trace
    import hashlib
    out = tmp_path / "run"
    run_scenario("straight_108m", out_dir=out, plots=False,
                 overrides={**SET, "guidance.law": "badlaws:no_vertical"})
    code = json.loads((out / "run.json").read_text())["user_code"]
    f = laws / "badlaws.py"
    assert code["badlaws"] == {"file": str(f),
                               "sha256": hashlib.sha256(f.read_bytes()).hexdigest()}
    assert not any(m.split(".")[0] in ("harness", "guidance") for m in code)
