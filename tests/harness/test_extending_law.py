"""docs/extending.md, 'Your own guidance law': the example law (docs/examples/mylaw.py), copied
to a folder outside the project, flies from run-scenario, in a 2-worker sweep and from the API,
and the run says which law flew."""
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "mylaw.py"
LAW = "mylaw:tanh_smc"
#: Short flights: the law's first seconds from the 108 m start on its surface.
SHORT = {"sim.duration_s": 8.0, "guidance.law": LAW, "guidance.params": {}}


@pytest.fixture
def law_dir(tmp_path, monkeypatch):
    d = tmp_path / "outside"
    d.mkdir()
    shutil.copy(EXAMPLE, d / "mylaw.py")
    monkeypatch.syspath_prepend(str(d))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(d)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    yield d
    sys.modules.pop("mylaw", None)


def _start_on_surface(meta, c1=0.9, c2=0.012):
    """The run starts on the law's declared surface chi_e = -c1 atan(c2 ye) (5.1)."""
    pose = meta["initial_pose"]
    ye0 = meta["scenario"]["initial"]["ye_m"]
    assert pose["chie_rad"] == -c1 * math.atan(c2 * ye0)


def test_user_law_from_the_cli(law_dir, tmp_path):
    out = tmp_path / "cli"
    r = subprocess.run([sys.executable, "-m", "harness.cli", "straight_108m",
                        "--set", f'guidance.law="{LAW}"', "--set", "guidance.params={}",
                        "--set", "sim.duration_s=8", "--no-plots", "--out", str(out)],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"law       {LAW}" in r.stdout
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "completed"
    assert meta["law"]["law"] == LAW and meta["law"]["import_path"] == "mylaw:tanh_smc"
    assert "tanh(s1 / eps)" in meta["law"]["equation"]
    assert meta["law"]["sliding_surface"]["equation"] == "s1 = chi_e + 0.9 atan(0.012 y_e)"
    df = pd.read_parquet(out / "telemetry.parquet")
    eng = df[df["guidance_engaged"]]
    # the law's own output: phi_ref = atan(-k tanh(s1/eps)) with its defaults k 0.4, eps 0.5
    s1 = eng["s1"].to_numpy()
    assert eng["phi_ref_rad"].to_numpy() == pytest.approx(
        [math.atan(-0.4 * math.tanh(s / 0.5)) for s in s1], abs=1e-12)
    _start_on_surface(meta)


def test_user_law_from_the_api_names_the_run_dir(law_dir, tmp_path):
    from harness.api import run_scenario
    res = run_scenario("straight_108m", overrides=SHORT, plots=True, runs_dir=tmp_path / "runs")
    assert res.status == "completed"
    assert res.out_dir.parent == tmp_path / "runs"
    assert res.out_dir.name.startswith("straight_108m-mylaw.tanh_smc-")
    assert (res.out_dir / "phase_portrait.png").is_file()   # drawn from the declared surface


def test_user_law_in_a_two_worker_sweep(law_dir, tmp_path):
    from harness.batch import run_sweep, sweep_from_dict
    sw = sweep_from_dict({"name": "user_law", "scenarios": [], "grids": [
        {"name": "mine", "scenarios": ["straight_108m"],
         "set": {"sim.duration_s": 8.0, "guidance.law": LAW, "guidance.params": {}},
         "params": {"initial.ye_m": [108.0, -108.0]}}]}, file="user_law.toml")
    run_sweep(sw, out_dir=tmp_path / "sweep", workers=2, progress=False)
    from harness.batch import load_sweep_result
    df = load_sweep_result(tmp_path / "sweep")
    assert len(df) == 2 and set(df["status"]) == {"completed"}, df[["status", "reason"]]
    for run_dir in df["run_dir"]:
        meta = json.loads((Path(run_dir) / "run.json").read_text())
        assert meta["law"]["import_path"] == "mylaw:tanh_smc"
        _start_on_surface(meta)


def test_unknown_law_is_refused_naming_file_and_field():
    from harness.config.scenario import ScenarioError, load_scenario
    with pytest.raises(ScenarioError, match=r"straight_108m\.toml.*guidance\.law.*cannot import "
                                            r"'no_such_module'"):
        load_scenario("straight_108m", {"guidance.law": "no_such_module:f"})
    # a law without a declared surface cannot start on one
    with pytest.raises(ScenarioError, match=r"initial\.chie_on_sliding_surface.*declares none"):
        load_scenario("straight_108m", {"guidance.law": "park_l1", "guidance.params": {}})


#: A stateful law as docs/extending.md declares one: its state (how many lateral steps it
#: has flown) a parameter field, advanced by ``memory``; s1 reports the state it flew with.
COUNTING_LAW = '''
import dataclasses
from dataclasses import dataclass
from guidance.laws import law
from guidance.laws.params import Checked, param
from guidance.messages import GuidanceCommand

@dataclass(frozen=True)
class CountParams(Checked):
    steps: float = param(0.0, 0.0, 1e9)
    dt_sum_s: float = param(0.0, 0.0, 1e9)

def advance(e, m, p, dt_s):
    return dataclasses.replace(p, steps=p.steps + 1.0, dt_sum_s=p.dt_sum_s + dt_s)

@law(CountParams, axes={"lateral"}, surface=None, memory=advance)
def counting(e, m, p):
    return GuidanceCommand(phi_ref_rad=0.0, s1=p.steps + 1000.0 * p.dt_sum_s)
'''


def test_a_stateful_law_declared_with_memory_advances_in_flight_and_restarts_each_run(
        tmp_path, monkeypatch):
    from harness.api import run_scenario
    (tmp_path / "countlaw.py").write_text(COUNTING_LAW)
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        ov = {"sim.duration_s": 6.0, "guidance.law": "countlaw:counting", "guidance.params": {},
              "initial.chie_on_sliding_surface": False, "initial.chie_deg": 0.0}
        s1 = []
        for k in range(2):           # two runs in one process: each starts from steps = 0
            res = run_scenario("straight_108m", out_dir=tmp_path / f"r{k}", plots=False,
                               overrides=ov)
            assert res.status == "completed", res.reason
            t = pd.read_parquet(tmp_path / f"r{k}" / "telemetry.parquet",
                                columns=["t_s", "s1"]).dropna()
            s1.append(t["s1"].to_numpy())
        assert (s1[0] == s1[1]).all()
        # memory runs before each lateral step: the k-th step flies steps = k + 1 and the
        # time since the first step, so s1 rises by 1 + 1000 * (guidance period) per step
        steps = sorted(set(s1[0]))
        period_s = 1.0 / res.scenario.rates.lateral_guidance_hz   # Table 7: 4 Hz
        assert steps[0] == 1.0
        assert steps[1] - steps[0] == pytest.approx(1.0 + 1000.0 * period_s, abs=1e-6)
        assert len(steps) >= 10
    finally:
        sys.modules.pop("countlaw", None)
